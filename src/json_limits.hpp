// SPDX-License-Identifier: MIT
#pragma once
// Limits on JSON input files (scenario and robot descriptions), checked before parsing: the
// size and the nesting depth. The parser itself is iterative, but a limit keeps a hostile or
// broken file from costing memory and time far beyond any real description.
#include <cstddef>
#include <fstream>
#include <string>

namespace dualmotor::sim::detail {

/// Largest JSON description accepted [bytes] (the largest real file is ~10 kB).
inline constexpr std::size_t kMaxJsonBytes = 1u << 20;
/// Deepest nesting of objects and arrays accepted (real files: 4).
inline constexpr int kMaxJsonDepth = 32;

/// "" when `text` is within the limits, else the message (without the origin).
inline std::string json_limits_error(const std::string& text) {
  if (text.size() > kMaxJsonBytes) {
    return "the file has " + std::to_string(text.size()) + " bytes, at most " +
           std::to_string(kMaxJsonBytes) + " are accepted";
  }
  int depth = 0;
  bool in_string = false;
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > kMaxJsonDepth) {
        return "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels at line " +
               std::to_string(line);
      }
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return "";
}

/// Reads the `kind` file ("robot", "scenario") `path` into `text` unless it is larger than
/// kMaxJsonBytes (also from a pipe: at most kMaxJsonBytes + 1 bytes are read); "" on success,
/// else the message, starting with the path.
inline std::string read_json_file(const std::string& path, const char* kind, std::string& text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return path + ": cannot open the " + kind + " file for reading";
  text.clear();
  char buf[65536];
  while (in) {
    in.read(buf, sizeof buf);
    const std::streamsize got = in.gcount();
    if (got <= 0) break;
    text.append(buf, static_cast<std::size_t>(got));
    if (text.size() > kMaxJsonBytes) {
      return path + ": the file is larger than " + std::to_string(kMaxJsonBytes) +
             " bytes, the most accepted";
    }
  }
  if (in.bad()) return path + ": read error";
  return "";
}

}  // namespace dualmotor::sim::detail
