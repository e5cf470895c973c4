// SPDX-License-Identifier: MIT
// The Monte-Carlo campaign's C++ chunk runner for dualmotor.campaign (the Dask driver). Bound
// under private names (`_campaign_*`): the public Python API is the dualmotor.campaign module.
#include <cstdint>
#include <string>
#include <vector>

#include "common.hpp"
#include "dualmotor_sim/campaign.hpp"
#include "dualmotor_sim/identification.hpp"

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

// A dict of options -> CampaignOptions (ValueError naming an unknown key or a bad value).
dsim::CampaignOptions to_options(const py::dict& d) {
  dsim::CampaignOptions o;
  for (const auto& item : d) {
    const std::string k = py::str(item.first);
    const py::handle v = item.second;
    if (k == "seed") {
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
    } else if (k == "physics_rate") {
      o.physics_rate = v.cast<double>();
    } else if (k == "control_rate") {
      o.control_rate = v.cast<double>();
    } else if (k == "a_d") {
      o.a_d = v.cast<double>();
    } else if (k == "max_force") {
      o.max_force = v.cast<bool>();
    } else if (k == "budget") {
      o.budget = v.cast<double>();
    } else if (k == "duration") {
      o.duration = v.cast<double>();
    } else if (k == "early_stop") {
      o.early_stop = v.cast<bool>();
    } else if (k == "informed_planner") {
      o.informed_planner = v.cast<bool>();
    } else if (k == "mass") {
      o.mass = to_range(k, v);
    } else if (k == "onset_height") {
      o.onset_height = to_range(k, v);
    } else if (k == "unloading") {
      o.unloading = to_range(k, v);
    } else if (k == "brake_scale") {
      o.brake_scale = to_range(k, v);
    } else if (k == "servo_delay") {
      o.servo_delay = to_range(k, v);
    } else if (k == "servo_rate") {
      o.servo_rate = to_range(k, v);
    } else if (k == "detect_scale") {
      o.detect_scale = to_range(k, v);
    } else if (k == "debounce") {
      o.debounce = to_range(k, v);
    } else if (k == "load_cell_noise") {
      o.load_cell_noise = to_range(k, v);
    } else if (k == "mass_error") {
      o.mass_error = to_range(k, v);
    } else if (k == "load_cell_fast_fraction") {
      o.load_cell_fast_fraction = v.cast<double>();
    } else if (k == "encoder_fast_fraction") {
      o.encoder_fast_fraction = v.cast<double>();
    } else {
      throw py::value_error("unknown campaign option '" + k + "'");
    }
  }
  const std::string e = o.validate();
  if (!e.empty()) throw py::value_error("invalid campaign options:\n" + e);
  return o;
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
      [](const py::dict& options) { return dsim::campaign_options_json(to_options(options)); },
      py::arg("options"),
      "Canonical JSON of the options that define the records (ValueError when invalid).");
  m.def(
      "_campaign_samples",
      [](const py::dict& options, std::uint64_t start, std::uint64_t count) {
        const dsim::CampaignOptions o = to_options(options);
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
        const dsim::CampaignOptions o = to_options(options);
        const dsim::Identification& id = dsim::prototype_identification();  // under the GIL
        std::vector<dsim::CampaignRecord> recs;
        {
          py::gil_scoped_release release;
          recs = dsim::run_campaign_range(o, start, count, id, threads, 16);
        }
        return to_columns(recs);
      },
      py::arg("options"), py::arg("start"), py::arg("count"), py::arg("threads") = 1,
      "Runs samples [start, start + count) of a campaign arm (without the GIL; `threads` 0: all "
      "cores). Returns a dict of numpy float64 arrays, one per column.");
  m.def(
      "_campaign_run_samples",
      [](const py::dict& options, const py::dict& samples, unsigned threads) {
        const dsim::CampaignOptions o = to_options(options);
        const std::vector<dsim::CampaignSample> s = to_samples(samples);
        const dsim::Identification& id = dsim::prototype_identification();
        std::vector<dsim::CampaignRecord> recs;
        {
          py::gil_scoped_release release;
          recs = dsim::run_campaign_samples(o, s, id, threads);
        }
        return to_columns(recs);
      },
      py::arg("options"), py::arg("samples"), py::arg("threads") = 1,
      "Runs explicit samples (a dict with the sample columns, e.g. from _campaign_samples, "
      "edited). Returns a dict of numpy arrays.");
  m.def("_campaign_boundary_mass", &dsim::campaign_boundary_mass, py::arg("servo_delay"),
        py::arg("detection_speed"), py::arg("height_lost"), py::arg("a_limit"),
        py::arg("budget") = 0.40,
        "Largest mass [kg] the planner's model arrests within the budget at <= a_limit for a "
        "servo delay [s], detection speed [m/s] and height lost at detection [m].");
}

}  // namespace dualmotor::py_bindings
