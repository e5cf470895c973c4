// SPDX-License-Identifier: MIT
// The paper's experiments on the simulated prototype, short versions: identification recovers
// the plant (oracle: the plant's own true maps), the controllers' character on the course, the
// fall table's character, the complete trial. Full tables: `dualmotor fidelity` / `fall`.
#include <catch2/catch.hpp>
#include <cmath>

#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "support/alloc_counter.hpp"

using namespace dualmotor;
using namespace dualmotor::sim;

TEST_CASE("friction identification recovers the plant's sliding friction", "[experiments]") {
  const Identification& id = prototype_identification();
  const FitResult<double>& f = id.friction.fit;
  REQUIRE(f.ok);
  CHECK(f.params.b > 0);
  CHECK(f.params.c > 0);
  CHECK(f.params.d > 0);
  // Oracle: the plant's true steady-state friction (LuGre sliding curve) at speeds the
  // compensator works at; the tanh fit must be within 15 % of it (the models differ).
  const SimConfig cfg = prototype_sim_config();
  LineFriction truth(cfg.plant.friction2);
  for (double w : {20.0, 60.0, 120.0, 200.0}) {
    for (double load : {100.0, 200.0}) {
      const double t = truth.steady_state_torque(w, load);
      const double fit = f.params.torque(w, load);
      INFO("w2 = " << w << " rad/s, load " << load << " N: true " << t << ", fit " << fit);
      CHECK(std::abs(fit - t) < 0.15 * std::abs(t));
    }
  }
}

TEST_CASE("brake identification recovers the servo-angle map", "[experiments]") {
  const Identification& id = prototype_identification();
  const BrakeIdentification& b = id.brake;
  REQUIRE(b.fit.ok);
  const SimConfig cfg = prototype_sim_config();
  // Oracle: the plant's true kinetic torque map plus what the bench also measures, the EM2
  // line's sliding friction at the slipping force (statics at EM2's shaft: F r/R2 = tau_B +
  // Fc + mu_load F, EM2 sliding at ~18 rad/s, far above the Stribeck speed). The line must stay
  // within 20 % of it over the fitted range's middle (the true map is preloaded and
  // progressive, not linear).
  const LuGreConfig<double>& lf = cfg.plant.friction2.lugre;
  const double t2 = cfg.plant.actuator.r / cfg.plant.actuator.R2;
  for (double a = 1.0; a <= 2.0; a += 0.25) {
    const double tb = cfg.plant.brake.torque_at(a);
    const double force = (tb + lf.Fc) / (t2 - lf.mu_load);
    const double t = force * t2;
    const double fit = b.calibration.torque_at(a);
    INFO("angle " << a << ": true brake " << tb << " N m, with the line's friction " << t
                  << " N m, calibration " << fit);
    CHECK(std::abs(fit - t) < 0.2 * t + 0.1);
  }
  CHECK(b.calibration.validate().ok());
  CHECK(b.calibration.angle_contact == Approx(cfg.plant.brake.contact_angle).margin(0.15));
}

TEST_CASE("the complete trial: assistance, fall, arrest, recovery, transfer", "[experiments]") {
  const ScenarioLoad l = builtin_scenario("complete_trial");
  REQUIRE(l.ok);
  const TrialResult r = run_trial(l.scenario, prototype_identification());
  INFO("fault: " << r.fault_message << "; refusal: " << r.last_refusal);
  CHECK_FALSE(r.fault);
  CHECK(r.refusals == 0);
  CHECK(r.mode_time[static_cast<int>(Mode::kAssistance)] > 8.0);
  CHECK(r.mode_time[static_cast<int>(Mode::kFallArrest)] > 0.0);
  CHECK(r.mode_time[static_cast<int>(Mode::kFallRecovery)] > 0.0);
  REQUIRE(r.fall.detected);
  // Detection at the paper's 0.90 m/s, within a few control periods of the crossing.
  CHECK(r.fall.detect_speed == Approx(0.9).margin(0.05));
  CHECK(r.fall.detect_time > r.fall.fall_time);
  // The law a_d = 1 m/s^2 for 75 kg: v^2/(2x) close to 1 (servo delay makes it a bit less).
  CHECK(r.fall.mean_decel > 0.7);
  CHECK(r.fall.mean_decel < 1.6);
  CHECK_FALSE(r.fall.contact);
  REQUIRE(r.fall.recovered);
  CHECK(std::abs(r.fall.recovery_error) < 0.01);
  // Assistance force within 15 % of the 150 N set-point on average.
  CHECK(r.assistance.mae < 0.15 * 150.0);
}

TEST_CASE("the closed-loop runner does not allocate while running", "[experiments]") {
  const ScenarioLoad l = builtin_scenario("sit_to_stand");
  REQUIRE(l.ok);
  SimConfig cfg;
  REQUIRE(make_sim_config(l.scenario, prototype_sim_config(), cfg));
  ScenarioRunner<double> run(l.scenario, cfg,
                             lift_config_for(l.scenario, prototype_identification()));
  dualmotor::test::AllocationGuard g;
  run.run();
  CHECK(g.count() == 0);
  CHECK(run.recorder().dropped() == 0);
  CHECK(run.recorder().rows() == static_cast<std::size_t>(run.total_steps()));
}

TEST_CASE("same seed, same trial bit for bit", "[experiments]") {
  const ScenarioLoad l = builtin_scenario("walking");
  REQUIRE(l.ok);
  const TrialResult a = run_trial(l.scenario, prototype_identification());
  const TrialResult b = run_trial(l.scenario, prototype_identification());
  CHECK(a.assistance.mae == b.assistance.mae);
  CHECK(a.assistance.max_abs == b.assistance.max_abs);
}

TEST_CASE("fidelity character on a short course (2 participants)", "[experiments]") {
  FidelityOptions opt;
  opt.participants = 2;
  opt.walk_distance = 2.0;
  const auto rows = run_fidelity(prototype_identification(), opt);
  REQUIRE(rows.size() == 6);
  const FidelityRow& a = rows[0];
  const FidelityRow& b = rows[1];
  const FidelityRow& c = rows[2];
  const FidelityRow& d = rows[3];
  const FidelityRow& e = rows[4];
  CAPTURE(a.fast, a.slow, b.fast, b.slow, c.fast, c.slow, d.fast, d.slow, e.fast, e.slow);
  // Open-loop current is the worst controller in both phases.
  for (const FidelityRow* r : {&b, &c, &d, &e}) {
    INFO(algorithm_name(r->algorithm) << ": expected below open loop (" << a.fast << " / " << a.slow
                                      << " N), got " << r->fast << " / " << r->slow);
    CHECK(a.fast > r->fast);
    CHECK(a.slow > r->slow);
  }
  // Friction compensation helps at high speed: less than a third of the open-loop error
  // (paper 38.4 vs 104.5 N).
  INFO("b) fast " << b.fast << " N, expected < " << a.fast / 3 << " (a/3)");
  CHECK(b.fast < a.fast / 3.0);
  // ...but much less near zero speed, where the line sticks with whatever friction it locked
  // in: b)'s low-speed error is a sizeable fraction of a)'s (paper 34.8 / 45.5 = 0.76), and
  // relative to a) at least 1.5 times worse than at high speed (paper 2.1 times).
  const double rel_slow = b.slow / a.slow, rel_fast = b.fast / a.fast;
  INFO("b/a at low speed " << rel_slow << " (expected > 0.2), at high speed " << rel_fast
                           << " (expected low/high > 1.5, got " << rel_slow / rel_fast << ")");
  CHECK(rel_slow > 0.2);
  CHECK(rel_slow > 1.5 * rel_fast);
  // The EM1 offset helps most at low speed (EM2 kept sliding): clearly below b) there (paper
  // 15.7 vs 34.8 N), and no worse than b) at high speed.
  INFO("c) slow " << c.slow << " N, expected < 0.85 b) = " << 0.85 * b.slow);
  CHECK(c.slow < 0.85 * b.slow);
  INFO("c) fast " << c.fast << " N, expected <= 1.2 b) = " << 1.2 * b.fast);
  CHECK(c.fast <= 1.2 * b.fast);
  // PID and DOB comparable: differences small against the open-loop error, and within a
  // factor of 2 of each other at low speed (paper 16.1 vs 15.3 N).
  INFO("d) " << d.fast << " / " << d.slow << " N, e) " << e.fast << " / " << e.slow
             << " N: expected |d - e| < 0.3 a and d/e in [0.5, 2] at low speed");
  CHECK(std::abs(d.fast - e.fast) < 0.3 * a.fast);
  CHECK(std::abs(d.slow - e.slow) < 0.3 * a.slow);
  CHECK(d.slow < 2.0 * e.slow);
  CHECK(e.slow < 2.0 * d.slow);
}

TEST_CASE("fall character: lighter patients stopped shorter", "[experiments]") {
  FallOptions opt;
  const auto rows = run_fall_table(prototype_identification(), opt);
  REQUIRE(rows.size() == 9);
  auto find = [&](double m, double a_d) -> const FallRow& {
    for (const FallRow& r : rows) {
      if (r.mass == m && r.a_d == a_d) return r;
    }
    FAIL("row missing");
    return rows[0];
  };
  for (const FallRow& r : rows) {
    INFO(r.mass << " kg " << r.test << ": x = " << r.x << " m, a = " << r.a);
    CHECK(r.stats.detected);
    CHECK(r.x > 0.0);
  }
  const double x68 = find(68, 1).x, x90 = find(90, 1).x, x113 = find(113, 1).x;
  CAPTURE(x68, x90, x113);
  CHECK(x68 < x90);
  CHECK(x90 < x113);
  CHECK(x113 > 0.40);  // the paper's law cannot stop 113 kg at 1 m/s^2 within 0.40 m
  // Harder braking, shorter distance, for every mass.
  for (double m : {68.0, 90.0, 113.0}) {
    CHECK(find(m, 0).x < find(m, 2).x);
    CHECK(find(m, 2).x < find(m, 1).x);
  }
}
