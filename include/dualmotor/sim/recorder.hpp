// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// `Recorder<S>`: every signal of a run in columns, reserved ahead (no allocation while
/// recording). It records what any Actuator gives: the measurements the controller used, the
/// command, the mode, extra controller signals, and the truth channel when the actuator is a
/// simulator (NaN columns otherwise). CSV output is in sim/recorder_io.hpp (non-real-time).

#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "dualmotor/actuator.hpp"

namespace dualmotor::sim {

/// The fixed columns of a Recorder (extra controller signals follow them).
/// @ingroup sim
enum RecorderColumn : std::size_t {
  kColTime = 0,           ///< simulation time (truth), else seconds since the first row [s]
  kColMode,               ///< controller mode, as given by the caller [-]
  kColX0,                 ///< strap position at the drum [m]
  kColV0,                 ///< strap speed [m/s]
  kColW1,                 ///< EM1 speed [rad/s]
  kColW2,                 ///< EM2 speed [rad/s]
  kColEm1Contribution,    ///< `r w1 / R1` [m/s]
  kColEm2Contribution,    ///< `r w2 / R2` [m/s]
  kColTau1,               ///< EM1 applied torque [N m]
  kColTau2,               ///< EM2 applied torque [N m]
  kColTau1Command,        ///< EM1 torque set-point (torque mode) [N m]
  kColW1Command,          ///< EM1 speed set-point (speed mode) [rad/s]
  kColTau2Command,        ///< EM2 torque set-point [N m]
  kColForceTrue,          ///< true strap tension [N]
  kColForceMeasured,      ///< load-cell value [N]
  kColBrakeAngleCommand,  ///< servo angle commanded [rad]
  kColBrakeAngle,         ///< servo angle actual [rad]
  kColBrakeTorque,        ///< brake torque magnitude applied [N m]
  kColBrakeStuck,         ///< 1 while the brake holds (w2 = 0) [-]
  kColPatientY,           ///< patient centre-of-mass height [m]
  kColPatientYd,          ///< patient centre-of-mass speed [m/s]
  kColFixedCount          ///< number of fixed columns
};

/// What the fixed columns of one Recorder row are read from.
/// @ingroup sim
template <typename S = double>
struct RecorderSource {
  const Measurements<S>& m;    ///< the measurements the controller used
  const Command<S>& c;         ///< the command it wrote
  const ActuatorTruth* truth;  ///< the plant's truth (nullptr: hardware, NaN columns)
  int mode;                    ///< controller mode, as given by the caller
  Tick t0;                     ///< controller clock of the first row [us]

  /// The truth's member `f` when the truth is known, else NaN.
  S true_value(double ActuatorTruth::*f) const noexcept {
    return truth != nullptr ? S(truth->*f) : std::numeric_limits<S>::quiet_NaN();
  }
};

/// The column list of a Recorder's fixed columns: `v(column, name, unit, doc, value)` once per
/// column, in column order, where `value(const RecorderSource<S>&)` computes the row's value.
/// Recorder::record() fills a row and column_name() names it from this one list, so a column
/// cannot be named in one place and filled in another (docs/csv_columns.md, generated from
/// this list and visit_runner_columns()). The visitor is inlined: no allocation, no indirection.
/// @ingroup sim
template <typename S, typename V>
constexpr void visit_recorder_columns(V&& v) {
  using Src = RecorderSource<S>;
  v(kColTime, "time", "s", "simulation time (truth), else seconds since the first row",
    [](const Src& s) noexcept {
      return s.truth != nullptr ? S(s.truth->time) : S(to_seconds<double>(s.m.time - s.t0));
    });
  v(kColMode, "mode", "-", "controller mode (Mode), as given by the caller",
    [](const Src& s) noexcept { return S(s.mode); });
  v(kColX0, "x0", "m", "strap position at the drum (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::x0); });
  v(kColV0, "v0", "m/s", "strap speed (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::v0); });
  v(kColW1, "w1", "rad/s", "EM1 speed (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::w1); });
  v(kColW2, "w2", "rad/s", "EM2 speed (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::w2); });
  v(kColEm1Contribution, "em1_speed", "m/s", "EM1's share of the strap speed, r w1 / R1 (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::em1_contribution); });
  v(kColEm2Contribution, "em2_speed", "m/s", "EM2's share of the strap speed, r w2 / R2 (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::em2_contribution); });
  v(kColTau1, "tau1", "N m", "EM1 applied torque (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::tau1); });
  v(kColTau2, "tau2", "N m", "EM2 applied torque (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::tau2); });
  v(kColTau1Command, "tau1_cmd", "N m", "EM1 torque set-point (torque mode)",
    [](const Src& s) noexcept { return s.c.em1_torque; });
  v(kColW1Command, "w1_cmd", "rad/s", "EM1 speed set-point (speed mode)",
    [](const Src& s) noexcept { return s.c.em1_velocity; });
  v(kColTau2Command, "tau2_cmd", "N m", "EM2 torque set-point",
    [](const Src& s) noexcept { return s.c.em2_torque; });
  v(kColForceTrue, "force_true", "N", "true strap tension (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::force); });
  v(kColForceMeasured, "force_measured", "N", "load-cell value the controller used",
    [](const Src& s) noexcept { return s.m.force; });
  v(kColBrakeAngleCommand, "brake_angle_cmd", "rad", "servo angle commanded",
    [](const Src& s) noexcept { return s.c.brake_angle; });
  v(kColBrakeAngle, "brake_angle", "rad", "servo angle actual (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::brake_angle); });
  v(kColBrakeTorque, "brake_torque", "N m", "brake torque magnitude applied (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::brake_torque); });
  v(kColBrakeStuck, "brake_stuck", "-", "1 while the brake holds EM2 (w2 = 0) (truth)",
    [](const Src& s) noexcept {
      return s.truth == nullptr ? std::numeric_limits<S>::quiet_NaN()
                                : (s.truth->brake_stuck ? S(1) : S(0));
    });
  v(kColPatientY, "patient_y", "m", "patient centre-of-mass height (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::patient_y); });
  v(kColPatientYd, "patient_yd", "m/s", "patient centre-of-mass speed (truth)",
    [](const Src& s) noexcept { return s.true_value(&ActuatorTruth::patient_yd); });
}

namespace detail {
/// True when visit_recorder_columns() lists every RecorderColumn once, in order.
constexpr bool recorder_columns_in_order() noexcept {
  std::size_t next = 0;
  bool ok = true;
  visit_recorder_columns<double>([&](std::size_t col, const char*, const char*, const char*,
                                     const auto&) { ok = ok && col == next++; });
  return ok && next == kColFixedCount;
}
static_assert(recorder_columns_in_order(),
              "visit_recorder_columns must list every RecorderColumn once, in order");
}  // namespace detail

/// Column storage for a run: `capacity` rows of `kColFixedCount + extra` values of type S,
/// allocated at construction. record() never allocates; rows beyond the capacity are counted in
/// dropped().
/// @ingroup sim
template <typename S = double>
class Recorder {
 public:
  static constexpr std::size_t kMaxExtra = 16;  ///< controller signals per row, at most

  /// Reserves `capacity` rows with `extra` (<= kMaxExtra) caller signals each.
  Recorder(std::size_t capacity, std::size_t extra = 0)
      : capacity_(capacity),
        extra_(extra < kMaxExtra ? extra : kMaxExtra),
        data_(capacity * (kColFixedCount + (extra < kMaxExtra ? extra : kMaxExtra)), S(0)) {
    names_.fill(nullptr);
  }

  /// Names extra column `i` (the pointer must outlive the recorder, e.g. a string literal).
  void set_extra_name(std::size_t i, const char* name) noexcept {
    if (i < extra_) names_[i] = name;
  }

  /// Appends one row: the measurements `m` the controller used, the command `c` it wrote, the
  /// plant's `truth` (nullptr: hardware, those columns are NaN), `mode`, and `n` extra signals.
  /// @return false (and counts a dropped row) when the capacity is used up. @rt_safe
  bool record(const Measurements<S>& m, const Command<S>& c, const ActuatorTruth* truth, int mode,
              const S* extra = nullptr, std::size_t n = 0) noexcept {
    if (rows_ >= capacity_) {
      ++dropped_;
      return false;
    }
    if (rows_ == 0) t0_ = m.time;
    S* row = &data_[rows_ * columns()];
    const RecorderSource<S> src{m, c, truth, mode, t0_};
    visit_recorder_columns<S>([&](std::size_t col, const char*, const char*, const char*,
                                  const auto& value) noexcept { row[col] = value(src); });
    for (std::size_t i = 0; i < extra_; ++i) {
      row[kColFixedCount + i] = (extra != nullptr && i < n) ? extra[i] : S(0);
    }
    ++rows_;
    return true;
  }

  /// Appends one row from `actuator` (its truth() when it has one), the measurements `m` and
  /// command `c` of the period. @rt_safe
  bool record(const Actuator<S>& actuator, const Measurements<S>& m, const Command<S>& c, int mode,
              const S* extra = nullptr, std::size_t n = 0) noexcept {
    ActuatorTruth t;
    const bool has = actuator.truth(t);
    return record(m, c, has ? &t : nullptr, mode, extra, n);
  }

  /// Appends one row from a simulated actuator: its current measurements, its last command and
  /// its truth (tests and scripts that drive a SimulatedActuator by hand). @rt_safe
  template <typename Sim>
  bool record(const Sim& sim, int mode, const S* extra = nullptr, std::size_t n = 0) noexcept {
    Measurements<S> m;
    sim.measure(m);
    return record(sim, m, sim.last_command(), mode, extra, n);
  }

  /// Forgets every row (keeps the storage). @rt_safe
  void clear() noexcept {
    rows_ = 0;
    dropped_ = 0;
  }
  std::size_t rows() const noexcept { return rows_; }          ///< rows recorded
  std::size_t capacity() const noexcept { return capacity_; }  ///< rows reserved
  std::size_t dropped() const noexcept { return dropped_; }    ///< rows that did not fit
  std::size_t extra() const noexcept { return extra_; }        ///< extra columns per row
  /// Columns per row, `kColFixedCount + extra()`.
  std::size_t columns() const noexcept { return kColFixedCount + extra_; }
  /// Value at `row`, `col` (preconditions: row < rows(), col < columns()).
  S value(std::size_t row, std::size_t col) const noexcept { return data_[row * columns() + col]; }
  /// Name of column `col`; for an extra column the name given to set_extra_name() (nullptr if
  /// none was given or `col` is out of range).
  const char* column_name(std::size_t col) const noexcept {
    if (col < kColFixedCount) return fixed_column(col).name;
    if (col < columns()) return names_[col - kColFixedCount];
    return nullptr;
  }

  /// Name, unit and meaning of a fixed column (from visit_recorder_columns()).
  struct ColumnInfo {
    const char* name = nullptr;  ///< CSV header name
    const char* unit = nullptr;  ///< unit ("-": none)
    const char* doc = nullptr;   ///< meaning
  };
  /// Name, unit and meaning of fixed column `col` (all nullptr when `col >= kColFixedCount`).
  static ColumnInfo fixed_column(std::size_t col) noexcept {
    ColumnInfo out;
    visit_recorder_columns<S>(
        [&](std::size_t c, const char* name, const char* unit, const char* doc, const auto&) {
          if (c == col) out = ColumnInfo{name, unit, doc};
        });
    return out;
  }

 private:
  std::size_t capacity_;
  std::size_t extra_;
  std::vector<S> data_;
  std::array<const char*, kMaxExtra> names_{};
  std::size_t rows_ = 0;
  Tick t0_ = 0;
  std::size_t dropped_ = 0;
};

}  // namespace dualmotor::sim
