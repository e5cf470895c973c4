// SPDX-License-Identifier: MIT
// Identification on the simulated prototype: friction sweep + tanh fit, brake sweep + line fit.
#include "dualmotor_sim/identification.hpp"

#include <cmath>
#include <memory>

#include "dualmotor/control/force_control.hpp"
#include "dualmotor/loop.hpp"

namespace dualmotor::sim {
namespace {

// Mean of the samples accumulated over a window.
struct Mean {
  double sum = 0;
  long n = 0;
  void add(double x) {
    sum += x;
    ++n;
  }
  double value() const { return n > 0 ? sum / static_cast<double>(n) : 0.0; }
};

// One friction level: the output moves at v_ref under a hanging load, EM2 in a PI speed loop on
// its own encoder (the bench's velocity mode), EM1 at w1_set (0 or the offset speed). Returns
// the steady-state averages.
// The bench's EM2 speed loop as a ControlLoop controller. Each period it first averages the
// measurement it is given when the PREVIOUS period lay in the averaging window (that
// measurement is the state the previous command produced), then computes its command.
struct LevelController {
  LevelController(const ActuatorParams<double>& p_, double v_ref_, double w1_set_, double kp_,
                  double ki_, double ramp_, double window_, double t_end_, double& integ_)
      : p(p_),
        v_ref(v_ref_),
        w1_set(w1_set_),
        kp(kp_),
        ki(ki_),
        ramp(ramp_),
        window(window_),
        t_end(t_end_),
        integ(integ_) {}
  const ActuatorParams<double>& p;
  double v_ref, w1_set, kp, ki, ramp, window, t_end;
  double& integ;
  double v_start = 0.0, t = 0.0, prev_t = -1.0, prev_tau2 = 0.0;
  bool first = true;
  Mean v0, w1, w2, f, t2;

  bool done() const { return !(t < t_end - 1e-12); }
  Command<double> step(const Measurements<double>& m, double dt) noexcept {
    if (first) {
      v_start = p.r * (m.w1 / p.R1 + m.w2 / p.R2);
      first = false;
    }
    if (prev_t >= window) {
      v0.add(p.r * (m.w1 / p.R1 + m.w2 / p.R2));
      w1.add(m.w1);
      w2.add(m.w2);
      f.add(m.force);
      t2.add(prev_tau2);
    }
    Command<double> c;
    c.em1_mode = Em1Mode::kVelocity;
    c.em1_velocity = w1_set;
    c.brake_angle = 0.0;  // servo fully back: pads clear
    if (done()) {         // the extra period that only collects the last sample
      c.em2_torque = prev_tau2;
      prev_t = -1.0;
      return c;
    }
    const double vr = t < ramp ? v_start + (v_ref - v_start) * t / ramp : v_ref;
    const double w2_ref = p.R2 * (vr / p.r - w1_set / p.R1);
    const double e = w2_ref - m.w2;
    integ += ki * e * dt;
    const double ff = p.r * m.force / p.R2;
    c.em2_torque = ff + kp * e + integ;
    prev_t = t;
    prev_tau2 = c.em2_torque;
    t += dt;
    return c;
  }
};

FrictionPoint run_level(Actuator<double>& act, Clock& clock, const ActuatorParams<double>& p,
                        double load_mass, double v_ref, double w1_set,
                        const FrictionSweepOptions& opt, double& integ) {
  LoopConfig lc;
  lc.period = to_ticks(1.0 / opt.rate);
  ControlLoop<double> loop(act, clock, lc);
  // EM2-side inertia with the load (reflected): the loop is designed for ~30 rad/s.
  const double J = p.em2.inertia + load_mass * (p.r / p.R2) * (p.r / p.R2);
  const double kp = 30.0 * J, ki = 0.25 * 30.0 * kp;
  const double ramp = 0.25;
  LevelController ctl(p, v_ref, w1_set, kp, ki, ramp, ramp + opt.settle,
                      ramp + opt.settle + opt.average, integ);
  while (!ctl.done()) loop.period(ctl);
  loop.period(ctl);  // collects the state the last command produced
  const Mean &v0 = ctl.v0, &w1 = ctl.w1, &w2 = ctl.w2, &f = ctl.f, &t2 = ctl.t2;
  FrictionPoint pt;
  pt.v0 = v0.value();
  pt.w1 = w1.value();
  pt.w2 = w2.value();
  pt.load = f.value();
  pt.tau2 = t2.value();
  pt.friction = pt.tau2 - p.r * pt.load / p.R2;
  pt.offset = w1_set != 0.0;
  return pt;
}

}  // namespace

FrictionIdentification identify_friction(const SimConfig& base, const FrictionSweepOptions& opt) {
  FrictionIdentification out;
  out.options = opt;
  for (double load : opt.loads) {
    for (int with_offset = 0; with_offset < 2; ++with_offset) {
      SimConfig cfg = base;
      cfg.seed = opt.seed;
      cfg.plant.patient.mass = load / cfg.plant.patient.g;
      cfg.plant.patient.initial_mode = PatientMode::kFree;
      cfg.plant.patient.contact_enabled = false;
      cfg.plant.patient.fall_time = std::numeric_limits<double>::infinity();
      cfg.plant.patient.initial_height = 1.0;
      cfg.plant.initial_tension = -1.0;
      cfg.plant.trajectory.clear();
      auto sim = std::make_unique<SimulatedActuator<double>>(cfg);
      SimulatedClock<double> clock(*sim);
      double integ = 0.0;
      const double w1_set = with_offset ? opt.em1_offset : 0.0;
      // Levels from slow to fast, alternating direction, so the load moves back and forth.
      for (double v : opt.speeds) {
        for (double sgn : {1.0, -1.0}) {
          out.points.push_back(run_level(*sim, clock, cfg.plant.actuator, cfg.plant.patient.mass,
                                         sgn * v, w1_set, opt, integ));
        }
      }
    }
  }
  std::vector<double> w, l, tau;
  for (const FrictionPoint& pt : out.points) {
    w.push_back(pt.w2);
    l.push_back(pt.load);
    tau.push_back(pt.friction);
  }
  out.fit = fit_tanh_friction(w.data(), l.data(), tau.data(), w.size(), opt.w_s);
  return out;
}

BrakeIdentification identify_brake(const SimConfig& base, const BrakeSweepOptions& opt) {
  BrakeIdentification out;
  const ActuatorParams<double>& p = base.plant.actuator;
  const double dt = 1.0 / 250.0;
  for (double angle = opt.angle_min; angle <= opt.angle_max + 1e-9; angle += opt.angle_step) {
    // The strap is anchored: a heavy mass resting on a stiff support, initially slack-free.
    SimConfig cfg = base;
    cfg.seed = opt.seed;
    PatientConfig& pc = cfg.plant.patient;
    pc.mass = 400.0;
    pc.initial_mode = PatientMode::kFree;
    pc.contact_enabled = true;
    pc.initial_height = 1.0;
    pc.contact_height = 1.0 + pc.mass * pc.g / pc.contact_stiffness;
    pc.fall_time = std::numeric_limits<double>::infinity();
    cfg.plant.trajectory.clear();
    cfg.plant.initial_tension = 0.0;
    auto sim = std::make_unique<SimulatedActuator<double>>(cfg);
    SimulatedClock<double> clock(*sim);
    LoopConfig lc;
    lc.period = to_ticks(dt);
    ControlLoop<double> loop(*sim, clock, lc);
    // The sweep as a ControlLoop controller: each period first judges the state the previous
    // command produced (the measurement it is given), then commands the next period.
    struct Sweep {
      Sweep(const ActuatorParams<double>& p_, const BrakeSweepOptions& opt_, double angle_)
          : p(p_), opt(opt_), angle(angle_) {}
      const ActuatorParams<double>& p;
      const BrakeSweepOptions& opt;
      double angle;
      double t = 0.0, prev_t = -1.0, slip_start = -1.0;
      bool done = false;
      Measurements<double> m{};
      Mean f, w2;
      Command<double> step(const Measurements<double>& meas, double period) noexcept {
        m = meas;
        if (prev_t >= 0.0) {
          const double tp = prev_t;
          if (slip_start < 0.0 && tp > 0.5 && m.w2 < -0.5 * p.R2 * opt.em1_speed / p.R1) {
            slip_start = tp;
          }
          if (slip_start >= 0.0 && tp >= slip_start + opt.slip_time) {
            f.add(m.force);
            w2.add(m.w2);
            if (tp >= slip_start + opt.slip_time + opt.average) done = true;
          }
        }
        if (!(t < opt.max_time)) done = true;
        Command<double> c;
        c.em1_mode = Em1Mode::kVelocity;
        c.em1_velocity = t < 0.5 ? 0.0 : opt.em1_speed;  // wait for the servo, then pull
        c.em2_torque = 0.0;
        c.brake_angle = angle;
        prev_t = t;
        t += period;
        return c;
      }
    } sweep(p, opt, angle);
    while (!sweep.done) loop.period(sweep);
    const Measurements<double>& m = sweep.m;
    const Mean& f = sweep.f;
    const double slip_start = sweep.slip_start;
    BrakePoint pt;
    pt.angle = angle;
    pt.slipped = slip_start >= 0.0 && f.n > 0;
    pt.force = pt.slipped ? f.value() : m.force;
    pt.torque = pt.force * p.r / p.R2;
    out.points.push_back(pt);
  }
  // Saturated region: from the first angle at which EM1 could not make the brake slip (it
  // holds more than EM1 pulls: fully closed in practice) or whose torque is within 2 % of the
  // largest slipping torque (the caliper's end of travel).
  double tmax = 0.0;
  for (const BrakePoint& pt : out.points) {
    if (pt.slipped) tmax = std::max(tmax, pt.torque);
  }
  out.saturated_from = out.points.size();
  const double floor0 = out.points.empty() ? 0.0 : out.points.front().torque;
  for (std::size_t i = 1; i < out.points.size(); ++i) {
    const BrakePoint& pt = out.points[i];
    const bool plateau =
        pt.torque > floor0 + 0.05 * tmax && pt.torque - out.points[i - 1].torque < 0.02 * tmax;
    if (!pt.slipped || plateau) {
      out.saturated_from = i;
      break;
    }
  }
  std::vector<double> a, tq;
  for (std::size_t i = 0; i < out.saturated_from; ++i) {
    if (!out.points[i].slipped) continue;
    a.push_back(out.points[i].angle);
    tq.push_back(out.points[i].torque);
  }
  // Below contact the slipping force is EM2-line friction only: the fit uses the points above
  // that floor by more than 5 % of the largest torque.
  out.fit = fit_brake_calibration(a.data(), tq.data(), a.size(), floor0 + 0.05 * tmax);
  BrakeCalibration<double> cal = BrakeCalibration<double>::for_brake(p.brake);
  if (out.fit.ok && out.saturated_from < out.points.size()) {
    cal.k = out.fit.k;
    cal.angle_contact = out.fit.angle_contact;
    // Fully closed: the first saturated angle (beyond it more travel adds no torque, or the
    // brake already holds more than EM1 can pull).
    cal.angle_max = std::min(out.points[out.saturated_from].angle, cal.servo.angle_range);
    cal.angle_open = std::max(0.0, cal.angle_contact - 0.35);
  }
  out.calibration = cal;
  return out;
}

const Identification& prototype_identification() {
  static const Identification id = [] {
    Identification r;
    const SimConfig cfg = prototype_sim_config(1);
    // The offset runs use the EM1 speed the offset controller (c) will run at.
    FrictionSweepOptions fo;
    fo.em1_offset = ForceControlConfig<double>::preset(ForceAlgorithm::kFrictionCompOffset,
                                                       prototype_params<double>())
                        .em1_offset_speed;
    r.friction = identify_friction(cfg, fo);
    r.brake = identify_brake(cfg, BrakeSweepOptions{});
    return r;
  }();
  return id;
}

}  // namespace dualmotor::sim
