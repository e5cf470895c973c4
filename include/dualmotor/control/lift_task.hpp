// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// LiftTask: a LiftController and an operator-input source as the controller of a ControlLoop
/// (`Command<S> step(const Measurements<S>&, S dt)`). The scenario runner, the Linux hardware
/// loop and the firmware all run the lift this way.

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/lift_controller.hpp"

namespace dualmotor {

/// Where a LiftTask gets each period's operator input (buttons, a UI, a scenario schedule, a
/// processor-in-the-loop link).
template <typename S = double>
class OperatorSource {
 public:
  virtual ~OperatorSource() = default;
  /// This period's input, given the measurements the controller is about to use. @rt_safe
  virtual OperatorInput<S> next(const Measurements<S>& m) noexcept = 0;
};

/// A LiftController driven by an OperatorSource, shaped for ControlLoop.
template <typename S = double>
class LiftTask {
 public:
  /// Steps `controller` with input from `source` (nullptr: no operator input). Both outlive the
  /// task.
  explicit LiftTask(LiftController<S>& controller, OperatorSource<S>* source = nullptr) noexcept
      : ctrl_(controller), source_(source) {}

  /// One period. @rt_safe
  Command<S> step(const Measurements<S>& m, S dt) noexcept {
    op_ = source_ != nullptr ? source_->next(m) : OperatorInput<S>{};
    return ctrl_.step(m, op_, dt);
  }

  /// The operator input of the last period.
  const OperatorInput<S>& last_input() const noexcept { return op_; }
  /// The controller.
  LiftController<S>& controller() noexcept { return ctrl_; }
  /// The controller.
  const LiftController<S>& controller() const noexcept { return ctrl_; }

 private:
  LiftController<S>& ctrl_;
  OperatorSource<S>* source_;
  OperatorInput<S> op_{};
};

}  // namespace dualmotor
