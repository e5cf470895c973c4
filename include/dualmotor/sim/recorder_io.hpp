// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// CSV output of a Recorder. NOT real-time: allocates and does file I/O (kept apart from the
/// allocation-free simulator headers).

#include <cstddef>
#include <cstdio>
#include <string>

#include "dualmotor/sim/recorder.hpp"

namespace dualmotor::sim {

/// Writes `rec` as CSV (header line with the column names, then one line per row, values with
/// 17 significant digits) to `path`. @return false when the file cannot be written. Not
/// real-time safe.
/// @ingroup sim
template <typename S>
bool write_csv(const Recorder<S>& rec, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  bool ok = true;
  for (std::size_t c = 0; c < rec.columns(); ++c) {
    const char* name = rec.column_name(c);
    if (name != nullptr) {
      ok = ok && std::fprintf(f, "%s%s", c ? "," : "", name) >= 0;
    } else {
      ok = ok && std::fprintf(f, "%sextra%zu", c ? "," : "", c - kColFixedCount) >= 0;
    }
  }
  ok = ok && std::fprintf(f, "\n") >= 0;
  for (std::size_t r = 0; r < rec.rows() && ok; ++r) {
    for (std::size_t c = 0; c < rec.columns(); ++c) {
      ok =
          ok && std::fprintf(f, "%s%.17g", c ? "," : "", static_cast<double>(rec.value(r, c))) >= 0;
    }
    ok = ok && std::fprintf(f, "\n") >= 0;
  }
  return std::fclose(f) == 0 && ok;
}

}  // namespace dualmotor::sim
