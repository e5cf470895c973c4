// SPDX-License-Identifier: MIT
// Simulated sensors: sample rates and timestamps as configured, delay, quantisation steps,
// the HX711's averaging, noise statistics (within a confidence interval), encoder
// quantisation and speed from count differences, the noise generator's determinism.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include <dualmotor/sim/sim.hpp>

#include "support/alloc_counter.hpp"

using namespace dualmotor::sim;

namespace {
constexpr double kTwoPi = 6.283185307179586;
}

TEST_CASE("noise generator: same seed same sequence, moments of the normal samples",
          "[sim][sensors][noise]") {
  NoiseRng a(5), b(5), c(6);
  bool same = true, differ = false;
  for (int i = 0; i < 1000; ++i) {
    const double x = a.normal(), y = b.normal(), z = c.normal();
    same = same && (x == y);
    differ = differ || (x != z);
  }
  CHECK(same);
  CHECK(differ);
  NoiseRng r(123);
  const int n = 200000;
  double s1 = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    s1 += x;
    s2 += x * x;
  }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  // 5-sigma bands: sd(mean) = 1/sqrt(n), sd(var) = sqrt(2/n).
  CHECK(std::abs(mean) < 5.0 / std::sqrt(double(n)));
  CHECK(std::abs(var - 1.0) < 5.0 * std::sqrt(2.0 / n));
}

TEST_CASE("load cell: conversions at the configured rate, stamped at data-ready",
          "[sim][sensors][loadcell]") {
  for (const double rate : {80.0, 10.0}) {
    LoadCellConfig cfg;
    cfg.sample_rate = rate;
    cfg.noise_sd = 0.0;
    LoadCell cell(cfg, 1);
    const double dt = 1e-4;
    std::vector<double> stamps;
    stamps.reserve(200);
    SensorSample s, prev;
    bool have = false;
    dualmotor::test::AllocationGuard guard;
    for (long k = 1; k <= 20000; ++k) {  // 2 s
      const double t = k * dt;
      cell.update(t, dt, 100.0);
      if (cell.read(t, s) && (!have || s.stamp != prev.stamp)) {
        if (stamps.size() < stamps.capacity()) stamps.push_back(s.stamp);
        prev = s;
        have = true;
        // Age at the first step it is visible: 0 (no delay configured).
        CHECK(std::abs(t - s.stamp) < 1e-12);
      }
    }
    CHECK(guard.count() == 0);
    INFO("rate " << rate << " Hz: " << stamps.size() << " conversions in 2 s");
    CHECK(stamps.size() == static_cast<std::size_t>(std::lround(2.0 * rate)));
    for (std::size_t i = 0; i < stamps.size(); ++i) {
      CHECK(stamps[i] == Approx((i + 1) / rate).margin(1e-9));
    }
  }
}

TEST_CASE("load cell: delay, averaging over the conversion, quantisation, noise sd",
          "[sim][sensors][loadcell]") {
  const double dt = 1e-4;
  SECTION("a delayed conversion becomes visible `delay` after its stamp") {
    LoadCellConfig cfg;
    cfg.noise_sd = 0.0;
    cfg.delay = 0.005;
    LoadCell cell(cfg, 1);
    SensorSample s;
    for (long k = 1; k <= 10000; ++k) {
      const double t = k * dt;
      cell.update(t, dt, 50.0);
      if (cell.read(t, s)) {
        const double age = t - s.stamp;
        CHECK(age >= cfg.delay - 1e-9);
        CHECK(age < cfg.delay + 1.0 / cfg.sample_rate + 1e-9);
      } else {
        CHECK(t < 1.0 / cfg.sample_rate + cfg.delay + 1e-9);
      }
    }
  }
  SECTION("each value is the mean tension over its conversion period (HX711 integrates)") {
    LoadCellConfig cfg;
    cfg.noise_sd = 0.0;
    cfg.resolution = 0.0;
    LoadCell cell(cfg, 1);
    const double slope = 400.0;  // N/s ramp
    SensorSample s;
    double last_stamp = -1;
    int checked = 0;
    for (long k = 1; k <= 10000; ++k) {
      const double t = k * dt;
      cell.update(t, dt, slope * t);
      if (cell.read(t, s) && s.stamp != last_stamp) {
        last_stamp = s.stamp;
        // Mean of slope * t over the steps (t - T, t]: slope (t - T/2 + dt/2).
        const double T = 1.0 / cfg.sample_rate;
        CHECK(s.value == Approx(slope * (s.stamp - 0.5 * T + 0.5 * dt)).epsilon(1e-9));
        ++checked;
      }
    }
    CHECK(checked == 80);
  }
  SECTION("values are multiples of the resolution; the noise sd is as configured") {
    LoadCellConfig cfg;
    cfg.sample_rate = 80.0;
    cfg.noise_sd = 2.0;
    cfg.resolution = 0.1;
    LoadCell cell(cfg, 99);
    SensorSample s;
    double last_stamp = -1, s1 = 0, s2 = 0;
    long n = 0, off_grid = 0;
    const double truth = 512.34;
    for (long k = 1; k <= 2000000; ++k) {  // 200 s: 16000 conversions
      const double t = k * dt;
      cell.update(t, dt, truth);
      if (cell.read(t, s) && s.stamp != last_stamp) {
        last_stamp = s.stamp;
        const double q = s.value / cfg.resolution;
        if (std::abs(q - std::round(q)) > 1e-6) ++off_grid;
        const double e = s.value - truth;
        s1 += e;
        s2 += e * e;
        ++n;
      }
    }
    REQUIRE(n == 16000);
    const double mean = s1 / n, sd = std::sqrt(s2 / n - mean * mean);
    // Oracle: noise sd 2 N plus uniform quantisation (q^2/12) in quadrature; 5-sigma bands
    // (sd of the sample sd ~ sigma / sqrt(2 n)).
    const double sigma = std::sqrt(4.0 + 0.01 / 12.0);
    INFO("mean error " << mean << " N, sd " << sd << " N over " << n << " samples");
    CHECK(off_grid == 0);
    CHECK(std::abs(mean) < 5.0 * sigma / std::sqrt(double(n)));
    CHECK(std::abs(sd - sigma) < 5.0 * sigma / std::sqrt(2.0 * n));
  }
}

TEST_CASE("encoders: quantised to 2 pi / counts, sampled at their rate, speed from differences",
          "[sim][sensors][encoder]") {
  for (const double cpr : {2000.0, 8192.0}) {
    EncoderConfig cfg;
    cfg.counts_per_rev = cpr;
    cfg.sample_rate = 1000.0;
    Encoder enc(cfg);
    const double dt = 1e-4, w = 37.3;  // rad/s, constant
    const double q = kTwoPi / cpr;
    SensorSample s;
    double last_stamp = -1, speed_sum = 0;
    long samples = 0, bad_angle = 0, bad_stamp = 0;
    double first_angle = 0, last_angle = 0, first_stamp = 0;
    for (long k = 0; k <= 20000; ++k) {
      const double t = k * dt;
      const double theta = 0.123 + w * t;
      enc.update(t, dt, theta);
      if (enc.read(t, s) && s.stamp != last_stamp) {
        last_stamp = s.stamp;
        // The reported angle is floor(theta / q) q: at most one count below the truth.
        const double truth = 0.123 + w * s.stamp;
        if (!(s.value <= truth + 1e-12 && truth - s.value < q)) ++bad_angle;
        const double n_count = s.value / q;
        if (std::abs(n_count - std::round(n_count)) > 1e-6) ++bad_angle;
        if (std::abs(s.stamp * cfg.sample_rate - std::round(s.stamp * cfg.sample_rate)) > 1e-6) {
          ++bad_stamp;
        }
        if (samples == 0) {
          first_angle = s.value;
          first_stamp = s.stamp;
        } else {
          speed_sum += s.rate;
        }
        last_angle = s.value;
        ++samples;
      }
    }
    INFO("counts/rev " << cpr << ", samples " << samples);
    CHECK(samples == 2001);  // 0 .. 2 s at 1 kHz
    CHECK(bad_angle == 0);
    CHECK(bad_stamp == 0);
    // Speeds from count differences telescope: their mean is the count change over the time.
    const double mean_speed = speed_sum / (samples - 1);
    CHECK(mean_speed == Approx((last_angle - first_angle) / (last_stamp - first_stamp)));
    CHECK(std::abs(mean_speed - w) < q / (last_stamp - first_stamp) + 1e-9);
    // A single speed sample is within one count per sample period of the truth.
    CHECK(std::abs(s.rate - w) <= q * cfg.sample_rate + 1e-9);
  }
}

TEST_CASE("simulated lift: measurements carry the sensors' own stamps at 250 Hz and 1 kHz",
          "[sim][sensors][actuator]") {
  for (const double control_dt : {0.004, 0.001}) {
    SimulatedActuator<double> sim(prototype_sim_config(3));
    dualmotor::Command<double> cmd;
    cmd.brake_angle = 2.4;
    sim.write(cmd);
    dualmotor::Measurements<double> m;
    dualmotor::Tick last_force_stamp = dualmotor::kNoStamp;
    int new_force = 0;
    for (int k = 0; k < std::lround(1.0 / control_dt); ++k) {
      sim.advance(control_dt);
      sim.read(m);
      CHECK(m.time == std::llround((k + 1) * control_dt * 1e6));  // integer microseconds
      CHECK(m.time - m.encoder_stamp < 1000);                     // 1 kHz encoders
      if (m.force_stamp != dualmotor::kNoStamp) {
        CHECK(m.time - m.force_stamp < 12500);  // 80 Hz
        if (m.force_stamp != last_force_stamp) ++new_force;
        last_force_stamp = m.force_stamp;
      }
    }
    CHECK(new_force == 80);  // 80 conversions per second, each seen once
    // The measured force is the hanging patient's weight plus noise.
    CHECK(m.force == Approx(70.0 * dualmotor::kGravity<double>).margin(10.0));
  }
}
