// SPDX-License-Identifier: MIT
// dualmotor_pil: runs a scenario processor-in-the-loop (the firmware image in QEMU, the simulator
// on the host) and compares it with the host-only float run.
//
//   dualmotor_pil --image build/firmware/pil.elf [--scenario complete_trial] [--icount]
//                 [--inject KIND --at PERIOD] [--periods N] [--qemu PATH] [--verbose]
//                 [--expect equal|safe] [--mode-tolerance N] [--stop-tolerance M]
//
// Exit status: 0 when the run completed and the expectation holds; 1 otherwise; 77 (CTest's
// SKIP_RETURN_CODE) when QEMU or the image is missing.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "dualmotor/control/safety.hpp"
#include "pil_host.hpp"

namespace {

bool on_path(const std::string& prog) {
  if (prog.find('/') != std::string::npos) return ::access(prog.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::string p = path != nullptr ? path : "";
  std::size_t a = 0;
  while (a <= p.size()) {
    const std::size_t b = p.find(':', a);
    const std::string dir = p.substr(a, b == std::string::npos ? std::string::npos : b - a);
    if (!dir.empty() && ::access((dir + "/" + prog).c_str(), X_OK) == 0) return true;
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return false;
}

void usage() {
  std::fprintf(stderr,
               "usage: dualmotor_pil --image PIL.elf [--scenario NAME|FILE.json] [--icount]\n"
               "       [--inject sensor_crc|sensor_truncate|sensor_sequence|sensor_drop|"
               "output_crc --at PERIOD]\n"
               "       [--periods N] [--qemu PATH] [--verbose] [--expect equal|safe]\n"
               "       [--mode-tolerance PERIODS] [--stop-tolerance METRES]\n");
}

const char* mode_name(dualmotor::Mode m) { return dualmotor::to_string(m); }

}  // namespace

int main(int argc, char** argv) {
  using dualmotor::pil::PilOptions;
  PilOptions opt;
  std::string expect = "equal";
  long mode_tol = 0;
  double stop_tol = 0.003;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* what) -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "dualmotor_pil: %s needs a value\n", what);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--image") {
      opt.image = value("--image");
    } else if (a == "--scenario") {
      opt.scenario = value("--scenario");
    } else if (a == "--qemu") {
      opt.qemu = value("--qemu");
    } else if (a == "--icount") {
      opt.icount = true;
    } else if (a == "--inject") {
      if (!dualmotor::pil::parse_injection(value("--inject"), opt.inject)) {
        usage();
        return 2;
      }
    } else if (a == "--at") {
      opt.inject_period = std::atol(value("--at").c_str());
    } else if (a == "--periods") {
      opt.max_periods = std::atol(value("--periods").c_str());
    } else if (a == "--verbose") {
      opt.verbose = true;
    } else if (a == "--expect") {
      expect = value("--expect");
    } else if (a == "--mode-tolerance") {
      mode_tol = std::atol(value("--mode-tolerance").c_str());
    } else if (a == "--stop-tolerance") {
      stop_tol = std::atof(value("--stop-tolerance").c_str());
    } else {
      usage();
      return 2;
    }
  }
  if (opt.image.empty() || (expect != "equal" && expect != "safe")) {
    usage();
    return 2;
  }
  if (!on_path(opt.qemu)) {
    std::printf("SKIPPED: %s not installed\n", opt.qemu.c_str());
    return 77;
  }
  struct stat st {};
  if (::stat(opt.image.c_str(), &st) != 0) {
    std::printf("SKIPPED: firmware image %s not built\n", opt.image.c_str());
    return 77;
  }

  const dualmotor::pil::PilResult r = dualmotor::pil::run_pil(opt);
  std::printf("%s", r.mcu_output.c_str());
  std::printf("host: scenario %s, %ld periods (+%ld power-up), %.1f s wall (%.2f ms/period)%s\n",
              opt.scenario.c_str(), r.periods, r.warmup, r.wall_time,
              r.periods > 0 ? 1e3 * r.wall_time / static_cast<double>(r.periods) : 0.0,
              opt.icount ? ", QEMU -icount shift=0" : "");
  std::printf("host: MCU modes:");
  for (const auto& m : r.modes) std::printf(" %s@%ld", mode_name(m.mode), m.period);
  std::printf("\nhost: reference modes:");
  for (const auto& m : r.ref_modes) std::printf(" %s@%ld", mode_name(m.mode), m.period);
  std::printf("\n");
  if (opt.compare) {
    std::printf(
        "host: PIL vs host-only float: %ld periods with another mode (first %ld), %ld periods "
        "with a command that is not bit-identical (first %ld), max |command diff| %.3g, max |x0 "
        "diff| %.3g m\n",
        r.mode_mismatches, r.first_mode_mismatch, r.command_mismatches, r.first_command_mismatch,
        r.max_command_diff, r.max_x0_diff);
    if (r.fall_detected) {
      std::printf("host: stopping distance PIL %.6f m, host-only %.6f m, difference %.3g m\n",
                  r.stop_distance, r.ref_stop_distance,
                  std::abs(r.stop_distance - r.ref_stop_distance));
    }
  }
  if (r.link_error) {
    std::printf("host: link error at period %ld: %s -> safe command applied\n", r.link_error_period,
                r.link_error_what.c_str());
  }
  if (r.mcu_fault_period >= 0) {
    std::printf("host: MCU in Fault from period %ld (cause %s), safe command after it: %s\n",
                r.mcu_fault_period,
                dualmotor::to_string(static_cast<dualmotor::FaultCause>(r.mcu_fault_cause)),
                r.safe_after_fault ? "yes" : "NO");
  }
  if (!r.ok) {
    std::printf("FAIL: %s\n", r.error.c_str());
    return 1;
  }
  bool pass = true;
  if (expect == "equal") {
    if (r.mode_mismatches > mode_tol) {
      std::printf("FAIL: %ld periods with another mode than the host-only run (tolerance %ld)\n",
                  r.mode_mismatches, mode_tol);
      pass = false;
    }
    if (std::abs(r.stop_distance - r.ref_stop_distance) > stop_tol) {
      std::printf("FAIL: stopping distance differs by %.4f m > %.4f m\n",
                  std::abs(r.stop_distance - r.ref_stop_distance), stop_tol);
      pass = false;
    }
    if (r.link_error || r.out_frames_bad > 0) {
      std::printf("FAIL: link errors in an undisturbed run\n");
      pass = false;
    }
  } else {
    const long from = opt.inject_period;
    if (r.mcu_fault_period < 0 || r.mcu_fault_period > from + 1) {
      std::printf("FAIL: the MCU did not report Fault right after the injection at period %ld\n",
                  from);
      pass = false;
    }
    if (!r.safe_after_fault) {
      std::printf("FAIL: a command after the fault is not the safe command\n");
      pass = false;
    }
    const bool host_side = opt.inject == dualmotor::pil::Injection::kOutputCrc;
    if (host_side && (!r.link_error || r.link_error_period != from)) {
      std::printf("FAIL: the host did not detect the corrupt ControlOutput of period %ld\n", from);
      pass = false;
    }
  }
  std::printf("%s\n", pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}
