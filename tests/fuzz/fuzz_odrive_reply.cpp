// SPDX-License-Identifier: MIT
// libFuzzer harness: ODrive ASCII replies (include/dualmotor/hw/odrive_ascii.hpp, ascii.hpp).
// The first byte picks the protocol options (firmware generation, checksum); the rest is one
// raw reply. Invariants: a parse either fails with a typed error and a message, or yields
// finite values within the configured limits; parse_float agrees with strtod (an independent
// decimal parser) to float precision on every number it accepts, and refuses only what the
// strict grammar, the float range or non-finite spellings exclude.
#include <cmath>
#include <cstdlib>
#include <string>

#include "dualmotor/hw/odrive_ascii.hpp"
#include "fuzz_common.hpp"

namespace odrive = dualmotor::hw::odrive;
namespace ascii = dualmotor::hw::ascii;
using dualmotor::fuzz::require;

namespace {

// The strict grammar `[+-] digits [. digits] [(e|E) [+-] digits]`, at least one mantissa digit.
bool strict_number(const char* s, std::size_t n) {
  std::size_t i = 0;
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < n && s[i] >= '0' && s[i] <= '9') ++i, ++digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t ed = 0;
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i, ++ed;
    if (ed == 0) return false;
  }
  return i == n;
}

void check_parse_float(const char* s, std::size_t n) {
  float v = 0.0f;
  const ascii::ParseCode c = ascii::parse_float(s, n, v);
  if (c == ascii::ParseCode::kOk) {
    require(std::isfinite(v), "parse_float: kOk only for finite values");
    require(strict_number(s, n), "parse_float: kOk only for the strict grammar");
    const std::string z(s, n);
    const double ref = std::strtod(z.c_str(), nullptr);
    // Float precision: 2^-24 relative is half an ulp; the parser promises a few ulp. Below
    // the smallest normal float the parser refuses, so `ref` is a normal float or zero here.
    const double tol = 4.0 * std::ldexp(std::fabs(ref), -23);
    require(std::fabs(static_cast<double>(v) - ref) <= tol, "parse_float: agrees with strtod");
  } else if (c == ascii::ParseCode::kOutOfRange) {
    require(strict_number(s, n), "parse_float: out-of-range only for a number");
    const std::string z(s, n);
    const double ref = std::fabs(std::strtod(z.c_str(), nullptr));
    // Beyond the float range, or a non-zero value below the smallest normal float (with a
    // little room at both edges for the parser's float arithmetic).
    require(ref > 3.0e38 || (ref < 1.2e-38 && ref != 0.0) || ref == 0.0,
            "parse_float: out-of-range only near or beyond the float range");
  } else if (c == ascii::ParseCode::kGarbled) {
    // Anything the grammar accepts that is not too long must parse (or be out of range).
    require(!strict_number(s, n), "parse_float: a strict number is never garbled");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  odrive::ProtocolConfig cfg;
  const std::uint8_t opt = data[0];
  cfg.generation = (opt & 1u) != 0u ? odrive::Generation::kFw04 : odrive::Generation::kFw05;
  cfg.checksum = (opt & 2u) != 0u;
  require(cfg.validate().ok(), "the harness's protocol config is valid");
  const std::uint8_t* p = data + 1;
  const std::size_t n = size - 1;

  odrive::Feedback fb;
  fb.position = 12345.0f;
  fb.velocity = -777.0f;
  const odrive::Result r = odrive::parse_feedback(cfg, p, n, fb);
  if (r.ok()) {
    require(std::isfinite(fb.position) && std::isfinite(fb.velocity), "feedback finite");
    require(std::fabs(fb.position) <= cfg.max_abs_position, "position within max_abs_position");
    require(std::fabs(fb.velocity) <= cfg.max_abs_velocity, "velocity within max_abs_velocity");
  } else {
    require(r.error != odrive::Error::kNone, "a failure has a typed error");
    require(fb.position == 12345.0f && fb.velocity == -777.0f, "a failure leaves the output");
    require(r.status.message[0] != '\0', "a failure has a message");
  }

  float value = 99.0f;
  bool cut = false;
  const odrive::Result rp = odrive::parse_property(cfg, p, n, value, cut);
  if (rp.ok()) {
    require(std::isfinite(value), "property finite");
  } else {
    require(value == 99.0f, "a failed property parse leaves the output");
  }

  check_parse_float(reinterpret_cast<const char*>(p), n);
  std::uint32_t u = 0;
  if (ascii::parse_uint(reinterpret_cast<const char*>(p), n, u)) {
    require(n > 0 && n <= 9, "parse_uint: 1 to 9 digits");
    const std::string z(reinterpret_cast<const char*>(p), n);
    require(std::strtoull(z.c_str(), nullptr, 10) == u, "parse_uint agrees with strtoull");
  }
  return 0;
}
