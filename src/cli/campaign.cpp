// SPDX-License-Identifier: MIT
// `dualmotor campaign`: the Monte-Carlo fall-safety campaign on all local cores (std::thread
// over chunks), results in DIR as one .npy per chunk plus manifest.json (resumable); the same
// layout and the same records as the Dask driver (dualmotor.campaign).
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.hpp"
#include "dualmotor_sim/campaign.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"

namespace dualmotor::cli {
namespace {

namespace dsim = dualmotor::sim;
using nlohmann::json;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Args {
  long long samples = 200;
  long long normal_samples = -1;  // -1: same as --samples
  long long seed = 1;
  std::string sets = "falls,normal";
  std::string laws = "all";
  std::string detectors = "all";
  double physics_rate = 2000.0;
  double a_d = 1.0;
  double duration = 10.0;
  long long threads = 0;
  long long chunk = 64;
  std::string out;
  std::string mass = "40,272";
  std::string servo_delay = "0.02,0.40";
  std::string brake_scale = "0.7,1.3";
  std::string servo_rate = "5,11";
  std::string mass_error = "-0.045,0.045";
  bool full_runs = false;
  bool json_out = false;
  bool quiet = false;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

dsim::Range parse_range(const std::string& opt, const std::string& text) {
  const std::vector<std::string> p = split(text);
  try {
    std::size_t used = 0;
    if (p.size() == 1) {
      const double v = std::stod(p[0], &used);
      if (used == p[0].size()) return {v, v};
    } else if (p.size() == 2) {
      std::size_t u2 = 0;
      const double a = std::stod(p[0], &used), b = std::stod(p[1], &u2);
      if (used == p[0].size() && u2 == p[1].size()) return {a, b};
    }
  } catch (const std::exception&) {
  }
  throw BadInput(opt + " = '" + text + "' must be MIN,MAX (or one value)");
}

// "physics_rate = ..." -> "--physics-rate = ...": messages name the command-line option.
std::string as_options(const std::string& msg) {
  std::stringstream in(msg);
  std::string line, out;
  while (std::getline(in, line)) {
    const std::size_t sp = line.find(' ');
    std::string name = line.substr(0, sp);
    if (name.find_first_not_of("abcdefghijklmnopqrstuvwxyz_") == std::string::npos) {
      std::replace(name.begin(), name.end(), '_', '-');
      line = "--" + name + line.substr(sp == std::string::npos ? line.size() : sp);
    }
    out += "dualmotor campaign: " + line + "\n";
  }
  return out;
}

struct Arm {
  dsim::CampaignSet set;
  dsim::CampaignLaw law;
  dsim::CampaignDetector det;
  std::uint64_t samples;
};

struct Chunk {
  std::size_t arm;
  std::uint64_t k, start, count;
  std::string name;
};

bool progress_on(bool quiet) {
  if (quiet) return false;
  const char* env = std::getenv("DUALMOTOR_PROGRESS");
  return env != nullptr ? std::string(env) == "1" : isatty(2) != 0;
}

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << text;
    f.close();  // a full disk may fail only here
    if (!f) throw std::runtime_error(tmp + ": cannot write");
  }
  std::filesystem::rename(tmp, path);
}

double quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// CPU time of the calling thread [s] (runs per CPU second do not depend on the machine's load).
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

json jnum(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json summarize(const Arm& a, const std::vector<dsim::CampaignRecord>& recs, double budget) {
  json j;
  j["set"] = dsim::to_string(a.set);
  j["law"] = dsim::to_string(a.law);
  j["detector"] = dsim::to_string(a.det);
  j["runs"] = recs.size();
  std::size_t det = 0, kept = 0, assisted = 0, contact = 0, fault = 0;
  std::vector<double> drop, ddet, peak, mean;
  for (const dsim::CampaignRecord& r : recs) {
    const dsim::CampaignOutcome& o = r.outcome;
    if (o.fault != 0) ++fault;
    if (o.assisted == 0) continue;
    ++assisted;
    if (o.detected != 0) ++det;
    if (a.set == dsim::CampaignSet::kFalls) {
      if (o.kept != 0) ++kept;
      if (o.contact != 0) ++contact;
      drop.push_back(o.drop_onset);
      ddet.push_back(o.drop_detect);
      peak.push_back(o.peak_decel);
      mean.push_back(o.mean_decel);
    }
  }
  const double n = static_cast<double>(std::max<std::size_t>(assisted, 1));
  j["assisted"] = assisted;
  j["faults"] = fault;
  if (a.set == dsim::CampaignSet::kFalls) {
    j["detected_fraction"] = det / n;
    j["kept_fraction"] = kept / n;
    j["contact_fraction"] = contact / n;
    j["budget"] = budget;
    j["drop_onset"] = {{"median", jnum(quantile(drop, 0.5))}, {"p95", jnum(quantile(drop, 0.95))}};
    j["drop_detect"] = {{"median", jnum(quantile(ddet, 0.5))}, {"p95", jnum(quantile(ddet, 0.95))}};
    j["peak_decel"] = {{"median", jnum(quantile(peak, 0.5))}, {"p95", jnum(quantile(peak, 0.95))}};
    j["mean_decel"] = {{"median", jnum(quantile(mean, 0.5))}, {"p95", jnum(quantile(mean, 0.95))}};
  } else {
    j["false_alarms"] = det;
    j["false_alarm_rate"] = det / n;
  }
  return j;
}

int run(const Args& a, const dsim::Robot& robot) {
  // ---- validation (exit 2, naming the option and its range) ----
  std::string errors;
  auto bad = [&](const std::string& m) { errors += "dualmotor campaign: " + m + "\n"; };
  if (a.samples < 1 || a.samples > 10000000) {
    bad("--samples = " + std::to_string(a.samples) + " must lie in [1, 10000000]");
  }
  if (a.normal_samples != -1 && (a.normal_samples < 1 || a.normal_samples > 10000000)) {
    bad("--normal-samples = " + std::to_string(a.normal_samples) + " must lie in [1, 10000000]");
  }
  if (a.seed < 0) bad("--seed = " + std::to_string(a.seed) + " must be >= 0");
  if (a.threads < 0 || a.threads > 1024) {
    bad("--threads = " + std::to_string(a.threads) + " must lie in [0, 1024] (0: all cores)");
  }
  if (a.chunk < 1 || a.chunk > 100000) {
    bad("--chunk = " + std::to_string(a.chunk) + " must lie in [1, 100000]");
  }
  std::vector<dsim::CampaignSet> sets;
  for (const std::string& s : split(a.sets)) {
    dsim::CampaignSet v;
    if (!dsim::parse_campaign_set(s, v))
      bad("--set '" + s + "' must be falls or normal");
    else
      sets.push_back(v);
  }
  if (sets.empty()) bad("--set must name falls and/or normal");
  const bool arms = dsim::campaign_arms_available();
  std::vector<dsim::CampaignLaw> laws;
  const std::string law_text = a.laws == "all" ? (arms ? "paper,planner" : "paper") : a.laws;
  for (const std::string& s : split(law_text)) {
    dsim::CampaignLaw v;
    if (!dsim::parse_campaign_law(s, v))
      bad("--law '" + s + "' must be paper, planner or all");
    else
      laws.push_back(v);
  }
  std::vector<dsim::CampaignDetector> dets;
  const std::string det_text =
      a.detectors == "all" ? (arms ? "paper_speed,predictive" : "paper_speed") : a.detectors;
  for (const std::string& s : split(det_text)) {
    dsim::CampaignDetector v;
    if (!dsim::parse_campaign_detector(s, v)) {
      bad("--detector '" + s + "' must be paper_speed, predictive or all");
    } else {
      dets.push_back(v);
    }
  }
  dsim::CampaignOptions opt;
  try {
    opt.mass = parse_range("--mass", a.mass);
    opt.servo_delay = parse_range("--servo-delay", a.servo_delay);
    opt.brake_scale = parse_range("--brake-scale", a.brake_scale);
    opt.servo_rate = parse_range("--servo-rate", a.servo_rate);
    opt.mass_error = parse_range("--mass-error", a.mass_error);
  } catch (const BadInput& e) {
    bad(e.what());
  }
  opt.seed = static_cast<std::uint64_t>(std::max(0LL, a.seed));
  opt.physics_rate = a.physics_rate;
  opt.a_d = a.a_d;
  opt.duration = a.duration;
  opt.early_stop = !a.full_runs;
  opt.robot = &robot;  // the nominal hardware sampled around (--robot; default: the prototype)
  if (errors.empty()) {
    for (dsim::CampaignLaw l : laws) {
      for (dsim::CampaignDetector d : dets) {
        dsim::CampaignOptions o = opt;
        o.law = l;
        o.detector = d;
        const std::string e = o.validate();
        if (!e.empty() && errors.find(e) == std::string::npos) errors += as_options(e);
      }
    }
  }
  if (!errors.empty()) {
    std::fputs(errors.c_str(), stderr);
    return 2;
  }

  // ---- plan: arms x chunks; resume from DIR/manifest.json ----
  std::vector<Arm> arm_list;
  for (dsim::CampaignSet s : sets) {
    const long long n =
        s == dsim::CampaignSet::kNormal && a.normal_samples > 0 ? a.normal_samples : a.samples;
    for (dsim::CampaignLaw l : laws) {
      for (dsim::CampaignDetector d : dets) {
        arm_list.push_back(Arm{s, l, d, static_cast<std::uint64_t>(n)});
      }
    }
  }
  const std::uint64_t chunk = static_cast<std::uint64_t>(a.chunk);
  std::vector<Chunk> chunks;
  for (std::size_t i = 0; i < arm_list.size(); ++i) {
    for (std::uint64_t k = 0; k * chunk < arm_list[i].samples; ++k) {
      const std::uint64_t start = k * chunk;
      chunks.push_back(
          Chunk{i, k, start, std::min(chunk, arm_list[i].samples - start),
                dsim::campaign_chunk_name(arm_list[i].set, arm_list[i].law, arm_list[i].det, k)});
    }
  }
  json options = json::parse(dsim::campaign_options_json(opt));
  // Another robot than the built-in prototype is part of the options, so that a resume with
  // another robot file is refused; the prototype's options stay those of the Python/Dask driver.
  dsim::Robot proto = dsim::prototype_robot();
  proto.name = robot.name;
  proto.notes = robot.notes;
  if (!dsim::same_robot(robot, proto)) options["robot"] = json::parse(dsim::robot_to_json(robot));
  json manifest;
  const std::string dir = a.out;
  const std::string manifest_path = dir.empty() ? "" : dir + "/manifest.json";
  std::vector<std::vector<dsim::CampaignRecord>> results(chunks.size());
  std::vector<bool> have(chunks.size(), false);
  std::size_t resumed = 0;
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
      std::fprintf(stderr, "dualmotor campaign: --out %s: cannot create the directory (%s)\n",
                   dir.c_str(), ec.message().c_str());
      return 2;
    }
    if (std::filesystem::exists(manifest_path)) {
      std::ifstream f(manifest_path);
      try {
        f >> manifest;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "dualmotor campaign: --out %s: unreadable manifest.json (%s)\n",
                     dir.c_str(), e.what());
        return 2;
      }
      if (manifest.value("options", json()) != options ||
          manifest.value("chunk_size", 0ULL) != chunk) {
        std::fprintf(stderr,
                     "dualmotor campaign: --out %s holds a campaign with other options or "
                     "--chunk (%s); use another directory\n",
                     dir.c_str(), manifest.value("options", json()).dump().c_str());
        return 2;
      }
    } else {
      manifest = json{{"schema", "dualmotor.campaign/1"},
                      {"options", options},
                      {"chunk_size", chunk},
                      {"columns", dsim::kCampaignColumns},
                      {"chunks", json::object()}};
    }
    for (std::size_t i = 0; i < chunks.size(); ++i) {
      const json& done = manifest["chunks"];
      if (!done.contains(chunks[i].name)) continue;
      std::vector<dsim::CampaignRecord> recs;
      if (dsim::read_campaign_npy(dir + "/" + chunks[i].name + ".npy", recs) &&
          recs.size() == chunks[i].count) {
        results[i] = std::move(recs);
        have[i] = true;
        ++resumed;
      }
    }
  }

  // ---- run the pending chunks on all cores ----
  // Once, before threads (the prototype's is the cached one).
  const dsim::Identification id = dsim::robot_identification(robot);
  unsigned threads = a.threads > 0 ? static_cast<unsigned>(a.threads)
                                   : std::max(1u, std::thread::hardware_concurrency());
  std::uint64_t total_runs = 0, pending_runs = 0;
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    total_runs += chunks[i].count;
    if (!have[i]) {
      todo.push_back(i);
      pending_runs += chunks[i].count;
    }
  }
  const bool show = progress_on(a.quiet);
  if (show && resumed > 0) {
    std::fprintf(stderr, "campaign: resuming, %zu of %zu chunks already done\n", resumed,
                 chunks.size());
  }
  std::atomic<std::size_t> next{0};
  std::atomic<std::uint64_t> runs_done{0};
  std::mutex mu;
  std::string error;
  double sim_seconds = 0, cpu_seconds = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto work = [&] {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= todo.size()) return;
      const Chunk& c = chunks[todo[j]];
      const Arm& arm = arm_list[c.arm];
      dsim::CampaignOptions o = opt;
      o.set = arm.set;
      o.law = arm.law;
      o.detector = arm.det;
      const double c0 = thread_cpu_seconds();
      std::vector<dsim::CampaignRecord> recs;
      try {
        recs = dsim::run_campaign_range(o, c.start, c.count, id, 1, c.count);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (error.empty()) error = e.what();
        return;
      }
      const double cs = thread_cpu_seconds() - c0;
      std::lock_guard<std::mutex> lock(mu);
      cpu_seconds += cs;
      for (const dsim::CampaignRecord& r : recs) sim_seconds += r.outcome.sim_time;
      if (!dir.empty()) {
        if (!dsim::write_campaign_npy(dir + "/" + c.name + ".npy", recs)) {
          if (error.empty()) error = dir + "/" + c.name + ".npy: cannot write";
          return;
        }
        manifest["chunks"][c.name] = {{"file", c.name + ".npy"},
                                      {"set", dsim::to_string(arm.set)},
                                      {"law", dsim::to_string(arm.law)},
                                      {"detector", dsim::to_string(arm.det)},
                                      {"start", c.start},
                                      {"count", c.count}};
        try {
          write_text_atomic(manifest_path, manifest.dump(1) + "\n");
        } catch (const std::exception& e) {
          if (error.empty()) error = e.what();
          return;
        }
      }
      results[todo[j]] = std::move(recs);
      const std::uint64_t d = runs_done.fetch_add(c.count) + c.count;
      if (show) {
        const double el =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "\rcampaign: %3.0f %% (%llu/%llu runs, %.0f runs/s, %.0f s)",
                     100.0 * static_cast<double>(d) / static_cast<double>(pending_runs),
                     static_cast<unsigned long long>(d),
                     static_cast<unsigned long long>(pending_runs), d / std::max(el, 1e-9), el);
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < std::min<std::size_t>(threads, std::max<std::size_t>(1, todo.size()));
       ++t) {
    pool.emplace_back(work);
  }
  for (std::thread& t : pool) t.join();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (show && pending_runs > 0) std::fprintf(stderr, "\n");
  if (!error.empty()) {
    std::fprintf(stderr, "dualmotor campaign: error: %s\n", error.c_str());
    return 3;
  }

  // ---- summary ----
  json out;
  out["options"] = options;
  out["runs"] = total_runs;
  out["runs_computed"] = pending_runs;
  out["chunks_resumed"] = resumed;
  out["robot"] = robot.name;
  out["threads"] = threads;
  out["wall_time"] = wall;
  out["runs_per_second"] = pending_runs > 0 ? pending_runs / wall : 0.0;
  out["runs_per_cpu_second"] = cpu_seconds > 0 ? pending_runs / cpu_seconds : 0.0;
  out["simulated_seconds"] = sim_seconds;
  out["arms"] = json::array();
  for (std::size_t i = 0; i < arm_list.size(); ++i) {
    std::vector<dsim::CampaignRecord> all;
    for (std::size_t c = 0; c < chunks.size(); ++c) {
      if (chunks[c].arm == i) all.insert(all.end(), results[c].begin(), results[c].end());
    }
    out["arms"].push_back(summarize(arm_list[i], all, opt.budget));
  }
  if (a.json_out) {
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  std::printf(
      "Fall-safety campaign on robot \"%s\": %llu runs (%llu computed on %u threads in %.1f s: "
      "%.1f runs/s, %.1f runs per CPU second), physics %.0f Hz\n\n",
      robot.name.c_str(), static_cast<unsigned long long>(total_runs),
      static_cast<unsigned long long>(pending_runs), threads, wall,
      out["runs_per_second"].get<double>(), out["runs_per_cpu_second"].get<double>(),
      opt.physics_rate);
  std::printf("  %-7s %-8s %-12s %9s | %-8s %-8s %-8s %-14s %-14s | %s\n", "set", "law", "detector",
              "assisted", "detected", "kept", "contact", "drop med/p95", "peak a med/p95",
              "false alarms");
  for (const json& s : out["arms"]) {
    auto num = [](const json& v) { return v.is_number() ? v.get<double>() : std::nan(""); };
    if (s["set"] == "falls") {
      std::printf(
          "  %-7s %-8s %-12s %4zu/%-4zu | %7.1f%% %7.1f%% %7.1f%% %5.2f / %5.2f m  %5.1f / %5.1f  "
          "|\n",
          s["set"].get<std::string>().c_str(), s["law"].get<std::string>().c_str(),
          s["detector"].get<std::string>().c_str(), s["assisted"].get<std::size_t>(),
          s["runs"].get<std::size_t>(), 100 * s["detected_fraction"].get<double>(),
          100 * s["kept_fraction"].get<double>(), 100 * s["contact_fraction"].get<double>(),
          num(s["drop_onset"]["median"]), num(s["drop_onset"]["p95"]),
          num(s["peak_decel"]["median"]), num(s["peak_decel"]["p95"]));
    } else {
      std::printf("  %-7s %-8s %-12s %4zu/%-4zu | %-56s | %zu (%.1f %%)\n",
                  s["set"].get<std::string>().c_str(), s["law"].get<std::string>().c_str(),
                  s["detector"].get<std::string>().c_str(), s["assisted"].get<std::size_t>(),
                  s["runs"].get<std::size_t>(), "", s["false_alarms"].get<std::size_t>(),
                  100 * s["false_alarm_rate"].get<double>());
    }
  }
  std::printf(
      "\n(kept: CoM drop from the onset <= %.2f m and no contact, over the runs that were in "
      "Assistance at the onset; assisted/runs: the planner law's interlock refuses Assistance when "
      "a fall could not be kept)\n",
      opt.budget);
  return 0;
}

}  // namespace

Runner add_campaign(CLI::App& app, const dsim::Robot& robot) {
  auto args = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand(
      "campaign", "Monte-Carlo fall-safety campaign (falls and normal movements) on all cores");
  c->add_option("--samples", args->samples, "Samples per set (falls, normal)")
      ->capture_default_str();
  c->add_option("--normal-samples", args->normal_samples,
                "Samples of the normal set (default: --samples)");
  c->add_option("--seed", args->seed, "Campaign seed")->capture_default_str();
  c->add_option("--set", args->sets, "Sets: falls,normal")->capture_default_str();
  c->add_option("--law", args->laws, "Arrest laws: paper,planner or all")->capture_default_str();
  c->add_option("--detector", args->detectors, "Detectors: paper_speed,predictive or all")
      ->capture_default_str();
  c->add_option("--physics-rate", args->physics_rate, "Physics rate [Hz] (10000: reference)")
      ->capture_default_str();
  c->add_option("--a-d", args->a_d, "The paper law's deceleration [m/s^2]")->capture_default_str();
  c->add_option("--duration", args->duration, "Scenario length [s]")->capture_default_str();
  c->add_option("--mass", args->mass, "Patient mass range MIN,MAX [kg]")->capture_default_str();
  c->add_option("--servo-delay", args->servo_delay, "Servo delay range MIN,MAX [s]")
      ->capture_default_str();
  c->add_option("--brake-scale", args->brake_scale, "True brake capacity / nominal, MIN,MAX")
      ->capture_default_str();
  c->add_option("--servo-rate", args->servo_rate, "Servo slew rate range MIN,MAX [rad/s]")
      ->capture_default_str();
  c->add_option("--mass-error", args->mass_error,
                "Weighing error range MIN,MAX (mass entered / true mass - 1)")
      ->capture_default_str();
  c->add_option("--threads", args->threads, "Worker threads (0: all cores)")->capture_default_str();
  c->add_option("--chunk", args->chunk, "Samples per chunk (one .npy file each)")
      ->capture_default_str();
  c->add_option("--out", args->out, "Directory for the chunks and manifest.json (resumes)");
  c->add_flag("--full-runs", args->full_runs, "Simulate every fall to the scenario's end");
  c->add_flag("--json", args->json_out, "Machine-readable summary");
  c->add_flag("--quiet", args->quiet, "No progress on stderr");
  return [args, &robot] { return run(*args, robot); };
}

}  // namespace dualmotor::cli
