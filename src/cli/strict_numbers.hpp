// SPDX-License-Identifier: MIT
#pragma once
// Class-wide checks of the CLI's numeric options (issue 13, "NaN through command-line
// options"). CLI11 converts "nan" to a double that every CLI::Range accepts (a NaN compares
// false with both bounds) and saturates an unsigned 64-bit value that does not fit (or wraps
// "-1" into a size_t). strict_numbers() walks every option of every subcommand and adds, by the
// option's type, a check that runs on the text before the conversion:
//  - FLOAT: a finite number (no nan, inf, or magnitude beyond the double range);
//  - INT / UINT: a decimal integer that fits 64 bits; UINT: no sign.
// Range checks of the options themselves then see only finite, exact values.
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

namespace dualmotor::cli {

/// The check of a FLOAT option's text ("" when it is a finite number).
inline std::string finite_number_error(const std::string& s) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') return "";  // not a number: CLI11's own message
  if (!std::isfinite(v) || errno == ERANGE) {
    if (errno == ERANGE && std::isfinite(v)) return "";  // underflow to ~0 is fine
    return "Value " + s + " is not a finite number";
  }
  return "";
}

/// The check of an INT/UINT option's text ("" when it fits 64 bits; UINT: no sign).
inline std::string integer_error(const std::string& s, bool is_unsigned) {
  std::size_t i = 0;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
    if (is_unsigned && s[0] == '-') return "Value " + s + " must not be negative";
    i = 1;
  }
  if (i >= s.size()) return "";  // not a number: CLI11's own message
  for (std::size_t k = i; k < s.size(); ++k) {
    if (s[k] < '0' || s[k] > '9') return "";  // not a decimal integer: CLI11's own message
  }
  errno = 0;
  if (is_unsigned) {
    (void)std::strtoull(s.c_str(), nullptr, 10);
  } else {
    (void)std::strtoll(s.c_str(), nullptr, 10);
  }
  if (errno == ERANGE) return "Value " + s + " does not fit a 64-bit integer";
  return "";
}

/// Adds the checks to every numeric option of `app` and of its subcommands (recursively).
inline void strict_numbers(CLI::App& app) {
  for (CLI::Option* o : app.get_options()) {
    // The type name starts with the option's type ("FLOAT", "UINT:NONNEGATIVE", ...).
    const std::string t = o->get_type_name();
    auto is = [&t](const char* k) {
      const std::string key = k;
      return t.compare(0, key.size(), key) == 0 &&
             (t.size() == key.size() || t[key.size()] == ':' || t[key.size()] == ' ');
    };
    if (is("FLOAT")) {
      o->check(CLI::Validator(finite_number_error, "", "FINITE"));
    } else if (is("INT") || is("UINT")) {
      const bool u = is("UINT");
      o->check(CLI::Validator([u](std::string& s) { return integer_error(s, u); }, "", "INT64"));
    }
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) strict_numbers(*sub);
}

}  // namespace dualmotor::cli
