// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// `PrototypeActuator<S>`: the prototype lift's devices behind the `Actuator<S>` seam.
///
///     read():  ODrive replies to the last period's requests (split phase)  -> theta2, w2
///              EM1 quadrature counter (EM2 counter or the ODrive estimate) -> theta1, w1
///              HX711 poll (never waits)                                    -> force, stamp
///              ESCON ready line, latched device faults                     -> faults
///     write(): ODrive `c <axis> <torque>` + `f` (+ `u`), every `status_every`-th period
///              `r axis<N>.error` instead of `f`; ESCON PWM duty; servo pulse
///
/// Lifecycle: on_configure() opens the devices and checks them (ODrive `r vbus_voltage`, the
/// link budget and the watchdog-versus-brake ordering, ESCON ready, servo, HX711, encoders);
/// on_activate() clears the ODrive errors, enables its watchdog, requests closed loop, enables
/// the ESCON and sends the first request; on_deactivate() writes the safe command (brake
/// closed, EM1 0, EM2 0) first, then idles the ODrive and disables the ESCON.
///
/// Faults: every device problem becomes a FaultFlag bit in Measurements::faults, latched
/// (kFaultEm1Driver, kFaultEm2Driver, kFaultCommLost, kFaultLoadCell, kFaultEncoder, kFaultBrake),
/// so that the controller's safety monitor commands the safe state. A fault that cannot clear
/// by itself (ODrive axis error, ESCON not ready, load cell stale or stuck, the ODrive silent
/// for `comm_error_periods`) moves the actuator to kError with a readable cause after the
/// period's command was written: the actuator then writes the safe command itself (brake
/// closed, EM1 holding at 0, EM2 0) and stops feeding the ODrive watchdog, which disarms EM2
/// once the brake holds. The watchdog is fed only while no fault is latched.
///
/// Non-finite or out-of-range set-points never reach a protocol string: they are replaced by
/// the safe value (NaN) or clamped (range), and counted. Nothing allocates or throws; every
/// wait is bounded by a deadline on the given Clock. Devices are not owned.

#include <array>
#include <cmath>
#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/clock.hpp"
#include "dualmotor/core/time.hpp"
#include "dualmotor/hw/encoder.hpp"
#include "dualmotor/hw/escon.hpp"
#include "dualmotor/hw/hx711.hpp"
#include "dualmotor/hw/odrive_ascii.hpp"
#include "dualmotor/hw/servo.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw {

/// Where EM2's angle and speed come from.
enum class Em2Source : std::uint8_t {
  kOdrive = 0,   ///< the ODrive's `f` estimate (one period old: split phase)
  kCounter = 1,  ///< a quadrature counter on the host (Devices::em2_counter)
};

/// The devices a PrototypeActuator drives (none owned; all outlive the actuator).
struct PrototypeDevices {
  ByteStream* odrive = nullptr;              ///< UART to the ODrive (EM2)
  PwmOut* escon_pwm = nullptr;               ///< ESCON DigIN1 set value (EM1 velocity)
  DigitalOut* escon_enable = nullptr;        ///< ESCON enable
  DigitalIn* escon_ready = nullptr;          ///< ESCON ready output (true = ready, no fault)
  PwmOut* servo_pwm = nullptr;               ///< brake servo
  Hx711Source* load_cell = nullptr;          ///< HX711 (pins or another source)
  QuadratureCounter* em1_counter = nullptr;  ///< EM1 encoder
  QuadratureCounter* em2_counter = nullptr;  ///< EM2 encoder (Em2Source::kCounter only)
  DigitalIn* estop = nullptr;                ///< E-stop contact (optional; nullptr: none)
  PwmIn* escon_duty_in = nullptr;  ///< ESCON set-value line read back (optional; nullptr: none)
};

/// Configuration of a PrototypeActuator.
struct PrototypeConfig {
  odrive::OdriveAsciiDriver::Config odrive;  ///< protocol, baud, period (link budget), axis
  float watchdog_timeout = 0.2f;             ///< ODrive axis watchdog [s]
  Tick brake_command_latency = 20000;        ///< decision -> servo sees it (one 50 Hz frame) [us]
  Tick brake_engage_time = 100000;           ///< servo command -> brake holds [us]
  Tick watchdog_margin = 10000;              ///< margin of the ordering rule [us]
  float min_vbus = 12.0f;                    ///< ODrive bus voltage below = refuse [V]
  Tick config_timeout = 50000;               ///< per configuration transaction [us]
  Tick rx_wait = 500;                        ///< period start -> last moment for the replies [us]
  Tick tx_budget = 2000;                     ///< write() -> command bytes queued by [us]
  std::uint32_t status_every = 10;           ///< ask `axis<N>.error` every n-th period (>= 2)
  std::uint32_t comm_error_periods = 5;      ///< failed ODrive periods in a row -> kError [-]
  EsconConfig escon;                         ///< EM1 set-value scaling (velocity [rad/s])
  ServoConfig servo;                         ///< brake servo calibration
  float safe_brake_angle = 2.4f;             ///< servo angle of the safe state (closed) [rad]
  Hx711Config load_cell;                     ///< HX711 rate, gain, calibration
  std::uint32_t stuck_samples = 40;       ///< identical raw samples in a row = stuck (0: off) [-]
  Tick load_cell_first_sample = 1000000;  ///< activate() waits this long for a sample [us]
  EncoderConfig em1_encoder;              ///< EM1 counter scaling
  Em2Source em2_source = Em2Source::kOdrive;  ///< EM2 angle from the ODrive or a counter
  EncoderConfig em2_encoder;                  ///< EM2 counter scaling (kCounter)
  bool estop_active_high = false;  ///< E-stop level that means "pressed" (false: NC contact)
  float duty_tolerance = 0.02f;    ///< readback vs commanded ESCON duty, largest difference [-]
  std::uint32_t duty_mismatch_periods = 2;  ///< in-range mismatches in a row = stuck line [-]

  /// Checks the fields that the devices' own validate() do not cover, then those.
  Status validate() const noexcept {
    Status s = odrive.validate();
    if (!s.ok()) return s;
    if (odrive.axis_count != 1)
      return Status::failure(Code::kInvalidArgument, "prototype: odrive.axis_count must be 1");
    if (status_every < 2)
      return Status::failure(Code::kInvalidArgument, "prototype: status_every must be >= 2");
    if (comm_error_periods < odrive.max_silent_drops + 1)
      return Status::failure(Code::kInvalidArgument,
                             "prototype: comm_error_periods must exceed odrive.max_silent_drops");
    if (rx_wait < 0 || rx_wait >= odrive.period || tx_budget <= 0)
      return Status::failure(Code::kInvalidArgument,
                             "prototype: need 0 <= rx_wait < period and tx_budget > 0 us");
    if (!(min_vbus >= 0.0f && min_vbus < 100.0f))
      return Status::failure(Code::kInvalidArgument, "prototype: min_vbus must be in [0, 100) V");
    if (config_timeout <= 0)
      return Status::failure(Code::kInvalidArgument, "prototype: config_timeout must be > 0 us");
    s = escon.validate();
    if (!s.ok()) return s;
    s = servo.validate();
    if (!s.ok()) return s;
    if (!ascii::is_finite(safe_brake_angle))
      return Status::failure(Code::kInvalidArgument, "prototype: safe_brake_angle must be finite");
    s = load_cell.validate();
    if (!s.ok()) return s;
    s = em1_encoder.validate();
    if (!s.ok()) return s;
    if (em2_source == Em2Source::kCounter) {
      s = em2_encoder.validate();
      if (!s.ok()) return s;
    }
    if (!(duty_tolerance > 0.0f && duty_tolerance <= 0.1f))
      return Status::failure(Code::kInvalidArgument,
                             "prototype: duty_tolerance must be in (0, 0.1] (duty fraction)");
    if (duty_mismatch_periods < 1 || duty_mismatch_periods > 50)
      return Status::failure(Code::kInvalidArgument,
                             "prototype: duty_mismatch_periods must be in [1, 50]");
    return watchdog_timing_check();
  }

  /// The watchdog-versus-brake rule for these settings (odrive::check_watchdog_ordering()).
  Status watchdog_timing_check() const noexcept {
    odrive::WatchdogTiming t;
    t.watchdog_timeout = watchdog_timeout;
    t.control_period = odrive.period;
    t.periods_to_detect = odrive.max_silent_drops + 1u;
    t.brake_command_latency = brake_command_latency;
    t.brake_engage_time = brake_engage_time;
    t.margin = watchdog_margin;
    return odrive::check_watchdog_ordering(t);
  }
};

/// Link budget of both kinds of period (feedback and axis-error query).
struct PrototypeLinkBudget {
  odrive::LinkBudget feedback;  ///< `c` + `f` (+ `u`) and the `f` reply
  odrive::LinkBudget status;    ///< `c` + `r axis<N>.error` and its reply
};

/// Computes both budgets; refuses (kInvalidArgument naming the numbers) when one does not fit.
inline Status prototype_link_budget(const odrive::OdriveAsciiDriver::Config& c,
                                    PrototypeLinkBudget& out) noexcept {
  odrive::LinkBudgetInput in;
  in.baud = c.baud;
  in.period = c.period;
  in.axis_count = c.axis_count;
  in.explicit_feed = c.explicit_feed;
  in.device_latency = c.device_latency;
  in.protocol = c.protocol;
  const Status s = odrive::check_link_budget(in, out.feedback);
  // The status period: worst-case bytes of `c` + `r axis<N>.error` and a 9-character reply.
  std::uint32_t tx = 0, rx = 0;
  odrive::error_query_bytes(c.protocol, tx, rx);
  odrive::LinkBudget& b = out.status;
  b = odrive::LinkBudget{};
  b.capacity = out.feedback.capacity;
  b.tx_bytes = c.axis_count * tx;
  b.rx_bytes = c.axis_count * rx;
  b.tx_time = odrive::byte_time(b.tx_bytes, c.baud);
  b.rx_time = odrive::byte_time(b.rx_bytes, c.baud);
  b.round_trip = b.tx_time + c.device_latency + b.rx_time;
  b.fits = b.tx_bytes <= b.capacity && b.rx_bytes <= b.capacity && b.round_trip <= c.period;
  if (!s.ok()) return s;
  if (b.fits) return Status::success();
  return ascii::make_status(Code::kInvalidArgument, [&](ascii::TextBuilder& t) {
    t.str("prototype: status period exceeds the link budget: round trip ")
        .num(static_cast<std::int64_t>(b.round_trip))
        .str(" us > period ")
        .num(static_cast<std::int64_t>(c.period))
        .str(" us");
  });
}

/// Counters of a PrototypeActuator (diagnostics, logs).
struct PrototypeStats {
  std::uint64_t periods = 0;         ///< read() calls in kActive
  std::uint64_t odrive_errors = 0;   ///< periods whose ODrive receive failed (beyond retries)
  std::uint64_t odrive_retries = 0;  ///< tolerated missing replies
  std::uint64_t status_queries = 0;  ///< `axis<N>.error` queries answered
  std::uint64_t load_samples = 0;    ///< fresh HX711 samples
  std::uint64_t sanitized = 0;       ///< non-finite set-points replaced by safe values
  std::uint64_t clamped = 0;         ///< set-points clamped to a device range
  std::uint64_t unfed_periods = 0;   ///< periods in which the ODrive watchdog was not fed
  std::uint64_t late_replies = 0;    ///< replies that came in a period that asked for nothing
  std::uint64_t safe_reasserts = 0;  ///< periods in kError in which the safe command was rewritten
  float duty_readback = -1.0f;       ///< last ESCON duty read back (-1: no readback) [-]
  odrive::Error last_odrive_error = odrive::Error::kNone;  ///< the most recent ODrive error
};

/// The prototype lift over its real device protocols. See the file comment.
template <typename S = double>
class PrototypeActuator final : public Actuator<S> {
 public:
  /// Drives `dev` with `cfg`, times everything on `clock` (all outlive the actuator).
  PrototypeActuator(const PrototypeDevices& dev, const PrototypeConfig& cfg, Clock& clock) noexcept
      : dev_(dev),
        cfg_(cfg),
        clock_(clock),
        odrive_(*dev.odrive),
        escon_(*dev.escon_pwm, *dev.escon_enable, *dev.escon_ready),
        servo_(*dev.servo_pwm),
        cell_(*dev.load_cell),
        enc1_(*dev.em1_counter),
        enc2_(dev.em2_counter != nullptr ? *dev.em2_counter : *dev.em1_counter) {}

  /// FaultFlag bits latched so far (cleared by clear_error() / configure()). @rt_safe
  std::uint32_t faults() const noexcept override { return faults_; }
  /// Counters.
  const PrototypeStats& stats() const noexcept { return stats_; }
  /// The configuration.
  const PrototypeConfig& config() const noexcept { return cfg_; }
  /// The link budget computed by configure().
  const PrototypeLinkBudget& link_budget() const noexcept { return budget_; }
  /// The ODrive driver (diagnostics).
  const odrive::OdriveAsciiDriver& odrive() const noexcept { return odrive_; }
  /// The message of the last device failure (Status text, for logs; "" when none).
  const char* last_message() const noexcept { return message_.message; }
  /// Time at which the first fault bit was latched [us] (kNoStamp: none).
  Tick first_fault_time() const noexcept { return first_fault_; }
  /// The bus voltage read by configure() [V].
  float vbus() const noexcept { return vbus_; }

 protected:
  /// Opens and checks every device (see the file comment); refuses a link budget that does
  /// not fit.
  IoStatus on_configure() noexcept override {
    faults_ = kFaultNone;
    first_fault_ = kNoStamp;
    stats_ = PrototypeStats{};
    pending_error_ = nullptr;
    duty_mismatch_ = 0;
    if (dev_.odrive == nullptr || dev_.escon_pwm == nullptr || dev_.escon_enable == nullptr ||
        dev_.escon_ready == nullptr || dev_.servo_pwm == nullptr || dev_.load_cell == nullptr ||
        dev_.em1_counter == nullptr ||
        (cfg_.em2_source == Em2Source::kCounter && dev_.em2_counter == nullptr)) {
      return refuse(IoStatus::kNotOpen, "prototype: a device is missing", kFaultNone);
    }
    Status s = cfg_.validate();
    if (!s.ok()) return refuse(IoStatus::kError, s, "prototype: invalid configuration");
    s = prototype_link_budget(cfg_.odrive, budget_);
    if (!s.ok()) return refuse(IoStatus::kError, s, "prototype: link budget does not fit");
    // Brake first: the servo holds the safe (closed) angle from now on.
    s = servo_.open(cfg_.servo);
    if (s.ok()) s = servo_.set_angle(cfg_.safe_brake_angle);
    if (!s.ok()) return refuse(IoStatus::kError, s, "brake servo did not open", kFaultBrake);
    s = escon_.open(cfg_.escon);
    if (!s.ok()) return refuse(IoStatus::kError, s, "ESCON PWM did not open", kFaultEm1Driver);
    bool ready = false;
    s = escon_.ready(ready);
    if (!s.ok() || !ready) {
      return refuse(IoStatus::kError, s, "ESCON not ready (fault output active)", kFaultEm1Driver);
    }
    if (dev_.estop != nullptr) {
      bool level = false;
      s = dev_.estop->get(level);
      if (!s.ok() || level == cfg_.estop_active_high)
        return refuse(IoStatus::kError, s, "E-stop pressed (or its input unreadable)", kFaultEstop);
    }
    s = enc1_.open(cfg_.em1_encoder);
    if (!s.ok()) return refuse(IoStatus::kError, s, "EM1 encoder did not open", kFaultEncoder);
    if (cfg_.em2_source == Em2Source::kCounter) {
      s = enc2_.open(cfg_.em2_encoder);
      if (!s.ok()) return refuse(IoStatus::kError, s, "EM2 encoder did not open", kFaultEncoder);
    }
    s = cell_.open(cfg_.load_cell, clock_.now());
    if (!s.ok()) return refuse(IoStatus::kError, s, "load cell did not open", kFaultLoadCell);
    s = odrive_.configure(cfg_.odrive);
    if (s.ok()) s = odrive_.open();
    if (!s.ok()) return refuse(IoStatus::kError, s, "ODrive UART did not open", kFaultCommLost);
    bool cut = false;
    const odrive::Result r =
        odrive_.read_property("vbus_voltage", clock_.now(), cfg_.config_timeout, vbus_, cut);
    if (!r.ok()) {
      return refuse(r.error == odrive::Error::kNoReply ? IoStatus::kTimeout : IoStatus::kError,
                    r.status, "ODrive did not answer 'r vbus_voltage'", kFaultCommLost);
    }
    if (!(vbus_ >= cfg_.min_vbus)) {
      message_ = Status::failure(Code::kError, "odrive: vbus_voltage below min_vbus");
      return refuse(IoStatus::kError, message_, "ODrive bus voltage below min_vbus",
                    kFaultPowerLoss);
    }
    return IoStatus::kOk;
  }

  /// Enables the ESCON, sets up the ODrive (errors cleared, watchdog, closed loop), waits for
  /// the first load-cell sample and sends the first request.
  IoStatus on_activate() noexcept override {
    const odrive::ProtocolConfig& pc = cfg_.odrive.protocol;
    const std::uint8_t ax = cfg_.odrive.axes[0];
    odrive::Line l;
    // The ESCON first: EM1 holds at 0 while the ODrive is set up.
    Status es = escon_.enable(true);
    if (es.ok()) es = escon_.write(0.0f, clock_.now());
    if (!es.ok()) return refuse(IoStatus::kError, es, "ESCON did not enable", kFaultEm1Driver);
    // Clear errors (`sc`, no reply), then watchdog, then closed loop.
    odrive::format_clear_errors(pc, l);
    Status s = odrive_.is_open() ? Status::success() : Status::failure(Code::kNotOpen, "closed");
    if (s.ok()) {
      const Tick now = clock_.now();
      s = dev_.odrive->write(l.bytes(), l.size, now + cfg_.config_timeout);
    }
    if (!s.ok()) return refuse(IoStatus::kError, s, "ODrive UART write failed", kFaultCommLost);
    odrive::Result r = write_axis("config.watchdog_timeout", cfg_.watchdog_timeout);
    if (r.ok()) r = write_axis("config.enable_watchdog", 1.0f);
    if (r.ok()) r = write_axis("requested_state", static_cast<float>(odrive::kAxisStateClosedLoop));
    if (!r.ok())
      return refuse(IoStatus::kError, r.status, "ODrive refused the set-up", kFaultCommLost);
    char prop[32] = "axis0.current_state";
    prop[4] = static_cast<char>('0' + ax);
    float state = 0.0f;
    bool cut = false;
    r = odrive_.read_property(prop, clock_.now(), cfg_.config_timeout, state, cut);
    if (!r.ok() || state != static_cast<float>(odrive::kAxisStateClosedLoop)) {
      return refuse(IoStatus::kError, r.status, "ODrive axis did not enter closed loop",
                    kFaultEm2Driver);
    }
    // The load cell's first sample (after its settling conversions), polled, never blocking.
    const Tick t0 = clock_.now();
    Hx711Sample smp;
    bool fresh = false;
    while (!fresh) {
      s = cell_.poll(clock_.now(), smp, fresh);
      if (!s.ok() || clock_.now() - t0 > cfg_.load_cell_first_sample) {
        return refuse(IoStatus::kTimeout, s, "load cell sent no sample", kFaultLoadCell);
      }
      if (!fresh) clock_.sleep_until(clock_.now() + 1000);
    }
    note_sample(smp);
    // The first split-phase request, so that the first read() has feedback.
    const Tick now = clock_.now();
    r = odrive_.send({{0.0f, 0.0f}}, now, now + cfg_.tx_budget);
    if (!r.ok())
      return refuse(IoStatus::kError, r.status, "ODrive UART write failed", kFaultCommLost);
    period_ = 0;
    last_request_ = odrive::Request::kFeedback;
    resync_ = false;
    unfed_ = false;
    return IoStatus::kOk;
  }

  /// Safe command first, then ODrive idle and watchdog off, ESCON disabled.
  IoStatus on_deactivate() noexcept override {
    write_safe();
    idle_odrive();
    escon_.enable(false);
    return IoStatus::kOk;
  }

  /// Forgets the latched faults.
  void on_clear_error() noexcept override {
    faults_ = kFaultNone;
    first_fault_ = kNoStamp;
    pending_error_ = nullptr;
  }

  /// One period's measurements (see the file comment). @rt_safe
  IoStatus do_read(Measurements<S>& out) noexcept override {
    const Tick now = clock_.now();
    ++stats_.periods;
    IoStatus st = IoStatus::kOk;
    out = Measurements<S>{};
    out.time = now;
    // E-stop first: it does not depend on the UART or any other device.
    if (dev_.estop != nullptr) {
      bool level = false;
      const Status es = dev_.estop->get(level);
      if (!es.ok() || level == cfg_.estop_active_high) {
        if (!es.ok()) message_ = es;  // an unreadable E-stop counts as pressed
        latch(kFaultEstop, now);
        pending_status_ = IoStatus::kError;
        pending_error_ = "E-stop pressed (or its input unreadable)";
      }
    }
    // ODrive: the replies to the last period's requests.
    if (odrive_.pending()) {
      const odrive::Result r = odrive_.receive(now + cfg_.rx_wait);
      const odrive::AxisState& a = odrive_.axis(0);
      stats_.odrive_retries = a.retries;
      if (!r.ok()) {
        ++stats_.odrive_errors;
        stats_.last_odrive_error = r.error;
        message_ = r.status;
        st = to_code(r.error) == Code::kTimeout ? IoStatus::kTimeout : IoStatus::kError;
        latch(kFaultCommLost, now);
        if (r.error == odrive::Error::kLateReply) ++stats_.late_replies;
        // After a missing reply the next period asks nothing: a late one shows up as such.
        if (r.error == odrive::Error::kNoReply || r.error == odrive::Error::kNoLineEnd)
          resync_ = true;
        if (a.consecutive_errors >= cfg_.comm_error_periods) {
          pending_error_ =
              stats_.late_replies > 0 ? "ODrive replies too late for the control period"
              : r.error == odrive::Error::kNoReply || r.error == odrive::Error::kNoLineEnd
                  ? "ODrive stopped answering (UART cut, unplugged or bad checksums)"
                  : "ODrive replies unusable (garbled bytes or device error strings)";
          pending_status_ = st;
        }
      } else if (last_request_ != odrive::Request::kNone && !a.fresh && a.consecutive_errors > 0) {
        resync_ = true;  // a tolerated missing reply: ask nothing next period
      } else if (last_request_ == odrive::Request::kAxisError) {
        ++stats_.status_queries;
        if (a.axis_error != 0u) {
          latch(kFaultEm2Driver, now);
          pending_status_ = IoStatus::kError;
          pending_error_ = (a.axis_error & odrive::kAxisErrorWatchdogExpired) != 0u
                               ? "ODrive watchdog expired: EM2 disarmed"
                               : "ODrive axis error: EM2 disarmed";
        }
      }
    }
    // EM2 angle and speed.
    if (cfg_.em2_source == Em2Source::kOdrive) {
      const odrive::AxisState& a = odrive_.axis(0);
      out.theta2 = S(a.feedback.position);
      out.w2 = S(a.feedback.velocity);
      out.encoder_stamp = a.stamp == kNoStamp ? now : a.stamp;
    } else {
      EncoderReading e;
      const Status s = enc2_.read(e);
      if (!s.ok()) encoder_fault(s, now);
      out.theta2 = S(e.angle);
      out.w2 = S(e.speed);
      out.encoder_stamp = e.stamp;
    }
    // EM1.
    {
      EncoderReading e;
      const Status s = enc1_.read(e);
      if (!s.ok()) encoder_fault(s, now);
      out.theta1 = S(e.angle);
      out.w1 = S(e.speed);
      if (e.stamp < out.encoder_stamp) out.encoder_stamp = e.stamp;
    }
    // ESCON ready (a drive that dropped ready has disabled its bridge).
    bool ready = true;
    const Status rs = escon_.ready(ready);
    if (!rs.ok() || !ready) {
      if (!rs.ok()) message_ = rs;
      latch(kFaultEm1Driver, now);
      pending_status_ = IoStatus::kError;
      pending_error_ = "ESCON dropped its ready output (EM1 drive fault)";
    }
    check_duty_readback(now);
    // Load cell: poll, never wait.
    Hx711Sample smp;
    bool fresh = false;
    const Status ls = cell_.poll(now, smp, fresh);
    if (!ls.ok()) {
      message_ = ls;
      latch(kFaultLoadCell, now);
      pending_status_ = IoStatus::kError;
      pending_error_ = "load cell stale (HX711 not ready past its timeout)";
    } else if (fresh) {
      note_sample(smp);
      if (smp.saturated || (cfg_.stuck_samples > 0 && same_raw_ >= cfg_.stuck_samples)) {
        latch(kFaultLoadCell, now);
        pending_status_ = IoStatus::kError;
        pending_error_ = smp.saturated ? "load cell saturated (HX711 input out of range)"
                                       : "load cell stuck (identical conversions)";
      }
    }
    const Hx711Sample& last = cell_.last();
    out.force = S(last.force);
    out.force_stamp = last.stamp;
    out.faults = faults_;
    return st;
  }

  /// One period's commands; a pending permanent fault moves to kError afterwards. @rt_safe
  IoStatus do_write(const Command<S>& cmd) noexcept override {
    const Tick now = clock_.now();
    IoStatus st = IoStatus::kOk;
    // EM2 first (the UART is the slowest link), split phase: this period's requests.
    const float tau =
        sanitize(static_cast<float>(cmd.em2_torque), 0.0f, cfg_.odrive.protocol.max_abs_torque);
    const bool healthy = faults_ == kFaultNone;
    odrive::SendOptions opt;
    // Fed only while healthy; once unhealthy one last `c 0` zeroes the set-point.
    opt.feed = healthy || !unfed_;
    if (!healthy && !unfed_) unfed_ = true;
    if (!opt.feed) ++stats_.unfed_periods;
    ++period_;
    opt.request =
        period_ % cfg_.status_every == 0 ? odrive::Request::kAxisError : odrive::Request::kFeedback;
    if (resync_) opt.request = odrive::Request::kNone;
    resync_ = false;
    last_request_ = opt.request;
    const odrive::Result r =
        odrive_.send({{healthy ? tau : 0.0f, 0.0f}}, now, now + cfg_.tx_budget, opt);
    if (!r.ok()) {
      message_ = r.status;
      stats_.last_odrive_error = r.error;
      latch(kFaultCommLost, now);
      st = IoStatus::kError;
    }
    // EM1: the ESCON's set value (velocity mode only; torque mode is not wired).
    float w1 = sanitize(static_cast<float>(cmd.em1_velocity), 0.0f, cfg_.escon.max);
    if (cmd.em1_mode != Em1Mode::kVelocity) w1 = 0.0f;
    Status s = escon_.write(w1, now);
    if (!s.ok() && s.code != Code::kInvalidArgument) {
      message_ = s;
      latch(kFaultEm1Driver, now);
      st = IoStatus::kError;
    }
    // Brake servo.
    s = servo_.set_angle(
        sanitize(static_cast<float>(cmd.brake_angle), cfg_.safe_brake_angle, 1e30f));
    if (!s.ok() && s.code != Code::kInvalidArgument) {
      message_ = s;
      latch(kFaultBrake, now);
      st = IoStatus::kError;
    } else if (s.code == Code::kInvalidArgument) {
      ++stats_.clamped;
    }
    if (pending_error_ != nullptr) {
      // A permanent fault: the controller's command (its safe state) went out above; from now
      // on the actuator holds the safe state itself.
      write_safe();
      this->set_error(pending_status_, pending_error_, faults_);
    }
    return st;
  }

  /// In kError, every period: the safe command is written again (brake pulse, EM1 at 0), so that
  /// a servo or timer that lost its state in a brown-out gets it back within one period.
  /// @rt_safe
  void on_error_period() noexcept override {
    ++stats_.safe_reasserts;
    write_safe();
  }

 private:
  odrive::Result write_axis(const char* suffix, float value) noexcept {
    char prop[48] = "axis0.";
    prop[4] = static_cast<char>('0' + cfg_.odrive.axes[0]);
    std::size_t i = 6;
    for (; *suffix != '\0' && i + 1 < sizeof prop; ++suffix) prop[i++] = *suffix;
    prop[i] = '\0';
    return odrive_.write_property(prop, value, clock_.now(), cfg_.config_timeout);
  }

  // The safe command on every device: brake closed, EM1 holding at 0, EM2 0 (one last `c 0`,
  // which also feeds the watchdog once; later periods do not feed it).
  void write_safe() noexcept {
    servo_.set_angle(cfg_.safe_brake_angle);
    if ((faults_ & kFaultEm1Driver) != 0u) {
      escon_.write(0.0f, clock_.now());
      escon_.enable(false);
    } else {
      escon_.write(0.0f, clock_.now());
    }
    if (odrive_.is_open() && !unfed_) {
      odrive::Line l;
      if (odrive::format_torque(cfg_.odrive.protocol, cfg_.odrive.axes[0], 0.0f, l).ok()) {
        const Tick now = clock_.now();
        dev_.odrive->write(l.bytes(), l.size, now + cfg_.tx_budget);
      }
      unfed_ = true;
    }
  }

  void idle_odrive() noexcept {
    if (!odrive_.is_open()) return;
    write_axis("requested_state", static_cast<float>(odrive::kAxisStateIdle));
    write_axis("config.enable_watchdog", 0.0f);
  }

  static float sanitize(float v, float safe, float limit) noexcept {
    if (!ascii::is_finite(v)) return safe;
    return v > limit ? limit : (v < -limit ? -limit : v);
  }

  void note_sample(const Hx711Sample& smp) noexcept {
    ++stats_.load_samples;
    same_raw_ = (have_raw_ && smp.raw == last_raw_) ? same_raw_ + 1u : 0u;
    last_raw_ = smp.raw;
    have_raw_ = true;
  }

  // The ESCON's set-value line read back: a duty outside the 10..90 % range (a line stuck low
  // or high: no edges) at once, an in-range mismatch with the last commanded duty for
  // duty_mismatch_periods periods in a row -> EM1 fault (the ESCON is then disabled).
  void check_duty_readback(Tick now) noexcept {
    if (dev_.escon_duty_in == nullptr) return;
    float d = -1.0f;
    const Status s = dev_.escon_duty_in->read_duty(d);
    stats_.duty_readback = d;
    const float tol = cfg_.duty_tolerance;
    const bool outside = !s.ok() || !ascii::is_finite(d) || d < cfg_.escon.min_duty - tol ||
                         d > cfg_.escon.max_duty + tol;
    const float diff = d - escon_.duty();
    duty_mismatch_ = outside || diff > tol || diff < -tol ? duty_mismatch_ + 1u : 0u;
    if (outside || duty_mismatch_ >= cfg_.duty_mismatch_periods) {
      if (!s.ok()) message_ = s;
      latch(kFaultEm1Driver, now);
      pending_status_ = IoStatus::kError;
      pending_error_ = outside ? "ESCON set-value line stuck (duty outside 10..90 %)"
                               : "ESCON set-value line differs from the commanded duty";
    }
  }

  void encoder_fault(const Status& s, Tick now) noexcept {
    message_ = s;
    latch(kFaultEncoder, now);
  }

  void latch(std::uint32_t bits, Tick now) noexcept {
    if (faults_ == kFaultNone) first_fault_ = now;
    faults_ |= bits;
  }

  IoStatus refuse(IoStatus st, const char* cause, std::uint32_t bits) noexcept {
    faults_ |= bits;
    this->set_error(st, cause, faults_);
    return st;
  }
  IoStatus refuse(IoStatus st, const Status& s, const char* cause,
                  std::uint32_t bits = 0) noexcept {
    if (!s.ok()) message_ = s;
    return refuse(st, cause, bits);
  }

  PrototypeDevices dev_;
  PrototypeConfig cfg_;
  Clock& clock_;
  odrive::OdriveAsciiDriver odrive_;
  Escon escon_;
  Servo servo_;
  Hx711 cell_;
  Encoder enc1_;
  Encoder enc2_;
  PrototypeLinkBudget budget_{};
  PrototypeStats stats_{};
  Status message_{};
  std::uint32_t faults_ = kFaultNone;
  Tick first_fault_ = kNoStamp;
  const char* pending_error_ = nullptr;
  IoStatus pending_status_ = IoStatus::kError;
  std::uint64_t period_ = 0;
  odrive::Request last_request_ = odrive::Request::kFeedback;
  bool resync_ = false;
  bool unfed_ = false;
  float vbus_ = 0.0f;
  std::int32_t last_raw_ = 0;
  bool have_raw_ = false;
  std::uint32_t same_raw_ = 0;
  std::uint32_t duty_mismatch_ = 0;
};

}  // namespace dualmotor::hw
