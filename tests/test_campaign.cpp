// SPDX-License-Identifier: MIT
// The Monte-Carlo campaign: reproducibility (threads, chunks), sampling ranges, the .npy
// layout, known physics of the measured arrest, and the cheap physics rate's tolerance.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "dualmotor_sim/campaign.hpp"
#include "dualmotor_sim/identification.hpp"

namespace dsim = dualmotor::sim;

namespace {

const dsim::Identification& ident() { return dsim::prototype_identification(); }

bool same_bits(const std::vector<dsim::CampaignRecord>& a,
               const std::vector<dsim::CampaignRecord>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(dsim::CampaignRecord)) == 0;
}

// A free fall (no leg support) of `mass` with a fast, undelayed servo.
dsim::CampaignSample free_fall(const dsim::CampaignOptions& opt, double mass) {
  dsim::CampaignSample s = dsim::make_campaign_sample(opt, 3);
  s.type = static_cast<double>(dsim::FallType::kFreeFall);
  s.mass = mass;
  s.residual_support = 0.0;
  s.fall_time = s.onset_time;
  s.servo_delay = 0.0;
  s.servo_rate = 200.0;
  s.brake_scale = 1.0;
  s.detect_scale = 1.0;
  s.unloading = 100.0;
  s.debounce = 0.008;
  s.encoder_rate = 1000.0;
  return s;
}

}  // namespace

TEST_CASE("campaign records do not depend on the thread count or the chunking", "[campaign]") {
  dsim::CampaignOptions opt;
  opt.seed = 7;
  const auto one = dsim::run_campaign_range(opt, 0, 10, ident(), 1, 3);
  const auto two = dsim::run_campaign_range(opt, 0, 10, ident(), 2, 4);
  CHECK(same_bits(one, two));
  auto a = dsim::run_campaign_range(opt, 0, 4, ident(), 1, 4);
  const auto b = dsim::run_campaign_range(opt, 4, 6, ident(), 2, 1);
  a.insert(a.end(), b.begin(), b.end());
  CHECK(same_bits(one, a));
  for (std::size_t i = 0; i < one.size(); ++i) {
    CHECK(one[i].sample.index == static_cast<double>(i));
  }
  dsim::CampaignOptions other = opt;
  other.seed = 8;
  CHECK(dsim::make_campaign_sample(other, 2).mass != dsim::make_campaign_sample(opt, 2).mass);
}

TEST_CASE("campaign samples stay in their ranges and cover every type", "[campaign]") {
  for (dsim::CampaignSet set : {dsim::CampaignSet::kFalls, dsim::CampaignSet::kNormal}) {
    dsim::CampaignOptions opt;
    opt.set = set;
    int types[4] = {0, 0, 0, 0};
    for (std::uint64_t i = 0; i < 400; ++i) {
      const dsim::CampaignSample s = dsim::make_campaign_sample(opt, i);
      REQUIRE(s.mass >= opt.mass.lo);
      REQUIRE(s.mass <= opt.mass.hi);
      REQUIRE(s.servo_delay >= opt.servo_delay.lo);
      REQUIRE(s.servo_delay <= opt.servo_delay.hi);
      REQUIRE(s.brake_scale >= opt.brake_scale.lo);
      REQUIRE(s.brake_scale <= opt.brake_scale.hi);
      REQUIRE(s.unloading <= 0.4 * s.mass * 9.81 + 1e-9);
      REQUIRE((s.load_cell_rate == 10.0 || s.load_cell_rate == 80.0));
      ++types[static_cast<int>(s.type)];
      if (set == dsim::CampaignSet::kNormal &&
          static_cast<dsim::NormalType>(s.type) == dsim::NormalType::kSitDown) {
        REQUIRE(s.move_speed >= 0.5);  // the fast sit-downs of the issue
      }
      const dsim::Scenario sc = dsim::campaign_scenario(opt, s);
      char buf[1024];
      const dualmotor::Validation v = sc.validate();
      v.format(buf, sizeof buf);
      INFO(buf);
      REQUIRE(v.ok());
    }
    const int n_types = set == dsim::CampaignSet::kFalls ? 3 : 4;
    for (int t = 0; t < n_types; ++t) CHECK(types[t] > 400 / n_types / 2);
  }
}

TEST_CASE("campaign options are validated with the option's name and range", "[campaign]") {
  dsim::CampaignOptions opt;
  CHECK(opt.validate().empty());
  opt.physics_rate = 2500.0;  // not a multiple of the 80 Hz load cell
  CHECK(opt.validate().find("physics_rate = 2500") != std::string::npos);
  opt = dsim::CampaignOptions{};
  opt.servo_delay = {0.02, 1.5};
  CHECK(opt.validate().find("servo_delay") != std::string::npos);
  opt = dsim::CampaignOptions{};
  opt.mass = {100.0, 50.0};
  CHECK(opt.validate().find("mass") != std::string::npos);
}

TEST_CASE("campaign records round-trip through .npy", "[campaign]") {
  dsim::CampaignOptions opt;
  std::vector<dsim::CampaignRecord> recs(5);
  for (std::size_t i = 0; i < recs.size(); ++i) {
    recs[i].sample = dsim::make_campaign_sample(opt, i);
    recs[i].outcome.drop_onset = 0.1 * static_cast<double>(i);
    recs[i].outcome.mean_decel = std::nan("");
  }
  const std::string h = dsim::campaign_npy_header(recs.size());
  CHECK(h.size() % 64 == 0);
  CHECK(h.back() == '\n');
  const std::string path = "test_campaign_roundtrip.npy";
  REQUIRE(dsim::write_campaign_npy(path, recs));
  std::vector<dsim::CampaignRecord> back;
  REQUIRE(dsim::read_campaign_npy(path, back));
  CHECK(same_bits(recs, back));
  std::remove(path.c_str());
  CHECK_FALSE(dsim::read_campaign_npy("does_not_exist.npy", back));
}

TEST_CASE(
    "a free fall is detected when v0 reaches the threshold and the max-force arrest "
    "stops within the brake's v^2/(2a) bracket",
    "[campaign]") {
  dsim::CampaignOptions opt;
  opt.max_force = true;
  for (double mass : {150.0, 220.0}) {
    const dsim::CampaignSample s = free_fall(opt, mass);
    const dsim::CampaignRecord r = dsim::run_campaign_sample(opt, s, ident());
    const dsim::CampaignOutcome& o = r.outcome;
    INFO("mass " << mass << " kg: detected " << o.detected << " after " << o.detect_latency
                 << " s at " << o.detect_speed << " m/s, drop from detection " << o.drop_detect
                 << " m");
    REQUIRE(o.assisted == 1);
    REQUIRE(o.detected == 1);
    // Free fall under the unloading force: a = g - U/m, v = 0.9 m/s after 0.9 / a, plus the
    // 8 ms debounce, up to two 4 ms periods, the encoder's 1 ms differencing and the strap and
    // drum following the body (measured: 22-26 ms in all).
    const double a_fall = 9.81 - s.unloading / mass;
    CHECK(o.detect_latency >= 0.9 / a_fall - 0.004);
    CHECK(o.detect_latency <= 0.9 / a_fall + 0.035);
    // Deceleration from detection: between the brake alone (identified full angle, true map)
    // and the brake plus EM2's peak force, M = m + 5.6 kg.
    const double f_brake = 18.0 * 5.6 / 0.04, f_em2 = 18.0 * 2.18 / 0.04;
    const double a_lo = (f_brake - mass * 9.81) / (mass + 5.6);
    const double a_hi = (f_brake + f_em2 - mass * 9.81) / (mass + 5.6);
    const double v = o.detect_speed;
    CHECK(o.drop_detect >= 0.8 * v * v / (2.0 * a_hi));
    // The brake closes in one control period plus the clearance: allow 30 % over the bracket.
    CHECK(o.drop_detect <= 1.3 * v * v / (2.0 * a_lo));
    CHECK(o.contact == 0);
    CHECK(o.kept == 1);
  }
}

TEST_CASE("the paper law's measured deceleration follows a_d from the detection", "[campaign]") {
  dsim::CampaignOptions opt;
  opt.a_d = 2.0;
  const dsim::CampaignSample s = free_fall(opt, 90.0);
  const dsim::CampaignOutcome o = dsim::run_campaign_sample(opt, s, ident()).outcome;
  INFO("paper decel " << o.paper_decel << " m/s^2, drop " << o.drop_detect << " m");
  REQUIRE(o.detected == 1);
  CHECK(o.paper_decel == Approx(2.0).epsilon(0.2));
  CHECK(o.drop_onset > o.drop_detect);  // the onset is above the detection height
}

TEST_CASE("the 2 kHz physics keeps stopping distances within 5 mm of the 10 kHz reference",
          "[campaign]") {
  dsim::CampaignOptions cheap, ref;
  cheap.seed = ref.seed = 11;
  cheap.physics_rate = 2000.0;
  ref.physics_rate = 10000.0;
  const auto a = dsim::run_campaign_range(cheap, 0, 12, ident(), 2, 3);
  const auto b = dsim::run_campaign_range(ref, 0, 12, ident(), 2, 3);
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const dsim::CampaignOutcome &p = a[i].outcome, &q = b[i].outcome;
    INFO("sample " << i << ": drop " << p.drop_onset << " m at 2 kHz vs " << q.drop_onset
                   << " m at 10 kHz; from detection " << p.drop_detect << " vs " << q.drop_detect);
    CHECK(p.detected == q.detected);
    CHECK(p.contact == q.contact);
    CHECK(std::abs(p.drop_onset - q.drop_onset) <= 0.005);
    if (q.detected == 1) {
      CHECK(std::abs(p.drop_detect - q.drop_detect) <= 0.005);
      CHECK(std::abs(p.detect_latency - q.detect_latency) <= 0.0081);
    }
    worst = std::max(worst, std::abs(p.drop_onset - q.drop_onset));
  }
  CHECK(worst > 0.0);  // the two rates really ran different physics
}

TEST_CASE(
    "the interlock accepts just below its largest mass and that worst-case fall is kept; just "
    "above it Assistance is refused",
    "[campaign][interlock]") {
  dsim::CampaignOptions opt;
  opt.law = dsim::CampaignLaw::kPlanner;
  opt.detector = dsim::CampaignDetector::kPredictive;
  for (double delay : {0.05, 0.25}) {
    // The declared worst case of the hardware: the brake 30 % weak, the weighing 4.5 % low.
    dsim::CampaignSample s = free_fall(opt, 80.0);
    s.servo_delay = delay;
    s.servo_rate = 6.0;
    s.brake_scale = 0.7;
    s.mass_error = -0.045;
    s.debounce = 0.016;
    s.detect_scale = 1.1;
    s.encoder_rate = 500.0;
    const dualmotor::LiftController<double> ctl(dsim::campaign_lift_config(opt, s, ident()));
    const double m_max = ctl.arrest_feasibility_for(200.0).max_mass;
    INFO("servo delay " << delay << " s: largest arrestable (entered) mass " << m_max << " kg");
    REQUIRE(m_max > 40.0);
    for (double k : {0.97, 1.04}) {
      s.mass = k * m_max / (1.0 + s.mass_error);  // the entered mass is k * m_max
      const double entered = s.mass * (1.0 + s.mass_error);
      const bool accepted = ctl.arrest_feasibility_for(entered).feasible;
      const dsim::CampaignOutcome o = dsim::run_campaign_sample(opt, s, ident()).outcome;
      INFO("mass " << s.mass << " kg (entered " << entered << "): accepted " << accepted
                   << ", assisted " << o.assisted << ", drop " << o.drop_onset << " m, peak decel "
                   << o.peak_decel << ", fault " << o.fault);
      CHECK(accepted == (k < 1.0));
      CHECK(o.assisted == (accepted ? 1 : 0));
      if (accepted) {
        CHECK(o.detected == 1);
        CHECK(o.fault == 0);
        CHECK(o.kept == 1);
      }
    }
  }
}

TEST_CASE(
    "a fast fall drives EM2 beyond its overspeed limit: the controller's fall allowance keeps the "
    "arrest going (docs/fall_arrest.md section 9)",
    "[campaign][overspeed]") {
  // The paper law and detector, a late detection and a slow, delayed servo: the output passes
  // the speed at which EM2 reaches 1.5 x its no-load speed with EM1 still (1.28 m/s) before the
  // brake holds (the patient's peak speed: 1.44 and 1.69 m/s). Without the allowance (the
  // controller computes it only while EM2 turns downward beyond that limit) these falls end in
  // kEm2Overspeed, the safe state: checked by disabling it.
  dsim::CampaignOptions opt;
  opt.law = dsim::CampaignLaw::kPaper;
  opt.detector = dsim::CampaignDetector::kPaperSpeed;
  const dualmotor::ActuatorParams<double> p = dualmotor::prototype_params<double>();
  const double limit_speed = 1.5 * p.em2.no_load_speed() * p.r / p.R2;  // output [m/s]
  REQUIRE(limit_speed == Approx(1.28).margin(0.01));
  for (double mass : {120.0, 160.0}) {
    dsim::CampaignSample s = free_fall(opt, mass);
    s.servo_delay = 0.3;
    s.servo_rate = 4.0;
    s.debounce = 0.02;
    s.detect_scale = 1.3;
    const dsim::CampaignOutcome o = dsim::run_campaign_sample(opt, s, ident()).outcome;
    INFO("mass " << mass << " kg: peak speed " << o.peak_speed << " m/s, fault " << o.fault);
    CHECK(o.detected == 1);
    CHECK(o.peak_speed > limit_speed + 0.1);  // the patient (on a taut strap) beyond EM2's limit
    CHECK(o.fault == 0);
  }
}

TEST_CASE("the record's field lists name every column at its own offset", "[campaign]") {
  // The .npy file is the record's memory: each listed member must sit at the offset of the
  // column that carries its name, and the lists must cover every double of the record.
  dsim::CampaignRecord rec;
  const char* base = reinterpret_cast<const char*>(&rec);
  std::size_t i = 0;
  auto check = [&](const auto& part) {
    return [&](const char* name, auto member, const char* unit, const char* doc) {
      INFO("column " << i << " " << name);
      REQUIRE(i < dsim::kCampaignColumnCount);
      CHECK(std::string(dsim::kCampaignColumns[i]) == name);
      const char* at = reinterpret_cast<const char*>(&(part.*member));
      CHECK(static_cast<std::size_t>(at - base) == i * sizeof(double));
      CHECK(std::strlen(unit) > 0);
      CHECK(std::strlen(doc) > 0);
      ++i;
    };
  };
  dsim::CampaignSample::visit_fields(check(rec.sample));
  dsim::CampaignOutcome::visit_fields(check(rec.outcome));
  CHECK(i == dsim::kCampaignColumnCount);
}

TEST_CASE("the options' JSON has the seed and every listed option, with its value", "[campaign]") {
  dsim::CampaignOptions o;
  o.seed = 77;
  o.a_d = 1.75;
  o.early_stop = false;
  o.mass = {50.0, 60.0};
  const std::string j = dsim::campaign_options_json(o);
  CHECK(j.find("\"seed\":77") != std::string::npos);
  CHECK(j.find("\"a_d\":1.75") != std::string::npos);
  CHECK(j.find("\"early_stop\":false") != std::string::npos);
  CHECK(j.find("\"mass\":[50.0,60.0]") != std::string::npos);
  std::size_t listed = 0;
  dsim::CampaignOptions::visit_fields([&](const char* name, auto, const char*, const char*) {
    INFO(name);
    CHECK(j.find("\"" + std::string(name) + "\":") != std::string::npos);
    ++listed;
  });
  // Every key of the JSON is the seed or a listed option (one ':' per key at depth 1).
  std::size_t keys = 0;
  int depth = 0;
  for (char c : j) {
    if (c == '{' || c == '[') ++depth;
    if (c == '}' || c == ']') --depth;
    if (c == ':' && depth == 1) ++keys;
  }
  CHECK(keys == listed + 1);
}
