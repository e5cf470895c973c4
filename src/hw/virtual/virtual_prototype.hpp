// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The virtual prototype: the lift controller drives `hw::PrototypeActuator` over the real
/// device protocols, against simulated devices backed by one `sim::SimulatedActuator`:
///
///     ControlLoop -> PrototypeActuator --PosixSerial--> pty slave ==== pty master
///                      |  (ODrive ASCII, real bytes)                 -> OdriveEmulator
///                      |-- ESCON PWM / enable / ready  (in-process fakes)   |  c -> EM2 torque
///                      |-- servo PWM                                        |  f <- theta2, w2
///                      |-- HX711 source, quadrature counters              SimulatedActuator
///
/// One process, one thread, deterministic: the device side runs only inside the lockstep
/// clock's sleep_until() (and inside host reads that wait), where it reads every byte the host
/// wrote from the pty master, lets the emulator answer, applies the devices' outputs to the
/// simulator, advances the physics to the deadline and writes the replies due by then, waiting
/// (in real time, bounded) until they are readable on the slave. Host only (POSIX, double).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dualmotor/clock.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/hw/fakes.hpp"
#include "dualmotor/hw/prototype_actuator.hpp"
#include "dualmotor/platform/linux/posix_serial.hpp"
#include "dualmotor/platform/linux/pty.hpp"
#include "dualmotor/platform/linux/realtime.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor/sim/simulated_actuator.hpp"
#include "virtual/odrive_emulator.hpp"

namespace dualmotor::hw::vp {

/// Host-side settings of the virtual prototype for a controller configuration: the prototype
/// actuator's defaults with the servo calibrated over the controller's brake range, the safe
/// angle = the brake's closed angle, and short configuration waits (the emulator answers at
/// once). `period` is the control period [us].
PrototypeConfig default_prototype_config(const LiftConfig<double>& lift, Tick period);

/// The simulated devices behind the host's drivers.
class SimDevices {
 public:
  /// Devices on `sim` (outlives them); the host's settings `host` give the PWM scalings.
  SimDevices(sim::SimulatedActuator<double>& sim, const PrototypeConfig& host);
  SimDevices(const SimDevices&) = delete;
  SimDevices& operator=(const SimDevices&) = delete;

  /// Opens the pseudo-terminal.
  Status open();
  /// The pty slave path (the host's serial port).
  const char* tty() const noexcept { return pty_.slave_path(); }
  /// The device side at `now`: host bytes to the emulator, outputs to the simulator, replies
  /// due by `now` back to the host. @return false when bytes did not cross the pty in time.
  bool service(Tick now) noexcept;
  /// Services, advances the physics to `deadline`, services again.
  void advance_to(Tick deadline) noexcept;
  /// The host wrote `n` bytes to the tty (LockstepStream calls this).
  void host_wrote(std::size_t n) noexcept { host_written_ += n; }

  /// The host-facing pins (for PrototypeDevices).
  PrototypeDevices devices(ByteStream& odrive_stream) noexcept;

  /// The ODrive emulator (fault hooks: unplugged, garbage, reply delay, drops, axis errors).
  emu::OdriveEmulator& odrive() noexcept { return emu_; }
  /// ESCON ready output (false: the drive reports a fault and disables its bridge).
  void set_escon_ready(bool r) noexcept { escon_ready_.set_level(r); }
  /// Load cell stuck at its last conversion (still "ready" at 80 SPS).
  void set_load_cell_stuck(bool s) noexcept;
  /// Load cell silent (DOUT stays high: not ready).
  void set_load_cell_silent(bool s) noexcept { cell_.silent = s; }
  /// The ESCON reads its PWM set value in 0.1 % duty steps (datasheet) while set (default).
  void set_quantize_duty(bool q) noexcept { quantize_duty_ = q; }
  /// The ESCON's set-value line stuck at `duty` in [0, 1] (a short to ground: 0, to the logic
  /// supply: 1; < 0 releases it). The ESCON then reads that duty; beyond 10..90 % it is taken
  /// as the nearest end of the range (worst case, unverified: full speed at 100 %).
  void set_escon_duty_stuck(float duty) noexcept { duty_stuck_ = duty; }
  /// The ESCON's bridge silently off (true): no torque, the ready output still says ready
  /// (case 24: one motor loses torque without a fault signal). A holding brake on EM1
  /// (sim.plant.em1_brake) is wired to the drive's brake output, so it engages.
  void set_escon_silent_off(bool off) noexcept { escon_silent_off_ = off; }
  /// E-stop pressed (true) or released.
  void set_estop(bool pressed) noexcept;
  /// Servo supply brown-out on (true) or over: while on, the servo is limp; the brown-out also
  /// resets the servo's PWM timer (shared rail), whose line stays low until the host writes a
  /// pulse again.
  void set_servo_brownout(bool on) noexcept;
  /// Total power loss (true): drivers, servo, ODrive, ESCON and load cell unpowered.
  void set_power_loss(bool off) noexcept;
  /// Counts added to both quadrature counters (start near the 32-bit wrap). Set before start.
  void set_counter_offset(std::uint32_t counts) noexcept {
    enc1_.offset = counts;
    enc2_.offset = counts;
  }
  /// Level changes of the ESCON enable line so far.
  std::size_t escon_enable_edges() const noexcept { return escon_enable_.edges(); }
  /// The host's servo pulse writes so far.
  std::size_t servo_updates() const noexcept { return servo_pwm_.updates(); }
  /// The E-stop input (for PrototypeDevices::estop).
  DigitalIn& estop_input() noexcept { return estop_; }

  /// First time the emulated EM2 axis was seen disarmed after being armed [us] (kNoStamp).
  Tick em2_disarmed_at() const noexcept { return disarmed_at_; }
  /// Bytes host -> device and device -> host so far.
  std::uint64_t bytes_to_device() const noexcept { return host_read_; }
  /// See bytes_to_device().
  std::uint64_t bytes_to_host() const noexcept { return device_written_; }
  /// Times the pty did not deliver in time (should stay 0).
  std::uint64_t pty_stalls() const noexcept { return stalls_; }

 private:
  // The HX711 fed by the simulator's load cell (new conversion = new simulator sample).
  struct SimHx711 final : public Hx711Source {
    SimHx711(sim::SimulatedActuator<double>& s, const Hx711Calibration& c) : sim(s), cal(c) {}
    Status ready(bool& is_ready) noexcept override;
    Status read(int pulses, std::uint32_t& raw24) noexcept override;
    sim::SimulatedActuator<double>& sim;
    Hx711Calibration cal;
    Tick last_stamp = kNoStamp;
    std::uint32_t last_raw = 0;
    bool stuck = false;
    bool silent = false;
  };
  // A quadrature counter latched from the simulator's true motor angle.
  struct SimCounter final : public QuadratureCounter {
    SimCounter(sim::SimulatedActuator<double>& s, int m, double cpr)
        : sim(s), motor(m), counts_per_rev(cpr) {}
    Status read(std::uint32_t& count, Tick& stamp) noexcept override;
    sim::SimulatedActuator<double>& sim;
    int motor;
    double counts_per_rev;
    std::uint32_t offset = 0;
  };
  // The ESCON set-value line read back at the drive (the line's duty, stuck or not).
  struct LineReadback final : public PwmIn {
    explicit LineReadback(SimDevices& d) : dev(d) {}
    Status read_duty(float& duty) noexcept override;
    SimDevices& dev;
  };
  float line_duty() const noexcept;

  bool exchange_in(Tick now) noexcept;
  bool exchange_out(Tick now) noexcept;
  void apply_outputs() noexcept;

  sim::SimulatedActuator<double>& sim_;
  PrototypeConfig host_;
  platform::PtyPair pty_;
  emu::OdriveEmulator emu_;
  FakePwm escon_pwm_;
  FakeDigitalOut escon_enable_;
  FakeDigitalIn escon_ready_;
  FakePwm servo_pwm_;
  SimHx711 cell_;
  SimCounter enc1_;
  SimCounter enc2_;
  FakeDigitalIn estop_;
  LineReadback duty_in_{*this};
  float duty_stuck_ = -1.0f;
  bool brownout_ = false;
  bool power_off_ = false;
  bool escon_silent_off_ = false;
  std::uint64_t host_written_ = 0;
  std::uint64_t host_read_ = 0;
  std::uint64_t device_written_ = 0;
  std::uint64_t stalls_ = 0;
  std::uint32_t bridges_off_ = kFaultNone;
  bool was_armed_ = false;
  bool quantize_duty_ = true;
  Tick disarmed_at_ = kNoStamp;
};

/// The virtual prototype's clock: the simulator's controller clock; sleep_until() runs the
/// device side and the physics up to the deadline.
class LockstepClock final : public Clock {
 public:
  /// The clock of `sim` with devices `dev` (both outlive it).
  LockstepClock(sim::SimulatedActuator<double>& sim, SimDevices& dev) noexcept
      : sim_(sim), dev_(dev) {}
  Tick now() noexcept override { return sim_.now(); }
  bool sleep_until(Tick deadline) noexcept override {
    dev_.advance_to(deadline);
    return true;
  }

 private:
  sim::SimulatedActuator<double>& sim_;
  SimDevices& dev_;
};

/// The host's serial port in lockstep: a PosixSerial on the pty slave whose waits run the
/// device side (a read that has to wait advances the lockstep clock in small steps up to its
/// deadline, like the real device would answer meanwhile). Bytes are real tty bytes.
class LockstepStream final : public ByteStream {
 public:
  /// Wraps `port` (opened on the pty slave), serviced by `dev` on `clock`.
  LockstepStream(platform::PosixSerial& port, SimDevices& dev, LockstepClock& clock) noexcept
      : port_(port), dev_(dev), clock_(clock) {}
  Status open() noexcept override { return port_.open(); }
  void close() noexcept override { port_.close(); }
  bool is_open() const noexcept override { return port_.is_open(); }
  Status write(const std::uint8_t* data, std::size_t n, Tick deadline,
               std::size_t* written = nullptr) noexcept override;
  Status read(std::uint8_t* data, std::size_t cap, std::size_t& got,
              Tick deadline) noexcept override;
  void flush_input() noexcept override { port_.flush_input(); }

 private:
  platform::PosixSerial& port_;
  SimDevices& dev_;
  LockstepClock& clock_;
};

/// One control period of a run, for comparisons (the simulator's truth at the read).
struct TrialRow {
  double t = 0;              ///< simulation time [s]
  int mode = 0;              ///< Mode of the controller after the period
  double force_true = 0;     ///< true strap tension [N]
  double force_meas = 0;     ///< load-cell value the controller saw [N]
  double force_desired = 0;  ///< unloading set-point in use [N]
  double patient_y = 0;      ///< patient centre-of-mass height [m]
  double x0 = 0;             ///< strap position at the drum [m]
  double brake_cmd = 0;      ///< servo angle commanded [rad]
  double brake_torque = 0;   ///< brake torque applied [N m]
  std::uint32_t faults = 0;  ///< measurement fault bits the controller saw
  double v0 = 0;             ///< true strap speed at the drum [m/s]
  int em1_mode = 0;          ///< Em1Mode commanded
  double em1_velocity = 0;   ///< EM1 speed commanded [rad/s]
  double em2_torque = 0;     ///< EM2 torque commanded [N m]
  double w1 = 0;             ///< true EM1 speed [rad/s]
  bool finite = true;        ///< every command value finite
};

/// A run's log and summary.
struct TrialLog {
  std::vector<TrialRow> rows;         ///< one per control period
  bool fault = false;                 ///< the controller entered Fault
  std::string fault_message;          ///< its formatted cause
  std::string actuator_error;         ///< PrototypeActuator error cause ("" when none)
  double first_fault_time = -1;       ///< first period in Fault [s] (-1: none)
  platform::JitterStats<> lateness;   ///< loop-clock lateness per period [us]
  platform::JitterStats<> wall;       ///< real time spent per period (read..write) [us]
  double wall_time = 0;               ///< real time of the whole run [s]
  long periods = 0;                   ///< control periods run
  std::uint64_t bytes_to_device = 0;  ///< UART bytes host -> ODrive
  std::uint64_t bytes_to_host = 0;    ///< UART bytes ODrive -> host
};

/// A mode switch.
struct ModeSwitch {
  int mode = 0;  ///< the new mode
  double t = 0;  ///< when [s]
};
/// The mode switches of a log (the first row's mode at its time included).
std::vector<ModeSwitch> mode_switches(const TrialLog& log);
/// Fall stopping distance of a log: patient height at the first FallArrest period minus the
/// lowest height while in FallArrest [m] (-1 when there was no arrest).
double fall_distance(const TrialLog& log);

/// Virtual prototype vs direct simulation.
struct Comparison {
  bool same_modes = false;       ///< same sequence of modes
  double max_switch_dt = 0;      ///< largest |switch time difference|, end of recovery excluded [s]
  double recovery_end_dt = 0;    ///< |difference| of the FallRecovery -> Transfer switch [s]
  double force_rms = 0;          ///< RMS true-tension difference in Assistance (both) [N]
  double force_max = 0;          ///< largest such difference [N]
  long force_samples = 0;        ///< periods compared
  double fall_distance_vp = -1;  ///< stopping distance, virtual prototype [m]
  double fall_distance_sim = -1;  ///< stopping distance, direct simulation [m]
};
/// Compares two logs, aligned by simulation time (nearest row).
Comparison compare(const TrialLog& vp, const TrialLog& direct);

/// Options of a run.
struct RunOptions {
  double duration = -1;                       ///< simulated time [s] (< 0: the scenario's)
  bool checksum = false;                      ///< ODrive checksums on (the link budget must fit)
  std::uint32_t baud = 115200;                ///< UART rate [bit/s]
  Em2Source em2_source = Em2Source::kOdrive;  ///< EM2 feedback source
  bool quantize_duty = true;                  ///< ESCON set value in 0.1 % duty steps
  bool estop = false;                         ///< wire an E-stop input (PrototypeDevices::estop)
  bool duty_readback = false;                 ///< wire the ESCON set-value readback (escon_duty_in)
  std::uint32_t counter_offset = 0;           ///< quadrature counters start at this count
};

/// A fault injected at a simulation time.
enum class InjectedFault : std::uint8_t {
  kNone = 0,
  kUnplugged,       ///< ODrive cable cut: no input, no replies
  kGarbage,         ///< stray bytes before every reply
  kBadChecksum,     ///< every command line arrives with a bad checksum (dropped: silence)
  kLateReplies,     ///< replies 1.5 periods late
  kWatchdog,        ///< the ODrive's watchdog expires (the host's feeds stop arriving)
  kAxisError,       ///< ODrive axis error mid-motion
  kEsconNotReady,   ///< the ESCON drops its ready output
  kLoadCellStuck,   ///< the HX711 repeats its conversion
  kEncoderFrozen,   ///< EM2's encoder stops answering (ODrive: ENCODER_FAILED, `f` reads 0 0)
  kMalformed,       ///< every `f` reply replaced by InjectOptions::bytes
  kStall,           ///< the host stalls for InjectOptions::stall (loop overrun)
  kEstop,           ///< the E-stop is pressed (RunOptions::estop)
  kEstopUartCut,    ///< the E-stop is pressed and the UART is cut at the same instant
  kEsconDutyStuck,  ///< the ESCON set-value line stuck at InjectOptions::duty
  kServoBrownout,   ///< servo supply brown-out for InjectOptions::duration
  kPowerLoss,       ///< total power loss (all devices)
  kAxisErrorBits,   ///< ODrive axis error InjectOptions::axis_error mid-motion
  kEsconSilentOff,  ///< the ESCON's bridge silently off (ready still high: case 24)
};

/// Parameters of an injection.
struct InjectOptions {
  std::string bytes;             ///< kMalformed: the reply bytes, sent as they are
  Tick stall = 0;                ///< kStall: how long the host stalls [us]
  float duty = 1.0f;             ///< kEsconDutyStuck: the stuck duty [0, 1]
  double duration = 0.1;         ///< kServoBrownout: length of the brown-out [s]
  std::uint32_t axis_error = 0;  ///< kAxisErrorBits: the error bits
  int on_mode = -1;              ///< >= 0: inject at the first period in this Mode after the time
};

/// The whole virtual prototype on one scenario: simulator, devices, lockstep clock, serial
/// port, PrototypeActuator, LiftController, ControlLoop, operator schedule, log.
class VirtualPrototype {
 public:
  /// Builds everything for `s` (simulator `sim`, controller `lift`), not yet configured.
  VirtualPrototype(const sim::Scenario& s, const sim::SimConfig& sim,
                   const LiftConfig<double>& lift, const RunOptions& opt = RunOptions{});
  ~VirtualPrototype();
  VirtualPrototype(const VirtualPrototype&) = delete;
  VirtualPrototype& operator=(const VirtualPrototype&) = delete;

  /// Opens the pty, configures and activates the actuator. @return false with error().
  bool start();
  /// Injects `f` at simulation time `t` [s] (the first call of a run; see also_inject_at()).
  void inject_at(InjectedFault f, double t, const InjectOptions& o = InjectOptions{}) {
    slots_[0] = Slot{f, t, o, kNoStamp, -1};
  }
  /// A second injection in the same run (e.g. a brown-out while the safe state holds).
  void also_inject_at(InjectedFault f, double t, const InjectOptions& o = InjectOptions{}) {
    slots_[1] = Slot{f, t, o, kNoStamp, -1};
  }
  /// The controller (mutable: operator requests in tests).
  LiftController<double>& controller_mut();
  /// Runs to the end (start() first). @return the log.
  const TrialLog& run();
  /// One period. @return false at the end.
  bool step();

  /// Why start() failed.
  const std::string& error() const noexcept { return error_; }
  /// The log so far.
  const TrialLog& log() const noexcept { return log_; }
  /// The host-side actuator.
  const PrototypeActuator<double>& actuator() const;
  /// The simulator.
  const sim::SimulatedActuator<double>& simulator() const;
  /// The device side.
  SimDevices& devices();
  /// The controller.
  const LiftController<double>& controller() const;
  /// The pty path the host talks to.
  std::string tty() const;
  /// Time of the (first) injected fault on the controller clock [us] (kNoStamp before).
  Tick fault_injected_at() const noexcept { return slots_[0].at; }
  /// Time of the second injection [us] (kNoStamp before or none).
  Tick second_injected_at() const noexcept { return slots_[1].at; }
  /// Simulation time of the (first) injection [s] (-1 before).
  double fault_injected_time() const noexcept { return slots_[0].t_at; }
  /// Simulation time of the second injection [s] (-1 before or none).
  double second_injected_time() const noexcept { return slots_[1].t_at; }

 private:
  struct Impl;
  Impl* impl_;
  TrialLog log_;
  std::string error_;
  struct Slot {
    InjectedFault fault = InjectedFault::kNone;
    double time = 0;  // [s]
    InjectOptions opt{};
    Tick at = kNoStamp;  // when it happened
    double t_at = -1;    // when it happened [s]
  };
  void apply(Slot& s, double t);
  Slot slots_[2]{};
  double brownout_end_ = -1;
};

/// The same scenario run directly (ScenarioRunner over SimulatedActuator), logged the same way.
TrialLog run_direct(const sim::Scenario& s, const sim::SimConfig& sim,
                    const LiftConfig<double>& lift, double duration = -1);

}  // namespace dualmotor::hw::vp
