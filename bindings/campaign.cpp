// SPDX-License-Identifier: MIT
// The Monte-Carlo campaign's C++ chunk runner for dualmotor.campaign (the Dask driver). Bound
// under private names (`_campaign_*`): the public Python API is the dualmotor.campaign module.
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "common.hpp"
#include "dualmotor/control/arrest_planner.hpp"
#include "dualmotor/control/lift_model.hpp"
#include "dualmotor_sim/campaign.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"

namespace dualmotor::py_bindings {
namespace {

namespace dsim = dualmotor::sim;

dsim::Range to_range(const std::string& key, const py::handle& v) {
  try {
    if (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)) {
      const double x = v.cast<double>();
      return {x, x};
    }
    const auto p = v.cast<std::vector<double>>();
    if (p.size() == 2) return {p[0], p[1]};
  } catch (const py::cast_error&) {
  }
  throw py::value_error("campaign option " + key + " must be a (min, max) pair or a number");
}

// The options of one call: CampaignOptions and the robot it points to (owned here).
struct Options {
  dsim::CampaignOptions o;
  std::shared_ptr<const dsim::Robot> robot;  // null: the built-in prototype
};

// The option `robot`: the robot file's JSON text (a str, as Robot.to_json() gives it) or the
// same as a dict; ValueError naming the JSON path when it does not load.
std::shared_ptr<const dsim::Robot> to_robot(const py::handle& v) {
  std::string text;
  if (py::isinstance<py::str>(v)) {
    text = v.cast<std::string>();
  } else if (py::isinstance<py::dict>(v)) {
    text = py::module_::import("json").attr("dumps")(v).cast<std::string>();
  } else {
    throw py::value_error("campaign option robot must be the robot's JSON text (Robot.to_json())");
  }
  dsim::RobotLoad l = dsim::parse_robot(text, "campaign option robot");
  if (!l.ok) throw py::value_error(l.error);
  return std::make_shared<const dsim::Robot>(std::move(l.robot));
}

// Sets the option `k` of CampaignOptions' field list from `v` (a number, a bool or a
// [min, max] pair, by the member's type); false when `k` is not in the list.
bool set_listed_option(dsim::CampaignOptions& o, const std::string& k, const py::handle& v) {
  bool found = false;
  dsim::CampaignOptions::visit_fields([&](const char* name, auto member, const char*, const char*) {
    if (found || k != name) return;
    found = true;
    auto& field = o.*member;
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, dsim::Range>) {
      field = to_range(k, v);
    } else {
      field = v.cast<T>();
    }
  });
  return found;
}

// A dict of options -> CampaignOptions (ValueError naming an unknown key or a bad value).
Options to_options(const py::dict& d) {
  Options out;
  dsim::CampaignOptions& o = out.o;
  for (const auto& item : d) {
    const std::string k = py::str(item.first);
    const py::handle v = item.second;
    if (k == "robot") {
      if (!v.is_none()) out.robot = to_robot(v);
    } else if (k == "seed") {
      const long long s = v.cast<long long>();
      if (s < 0)
        throw py::value_error("campaign option seed = " + std::to_string(s) + " must be >= 0");
      o.seed = static_cast<std::uint64_t>(s);
    } else if (k == "set") {
      if (!dsim::parse_campaign_set(v.cast<std::string>(), o.set)) {
        throw py::value_error("campaign option set must be 'falls' or 'normal'");
      }
    } else if (k == "law") {
      if (!dsim::parse_campaign_law(v.cast<std::string>(), o.law)) {
        throw py::value_error("campaign option law must be 'paper' or 'planner'");
      }
    } else if (k == "detector") {
      if (!dsim::parse_campaign_detector(v.cast<std::string>(), o.detector)) {
        throw py::value_error("campaign option detector must be 'paper_speed' or 'predictive'");
      }
    } else if (!set_listed_option(o, k, v)) {
      throw py::value_error("unknown campaign option '" + k + "'");
    }
  }
  o.robot = out.robot.get();
  const std::string e = o.validate();
  if (!e.empty()) throw py::value_error("invalid campaign options:\n" + e);
  return out;
}

// The identification a robot's campaign runs with, computed once per process and robot (as
// the CLI does once per run): the cached prototype one for the prototype. Called without the
// GIL; the identification sweeps of another robot take a few seconds.
std::shared_ptr<const dsim::Identification> identification_of(const dsim::Robot* robot) {
  static std::mutex mu;
  static std::map<std::string, std::shared_ptr<const dsim::Identification>> cache;
  const std::lock_guard<std::mutex> lock(mu);
  dsim::Robot key_robot = robot != nullptr ? *robot : dsim::prototype_robot();
  key_robot.name.clear();  // name and notes do not change the mechanics
  key_robot.notes.clear();
  const std::string key = dsim::robot_to_json(key_robot);
  auto it = cache.find(key);
  if (it == cache.end()) {
    it = cache
             .emplace(key, std::make_shared<const dsim::Identification>(
                               dsim::robot_identification(key_robot)))
             .first;
  }
  return it->second;
}

py::dict to_columns(const std::vector<dsim::CampaignRecord>& recs) {
  py::dict out;
  const std::size_t n = recs.size();
  for (std::size_t c = 0; c < dsim::kCampaignColumnCount; ++c) {
    py::array_t<double> a(static_cast<py::ssize_t>(n));
    double* p = a.mutable_data();
    for (std::size_t i = 0; i < n; ++i) {
      p[i] = reinterpret_cast<const double*>(&recs[i])[c];
    }
    out[dsim::kCampaignColumns[c]] = a;
  }
  return out;
}

std::vector<dsim::CampaignSample> to_samples(const py::dict& d) {
  constexpr std::size_t kSampleColumns = sizeof(dsim::CampaignSample) / sizeof(double);
  std::vector<py::array_t<double, py::array::c_style | py::array::forcecast>> cols;
  py::ssize_t n = -1;
  for (std::size_t c = 0; c < kSampleColumns; ++c) {
    const char* name = dsim::kCampaignColumns[c];
    if (!d.contains(name))
      throw py::value_error(std::string("samples: missing column '") + name + "'");
    cols.emplace_back(
        py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(d[name]));
    if (!cols.back() || cols.back().ndim() != 1) {
      throw py::value_error(std::string("samples: column '") + name + "' must be a 1-D array");
    }
    if (n >= 0 && cols.back().shape(0) != n) {
      throw py::value_error("samples: every column must have the same length");
    }
    n = cols.back().shape(0);
  }
  std::vector<dsim::CampaignSample> out(static_cast<std::size_t>(n));
  for (std::size_t c = 0; c < kSampleColumns; ++c) {
    const double* p = cols[c].data();
    for (py::ssize_t i = 0; i < n; ++i) {
      reinterpret_cast<double*>(&out[static_cast<std::size_t>(i)])[c] = p[i];
    }
  }
  return out;
}

}  // namespace

void bind_campaign(py::module_& m) {
  m.def(
      "_campaign_columns",
      [] {
        return std::vector<std::string>(dsim::kCampaignColumns.begin(),
                                        dsim::kCampaignColumns.end());
      },
      "Column names of a campaign record (dualmotor.campaign), in order.");
  m.def("_campaign_arms_available", &dsim::campaign_arms_available,
        "True when the lift controller has the planner law and the predictive detector.");
  m.def(
      "_campaign_options",
      [](const py::dict& options) { return dsim::campaign_options_json(to_options(options).o); },
      py::arg("options"),
      "Canonical JSON of the options that define the records, without the robot (ValueError "
      "when invalid).");
  m.def(
      "_campaign_samples",
      [](const py::dict& options, std::uint64_t start, std::uint64_t count) {
        const Options opts = to_options(options);
        const dsim::CampaignOptions& o = opts.o;
        std::vector<dsim::CampaignRecord> recs(count);
        for (std::uint64_t i = 0; i < count; ++i)
          recs[i].sample = dsim::make_campaign_sample(o, start + i);
        return to_columns(recs);
      },
      py::arg("options"), py::arg("start"), py::arg("count"),
      "The sampled inputs of samples [start, start + count) (outcome columns zero).");
  m.def(
      "_campaign_run",
      [](const py::dict& options, std::uint64_t start, std::uint64_t count, unsigned threads) {
        const Options opts = to_options(options);
        std::vector<dsim::CampaignRecord> recs;
        {
          py::gil_scoped_release release;
          const auto id = identification_of(opts.robot.get());
          recs = dsim::run_campaign_range(opts.o, start, count, *id, threads, 16);
        }
        return to_columns(recs);
      },
      py::arg("options"), py::arg("start"), py::arg("count"), py::arg("threads") = 1,
      "Runs samples [start, start + count) of a campaign arm (without the GIL; `threads` 0: all "
      "cores). Returns a dict of numpy float64 arrays, one per column.");
  m.def(
      "_campaign_run_samples",
      [](const py::dict& options, const py::dict& samples, unsigned threads) {
        const Options opts = to_options(options);
        const std::vector<dsim::CampaignSample> s = to_samples(samples);
        std::vector<dsim::CampaignRecord> recs;
        {
          py::gil_scoped_release release;
          const auto id = identification_of(opts.robot.get());
          recs = dsim::run_campaign_samples(opts.o, s, *id, threads);
        }
        return to_columns(recs);
      },
      py::arg("options"), py::arg("samples"), py::arg("threads") = 1,
      "Runs explicit samples (a dict with the sample columns, e.g. from _campaign_samples, "
      "edited). Returns a dict of numpy arrays.");
  m.def(
      "_campaign_boundary_mass",
      [](double servo_delay, double detection_speed, double height_lost, double a_limit,
         double budget, const std::optional<dsim::Robot>& robot) {
        if (!robot) {
          return dsim::campaign_boundary_mass(servo_delay, detection_speed, height_lost, a_limit,
                                              budget);
        }
        // The robot's own planner model (drum, ratio, brake, servo, moving mass).
        ArrestPlannerConfig<double> c = LiftModel<double>::derive(robot->lift).planner;
        c.servo_delay = servo_delay;
        c.budget = budget;
        return max_arrestable_mass(c, detection_speed, height_lost, a_limit);
      },
      py::arg("servo_delay"), py::arg("detection_speed"), py::arg("height_lost"),
      py::arg("a_limit"), py::arg("budget") = 0.40, py::arg("robot") = py::none(),
      "Largest mass [kg] the planner's model arrests within the budget at <= a_limit for a "
      "servo delay [s], detection speed [m/s] and height lost at detection [m], on `robot` "
      "(a Robot; default: the prototype).");
}

}  // namespace dualmotor::py_bindings
