// SPDX-License-Identifier: MIT
// ODrive ASCII protocol: byte-exact formatting, typed reply errors, garbage fuzzing against an
// independent parser, link budget against the hardware notes, and the split-phase driver over
// the fake stream (allocation-free per period).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "dualmotor/hw/fakes.hpp"
#include "dualmotor/hw/odrive_ascii.hpp"
#include "support/alloc_counter.hpp"
#include "support/random.hpp"

namespace odrive = dualmotor::hw::odrive;
using dualmotor::Tick;
using dualmotor::hw::Code;

namespace {

std::string str(const odrive::Line& l) { return std::string(l.data, l.size); }

// Independent checksum: XOR over the characters, written out as a loop over std::string.
std::string with_checksum(const std::string& body) {
  unsigned x = 0;
  for (unsigned char c : body) x ^= c;
  return body + "*" + std::to_string(x) + "\n";
}

odrive::Result parse(const std::string& s, odrive::Feedback& fb,
                     const odrive::ProtocolConfig& cfg = {}) {
  return odrive::parse_feedback(cfg, reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), fb);
}

constexpr float kTurn = 6.2831853f;

}  // namespace

TEST_CASE("odrive: commands are formatted byte for byte", "[hw][odrive]") {
  odrive::ProtocolConfig cfg;
  odrive::Line l;
  REQUIRE(odrive::format_torque(cfg, 0, 0.123f, l).ok());
  CHECK(str(l) == "c 0 0.123\n");
  REQUIRE(odrive::format_torque(cfg, 1, -1.5f, l).ok());
  CHECK(str(l) == "c 1 -1.5\n");
  REQUIRE(odrive::format_torque(cfg, 0, 0.0f, l).ok());
  CHECK(str(l) == "c 0 0\n");
  REQUIRE(odrive::format_torque(cfg, 0, -0.00001f, l).ok());
  CHECK(str(l) == "c 0 0\n");  // rounds to zero: no "-0"
  REQUIRE(odrive::format_torque(cfg, 0, 2.99996f, l).ok());
  CHECK(str(l) == "c 0 3\n");  // rounding carries into the integer part
  REQUIRE(odrive::format_torque(cfg, 0, 10.0f, l).ok());
  CHECK(str(l) == "c 0 10\n");
  REQUIRE(odrive::format_velocity(cfg, 0, kTurn, l).ok());
  CHECK(str(l) == "v 0 1\n");
  REQUIRE(odrive::format_feedback_request(cfg, 1, l).ok());
  CHECK(str(l) == "f 1\n");
  REQUIRE(odrive::format_watchdog_feed(cfg, 0, l).ok());
  CHECK(str(l) == "u 0\n");
  REQUIRE(odrive::format_clear_errors(cfg, l).ok());
  CHECK(str(l) == "sc\n");
  REQUIRE(odrive::format_read(cfg, "vbus_voltage", l).ok());
  CHECK(str(l) == "r vbus_voltage\n");
  REQUIRE(odrive::format_write(cfg, "axis0.controller.config.vel_limit", 2.5f, l).ok());
  CHECK(str(l) == "w axis0.controller.config.vel_limit 2.5\n");
  REQUIRE(odrive::format_watchdog_enable(cfg, 0, true, l).ok());
  CHECK(str(l) == "w axis0.config.enable_watchdog 1\n");
  REQUIRE(odrive::format_watchdog_timeout(cfg, 1, 0.1f, l).ok());
  CHECK(str(l) == "w axis1.config.watchdog_timeout 0.1\n");
  REQUIRE(odrive::format_requested_state(cfg, 0, odrive::kAxisStateClosedLoop, l).ok());
  CHECK(str(l) == "w axis0.requested_state 8\n");
}

TEST_CASE("odrive: checksum is the XOR of every byte before '*'", "[hw][odrive]") {
  odrive::ProtocolConfig cfg;
  cfg.checksum = true;
  odrive::Line l;
  REQUIRE(odrive::format_torque(cfg, 0, 0.5f, l).ok());
  CHECK(str(l) == with_checksum("c 0 0.5"));
  REQUIRE(odrive::format_feedback_request(cfg, 0, l).ok());
  CHECK(str(l) == with_checksum("f 0"));
  // Worked by hand: 'f'=0x66 ^ ' '=0x20 ^ '0'=0x30 = 0x76 = 118.
  CHECK(str(l) == "f 0*118\n");
  REQUIRE(odrive::format_clear_errors(cfg, l).ok());
  CHECK(str(l) == with_checksum("sc"));
}

TEST_CASE("odrive: the 0.4.x generation sends amperes and counts", "[hw][odrive]") {
  odrive::ProtocolConfig cfg;
  cfg.generation = odrive::Generation::kFw04;
  cfg.torque_constant = 0.04f;
  cfg.counts_per_turn = 8192.0f;
  odrive::Line l;
  REQUIRE(odrive::format_torque(cfg, 0, 0.4f, l).ok());
  CHECK(str(l) == "c 0 10\n");  // 0.4 N m / 0.04 N m/A
  REQUIRE(odrive::format_velocity(cfg, 0, kTurn, l).ok());
  CHECK(str(l) == "v 0 8192\n");
  odrive::Feedback fb;
  REQUIRE(parse("8192.000000 -4096.000000\r\n", fb, cfg).ok());
  CHECK(fb.position == Approx(kTurn).epsilon(1e-6));
  CHECK(fb.velocity == Approx(-kTurn / 2).epsilon(1e-6));
}

TEST_CASE("odrive: non-finite and out-of-range commands never become text", "[hw][odrive]") {
  odrive::ProtocolConfig cfg;
  odrive::Line l;
  for (float v : {NAN, INFINITY, -INFINITY, 10.5f, -1e30f}) {
    const odrive::Result r = odrive::format_torque(cfg, 0, v, l);
    CHECK(r.error == odrive::Error::kRefused);
    CHECK(r.status.code == Code::kInvalidArgument);
    CHECK(l.size == 0);
  }
  CHECK(odrive::format_velocity(cfg, 0, NAN, l).error == odrive::Error::kRefused);
  CHECK(odrive::format_write(cfg, "x", INFINITY, l).error == odrive::Error::kRefused);
  CHECK(odrive::format_write(cfg, "bad name", 1.0f, l).error == odrive::Error::kRefused);
  CHECK(odrive::format_watchdog_timeout(cfg, 0, 0.0f, l).error == odrive::Error::kRefused);
  const odrive::Result r = odrive::format_torque(cfg, 0, NAN, l);
  CHECK(std::string(r.status.message).find("nan") != std::string::npos);
}

TEST_CASE("odrive: a good f reply parses to SI units", "[hw][odrive]") {
  odrive::Feedback fb;
  const odrive::Result r = parse("0.123400 -0.567800\r\n", fb);
  REQUIRE(r.ok());
  CHECK(fb.position == Approx(0.1234 * 2 * M_PI).epsilon(1e-6));
  CHECK(fb.velocity == Approx(-0.5678 * 2 * M_PI).epsilon(1e-6));
  // 0.5.2+: an invalid estimate reads 0.000000 — a real zero, accepted as such.
  REQUIRE(parse("0.000000 0.000000\r\n", fb).ok());
  CHECK(fb.position == 0.0f);
  // With checksum.
  odrive::ProtocolConfig cs;
  cs.checksum = true;
  const std::string body = "1.500000 2.000000";
  std::string line = with_checksum(body);
  line.insert(line.size() - 1, "\r");
  REQUIRE(parse(line, fb, cs).ok());
  CHECK(fb.position == Approx(1.5 * 2 * M_PI));
}

TEST_CASE("odrive: every broken reply has its own error and never yields 0", "[hw][odrive]") {
  struct Case {
    std::string bytes;
    odrive::Error error;
  };
  const Case cases[] = {
      {"", odrive::Error::kNoReply},
      {"0.123400 0.5678", odrive::Error::kNoLineEnd},   // no line end: truncated or late
      {"0.123400\r\n", odrive::Error::kMissingField},   // truncated f: one number of two
      {"0.123400 \r\n", odrive::Error::kMissingField},  // second field empty
      {"\r\n", odrive::Error::kMissingField},           // empty line
      {"unknown command\r\n", odrive::Error::kUnknownCommand},
      {"invalid property\r\n", odrive::Error::kInvalidProperty},
      {"invalid command format\r\n", odrive::Error::kInvalidFormat},
      {"invalid motor 3\r\n", odrive::Error::kInvalidMotor},
      {"not implemented\r\n", odrive::Error::kNotImplemented},
      {"\x01"
       "0.123400 0.567800\r\n",
       odrive::Error::kGarbled},  // stray byte
      {"0.12x400 0.567800\r\n", odrive::Error::kGarbled},
      {"0.1 0.2 0.3\r\n", odrive::Error::kGarbled},                 // extra field
      {"0.1  0.2\r\n", odrive::Error::kGarbled},                    // two blanks
      {std::string("0.1 0\0.2\r\n", 10), odrive::Error::kGarbled},  // NUL
      {"nan 0.000000\r\n", odrive::Error::kNonFinite},
      {"0.000000 -inf\r\n", odrive::Error::kNonFinite},
      {"1e39 0.000000\r\n", odrive::Error::kOutOfRange},
      {"2000.000000 0.000000\r\n", odrive::Error::kOutOfRange},  // beyond max_abs_position
      {std::string(80, '1') + "\r\n", odrive::Error::kOverlong},
      {std::string(80, '1'), odrive::Error::kOverlong},
      {"0.1 0.2\r\nextra", odrive::Error::kGarbled},
  };
  for (const Case& c : cases) {
    odrive::Feedback fb;
    fb.position = 42.0f;  // sentinel: must stay untouched
    fb.velocity = 42.0f;
    const odrive::Result r = parse(c.bytes, fb);
    INFO("reply \"" << c.bytes << "\" -> " << odrive::to_string(r.error) << ": "
                    << r.status.message);
    CHECK(r.error == c.error);
    CHECK_FALSE(r.status.ok());
    CHECK(fb.position == 42.0f);
    CHECK(fb.velocity == 42.0f);
    CHECK(std::strlen(r.status.message) < dualmotor::hw::Status::kMessageSize);
  }
}

TEST_CASE("odrive: error messages quote the offending bytes, escaped", "[hw][odrive]") {
  odrive::Feedback fb;
  odrive::Result r = parse("\x01nan\r\n", fb);
  CHECK(std::string(r.status.message).find("\"\\x01nan\\r\\n\"") != std::string::npos);
  r = parse(std::string(200, 'z'), fb);  // long garbage is cut with "..."
  CHECK(std::string(r.status.message).find("...") != std::string::npos);
  r = parse("unknown command\r\n", fb);
  CHECK(std::string(r.status.message).find("unknown command") != std::string::npos);
}

TEST_CASE("odrive: reply checksums are checked", "[hw][odrive]") {
  odrive::ProtocolConfig cs;
  cs.checksum = true;
  odrive::Feedback fb;
  CHECK(parse("1.000000 2.000000\r\n", fb, cs).error == odrive::Error::kBadChecksum);
  CHECK(parse("1.000000 2.000000*1\r\n", fb, cs).error == odrive::Error::kBadChecksum);
  CHECK(parse("1.000000 2.000000*\r\n", fb, cs).error == odrive::Error::kBadChecksum);
  CHECK(parse(with_checksum("unknown command"), fb, cs).error == odrive::Error::kUnknownCommand);
}

TEST_CASE("odrive: property replies and the 9-character cut", "[hw][odrive]") {
  odrive::ProtocolConfig cfg;
  float v = 0.0f;
  bool cut = false;
  const std::string a = "24.123456\r\n";
  REQUIRE(
      odrive::parse_property(cfg, reinterpret_cast<const std::uint8_t*>(a.data()), a.size(), v, cut)
          .ok());
  CHECK(v == Approx(24.123456f));
  CHECK(cut);
  const std::string b = "1\r\n";
  REQUIRE(
      odrive::parse_property(cfg, reinterpret_cast<const std::uint8_t*>(b.data()), b.size(), v, cut)
          .ok());
  CHECK(v == 1.0f);
  CHECK_FALSE(cut);
  const std::string c = "invalid property\r\n";
  CHECK(
      odrive::parse_property(cfg, reinterpret_cast<const std::uint8_t*>(c.data()), c.size(), v, cut)
          .error == odrive::Error::kInvalidProperty);
}

TEST_CASE("odrive: strict float parser agrees with strtof on numbers", "[hw][odrive][ascii]") {
  namespace ascii = dualmotor::hw::ascii;
  struct Case {
    const char* text;
    ascii::ParseCode code;
  };
  const Case cases[] = {{"0", ascii::ParseCode::kOk},
                        {"-0.5", ascii::ParseCode::kOk},
                        {"+3.25", ascii::ParseCode::kOk},
                        {".5", ascii::ParseCode::kOk},
                        {"5.", ascii::ParseCode::kOk},
                        {"1e3", ascii::ParseCode::kOk},
                        {"1.5E-3", ascii::ParseCode::kOk},
                        {"3.4e38", ascii::ParseCode::kOk},
                        {"", ascii::ParseCode::kEmpty},
                        {".", ascii::ParseCode::kGarbled},
                        {"-", ascii::ParseCode::kGarbled},
                        {"1e", ascii::ParseCode::kGarbled},
                        {"1.2.3", ascii::ParseCode::kGarbled},
                        {" 1", ascii::ParseCode::kGarbled},
                        {"0x10", ascii::ParseCode::kGarbled},
                        {"1e39", ascii::ParseCode::kOutOfRange},
                        {"-1e39", ascii::ParseCode::kOutOfRange},
                        {"3.5e38", ascii::ParseCode::kOutOfRange},
                        {"1e-50", ascii::ParseCode::kOutOfRange},
                        {"nan", ascii::ParseCode::kNonFinite},
                        {"-NaN", ascii::ParseCode::kNonFinite},
                        {"inf", ascii::ParseCode::kNonFinite},
                        {"Infinity", ascii::ParseCode::kNonFinite}};
  for (const Case& c : cases) {
    float v = 42.0f;
    INFO(c.text);
    CHECK(ascii::parse_float(c.text, std::strlen(c.text), v) == c.code);
    if (c.code == ascii::ParseCode::kOk) {
      CHECK(v == Approx(std::strtof(c.text, nullptr)).epsilon(1e-6));
    } else {
      CHECK(v == 42.0f);
    }
  }
}

TEST_CASE("odrive: seeded garbage into the parsers never yields a silent value",
          "[hw][odrive][fuzz]") {
  namespace ascii = dualmotor::hw::ascii;
  dualmotor::test::Rng rng(7301u);
  const int n = dualmotor::test::random_cases(20000);
  const char alphabet[] = "0123456789 .-+eEnaif\r\n*x\x01";
  int accepted = 0;
  odrive::ProtocolConfig cfg;
  cfg.max_abs_position = 1e30f;
  cfg.max_abs_velocity = 1e30f;
  for (int i = 0; i < n; ++i) {
    std::string s;
    const int kind = rng.integer(0, 2);
    if (kind == 0) {  // random bytes from a number-heavy alphabet
      const int len = rng.integer(0, 40);
      for (int k = 0; k < len; ++k)
        s += alphabet[rng.integer(0, static_cast<int>(sizeof alphabet) - 2)];
    } else if (kind == 1) {  // a valid reply with one to three mutations
      s = std::to_string(rng.uniform(-900, 900)) + " " + std::to_string(rng.uniform(-90, 90)) +
          "\r\n";
      for (int m = rng.integer(0, 3); m > 0; --m) {
        const int at = rng.integer(0, static_cast<int>(s.size()) - 1);
        s[static_cast<std::size_t>(at)] =
            rng.integer(0, 1) == 0
                ? static_cast<char>(rng.integer(0, 255))
                : alphabet[rng.integer(0, static_cast<int>(sizeof alphabet) - 2)];
      }
    } else {  // fully random bytes
      const int len = rng.integer(0, 70);
      for (int k = 0; k < len; ++k) s += static_cast<char>(rng.integer(0, 255));
    }
    odrive::Feedback fb;
    fb.position = 42.0f;
    const odrive::Result r = parse(s, fb, cfg);
    if (!r.ok()) {
      REQUIRE(fb.position == 42.0f);
      REQUIRE(!r.status.ok());
      continue;
    }
    ++accepted;
    // Independent reference: strtof must consume each field entirely and agree.
    REQUIRE(s.size() >= 2);
    const std::string content = s.substr(0, s.find_first_of("\r\n"));
    const std::size_t sp = content.find(' ');
    REQUIRE(sp != std::string::npos);
    const std::string f1 = content.substr(0, sp), f2 = content.substr(sp + 1);
    char* end = nullptr;
    const float p = std::strtof(f1.c_str(), &end);
    REQUIRE(*end == '\0');
    const float v = std::strtof(f2.c_str(), &end);
    REQUIRE(*end == '\0');
    REQUIRE(std::isfinite(p));
    REQUIRE(std::isfinite(v));
    REQUIRE(fb.position / kTurn == Approx(p).epsilon(1e-5).margin(1e-30));
    REQUIRE(fb.velocity / kTurn == Approx(v).epsilon(1e-5).margin(1e-30));
  }
  CHECK(accepted > n / 10);  // the mutations leave many valid replies: the oracle is exercised
  // The bare float parser, same property.
  for (int i = 0; i < n; ++i) {
    std::string s;
    const int len = rng.integer(0, 12);
    for (int k = 0; k < len; ++k)
      s += alphabet[rng.integer(0, static_cast<int>(sizeof alphabet) - 2)];
    float v = 42.0f;
    if (ascii::parse_float(s.data(), s.size(), v) != ascii::ParseCode::kOk) {
      REQUIRE(v == 42.0f);
      continue;
    }
    char* end = nullptr;
    const float ref = std::strtof(s.c_str(), &end);
    INFO("'" << s << "'");
    REQUIRE(*end == '\0');
    REQUIRE(v == Approx(ref).epsilon(1e-6));
  }
}

TEST_CASE("odrive: number formatter round-trips through strtof", "[hw][odrive][ascii]") {
  namespace ascii = dualmotor::hw::ascii;
  dualmotor::test::Rng rng(99u);
  for (int i = 0; i < dualmotor::test::random_cases(5000); ++i) {
    const float v = static_cast<float>(rng.uniform(-1000, 1000));
    const int d = rng.integer(0, 6);
    char buf[32];
    const std::size_t n = ascii::format_fixed(buf, sizeof buf, v, d);
    REQUIRE(n > 0);
    const std::string s(buf, n);
    INFO(v << " " << d << " -> " << s);
    REQUIRE(std::fabs(std::strtod(s.c_str(), nullptr) - v) <=
            0.5 * std::pow(10.0, -d) + 1e-4 * std::fabs(v) * 1e-2);
  }
  char buf[4];
  CHECK(ascii::format_fixed(buf, sizeof buf, 12345.0f, 0) == 0);  // does not fit: refused
  CHECK(ascii::format_int(buf, sizeof buf, -123) == 4);
  CHECK(std::string(buf, 4) == "-123");
}

TEST_CASE("odrive: link budget matches the hardware notes", "[hw][odrive][budget]") {
  CHECK(odrive::bytes_per_period(115200, 4000) == 46);
  // "c 0 0.123\n" + "f 0\n" = 14 B in 1.22 ms; a 19 B reply 1.65 ms, 25 B 2.17 ms.
  odrive::ProtocolConfig cfg;
  odrive::Line c, f;
  REQUIRE(odrive::format_torque(cfg, 0, 0.123f, c).ok());
  REQUIRE(odrive::format_feedback_request(cfg, 0, f).ok());
  CHECK(c.size + f.size == 14);
  CHECK(odrive::byte_time(14, 115200) == 1216);
  CHECK(odrive::byte_time(19, 115200) == 1650);
  CHECK(odrive::byte_time(25, 115200) == 2171);
  CHECK(std::string("0.123400 0.567800\r\n").size() == 19);

  odrive::LinkBudgetInput in;
  odrive::LinkBudget b;
  in.explicit_feed = false;
  const dualmotor::hw::Status one = odrive::check_link_budget(in, b);
  INFO(one.message);
  CHECK(one.ok());
  CHECK(b.capacity == 46);
  CHECK(b.tx_bytes == 17);  // "c 0 -10.0000\n" + "f 0\n"
  CHECK(b.rx_bytes == 24);  // "-955.xxxxxx -95.xxxxxx\r\n": 11 + 1 + 10 + 2
  CHECK(b.fits);
  in.explicit_feed = true;
  CHECK(odrive::check_link_budget(in, b).ok());
  CHECK(b.tx_bytes == 21);
  CHECK(b.round_trip <= 4000);

  in.axis_count = 2;  // two axes fill the period
  const dualmotor::hw::Status two = odrive::check_link_budget(in, b);
  CHECK_FALSE(two.ok());
  CHECK_FALSE(b.fits);
  const std::string msg = two.message;
  INFO(msg);
  CHECK(msg.find("115200") != std::string::npos);
  CHECK(msg.find("capacity 46 B") != std::string::npos);
  CHECK(msg.find("rx 48 B") != std::string::npos);

  in.baud = 460800;  // four times faster: both axes fit
  CHECK(odrive::check_link_budget(in, b).ok());
  CHECK(b.capacity == 184);

  in.baud = 115200;  // checksums cost 4 B per line: the worst-case round trip no longer fits
  in.axis_count = 1;
  in.protocol.checksum = true;
  CHECK_FALSE(odrive::check_link_budget(in, b).ok());
  CHECK(b.tx_bytes == 21 + 12);
  CHECK(b.rx_bytes == 28);
  CHECK(b.round_trip == odrive::byte_time(25, 115200) + 200 + odrive::byte_time(28, 115200));
  in.baud = 230400;
  CHECK(odrive::check_link_budget(in, b).ok());
}

TEST_CASE("odrive: watchdog must outlast comm-loss detection plus braking", "[hw][odrive]") {
  odrive::WatchdogTiming t;
  t.watchdog_timeout = 0.1f;
  t.control_period = 4000;
  t.periods_to_detect = 2;
  t.brake_command_latency = 20000;
  t.brake_engage_time = 30000;
  t.margin = 10000;
  CHECK(odrive::check_watchdog_ordering(t).ok());  // 12 + 20 + 30 + 10 = 72 ms < 100 ms
  t.watchdog_timeout = 0.05f;
  const dualmotor::hw::Status s = odrive::check_watchdog_ordering(t);
  CHECK_FALSE(s.ok());
  CHECK(std::string(s.message).find("72000 us") != std::string::npos);
  CHECK(std::string(s.message).find("50000 us") != std::string::npos);
  t.watchdog_timeout = NAN;
  CHECK_FALSE(odrive::check_watchdog_ordering(t).ok());
}

namespace {

struct DriverRig {
  dualmotor::ManualClock clock{0};
  dualmotor::hw::FakeByteStream stream{clock};
  odrive::OdriveAsciiDriver driver{stream};
  odrive::OdriveAsciiDriver::Config cfg;

  explicit DriverRig(std::uint32_t axes = 1, bool checksum = false) {
    cfg.axis_count = axes;
    cfg.protocol.checksum = checksum;
    if (axes == 2 || checksum) cfg.baud = 460800;
    REQUIRE(driver.configure(cfg).ok());
    REQUIRE(driver.open().ok());
  }
  std::string tx() {
    std::string s(reinterpret_cast<const char*>(stream.tx_data()), stream.tx_size());
    stream.clear_tx();
    return s;
  }
};

}  // namespace

TEST_CASE("odrive driver: split phase sends then reads next period", "[hw][odrive][driver]") {
  DriverRig rig;
  REQUIRE(rig.driver.send({{0.25f, 0.0f}}, 0, 1000).ok());
  CHECK(rig.tx() == "c 0 0.25\nf 0\nu 0\n");
  rig.stream.inject("0.500000 -1.000000\r\n", 2500);
  rig.clock.sleep_until(4000);
  const odrive::Result r = rig.driver.receive(4000);
  INFO(r.status.message);
  REQUIRE(r.ok());
  const odrive::AxisState& a = rig.driver.axis(0);
  CHECK(a.fresh);
  CHECK(a.feedback.position == Approx(0.5f * kTurn));
  CHECK(a.feedback.velocity == Approx(-kTurn));
  CHECK(a.stamp == odrive::byte_time(13, 115200));  // after "c 0 0.25\nf 0\n" left
  CHECK(a.consecutive_errors == 0);
}

TEST_CASE("odrive driver: one missing reply is retried, the second is an error",
          "[hw][odrive][driver]") {
  DriverRig rig(1, true);
  REQUIRE(rig.driver.send({{0.1f, 0.0f}}, 0, 1000).ok());
  CHECK(rig.tx() == with_checksum("c 0 0.1") + with_checksum("f 0") + with_checksum("u 0"));
  std::string good = with_checksum("0.100000 0.200000");
  good.insert(good.size() - 1, "\r");
  rig.stream.inject(good.c_str());
  REQUIRE(rig.driver.receive(4000).ok());
  const float held = rig.driver.axis(0).feedback.position;
  // The device drops the next line (bad checksum on the wire): nothing comes back.
  REQUIRE(rig.driver.send({{0.1f, 0.0f}}, 4000, 5000).ok());
  odrive::Result r = rig.driver.receive(8000);
  CHECK(r.ok());  // tolerated once
  CHECK_FALSE(rig.driver.axis(0).fresh);
  CHECK(rig.driver.axis(0).retries == 1);
  CHECK(rig.driver.axis(0).feedback.position == held);
  CHECK_FALSE(rig.driver.comm_fault());
  REQUIRE(rig.driver.send({{0.1f, 0.0f}}, 8000, 9000).ok());
  r = rig.driver.receive(12000);
  CHECK(r.error == odrive::Error::kNoReply);
  CHECK(rig.driver.comm_fault());
  CHECK(rig.driver.axis(0).consecutive_errors == 2);
  // Recovery on the next good reply.
  REQUIRE(rig.driver.send({{0.1f, 0.0f}}, 12000, 13000).ok());
  rig.stream.inject(good.c_str());
  REQUIRE(rig.driver.receive(16000).ok());
  CHECK_FALSE(rig.driver.comm_fault());
}

TEST_CASE("odrive driver: device errors and garbage are reported at once", "[hw][odrive][driver]") {
  DriverRig rig;
  REQUIRE(rig.driver.send({{0.1f, 0.0f}}, 0, 1000).ok());
  rig.stream.inject("unknown command\r\n");
  odrive::Result r = rig.driver.receive(4000);
  CHECK(r.error == odrive::Error::kUnknownCommand);
  CHECK(rig.driver.axis(0).last_error == odrive::Error::kUnknownCommand);
  REQUIRE(rig.driver.send({{0.1f, 0.0f}}, 4000, 5000).ok());
  rig.stream.inject("0.1 0.2");  // no line end by the deadline
  r = rig.driver.receive(8000);
  CHECK(r.error == odrive::Error::kNoLineEnd);
  CHECK(rig.clock.now() == 8000);  // waited until the deadline, not longer
  // A refused command sends nothing at all.
  CHECK(rig.driver.send({{NAN, 0.0f}}, 8000, 9000).error == odrive::Error::kRefused);
  CHECK(rig.tx().find("nan") == std::string::npos);
  // Transport failure is kept with its message.
  rig.stream.fail_next_write(Code::kError);
  r = rig.driver.send({{0.0f, 0.0f}}, 8000, 9000);
  CHECK(r.error == odrive::Error::kTransport);
  CHECK(std::string(r.status.message).find("injected") != std::string::npos);
}

TEST_CASE("odrive driver: two axes, replies in request order", "[hw][odrive][driver]") {
  DriverRig rig(2);
  REQUIRE(rig.driver.send({{0.5f, -0.5f}}, 0, 1000).ok());
  CHECK(rig.tx() == "c 0 0.5\nf 0\nu 0\nc 1 -0.5\nf 1\nu 1\n");
  rig.stream.inject("1.000000 0.000000\r\n2.000000 0.000000\r\n");
  REQUIRE(rig.driver.receive(4000).ok());
  CHECK(rig.driver.axis(0).feedback.position == Approx(kTurn));
  CHECK(rig.driver.axis(1).feedback.position == Approx(2 * kTurn));
  REQUIRE(rig.driver.send({{0.5f, -0.5f}}, 4000, 5000).ok());
  rig.stream.inject("1.000000 0.000000\r\nnan 0.000000\r\n");
  const odrive::Result r = rig.driver.receive(8000);
  CHECK(r.error == odrive::Error::kNonFinite);
  CHECK(rig.driver.axis(0).fresh);
  CHECK_FALSE(rig.driver.axis(1).fresh);
  CHECK(rig.driver.axis(1).feedback.position == Approx(2 * kTurn));  // held, not 0
}

TEST_CASE("odrive driver: configuration refuses what does not fit", "[hw][odrive][driver]") {
  dualmotor::hw::FakeByteStream s;
  odrive::OdriveAsciiDriver d(s);
  odrive::OdriveAsciiDriver::Config cfg;
  cfg.axis_count = 2;  // 115200 baud, 4 ms: two axes do not fit
  const dualmotor::hw::Status st = d.configure(cfg);
  CHECK(st.code == Code::kInvalidArgument);
  CHECK(std::string(st.message).find("link budget") != std::string::npos);
  CHECK(d.open().code == Code::kNotOpen);
  cfg.axis_count = 3;
  CHECK_FALSE(d.configure(cfg).ok());
}

TEST_CASE("odrive driver: per-period calls do not allocate", "[hw][odrive][driver][alloc]") {
  DriverRig rig;
  std::size_t allocs = 0;
  for (int k = 0; k < 200; ++k) {
    const Tick t = k * 4000;
    rig.stream.clear_tx();
    rig.stream.inject("0.250000 1.000000\r\n");
    const bool ok = dualmotor::test::counted(allocs, [&] {
      return rig.driver.step({{0.01f * static_cast<float>(k % 50), 0.0f}}, t, t, t + 1000).ok();
    });
    REQUIRE(ok);
  }
  CHECK(allocs == 0);
}

TEST_CASE("odrive driver: transactions retry a missing reply once", "[hw][odrive][driver]") {
  DriverRig rig;
  float v = 0.0f;
  bool cut = false;
  // No reply at all: two attempts, then kNoReply at start + 2 * timeout.
  odrive::Result r = rig.driver.read_property("vbus_voltage", 0, 10000, v, cut);
  CHECK(r.error == odrive::Error::kNoReply);
  CHECK(rig.tx() == "r vbus_voltage\nr vbus_voltage\n");
  CHECK(rig.clock.now() == 20000);
  // A reply to the second attempt.
  rig.stream.inject("24.00000\r\n", 35000);
  r = rig.driver.read_property("vbus_voltage", 20000, 10000, v, cut);
  INFO(r.status.message);
  REQUIRE(r.ok());
  CHECK(v == 24.0f);
  // w: silence is success, an error line is not.
  CHECK(rig.driver.write_property("axis0.config.watchdog_timeout", 0.1f, 40000, 5000).ok());
  rig.stream.inject("invalid property\r\n", 46000);
  CHECK(rig.driver.write_property("axis0.nope", 1.0f, 45000, 5000).error ==
        odrive::Error::kInvalidProperty);
}
