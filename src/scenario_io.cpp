// SPDX-License-Identifier: MIT
// Scenario JSON loading and writing (nlohmann-json), with field-path error messages.
#include "dualmotor_sim/scenario_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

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

std::string join(const std::vector<std::string>& keys) {
  std::string s;
  for (const std::string& k : keys) {
    if (!s.empty()) s += ", ";
    s += k;
  }
  return s;
}

// Reports keys of `obj` not in `allowed`.
void check_keys(const json& obj, const std::string& path, const std::vector<std::string>& allowed,
                Errors& e, const std::string& what = "") {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const bool known = std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end();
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

// ---- the field lists (scenario.hpp) drive the reader and the writer ----

// The names of an enum's values as the files write them, in value order.
std::vector<std::string> names_of(PhaseKind) {
  std::vector<std::string> out;
  for (int i = 0; i <= 5; ++i) out.emplace_back(to_string(static_cast<PhaseKind>(i)));
  return out;
}
std::vector<std::string> names_of(OperatorAction) {
  std::vector<std::string> out;
  for (int i = 0; i <= 5; ++i) out.emplace_back(to_string(static_cast<OperatorAction>(i)));
  return out;
}

template <typename E>
bool parse_enum(const std::string& s, E& out) {
  const std::vector<std::string> names = names_of(E{});
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (s == names[i]) {
      out = static_cast<E>(i);
      return true;
    }
  }
  return false;
}

// One field's value from `obj[key]`, by the field's type (absent: unchanged, or an error when
// `required`).
void read_field(const json& obj, const std::string& path, const char* key, double& out,
                bool required, Errors& e) {
  get_number(obj, path, key, out, e, required);
}
void read_field(const json& obj, const std::string& path, const char* key, bool& out,
                bool /*required*/, Errors& e) {
  get_bool(obj, path, key, out, e);
}
void read_field(const json& obj, const std::string& path, const char* key, std::uint64_t& out,
                bool required, Errors& e) {
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) e.add(child(path, key), "is required");
    return;
  }
  if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<long long>() >= 0)) {
    e.add(child(path, key), "must be a non-negative integer, got " +
                                (it->is_number() ? std::string("") + it->dump() : type_name(*it)));
  } else {
    out = it->get<std::uint64_t>();
  }
}
void read_field(const json& obj, const std::string& path, const char* key, ForceAlgorithm& out,
                bool required, Errors& e) {
  std::string str;
  if (get_string(obj, path, key, str, e, required) && !parse_algorithm(str, out)) {
    std::vector<std::string> names;
    for (const AlgorithmName& n : kAlgorithmNames) names.emplace_back(n.name);
    e.add(child(path, key), "= \"" + str + "\" is not a force controller (" + join(names) + ")");
  }
}
// The discriminators (Phase::kind, OperatorEvent::action) are read first, by read_kinded().
void read_field(const json&, const std::string&, const char*, PhaseKind&, bool, Errors&) {}
void read_field(const json&, const std::string&, const char*, OperatorAction&, bool, Errors&) {}

// One field's value as JSON, by the field's type.
json field_json(double v) { return v; }
json field_json(bool v) { return v; }
json field_json(std::uint64_t v) { return v; }
json field_json(ForceAlgorithm v) { return algorithm_name(v); }
json field_json(PhaseKind v) { return to_string(v); }
json field_json(OperatorAction v) { return to_string(v); }

// A section's use of every field: optional.
struct AllOptional {
  template <typename P>
  FieldUse operator()(P) const noexcept {
    return FieldUse::kOptional;
  }
};

// The use of T's fields for discriminator value `k` (Phase::use, OperatorEvent::use); the
// discriminator itself is required.
template <typename T, typename K>
struct KindUse {
  K k;
  template <typename P>
  FieldUse operator()(P member) const noexcept {
    if constexpr (std::is_same_v<P, double T::*>) {
      return T::use(k, member);
    } else {
      return FieldUse::kRequired;
    }
  }
};

// The keys an object of T accepts: its field list's names in use, in order, then "note".
template <typename T, typename Use>
std::vector<std::string> allowed_keys(const Use& use) {
  std::vector<std::string> keys;
  T::visit_fields([&](const char* name, auto member, const char*, const char*) {
    if (use(member) != FieldUse::kUnused) keys.emplace_back(name);
  });
  keys.emplace_back("note");
  return keys;
}

// Refuses the keys of `obj` that T does not use, then reads every field in use (only those for
// which `pick(member)` is true), in the field list's order.
template <typename T, typename Use, typename Pick>
void read_fields(const json& obj, const std::string& path, T& out, const Use& use, Pick pick,
                 Errors& e) {
  T::visit_fields([&](const char* name, auto member, const char*, const char*) {
    const FieldUse u = use(member);
    if (u != FieldUse::kUnused && pick(member)) {
      read_field(obj, path, name, out.*member, u == FieldUse::kRequired, e);
    }
  });
}

template <typename T>
void read_section(const json& obj, const std::string& path, T& out, Errors& e) {
  check_keys(obj, path, allowed_keys<T>(AllOptional{}), e);
  read_fields(
      obj, path, out, AllOptional{}, [](auto) { return true; }, e);
}

// A struct whose fields depend on a discriminator (`kind` member of enum type K, named
// `kind_name`, described as `noun` in messages): fields every K value uses the same way are read
// first, then the discriminator, then the keys are checked against the fields its value uses,
// then the remaining fields.
template <typename T, typename K>
void read_kinded(const json& j, const std::string& path, T& out, K T::*kind, const char* kind_name,
                 const char* noun, const char* article_noun, Errors& e) {
  if (!j.is_object()) {
    e.add(path, "must be an object, got " + type_name(j));
    return;
  }
  const std::size_t n_kinds = names_of(K{}).size();
  auto same_for_every_kind = [n_kinds](auto member) {
    const FieldUse first = KindUse<T, K>{static_cast<K>(0)}(member);
    for (std::size_t i = 1; i < n_kinds; ++i) {
      if (KindUse<T, K>{static_cast<K>(i)}(member) != first) return false;
    }
    return true;
  };
  auto is_kind = [kind](auto member) {
    if constexpr (std::is_same_v<decltype(member), K T::*>) {
      return member == kind;
    } else {
      return false;
    }
  };
  read_fields(
      j, path, out, KindUse<T, K>{static_cast<K>(0)},
      [&](auto m) { return !is_kind(m) && same_for_every_kind(m); }, e);
  std::string name;
  if (!get_string(j, path, kind_name, name, e, true)) return;
  if (!parse_enum(name, out.*kind)) {
    e.add(child(path, kind_name),
          "= \"" + name + "\" is not " + noun + " (" + join(names_of(K{})) + ")");
    return;
  }
  const KindUse<T, K> use{out.*kind};
  check_keys(j, path, allowed_keys<T>(use), e, "a '" + name + "' " + article_noun);
  read_fields(
      j, path, out, use, [&](auto m) { return !is_kind(m) && !same_for_every_kind(m); }, e);
}

// The fields of `v` in use, as a JSON object.
template <typename T, typename Use>
json write_fields(const T& v, const Use& use) {
  json o = json::object();
  T::visit_fields([&](const char* name, auto member, const char*, const char*) {
    if (use(member) != FieldUse::kUnused) o[name] = field_json(v.*member);
  });
  return o;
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
  std::vector<std::string> top = {"schema", "name", "description", "note"};
  Scenario::visit_sections([&](const char* name, auto, const char*) { top.emplace_back(name); });
  top.emplace_back("phases");
  top.emplace_back("events");
  check_keys(j, "", top, e);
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
  Scenario::visit_sections([&](const char* name, auto member, const char*) {
    if (const json* sec = get_object(j, "", name, e)) read_section(*sec, name, s.*member, e);
  });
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
        read_kinded((*ph)[i], "phases[" + std::to_string(i) + "]", p, &Phase::kind, "kind",
                    "a phase kind", "phase", e);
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
        read_kinded((*ev)[i], "events[" + std::to_string(i) + "]", o, &OperatorEvent::action,
                    "action", "an operator action", "event", e);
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

std::string csv_columns_markdown() {
  std::string out =
      "# CSV log columns\n\n"
      "<!-- Generated by csv_columns_markdown() (src/scenario_io.cpp) from the column lists; "
      "tests/test_scenarios.cpp checks it (DUALMOTOR_UPDATE_DOCS=1 rewrites it). -->\n\n"
      "Every scenario run's log (`--out` of the CLI, `write_csv()`, `run_scenario()` in "
      "Python) has one row per control period and these columns, in this order: first the "
      "recorder's own (`visit_recorder_columns()` in `include/dualmotor/sim/recorder.hpp`), then "
      "the scenario runner's (`visit_runner_columns()` in `include/dualmotor/sim/runner.hpp`). "
      "Each list gives a column's name, unit, meaning and the expression that fills it, so the "
      "header and the values come from the same entry. \"(truth)\" columns come from the "
      "simulated plant and are NaN on hardware; the others are what the controller measured, "
      "commanded or computed. Values are written with 17 significant digits.\n\n"
      "| # | column | unit | meaning |\n|---|---|---|---|\n";
  auto row = [&out](std::size_t col, const char* name, const char* unit, const char* doc) {
    out += "| " + std::to_string(col) + " | `" + name + "` | " + unit + " | " + doc + " |\n";
  };
  visit_recorder_columns<double>([&](std::size_t col, const char* name, const char* unit,
                                     const char* doc, const auto&) { row(col, name, unit, doc); });
  visit_runner_columns<double>([&](std::size_t col, const char* name, const char* unit,
                                   const char* doc,
                                   const auto&) { row(kColFixedCount + col, name, unit, doc); });
  return out;
}

std::string scenario_to_json(const Scenario& s) {
  json j;
  j["schema"] = "dualmotor.scenario/1";
  j["name"] = std::string(s.name.data());
  j["description"] = std::string(s.description.data());
  Scenario::visit_sections([&](const char* name, auto member, const char*) {
    j[name] = write_fields(s.*member, AllOptional{});
  });
  json phases = json::array();
  for (std::size_t i = 0; i < s.phase_count; ++i) {
    const Phase& p = s.phases[i];
    phases.push_back(write_fields(p, KindUse<Phase, PhaseKind>{p.kind}));
  }
  j["phases"] = phases;
  json events = json::array();
  for (std::size_t i = 0; i < s.event_count; ++i) {
    const OperatorEvent& ev = s.events[i];
    events.push_back(write_fields(ev, KindUse<OperatorEvent, OperatorAction>{ev.action}));
  }
  j["events"] = events;
  return j.dump(2) + "\n";
}

}  // namespace dualmotor::sim
