// SPDX-License-Identifier: MIT
// Branch coverage of the lift controller's safety arms (issue 13, "Coverage";
// docs/reliability.md lists what remains): configure() is refused in a mode that moves the
// patient (Assistance, with the issue that names the field and the modes allowed) and accepted
// in Fault, where it resets to Transfer.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>

#include "dualmotor/control/lift_controller.hpp"

using dualmotor::LiftConfig;
using dualmotor::LiftController;
using dualmotor::Measurements;
using dualmotor::Mode;
using dualmotor::OperatorInput;
using dualmotor::Request;

namespace {

// A healthy measurement stream at 250 Hz, the strap at `force` with a fresh sample each period.
struct Stream {
  dualmotor::Tick t = 0;  // [us]
  Measurements<double> next(double force) {
    t += 4000;
    Measurements<double> m;
    m.time = t;
    m.encoder_stamp = t;
    m.force = force;
    m.force_stamp = t;
    return m;
  }
};

bool has_issue(const dualmotor::Validation& v, const char* section, const char* field) {
  for (const dualmotor::Issue& i : v) {
    if (std::strcmp(i.section, section) == 0 && std::strcmp(i.field, field) == 0) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("configure() is refused while assisting and accepted in Fault", "[coverage][lift]") {
  const LiftConfig<double> cfg = LiftConfig<double>::prototype();
  LiftController<double> lc(cfg);
  Stream s;
  const double dt = 0.004;
  // Weigh the patient hanging still (702 N), then let them stand (250 N) and assist.
  for (int k = 0; k < 200; ++k) lc.step(s.next(702), OperatorInput<double>{}, dt);
  REQUIRE(lc.status().mass_valid);
  for (int k = 0; k < 50; ++k) lc.step(s.next(250), OperatorInput<double>{}, dt);
  OperatorInput<double> assist;
  assist.request = Request::kSwitchToAssistance;
  lc.step(s.next(250), assist, dt);
  REQUIRE(lc.status().mode == Mode::kAssistance);
  // A valid new configuration, refused in Assistance: the old one stays, the mode too.
  LiftConfig<double> other = cfg;
  other.transfer_speed = 0.03;
  REQUIRE(other.validate().ok());
  const dualmotor::Validation v = lc.configure(other);
  CHECK_FALSE(v.ok());
  CHECK(v.size() == 1);
  CHECK(has_issue(v, "lift", "mode"));
  CHECK(v[0].value == static_cast<double>(static_cast<int>(Mode::kAssistance)));
  CHECK(lc.config().transfer_speed == cfg.transfer_speed);
  lc.step(s.next(250), OperatorInput<double>{}, dt);
  CHECK(lc.status().mode == Mode::kAssistance);
  // A fault (a non-finite EM1 speed): Fault; there the configuration is accepted and the
  // controller starts again in Transfer with it.
  Measurements<double> bad = s.next(250);
  bad.w1 = std::numeric_limits<double>::quiet_NaN();
  lc.step(bad, OperatorInput<double>{}, dt);
  REQUIRE(lc.status().mode == Mode::kFault);
  CHECK(lc.configure(other).ok());
  CHECK(lc.config().transfer_speed == 0.03);
  lc.step(s.next(250), OperatorInput<double>{}, dt);
  CHECK(lc.status().mode == Mode::kTransfer);
  CHECK_FALSE(lc.status().fault.active());
}
