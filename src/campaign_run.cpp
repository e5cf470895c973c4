// SPDX-License-Identifier: MIT
// The Monte-Carlo fall-safety campaign: sampling, scenarios, one closed-loop run, threads.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "dualmotor/control/arrest_planner.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/campaign.hpp"
#include "dualmotor_sim/experiments.hpp"

namespace dualmotor::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// Counter-based randomness: splitmix64 of (seed, set, index, stream). A sample depends on its
// own index only, never on which worker or in which order it is drawn.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

struct SampleRng {
  std::uint64_t state;
  SampleRng(std::uint64_t seed, int set, std::uint64_t index)
      : state(mix(mix(mix(seed) ^ (0x5bd1e995ull * static_cast<std::uint64_t>(set + 1))) ^ index)) {
  }
  std::uint64_t next() {
    state += 0x9e3779b97f4a7c15ull;
    return mix(state);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double in(const Range& r) { return r.lo + (r.hi - r.lo) * uniform(); }
  double in(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

Phase phase(PhaseKind k, double duration, double height = 0.0) {
  Phase p;
  p.kind = k;
  p.duration = duration;
  p.height = height;
  return p;
}

void check_range(std::ostringstream& os, const char* name, const Range& r, double lo, double hi) {
  if (!(std::isfinite(r.lo) && std::isfinite(r.hi) && r.lo >= lo && r.hi <= hi && r.lo <= r.hi)) {
    os << name << " = [" << r.lo << ", " << r.hi << "] must be an interval within [" << lo << ", "
       << hi << "]\n";
  }
}

bool divides(double rate, double physics) {
  const double k = physics / rate;
  return std::abs(k - std::round(k)) < 1e-9 * k;
}

}  // namespace

const char* to_string(CampaignSet s) noexcept {
  return s == CampaignSet::kFalls ? "falls" : "normal";
}
const char* to_string(CampaignLaw l) noexcept {
  return l == CampaignLaw::kPaper ? "paper" : "planner";
}
const char* to_string(CampaignDetector d) noexcept {
  return d == CampaignDetector::kPaperSpeed ? "paper_speed" : "predictive";
}
bool parse_campaign_set(const std::string& s, CampaignSet& out) noexcept {
  if (s == "falls")
    out = CampaignSet::kFalls;
  else if (s == "normal")
    out = CampaignSet::kNormal;
  else
    return false;
  return true;
}
bool parse_campaign_law(const std::string& s, CampaignLaw& out) noexcept {
  if (s == "paper")
    out = CampaignLaw::kPaper;
  else if (s == "planner")
    out = CampaignLaw::kPlanner;
  else
    return false;
  return true;
}
bool parse_campaign_detector(const std::string& s, CampaignDetector& out) noexcept {
  if (s == "paper_speed")
    out = CampaignDetector::kPaperSpeed;
  else if (s == "predictive")
    out = CampaignDetector::kPredictive;
  else
    return false;
  return true;
}

bool campaign_arms_available() noexcept { return true; }

std::string CampaignOptions::validate() const {
  std::ostringstream os;
  if (!(std::isfinite(control_rate) && control_rate >= 100.0 && control_rate <= 1000.0)) {
    os << "control_rate = " << control_rate << " must lie in [100, 1000] Hz\n";
  }
  if (!(std::isfinite(physics_rate) && physics_rate >= 1000.0 && physics_rate <= 100000.0)) {
    os << "physics_rate = " << physics_rate << " must lie in [1000, 100000] Hz\n";
  } else {
    for (double r : {control_rate, 10.0, 80.0, 500.0, 1000.0}) {
      if (std::isfinite(r) && r > 0 && !divides(r, physics_rate)) {
        os << "physics_rate = " << physics_rate << " must be a multiple of " << r
           << " Hz (control rate and sensor rates 10, 80, 500, 1000 Hz), e.g. 2000, 4000, 10000\n";
        break;
      }
    }
  }
  if (!(std::isfinite(a_d) && a_d > 0.0 && a_d <= 10.0)) {
    os << "a_d = " << a_d << " must lie in (0, 10] m/s^2\n";
  }
  if (!(std::isfinite(budget) && budget > 0.0 && budget <= 2.0)) {
    os << "budget = " << budget << " must lie in (0, 2] m\n";
  }
  if (!(std::isfinite(duration) && duration >= 6.0 && duration <= 60.0)) {
    os << "duration = " << duration << " must lie in [6, 60] s\n";
  }
  check_range(os, "mass", mass, 20.0, 300.0);
  check_range(os, "onset_height", onset_height, 0.7, 1.3);
  check_range(os, "unloading", unloading, 0.0, 500.0);
  check_range(os, "brake_scale", brake_scale, 0.1, 3.0);
  // The simulated servo remembers 256 commands: 1.02 s at 250 Hz.
  const double max_delay =
      std::isfinite(control_rate) && control_rate > 0 ? std::min(1.0, 250.0 / control_rate) : 1.0;
  check_range(os, "servo_delay", servo_delay, 0.0, max_delay);
  check_range(os, "servo_rate", servo_rate, 0.5, 100.0);
  check_range(os, "detect_scale", detect_scale, 0.5, 2.0);
  check_range(os, "debounce", debounce, 0.0, 0.1);
  check_range(os, "load_cell_noise", load_cell_noise, 0.0, 50.0);
  check_range(os, "mass_error", mass_error, -0.5, 0.5);
  if (!(load_cell_fast_fraction >= 0.0 && load_cell_fast_fraction <= 1.0)) {
    os << "load_cell_fast_fraction = " << load_cell_fast_fraction << " must lie in [0, 1]\n";
  }
  if (!(encoder_fast_fraction >= 0.0 && encoder_fast_fraction <= 1.0)) {
    os << "encoder_fast_fraction = " << encoder_fast_fraction << " must lie in [0, 1]\n";
  }
  if ((law != CampaignLaw::kPaper || detector != CampaignDetector::kPaperSpeed) &&
      !campaign_arms_available()) {
    os << "law = " << to_string(law) << ", detector = " << to_string(detector)
       << ": this build's LiftController has only the paper law and detector (paper, "
          "paper_speed)\n";
  }
  return os.str();
}

CampaignSample make_campaign_sample(const CampaignOptions& opt, std::uint64_t index) {
  SampleRng rng(opt.seed, static_cast<int>(opt.set), index);
  CampaignSample s;
  s.index = static_cast<double>(index);
  s.set = static_cast<double>(opt.set);
  // Hardware and sensors first (the same draws for both sets).
  s.mass = rng.in(opt.mass);
  s.brake_scale = rng.in(opt.brake_scale);
  s.servo_delay = rng.in(opt.servo_delay);
  s.servo_rate = rng.in(opt.servo_rate);
  s.detect_scale = rng.in(opt.detect_scale);
  s.debounce = rng.in(opt.debounce);
  s.load_cell_rate = rng.uniform() < opt.load_cell_fast_fraction ? 80.0 : 10.0;
  s.load_cell_noise = rng.in(opt.load_cell_noise);
  s.encoder_rate = rng.uniform() < opt.encoder_fast_fraction ? 1000.0 : 500.0;
  s.noise_seed = static_cast<double>(rng.next() >> 11);
  s.unloading = std::min(rng.in(opt.unloading), 0.4 * s.mass * kGravity<double>);
  s.residual_support = 0.0;
  s.residual_tau = 0.15;
  s.onset_time = s.fall_time = kNaN;
  if (opt.set == CampaignSet::kFalls) {
    const int type = static_cast<int>(rng.uniform() * 3.0);
    s.type = static_cast<double>(std::min(type, 2));
    s.onset_height = rng.in(opt.onset_height);
    s.contact_height = 0.45;
    s.walk_speed = rng.in(0.4, 0.9);
    const double walk_time = rng.in(0.5, 2.0);
    s.move_size = rng.in(0.015, 0.022);  // walk amplitude before the fall
    s.onset_time = 1.5 + walk_time;
    s.fall_time = s.onset_time;
    switch (static_cast<FallType>(s.type)) {
      case FallType::kLegsGiveWay:
        s.residual_support = rng.in(0.2, 0.6);
        s.residual_tau = rng.in(0.1, 0.4);
        break;
      case FallType::kFreeFall:
        s.residual_support = 0.0;
        s.residual_tau = 0.15;
        break;
      case FallType::kStumble: {
        // A fast dip (min-jerk, peak speed vp at peak acceleration ap), then the legs give way
        // with a high support fading slowly.
        const double vp = rng.in(0.3, 0.6), ap = rng.in(3.0, 6.0);
        const double T = 3.0792 * vp / ap;
        s.move_speed = vp;
        s.move_accel = ap;
        s.move_size = vp * T / 1.875;
        s.fall_time = s.onset_time + T;
        s.residual_support = rng.in(0.5, 0.8);
        s.residual_tau = rng.in(0.2, 0.5);
        break;
      }
    }
  } else {
    const int type = static_cast<int>(rng.uniform() * 4.0);
    s.type = static_cast<double>(std::min(type, 3));
    s.walk_speed = 0.0;
    switch (static_cast<NormalType>(s.type)) {
      case NormalType::kSitDown:
        s.onset_height = rng.in(0.93, 1.03);
        s.move_size = rng.in(0.35, 0.45);
        s.move_speed = rng.in(0.5, 0.8);
        s.move_accel = 5.7735 * s.move_size / std::pow(1.875 * s.move_size / s.move_speed, 2.0);
        s.contact_height = s.onset_height - s.move_size - 0.03;
        break;
      case NormalType::kStandUp:
        s.onset_height = rng.in(0.53, 0.63);
        s.move_size = rng.in(0.35, 0.45);
        s.move_speed = rng.in(0.35, 0.6);
        s.move_accel = rng.in(0.02, 0.05);  // depth of the lean dip [m]
        s.contact_height = s.onset_height - 0.05;
        break;
      case NormalType::kWalk: {
        s.onset_height = rng.in(0.9, 1.05);
        s.walk_speed = rng.in(0.5, 1.1);
        const double f = rng.in(1.2, 2.2);
        s.move_accel = f;
        s.move_size = std::min(rng.in(0.015, 0.03), 0.3 / (2.0 * kPi * f));
        s.move_speed = 2.0 * kPi * f * s.move_size;
        s.contact_height = 0.45;
        break;
      }
      case NormalType::kRecoveredStumble: {
        s.onset_height = rng.in(0.9, 1.05);
        s.move_speed = rng.in(0.2, 0.45);
        s.move_accel = rng.in(2.0, 4.0);
        const double T = 3.0792 * s.move_speed / s.move_accel;
        s.move_size = s.move_speed * T / 1.875;
        s.contact_height = 0.45;
        break;
      }
    }
    s.onset_time = 1.5;
  }
  // Drawn last: the other draws of a sample do not depend on it.
  s.mass_error = rng.in(opt.mass_error);
  return s;
}

Scenario campaign_scenario(const CampaignOptions& opt, const CampaignSample& s) {
  Scenario sc;
  sc.set_name(opt.set == CampaignSet::kFalls ? "campaign_fall" : "campaign_normal");
  sc.patient.mass = s.mass;
  sc.patient.initial_height = s.onset_height;
  sc.patient.contact_height = s.contact_height;
  sc.patient.contact = true;
  sc.patient.initial_strap_force = s.unloading;
  sc.controller.algorithm = ForceAlgorithm::kDob;
  sc.controller.fall_deceleration = opt.a_d;
  sc.controller.fall_max_force = opt.max_force;
  sc.controller.fall_detect_speed = 0.9 * s.detect_scale;
  sc.sim.control_rate = opt.control_rate;
  sc.sim.physics_rate = opt.physics_rate;
  sc.sim.seed = static_cast<std::uint64_t>(s.noise_seed);
  OperatorEvent e;
  e.time = 0.0;
  e.action = OperatorAction::kSetMass;
  e.value = s.mass * (1.0 + s.mass_error);  // the weighing's result, not the truth
  sc.add_event(e);
  e.time = 0.2;
  e.action = OperatorAction::kAssist;
  e.value = s.unloading;
  sc.add_event(e);
  sc.add_phase(phase(PhaseKind::kHold, 1.5));  // assistance engages
  if (opt.set == CampaignSet::kFalls) {
    Phase w;
    w.kind = PhaseKind::kWalk;
    w.speed = s.walk_speed;
    w.distance = s.walk_speed * (s.onset_time - 1.5);
    w.step_length = 0.5;
    w.amplitude = s.move_size;
    if (static_cast<FallType>(s.type) == FallType::kStumble) w.amplitude = 0.018;
    sc.add_phase(w);
    if (static_cast<FallType>(s.type) == FallType::kStumble) {
      sc.add_phase(phase(PhaseKind::kMove, s.fall_time - s.onset_time, -s.move_size));
    }
    Phase f = phase(PhaseKind::kFall, std::max(1.0, opt.duration - s.fall_time));
    f.residual_support = s.residual_support;
    f.residual_time_constant = s.residual_tau;
    sc.add_phase(f);
  } else {
    switch (static_cast<NormalType>(s.type)) {
      case NormalType::kSitDown:
        sc.add_phase(
            phase(PhaseKind::kStandToSit, 1.875 * s.move_size / s.move_speed, s.move_size));
        break;
      case NormalType::kStandUp:
        sc.add_phase(phase(PhaseKind::kMove, 0.5, -s.move_accel));
        sc.add_phase(phase(PhaseKind::kHold, 0.1));
        sc.add_phase(phase(PhaseKind::kSitToStand,
                           1.875 * (s.move_size + s.move_accel) / s.move_speed,
                           s.move_size + s.move_accel));
        break;
      case NormalType::kWalk: {
        Phase w;
        w.kind = PhaseKind::kWalk;
        w.speed = s.walk_speed;
        w.step_length = s.walk_speed / s.move_accel;
        w.amplitude = s.move_size;
        w.distance = s.walk_speed * 3.0;
        sc.add_phase(w);
        break;
      }
      case NormalType::kRecoveredStumble: {
        const double T = 1.875 * s.move_size / s.move_speed;
        sc.add_phase(phase(PhaseKind::kMove, T, -s.move_size));
        sc.add_phase(phase(PhaseKind::kHold, 0.25));
        sc.add_phase(phase(PhaseKind::kMove, 1.0, s.move_size));
        break;
      }
    }
    sc.add_phase(phase(PhaseKind::kHold, 1.0));
  }
  sc.sim.duration = sc.phase_start(sc.phase_count);
  return sc;
}

namespace {

// The simulator configuration of a sample: the scenario's patient and rates, then the sampled
// hardware (true brake capacity, servo delay and rate) and sensors.
SimConfig sample_sim_config(const CampaignOptions& opt, const Scenario& sc,
                            const CampaignSample& s) {
  SimConfig base = prototype_sim_config(sc.sim.seed);
  if (opt.robot != nullptr) {  // the robot's true plant, with the scenario's noise seed
    base = opt.robot->sim;
    base.seed = sc.sim.seed;
  }
  base.plant.brake.max_torque *= s.brake_scale;
  base.plant.brake.delay = s.servo_delay;
  base.plant.brake.rate_limit = s.servo_rate;
  base.load_cell.sample_rate = s.load_cell_rate;
  base.load_cell.noise_sd = s.load_cell_noise;
  base.encoder1.sample_rate = s.encoder_rate;
  base.encoder2.sample_rate = s.encoder_rate;
  SimConfig cfg;
  if (!make_sim_config(sc, base, cfg)) throw std::runtime_error("campaign: trajectory too long");
  return cfg;
}

LiftConfig<double> sample_lift_config(const CampaignOptions& opt, const Scenario& sc,
                                      const CampaignSample& s, const Identification& id) {
  LiftConfig<double> c = lift_config_for(sc, id, opt.robot);
  c.detector.debounce_time = s.debounce;
  // Commissioning measures the servo: the controller's servo model (its angle estimate and,
  // with the planner, the planned dead time and force rate) knows the sampled slew rate. The
  // brake's capacity is not re-identified (the controller keeps the nominal calibration).
  if (opt.informed_planner) {
    c.brake.servo.max_speed = s.servo_rate;
    c.brake.servo.delay = s.servo_delay;
  }
  c.arrest.method = opt.law == CampaignLaw::kPlanner ? ArrestLaw::kPlanner : ArrestLaw::kPaper;
  c.detector_kind = opt.detector == CampaignDetector::kPredictive ? FallDetectorKind::kPredictive
                                                                  : FallDetectorKind::kPaperSpeed;
  c.predictive.v_detect *= s.detect_scale;
  c.predictive.v_low *= s.detect_scale;
  c.predictive.v_predicted *= s.detect_scale;
  c.predictive.debounce_time = s.debounce;
  return c;
}

}  // namespace

LiftConfig<double> campaign_lift_config(const CampaignOptions& opt, const CampaignSample& s,
                                        const Identification& id) {
  return sample_lift_config(opt, campaign_scenario(opt, s), s, id);
}

CampaignRecord run_campaign_sample(const CampaignOptions& opt, const CampaignSample& s,
                                   const Identification& id) {
  const Scenario sc = campaign_scenario(opt, s);
  const SimConfig cfg = sample_sim_config(opt, sc, s);
  const LiftConfig<double> lift = sample_lift_config(opt, sc, s, id);
  const Validation v = lift.validate();
  if (!v.ok()) {
    char buf[2048];
    v.format(buf, sizeof buf);
    throw std::runtime_error(std::string("campaign: invalid controller configuration:\n") + buf);
  }
  CampaignRecord rec;
  rec.sample = s;
  CampaignOutcome& o = rec.outcome;
  o.law = static_cast<double>(opt.law);
  o.detector = static_cast<double>(opt.detector);
  o.physics_rate = opt.physics_rate;
  o.detect_latency = o.detect_speed = o.drop_detect = o.paper_decel = o.stop_time = kNaN;
  o.mean_decel = kNaN;
  o.plan_decel = kNaN;
  o.plan_status = -1;
  o.lost_detect = o.lost_estimate = o.plan_drop = kNaN;
  // One recorder row only: the campaign measures online (rows beyond it are dropped).
  auto run = std::make_unique<ScenarioRunner<double>>(sc, cfg, lift, 1);
  const bool falls = opt.set == CampaignSet::kFalls;
  const double dt = static_cast<double>(run->dt());
  const Tick offset = run->actuator().config().clock_offset;
  const Plant& plant = run->actuator().plant();
  std::array<double, 64> yd_hist{};
  const int lag = std::max(1, std::min(63, static_cast<int>(std::lround(0.02 / dt))));
  long k = 0;
  bool started = false, detected = false, recovery = false, planned = false;
  double onset_y = 0, onset_x0 = 0, low_y = 0, low_x0 = 0, t_low = 0, t_peak = 0;
  double det_time = 0, det_height = 0, low_enc = 0, t_recovery = 0;
  while (run->step()) {
    const double t = plant.time();
    const LiftStatus<double>& st = run->controller().status();
    const double y = plant.patient().y(), yd = plant.patient().yd(), x0 = plant.x0();
    if (st.mode == Mode::kFault && o.fault == 0) {
      const int cause = static_cast<int>(st.fault.cause);
      o.fault = cause > 0 ? cause : 99;
    }
    yd_hist[static_cast<std::size_t>(k % 64)] = yd;
    if (!started && t >= s.onset_time - 0.5 * dt) {
      started = true;
      o.assisted = st.mode == Mode::kAssistance ? 1 : 0;
      onset_y = low_y = y;
      onset_x0 = low_x0 = x0;
      t_low = t_peak = t;
    }
    if (started && !recovery) {
      if (y < low_y) {
        low_y = y;
        t_low = t;
      }
      low_x0 = std::min(low_x0, x0);
      if (-yd > o.peak_speed) {
        o.peak_speed = -yd;
        t_peak = t;
      }
      o.peak_force = std::max(o.peak_force, plant.strap_tension());
      if (y < s.contact_height) o.contact = 1;
      if (k >= lag) {
        const double ydl = yd_hist[static_cast<std::size_t>((k - lag) % 64)];
        o.peak_decel = std::max(o.peak_decel, (yd - ydl) / (lag * dt));
      }
    }
    if (!detected && st.detection.detected) {
      detected = true;
      o.detected = 1;
      det_time = to_seconds<double>(st.detection.time - offset);
      det_height = st.detection.height;
      low_enc = det_height;
      o.detect_speed = std::abs(st.detection.speed);
      o.detect_latency = det_time - s.onset_time;
      if (started) o.lost_detect = onset_y - y;
      o.lost_estimate = st.detection_height_lost;
      if (!falls) break;  // a false alarm: nothing more to measure
    }
    if (detected && !recovery) low_enc = std::min(low_enc, st.x0);
    if (detected && !planned && opt.law == CampaignLaw::kPlanner && st.mode == Mode::kFallArrest) {
      planned = true;  // the first plan, made at the detection
      o.plan_decel = st.arrest_a_d;
      o.plan_status = static_cast<double>(static_cast<int>(st.arrest_status));
      o.plan_drop = st.arrest_stop_distance;
    }
    if (!recovery && st.mode == Mode::kFallRecovery) {
      recovery = true;
      t_recovery = t;
    }
    ++k;
    if (falls && opt.early_stop && started) {
      // The arrest is over: recovery started (the lowest point is behind), or the body rests
      // (on the contact or in the strap) well after the lowest point.
      if (recovery && t > t_recovery + 0.1) break;
      if (t > t_low + 1.0 && std::abs(yd) < 0.02 && t > s.fall_time + 1.0) break;
      if (t > s.fall_time + 4.0) break;
    }
  }
  o.sim_time = plant.time();
  if (!falls) return rec;
  o.drop_onset = onset_y - low_y;
  o.drop_onset_x0 = onset_x0 - low_x0;
  if (t_low > t_peak && o.peak_speed > 0) o.mean_decel = o.peak_speed / (t_low - t_peak);
  if (detected) {
    o.drop_detect = det_height - low_enc;
    o.stop_time = t_low - det_time;
    if (o.drop_detect > 0) o.paper_decel = o.detect_speed * o.detect_speed / (2.0 * o.drop_detect);
  }
  o.kept = (o.drop_onset <= opt.budget && o.contact == 0) ? 1 : 0;
  return rec;
}

std::vector<CampaignRecord> run_campaign_range(const CampaignOptions& opt, std::uint64_t start,
                                               std::uint64_t count, const Identification& id,
                                               unsigned threads, std::uint64_t chunk,
                                               const std::function<void(std::uint64_t)>& progress,
                                               const std::atomic<bool>* cancel) {
  std::vector<CampaignSample> samples;
  samples.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) samples.push_back(make_campaign_sample(opt, start + i));
  std::vector<CampaignRecord> out(count);
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  if (chunk == 0) chunk = 1;
  std::atomic<std::uint64_t> next{0};
  std::atomic<std::uint64_t> done{0};
  std::mutex mu;
  std::string error;
  auto work = [&] {
    for (;;) {
      if (cancel != nullptr && cancel->load()) return;
      const std::uint64_t b = next.fetch_add(chunk);
      if (b >= count) return;
      const std::uint64_t e = std::min(count, b + chunk);
      for (std::uint64_t i = b; i < e; ++i) {
        try {
          out[i] = run_campaign_sample(opt, samples[i], id);
        } catch (const std::exception& ex) {
          std::lock_guard<std::mutex> lock(mu);
          if (error.empty()) error = ex.what();
          return;
        }
      }
      const std::uint64_t d = done.fetch_add(e - b) + (e - b);
      if (progress) {
        std::lock_guard<std::mutex> lock(mu);
        progress(d);
      }
    }
  };
  if (threads == 1 || count <= chunk) {
    work();
  } else {
    std::vector<std::thread> pool;
    const unsigned n =
        static_cast<unsigned>(std::min<std::uint64_t>(threads, (count + chunk - 1) / chunk));
    for (unsigned t = 0; t < n; ++t) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
  }
  if (!error.empty()) throw std::runtime_error(error);
  return out;
}

std::vector<CampaignRecord> run_campaign_samples(const CampaignOptions& opt,
                                                 const std::vector<CampaignSample>& samples,
                                                 const Identification& id, unsigned threads) {
  std::vector<CampaignRecord> out(samples.size());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::string error;
  auto work = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= samples.size()) return;
      try {
        out[i] = run_campaign_sample(opt, samples[i], id);
      } catch (const std::exception& ex) {
        std::lock_guard<std::mutex> lock(mu);
        if (error.empty()) error = ex.what();
        return;
      }
    }
  };
  if (threads == 1 || samples.size() < 2) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < std::min<std::size_t>(threads, samples.size()); ++t) {
      pool.emplace_back(work);
    }
    for (std::thread& t : pool) t.join();
  }
  if (!error.empty()) throw std::runtime_error(error);
  return out;
}

double campaign_boundary_mass(double servo_delay, double detection_speed, double height_lost,
                              double a_limit, double budget) {
  ArrestPlannerConfig<double> c;
  c.servo_delay = servo_delay;
  c.budget = budget;
  return max_arrestable_mass(c, detection_speed, height_lost, a_limit);
}

}  // namespace dualmotor::sim
