// SPDX-License-Identifier: MIT
// Scenario JSON loading and writing (nlohmann-json), with field-path error messages.
#include "dualmotor_sim/scenario_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "dualmotor/sim/recorder.hpp"
#include "dualmotor/sim/runner.hpp"
#include "embedded_scenarios.hpp"
#include "json_limits.hpp"

namespace dualmotor::sim {
namespace {

using nlohmann::json;

// Collects messages; every check appends "path: problem" and carries on, so that one run of the
// loader reports every problem of a file at once.
struct Errors {
  std::vector<std::string> lines;
  void add(const std::string& path, const std::string& what) { lines.push_back(path + " " + what); }
  bool empty() const { return lines.empty(); }
};

std::string type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    default:
      return "a number";
  }
}

std::string join(std::initializer_list<const char*> keys) {
  std::string s;
  for (const char* k : keys) {
    if (!s.empty()) s += ", ";
    s += k;
  }
  return s;
}

// Reports keys of `obj` not in `allowed`.
void check_keys(const json& obj, const std::string& path,
                std::initializer_list<const char*> allowed, Errors& e,
                const std::string& what = "") {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const bool known =
        std::any_of(allowed.begin(), allowed.end(), [&](const char* k) { return it.key() == k; });
    if (!known) {
      e.add(path + (path.empty() ? "" : ".") + it.key(),
            "is not a field of " + (what.empty() ? (path.empty() ? "a scenario" : path) : what) +
                " (valid fields: " + join(allowed) + ")");
    }
  }
}

std::string child(const std::string& path, const char* key) {
  return path.empty() ? std::string(key) : path + "." + key;
}

// Reads an optional number field into `out` (left unchanged when absent).
void get_number(const json& obj, const std::string& path, const char* key, double& out, Errors& e,
                bool required = false) {
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) e.add(child(path, key), "is required");
    return;
  }
  if (!it->is_number()) {
    e.add(child(path, key), "must be a number, got " + type_name(*it));
    return;
  }
  out = it->get<double>();
}

void get_bool(const json& obj, const std::string& path, const char* key, bool& out, Errors& e) {
  auto it = obj.find(key);
  if (it == obj.end()) return;
  if (!it->is_boolean()) {
    e.add(child(path, key), "must be true or false, got " + type_name(*it));
    return;
  }
  out = it->get<bool>();
}

bool get_string(const json& obj, const std::string& path, const char* key, std::string& out,
                Errors& e, bool required = false) {
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) e.add(child(path, key), "is required");
    return false;
  }
  if (!it->is_string()) {
    e.add(child(path, key), "must be a string, got " + type_name(*it));
    return false;
  }
  out = it->get<std::string>();
  return true;
}

const json* get_object(const json& obj, const std::string& path, const char* key, Errors& e) {
  auto it = obj.find(key);
  if (it == obj.end()) return nullptr;
  if (!it->is_object()) {
    e.add(child(path, key), "must be an object, got " + type_name(*it));
    return nullptr;
  }
  return &*it;
}

bool parse_phase_kind(const std::string& s, PhaseKind& k) {
  for (int i = 0; i <= 5; ++i) {
    const auto c = static_cast<PhaseKind>(i);
    if (s == to_string(c)) {
      k = c;
      return true;
    }
  }
  return false;
}

bool parse_action(const std::string& s, OperatorAction& a) {
  for (int i = 0; i <= 5; ++i) {
    const auto c = static_cast<OperatorAction>(i);
    if (s == to_string(c)) {
      a = c;
      return true;
    }
  }
  return false;
}

void read_phase(const json& j, const std::string& path, Phase& p, Errors& e) {
  if (!j.is_object()) {
    e.add(path, "must be an object, got " + type_name(j));
    return;
  }
  std::string kind;
  if (!get_string(j, path, "kind", kind, e, true)) return;
  if (!parse_phase_kind(kind, p.kind)) {
    e.add(child(path, "kind"),
          "= \"" + kind +
              "\" is not a phase kind (hold, sit_to_stand, stand_to_sit, walk, move, "
              "fall)");
    return;
  }
  const std::string what = "a '" + kind + "' phase";
  switch (p.kind) {
    case PhaseKind::kHold:
      check_keys(j, path, {"kind", "duration", "note"}, e, what);
      get_number(j, path, "duration", p.duration, e, true);
      break;
    case PhaseKind::kSitToStand:
    case PhaseKind::kStandToSit:
    case PhaseKind::kMove:
      check_keys(j, path, {"kind", "duration", "height", "note"}, e, what);
      get_number(j, path, "duration", p.duration, e, true);
      get_number(j, path, "height", p.height, e, true);
      break;
    case PhaseKind::kWalk:
      check_keys(j, path, {"kind", "distance", "speed", "step_length", "amplitude", "note"}, e,
                 what);
      get_number(j, path, "distance", p.distance, e, true);
      get_number(j, path, "speed", p.speed, e, true);
      get_number(j, path, "step_length", p.step_length, e);
      get_number(j, path, "amplitude", p.amplitude, e);
      break;
    case PhaseKind::kFall:
      check_keys(j, path,
                 {"kind", "duration", "residual_support", "residual_time_constant", "note"}, e,
                 what);
      get_number(j, path, "duration", p.duration, e, true);
      get_number(j, path, "residual_support", p.residual_support, e);
      get_number(j, path, "residual_time_constant", p.residual_time_constant, e);
      break;
  }
}

void read_event(const json& j, const std::string& path, OperatorEvent& ev, Errors& e) {
  if (!j.is_object()) {
    e.add(path, "must be an object, got " + type_name(j));
    return;
  }
  get_number(j, path, "time", ev.time, e, true);
  std::string action;
  if (!get_string(j, path, "action", action, e, true)) return;
  if (!parse_action(action, ev.action)) {
    e.add(child(path, "action"), "= \"" + action +
                                     "\" is not an operator action (assist, transfer, move, stop, "
                                     "set_mass, reset)");
    return;
  }
  const bool has_value = ev.action == OperatorAction::kAssist ||
                         ev.action == OperatorAction::kMove ||
                         ev.action == OperatorAction::kSetMass;
  if (has_value) {
    check_keys(j, path, {"time", "action", "value", "note"}, e, "a '" + action + "' event");
    get_number(j, path, "value", ev.value, e, true);
  } else {
    check_keys(j, path, {"time", "action", "note"}, e, "a '" + action + "' event");
  }
}

// "line L, column C" of byte offset `pos` in `text` (nlohmann reports a byte count).
std::string where(const std::string& text, std::size_t pos) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

std::string prefix_lines(const std::string& origin, const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) {
    if (!out.empty()) out += "\n";
    out += origin + ": " + l;
  }
  return out;
}

}  // namespace

bool parse_algorithm(const std::string& name, ForceAlgorithm& out) {
  static const char* letters[] = {"a", "b", "c", "d", "e"};
  for (const AlgorithmName& n : kAlgorithmNames) {
    const int i = static_cast<int>(n.algorithm);
    if (name == n.name || (i < 5 && name == letters[i])) {
      out = n.algorithm;
      return true;
    }
  }
  return false;
}

ScenarioLoad parse_scenario(const std::string& text, const std::string& origin) {
  ScenarioLoad r;
  const std::string limits = detail::json_limits_error(text);
  if (!limits.empty()) {
    r.error = origin + ": " + limits;
    return r;
  }
  // The parser callback keeps the key path of the value being read (for messages) and finds
  // duplicate keys, which nlohmann-json would otherwise resolve silently (the last one wins).
  std::vector<std::string> path;
  std::vector<std::set<std::string>> keys;
  std::vector<std::string> dup;
  auto joined = [&path]() {
    std::string s;
    for (const std::string& k : path) s = child(s, k.c_str());
    return s;
  };
  const json::parser_callback_t cb = [&](int depth, json::parse_event_t ev, json& parsed) {
    const auto d = static_cast<std::size_t>(depth);
    if (ev == json::parse_event_t::object_start || ev == json::parse_event_t::array_start) {
      keys.resize(d);
      keys.emplace_back();
    } else if (ev == json::parse_event_t::key) {
      const std::string k = parsed.get<std::string>();
      path.resize(d > 0 ? d - 1 : 0);
      path.push_back(k);
      if (d >= 1 && d <= keys.size() && !keys[d - 1].insert(k).second) {
        dup.push_back(joined() + " appears twice (duplicate keys are not allowed)");
      }
    }
    return true;
  };
  json j;
  try {
    j = json::parse(text, cb);
  } catch (const json::parse_error& ex) {
    std::string msg = ex.what();
    const auto p = msg.find("parse error");
    if (p != std::string::npos) msg = msg.substr(p);
    r.error =
        origin + ": invalid JSON at " + where(text, ex.byte > 0 ? ex.byte - 1 : 0) + ": " + msg;
    return r;
  } catch (const json::exception& ex) {
    // 406: a number beyond the double range (1e400); anything else is reported the same way.
    std::string msg = ex.what();
    const auto p = msg.find("] ");
    if (p != std::string::npos) msg = msg.substr(p + 2);
    const std::string at = path.empty() ? std::string("a value") : joined();
    r.error = origin + ": " + at +
              (ex.id == 406 ? " is outside the double range [-1.79769e+308, 1.79769e+308]: "
                            : ": invalid JSON: ") +
              msg;
    return r;
  }
  if (!dup.empty()) {
    r.error = prefix_lines(origin, dup);
    return r;
  }
  Errors e;
  Scenario& s = r.scenario;
  if (!j.is_object()) {
    r.error = origin + ": the scenario must be a JSON object, got " + type_name(j);
    return r;
  }
  check_keys(
      j, "",
      {"schema", "name", "description", "note", "patient", "controller", "sim", "phases", "events"},
      e);
  std::string str;
  if (get_string(j, "", "schema", str, e) && str != "dualmotor.scenario/1") {
    e.add("schema", "= \"" + str + "\" is not supported (expected \"dualmotor.scenario/1\")");
  }
  if (get_string(j, "", "name", str, e, true)) {
    if (str.empty() || str.size() >= kScenarioNameSize) {
      e.add("name", "must have 1 to " + std::to_string(kScenarioNameSize - 1) + " characters");
    }
    s.set_name(str.c_str());
  }
  if (get_string(j, "", "description", str, e)) {
    if (str.size() >= kScenarioTextSize) {
      e.add("description",
            "is longer than " + std::to_string(kScenarioTextSize - 1) + " characters");
    }
    s.set_description(str.c_str());
  }
  if (const json* p = get_object(j, "", "patient", e)) {
    check_keys(*p, "patient",
               {"mass", "initial_height", "hanging", "contact_height", "contact",
                "initial_strap_force", "note"},
               e);
    get_number(*p, "patient", "mass", s.patient.mass, e);
    get_number(*p, "patient", "initial_height", s.patient.initial_height, e);
    get_bool(*p, "patient", "hanging", s.patient.hanging, e);
    get_number(*p, "patient", "contact_height", s.patient.contact_height, e);
    get_bool(*p, "patient", "contact", s.patient.contact, e);
    get_number(*p, "patient", "initial_strap_force", s.patient.initial_strap_force, e);
  }
  if (const json* c = get_object(j, "", "controller", e)) {
    check_keys(*c, "controller",
               {"algorithm", "fall_deceleration", "fall_max_force", "fall_detect_speed", "note"},
               e);
    if (get_string(*c, "controller", "algorithm", str, e) &&
        !parse_algorithm(str, s.controller.algorithm)) {
      e.add("controller.algorithm", "= \"" + str +
                                        "\" is not a force controller (open_loop, friction_comp, "
                                        "friction_comp_offset, pid, dob, friction_offset_dob)");
    }
    get_number(*c, "controller", "fall_deceleration", s.controller.fall_deceleration, e);
    get_bool(*c, "controller", "fall_max_force", s.controller.fall_max_force, e);
    get_number(*c, "controller", "fall_detect_speed", s.controller.fall_detect_speed, e);
  }
  if (const json* m = get_object(j, "", "sim", e)) {
    check_keys(*m, "sim", {"duration", "control_rate", "physics_rate", "seed", "note"}, e);
    get_number(*m, "sim", "duration", s.sim.duration, e);
    get_number(*m, "sim", "control_rate", s.sim.control_rate, e);
    get_number(*m, "sim", "physics_rate", s.sim.physics_rate, e);
    auto it = m->find("seed");
    if (it != m->end()) {
      if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<long long>() >= 0)) {
        e.add("sim.seed", "must be a non-negative integer, got " +
                              (it->is_number() ? std::string("") + it->dump() : type_name(*it)));
      } else {
        s.sim.seed = it->get<std::uint64_t>();
      }
    }
  }
  auto ph = j.find("phases");
  if (ph != j.end()) {
    if (!ph->is_array()) {
      e.add("phases", "must be an array, got " + type_name(*ph));
    } else if (ph->size() > kScenarioMaxPhases) {
      e.add("phases", "has " + std::to_string(ph->size()) + " entries, at most " +
                          std::to_string(kScenarioMaxPhases) + " are allowed");
    } else {
      for (std::size_t i = 0; i < ph->size(); ++i) {
        Phase p;
        read_phase((*ph)[i], "phases[" + std::to_string(i) + "]", p, e);
        s.add_phase(p);
      }
    }
  }
  auto ev = j.find("events");
  if (ev != j.end()) {
    if (!ev->is_array()) {
      e.add("events", "must be an array, got " + type_name(*ev));
    } else if (ev->size() > kScenarioMaxEvents) {
      e.add("events", "has " + std::to_string(ev->size()) + " entries, at most " +
                          std::to_string(kScenarioMaxEvents) + " are allowed");
    } else {
      for (std::size_t i = 0; i < ev->size(); ++i) {
        OperatorEvent o;
        read_event((*ev)[i], "events[" + std::to_string(i) + "]", o, e);
        s.add_event(o);
      }
    }
  }
  if (!e.empty()) {
    r.error = prefix_lines(origin, e.lines);
    return r;
  }
  const Validation v = s.validate();
  if (!v.ok()) {
    std::vector<std::string> lines;
    for (const Issue& i : v) {
      char buf[512];
      i.format(buf, sizeof buf);
      lines.emplace_back(buf);
    }
    if (v.dropped() > 0) lines.push_back("... and " + std::to_string(v.dropped()) + " more");
    r.error = prefix_lines(origin, lines);
    return r;
  }
  const std::string cost = scenario_cost_error(s);
  if (!cost.empty()) {
    r.error = origin + ": " + cost;
    return r;
  }
  Trajectory t;
  const TrajectoryBuild b = build_trajectory(s, t);
  if (!b.ok) {
    r.error = origin + ": phases[" + std::to_string(b.failed_phase) +
              "] does not fit: the trajectory holds at most " +
              std::to_string(Trajectory::kCapacity) + " knots (shorten the walk)";
    return r;
  }
  r.ok = true;
  return r;
}

std::string scenario_cost_error(const Scenario& s) {
  const double rows = std::ceil(s.sim.duration * s.sim.control_rate) + 1.0;
  const double row_bytes = static_cast<double>((kColFixedCount + kRunColumnCount) * sizeof(double));
  const double bytes = rows * row_bytes;
  const double steps = s.sim.duration * s.sim.physics_rate;
  std::string e;
  char buf[320];
  if (!(bytes <= kMaxLogBytes)) {
    std::snprintf(buf, sizeof buf,
                  "sim.duration = %g s at sim.control_rate = %g Hz: the log would need %.3g GB "
                  "(%.3g rows of %.0f bytes), at most %.3g GB are allowed",
                  s.sim.duration, s.sim.control_rate, bytes / 1e9, rows, row_bytes,
                  kMaxLogBytes / 1e9);
    e = buf;
  }
  if (!(steps <= kMaxPhysicsSteps)) {
    std::snprintf(buf, sizeof buf,
                  "sim.duration = %g s at sim.physics_rate = %g Hz: the run would take %.3g "
                  "physics steps, at most %.3g are allowed",
                  s.sim.duration, s.sim.physics_rate, steps, kMaxPhysicsSteps);
    e += (e.empty() ? "" : "; ") + std::string(buf);
  }
  return e;
}

ScenarioLoad load_scenario_file(const std::string& path) {
  std::string text;
  const std::string err = detail::read_json_file(path, "scenario", text);
  if (!err.empty()) {
    ScenarioLoad r;
    r.error = err;
    return r;
  }
  return parse_scenario(text, path);
}

std::vector<std::string> builtin_scenario_names() {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < detail::kEmbeddedScenarioCount; ++i) {
    names.emplace_back(detail::kEmbeddedScenarios[i].name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string builtin_scenario_text(const std::string& name) {
  for (std::size_t i = 0; i < detail::kEmbeddedScenarioCount; ++i) {
    if (name == detail::kEmbeddedScenarios[i].name) return detail::kEmbeddedScenarios[i].text;
  }
  return {};
}

ScenarioLoad builtin_scenario(const std::string& name) {
  const std::string text = builtin_scenario_text(name);
  if (text.empty()) {
    ScenarioLoad r;
    std::string known;
    for (const std::string& n : builtin_scenario_names()) known += (known.empty() ? "" : ", ") + n;
    r.error = "unknown scenario \"" + name + "\" (built-in scenarios: " + known + ")";
    return r;
  }
  return parse_scenario(text, "builtin:" + name);
}

std::string scenario_to_json(const Scenario& s) {
  json j;
  j["schema"] = "dualmotor.scenario/1";
  j["name"] = std::string(s.name.data());
  j["description"] = std::string(s.description.data());
  j["patient"] = {
      {"mass", s.patient.mass},       {"initial_height", s.patient.initial_height},
      {"hanging", s.patient.hanging}, {"contact_height", s.patient.contact_height},
      {"contact", s.patient.contact}, {"initial_strap_force", s.patient.initial_strap_force}};
  j["controller"] = {{"algorithm", algorithm_name(s.controller.algorithm)},
                     {"fall_deceleration", s.controller.fall_deceleration},
                     {"fall_max_force", s.controller.fall_max_force},
                     {"fall_detect_speed", s.controller.fall_detect_speed}};
  j["sim"] = {{"duration", s.sim.duration},
              {"control_rate", s.sim.control_rate},
              {"physics_rate", s.sim.physics_rate},
              {"seed", s.sim.seed}};
  json phases = json::array();
  for (std::size_t i = 0; i < s.phase_count; ++i) {
    const Phase& p = s.phases[i];
    json o = {{"kind", to_string(p.kind)}};
    switch (p.kind) {
      case PhaseKind::kHold:
        o["duration"] = p.duration;
        break;
      case PhaseKind::kSitToStand:
      case PhaseKind::kStandToSit:
      case PhaseKind::kMove:
        o["duration"] = p.duration;
        o["height"] = p.height;
        break;
      case PhaseKind::kWalk:
        o["distance"] = p.distance;
        o["speed"] = p.speed;
        o["step_length"] = p.step_length;
        o["amplitude"] = p.amplitude;
        break;
      case PhaseKind::kFall:
        o["duration"] = p.duration;
        o["residual_support"] = p.residual_support;
        o["residual_time_constant"] = p.residual_time_constant;
        break;
    }
    phases.push_back(o);
  }
  j["phases"] = phases;
  json events = json::array();
  for (std::size_t i = 0; i < s.event_count; ++i) {
    const OperatorEvent& ev = s.events[i];
    json o = {{"time", ev.time}, {"action", to_string(ev.action)}};
    if (ev.action == OperatorAction::kAssist || ev.action == OperatorAction::kMove ||
        ev.action == OperatorAction::kSetMass) {
      o["value"] = ev.value;
    }
    events.push_back(o);
  }
  j["events"] = events;
  return j.dump(2) + "\n";
}

}  // namespace dualmotor::sim
