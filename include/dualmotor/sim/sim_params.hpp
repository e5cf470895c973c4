// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The prototype's "true" plant for the simulator. Every value the paper does not give is an
/// assumption (S1...S9 in docs/assumptions.md); they are chosen to be physically plausible and
/// calibrated to the paper's measured behaviour (3.2 kgf backdriving force, 318 kgf HF force,
/// servo brake), never to a controller result.

#include "dualmotor/core/params.hpp"
#include "dualmotor/sim/simulated_actuator.hpp"

namespace dualmotor::sim {

/// The prototype's true plant: the controllers' prototype_params() where the paper gives the
/// value, and slightly different "truths" where a real lift differs from its datasheet model.
/// The patient defaults to 70 kg hanging free at 1 m (transfer); scenarios replace the patient
/// and the trajectory.
/// @ingroup sim
inline PlantConfig prototype_plant_config() noexcept {
  PlantConfig c;
  c.actuator = prototype_params<double>();
  // S1: the true EM2-line inertia is 4 % above the paper's computed 5.1 kg (bearings, fasteners).
  c.actuator.em2.inertia = 2.519e-5 * 1.04;
  // S2: the lines' viscous friction lives in the LuGre models (b); the D matrix keeps b0 only.
  c.actuator.em1.damping = 0.0;
  c.actuator.em2.damping = 0.0;
  c.actuator.b0 = 0.5;

  // S3: EM1 line (RE40 + GP 42 C + planetary ring), at EM1's shaft. Coulomb 4 mN m plus 10 % of
  // the transmitted torque (F r / R1), stiction 1.2 mN m above; pre-sliding ~1 mrad; viscous
  // 5e-6 N m s/rad; sigma1 small enough for passivity (sigma1 (Fs - Fc) <= b Fc).
  const double t1 = c.actuator.r / c.actuator.R1;  // motor torque per newton of strap force
  c.friction1.enabled = true;
  c.friction1.lugre.Fc = 0.004;
  c.friction1.lugre.Fs = 0.0052;
  c.friction1.lugre.ws = 5.0;
  c.friction1.lugre.delta = 2.0;
  c.friction1.lugre.sigma0 = 5.0;
  c.friction1.lugre.sigma1 = 1.5e-5;
  c.friction1.lugre.b = 5e-6;
  c.friction1.lugre.mu_load = 0.10 * t1;

  // S4: EM2 line (sun gear, spur stages, drum), at EM2's shaft; reasoning in docs/assumptions.md
  // S4. Greased steel teeth and bearings: static friction (boundary lubrication) 1/0.6 = 1.67
  // times the sliding friction (mixed film), for the load-independent part (seals, bearings,
  // grease) and the load-dependent part (teeth) alike; sliding loss 8 % of the transmitted torque
  // (three stages at ~97.5 %), so 13.3 % at breakaway; Stribeck speed 4 rad/s (the slow stages'
  // contacts reach a few mm/s); pre-sliding ~1 mrad at the motor shaft (a few um at a tooth),
  // purely elastic up to 90 % of the Coulomb level (elasto-plastic: no LuGre drift).
  // The paper's 3.2 kgf backdriving force is a breakaway force, so it fixes the static level:
  // Fs + mu_load_static F = F r / R2 at F = 3.2 kgf; the sliding level follows from the ratio.
  const double t2 = c.actuator.r / c.actuator.R2;
  const double f_backdrive = 3.2 * kGravity<double>;
  const double static_ratio2 = 1.0 / 0.6;
  c.friction2.enabled = true;
  c.friction2.lugre.mu_load = 0.08 * t2;
  c.friction2.mu_load_static = static_ratio2 * c.friction2.lugre.mu_load;
  c.friction2.lugre.Fs = f_backdrive * t2 - c.friction2.mu_load_static * f_backdrive;
  c.friction2.lugre.Fc = c.friction2.lugre.Fs / static_ratio2;
  c.friction2.lugre.ws = 4.0;
  c.friction2.lugre.delta = 2.0;
  c.friction2.lugre.sigma0 = 70.0;
  c.friction2.lugre.b = 5e-4;
  // Passivity at every load: sigma1 (Fs' - Fc') <= b Fc' with Fs'/Fc' = 1.67.
  c.friction2.lugre.sigma1 = 7e-4;
  c.friction2.elastic_fraction = 0.9;
  // Pre-sliding is well damped (grease film, micro-slip): damping ratio ~0.3 of the bristle
  // against EM2's rotor, 0.3 * 2 sqrt(sigma0 I2) = 0.026 N m s/rad.
  c.friction2.elastic_damping = 0.026;

  // S5: strap (1.5 m of 25 mm polyester webbing plus harness).
  c.strap.stiffness = 4e4;
  c.strap.damping = 200.0;

  // S6: brake servo (DS3235SG through a spring) and caliper. In HF the closed brake alone
  // reacts the whole strap load on EM2's line (F r / R2): holding the paper's 318 kgf needs a
  // static capacity >= 6.9 N m, so the true fully-closed brake is stronger than the
  // controller-side A6 value (2.9 N m, which holds only ~150 kgf); see docs/assumptions.md.
  c.brake.max_torque = 6.0;
  c.brake.static_ratio = 1.2;
  c.brake.contact_angle = 0.6;
  c.brake.full_angle = 2.4;
  c.brake.preload_fraction = 0.08;
  c.brake.preload_span = 0.03;
  c.brake.progressive = 0.35;
  c.brake.angle_min = 0.0;
  c.brake.angle_max = 3.14159265358979;
  c.brake.rate_limit = 8.0;
  c.brake.delay = 0.02;
  c.brake.normally_closed = false;
  c.brake.initial_angle = 2.4;  // closed: the lift starts in transfer mode

  // S7: drivers. ESCON 50/5 speed loop at 5 kHz (~40 Hz bandwidth); ODrive current loop 300 Hz,
  // EM2 torque 3 % below the command (kt from the datasheet vs the real motor).
  c.em1_driver.torque_loop.bandwidth = 4000.0;
  c.em1_driver.rate = 5000.0;
  c.em1_driver.kp = 4e-3;
  c.em1_driver.ki = 0.2;
  c.em1_driver.max_speed = c.actuator.em1.no_load_speed();
  c.em2_driver.bandwidth = 1885.0;
  c.em2_driver.torque_gain = 0.97;

  // S9: patient (transfer: hanging free, nothing below).
  c.patient.mass = 70.0;
  c.patient.initial_mode = PatientMode::kFree;
  c.patient.initial_height = 1.0;
  c.patient.contact_enabled = true;
  c.patient.contact_height = 0.3;
  c.patient.contact_stiffness = 3e4;
  c.patient.contact_damping = 2000.0;
  c.initial_tension = -1.0;
  c.dt = 1e-4;
  return c;
}

/// The prototype with its sensors (S8): RE40 encoder 500 CPT x4, EM2 8192 counts/rev, both read
/// at 1 kHz; HX711 at 80 Hz, 2 N noise, 0.1 N steps.
/// @ingroup sim
inline SimConfig prototype_sim_config(std::uint64_t seed = 1) noexcept {
  SimConfig s;
  s.plant = prototype_plant_config();
  s.encoder1 = EncoderConfig{2000.0, 1000.0, 0.0, 0.0};
  s.encoder2 = EncoderConfig{8192.0, 1000.0, 0.0, 0.0};
  s.load_cell.sample_rate = 80.0;
  s.load_cell.noise_sd = 2.0;
  s.load_cell.resolution = 0.1;
  s.load_cell.delay = 0.0;
  s.seed = seed;
  return s;
}

}  // namespace dualmotor::sim
