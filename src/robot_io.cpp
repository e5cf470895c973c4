// SPDX-License-Identifier: MIT
// Robot description files (nlohmann-json) driven by the structs' field lists: errors name the
// JSON path and the valid range; unknown and duplicate keys and out-of-range numbers are errors.
#include "dualmotor_sim/robot_io.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "dualmotor/control/config_checksum.hpp"
#include "dualmotor/core/fields.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "json_limits.hpp"

namespace dualmotor::sim {

namespace {

using json = nlohmann::ordered_json;

constexpr const char* kSchema = "dualmotor.robot/1";

struct Errors {
  std::vector<std::string> lines;
  void add(const std::string& path, const std::string& what) { lines.push_back(path + " " + what); }
};

std::string child(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string type_name(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

// ---- enum names (readable files) ----
template <typename E>
struct EnumEntry {
  E value;
  const char* name;
};

template <typename E>
struct EnumTable;

template <>
struct EnumTable<ForceAlgorithm> {
  static std::vector<EnumEntry<ForceAlgorithm>> entries() {
    std::vector<EnumEntry<ForceAlgorithm>> out;
    for (const AlgorithmName& n : kAlgorithmNames) out.push_back({n.algorithm, n.name});
    return out;
  }
};
template <>
struct EnumTable<FallDetectorKind> {
  static std::vector<EnumEntry<FallDetectorKind>> entries() {
    return {{FallDetectorKind::kPaperSpeed, "paper_speed"},
            {FallDetectorKind::kPredictive, "predictive"}};
  }
};
template <>
struct EnumTable<ForceFeedback> {
  static std::vector<EnumEntry<ForceFeedback>> entries() {
    return {
        {ForceFeedback::kNone, "none"}, {ForceFeedback::kPid, "pid"}, {ForceFeedback::kDob, "dob"}};
  }
};
template <>
struct EnumTable<AntiWindup> {
  static std::vector<EnumEntry<AntiWindup>> entries() {
    return {{AntiWindup::kNone, "none"},
            {AntiWindup::kClamping, "clamping"},
            {AntiWindup::kBackCalculation, "back_calculation"}};
  }
};
template <>
struct EnumTable<ArrestLaw> {
  static std::vector<EnumEntry<ArrestLaw>> entries() {
    return {{ArrestLaw::kPaper, "paper"}, {ArrestLaw::kPlanner, "planner"}};
  }
};
template <>
struct EnumTable<PatientMode> {
  static std::vector<EnumEntry<PatientMode>> entries() {
    return {{PatientMode::kImposed, "imposed"}, {PatientMode::kFree, "free"}};
  }
};

template <typename E>
std::string enum_name(E v) {
  for (const auto& e : EnumTable<E>::entries()) {
    if (e.value == v) return e.name;
  }
  return std::to_string(static_cast<long long>(v));
}

// ---- reading ----
void read_number(const json& j, const std::string& path, double& out, const char* unit, Errors& e) {
  if (j.is_number()) {
    out = j.get<double>();
    return;
  }
  if (j.is_string()) {  // the only way to write a non-finite value (e.g. "no fall": inf)
    const std::string s = j.get<std::string>();
    if (s == "inf" || s == "-inf") {
      out = (s == "inf" ? 1.0 : -1.0) * std::numeric_limits<double>::infinity();
      return;
    }
  }
  e.add(path,
        std::string("must be a number [") + unit + "] (or \"inf\", \"-inf\"), got " + type_name(j));
}

template <typename I>
void read_integer(const json& j, const std::string& path, I& out, Errors& e) {
  const double lo = static_cast<double>(std::numeric_limits<I>::min());
  const double hi = static_cast<double>(std::numeric_limits<I>::max());
  char range[96];
  std::snprintf(range, sizeof range, "[%.0f, %.0f]", lo, hi);
  if (j.is_number_unsigned()) {
    const auto u = j.get<std::uint64_t>();
    if (static_cast<double>(u) > hi) {
      e.add(path, "= " + std::to_string(u) + " is outside the valid range " + range);
      return;
    }
    out = static_cast<I>(u);
    return;
  }
  if (j.is_number_integer()) {
    const auto s = j.get<std::int64_t>();
    if (static_cast<double>(s) < lo || static_cast<double>(s) > hi) {
      e.add(path, "= " + std::to_string(s) + " is outside the valid range " + range);
      return;
    }
    out = static_cast<I>(s);
    return;
  }
  e.add(path, std::string("must be an integer in ") + range + ", got " + type_name(j));
}

template <typename E>
void read_enum(const json& j, const std::string& path, E& out, Errors& e) {
  std::string known;
  for (const auto& x : EnumTable<E>::entries()) {
    known += (known.empty() ? "\"" : ", \"") + std::string(x.name) + "\"";
    if (j.is_string() && j.get<std::string>() == x.name) {
      out = x.value;
      return;
    }
  }
  if (j.is_string()) {
    e.add(path, "= \"" + j.get<std::string>() + "\" is not one of " + known);
  } else {
    e.add(path, "must be one of " + known + ", got " + type_name(j));
  }
}

template <typename T>
void read_struct(const json& j, const std::string& path, T& out, Errors& e);

template <typename M>
void read_value(const json& j, const std::string& path, M& out, const char* unit, Errors& e) {
  if constexpr (has_fields_v<M>) {
    read_struct(j, path, out, e);
  } else if constexpr (std::is_enum_v<M>) {
    read_enum(j, path, out, e);
  } else if constexpr (std::is_same_v<M, bool>) {
    if (j.is_boolean()) {
      out = j.get<bool>();
    } else {
      e.add(path, "must be true or false, got " + type_name(j));
    }
  } else if constexpr (std::is_integral_v<M>) {
    read_integer(j, path, out, e);
  } else {
    static_assert(std::is_same_v<M, double>, "field type without a JSON reader");
    read_number(j, path, out, unit, e);
  }
}

template <typename T>
void read_struct(const json& j, const std::string& path, T& out, Errors& e) {
  if (!j.is_object()) {
    e.add(path, "must be an object, got " + type_name(j));
    return;
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = it.key() == "note";  // a comment, any object may have one
    T::visit_fields([&](const char* name, auto, const char*, const char*) {
      known = known || it.key() == name;
    });
    if (!known) {
      std::string names;
      T::visit_fields([&](const char* name, auto, const char*, const char*) {
        names += (names.empty() ? "" : ", ") + std::string(name);
      });
      e.add(child(path, it.key()), "is not a field of " + (path.empty() ? "a robot" : path) +
                                       " (fields: " + names + ", note)");
    } else if (it.key() == "note" && !it->is_string()) {
      e.add(child(path, "note"), "must be a string, got " + type_name(*it));
    }
  }
  T::visit_fields([&](const char* name, auto mp, const char* unit, const char*) {
    const auto it = j.find(name);
    if (it != j.end()) read_value(*it, child(path, name), out.*mp, unit, e);
  });
}

// ---- writing ----
template <typename M>
bool same_value(const M& a, const M& b) {
  if constexpr (std::is_same_v<M, double>) {
    return std::memcmp(&a, &b, sizeof a) == 0;
  } else {
    return a == b;
  }
}

template <typename T>
json write_struct(const T& x, const T* ref);

template <typename M>
json write_value(const M& v) {
  if constexpr (std::is_enum_v<M>) {
    return enum_name(v);
  } else if constexpr (std::is_same_v<M, double>) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    return v;  // NaN never validates; nlohmann writes null, which reads back as an error
  } else {
    return v;
  }
}

template <typename T>
json write_struct(const T& x, const T* ref) {
  json o = json::object();
  T::visit_fields([&](const char* name, auto mp, const char*, const char*) {
    const auto& v = x.*mp;
    using M = std::decay_t<decltype(v)>;
    if constexpr (has_fields_v<M>) {
      json sub = write_struct(v, ref != nullptr ? &(ref->*mp) : nullptr);
      if (ref == nullptr || !sub.empty()) o[name] = std::move(sub);
    } else {
      if (ref != nullptr && same_value(v, ref->*mp)) return;
      o[name] = write_value(v);
    }
  });
  return o;
}

// ---- comparing ----
template <typename T>
bool same_struct(const T& a, const T& b, const std::string& path, std::string* diff) {
  bool same = true;
  T::visit_fields([&](const char* name, auto mp, const char*, const char*) {
    if (!same) return;
    using M = std::decay_t<decltype(a.*mp)>;
    if constexpr (has_fields_v<M>) {
      same = same_struct(a.*mp, b.*mp, child(path, name), diff);
    } else if (!same_value(a.*mp, b.*mp)) {
      same = false;
      if (diff != nullptr) *diff = child(path, name);
    }
  });
  return same;
}

// Validation issues with their sections renamed to JSON paths.
void add_issues(const Validation& v, const std::vector<std::pair<std::string, std::string>>& map,
                Errors& e) {
  for (const Issue& i : v) {
    std::string sec = i.section != nullptr ? i.section : "";
    // A robot carries no trajectory (the scenario brings it): not a robot file's problem.
    if (sec == "plant" && std::strcmp(i.field, "trajectory.size") == 0) continue;
    for (const auto& [from, to] : map) {
      if (sec == from || sec.rfind(from + ".", 0) == 0) {
        sec = to + sec.substr(from.size());
        break;
      }
    }
    Issue j = i;
    j.section = sec.c_str();
    char buf[512];
    j.format(buf, sizeof buf);
    e.lines.emplace_back(buf);
  }
  if (v.dropped() > 0) e.lines.push_back("... and " + std::to_string(v.dropped()) + " more");
}

std::string prefix_lines(const std::string& origin, const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += (s.empty() ? "" : "\n") + origin + ": " + l;
  return s;
}

std::string where(const std::string& text, std::size_t byte) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

// ---- the checksum ----
// "0x" + 8 hex digits (either case) -> `out`.
bool read_checksum(const json& j, std::uint32_t& out) {
  if (!j.is_string()) return false;
  const std::string s = j.get<std::string>();
  if (s.size() != 10 || s[0] != '0' || (s[1] != 'x' && s[1] != 'X')) return false;
  std::uint32_t v = 0;
  for (std::size_t i = 2; i < s.size(); ++i) {
    const char c = s[i];
    std::uint32_t d = 0;
    if (c >= '0' && c <= '9') {
      d = static_cast<std::uint32_t>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      d = static_cast<std::uint32_t>(c - 'a' + 10);
    } else if (c >= 'A' && c <= 'F') {
      d = static_cast<std::uint32_t>(c - 'A' + 10);
    } else {
      return false;
    }
    v = (v << 4) | d;
  }
  out = v;
  return true;
}

// Where the top-level object's `checksum` value and closing brace are in (valid JSON) `text`.
struct TopLevel {
  std::size_t value_begin = std::string::npos;  // first byte of the checksum's value
  std::size_t value_end = std::string::npos;    // one past its last byte
  std::size_t close = std::string::npos;        // the top-level object's '}'
};

TopLevel scan_top_level(const std::string& text) {
  TopLevel t;
  int depth = 0;
  std::string last;  // the last string closed at depth 1 (before a ':' at depth 1: its key)
  std::size_t start = 0;
  bool in_string = false;
  auto is_ws = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
        if (depth == 1) last = text.substr(start + 1, i - start - 1);
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      start = i;
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      --depth;
      if (depth == 0 && c == '}') t.close = i;
    } else if (c == ':' && depth == 1 && last == "checksum" && t.value_begin == std::string::npos) {
      std::size_t b = i + 1;
      while (b < text.size() && is_ws(text[b])) ++b;
      std::size_t e = b;
      if (e < text.size() && text[e] == '"') {
        for (++e; e < text.size() && text[e] != '"'; ++e) {
          if (text[e] == '\\') ++e;
        }
        ++e;
      } else {
        while (e < text.size() && !is_ws(text[e]) && text[e] != ',' && text[e] != '}' &&
               text[e] != ']')
          ++e;
      }
      t.value_begin = b;
      t.value_end = e < text.size() ? e : text.size();
    }
  }
  return t;
}

// ---- the parameter table ----
template <typename M>
std::string cell(const M& v) {
  if constexpr (std::is_enum_v<M>) {
    return "`" + enum_name(v) + "`";
  } else if constexpr (std::is_same_v<M, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_integral_v<M>) {
    return std::to_string(v);
  } else {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
  }
}

template <typename T>
void table(const std::vector<const T*>& xs, const std::string& path, const std::string& title,
           std::string& out) {
  std::string rows;
  std::vector<std::pair<std::string, std::function<void(std::string&)>>> subs;
  T::visit_fields([&](const char* name, auto mp, const char* unit, const char* doc) {
    using M = std::decay_t<decltype(xs[0]->*mp)>;
    if constexpr (has_fields_v<M>) {
      std::vector<const M*> ys;
      for (const T* x : xs) ys.push_back(&(x->*mp));
      const std::string p = child(path, name);
      const std::string d = doc;
      subs.emplace_back(p, [ys, p, d](std::string& o) { table(ys, p, d, o); });
      rows += "| `" + std::string(name) + "` | |";
      for (std::size_t i = 0; i < xs.size(); ++i) rows += " |";
      rows += " " + d + " (below: `" + p + "`) |\n";
    } else {
      std::string r = "| `" + std::string(name) + "` | " + unit + " |";
      for (const T* x : xs) r += " " + cell(x->*mp) + " |";
      std::string d;
      for (const char* c = doc; *c != '\0'; ++c)
        d += *c == '|' ? std::string("\\|") : std::string(1, *c);
      rows += r + " " + d + " |\n";
    }
  });
  out += "\n### `" + path + "`\n\n" + title + "\n\n";
  out += "| field | unit |";
  std::string sep = "|---|---|";
  for (std::size_t i = 0; i < xs.size(); ++i) {
    out += " value " + std::to_string(i + 1) + " |";
    sep += "---|";
  }
  out += " description |\n" + sep + "---|\n";
  out += rows;
  for (auto& s : subs) s.second(out);
}

}  // namespace

std::string parameters_markdown(const std::vector<const Robot*>& robots) {
  std::string out =
      "<!-- SPDX-License-Identifier: MIT -->\n"
      "# Robot parameters\n\n"
      "Generated from the structs' field lists (`visit_fields`, "
      "include/dualmotor/core/fields.hpp) by `dualmotor parameters`; "
      "tests/test_robot_params.cpp fails when this file is out of date "
      "(regenerate: `dualmotor parameters --robot robots/alt_333_16.json > docs/parameters.md`)."
      " Each table is one object of a robot file (docs/robots.md); the value columns are:\n\n";
  for (std::size_t i = 0; i < robots.size(); ++i) {
    out += std::to_string(i + 1) + ". `" + robots[i]->name + "`\n";
  }
  out += "\nSI units throughout; `-` = dimensionless. Enumerations are written by name.\n";
  std::vector<const LiftConfig<double>*> lifts;
  std::vector<const SimConfig*> sims;
  for (const Robot* r : robots) {
    lifts.push_back(&r->lift);
    sims.push_back(&r->sim);
  }
  out += "\n## lift: the controller's view (LiftConfig)\n";
  table(lifts, "lift", "What a person tunes for one robot.", out);
  out += "\n## sim: the simulated plant's true mechanics (SimConfig)\n";
  table(sims, "sim", "The plant and its sensors.", out);
  return out;
}

Robot prototype_robot() { return Robot{}; }

std::uint32_t robot_checksum(const Robot& r) { return config_checksum(r.lift); }

std::string checksum_text(std::uint32_t c) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", static_cast<unsigned>(c));
  return buf;
}

RobotLoad parse_robot(const std::string& text, const std::string& origin, bool check,
                      ChecksumRule rule) {
  RobotLoad r;
  const std::string limits = detail::json_limits_error(text);
  if (!limits.empty()) {
    r.error = origin + ": " + limits;
    return r;
  }
  // The parser callback keeps the current key path (for messages) and finds duplicate keys.
  std::vector<std::string> path;
  std::vector<std::set<std::string>> keys;
  Errors dup;
  auto join = [&path]() {
    std::string s;
    for (const auto& k : path) s = child(s, k);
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
        dup.add(join(), "appears twice (duplicate keys are not allowed)");
      }
    }
    return true;
  };
  json j;
  try {
    j = json::parse(text, cb);
  } catch (const json::exception& ex) {
    std::string msg = ex.what();
    const auto p = msg.find("] ");
    if (p != std::string::npos) msg = msg.substr(p + 2);
    const std::string at = path.empty() ? "" : " (after " + join() + ")";
    if (ex.id == 406) {
      r.error = origin + ": " + (path.empty() ? std::string("a value") : join()) +
                " is outside the double range [-1.79769e+308, 1.79769e+308]: " + msg;
    } else if (const auto* pe = dynamic_cast<const json::parse_error*>(&ex)) {
      r.error = origin + ": invalid JSON at " + where(text, pe->byte > 0 ? pe->byte - 1 : 0) + at +
                ": " + msg;
    } else {
      r.error = origin + ": invalid JSON" + at + ": " + msg;
    }
    return r;
  }
  if (!dup.lines.empty()) {
    r.error = prefix_lines(origin, dup.lines);
    return r;
  }
  if (!j.is_object()) {
    r.error = origin + ": a robot file must be a JSON object, got " + type_name(j);
    return r;
  }
  Errors e;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k != "schema" && k != "name" && k != "notes" && k != "lift" && k != "sim" &&
        k != "checksum") {
      e.add(k, "is not a field of a robot (fields: schema, name, notes, lift, sim, checksum)");
    }
  }
  const auto ck = j.find("checksum");
  if (ck != j.end()) {
    if (read_checksum(*ck, r.stamp)) {
      r.stamped = true;
    } else if (rule != ChecksumRule::kIgnore) {
      e.add("checksum",
            "must be a string \"0x\" + 8 hex digits (the CRC-32 of lift), got " +
                (ck->is_string() ? "\"" + ck->get<std::string>() + "\"" : type_name(*ck)));
    }
  }
  Robot& rb = r.robot;
  const auto sc = j.find("schema");
  if (sc == j.end() || !sc->is_string() || sc->get<std::string>() != kSchema) {
    e.add("schema", std::string("must be \"") + kSchema + "\"");
  }
  const auto nm = j.find("name");
  if (nm == j.end() || !nm->is_string() || nm->get<std::string>().empty()) {
    e.add("name", "is required (a non-empty string)");
  } else {
    rb.name = nm->get<std::string>();
  }
  rb.notes.clear();
  const auto nt = j.find("notes");
  if (nt != j.end()) {
    if (nt->is_string()) {
      rb.notes = nt->get<std::string>();
    } else if (nt->is_array()) {
      for (std::size_t i = 0; i < nt->size(); ++i) {
        if (!(*nt)[i].is_string()) {
          e.add("notes[" + std::to_string(i) + "]", "must be a string");
        } else {
          rb.notes += (i > 0 ? "\n" : "") + (*nt)[i].get<std::string>();
        }
      }
    } else {
      e.add("notes", "must be a string or an array of strings, got " + type_name(*nt));
    }
  }
  // lift: the actuator and the preset first, then every other field over for_actuator().
  const auto lf = j.find("lift");
  if (lf == j.end() || !lf->is_object()) {
    e.add("lift", lf == j.end() ? "is required" : "must be an object, got " + type_name(*lf));
  } else {
    ActuatorParams<double> act = prototype_params<double>();
    ForceAlgorithm alg = ForceAlgorithm::kDob;
    const auto ja = lf->find("actuator");
    if (ja == lf->end()) {
      e.add("lift.actuator", "is required");
    } else {
      read_struct(*ja, "lift.actuator", act, e);
    }
    const auto jg = lf->find("algorithm");
    if (jg != lf->end()) read_enum(*jg, "lift.algorithm", alg, e);
    rb.lift = LiftConfig<double>::for_actuator(act, alg);
    read_struct(*lf, "lift", rb.lift, e);
  }
  // sim: the plant's actuator defaults to the controller's.
  const auto sm = j.find("sim");
  rb.sim = SimConfig{};
  rb.sim.plant.actuator = rb.lift.actuator;
  if (sm == j.end()) {
    e.add("sim", "is required");
  } else {
    read_struct(*sm, "sim", rb.sim, e);
  }
  if (!e.lines.empty()) {
    r.error = prefix_lines(origin, e.lines);
    return r;
  }
  r.checksum = robot_checksum(rb);
  if (!check) {
    r.ok = true;
    return r;
  }
  add_issues(rb.lift.validate(),
             {{"lift.force_control", "lift.force"},
              {"force_control", "lift.force"},
              {"actuator", "lift.actuator"}},
             e);
  add_issues(rb.sim.validate(), {{"actuator", "sim.plant.actuator"}, {"plant", "sim.plant"}}, e);
  const std::string restamp = "dualmotor robot --stamp " + origin;
  if (rule != ChecksumRule::kIgnore && r.stamped && r.stamp != r.checksum) {
    e.add("checksum",
          "= \"" + checksum_text(r.stamp) + "\" (found in the file) but expected \"" +
              checksum_text(r.checksum) +
              "\" (the CRC-32 of the lift configuration as loaded): lift was edited or "
              "corrupted after it was stamped; after an intentional edit re-stamp it: " +
              restamp);
  } else if (rule != ChecksumRule::kIgnore && !r.stamped) {
    if (rule == ChecksumRule::kRequire) {
      e.add("checksum",
            "is missing (expected \"" + checksum_text(r.checksum) +
                "\", the CRC-32 of the lift configuration): an unstamped robot is refused; "
                "stamp it: " +
                restamp);
    } else {
      r.warning = origin + ": checksum is missing (the CRC-32 of its lift configuration is \"" +
                  checksum_text(r.checksum) +
                  "\"): accepted unverified as requested; stamp it: " + restamp;
    }
  }
  if (!e.lines.empty()) {
    r.error = prefix_lines(origin, e.lines);
    return r;
  }
  r.ok = true;
  return r;
}

RobotLoad load_robot_file(const std::string& path, ChecksumRule rule) {
  std::string text;
  const std::string err = detail::read_json_file(path, "robot", text);
  if (!err.empty()) {
    RobotLoad r;
    r.error = err;
    return r;
  }
  return parse_robot(text, path, true, rule);
}

RobotStamp stamp_robot_text(const std::string& text, const std::string& origin) {
  RobotStamp s;
  const RobotLoad l = parse_robot(text, origin, true, ChecksumRule::kIgnore);
  if (!l.ok) {
    s.error = l.error + "\n" + origin + ": not stamped (only a robot that loads is stamped)";
    return s;
  }
  const std::string value = "\"" + checksum_text(l.checksum) + "\"";
  const TopLevel t = scan_top_level(text);
  s.text = text;
  if (t.value_begin != std::string::npos) {
    s.text.replace(t.value_begin, t.value_end - t.value_begin, value);
  } else if (t.close != std::string::npos) {
    std::size_t p = t.close;
    while (p > 0 && (text[p - 1] == ' ' || text[p - 1] == '\t' || text[p - 1] == '\r' ||
                     text[p - 1] == '\n'))
      --p;
    const bool empty = p > 0 && text[p - 1] == '{';
    s.text.insert(p, std::string(empty ? "" : ",") + "\n  \"checksum\": " + value);
  } else {
    s.error = origin + ": not stamped: the top-level object's end was not found";
    return s;
  }
  const RobotLoad again = parse_robot(s.text, origin);
  if (!again.ok) {  // e.g. a key spelt with escapes: refuse rather than write a broken file
    s.error = again.error + "\n" + origin + ": not stamped (the stamped text does not verify)";
    s.text.clear();
    return s;
  }
  s.checksum = again.checksum;
  s.changed = s.text != text;
  s.ok = true;
  return s;
}

RobotStamp stamp_robot_file(const std::string& path) {
  std::string text;
  const std::string err = detail::read_json_file(path, "robot", text);
  if (!err.empty()) {
    RobotStamp s;
    s.error = err;
    return s;
  }
  RobotStamp s = stamp_robot_text(text, path);
  if (!s.ok || !s.changed) return s;
  const std::string tmp = path + ".stamp.tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << s.text;
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      s.ok = false;
      s.error = tmp + ": cannot write the stamped robot file";
      return s;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    s.ok = false;
    s.error =
        path + ": cannot replace the file with its stamped copy (" + std::strerror(errno) + ")";
    return s;
  }
  return s;
}

std::string robot_to_json(const Robot& r) {
  json j = json::object();
  j["schema"] = kSchema;
  j["name"] = r.name;
  if (!r.notes.empty()) {
    json lines = json::array();
    std::string::size_type a = 0;
    while (true) {
      const auto b = r.notes.find('\n', a);
      lines.push_back(r.notes.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) break;
      a = b + 1;
    }
    j["notes"] = lines;
  }
  j["lift"] = write_struct(r.lift, static_cast<const LiftConfig<double>*>(nullptr));
  json sim = write_struct(r.sim, static_cast<const SimConfig*>(nullptr));
  sim["plant"]["actuator"] = write_struct(r.sim.plant.actuator, &r.lift.actuator);
  j["sim"] = std::move(sim);
  j["checksum"] = checksum_text(robot_checksum(r));
  return j.dump(2) + "\n";
}

bool save_robot_file(const Robot& r, const std::string& path, std::string& error) {
  std::ofstream out(path, std::ios::binary);
  if (!out) {
    error = path + ": cannot open the robot file for writing";
    return false;
  }
  out << robot_to_json(r);
  out.close();
  if (!out) {
    error = path + ": write error";
    return false;
  }
  return true;
}

bool same_robot(const Robot& a, const Robot& b, std::string* difference) {
  if (a.name != b.name) {
    if (difference != nullptr) *difference = "name";
    return false;
  }
  if (a.notes != b.notes) {
    if (difference != nullptr) *difference = "notes";
    return false;
  }
  return same_struct(a.lift, b.lift, "lift", difference) &&
         same_struct(a.sim, b.sim, "sim", difference);
}

}  // namespace dualmotor::sim
