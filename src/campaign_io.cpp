// SPDX-License-Identifier: MIT
// Campaign records as NumPy .npy files (structured dtype of <f8 fields), written atomically.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "dualmotor_sim/campaign.hpp"

namespace dualmotor::sim {

const std::array<const char*, kCampaignColumnCount> kCampaignColumns = {
    // CampaignSample
    "index", "set", "type", "mass", "onset_height", "contact_height", "unloading",
    "residual_support", "residual_tau", "onset_time", "fall_time", "move_speed", "move_size",
    "move_accel", "walk_speed", "brake_scale", "servo_delay", "servo_rate", "detect_scale",
    "debounce", "load_cell_rate", "load_cell_noise", "encoder_rate", "noise_seed", "mass_error",
    // CampaignOutcome
    "law", "detector", "physics_rate", "assisted", "detected", "detect_latency", "detect_speed",
    "drop_onset", "drop_onset_x0", "drop_detect", "peak_speed", "peak_decel", "mean_decel",
    "paper_decel", "stop_time", "peak_force", "contact", "kept", "fault", "plan_decel",
    "plan_status", "sim_time", "lost_detect", "lost_estimate", "plan_drop"};

std::string campaign_npy_header(std::size_t rows) {
  std::string d = "{'descr': [";
  for (std::size_t i = 0; i < kCampaignColumnCount; ++i) {
    d += "('";
    d += kCampaignColumns[i];
    d += "', '<f8')";
    if (i + 1 < kCampaignColumnCount) d += ", ";
  }
  d += "], 'fortran_order': False, 'shape': (" + std::to_string(rows) + ",), }";
  // magic (6) + version (2) + header length (2) + dict + padding + '\n', a multiple of 64.
  std::size_t total = 10 + d.size() + 1;
  const std::size_t pad = (64 - total % 64) % 64;
  d.append(pad, ' ');
  d += '\n';
  std::string h("\x93NUMPY", 6);
  h += static_cast<char>(1);
  h += static_cast<char>(0);
  const std::size_t len = d.size();
  h += static_cast<char>(len & 0xff);
  h += static_cast<char>((len >> 8) & 0xff);
  return h + d;
}

bool write_campaign_npy(const std::string& path, const std::vector<CampaignRecord>& records) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return false;
    const std::string h = campaign_npy_header(records.size());
    f.write(h.data(), static_cast<std::streamsize>(h.size()));
    // Little-endian doubles (x86-64, aarch64): the record is written as it is in memory.
    f.write(reinterpret_cast<const char*>(records.data()),
            static_cast<std::streamsize>(records.size() * sizeof(CampaignRecord)));
    f.close();  // a full disk may fail only here
    if (!f) {
      std::remove(tmp.c_str());
      return false;
    }
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

bool read_campaign_npy(const std::string& path, std::vector<CampaignRecord>& out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  char pre[10];
  if (!f.read(pre, 10) || std::memcmp(pre, "\x93NUMPY", 6) != 0 || pre[6] != 1) return false;
  const std::size_t len = static_cast<unsigned char>(pre[8]) |
                          (static_cast<std::size_t>(static_cast<unsigned char>(pre[9])) << 8);
  std::string dict(len, '\0');
  if (!f.read(&dict[0], static_cast<std::streamsize>(len))) return false;
  const std::size_t p = dict.find("'shape': (");
  if (p == std::string::npos) return false;
  const std::size_t rows = std::stoull(dict.substr(p + 10));
  const std::string expect = campaign_npy_header(rows).substr(10);
  // Same fields in the same order (the padding may differ when numpy wrote the file).
  const std::size_t e = expect.find("], ");
  if (dict.compare(0, e, expect, 0, e) != 0) return false;
  out.resize(rows);
  return static_cast<bool>(f.read(reinterpret_cast<char*>(out.data()),
                                  static_cast<std::streamsize>(rows * sizeof(CampaignRecord))));
}

}  // namespace dualmotor::sim

#include <nlohmann/json.hpp>

namespace dualmotor::sim {

std::string campaign_options_json(const CampaignOptions& o) {
  auto range = [](const Range& r) { return nlohmann::json::array({r.lo, r.hi}); };
  nlohmann::json j;
  j["seed"] = o.seed;
  j["physics_rate"] = o.physics_rate;
  j["control_rate"] = o.control_rate;
  j["a_d"] = o.a_d;
  j["max_force"] = o.max_force;
  j["budget"] = o.budget;
  j["duration"] = o.duration;
  j["early_stop"] = o.early_stop;
  j["informed_planner"] = o.informed_planner;
  j["mass"] = range(o.mass);
  j["onset_height"] = range(o.onset_height);
  j["unloading"] = range(o.unloading);
  j["brake_scale"] = range(o.brake_scale);
  j["servo_delay"] = range(o.servo_delay);
  j["servo_rate"] = range(o.servo_rate);
  j["detect_scale"] = range(o.detect_scale);
  j["debounce"] = range(o.debounce);
  j["load_cell_noise"] = range(o.load_cell_noise);
  j["mass_error"] = range(o.mass_error);
  j["load_cell_fast_fraction"] = o.load_cell_fast_fraction;
  j["encoder_fast_fraction"] = o.encoder_fast_fraction;
  return j.dump();  // nlohmann::json objects keep their keys sorted
}

std::string campaign_chunk_name(CampaignSet set, CampaignLaw law, CampaignDetector det,
                                std::uint64_t k) {
  char num[24];
  std::snprintf(num, sizeof num, "%05llu", static_cast<unsigned long long>(k));
  return std::string(to_string(set)) + "-" + to_string(law) + "-" + to_string(det) + "-" + num;
}

}  // namespace dualmotor::sim
