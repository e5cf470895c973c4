// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Predictive fall detection (issue #14): the paper's speed threshold plus two earlier rules,
/// a lower speed threshold combined with the speed predicted one brake latency ahead, and the
/// strap-force signature of legs giving way; with hysteresis, debounce and an estimate of the
/// fall's onset for the height budget (ArrestPlanner). See docs/fall_arrest.md.
///
/// Conventions (SPEC §2): `x0` positive up, `v0 < 0` while falling, accelerations signed the
/// same way (`a < 0`: accelerating downward). Thresholds are magnitudes (> 0).

#include <cmath>
#include <cstdint>
#include <limits>

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// Which rule detected the fall.
enum class FallRule : std::uint8_t {
  kNone = 0,        ///< no detection
  kSpeed = 1,       ///< `v0 <= -v_detect` (the paper's rule, 0.90 m/s)
  kPredictive = 2,  ///< `v0 <= -v_low` and `v0 + a latency <= -v_predicted`
  kStrapForce = 3,  ///< strap force rising fast towards the weight while accelerating downward
};

/// Name of a FallRule ("Speed", ...).
inline const char* to_string(FallRule r) noexcept {
  switch (r) {
    case FallRule::kNone:
      return "None";
    case FallRule::kSpeed:
      return "Speed";
    case FallRule::kPredictive:
      return "Predictive";
    case FallRule::kStrapForce:
      return "StrapForce";
  }
  return "?";
}

/// Configuration of PredictiveFallDetector.
template <typename S = double>
struct PredictiveFallDetectorConfig {
  bool speed_rule = true;       ///< enable the paper's speed threshold
  S v_detect = S(0.90);         ///< speed rule threshold (magnitude) [m/s]
  bool predictive_rule = true;  ///< enable the predictive rule
  S v_low = S(0.45);            ///< predictive rule: speed at least this (magnitude) [m/s]
  S latency = S(0.10);          ///< brake latency the prediction looks ahead [s]
  S v_predicted = S(0.90);      ///< predictive rule: `|v0 + a latency|` at least this [m/s]
  bool force_rule = true;       ///< enable the strap-force rule
  S force_fraction = S(0.5);    ///< strap force at least this fraction of the weight [-]
  S force_rate = S(1.0);        ///< strap force rising at least this many weights per second
                                ///< between two load-cell samples [1/s]
  S force_accel = S(1.0);       ///< and accelerating downward at least this [m/s^2]
  S force_speed = S(0.15);      ///< and moving down at least this fast [m/s]
  S force_max_age = S(0.15);    ///< a load-cell sample older than this is ignored [s]
  S force_window = S(0.5);      ///< the signature lasts this long after the last fast-rising
                                ///< sample while the force stays above force_fraction [s]
  S hysteresis = S(0.05);       ///< hold band on the speed thresholds: samples within it hold
                                ///< the debounce count [m/s]
  int min_periods = 2;          ///< consecutive counting periods needed [-]
  S debounce_time = S(0.008);   ///< and at least this much counted time [s]
  S accel_cutoff = S(10);       ///< cutoff of the acceleration's low-pass [Hz]
  S onset_accel = S(0.5);       ///< downward acceleration that marks the onset [m/s^2]
  S onset_decay = S(0.01);      ///< the highest recent height (peak hold) sinks at this speed:
                                ///< height lost is counted from it too, so a dip before the
                                ///< fall (a stumble) counts [m/s]
  S g = kGravity<S>;            ///< gravity [m/s^2]

  /// The paper's detector: the speed rule alone at 0.90 m/s.
  static PredictiveFallDetectorConfig paper() noexcept {
    PredictiveFallDetectorConfig c;
    c.predictive_rule = false;
    c.force_rule = false;
    return c;
  }

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "v_detect", v_detect, 0.0, 10.0, true, false);
    v.range(section, "v_low", v_low, 0.0, 10.0, true, false);
    v.range(section, "latency", latency, 0.0, 2.0);
    v.range(section, "v_predicted", v_predicted, v_low, 10.0, false, false,
            "must be at least v_low");
    v.range(section, "force_fraction", force_fraction, 0.0, 2.0, true, false);
    v.non_negative(section, "force_rate", force_rate);
    v.non_negative(section, "force_accel", force_accel);
    v.non_negative(section, "force_speed", force_speed);
    v.range(section, "force_max_age", force_max_age, 0.0, 10.0, true, false);
    v.range(section, "force_window", force_window, 0.0, 10.0);
    const double vmin = static_cast<double>(v_low < force_speed ? v_low : force_speed);
    v.range(section, "hysteresis", hysteresis, 0.0, vmin, false, true,
            "must be below v_low and force_speed");
    v.range(section, "min_periods", min_periods, 1.0, 1000.0);
    v.range(section, "debounce_time", debounce_time, 0.0, 1.0);
    v.range(section, "accel_cutoff", accel_cutoff, 0.0, 1e4, true, false);
    v.range(section, "onset_accel", onset_accel, 0.0, 100.0, true, false);
    v.range(section, "onset_decay", onset_decay, 0.0, 10.0);
    v.range(section, "g", g, 0.0, 100.0, true, false);
  }
  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "fall_detection");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("speed_rule", &PredictiveFallDetectorConfig::speed_rule, "-",
      "enable the paper's speed threshold");
    v("v_detect", &PredictiveFallDetectorConfig::v_detect, "m/s",
      "speed rule threshold (magnitude)");
    v("predictive_rule", &PredictiveFallDetectorConfig::predictive_rule, "-",
      "enable the predictive rule");
    v("v_low", &PredictiveFallDetectorConfig::v_low, "m/s",
      "predictive rule: speed at least this (magnitude)");
    v("latency", &PredictiveFallDetectorConfig::latency, "s",
      "brake latency the prediction looks ahead");
    v("v_predicted", &PredictiveFallDetectorConfig::v_predicted, "m/s",
      "predictive rule: `|v0 + a latency|` at least this");
    v("force_rule", &PredictiveFallDetectorConfig::force_rule, "-", "enable the strap-force rule");
    v("force_fraction", &PredictiveFallDetectorConfig::force_fraction, "-",
      "strap force at least this fraction of the weight");
    v("force_rate", &PredictiveFallDetectorConfig::force_rate, "1/s",
      "strap force rising at least this many weights per second between two load-cell samples");
    v("force_accel", &PredictiveFallDetectorConfig::force_accel, "m/s^2",
      "and accelerating downward at least this");
    v("force_speed", &PredictiveFallDetectorConfig::force_speed, "m/s",
      "and moving down at least this fast");
    v("force_max_age", &PredictiveFallDetectorConfig::force_max_age, "s",
      "a load-cell sample older than this is ignored");
    v("force_window", &PredictiveFallDetectorConfig::force_window, "s",
      "the signature lasts this long after the last fast-rising sample while the force stays above "
      "force_fraction");
    v("hysteresis", &PredictiveFallDetectorConfig::hysteresis, "m/s",
      "hold band on the speed thresholds: samples within it hold the debounce count");
    v("min_periods", &PredictiveFallDetectorConfig::min_periods, "-",
      "consecutive counting periods needed");
    v("debounce_time", &PredictiveFallDetectorConfig::debounce_time, "s",
      "and at least this much counted time");
    v("accel_cutoff", &PredictiveFallDetectorConfig::accel_cutoff, "Hz",
      "cutoff of the acceleration's low-pass");
    v("onset_accel", &PredictiveFallDetectorConfig::onset_accel, "m/s^2",
      "downward acceleration that marks the onset");
    v("onset_decay", &PredictiveFallDetectorConfig::onset_decay, "m/s",
      "the highest recent height (peak hold) sinks at this speed: height lost is counted from it "
      "too, so a dip before the fall (a stumble) counts");
    v("g", &PredictiveFallDetectorConfig::g, "m/s^2", "gravity");
  }
};

/// Measurements for one period.
template <typename S = double>
struct FallDetectionInput {
  S v0 = S(0);                   ///< output speed from the encoders [m/s]
  S x0 = S(0);                   ///< output position [m]
  S mass = S(0);                 ///< patient mass [kg] (needed by the strap-force rule)
  S strap_force = S(0);          ///< latest load-cell sample [N]
  bool strap_force_new = false;  ///< true in the period a new sample arrived
  S strap_force_age = S(0);      ///< age of that sample now (conversion + transfer delay) [s]
};

/// What PredictiveFallDetector reports.
template <typename S = double>
struct FallDetectionResult {
  bool detected = false;            ///< latched until reset()
  FallRule rule = FallRule::kNone;  ///< rule that fired first
  S speed = S(0);                   ///< v0 at detection, < 0 [m/s]
  S height = S(0);                  ///< x0 at detection [m]
  S acceleration = S(0);            ///< filtered acceleration at detection [m/s^2]
  S predicted_speed = S(0);         ///< `v0 + a latency` at detection [m/s]
  S onset_height = S(0);            ///< estimated x0 where the downward acceleration began [m]
  S onset_age = S(0);               ///< time from that onset to the detection [s]
  S height_lost = S(0);             ///< onset_height - height, >= 0 [m]
  S since_detection = S(0);         ///< time since the detection [s]
};

/// Detects a fall from the encoder speed, its filtered acceleration and the load cell.
///
/// Per period: `a_raw = (v0 - v0_prev)/dt`, low-passed with the exact discretisation
/// `a += (1 - exp(-2 pi f_c dt)) (a_raw - a)` (stable and equally tuned at any dt); predicted
/// speed `vp = v0 + a latency`. Rules, each with its own debounce count (a period counts when
/// the rule's condition holds, holds the count inside the hysteresis band, resets otherwise;
/// the rule fires at min_periods periods and debounce_time counted):
/// - Speed: `v0 <= -v_detect` (paper §V.B).
/// - Predictive: `v0 <= -v_low` and `vp <= -v_predicted`.
/// - StrapForce: a new, fresh (age <= force_max_age) load-cell sample with
///   `F >= force_fraction m g` and `dF/dt >= force_rate m g` (rate between the two latest
///   samples, from their stamps) sets the signature; it lasts while the following samples stay
///   at or above `force_fraction m g`, for at most force_window after the last fast-rising
///   sample, and ends when the sample gets older than force_max_age. The rule counts periods
///   with the signature set, `a <= -force_accel` and `v0 <= -force_speed`.
/// Onset: while `a > -onset_accel` the onset candidate follows (x0, age 0); once the downward
/// acceleration exceeds it, the candidate freezes and ages. At detection the onset is the
/// candidate moved back by the filter's time constant, or the peak hold of x0 (the highest
/// recent height, sinking at onset_decay) when that is higher: a stumble's dip that slows down
/// before the legs give way still counts (conservative for the budget).
/// A non-finite speed resets every count and leaves the filter unchanged.
template <typename S = double>
class PredictiveFallDetector {
 public:
  /// Uses the default configuration.
  PredictiveFallDetector() noexcept = default;
  /// Uses `cfg` (should validate).
  explicit PredictiveFallDetector(const PredictiveFallDetectorConfig<S>& cfg) noexcept
      : cfg_(cfg) {}

  /// Forgets everything (filter, counts, detection).
  void reset() noexcept {
    res_ = FallDetectionResult<S>{};
    have_prev_ = false;
    v_prev_ = S(0);
    accel_ = S(0);
    pred_speed_ = S(0);
    speed_ = Count{};
    pred_ = Count{};
    force_ = Count{};
    have_sample_ = false;
    sample_force_ = S(0);
    sample_age_ = S(0);
    signature_ = false;
    rose_ = false;
    since_rise_ = S(0);
    cand_x_ = S(0);
    cand_v_ = S(0);
    cand_age_ = S(0);
    have_cand_ = false;
    peak_x_ = S(0);
  }

  /// Processes one period of length `dt` [s]. @return the detection record. @rt_safe
  const FallDetectionResult<S>& step(const FallDetectionInput<S>& in, S dt) noexcept {
    const S h = (is_finite(dt) && dt > S(0)) ? dt : S(0);
    if (res_.detected) {
      res_.since_detection += h;
      return res_;
    }
    update_force(in, h);
    if (!is_finite(in.v0) || !is_finite(in.x0)) {
      speed_ = Count{};
      pred_ = Count{};
      force_ = Count{};
      return res_;
    }
    if (have_prev_ && h > S(0)) {
      const S raw = (in.v0 - v_prev_) / h;
      const S alpha = S(1) - std::exp(-S(2) * kPi * cfg_.accel_cutoff * h);
      accel_ += alpha * (raw - accel_);
    }
    have_prev_ = true;
    v_prev_ = in.v0;
    pred_speed_ = in.v0 + accel_ * cfg_.latency;
    const S sunk = peak_x_ - cfg_.onset_decay * h;
    peak_x_ = (!have_cand_ || in.x0 > sunk) ? in.x0 : sunk;
    // Onset candidate.
    if (!have_cand_ || accel_ > -cfg_.onset_accel) {
      cand_x_ = in.x0;
      cand_v_ = in.v0;
      cand_age_ = S(0);
      have_cand_ = true;
    } else {
      cand_age_ += h;
    }
    const S hy = cfg_.hysteresis;
    const S v = in.v0;
    FallRule fired = FallRule::kNone;
    if (cfg_.speed_rule) {
      if (count(speed_, v <= -cfg_.v_detect, v <= -(cfg_.v_detect - hy), h)) {
        fired = FallRule::kSpeed;
      }
    }
    if (cfg_.predictive_rule) {
      const S vp = pred_speed_;
      const bool strict = v <= -cfg_.v_low && vp <= -cfg_.v_predicted;
      const bool hold = v <= -(cfg_.v_low - hy) && vp <= -(cfg_.v_predicted - hy);
      if (count(pred_, strict, hold, h) && fired == FallRule::kNone) fired = FallRule::kPredictive;
    }
    if (cfg_.force_rule) {
      const bool strict = signature_ && accel_ <= -cfg_.force_accel && v <= -cfg_.force_speed;
      const bool hold = signature_ && v <= -(cfg_.force_speed - hy);
      if (count(force_, strict, hold, h) && fired == FallRule::kNone) fired = FallRule::kStrapForce;
    }
    if (fired != FallRule::kNone) {
      res_.detected = true;
      res_.rule = fired;
      res_.speed = v;
      res_.height = in.x0;
      res_.acceleration = accel_;
      res_.predicted_speed = pred_speed_;
      const S tau = S(1) / (S(2) * kPi * cfg_.accel_cutoff);
      const S back = cand_v_ < S(0) ? -cand_v_ * tau : S(0);
      res_.onset_height = cand_x_ + back > peak_x_ ? cand_x_ + back : peak_x_;
      res_.onset_age = cand_age_ + tau;
      const S lost = res_.onset_height - in.x0;
      res_.height_lost = lost > S(0) ? lost : S(0);
      res_.since_detection = S(0);
    }
    return res_;
  }

  /// True once a fall was detected.
  bool detected() const noexcept { return res_.detected; }
  /// The detection record.
  const FallDetectionResult<S>& result() const noexcept { return res_; }
  /// Filtered acceleration [m/s^2]. @rt_safe
  S acceleration() const noexcept { return accel_; }
  /// Predicted speed `v0 + a latency` [m/s]. @rt_safe
  S predicted_speed() const noexcept { return pred_speed_; }
  /// True while the strap-force signature is set. @rt_safe
  bool force_signature() const noexcept { return signature_; }
  /// The configuration.
  const PredictiveFallDetectorConfig<S>& config() const noexcept { return cfg_; }

 private:
  static constexpr S kPi = S(3.14159265358979);
  struct Count {
    int n = 0;
    S time = S(0);
  };
  bool count(Count& c, bool strict, bool hold, S h) const noexcept {
    if (strict) {
      ++c.n;
      c.time += h;
    } else if (!hold) {
      c = Count{};
    }
    return c.n >= cfg_.min_periods && c.time >= cfg_.debounce_time;
  }
  void update_force(const FallDetectionInput<S>& in, S h) noexcept {
    if (have_sample_) sample_age_ += h;
    if (rose_) since_rise_ += h;
    const S weight = in.mass * cfg_.g;
    if (in.strap_force_new && is_finite(in.strap_force) && is_finite(in.strap_force_age) &&
        in.strap_force_age >= S(0)) {
      bool rising = false;
      bool high = false;
      if (have_sample_ && is_finite(weight) && weight > S(0) &&
          in.strap_force_age <= cfg_.force_max_age) {
        high = in.strap_force >= cfg_.force_fraction * weight;
        const S span = sample_age_ - in.strap_force_age;
        if (span > S(0)) {
          const S rate = (in.strap_force - sample_force_) / span;
          rising = high && rate >= cfg_.force_rate * weight;
        }
      }
      if (rising) {
        since_rise_ = in.strap_force_age;
        rose_ = true;
      }
      signature_ = high && rose_ && since_rise_ <= cfg_.force_window;
      have_sample_ = true;
      sample_force_ = in.strap_force;
      sample_age_ = in.strap_force_age;
    } else if ((have_sample_ && sample_age_ > cfg_.force_max_age) ||
               (rose_ && since_rise_ > cfg_.force_window)) {
      signature_ = false;
    }
  }

  PredictiveFallDetectorConfig<S> cfg_{};
  FallDetectionResult<S> res_{};
  bool have_prev_ = false;
  S v_prev_ = S(0);
  S accel_ = S(0);
  S pred_speed_ = S(0);
  Count speed_{};
  Count pred_{};
  Count force_{};
  bool have_sample_ = false;
  S sample_force_ = S(0);
  S sample_age_ = S(0);
  bool signature_ = false;
  bool rose_ = false;
  S since_rise_ = S(0);
  S cand_x_ = S(0);
  S cand_v_ = S(0);
  S cand_age_ = S(0);
  bool have_cand_ = false;
  S peak_x_ = S(0);  // peak hold of x0 [m]
};

/// When a detector fires on a model fall: constant downward acceleration `accel` [m/s^2] from
/// rest at the onset. What the interlock needs (arrest_feasibility at the detection).
template <typename S = double>
struct DetectionModel {
  S time = S(0);         ///< onset -> first arrest command [s]
  S speed = S(0);        ///< downward speed then, >= 0 [m/s]
  S height_lost = S(0);  ///< height lost by then [m]
};

/// The detection of a constant-acceleration fall (`accel` > 0, downward) by the rules of `c`
/// (the speed rule at `c.v_detect`, the predictive rule with the acceleration filter's lag
/// `a (1 - exp(-t/tau))`; the strap-force rule is not counted: it can only fire earlier), then
/// `debounce` [s] of counting and `delay` [s] more (control period, encoder sampling) before
/// the first arrest command. @rt_safe
template <typename S>
DetectionModel<S> model_detection(const PredictiveFallDetectorConfig<S>& c, S accel, S debounce,
                                  S delay) noexcept {
  DetectionModel<S> d;
  if (!(is_finite(accel) && accel > S(0))) {
    d.time = d.speed = d.height_lost = std::numeric_limits<S>::infinity();
    return d;
  }
  const S inf = std::numeric_limits<S>::infinity();
  S t = c.speed_rule ? c.v_detect / accel : inf;
  if (c.predictive_rule) {
    const S tau = S(1) / (S(2) * S(3.14159265358979) * c.accel_cutoff);
    auto pred = [&](S tt) { return accel * tt + accel * (S(1) - std::exp(-tt / tau)) * c.latency; };
    // pred() is increasing: bisection for pred = v_predicted on [0, hi].
    S lo = S(0), hi = c.v_predicted / accel;
    for (int i = 0; i < 60; ++i) {
      const S mid = S(0.5) * (lo + hi);
      if (pred(mid) >= c.v_predicted) {
        hi = mid;
      } else {
        lo = mid;
      }
    }
    const S tl = c.v_low / accel;
    const S tp = hi > tl ? hi : tl;
    if (tp < t) t = tp;
  }
  const S extra = (is_finite(debounce) && debounce > S(0) ? debounce : S(0)) +
                  (is_finite(delay) && delay > S(0) ? delay : S(0));
  d.time = t + extra;
  d.speed = accel * d.time;
  d.height_lost = S(0.5) * accel * d.time * d.time;
  return d;
}

}  // namespace dualmotor
