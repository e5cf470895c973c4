// SPDX-License-Identifier: MIT
// The virtual prototype: PrototypeActuator over a real pty against simulated devices.
#include "virtual/virtual_prototype.hpp"

#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "dualmotor/control/lift_task.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/loop.hpp"
#include "dualmotor/platform/linux/monotonic_clock.hpp"
#include "dualmotor/sim/runner.hpp"

namespace dualmotor::hw::vp {
namespace {

constexpr double kTwoPi = 6.283185307179586476925;
constexpr int kPtyWaitMs = 2000;  // real-time bound for bytes to cross the pty

int queued(int fd) noexcept {
  int n = 0;
  if (::ioctl(fd, FIONREAD, &n) != 0) return -1;
  return n;
}

}  // namespace

PrototypeConfig default_prototype_config(const LiftConfig<double>& lift, Tick period) {
  PrototypeConfig c;
  c.odrive.period = period;
  c.odrive.baud = 115200;
  c.config_timeout = 5000;
  c.safe_brake_angle = static_cast<float>(lift.brake.angle_max);
  const ActuatorParams<double> p = prototype_params<double>();
  c.escon.max = static_cast<float>(1.5 * p.em1.no_load_speed());
  c.odrive.protocol.max_abs_torque = static_cast<float>(std::max(1.0, 2.0 * p.em2.peak_torque));
  c.load_cell.rate = 80.0f;
  c.load_cell.calibration.offset = 0.0f;
  c.load_cell.calibration.scale = 0.01f;  // 10 mN per count
  c.em1_encoder.counts_per_revolution = 2000;
  c.em2_encoder.counts_per_revolution = 8192;
  return c;
}

// ---- simulated devices ----

Status SimDevices::SimHx711::ready(bool& is_ready) noexcept {
  if (silent) {
    is_ready = false;
    return Status::success();
  }
  Measurements<double> m;
  sim.measure(m);
  is_ready = m.force_stamp != kNoStamp && m.force_stamp != last_stamp;
  return Status::success();
}

Status SimDevices::SimHx711::read(int pulses, std::uint32_t& raw24) noexcept {
  (void)pulses;
  Measurements<double> m;
  sim.measure(m);
  last_stamp = m.force_stamp;
  if (!stuck) {
    double r = std::round(static_cast<double>(cal.raw(static_cast<float>(m.force))));
    r = std::min(8388607.0, std::max(-8388608.0, r));
    last_raw = static_cast<std::uint32_t>(static_cast<std::int32_t>(r)) & 0xFFFFFFu;
  }
  raw24 = last_raw;
  return Status::success();
}

Status SimDevices::SimCounter::read(std::uint32_t& count, Tick& stamp) noexcept {
  const double theta = motor == 1 ? sim.plant().theta1() : sim.plant().theta2();
  const auto c = static_cast<std::int64_t>(std::floor(theta * counts_per_rev / kTwoPi));
  count = static_cast<std::uint32_t>(static_cast<std::uint64_t>(c)) + offset;  // wraps mod 2^32
  stamp = sim.now();
  return Status::success();
}

SimDevices::SimDevices(sim::SimulatedActuator<double>& sim, const PrototypeConfig& host)
    : sim_(sim),
      host_(host),
      emu_(emu::OdriveEmulator::Config{false, 24.0}),
      cell_(sim, host.load_cell.calibration),
      enc1_(sim, 1, static_cast<double>(host.em1_encoder.counts_per_revolution)),
      enc2_(sim, 2, static_cast<double>(host.em2_encoder.counts_per_revolution)) {
  escon_ready_.set_level(host.escon.ready_active_high);
  estop_.set_level(!host.estop_active_high);  // released
}

Status SimDevices::open() { return pty_.open(); }

float SimDevices::line_duty() const noexcept {
  return duty_stuck_ >= 0.0f ? duty_stuck_ : escon_pwm_.duty();
}

Status SimDevices::LineReadback::read_duty(float& duty) noexcept {
  duty = dev.line_duty();
  return Status::success();
}

void SimDevices::set_estop(bool pressed) noexcept {
  estop_.set_level(pressed == host_.estop_active_high);
}

void SimDevices::set_servo_brownout(bool on) noexcept {
  if (on && !brownout_) servo_pwm_.reset_output();
  brownout_ = on;
}

void SimDevices::set_power_loss(bool off) noexcept {
  power_off_ = off;
  sim_.set_power(!off);
  emu_.set_unplugged(off);
  escon_ready_.set_level(off ? !host_.escon.ready_active_high : host_.escon.ready_active_high);
  cell_.silent = off;
  if (off) servo_pwm_.reset_output();
}

void SimDevices::set_load_cell_stuck(bool s) noexcept { cell_.stuck = s; }

PrototypeDevices SimDevices::devices(ByteStream& odrive_stream) noexcept {
  PrototypeDevices d;
  d.odrive = &odrive_stream;
  d.escon_pwm = &escon_pwm_;
  d.escon_enable = &escon_enable_;
  d.escon_ready = &escon_ready_;
  d.servo_pwm = &servo_pwm_;
  d.load_cell = &cell_;
  d.em1_counter = &enc1_;
  d.em2_counter = &enc2_;
  d.estop = &estop_;
  d.escon_duty_in = &duty_in_;
  return d;
}

bool SimDevices::exchange_in(Tick now) noexcept {
  std::uint8_t buf[512];
  bool ok = true;
  int waited = 0;
  while (host_read_ < host_written_) {
    const ssize_t r = ::read(pty_.master(), buf, sizeof buf);
    if (r > 0) {
      host_read_ += static_cast<std::uint64_t>(r);
      emu_.receive(buf, static_cast<std::size_t>(r), now);
      continue;
    }
    if (r < 0 && errno == EINTR) continue;
    if (waited >= kPtyWaitMs) {
      ok = false;
      ++stalls_;
      host_read_ = host_written_;  // give up on these bytes
      break;
    }
    pollfd p{pty_.master(), POLLIN, 0};
    ::poll(&p, 1, 1);
    ++waited;
  }
  emu_.update(now);
  return ok;
}

bool SimDevices::exchange_out(Tick now) noexcept {
  std::uint8_t buf[512];
  bool ok = true;
  for (;;) {
    const std::size_t n = emu_.transmit(buf, sizeof buf, now);
    if (n == 0) break;
    const int q0 = queued(pty_.slave());
    std::size_t done = 0;
    int waited = 0;
    while (done < n) {
      const ssize_t w = ::write(pty_.master(), buf + done, n - done);
      if (w > 0) {
        done += static_cast<std::size_t>(w);
        continue;
      }
      if (w < 0 && errno == EINTR) continue;
      if (waited++ >= kPtyWaitMs) break;
      pollfd p{pty_.master(), POLLOUT, 0};
      ::poll(&p, 1, 1);
    }
    device_written_ += done;
    // Wait until the bytes are readable on the slave (the pty moves them asynchronously).
    waited = 0;
    while (q0 >= 0 && queued(pty_.slave()) < q0 + static_cast<int>(done)) {
      if (waited++ >= kPtyWaitMs) {
        ok = false;
        ++stalls_;
        break;
      }
      ::usleep(50);
    }
    if (done < n) {
      ok = false;
      break;
    }
  }
  return ok;
}

void SimDevices::apply_outputs() noexcept {
  Command<double> c;
  // ESCON: velocity set value from the duty (0.1 % steps), bridge on while enabled and ready.
  const bool enabled = escon_enable_.level() == host_.escon.enable_active_high;
  bool ready = false;
  escon_ready_.get(ready);
  ready = ready == host_.escon.ready_active_high;
  const bool em1_on = enabled && ready && escon_pwm_.is_open() && !power_off_ && !escon_silent_off_;
  const float line = line_duty();
  const float duty = quantize_duty_ ? std::round(line * 1000.0f) / 1000.0f : line;
  c.em1_mode = Em1Mode::kVelocity;
  c.em1_velocity = em1_on ? static_cast<double>(escon_value(host_.escon, duty)) : 0.0;
  // ODrive axis 0 = EM2: torque while armed, freewheeling (bridge off) when disarmed.
  const emu::OdriveAxisEmu& a = emu_.axis(0);
  const bool em2_on = a.armed();
  c.em2_torque = a.output_torque();
  // Servo: the angle of the pulse; no pulses = limp.
  const bool servo_on =
      servo_pwm_.is_open() && servo_pwm_.pulse_us() > 0.0f && !brownout_ && !power_off_;
  c.brake_angle = servo_on ? static_cast<double>(servo_angle(host_.servo, servo_pwm_.pulse_us()))
                           : sim_.last_command().brake_angle;
  sim_.apply(c);
  std::uint32_t off = kFaultNone;
  if (!em1_on) off |= kFaultEm1Driver;
  if (!em2_on) off |= kFaultEm2Driver;
  if (!servo_on) off |= kFaultBrake;
  if (off != bridges_off_) {
    sim_.clear_faults(bridges_off_ & ~off);
    sim_.inject_faults(off & ~bridges_off_);
    bridges_off_ = off;
  }
  if (em2_on) was_armed_ = true;
}

bool SimDevices::service(Tick now) noexcept {
  emu::OdriveAxisEmu& a = emu_.axis(0);
  a.physics.position = sim_.plant().theta2();
  a.physics.velocity = sim_.plant().w2();
  const bool in = exchange_in(now);
  if (was_armed_ && !a.armed() && disarmed_at_ == kNoStamp) disarmed_at_ = now;
  apply_outputs();
  const bool out = exchange_out(now);
  return in && out;
}

void SimDevices::advance_to(Tick deadline) noexcept {
  service(sim_.now());
  sim_.advance_to(deadline);
  service(sim_.now());
}

// ---- the host's stream ----

Status LockstepStream::write(const std::uint8_t* data, std::size_t n, Tick deadline,
                             std::size_t* written) noexcept {
  std::size_t w = 0;
  const Status s = port_.write(data, n, deadline, &w);
  dev_.host_wrote(w);
  if (written != nullptr) *written = w;
  return s;
}

Status LockstepStream::read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                            Tick deadline) noexcept {
  constexpr Tick kStep = 250;  // the device side runs every 250 us while the host waits
  for (;;) {
    dev_.service(clock_.now());
    const Status s = port_.read(data, cap, got, clock_.now());
    if (!s.ok() || got > 0) return s;
    const Tick now = clock_.now();
    if (now >= deadline) return Status::success();
    dev_.advance_to(std::min(deadline, now + kStep));
  }
}

// ---- logs ----

std::vector<ModeSwitch> mode_switches(const TrialLog& log) {
  std::vector<ModeSwitch> out;
  for (const TrialRow& r : log.rows) {
    if (out.empty() || out.back().mode != r.mode) out.push_back(ModeSwitch{r.mode, r.t});
  }
  return out;
}

double fall_distance(const TrialLog& log) {
  const int arrest = static_cast<int>(Mode::kFallArrest);
  double y0 = 0, ymin = 0;
  bool in = false, seen = false;
  for (const TrialRow& r : log.rows) {
    if (r.mode == arrest) {
      if (!in && !seen) {
        y0 = r.patient_y;
        ymin = y0;
        seen = true;
      }
      in = true;
      if (r.patient_y < ymin) ymin = r.patient_y;
    } else if (in) {
      break;
    }
  }
  return seen ? y0 - ymin : -1.0;
}

Comparison compare(const TrialLog& vp, const TrialLog& direct) {
  Comparison c;
  const auto a = mode_switches(vp), b = mode_switches(direct);
  c.same_modes = a.size() == b.size();
  for (std::size_t i = 0; c.same_modes && i < a.size(); ++i) {
    if (a[i].mode != b[i].mode) c.same_modes = false;
    // The first row's time differs by the power-up: compare the real switches only.
    if (i == 0) continue;
    const double dt = std::abs(a[i].t - b[i].t);
    if (a[i - 1].mode == static_cast<int>(Mode::kFallRecovery)) {
      c.recovery_end_dt = std::max(c.recovery_end_dt, dt);
    } else {
      c.max_switch_dt = std::max(c.max_switch_dt, dt);
    }
  }
  double sum = 0;
  std::size_t j = 0;
  const int assist = static_cast<int>(Mode::kAssistance);
  for (const TrialRow& r : vp.rows) {
    while (j + 1 < direct.rows.size() &&
           std::abs(direct.rows[j + 1].t - r.t) <= std::abs(direct.rows[j].t - r.t))
      ++j;
    if (direct.rows.empty()) break;
    const TrialRow& d = direct.rows[j];
    if (r.mode != assist || d.mode != assist) continue;
    const double e = r.force_true - d.force_true;
    sum += e * e;
    c.force_max = std::max(c.force_max, std::abs(e));
    ++c.force_samples;
  }
  c.force_rms = c.force_samples > 0 ? std::sqrt(sum / static_cast<double>(c.force_samples)) : 0;
  c.fall_distance_vp = fall_distance(vp);
  c.fall_distance_sim = fall_distance(direct);
  return c;
}

namespace {

// The operator's schedule as OperatorInput, at most one request per period, in order (the
// same rules as sim::ScenarioRunner).
class Schedule final : public OperatorSource<double> {
 public:
  Schedule(const sim::Scenario& s, const sim::SimulatedActuator<double>& sim,
           const LiftController<double>& ctrl)
      : s_(s), sim_(sim), ctrl_(ctrl) {}
  OperatorInput<double> next(const Measurements<double>& m) noexcept override {
    (void)m;
    const double t = sim_.time();
    const double half = 0.5 / s_.sim.control_rate;
    while (next_ < s_.event_count && s_.events[next_].time <= t + half) {
      const sim::OperatorEvent& e = s_.events[next_++];
      switch (e.action) {
        case sim::OperatorAction::kAssist:
          push(Request::kSetUnloadingForce, e.value);
          if (ctrl_.status().mode != Mode::kAssistance) push(Request::kSwitchToAssistance, 0);
          break;
        case sim::OperatorAction::kTransfer:
          push(Request::kSwitchToTransfer, 0);
          break;
        case sim::OperatorAction::kMove: {
          const double v = ctrl_.config().transfer_speed;
          jog_ = v > 0 ? e.value / v : 0.0;
          break;
        }
        case sim::OperatorAction::kStop:
          jog_ = 0;
          push(Request::kStop, 0);
          break;
        case sim::OperatorAction::kSetMass:
          push(Request::kSetPatientMass, e.value);
          break;
        case sim::OperatorAction::kReset:
          push(Request::kReset, 0);
          break;
      }
    }
    OperatorInput<double> op;
    if (n_ > 0) {
      op.request = q_[head_].first;
      op.value = q_[head_].second;
      head_ = (head_ + 1) % kQ;
      --n_;
    }
    op.jog = jog_;
    return op;
  }

 private:
  static constexpr std::size_t kQ = 16;
  void push(Request r, double v) noexcept {
    if (n_ >= kQ) return;
    q_[(head_ + n_) % kQ] = {r, v};
    ++n_;
  }
  const sim::Scenario& s_;
  const sim::SimulatedActuator<double>& sim_;
  const LiftController<double>& ctrl_;
  std::size_t next_ = 0;
  std::pair<Request, double> q_[kQ] = {};
  std::size_t head_ = 0, n_ = 0;
  double jog_ = 0;
};

Tick period_of(const sim::Scenario& s) {
  return static_cast<Tick>(std::llround(1e6 / s.sim.control_rate));
}

}  // namespace

// ---- the whole ----

struct VirtualPrototype::Impl final : public LoopObserver<double> {
  Impl(const sim::Scenario& s, const sim::SimConfig& sc, const LiftConfig<double>& lift,
       const RunOptions& o)
      : scenario(s),
        opt(o),
        host(make_host(lift, s, o)),
        simu(sc),
        dev(simu, host),
        clock(simu, dev),
        port(serial_config(dev, o), clock),
        stream(port, dev, clock),
        act(devices_for(dev, stream, o), host, clock),
        ctrl(lift),
        schedule(scenario, simu, ctrl),
        task(ctrl, &schedule),
        loop(act, clock, loop_config(s)) {}

  static PrototypeConfig make_host(const LiftConfig<double>& lift, const sim::Scenario& s,
                                   const RunOptions& o) {
    PrototypeConfig c = default_prototype_config(lift, period_of(s));
    c.odrive.protocol.checksum = o.checksum;
    c.odrive.baud = o.baud;
    c.em2_source = o.em2_source;
    return c;
  }
  static PrototypeDevices devices_for(SimDevices& d, ByteStream& s, const RunOptions& o) {
    PrototypeDevices p = d.devices(s);
    if (!o.estop) p.estop = nullptr;
    if (!o.duty_readback) p.escon_duty_in = nullptr;
    return p;
  }
  static platform::SerialConfig serial_config(const SimDevices& d, const RunOptions& o) {
    platform::SerialConfig c;
    c.path = d.tty();  // filled when the pty opens (stable storage)
    c.baud = o.baud;
    return c;
  }
  static LoopConfig loop_config(const sim::Scenario& s) {
    LoopConfig c;
    c.period = period_of(s);
    return c;
  }

  void on_period(const PeriodRecord<double>& r, const Actuator<double>& a) noexcept override {
    (void)a;
    ActuatorTruth t;
    simu.truth(t);
    const LiftStatus<double>& st = ctrl.status();
    TrialRow row;
    row.t = t.time;
    row.mode = static_cast<int>(st.mode);
    row.force_true = t.force;
    row.force_meas = r.m.force;
    row.force_desired = st.force_desired;
    row.patient_y = t.patient_y;
    row.x0 = t.x0;
    row.brake_cmd = r.command.brake_angle;
    row.brake_torque = t.brake_torque;
    row.faults = r.m.faults;
    row.v0 = t.v0;
    row.w1 = t.w1;
    row.em1_mode = static_cast<int>(r.command.em1_mode);
    row.em1_velocity = r.command.em1_velocity;
    row.em2_torque = r.command.em2_torque;
    row.finite = std::isfinite(r.command.em1_velocity) && std::isfinite(r.command.em1_torque) &&
                 std::isfinite(r.command.em2_torque) && std::isfinite(r.command.brake_angle) &&
                 std::isfinite(r.command.brake_torque);
    if (log->rows.size() < log->rows.capacity()) log->rows.push_back(row);
    log->lateness.add(r.lateness);
  }

  sim::Scenario scenario;
  RunOptions opt;
  PrototypeConfig host;
  sim::SimulatedActuator<double> simu;
  SimDevices dev;
  LockstepClock clock;
  platform::PosixSerial port;
  LockstepStream stream;
  PrototypeActuator<double> act;
  LiftController<double> ctrl;
  Schedule schedule;
  LiftTask<double> task;
  ControlLoop<double> loop;
  TrialLog* log = nullptr;
  double duration = 0;
  platform::MonotonicClock wall;
  Tick wall_start = 0;
};

VirtualPrototype::VirtualPrototype(const sim::Scenario& s, const sim::SimConfig& sim,
                                   const LiftConfig<double>& lift, const RunOptions& opt)
    : impl_(new Impl(s, sim, lift, opt)) {
  impl_->log = &log_;
  impl_->duration = opt.duration > 0 ? opt.duration : s.sim.duration;
  log_.rows.reserve(static_cast<std::size_t>(std::ceil(impl_->duration * s.sim.control_rate)) + 16);
}

VirtualPrototype::~VirtualPrototype() { delete impl_; }

bool VirtualPrototype::start() {
  Impl& m = *impl_;
  m.dev.set_quantize_duty(m.opt.quantize_duty);
  m.dev.set_counter_offset(m.opt.counter_offset);
  const Status s = m.dev.open();
  if (!s.ok()) {
    error_ = std::string("pty: ") + s.message;
    return false;
  }
  m.wall_start = m.wall.now();
  if (m.act.configure() != IoStatus::kOk || m.act.activate() != IoStatus::kOk) {
    error_ = std::string(m.act.error().cause) + " (" + m.act.last_message() + ")";
    return false;
  }
  m.loop.start();
  return true;
}

void VirtualPrototype::apply(Slot& s, double t) {
  Impl& m = *impl_;
  s.at = m.simu.now();
  s.t_at = t;
  emu::OdriveEmulator& e = m.dev.odrive();
  switch (s.fault) {
    case InjectedFault::kUnplugged:
      e.set_unplugged(true);
      break;
    case InjectedFault::kBadChecksum:
      e.drop_next_lines(1 << 30);
      break;
    case InjectedFault::kLateReplies:
      e.set_reply_delay(m.loop.config().period * 3 / 2);
      break;
    case InjectedFault::kWatchdog:
      // The host stalls (swapped out, a debugger): no command reaches the ODrive.
      m.clock.sleep_until(m.simu.now() + to_ticks(1.5 * m.host.watchdog_timeout));
      break;
    case InjectedFault::kAxisError:
      e.inject_axis_error(0, emu::kEmuAxisErrorMotorFailed);
      break;
    case InjectedFault::kEsconNotReady:
      m.dev.set_escon_ready(!m.host.escon.ready_active_high);
      break;
    case InjectedFault::kLoadCellStuck:
      m.dev.set_load_cell_stuck(true);
      break;
    case InjectedFault::kEncoderFrozen:
      e.freeze_encoder(0);
      break;
    case InjectedFault::kMalformed:
      e.set_feedback_override(reinterpret_cast<const std::uint8_t*>(s.opt.bytes.data()),
                              s.opt.bytes.size());
      break;
    case InjectedFault::kStall:
      m.clock.sleep_until(m.simu.now() + s.opt.stall);
      break;
    case InjectedFault::kEstop:
      m.dev.set_estop(true);
      break;
    case InjectedFault::kEstopUartCut:
      m.dev.set_estop(true);
      e.set_unplugged(true);
      break;
    case InjectedFault::kEsconDutyStuck:
      m.dev.set_escon_duty_stuck(s.opt.duty);
      break;
    case InjectedFault::kServoBrownout:
      m.dev.set_servo_brownout(true);
      brownout_end_ = t + s.opt.duration;
      break;
    case InjectedFault::kPowerLoss:
      m.dev.set_power_loss(true);
      break;
    case InjectedFault::kAxisErrorBits:
      e.inject_axis_error(0, s.opt.axis_error);
      break;
    case InjectedFault::kEsconSilentOff:
      m.dev.set_escon_silent_off(true);
      break;
    case InjectedFault::kGarbage:
    case InjectedFault::kNone:
      break;
  }
}

bool VirtualPrototype::step() {
  Impl& m = *impl_;
  const double t = m.simu.time();
  if (t >= m.duration - 0.5 / m.scenario.sim.control_rate) return false;
  for (Slot& sl : slots_) {
    const bool mode_ok =
        sl.opt.on_mode < 0 || static_cast<int>(m.ctrl.status().mode) == sl.opt.on_mode;
    if (sl.fault != InjectedFault::kNone && sl.at == kNoStamp && t >= sl.time && mode_ok)
      apply(sl, t);
  }
  if (brownout_end_ >= 0 && t >= brownout_end_) {
    m.dev.set_servo_brownout(false);
    brownout_end_ = -1;
  }
  for (const Slot& sl : slots_) {
    if (sl.fault == InjectedFault::kGarbage && sl.at != kNoStamp) {
      static const std::uint8_t noise[] = {0x00, 0xFE, '#', '?'};
      m.dev.odrive().inject_garbage(noise, sizeof noise, m.simu.now());
    }
  }
  const Tick w0 = m.wall.now();
  m.loop.period(m.task, &m);
  log_.wall.add(m.wall.now() - w0);
  ++log_.periods;
  if (m.ctrl.status().mode == Mode::kFault && !log_.fault) {
    log_.fault = true;
    log_.first_fault_time = m.simu.time();
    char buf[256];
    m.ctrl.status().fault.format(buf, sizeof buf);
    log_.fault_message = buf;
  }
  if (m.act.state() == LifecycleState::kError && log_.actuator_error.empty()) {
    log_.actuator_error = m.act.error().cause;
  }
  return true;
}

const TrialLog& VirtualPrototype::run() {
  while (step()) {
  }
  Impl& m = *impl_;
  log_.wall_time = to_seconds<double>(m.wall.now() - m.wall_start);
  log_.bytes_to_device = m.dev.bytes_to_device();
  log_.bytes_to_host = m.dev.bytes_to_host();
  return log_;
}

const PrototypeActuator<double>& VirtualPrototype::actuator() const { return impl_->act; }
const sim::SimulatedActuator<double>& VirtualPrototype::simulator() const { return impl_->simu; }
SimDevices& VirtualPrototype::devices() { return impl_->dev; }
const LiftController<double>& VirtualPrototype::controller() const { return impl_->ctrl; }
LiftController<double>& VirtualPrototype::controller_mut() { return impl_->ctrl; }
std::string VirtualPrototype::tty() const { return impl_->dev.tty(); }

TrialLog run_direct(const sim::Scenario& s, const sim::SimConfig& simc,
                    const LiftConfig<double>& lift, double duration) {
  sim::Scenario sc = s;
  if (duration > 0) sc.sim.duration = duration;
  sim::ScenarioRunner<double> run(sc, simc, lift);
  platform::MonotonicClock wall;
  const Tick t0 = wall.now();
  TrialLog log;
  while (true) {
    const Tick w0 = wall.now();
    if (!run.step()) break;
    log.wall.add(wall.now() - w0);
    log.lateness.add(run.loop().last().lateness);
    ++log.periods;
    if (run.controller().status().mode == Mode::kFault && !log.fault) {
      log.fault = true;
      char buf[256];
      run.controller().status().fault.format(buf, sizeof buf);
      log.fault_message = buf;
    }
  }
  const sim::Recorder<double>& rec = run.recorder();
  log.rows.reserve(rec.rows());
  for (std::size_t i = 0; i < rec.rows(); ++i) {
    TrialRow r;
    r.t = rec.value(i, sim::kColTime);
    r.mode = static_cast<int>(rec.value(i, sim::kColMode));
    r.force_true = rec.value(i, sim::kColForceTrue);
    r.force_meas = rec.value(i, sim::kColForceMeasured);
    r.force_desired = rec.value(i, sim::kColFixedCount + sim::kRunForceDesired);
    r.patient_y = rec.value(i, sim::kColPatientY);
    r.x0 = rec.value(i, sim::kColX0);
    r.brake_cmd = rec.value(i, sim::kColBrakeAngleCommand);
    r.brake_torque = rec.value(i, sim::kColBrakeTorque);
    log.rows.push_back(r);
    if (log.fault && log.first_fault_time < 0 && r.mode == static_cast<int>(Mode::kFault))
      log.first_fault_time = r.t;
  }
  log.wall_time = to_seconds<double>(wall.now() - t0);
  return log;
}

}  // namespace dualmotor::hw::vp
