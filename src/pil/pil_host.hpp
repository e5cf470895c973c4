// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The host side of the processor-in-the-loop (PIL) run: the simulated lift
/// (SimulatedActuator<float> + SimulatedClock<float>) in the same ControlLoop<float> as
/// ScenarioRunner, whose controller is the firmware image in QEMU, reached over the frame link
/// on a unix socket (QEMU's UART0 chardev). Every period, in lockstep on simulated time:
///
///     read(m) -> SensorInput(m, schedule input) --socket--> MCU
///       <-- ControlOutput (command, status) -> write(command) -> plant runs one period
///
/// A reference ScenarioRunner<float> with the same scenario and seed runs beside it, period by
/// period, for the equivalence figures. Link errors (a rejected or missing ControlOutput) make
/// the host apply the safe command from then on; it then lets the MCU's read time out (so the
/// MCU reports kFaultCommLost) and ends the run. Not real-time; POSIX only.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "dualmotor/control/fsm.hpp"

namespace dualmotor::pil {

/// Faults the host can inject into the link.
enum class Injection : std::uint8_t {
  kNone = 0,
  kSensorCrc = 1,       ///< one SensorInput with a flipped body bit (MCU: bad CRC)
  kSensorTruncate = 2,  ///< one SensorInput cut after half its bytes (MCU: truncated)
  kSensorSequence = 3,  ///< one SensorInput numbered one too far (MCU: out of sequence)
  kSensorDrop = 4,      ///< one SensorInput never sent (MCU: read timeout)
  kOutputCrc = 5,       ///< one received ControlOutput with a flipped bit (host: bad CRC)
};

/// Parses "sensor_crc", "sensor_truncate", "sensor_sequence", "sensor_drop", "output_crc",
/// "none". @return false when unknown.
bool parse_injection(const std::string& name, Injection& out);
/// Name of an Injection.
const char* to_string(Injection i);

/// What to run.
struct PilOptions {
  std::string image;                        ///< the pil.elf image
  std::string qemu = "qemu-system-arm";     ///< the emulator
  std::string scenario = "complete_trial";  ///< a builtin scenario name or a .json path
  bool icount = false;                      ///< run QEMU with -icount shift=0 (instruction counts)
  Injection inject = Injection::kNone;      ///< link fault to inject
  long inject_period = -1;                  ///< period of the injection [-]
  long max_periods = -1;        ///< stop after this many periods (-1: the whole scenario)
  double reply_timeout = 10.0;  ///< longest wait for one ControlOutput, wall clock [s]
  bool compare = true;          ///< run the host-only reference beside it
  bool verbose = false;         ///< echo the MCU's semihosting output as it comes
};

/// A mode change seen in a run.
struct ModeChange {
  long period = 0;              ///< the period after which the mode holds [-]
  Mode mode = Mode::kTransfer;  ///< the new mode
};

/// What a run found.
struct PilResult {
  bool ok = false;                    ///< the run completed (QEMU answered every period, exited 0)
  std::string error;                  ///< why not (empty when ok)
  long periods = 0;                   ///< periods run [-]
  long warmup = 0;                    ///< power-up periods before the controller started [-]
  double wall_time = 0;               ///< wall-clock time of the lockstep run [s]
  int qemu_status = -1;               ///< QEMU's exit status (the image's semihosting status)
  std::string mcu_output;             ///< the image's semihosting output
  std::vector<ModeChange> modes;      ///< mode changes reported by the MCU
  std::vector<ModeChange> ref_modes;  ///< mode changes of the host-only reference
  long mode_mismatches = 0;           ///< periods whose modes differ [-]
  long first_mode_mismatch = -1;      ///< the first such period (-1: none) [-]
  long command_mismatches = 0;        ///< periods whose commands are not bit-identical [-]
  long first_command_mismatch = -1;   ///< the first such period [-]
  double max_command_diff = 0;        ///< largest |difference| of a command field [rad/s, N m, rad]
  double max_x0_diff = 0;             ///< largest |x0 PIL - x0 reference| (plant truth) [m]
  bool fall_detected = false;         ///< the MCU entered FallArrest
  double stop_distance = 0;           ///< x0 at detection - lowest x0 after it (PIL) [m]
  double ref_stop_distance = 0;       ///< the same for the reference [m]
  bool link_error = false;            ///< the host saw a link error (or injected one)
  long link_error_period = -1;        ///< the first period the host applied the safe command
  std::string link_error_what;        ///< what the host saw
  long mcu_fault_period = -1;         ///< first period the MCU reported Mode::kFault [-]
  int mcu_fault_cause = 0;            ///< its FaultCause value
  bool safe_after_fault = true;       ///< every command after mcu_fault_period is the safe one
  long out_frames_bad = 0;            ///< ControlOutput frames the host rejected [-]
};

/// Runs the PIL: starts QEMU with `opt.image`, runs the scenario in lockstep, compares with the
/// host-only run. Never throws; problems end in `ok == false` with `error`.
PilResult run_pil(const PilOptions& opt);

}  // namespace dualmotor::pil
