// SPDX-License-Identifier: MIT
// Campaign records as NumPy .npy files (structured dtype of <f8 fields), written atomically.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <type_traits>

#include "dualmotor_sim/campaign.hpp"

namespace dualmotor::sim {

namespace {
// The column names in record order, from the field lists of CampaignSample and CampaignOutcome
// (tests/test_campaign.cpp checks that each listed member sits at its column's offset).
std::array<const char*, kCampaignColumnCount> campaign_columns() {
  std::array<const char*, kCampaignColumnCount> names{};
  std::size_t i = 0;
  auto add = [&](const char* name, auto, const char*, const char*) {
    if (i < names.size()) names[i] = name;
    ++i;
  };
  CampaignSample::visit_fields(add);
  CampaignOutcome::visit_fields(add);
  if (i != kCampaignColumnCount) std::abort();  // a field list misses a member: a build defect
  return names;
}
}  // namespace

const std::array<const char*, kCampaignColumnCount> kCampaignColumns = campaign_columns();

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
  CampaignOptions::visit_fields([&](const char* name, auto member, const char*, const char*) {
    const auto& value = o.*member;
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, Range>) {
      j[name] = range(value);
    } else {
      j[name] = value;
    }
  });
  return j.dump();  // nlohmann::json objects keep their keys sorted
}

std::string campaign_chunk_name(CampaignSet set, CampaignLaw law, CampaignDetector det,
                                std::uint64_t k) {
  char num[24];
  std::snprintf(num, sizeof num, "%05llu", static_cast<unsigned long long>(k));
  return std::string(to_string(set)) + "-" + to_string(law) + "-" + to_string(det) + "-" + num;
}

}  // namespace dualmotor::sim
