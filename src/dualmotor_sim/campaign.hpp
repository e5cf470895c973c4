// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The Monte-Carlo fall-safety campaign (issue #14): randomised patients, falls, normal
/// movements and hardware, each run closed-loop on the simulated prototype with the identified
/// lift controller, summarised per run in one flat record of doubles.
///
/// Reproducibility: every sample is a pure function of (seed, set, index) (a counter-based
/// hash, not a stream shared by a worker), so any split into chunks, threads or Dask tasks gives
/// the same records bit for bit. Every arm (arrest law x detector) runs the same samples.
///
/// Records are written as NumPy `.npy` files of a structured dtype (one `<f8` field per
/// column, in kCampaignColumns order), one file per chunk, plus a JSON manifest; the Python
/// driver (bindings/python/dualmotor/campaign.py) reads and writes the same layout.
/// Not real-time (allocates per run; host tool).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"

namespace dualmotor::sim {

/// Which movements a campaign samples.
enum class CampaignSet : int {
  kFalls = 0,   ///< falls during assisted walking/standing (stopping distance, deceleration)
  kNormal = 1,  ///< normal movements that must not trigger the arrest (false alarms)
};

/// Fall arrest law of an arm.
enum class CampaignLaw : int {
  kPaper = 0,    ///< the paper's brake law at a fixed a_d
  kPlanner = 1,  ///< the ArrestPlanner (lowest deceleration that keeps the budget)
};

/// Fall detector of an arm.
enum class CampaignDetector : int {
  kPaperSpeed = 0,  ///< downward speed beyond 0.90 m/s (debounced)
  kPredictive = 1,  ///< PredictiveFallDetector (speed, predicted speed, strap-force rules)
};

/// Fall types of the falls set (CampaignRecord::type).
enum class FallType : int {
  kLegsGiveWay = 0,  ///< the legs give way with a partial support fading out
  kFreeFall = 1,     ///< no support at all from the onset
  kStumble = 2,      ///< a stumble (fast dip) that does not recover: then the legs give way
};

/// Normal movement types of the normal set (CampaignRecord::type).
enum class NormalType : int {
  kSitDown = 0,          ///< fast sit-down, peak speed 0.5-0.8 m/s
  kStandUp = 1,          ///< stand-up with a lean dip before it
  kWalk = 2,             ///< walking, vertical oscillation <= 0.3 m/s
  kRecoveredStumble = 3  ///< a dip of <= 0.45 m/s at 2-4 m/s^2 that recovers
};

/// "falls" / "normal", "paper" / "planner", "paper_speed" / "predictive".
const char* to_string(CampaignSet s) noexcept;
const char* to_string(CampaignLaw l) noexcept;       ///< "paper" / "planner"
const char* to_string(CampaignDetector d) noexcept;  ///< "paper_speed" / "predictive"
bool parse_campaign_set(const std::string& s, CampaignSet& out) noexcept;  ///< false if unknown
bool parse_campaign_law(const std::string& s, CampaignLaw& out) noexcept;  ///< false if unknown
bool parse_campaign_detector(const std::string& s, CampaignDetector& out) noexcept;  ///< idem

/// True when this build's LiftController has the arrest law / detector selection (the
/// ArrestPlanner and PredictiveFallDetector wired in); otherwise only paper/paper_speed run.
bool campaign_arms_available() noexcept;

/// A closed interval of a sampled parameter.
struct Range {
  double lo = 0;  ///< lower end
  double hi = 0;  ///< upper end (== lo: the parameter is fixed)
};

/// Options of a campaign (everything that changes a record; not the thread/worker count).
struct CampaignOptions {
  std::uint64_t seed = 1;                                     ///< campaign seed
  CampaignSet set = CampaignSet::kFalls;                      ///< which movements
  CampaignLaw law = CampaignLaw::kPaper;                      ///< arrest law
  CampaignDetector detector = CampaignDetector::kPaperSpeed;  ///< fall detector
  double physics_rate = 2000.0;  ///< physics rate [Hz] (multiple of 250 and of the sensor rates)
  double control_rate = 250.0;   ///< controller rate [Hz]
  double a_d = 1.0;              ///< the paper law's deceleration [m/s^2]
  bool max_force = false;        ///< the paper law with the brake at its maximum instead of a_d
  double budget = 0.40;          ///< height budget from the onset [m] (reported in `kept`)
  double duration = 10.0;        ///< scenario length (falls: onset at 2-3.5 s) [s]
  bool early_stop = true;        ///< end a fall run once the arrest is over (see docs/campaign.md)
  bool informed_planner =
      true;                 ///< the controller's servo model knows the sampled rate (and delay)
  Range mass{40.0, 272.0};  ///< patient mass [kg]
  Range onset_height{0.85, 1.05};        ///< standing CoM height at the fall's onset [m]
  Range unloading{50.0, 250.0};          ///< unloading force (at most 0.4 m g) [N]
  Range brake_scale{0.7, 1.3};           ///< true brake capacity / nominal [-]
  Range servo_delay{0.02, 0.40};         ///< servo transport delay [s]
  Range servo_rate{5.0, 11.0};           ///< servo slew rate [rad/s] (nominal 8)
  Range detect_scale{0.9, 1.1};          ///< detector speed thresholds / nominal [-]
  Range debounce{0.004, 0.016};          ///< detector debounce time [s]
  Range load_cell_noise{0.5, 5.0};       ///< load-cell noise sd [N]
  Range mass_error{-0.045, 0.045};       ///< weighing error: mass entered / true mass - 1 [-]
                                         ///< (within the planner's declared 5 % margin)
  double load_cell_fast_fraction = 0.5;  ///< share of samples with an 80 Hz load cell (else 10)
  double encoder_fast_fraction = 0.5;    ///< share of samples with 1 kHz encoders (else 500 Hz)
  /// The nominal robot the hardware is sampled around (its sim section is the true plant, its
  /// lift section the controller's configuration); nullptr: the prototype. Not owned.
  const Robot* robot = nullptr;

  /// "" when valid, else one line per problem naming the option and its valid range.
  std::string validate() const;
  /// The field list (name, member, unit, doc), in declaration order: the options' JSON keys
  /// (manifest) and Python's option keys come from it; seed, set, law, detector and robot are
  /// parsed on their own (an integer, enumerations, a robot file); see core/fields.hpp.
  template <typename V>
  static void visit_fields(V&& v) {
    v("physics_rate", &CampaignOptions::physics_rate, "Hz",
      "physics rate (multiple of 250 and of the sensor rates)");
    v("control_rate", &CampaignOptions::control_rate, "Hz", "controller rate");
    v("a_d", &CampaignOptions::a_d, "m/s^2", "the paper law's deceleration");
    v("max_force", &CampaignOptions::max_force, "-",
      "the paper law with the brake at its maximum instead of a_d");
    v("budget", &CampaignOptions::budget, "m", "height budget from the onset (reported in `kept`)");
    v("duration", &CampaignOptions::duration, "s", "scenario length (falls: onset at 2-3.5 s)");
    v("early_stop", &CampaignOptions::early_stop, "-",
      "end a fall run once the arrest is over (see docs/campaign.md)");
    v("informed_planner", &CampaignOptions::informed_planner, "-",
      "the controller's servo model knows the sampled rate (and delay)");
    v("mass", &CampaignOptions::mass, "kg", "patient mass");
    v("onset_height", &CampaignOptions::onset_height, "m",
      "standing CoM height at the fall's onset");
    v("unloading", &CampaignOptions::unloading, "N", "unloading force (at most 0.4 m g)");
    v("brake_scale", &CampaignOptions::brake_scale, "-", "true brake capacity / nominal");
    v("servo_delay", &CampaignOptions::servo_delay, "s", "servo transport delay");
    v("servo_rate", &CampaignOptions::servo_rate, "rad/s", "servo slew rate (nominal 8)");
    v("detect_scale", &CampaignOptions::detect_scale, "-", "detector speed thresholds / nominal");
    v("debounce", &CampaignOptions::debounce, "s", "detector debounce time");
    v("load_cell_noise", &CampaignOptions::load_cell_noise, "N", "load-cell noise sd");
    v("mass_error", &CampaignOptions::mass_error, "-",
      "weighing error: mass entered / true mass - 1 (within the planner's declared 5 % margin)");
    v("load_cell_fast_fraction", &CampaignOptions::load_cell_fast_fraction, "-",
      "share of samples with an 80 Hz load cell (else 10)");
    v("encoder_fast_fraction", &CampaignOptions::encoder_fast_fraction, "-",
      "share of samples with 1 kHz encoders (else 500 Hz)");
  }
};

/// One sampled case (the inputs of a run). Every field is a double so that a record is a flat
/// array (the CSV/npy column order is kCampaignColumns).
struct CampaignSample {
  double index = 0;             ///< sample index within its set
  double set = 0;               ///< CampaignSet
  double type = 0;              ///< FallType or NormalType
  double mass = 0;              ///< [kg]
  double onset_height = 0;      ///< standing CoM height [m]
  double contact_height = 0;    ///< CoM height of knee/seat contact [m]
  double unloading = 0;         ///< unloading force [N]
  double residual_support = 0;  ///< falls: leg support at the onset / weight [-]
  double residual_tau = 0;      ///< falls: its time constant [s]
  double onset_time = 0;        ///< falls: when the downward motion starts [s]
  double fall_time = 0;         ///< falls: when the legs give way [s] (stumble: after the dip)
  double move_speed = 0;        ///< peak speed of the movement / dip / walk oscillation [m/s]
  double move_size = 0;         ///< its height change [m] (walk: amplitude)
  double move_accel = 0;        ///< peak acceleration of the movement / step frequency [Hz]
  double walk_speed = 0;        ///< gait speed before the fall / of the walk [m/s]
  double brake_scale = 0;       ///< true brake capacity / nominal [-]
  double servo_delay = 0;       ///< [s]
  double servo_rate = 0;        ///< [rad/s]
  double detect_scale = 0;      ///< detector speed thresholds / nominal [-]
  double debounce = 0;          ///< [s]
  double load_cell_rate = 0;    ///< [Hz]
  double load_cell_noise = 0;   ///< [N]
  double encoder_rate = 0;      ///< [Hz]
  double noise_seed = 0;        ///< sensor-noise seed (< 2^53)
  double mass_error = 0;        ///< weighing error: mass entered / true mass - 1 [-]
  /// The field list (name, member, unit, doc), in declaration order (core/fields.hpp): the
  /// record's column names (kCampaignColumns, the .npy dtype, Python) come from it.
  template <typename V>
  static void visit_fields(V&& v) {
    v("index", &CampaignSample::index, "-", "sample index within its set");
    v("set", &CampaignSample::set, "-", "CampaignSet");
    v("type", &CampaignSample::type, "-", "FallType or NormalType");
    v("mass", &CampaignSample::mass, "kg", "patient mass");
    v("onset_height", &CampaignSample::onset_height, "m", "standing CoM height");
    v("contact_height", &CampaignSample::contact_height, "m", "CoM height of knee/seat contact");
    v("unloading", &CampaignSample::unloading, "N", "unloading force");
    v("residual_support", &CampaignSample::residual_support, "-",
      "falls: leg support at the onset / weight");
    v("residual_tau", &CampaignSample::residual_tau, "s", "falls: its time constant");
    v("onset_time", &CampaignSample::onset_time, "s", "falls: when the downward motion starts");
    v("fall_time", &CampaignSample::fall_time, "s",
      "falls: when the legs give way (stumble: after the dip)");
    v("move_speed", &CampaignSample::move_speed, "m/s",
      "peak speed of the movement / dip / walk oscillation");
    v("move_size", &CampaignSample::move_size, "m", "its height change (walk: amplitude)");
    v("move_accel", &CampaignSample::move_accel, "m/s^2 (walk: Hz)",
      "peak acceleration of the movement (walk: step frequency)");
    v("walk_speed", &CampaignSample::walk_speed, "m/s", "gait speed before the fall / of the walk");
    v("brake_scale", &CampaignSample::brake_scale, "-", "true brake capacity / nominal");
    v("servo_delay", &CampaignSample::servo_delay, "s", "servo transport delay");
    v("servo_rate", &CampaignSample::servo_rate, "rad/s", "servo slew rate");
    v("detect_scale", &CampaignSample::detect_scale, "-", "detector speed thresholds / nominal");
    v("debounce", &CampaignSample::debounce, "s", "detector debounce time");
    v("load_cell_rate", &CampaignSample::load_cell_rate, "Hz", "load-cell sample rate");
    v("load_cell_noise", &CampaignSample::load_cell_noise, "N", "load-cell noise sd");
    v("encoder_rate", &CampaignSample::encoder_rate, "Hz", "encoder sample rate");
    v("noise_seed", &CampaignSample::noise_seed, "-", "sensor-noise seed (< 2^53)");
    v("mass_error", &CampaignSample::mass_error, "-",
      "weighing error: mass entered / true mass - 1");
  }
};

/// What a run measured. Distances are positive drops; NaN where not applicable.
struct CampaignOutcome {
  double law = 0;             ///< CampaignLaw of the arm
  double detector = 0;        ///< CampaignDetector of the arm
  double physics_rate = 0;    ///< [Hz]
  double assisted = 0;        ///< 1: the lift was in Assistance when the movement started
  double detected = 0;        ///< 1: a fall was detected (normal set: a false alarm)
  double detect_latency = 0;  ///< detection - onset [s]
  double detect_speed = 0;    ///< |v0| at detection (encoders) [m/s]
  double drop_onset = 0;      ///< patient CoM: onset height - lowest height [m]
  double drop_onset_x0 = 0;   ///< strap output (truth): height at onset - lowest [m]
  double drop_detect = 0;     ///< strap output (encoders): detection height - lowest [m]
  double peak_speed = 0;      ///< largest downward CoM speed [m/s]
  double peak_decel = 0;      ///< largest upward CoM acceleration (20 ms mean) [m/s^2]
  double mean_decel = 0;      ///< peak speed / (time of lowest point - time of peak speed)
  double paper_decel = 0;     ///< the paper's v_det^2 / (2 drop_detect) [m/s^2]
  double stop_time = 0;       ///< detection -> lowest point [s]
  double peak_force = 0;      ///< largest true strap tension after the onset [N]
  double contact = 0;         ///< 1: the CoM reached the contact height after the onset
  double kept = 0;            ///< 1: drop_onset <= budget and no contact (falls)
  double fault = 0;           ///< 1: the controller went to Fault
  double plan_decel = 0;      ///< planner: deceleration planned at detection (NaN: paper)
  double plan_status = 0;     ///< planner: status code at detection (-1: paper)
  double sim_time = 0;        ///< simulated time of the run [s]
  double lost_detect = 0;     ///< falls: patient CoM height lost from the onset to the detection
                              ///< (truth) [m]
  double lost_estimate = 0;   ///< falls: the controller's estimate of it (detection_height_lost)
  double plan_drop = 0;       ///< planner: its predicted drop from the onset at detection [m]
  /// The field list (name, member, unit, doc), in declaration order (core/fields.hpp): the
  /// record's column names (kCampaignColumns, the .npy dtype, Python) come from it.
  template <typename V>
  static void visit_fields(V&& v) {
    v("law", &CampaignOutcome::law, "-", "CampaignLaw of the arm");
    v("detector", &CampaignOutcome::detector, "-", "CampaignDetector of the arm");
    v("physics_rate", &CampaignOutcome::physics_rate, "Hz", "physics rate of the run");
    v("assisted", &CampaignOutcome::assisted, "-",
      "1: the lift was in Assistance when the movement started");
    v("detected", &CampaignOutcome::detected, "-",
      "1: a fall was detected (normal set: a false alarm)");
    v("detect_latency", &CampaignOutcome::detect_latency, "s", "detection - onset");
    v("detect_speed", &CampaignOutcome::detect_speed, "m/s", "|v0| at detection (encoders)");
    v("drop_onset", &CampaignOutcome::drop_onset, "m", "patient CoM: onset height - lowest height");
    v("drop_onset_x0", &CampaignOutcome::drop_onset_x0, "m",
      "strap output (truth): height at onset - lowest");
    v("drop_detect", &CampaignOutcome::drop_detect, "m",
      "strap output (encoders): detection height - lowest");
    v("peak_speed", &CampaignOutcome::peak_speed, "m/s", "largest downward CoM speed");
    v("peak_decel", &CampaignOutcome::peak_decel, "m/s^2",
      "largest upward CoM acceleration (20 ms mean)");
    v("mean_decel", &CampaignOutcome::mean_decel, "m/s^2",
      "peak speed / (time of lowest point - time of peak speed)");
    v("paper_decel", &CampaignOutcome::paper_decel, "m/s^2",
      "the paper's v_det^2 / (2 drop_detect)");
    v("stop_time", &CampaignOutcome::stop_time, "s", "detection -> lowest point");
    v("peak_force", &CampaignOutcome::peak_force, "N",
      "largest true strap tension after the onset");
    v("contact", &CampaignOutcome::contact, "-",
      "1: the CoM reached the contact height after the onset");
    v("kept", &CampaignOutcome::kept, "-", "1: drop_onset <= budget and no contact (falls)");
    v("fault", &CampaignOutcome::fault, "-", "1: the controller went to Fault");
    v("plan_decel", &CampaignOutcome::plan_decel, "m/s^2",
      "planner: deceleration planned at detection (NaN: paper)");
    v("plan_status", &CampaignOutcome::plan_status, "-",
      "planner: status code at detection (-1: paper)");
    v("sim_time", &CampaignOutcome::sim_time, "s", "simulated time of the run");
    v("lost_detect", &CampaignOutcome::lost_detect, "m",
      "falls: patient CoM height lost from the onset to the detection (truth)");
    v("lost_estimate", &CampaignOutcome::lost_estimate, "m",
      "falls: the controller's estimate of it (detection_height_lost)");
    v("plan_drop", &CampaignOutcome::plan_drop, "m",
      "planner: its predicted drop from the onset at detection");
  }
};

/// A campaign record: the sample and its outcome, flat.
struct CampaignRecord {
  CampaignSample sample;    ///< the inputs
  CampaignOutcome outcome;  ///< the outcome
};

/// Number of double columns of a record.
inline constexpr std::size_t kCampaignColumnCount =
    (sizeof(CampaignSample) + sizeof(CampaignOutcome)) / sizeof(double);
static_assert(sizeof(CampaignRecord) == kCampaignColumnCount * sizeof(double),
              "CampaignRecord must be a flat array of doubles");

/// Column names, in record order.
extern const std::array<const char*, kCampaignColumnCount> kCampaignColumns;

/// The sample `index` of the options' set (pure function of seed, set, index and the ranges).
CampaignSample make_campaign_sample(const CampaignOptions& opt, std::uint64_t index);

/// The scenario of a sample (phases, events, rates, seed) for the options' set.
Scenario campaign_scenario(const CampaignOptions& opt, const CampaignSample& s);

/// The controller configuration a sample runs with (the identified prototype, the arm's law and
/// detector, the sampled debounce and thresholds, the servo the robot is certified with).
LiftConfig<double> campaign_lift_config(const CampaignOptions& opt, const CampaignSample& s,
                                        const Identification& id);

/// Runs one sample closed-loop. `id` is the identification the controller uses (compute it
/// once, before starting threads: prototype_identification() is not thread-safe).
/// @throws std::runtime_error when the sample cannot be built (invalid configuration).
CampaignRecord run_campaign_sample(const CampaignOptions& opt, const CampaignSample& s,
                                   const Identification& id);

/// Runs samples [start, start + count) on `threads` threads (0: all cores), each thread taking
/// the next `chunk` samples from a shared counter; the records are in sample order whatever the
/// thread count. `progress(done)` is called (from worker threads, serialised) as runs finish;
/// `cancel` stops early when set (the unfinished records are left default).
std::vector<CampaignRecord> run_campaign_range(
    const CampaignOptions& opt, std::uint64_t start, std::uint64_t count, const Identification& id,
    unsigned threads = 1, std::uint64_t chunk = 16,
    const std::function<void(std::uint64_t)>& progress = {},
    const std::atomic<bool>* cancel = nullptr);

/// Runs explicit samples (e.g. from Python) on `threads` threads; records in input order.
std::vector<CampaignRecord> run_campaign_samples(const CampaignOptions& opt,
                                                 const std::vector<CampaignSample>& samples,
                                                 const Identification& id, unsigned threads = 1);

/// The `.npy` header (format 1.0) of `rows` records: a structured dtype of `<f8` fields.
std::string campaign_npy_header(std::size_t rows);

/// Writes records as `.npy` to `path` atomically (a temporary file renamed). @return false on
/// an I/O error.
bool write_campaign_npy(const std::string& path, const std::vector<CampaignRecord>& records);

/// Reads a `.npy` file written by write_campaign_npy() (or numpy with the same dtype).
/// @return false when the file is missing or has another layout.
bool read_campaign_npy(const std::string& path, std::vector<CampaignRecord>& out);

/// Theoretical failure boundary from the planner's closed-form model (arrest_planner.hpp):
/// the largest mass arrestable within `budget` at <= `a_limit` for a servo delay, detected at
/// `detection_speed` after `height_lost` [kg] (0 when none).
double campaign_boundary_mass(double servo_delay, double detection_speed, double height_lost,
                              double a_limit, double budget = 0.40);

}  // namespace dualmotor::sim

namespace dualmotor::sim {

/// The options that define a campaign's records, as canonical JSON text (sorted keys; the arm,
/// i.e. set/law/detector, is not included: a manifest lists its arms). Two campaigns with the
/// same text give the same records.
std::string campaign_options_json(const CampaignOptions& opt);

/// Name of chunk `k` of an arm: "falls-paper-paper_speed-00012" (the file adds ".npy").
std::string campaign_chunk_name(CampaignSet set, CampaignLaw law, CampaignDetector det,
                                std::uint64_t k);

}  // namespace dualmotor::sim
