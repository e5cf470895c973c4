// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The microcontroller's side of a processor-in-the-loop (PIL) run: an Actuator<float> and an
/// OperatorSource<float> over the frame link, and a Clock that the frames drive, so that the
/// firmware runs the same ControlLoop<float> + LiftTask<float> + LiftController<float> as the
/// host, in lockstep with the host's simulated time.
///
///     host: SensorInput(k) --UART--> receive(): frame k -> LinkClock = m.time
///       ControlLoop::period: read(m) -> LiftTask (operator input of frame k) -> write(cmd)
///     host: <--UART-- ControlOutput(k) (command + controller status)
///
/// Every period the MCU answers exactly once. A corrupt, truncated, over-long, out-of-sequence
/// or late frame, or time going backwards, makes that period's read() fail: ControlLoop then
/// reports kFaultCommLost and the controller's safety monitor latches the safe state, whose
/// command is the period's ControlOutput. Allocation-free and noexcept; no double arithmetic.

#include <array>
#include <cstddef>
#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/clock.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/control/lift_task.hpp"
#include "dualmotor/core/time.hpp"
#include "dualmotor/hw/transport.hpp"
#include "dualmotor/link/frame.hpp"

namespace dualmotor::link {

/// The compact status of a LiftStatus, as sent in a ControlOutput frame. @rt_safe
template <typename S>
ControllerStatus controller_status(const LiftStatus<S>& st) noexcept {
  ControllerStatus c;
  c.mode = static_cast<std::uint8_t>(st.mode);
  c.fault_cause = static_cast<std::uint8_t>(st.fault.cause);
  c.fall_phase = static_cast<std::uint8_t>(st.fall_phase);
  c.saturation = st.saturation;
  c.flags = static_cast<std::uint8_t>(
      (st.config_valid ? +kStatusConfigValid : 0) | (st.fault_present ? +kStatusFaultPresent : 0) |
      (st.mass_valid ? +kStatusMassValid : 0) | (st.engaging ? +kStatusEngaging : 0) |
      (st.request_accepted ? +kStatusAccepted : 0));
  return c;
}

/// A clock that only the link moves: now() is the time of the newest SensorInput (the host's
/// simulated controller clock), sleep_until() returns at once. After a failed period it moves
/// on to the loop's deadline, so that the next period still sees a positive dt.
class LinkClock final : public Clock {
 public:
  /// The time [us] (the last frame's, or the last deadline after a failed period).
  Tick now() noexcept override { return now_; }
  /// Remembers `deadline` (the next period's nominal start) and returns at once.
  bool sleep_until(Tick deadline) noexcept override {
    deadline_ = deadline;
    return true;
  }
  /// Sets the time to `t` [us]. @return false (time unchanged) when `t` < now().
  bool set(Tick t) noexcept {
    if (t < now_) return false;
    now_ = t;
    return true;
  }
  /// Moves to the last deadline given to sleep_until() (when it lies ahead).
  void to_deadline() noexcept {
    if (deadline_ > now_) now_ = deadline_;
  }

 private:
  Tick now_ = 0;
  Tick deadline_ = 0;
};

/// Configuration of LinkActuator.
struct LinkActuatorConfig {
  Tick read_timeout = 500000;    ///< longest wait for the next frame, on the wall clock [us]
  Tick first_timeout = 5000000;  ///< longest wait for the first frame [us]
  Tick write_timeout = 100000;   ///< longest wait to queue a ControlOutput [us]
};

/// What LinkActuator::receive() got.
enum class Received : std::uint8_t {
  kSensorInput = 0,    ///< a valid SensorInput in sequence and in time: the period can run
  kEndOfRun = 1,       ///< the host ended the run
  kTimeout = 2,        ///< no complete frame before the deadline
  kBadFrame = 3,       ///< a frame the decoder rejected (see last_decode())
  kOutOfSequence = 4,  ///< a valid frame with an unexpected sequence number
  kBadTime = 5,        ///< a SensorInput whose time lies before the previous one
  kUnexpected = 6,     ///< a valid frame of a type the MCU does not take (ControlOutput)
  kStreamError = 7,    ///< the byte stream failed
};

/// Name of a Received value ("sensor_input", ...).
constexpr const char* to_string(Received r) noexcept {
  switch (r) {
    case Received::kSensorInput:
      return "sensor_input";
    case Received::kEndOfRun:
      return "end_of_run";
    case Received::kTimeout:
      return "timeout";
    case Received::kBadFrame:
      return "bad_frame";
    case Received::kOutOfSequence:
      return "out_of_sequence";
    case Received::kBadTime:
      return "bad_time";
    case Received::kUnexpected:
      return "unexpected";
    case Received::kStreamError:
      return "stream_error";
  }
  return "?";
}

/// Counters of a LinkActuator.
struct LinkStats {
  std::uint32_t frames_in = 0;    ///< SensorInput frames accepted [-]
  std::uint32_t frames_out = 0;   ///< ControlOutput frames sent [-]
  std::uint32_t errors = 0;       ///< receive() results other than kSensorInput / kEndOfRun [-]
  std::uint32_t timeouts = 0;     ///< of which kTimeout [-]
  std::uint32_t write_fails = 0;  ///< ControlOutput frames not fully sent [-]
};

/// The MCU's actuator in a PIL run: the "sensors" are the host's SensorInput frames, the
/// "drivers" the ControlOutput frames going back. Also the LiftTask's operator source (the
/// request, value and jog of the same frame).
///
/// Use: call receive() once per period (it waits, up to a deadline on `wall`, for the next
/// frame and sets `clock` to its time), stop on kEndOfRun, otherwise run one
/// ControlLoop::period(), whose read() returns the received measurements (kOk) or the failure
/// (kError / kTimeout), and whose write() sends the ControlOutput with `status()`'s
/// controller status. read() without a preceding receive() receives itself.
class LinkActuator final : public Actuator<float>, public OperatorSource<float> {
 public:
  /// Over `stream` (opened by configure()), deadlines on `wall`, frame times into `clock`; the
  /// status sent back is read from `controller` (all outlive the actuator).
  LinkActuator(hw::ByteStream& stream, Clock& wall, LinkClock& clock,
               const LiftController<float>& controller,
               const LinkActuatorConfig& cfg = LinkActuatorConfig{}) noexcept
      : stream_(stream), wall_(wall), clock_(clock), ctrl_(controller), cfg_(cfg) {}

  /// Waits for the next frame (up to the deadline) and interprets it. @rt_safe
  Received receive() noexcept {
    pending_ = true;
    op_ = OperatorInput<float>{};
    last_ = wait_frame();
    if (last_ == Received::kSensorInput) {
      if (!clock_.set(in_.measurements.time)) {
        last_ = Received::kBadTime;
      } else {
        ++stats_.frames_in;
        op_.request = static_cast<Request>(in_.request);
        op_.value = in_.value;
        op_.jog = in_.jog;
        started_ = true;
        return last_;
      }
    }
    if (last_ == Received::kEndOfRun) return last_;
    ++stats_.errors;
    if (last_ == Received::kTimeout) ++stats_.timeouts;
    clock_.to_deadline();
    return last_;
  }

  /// The result of the last receive().
  Received last() const noexcept { return last_; }
  /// The decoder result of the last rejected frame.
  DecodeStatus last_decode() const noexcept { return last_decode_; }
  /// The host's EndOfRun (meaningful after receive() returned kEndOfRun).
  const EndOfRun& end_of_run() const noexcept { return end_; }
  /// Counters.
  const LinkStats& stats() const noexcept { return stats_; }
  /// The decoder (its per-result counters).
  const FrameDecoder& decoder() const noexcept { return dec_; }

  /// This period's operator input (none when the period's frame failed). @rt_safe
  OperatorInput<float> next(const Measurements<float>& m) noexcept override {
    (void)m;
    return op_;
  }

  /// The fault bits of the link (kFaultCommLost after a failed period).
  std::uint32_t faults() const noexcept override {
    return last_ == Received::kSensorInput || last_ == Received::kEndOfRun ? kFaultNone
                                                                           : kFaultCommLost;
  }

 protected:
  IoStatus on_configure() noexcept override {
    const hw::Status s = stream_.open();
    return s.ok() ? IoStatus::kOk : IoStatus::kError;
  }
  IoStatus do_read(Measurements<float>& out) noexcept override {
    if (!pending_) (void)receive();
    pending_ = false;
    if (last_ == Received::kSensorInput) {
      out = in_.measurements;
      return IoStatus::kOk;
    }
    out = in_.measurements;  // the last good frame's values, with their old stamps
    out.time = clock_.now();
    out.faults |= kFaultCommLost;
    return last_ == Received::kTimeout ? IoStatus::kTimeout : IoStatus::kError;
  }
  IoStatus do_write(const Command<float>& cmd) noexcept override {
    ControlOutput o;
    o.command = cmd;
    o.status = controller_status(ctrl_.status());
    std::array<std::uint8_t, kMaxFrameSize> buf{};
    const std::size_t n = enc_.encode(o, buf.data(), buf.size());
    std::size_t w = 0;
    const hw::Status s = stream_.write(buf.data(), n, wall_.now() + cfg_.write_timeout, &w);
    if (!s.ok() || w != n) {
      ++stats_.write_fails;
      return IoStatus::kTimeout;
    }
    ++stats_.frames_out;
    return IoStatus::kOk;
  }

 private:
  // Feeds buffered and received bytes to the decoder until one frame result or the deadline.
  Received wait_frame() noexcept {
    const Tick deadline = wall_.now() + (started_ ? cfg_.read_timeout : cfg_.first_timeout);
    for (;;) {
      while (rx_pos_ < rx_len_) {
        const DecodeStatus d = dec_.feed(rx_[rx_pos_++]);
        if (d == DecodeStatus::kNeedMore) continue;
        last_decode_ = d;
        if (!has_frame(d)) return Received::kBadFrame;
        const Frame& f = dec_.frame();
        if (f.type == MessageType::kEndOfRun) {
          (void)decode(f, end_);
          return Received::kEndOfRun;
        }
        if (d == DecodeStatus::kOutOfSequence) return Received::kOutOfSequence;
        if (!decode(f, in_)) return Received::kUnexpected;
        return Received::kSensorInput;
      }
      rx_pos_ = 0;
      rx_len_ = 0;
      if (wall_.now() >= deadline) return Received::kTimeout;
      std::size_t got = 0;
      const hw::Status s = stream_.read(rx_.data(), rx_.size(), got, deadline);
      if (!s.ok()) return Received::kStreamError;
      rx_len_ = got;
    }
  }

  hw::ByteStream& stream_;
  Clock& wall_;
  LinkClock& clock_;
  const LiftController<float>& ctrl_;
  LinkActuatorConfig cfg_;
  FrameDecoder dec_{};
  FrameEncoder enc_{};
  std::array<std::uint8_t, 64> rx_{};
  std::size_t rx_pos_ = 0;
  std::size_t rx_len_ = 0;
  SensorInput in_{};
  EndOfRun end_{};
  OperatorInput<float> op_{};
  Received last_ = Received::kTimeout;
  DecodeStatus last_decode_ = DecodeStatus::kNeedMore;
  bool pending_ = false;
  bool started_ = false;
  LinkStats stats_{};
};

}  // namespace dualmotor::link
