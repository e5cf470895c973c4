// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The device side of the virtual prototype: an ODrive (firmware 0.5.x) ASCII protocol
/// emulator. It consumes bytes like the firmware (line ends `\r`, `\n`, `!`; `;` comments;
/// 256-character lines; optional `*checksum`, a bad one drops the line silently), replies with
/// the firmware's texts and formats, runs the watchdog (expiry: error 0x800, axis disarmed),
/// and exposes the commanded torque and state. Positions and velocities come from a struct
/// that the simulator fills. Fault injection: unplugged, garbage bytes, reply delay, dropped
/// lines (bad checksum on the wire), corrupted reply checksums, axis errors.
/// Host only: uses snprintf/strtod and double.

#include <cstddef>
#include <cstdint>

#include "dualmotor/core/time.hpp"

namespace dualmotor::hw::emu {

/// What the simulator provides per axis (SI units; the emulator reports turns and turns/s).
struct OdriveAxisPhysics {
  double position = 0.0;  ///< encoder position [rad]
  double velocity = 0.0;  ///< encoder velocity [rad/s]
};

/// Control modes (ODrive CONTROL_MODE_*).
enum class OdriveControlMode : std::uint8_t {
  kVoltage = 0,   ///< voltage control
  kTorque = 1,    ///< torque control (`c`)
  kVelocity = 2,  ///< velocity control (`v`)
  kPosition = 3,  ///< position control (`p`)
};

/// Per-axis state of the emulated firmware.
struct OdriveAxisEmu {
  std::uint32_t current_state = 1;  ///< AXIS_STATE_* (1 idle, 8 closed loop)
  std::uint32_t error = 0;          ///< axis error bits (0x800 watchdog expired)
  OdriveControlMode control_mode = OdriveControlMode::kTorque;  ///< last commanded mode
  double input_torque = 0.0;                                    ///< last `c` set-point [N m]
  double input_vel = 0.0;                                       ///< last `v` set-point [turns/s]
  double input_pos = 0.0;                                       ///< last `p` set-point [turns]
  bool watchdog_enabled = false;                                ///< axisN.config.enable_watchdog
  double watchdog_timeout = 0.0;    ///< axisN.config.watchdog_timeout [s]
  Tick last_feed = 0;               ///< last watchdog feed [us]
  double torque_constant = 0.04;    ///< axisN.motor.config.torque_constant [N m/A]
  std::uint32_t encoder_error = 0;  ///< axisN.encoder.error bits (0x4 no response)
  bool encoder_frozen = false;      ///< the estimate stopped updating (`f` reads 0 0)
  OdriveAxisPhysics physics;        ///< filled by the simulator

  /// True in closed-loop control without errors.
  bool armed() const noexcept { return current_state == 8u && error == 0u; }
  /// Torque the motor applies: input_torque while armed in torque mode, else 0 (a disarmed
  /// axis freewheels) [N m].
  double output_torque() const noexcept {
    return armed() && control_mode == OdriveControlMode::kTorque ? input_torque : 0.0;
  }
};

/// Axis error bit the emulator sets for a non-finite set-point (inferred, unverified).
inline constexpr std::uint32_t kEmuAxisErrorMotorFailed = 0x40u;
/// Axis error bit ENCODER_FAILED (fw 0.5.x).
inline constexpr std::uint32_t kEmuAxisErrorEncoderFailed = 0x100u;
/// Axis error bit CONTROLLER_FAILED (fw 0.5.x: over-speed is a controller error).
inline constexpr std::uint32_t kEmuAxisErrorControllerFailed = 0x200u;
/// Axis error bit DC_BUS_OVER_VOLTAGE (fw 0.5.1 numbering; from 0.5.2 a board-level error
/// that also disarms the axes; unverified).
inline constexpr std::uint32_t kEmuAxisErrorDcBusOverVoltage = 0x4u;
/// Encoder error bit NO_RESPONSE (fw 0.5.x).
inline constexpr std::uint32_t kEmuEncoderErrorNoResponse = 0x4u;

/// The emulator. Non-copyable; fixed buffers, no heap.
class OdriveEmulator {
 public:
  /// Firmware line buffer [characters].
  static constexpr std::size_t kMaxLine = 256;
  /// Reply queue capacity [bytes].
  static constexpr std::size_t kTxCapacity = 4096;

  /// Emulator options.
  struct Config {
    bool start_armed = true;     ///< axes start in closed loop (else `w axisN.requested_state 8`)
    double vbus_voltage = 24.0;  ///< reported vbus_voltage [V]
  };

  /// A fresh emulator with default options.
  OdriveEmulator() noexcept;
  /// A fresh emulator.
  explicit OdriveEmulator(const Config& cfg) noexcept;
  OdriveEmulator(const OdriveEmulator&) = delete;
  OdriveEmulator& operator=(const OdriveEmulator&) = delete;

  /// Consumes bytes from the host received at `now` [us]; replies are queued.
  void receive(const std::uint8_t* p, std::size_t n, Tick now) noexcept;
  /// Moves up to `cap` reply bytes due by `now` into `out`. @return bytes moved.
  std::size_t transmit(std::uint8_t* out, std::size_t cap, Tick now) noexcept;
  /// Runs the watchdog at `now` (also run by receive()).
  void update(Tick now) noexcept;
  /// Non-blocking pump on a descriptor (the pty master): reads what is there, processes it,
  /// writes the replies due by `now`. @return false on an I/O error other than EAGAIN.
  bool pump_fd(int fd, Tick now) noexcept;

  /// Axis `i` (0 or 1).
  OdriveAxisEmu& axis(std::size_t i) noexcept { return axes_[i < 2 ? i : 0]; }
  /// Axis `i` (0 or 1).
  const OdriveAxisEmu& axis(std::size_t i) const noexcept { return axes_[i < 2 ? i : 0]; }

  /// Unplugged: input ignored, no replies.
  void set_unplugged(bool u) noexcept { unplugged_ = u; }
  /// Queues `n` garbage bytes at `now` (stray text, line noise).
  void inject_garbage(const std::uint8_t* p, std::size_t n, Tick now) noexcept;
  /// Replies are sent `d` [us] after the command line was received.
  void set_reply_delay(Tick d) noexcept { reply_delay_ = d; }
  /// The next `n` complete lines are dropped as if their checksum had been corrupted.
  void drop_next_lines(int n) noexcept { drop_lines_ = n; }
  /// Replies carry a wrong checksum while set (only for lines sent with one).
  void set_corrupt_reply_checksum(bool c) noexcept { corrupt_reply_checksum_ = c; }
  /// Sets axis error bits (disarms the axis: state IDLE).
  void inject_axis_error(std::size_t axis, std::uint32_t bits) noexcept;
  /// The encoder stops answering: encoder error NO_RESPONSE, axis error ENCODER_FAILED
  /// (disarmed), `f` reads `0.000000 0.000000` (the 0.5.2+ invalid estimate).
  void freeze_encoder(std::size_t axis) noexcept;
  /// Every `f` reply is replaced by these `n` bytes, sent as they are (no line end added);
  /// `n` = 0 restores normal replies. At most 300 bytes are kept.
  void set_feedback_override(const std::uint8_t* p, std::size_t n) noexcept;
  /// `sc` (clear errors) lines executed so far.
  std::uint64_t clear_errors_received() const noexcept { return clear_errors_; }

  /// Lines processed (executed or answered).
  std::uint64_t lines_processed() const noexcept { return lines_processed_; }
  /// Lines dropped (bad checksum, injected drops, over-long).
  std::uint64_t lines_dropped() const noexcept { return lines_dropped_; }
  /// Reply bytes queued but not yet transmitted.
  std::size_t tx_pending() const noexcept { return tx_tail_ - tx_head_; }

 private:
  void process_line(char* line, std::size_t n, Tick now) noexcept;
  void execute(const char* cmd, bool checksum, Tick now) noexcept;
  void reply(const char* text, bool checksum, Tick now) noexcept;
  void queue(const std::uint8_t* p, std::size_t n, Tick at) noexcept;
  bool read_property(const char* name, char* out, std::size_t cap) noexcept;
  bool write_property(const char* name, const char* value, Tick now) noexcept;
  void feed(std::size_t axis, Tick now) noexcept;

  Config cfg_;
  OdriveAxisEmu axes_[2];
  char line_[kMaxLine + 1] = {};
  std::size_t line_len_ = 0;
  bool discard_ = false;
  bool unplugged_ = false;
  bool corrupt_reply_checksum_ = false;
  int drop_lines_ = 0;
  Tick reply_delay_ = 0;
  std::uint8_t tx_[kTxCapacity] = {};
  Tick tx_at_[kTxCapacity] = {};
  std::size_t tx_head_ = 0;
  std::size_t tx_tail_ = 0;
  std::uint64_t lines_processed_ = 0;
  std::uint64_t lines_dropped_ = 0;
  std::uint64_t clear_errors_ = 0;
  std::uint8_t override_[300] = {};
  std::size_t override_len_ = 0;
};

}  // namespace dualmotor::hw::emu
