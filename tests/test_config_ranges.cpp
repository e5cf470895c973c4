// SPDX-License-Identifier: MIT
// Class-wide property tests of the configuration ranges (issue 13, "values whose derived
// quantities overflow or disable a guard"). Every field of LiftConfig and SimConfig is reached
// through its field list (visit_fields), so a new field is covered the day it is added: driven
// to absurd magnitudes, NaN, infinities, negative values and out-of-range enumerations, each
// configuration must be refused with an issue naming that field, or else its derived model must
// stay finite and every guard of the safety monitor must still fire. The same guard check then
// runs at both ends of every field's reported valid range (taken from the refusal's issue), so
// that the ranges themselves cannot admit a value that switches a guard off.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/core/fields.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor/sim/simulated_actuator.hpp"

using dualmotor::FaultCause;
using dualmotor::has_fields_v;
using dualmotor::LiftConfig;
using dualmotor::LiftController;
using dualmotor::LiftModel;
using dualmotor::Measurements;
using dualmotor::Mode;
using dualmotor::OperatorInput;
using dualmotor::Tick;
using dualmotor::Validation;

namespace {

// Calls f(path, member&) for every leaf field of `obj`, depth first, in field-list order.
template <typename T, typename F>
void for_each_leaf(T& obj, const std::string& prefix, F& f) {
  T::visit_fields([&](const char* name, auto mp, const char*, const char*) {
    auto& m = obj.*mp;
    using M = std::decay_t<decltype(m)>;
    if constexpr (has_fields_v<M>) {
      for_each_leaf(m, prefix + name + ".", f);
    } else {
      f(prefix + name, m);
    }
  });
}

// Number of leaf fields.
template <typename T>
int leaf_count() {
  T x{};
  int n = 0;
  auto f = [&n](const std::string&, auto&) { ++n; };
  for_each_leaf(x, "", f);
  return n;
}

// Sets leaf `k` of `obj` with set(path, member&); returns that leaf's path.
template <typename T, typename Set>
std::string set_leaf(T& obj, int k, Set&& set) {
  int i = 0;
  std::string path;
  auto f = [&](const std::string& p, auto& m) {
    if (i++ == k) {
      path = p;
      set(m);
    }
  };
  for_each_leaf(obj, "", f);
  return path;
}

// The leaf name: the last component of a path ("actuator.em1.inertia" -> "inertia").
std::string leaf_name(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}

// True when some issue names the leaf: its field is the leaf's name or ends with ".name".
bool names_field(const Validation& v, const std::string& path) {
  const std::string leaf = leaf_name(path);
  for (const dualmotor::Issue& i : v) {
    const std::string f = i.field;
    if (f == leaf || (f.size() > leaf.size() &&
                      f.compare(f.size() - leaf.size() - 1, leaf.size() + 1, "." + leaf) == 0)) {
      return true;
    }
  }
  return false;
}

// The issue that names the leaf (nullptr if none).
const dualmotor::Issue* issue_for(const Validation& v, const std::string& path) {
  const std::string leaf = leaf_name(path);
  for (const dualmotor::Issue& i : v) {
    const std::string f = i.field;
    if (f == leaf || (f.size() > leaf.size() &&
                      f.compare(f.size() - leaf.size() - 1, leaf.size() + 1, "." + leaf) == 0)) {
      return &i;
    }
  }
  return nullptr;
}
// A pointer into a temporary Validation would dangle.
const dualmotor::Issue* issue_for(Validation&&, const std::string&) = delete;

template <typename S>
bool finite(S v) {
  return std::isfinite(static_cast<double>(v));
}

// Every number the controller derives from an accepted configuration is finite.
template <typename S>
std::string non_finite_in_model(const LiftModel<S>& md) {
  std::string bad;
  auto chk = [&bad](const char* name, S v) {
    if (!finite(v)) bad += std::string(bad.empty() ? "" : ", ") + name;
  };
  chk("hf_speed", md.hf_speed);
  chk("em1_no_load_speed", md.em1_no_load_speed);
  chk("em1_peak_torque", md.em1_peak_torque);
  chk("em2_peak_torque", md.em2_peak_torque);
  chk("brake_max_torque", md.brake_max_torque);
  chk("g", md.g);
  chk("caps.hf_max_force", md.caps.hf_max_force);
  chk("caps.hf_continuous_force", md.caps.hf_continuous_force);
  chk("caps.hf_loaded_speed", md.caps.hf_loaded_speed);
  chk("caps.hf_no_load_speed", md.caps.hf_no_load_speed);
  chk("caps.hf_reflected_inertia", md.caps.hf_reflected_inertia);
  chk("caps.hs_nominal_force", md.caps.hs_nominal_force);
  chk("caps.hs_peak_force", md.caps.hs_peak_force);
  chk("caps.hs_nominal_speed", md.caps.hs_nominal_speed);
  chk("caps.hs_peak_speed", md.caps.hs_peak_speed);
  chk("caps.hs_reflected_inertia", md.caps.hs_reflected_inertia);
  chk("caps.brake_max_force", md.caps.brake_max_force);
  auto leaf = [&](const std::string& p, auto& m) {
    using M = std::decay_t<decltype(m)>;
    if constexpr (std::is_floating_point_v<M>) {
      if (!finite(m)) bad += (bad.empty() ? "" : ", ") + p;
    }
  };
  auto fsm = md.fsm;
  for_each_leaf(fsm, "fsm.", leaf);
  const auto& a = md.planner;  // ArrestPlannerConfig has no field list: every member by name
  for (const auto& [name, v] : {std::pair<const char*, S>{"planner.r", a.r},
                                {"planner.R2", a.R2},
                                {"planner.brake_torque_max", a.brake_torque_max},
                                {"planner.brake_static_ratio", a.brake_static_ratio},
                                {"planner.brake_gain", a.brake_gain},
                                {"planner.servo_speed", a.servo_speed},
                                {"planner.servo_delay", a.servo_delay},
                                {"planner.clearance_angle", a.clearance_angle},
                                {"planner.em2_peak_torque", a.em2_peak_torque},
                                {"planner.moving_mass", a.moving_mass},
                                {"planner.mass_margin", a.mass_margin},
                                {"planner.budget", a.budget},
                                {"planner.distance_margin", a.distance_margin},
                                {"planner.a_min", a.a_min},
                                {"planner.a_preferred", a.a_preferred},
                                {"planner.a_tolerable", a.a_tolerable},
                                {"planner.a_absolute", a.a_absolute},
                                {"planner.g", a.g}}) {
    chk(name, v);
  }
  return bad;
}

// A healthy 250 Hz stream: still, 300 N on the strap, every stamp fresh.
template <typename S>
Measurements<S> healthy(Tick t) {
  Measurements<S> m;
  m.time = t;
  m.encoder_stamp = t;
  m.force = S(300);
  m.force_stamp = t - 2000;
  return m;
}

// Runs `lc` on a healthy stream for 25 periods, then on `bad` measurements (built from the
// healthy one of each period) for up to `periods`; returns the latched cause.
template <typename S, typename Bad>
FaultCause fault_after(const LiftConfig<S>& cfg, Bad&& bad, int periods) {
  LiftController<S> lc(cfg);
  Tick t = 1000000;
  for (int k = 0; k < 25; ++k) {
    t += 4000;
    lc.step(healthy<S>(t), OperatorInput<S>{}, S(0.004));
  }
  for (int k = 0; k < periods; ++k) {
    t += 4000;
    Measurements<S> m = healthy<S>(t);
    bad(m, t, k);
    lc.step(m, OperatorInput<S>{}, S(0.004));
    if (lc.status().mode == Mode::kFault) return lc.status().fault.cause;
  }
  return FaultCause::kNone;
}

// Every guard of the safety monitor still fires with `cfg` (empty string) or the list of those
// that do not. The guards are driven by values far beyond any limit a valid configuration may
// set, and for at most 5 s of the stream (so a limit of hours is a guard switched off).
template <typename S>
std::string guards_off(const LiftConfig<S>& cfg) {
  std::string off;
  auto expect = [&off](const char* name, FaultCause got) {
    if (got == FaultCause::kNone) off += std::string(off.empty() ? "" : ", ") + name;
  };
  const int n = 1250;  // 5 s
  expect(
      "non-finite force",
      fault_after(
          cfg, [](Measurements<S>& m, Tick, int) { m.force = std::numeric_limits<S>::quiet_NaN(); },
          n));
  expect("EM1 overspeed", fault_after(
                              cfg, [](Measurements<S>& m, Tick, int) { m.w1 = S(1e6); }, n));
  expect("EM2 overspeed", fault_after(
                              cfg, [](Measurements<S>& m, Tick, int) { m.w2 = S(1e6); }, n));
  expect("force high", fault_after(
                           cfg, [](Measurements<S>& m, Tick, int) { m.force = S(1e7); }, n));
  expect("force low", fault_after(
                          cfg, [](Measurements<S>& m, Tick, int) { m.force = S(-1e7); }, n));
  expect("load cell stale",
         fault_after(
             cfg, [](Measurements<S>& m, Tick, int) { m.force_stamp = 1000000; }, n));
  expect("encoder stale",
         fault_after(
             cfg, [](Measurements<S>& m, Tick, int) { m.encoder_stamp = 1000000; }, n));
  expect("clock jump", fault_after(
                           cfg,
                           [](Measurements<S>& m, Tick t, int) {
                             m.time = t + 3600000000LL;  // one hour ahead
                             m.encoder_stamp = m.time;
                             m.force_stamp = m.time - 2000;
                           },
                           n));
  expect("device fault",
         fault_after(
             cfg, [](Measurements<S>& m, Tick, int) { m.faults = dualmotor::kFaultEm2Driver; }, n));
  return off;
}

// The absurd values every floating-point field is driven to.
template <typename S>
std::vector<S> absurd_values() {
  const S big = std::numeric_limits<S>::max();
  return {std::numeric_limits<S>::quiet_NaN(),
          std::numeric_limits<S>::infinity(),
          -std::numeric_limits<S>::infinity(),
          big,
          -big,
          S(1e30),
          S(-1e30),
          S(1e15),
          S(-1e15),
          S(-1)};
}

}  // namespace

TEMPLATE_TEST_CASE(
    "every LiftConfig field: absurd values are refused naming the field, or the "
    "model stays finite and every guard fires",
    "[config][ranges]", float, double) {
  using S = TestType;
  const LiftConfig<S> base = LiftConfig<S>::prototype();
  REQUIRE(base.validate().ok());
  REQUIRE(guards_off(base).empty());
  const int n = leaf_count<LiftConfig<S>>();
  CHECK(n > 100);  // the list is complete (about 150 leaves today)
  int refused = 0;
  int accepted = 0;
  for (int k = 0; k < n; ++k) {
    // Floating-point fields: absurd magnitudes, non-finite and negative values.
    for (const S value : absurd_values<S>()) {
      LiftConfig<S> c = base;
      bool is_float = false;
      const std::string path = set_leaf(c, k, [&](auto& m) {
        using M = std::decay_t<decltype(m)>;
        if constexpr (std::is_floating_point_v<M>) {
          m = value;
          is_float = true;
        }
      });
      if (!is_float) break;
      const Validation v = c.validate();
      INFO("lift." << path << " = " << value);
      if (!v.ok()) {
        ++refused;
        CHECK(names_field(v, path));
        continue;
      }
      ++accepted;
      const LiftModel<S> md = LiftModel<S>::derive(c);
      CHECK(non_finite_in_model(md) == "");
      CHECK(guards_off(c) == "");
    }
    // Integer and enumeration fields: the ends of their types and out-of-range raw values.
    for (const long long raw : {-1LL, 200LL, 1000000000LL, -1000000000LL}) {
      LiftConfig<S> c = base;
      bool is_int = false;
      const std::string path = set_leaf(c, k, [&](auto& m) {
        using M = std::decay_t<decltype(m)>;
        if constexpr (std::is_enum_v<M>) {
          using U = std::underlying_type_t<M>;
          m = static_cast<M>(static_cast<U>(raw & 0xFF));
          is_int = raw == 200LL;  // an 8-bit enumeration: 200 is outside every declared set
        } else if constexpr (std::is_integral_v<M> && !std::is_same_v<M, bool>) {
          m = static_cast<M>(raw);
          is_int = true;
        }
      });
      if (!is_int) continue;
      const Validation v = c.validate();
      INFO("lift." << path << " = " << raw);
      if (!v.ok()) {
        ++refused;
        CHECK(names_field(v, path));
        continue;
      }
      ++accepted;
      CHECK(non_finite_in_model(LiftModel<S>::derive(c)) == "");
      CHECK(guards_off(c) == "");
    }
  }
  CHECK(refused > 5 * n);
}

TEMPLATE_TEST_CASE(
    "every LiftConfig field at both ends of its valid range keeps the model "
    "finite and every guard active",
    "[config][ranges]", float, double) {
  using S = TestType;
  const LiftConfig<S> base = LiftConfig<S>::prototype();
  const int n = leaf_count<LiftConfig<S>>();
  int ends = 0;
  for (int k = 0; k < n; ++k) {
    for (const S probe : {std::numeric_limits<S>::max(), -std::numeric_limits<S>::max()}) {
      LiftConfig<S> c = base;
      bool is_float = false;
      const std::string path = set_leaf(c, k, [&](auto& m) {
        using M = std::decay_t<decltype(m)>;
        if constexpr (std::is_floating_point_v<M>) {
          m = probe;
          is_float = true;
        }
      });
      if (!is_float) break;
      const Validation issues = c.validate();  // kept: `is` points into it
      const dualmotor::Issue* is = issue_for(issues, path);
      if (is == nullptr) continue;  // checked by the test above
      // The end of the range on the probe's side; an open end is approached from inside.
      double end = probe > 0 ? is->hi : is->lo;
      const bool open = probe > 0 ? is->hi_open : is->lo_open;
      INFO("lift." << path << ": range end " << end << (open ? " (open)" : ""));
      CHECK(std::isfinite(end));  // every field has a finite range on both sides
      if (!std::isfinite(end)) continue;
      if (open) end = probe > 0 ? std::nextafter(end, -1e300) : std::nextafter(end, 1e300);
      LiftConfig<S> e = base;
      set_leaf(e, k, [&](auto& m) {
        using M = std::decay_t<decltype(m)>;
        if constexpr (std::is_floating_point_v<M>) m = static_cast<M>(end);
      });
      const Validation v = e.validate();
      if (!v.ok()) continue;  // a cross-field constraint binds first (the range is a bound)
      ++ends;
      CHECK(non_finite_in_model(LiftModel<S>::derive(e)) == "");
      CHECK(guards_off(e) == "");
    }
  }
  CHECK(ends > n / 2);
}

TEST_CASE("every SimConfig field: absurd values are refused naming the field", "[config][ranges]") {
  using dualmotor::sim::SimConfig;
  const SimConfig base = dualmotor::sim::prototype_sim_config();
  const int n = leaf_count<SimConfig>();
  CHECK(n > 40);
  auto robot_ok = [](const Validation& v) {
    // A SimConfig carries no trajectory of its own (a scenario brings it).
    for (const dualmotor::Issue& i : v) {
      if (std::string(i.field) != "trajectory.size") return false;
    }
    return v.dropped() == 0;
  };
  REQUIRE(robot_ok(base.validate()));
  for (int k = 0; k < n; ++k) {
    for (const double value : absurd_values<double>()) {
      if (value == -1.0) continue;  // a sign may be meaningful (offsets, heights)
      SimConfig c = base;
      bool no_fall = false;  // patient.fall_time = inf is the documented "no fall"
      bool is_float = false;
      const std::string path = set_leaf(c, k, [&](auto& m) {
        using M = std::decay_t<decltype(m)>;
        if constexpr (std::is_floating_point_v<M>) {
          m = static_cast<M>(value);
          is_float = true;
        }
      });
      if (!is_float) break;
      no_fall = path == "plant.patient.fall_time" && value > 0 && std::isinf(value);
      if (no_fall) continue;
      INFO("sim." << path << " = " << value);
      const Validation v = c.validate();
      CHECK_FALSE(robot_ok(v));
      if (!robot_ok(v)) CHECK(names_field(v, path));
    }
  }
}
