// SPDX-License-Identifier: MIT
// The `dualmotor` command-line program.
#include <CLI/CLI.hpp>
#include <cstdio>

#include <dualmotor/dualmotor.hpp>

namespace {

constexpr double kKgf = 9.80665;  // N per kgf, for reports only

int print_capabilities(bool json) {
  const auto params = dualmotor::prototype_params<double>();
  const dualmotor::Validation v = params.validate();
  if (!v.ok()) {
    char msg[2048];
    v.format(msg, sizeof msg);
    std::fprintf(stderr, "dualmotor: invalid parameters:\n%s\n", msg);
    return 2;
  }
  const auto c = dualmotor::capabilities(params);
  if (json) {
    std::printf(
        "{\"hf\": {\"max_force_N\": %.6g, \"continuous_force_N\": %.6g, \"loaded_speed\": %.6g, "
        "\"reflected_inertia\": %.6g}, \"hs\": {\"nominal_force_N\": %.6g, \"peak_force_N\": %.6g, "
        "\"nominal_speed\": %.6g, \"peak_speed\": %.6g, \"reflected_inertia\": %.6g}, "
        "\"brake_max_force_N\": %.6g}\n",
        c.hf_max_force, c.hf_continuous_force, c.hf_loaded_speed, c.hf_reflected_inertia,
        c.hs_nominal_force, c.hs_peak_force, c.hs_nominal_speed, c.hs_peak_speed,
        c.hs_reflected_inertia, c.brake_max_force);
    return 0;
  }
  std::printf(
      "Prototype capabilities at the output (computed from parameters; paper Table specs)\n\n");
  std::printf("%-26s %16s %16s %22s\n", "", "HF (brake closed)", "HS (brake open)",
              "paper HF / HS");
  std::printf("%-26s %16.0f %16.0f %22s\n", "ratio R [-]", params.R1, params.R2, "600 / 18");
  std::printf("%-26s %16.1f %9.1f (%3.0f pk) %22s\n", "max force [kgf]", c.hf_max_force / kKgf,
              c.hs_nominal_force / kKgf, c.hs_peak_force / kKgf, "318 / 59 (100 peak)");
  std::printf("%-26s %16.3f %9.3f (%.2f pk) %21s\n", "loaded speed [m/s]", c.hf_loaded_speed,
              c.hs_nominal_speed, c.hs_peak_speed, "0.05 / 0.55 (0.34 pk)");
  std::printf("%-26s %16.0f %16.2f %22s\n", "reflected inertia [kg]", c.hf_reflected_inertia,
              c.hs_reflected_inertia, "3427 / 5.1");
  std::printf("\nHF continuous force (EM1 driver 5 A): %.1f kgf; brake holds %.0f N at the strap\n",
              c.hf_continuous_force / kKgf, c.brake_max_force);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dualmotor: control and simulation of a dual-motor patient lift"};
  app.set_version_flag("--version", std::string(dualmotor::kVersion));
  app.require_subcommand(1);

  bool json = false;
  auto* caps = app.add_subcommand("capabilities", "Force, speed and inertia of the prototype");
  caps->add_flag("--json", json, "Machine-readable output");

  CLI11_PARSE(app, argc, argv);
  if (caps->parsed()) return print_capabilities(json);
  return 0;
}
