// SPDX-License-Identifier: MIT
// The simulator's true line friction (sim/line_friction.hpp), elasto-plastic variant: sliding
// settles to its Stribeck curve, breakaway at the static level, true stiction (no drift) under
// vibration below the elastic limit where plain LuGre creeps, passivity on random motions.
// Oracles: closed-form Stribeck levels, the configured breakaway torque, energy balance.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "dualmotor/sim/line_friction.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using namespace dualmotor;
using namespace dualmotor::sim;

namespace {

// A rotor of inertia J driven by torque(t) against the line friction, semi-implicit Euler at
// dt (as the plant). Returns the largest |angle| over `duration`.
template <typename TorqueFn>
double rotor_excursion(const LineFrictionConfig& cfg, double J, double load, TorqueFn torque,
                       double duration, double dt, double* final_angle = nullptr) {
  LineFriction f(cfg);
  double w = 0.0, th = 0.0, peak = 0.0;
  const long n = std::lround(duration / dt);
  dualmotor::test::AllocationGuard g;
  for (long k = 0; k < n; ++k) {
    const double tf = f.step(w, load, dt);
    w += dt * (torque(k * dt) - tf) / J;
    th += dt * w;
    peak = std::max(peak, std::abs(th));
  }
  CHECK(g.count() == 0);
  if (final_angle != nullptr) *final_angle = th;
  return peak;
}

}  // namespace

TEST_CASE("elasto-plastic line: sliding settles to the Stribeck curve with both load terms",
          "[sim][friction]") {
  const LineFrictionConfig cfg = prototype_plant_config().friction2;
  REQUIRE(cfg.elastic_fraction > 0.0);
  const LuGreConfig<double>& c = cfg.lugre;
  for (double w : {-150.0, -20.0, -3.0, -0.5, 0.5, 3.0, 20.0, 150.0}) {
    for (double load : {0.0, 200.0, 600.0}) {
      LineFriction f(cfg);
      double tau = 0.0;
      for (int k = 0; k < 20000; ++k) tau = f.step(w, load, 1e-4);  // 2 s at constant speed
      // Closed form: Fc' + (Fs' - Fc') exp(-(w/ws)^2) + b w, Fc' with mu_load, Fs' with the
      // static coefficient.
      const double fc = c.Fc + c.mu_load * load, fs = c.Fs + cfg.mu_load_static * load;
      const double expect =
          (fc + (fs - fc) * std::exp(-(w / c.ws) * (w / c.ws))) * (w > 0 ? 1 : -1) + c.b * w;
      INFO("w = " << w << " rad/s, load " << load << " N: expected " << expect << ", got " << tau);
      CHECK(tau == Approx(expect).epsilon(1e-6));
      CHECK(f.steady_state_torque(w, load) == Approx(expect).epsilon(1e-12));
    }
  }
}

TEST_CASE("elasto-plastic line: breaks away at the static level Fs + mu_load_static F",
          "[sim][friction]") {
  const LineFrictionConfig cfg = prototype_plant_config().friction2;
  const double J = 2.6e-5;
  for (double load : {31.4, 200.0, 500.0}) {
    const LineFriction probe(cfg);
    const double fs = probe.breakaway_torque(load);
    // Slow torque ramp (fs per second): the rotor stays in pre-sliding (< 2 mrad) until the
    // torque reaches fs, then slides away.
    double moved_at = -1.0;
    LineFriction f(cfg);
    double w = 0.0, th = 0.0;
    const double dt = 1e-4;
    for (long k = 0; k < 30000; ++k) {
      const double T = fs * k * dt;
      const double tf = f.step(w, load, dt);
      w += dt * (T - tf) / J;
      th += dt * w;
      if (moved_at < 0.0 && th > 0.01) moved_at = T;
    }
    INFO("load " << load << " N: breakaway expected at " << fs << " N m, the rotor passed "
                 << "10 mrad at " << moved_at << " N m");
    REQUIRE(moved_at > 0.0);
    CHECK(moved_at == Approx(fs).epsilon(0.03));
  }
}

TEST_CASE("elasto-plastic line sticks under vibration below the elastic limit; LuGre drifts",
          "[sim][friction]") {
  // A mean torque of 60 % of the elastic limit plus a 35 % oscillation at 30 Hz (the kind of
  // dither a sign-like compensator produces): a real contact holds (pre-sliding only), the
  // plain LuGre bristle law creeps a little every cycle.
  LineFrictionConfig ep = prototype_plant_config().friction2;
  const double load = 200.0;
  const LuGreConfig<double>& c = ep.lugre;
  const double limit = ep.elastic_fraction * (c.Fc + c.mu_load * load);  // sigma0 z_ba
  const double J = 2.6e-5;
  auto torque = [&](double t) { return limit * (0.6 + 0.35 * std::sin(2 * 3.14159265 * 30 * t)); };
  double end_ep = 0.0, end_lg = 0.0;
  const double peak_ep = rotor_excursion(ep, J, load, torque, 5.0, 1e-4, &end_ep);
  LineFrictionConfig lugre = ep;
  lugre.elastic_fraction = 0.0;
  lugre.mu_load_static = 0.0;
  lugre.elastic_damping = 0.0;
  const double peak_lg = rotor_excursion(lugre, J, load, torque, 5.0, 1e-4, &end_lg);
  const double z_elastic = limit / c.sigma0;
  INFO("elastic limit deflection " << z_elastic << " rad; elasto-plastic: peak " << peak_ep
                                   << ", end " << end_ep << " rad; LuGre: peak " << peak_lg
                                   << ", end " << end_lg << " rad");
  CHECK(peak_ep <= z_elastic * (1.0 + 1e-9));  // never beyond pre-sliding
  CHECK(end_lg > 3.0 * z_elastic);             // LuGre has crept away
}

TEST_CASE("elasto-plastic line is passive on random motions", "[sim][friction][energy]") {
  // Energy absorbed, sum(tau w dt), is never less than the energy stored in the bristle.
  const LineFrictionConfig cfg = prototype_plant_config().friction2;
  dualmotor::test::Rng rng(7);
  const int cases = dualmotor::test::random_cases(200);
  for (int i = 0; i < cases; ++i) {
    LineFriction f(cfg);
    double absorbed = 0.0, worst = 0.0;
    double w = rng.uniform(-5, 5);
    const double load = rng.uniform(0, 600);
    for (int k = 0; k < 400; ++k) {
      if (rng.uniform(0, 1) < 0.1) w = rng.uniform(-1, 1) * std::pow(10.0, rng.uniform(-3, 2));
      const double dt = 1e-4;
      absorbed += f.step(w, load, dt) * w * dt;
      worst = std::min(worst, absorbed - f.stored_energy());
    }
    INFO("case " << i << ": absorbed minus stored fell to " << worst << " J (expected >= 0)");
    CHECK(worst >= -1e-12);
  }
}

TEST_CASE("line friction validation names the elasto-plastic fields", "[sim][friction]") {
  LineFrictionConfig cfg = prototype_plant_config().friction2;
  Validation ok;
  cfg.validate(ok, "plant.friction2");
  CHECK(ok.ok());
  cfg.elastic_fraction = 1.0;
  cfg.mu_load_static = 0.5 * cfg.lugre.mu_load;
  cfg.elastic_damping = -1.0;
  Validation v;
  cfg.validate(v, "plant.friction2");
  char buf[2048];
  v.format(buf, sizeof buf);
  const std::string msg = buf;
  INFO(msg);
  CHECK(msg.find("elastic_fraction") != std::string::npos);
  CHECK(msg.find("mu_load_static") != std::string::npos);
  CHECK(msg.find("elastic_damping") != std::string::npos);
}
