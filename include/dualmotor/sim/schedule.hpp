// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A scenario's operator schedule as per-period OperatorInput, without a controller object:
/// the rules of ScenarioRunner (same order, same timing), for a driver that only sees the
/// controller's mode, such as the host side of a processor-in-the-loop run.

#include <cstddef>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/sim/scenario.hpp"

namespace dualmotor::sim {

/// Turns a scenario's operator events into one OperatorInput per control period, exactly as
/// ScenarioRunner does: an event is due when its time is at most half a control period after
/// the period's simulation time; `assist` queues SetUnloadingForce(value) and, unless the
/// controller is in Assistance, SwitchToAssistance; `transfer` SwitchToTransfer; `move` sets a
/// dead-man jog of value / transfer_speed held until the next move or stop; `stop` clears the jog
/// and queues Stop; `set_mass` SetPatientMass(value); `reset` Reset. At most one request per
/// period, in schedule order; queue of 16. Allocation-free. @ingroup sim
template <typename S = float>
class OperatorSchedule {
 public:
  /// The schedule of `s` (which outlives the schedule).
  explicit OperatorSchedule(const Scenario& s) noexcept : s_(s) {}

  /// The input of the period starting at simulation time `t` [s], given the controller's mode
  /// after the previous period and its transfer speed [m/s]. Call once per period, in order.
  /// @rt_safe
  OperatorInput<S> next(double t, Mode mode, S transfer_speed) noexcept {
    const double half = 0.5 / s_.sim.control_rate;
    while (next_event_ < s_.event_count && s_.events[next_event_].time <= t + half) {
      const OperatorEvent& e = s_.events[next_event_++];
      switch (e.action) {
        case OperatorAction::kAssist:
          push(Request::kSetUnloadingForce, S(e.value));
          if (mode != Mode::kAssistance) push(Request::kSwitchToAssistance, S(0));
          break;
        case OperatorAction::kTransfer:
          push(Request::kSwitchToTransfer, S(0));
          break;
        case OperatorAction::kMove:
          jog_ = transfer_speed > S(0) ? S(e.value) / transfer_speed : S(0);
          break;
        case OperatorAction::kStop:
          jog_ = S(0);
          push(Request::kStop, S(0));
          break;
        case OperatorAction::kSetMass:
          push(Request::kSetPatientMass, S(e.value));
          break;
        case OperatorAction::kReset:
          push(Request::kReset, S(0));
          break;
      }
    }
    OperatorInput<S> op;
    if (qn_ > 0) {
      op.request = queue_[qhead_].request;
      op.value = queue_[qhead_].value;
      qhead_ = (qhead_ + 1) % kQueue;
      --qn_;
    }
    op.jog = jog_;
    return op;
  }

 private:
  struct Pending {
    Request request = Request::kNone;
    S value = S(0);
  };
  static constexpr std::size_t kQueue = 16;

  void push(Request r, S v) noexcept {
    if (qn_ >= kQueue) return;
    queue_[(qhead_ + qn_) % kQueue] = Pending{r, v};
    ++qn_;
  }

  const Scenario& s_;
  std::size_t next_event_ = 0;
  Pending queue_[kQueue] = {};
  std::size_t qhead_ = 0;
  std::size_t qn_ = 0;
  S jog_ = S(0);
};

}  // namespace dualmotor::sim
