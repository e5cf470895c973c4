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
    const S nan = std::numeric_limits<S>::quiet_NaN();
    ActuatorTruth t;
    if (truth != nullptr) t = *truth;
    auto tr = [&](double v) { return truth != nullptr ? S(v) : nan; };
    S* row = &data_[rows_ * columns()];
    row[kColTime] = truth != nullptr ? S(t.time) : S(to_seconds<double>(m.time - t0_));
    row[kColMode] = S(mode);
    row[kColX0] = tr(t.x0);
    row[kColV0] = tr(t.v0);
    row[kColW1] = tr(t.w1);
    row[kColW2] = tr(t.w2);
    row[kColEm1Contribution] = tr(t.em1_contribution);
    row[kColEm2Contribution] = tr(t.em2_contribution);
    row[kColTau1] = tr(t.tau1);
    row[kColTau2] = tr(t.tau2);
    row[kColTau1Command] = c.em1_torque;
    row[kColW1Command] = c.em1_velocity;
    row[kColTau2Command] = c.em2_torque;
    row[kColForceTrue] = tr(t.force);
    row[kColForceMeasured] = m.force;
    row[kColBrakeAngleCommand] = c.brake_angle;
    row[kColBrakeAngle] = tr(t.brake_angle);
    row[kColBrakeTorque] = tr(t.brake_torque);
    row[kColBrakeStuck] = truth != nullptr ? (t.brake_stuck ? S(1) : S(0)) : nan;
    row[kColPatientY] = tr(t.patient_y);
    row[kColPatientYd] = tr(t.patient_yd);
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
    static constexpr std::array<const char*, kColFixedCount> kNames = {"time",
                                                                       "mode",
                                                                       "x0",
                                                                       "v0",
                                                                       "w1",
                                                                       "w2",
                                                                       "em1_speed",
                                                                       "em2_speed",
                                                                       "tau1",
                                                                       "tau2",
                                                                       "tau1_cmd",
                                                                       "w1_cmd",
                                                                       "tau2_cmd",
                                                                       "force_true",
                                                                       "force_measured",
                                                                       "brake_angle_cmd",
                                                                       "brake_angle",
                                                                       "brake_torque",
                                                                       "brake_stuck",
                                                                       "patient_y",
                                                                       "patient_yd"};
    if (col < kColFixedCount) return kNames[col];
    if (col < columns()) return names_[col - kColFixedCount];
    return nullptr;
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
