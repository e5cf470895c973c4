// SPDX-License-Identifier: MIT
// The ODrive emulator byte for byte, and the driver against it end to end: over the fake
// stream (deterministic time, fault injection) and over a real pseudo-terminal.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "dualmotor/hw/fakes.hpp"
#include "dualmotor/hw/odrive_ascii.hpp"
#include "dualmotor/platform/linux/monotonic_clock.hpp"
#include "dualmotor/platform/linux/posix_serial.hpp"
#include "dualmotor/platform/linux/pty.hpp"
#include "virtual/odrive_emulator.hpp"

namespace hw = dualmotor::hw;
namespace odrive = dualmotor::hw::odrive;
using dualmotor::Tick;
using hw::emu::OdriveEmulator;

namespace {

constexpr double kTwoPi = 6.283185307179586;

// Sends `in` at `now` and returns everything due by `now`.
std::string talk(OdriveEmulator& e, const std::string& in, Tick now = 0) {
  e.receive(reinterpret_cast<const std::uint8_t*>(in.data()), in.size(), now);
  std::uint8_t buf[4096];
  const std::size_t n = e.transmit(buf, sizeof buf, now);
  return std::string(reinterpret_cast<const char*>(buf), n);
}

std::string cs(const std::string& body) {
  unsigned x = 0;
  for (unsigned char c : body) x ^= c;
  return body + "*" + std::to_string(x);
}

}  // namespace

TEST_CASE("emulator: replies like the 0.5.x firmware", "[hw][emulator]") {
  OdriveEmulator e;
  e.axis(0).physics.position = 1.5 * kTwoPi;
  e.axis(0).physics.velocity = -0.25 * kTwoPi;
  CHECK(talk(e, "f 0\n") == "1.500000 -0.250000\r\n");
  CHECK(talk(e, "f 1\r") == "0.000000 0.000000\r\n");
  CHECK(talk(e, "f 0!") == "1.500000 -0.250000\r\n");
  CHECK(talk(e, "c 0 0.75\n").empty());  // no reply on success
  CHECK(e.axis(0).input_torque == Approx(0.75));
  CHECK(e.axis(0).output_torque() == Approx(0.75));
  CHECK(talk(e, "c 0 0.5 ; a comment\n").empty());
  CHECK(e.axis(0).input_torque == Approx(0.5));
  CHECK(talk(e, "; only a comment\n").empty());
  CHECK(talk(e, "\n\r\n").empty());
  CHECK(talk(e, "xyz\n") == "unknown command\r\n");
  CHECK(talk(e, "c 5 1\n") == "invalid motor 5\r\n");
  CHECK(talk(e, "c 0\n") == "invalid command format\r\n");
  CHECK(talk(e, "c x 1\n") == "invalid command format\r\n");
  CHECK(talk(e, "r axis0.nope\n") == "invalid property\r\n");
  CHECK(talk(e, "r vbus_voltage\n") == "24.000000\r\n");
  CHECK(talk(e, "w axis0.motor.config.torque_constant 0.0827\n").empty());
  CHECK(talk(e, "r axis0.motor.config.torque_constant\n") == "0.082700\r\n");
  e.axis(0).physics.position = 12345.678901 * kTwoPi;
  CHECK(talk(e, "r axis0.encoder.pos_estimate\n") == "12345.678\r\n");  // cut to 9 chars
  CHECK(talk(e, "w axis0.nope 1\n") == "invalid property\r\n");
  CHECK(talk(e, "sx\n") == "unknown command\r\n");
}

TEST_CASE("emulator: checksums, dropped and over-long lines", "[hw][emulator]") {
  OdriveEmulator e;
  CHECK(talk(e, cs("f 0") + "\n") == cs("0.000000 0.000000") + "\r\n");
  CHECK(talk(e, "f 0*1\n").empty());  // wrong checksum: silently dropped
  CHECK(talk(e, "f 0*\n").empty());   // unreadable checksum: dropped
  CHECK(e.lines_dropped() == 2);
  CHECK(talk(e, cs("c 0 0.25") + "\n").empty());
  CHECK(e.axis(0).input_torque == Approx(0.25));
  // Over-long: the buffer resets at 256 characters and the rest up to the line end is lost;
  // the following line works again (unverified detail of the firmware, see docs).
  const std::string longline(300, 'c');
  CHECK(talk(e, longline + "\nf 0\n") == "0.000000 0.000000\r\n");
  // Injected drop (as if the wire had corrupted the checksum).
  e.drop_next_lines(1);
  CHECK(talk(e, "f 0\nf 0\n") == "0.000000 0.000000\r\n");
  e.set_corrupt_reply_checksum(true);
  CHECK(talk(e, cs("f 0") + "\n") != cs("0.000000 0.000000") + "\r\n");
}

TEST_CASE("emulator: watchdog disarms the axis, sc and state 8 recover", "[hw][emulator]") {
  OdriveEmulator e;
  talk(e, "w axis0.config.watchdog_timeout 0.1\nw axis0.config.enable_watchdog 1\n", 0);
  CHECK(talk(e, "r axis0.config.enable_watchdog\n", 0) == "1\r\n");
  talk(e, "c 0 1.0\n", 0);
  e.update(90000);
  CHECK(e.axis(0).armed());
  talk(e, "f 0\n", 95000);  // f does NOT feed
  talk(e, "u 0\n", 99000);  // u does
  e.update(190000);
  CHECK(e.axis(0).armed());
  e.update(199000);  // exactly the timeout after the last feed: still armed
  CHECK(e.axis(0).armed());
  e.update(199001);
  CHECK_FALSE(e.axis(0).armed());
  CHECK(e.axis(0).error == odrive::kAxisErrorWatchdogExpired);
  CHECK(e.axis(0).output_torque() == 0.0);  // freewheels: the brake must hold
  CHECK(talk(e, "r axis0.error\n", 200002) == "2048\r\n");
  talk(e, "w axis0.requested_state 8\n", 200003);
  CHECK_FALSE(e.axis(0).armed());  // refused while the error is set
  talk(e, "sc\nw axis0.requested_state 8\n", 200004);
  CHECK(e.axis(0).armed());
  CHECK(e.axis(0).error == 0u);
  // A NaN set-point disarms (ERROR_MODULATION_IS_NAN, inferred).
  talk(e, "c 0 nan\n", 200005);
  CHECK_FALSE(e.axis(0).armed());
  CHECK(e.axis(0).output_torque() == 0.0);
}

namespace {

// Driver <-> emulator over the fake stream, one 4 ms period per call.
struct Loop {
  dualmotor::ManualClock clock{0};
  hw::FakeByteStream stream{clock};
  odrive::OdriveAsciiDriver driver{stream};
  OdriveEmulator emu;
  odrive::OdriveAsciiDriver::Config cfg;

  explicit Loop(bool checksum = false, std::uint32_t baud = 0) {
    cfg.protocol.checksum = checksum;
    if (checksum) cfg.baud = 460800;
    if (baud != 0) cfg.baud = baud;
    REQUIRE(driver.configure(cfg).ok());
    REQUIRE(driver.open().ok());
  }
  // Moves the bytes the driver wrote to the emulator and the replies back, with the UART's
  // byte time as the reply's arrival.
  void wire() {
    const Tick now = clock.now();
    emu.receive(stream.tx_data(), stream.tx_size(), now);
    const Tick arrive =
        now + odrive::byte_time(static_cast<std::uint32_t>(stream.tx_size()), cfg.baud);
    stream.clear_tx();
    std::uint8_t buf[512];
    // Replies due at any time up to the next period (reply_delay may push them later).
    const std::size_t n = emu.transmit(buf, sizeof buf, now);
    if (n > 0)
      stream.inject(buf, n, arrive + odrive::byte_time(static_cast<std::uint32_t>(n), cfg.baud));
  }
  odrive::Result period(float torque) {
    const Tick t = clock.now();
    odrive::Result r = driver.step({{torque, 0.0f}}, t, t, t + 1000);
    wire();
    clock.sleep_until(t + 4000);
    return r;
  }
};

}  // namespace

TEST_CASE("driver + emulator over the fake stream", "[hw][emulator][e2e]") {
  Loop l;
  for (int k = 0; k < 100; ++k) {
    l.emu.axis(0).physics.position = 0.01 * k;
    l.emu.axis(0).physics.velocity = 2.5;
    const float torque = 0.002f * static_cast<float>(k);
    const odrive::Result r = l.period(torque);
    INFO(k << ": " << r.status.message);
    REQUIRE(r.ok());
    CHECK(l.emu.axis(0).input_torque == Approx(torque).margin(1e-4));
    if (k > 0) {
      REQUIRE(l.driver.axis(0).fresh);
      // The reply to period k-1's request (split phase): 6 decimals in turns.
      CHECK(l.driver.axis(0).feedback.position == Approx(0.01 * (k - 1)).margin(1e-5));
      CHECK(l.driver.axis(0).feedback.velocity == Approx(2.5).margin(1e-5));
    }
  }
  CHECK(l.emu.lines_dropped() == 0);
}

TEST_CASE("driver + emulator: injected faults give typed errors", "[hw][emulator][e2e]") {
  SECTION("unplugged: one period tolerated, then comm fault; watchdog disarms") {
    Loop l;
    l.emu.axis(0).watchdog_enabled = true;
    l.emu.axis(0).watchdog_timeout = 0.05;
    REQUIRE(l.period(0.1f).ok());
    REQUIRE(l.period(0.1f).ok());
    l.emu.set_unplugged(true);
    CHECK(l.period(0.1f).ok());  // reads the reply to the request sent before the unplug
    CHECK(l.period(0.1f).ok());  // first missing reply: tolerated (retry)
    CHECK(l.driver.axis(0).retries == 1);
    const odrive::Result r = l.period(0.1f);
    CHECK(r.error == odrive::Error::kNoReply);
    CHECK(l.driver.comm_fault());
    // Detected after 2 periods; the watchdog (50 ms) fires later: ordering holds.
    odrive::WatchdogTiming t;
    t.watchdog_timeout = 0.05f;
    t.periods_to_detect = 2;
    t.brake_command_latency = 20000;
    t.margin = 5000;
    CHECK(odrive::check_watchdog_ordering(t).ok());
    for (int k = 0; k < 15; ++k) l.period(0.1f);
    l.emu.update(l.clock.now());
    CHECK_FALSE(l.emu.axis(0).armed());
    CHECK(l.emu.axis(0).error == odrive::kAxisErrorWatchdogExpired);
  }
  SECTION("garbage bytes") {
    Loop l;
    REQUIRE(l.period(0.0f).ok());
    const std::uint8_t junk[] = {0xff, 'x', 0x00};
    l.emu.inject_garbage(junk, sizeof junk, l.clock.now());
    REQUIRE(l.period(0.0f).ok());  // the garbage goes out ahead of this period's reply
    const odrive::Result r = l.period(0.0f);
    CHECK(r.error == odrive::Error::kGarbled);
  }
  SECTION("reply later than the period") {
    Loop l;
    l.emu.set_reply_delay(10000);
    REQUIRE(l.period(0.0f).ok());
    const odrive::Result r = l.period(0.0f);  // nothing due yet: tolerated once
    CHECK(r.ok());
    CHECK(l.driver.axis(0).retries == 1);
    CHECK(l.period(0.0f).error == odrive::Error::kNoReply);
  }
  SECTION("corrupted reply checksums") {
    Loop l(true);
    REQUIRE(l.period(0.0f).ok());
    REQUIRE(l.period(0.0f).ok());
    l.emu.set_corrupt_reply_checksum(true);
    l.period(0.0f);
    CHECK(l.period(0.0f).error == odrive::Error::kBadChecksum);
  }
  SECTION("a command line dropped on the wire is retried once") {
    Loop l(true);
    REQUIRE(l.period(0.1f).ok());
    REQUIRE(l.period(0.2f).ok());
    l.emu.drop_next_lines(2);  // this period's `c` and `f` are lost
    REQUIRE(l.period(0.3f).ok());
    CHECK(l.emu.axis(0).input_torque == Approx(0.2f));  // the previous torque still applies
    CHECK(l.period(0.4f).ok());                         // the missing reply: tolerated
    CHECK(l.driver.axis(0).retries == 1);
    CHECK(l.period(0.4f).ok());
    CHECK(l.driver.axis(0).fresh);
    CHECK(l.emu.axis(0).input_torque == Approx(0.4f));
  }
  SECTION("axis error: torque no longer applied, visible via r axis0.error") {
    Loop l;
    REQUIRE(l.period(0.5f).ok());
    l.emu.inject_axis_error(0, 0x40);
    REQUIRE(l.period(0.5f).ok());
    CHECK(l.emu.axis(0).output_torque() == 0.0);
    float v = 0.0f;
    bool cut = false;
    // transact() with the emulator answering in between: script it by hand.
    std::string rep = talk(l.emu, "r axis0.error\n", l.clock.now());
    CHECK(rep == "64\r\n");
    odrive::ProtocolConfig pc;
    REQUIRE(odrive::parse_property(pc, reinterpret_cast<const std::uint8_t*>(rep.data()),
                                   rep.size(), v, cut)
                .ok());
    CHECK(v == 64.0f);
  }
}

TEST_CASE("driver + emulator over a real pseudo-terminal", "[hw][emulator][pty][e2e]") {
  dualmotor::platform::PtyPair pty;
  REQUIRE(pty.open().ok());
  dualmotor::platform::MonotonicClock clock;
  dualmotor::platform::SerialConfig sc;
  sc.path = pty.slave_path();
  sc.baud = 115200;
  dualmotor::platform::PosixSerial port(sc, clock);
  odrive::OdriveAsciiDriver driver(port);
  odrive::OdriveAsciiDriver::Config cfg;
  REQUIRE(driver.configure(cfg).ok());
  const hw::Status os = driver.open();
  INFO(os.message);
  REQUIRE(os.ok());
  OdriveEmulator emu;
  talk(emu, "w axis0.config.watchdog_timeout 0.5\nw axis0.config.enable_watchdog 1\n", clock.now());
  int fresh = 0;
  Tick next = clock.now();
  for (int k = 0; k < 50; ++k) {
    emu.axis(0).physics.position = 0.1 * k;
    const Tick t = clock.now();
    const odrive::Result r =
        driver.step({{0.01f * static_cast<float>(k), 0.0f}}, t, t + 3000, t + 1000);
    INFO(k << ": " << odrive::to_string(r.error) << " " << r.status.message);
    CHECK(r.ok());
    // The device side: give the bytes a moment to cross, then answer.
    clock.sleep_until(clock.now() + 300);
    REQUIRE(emu.pump_fd(pty.master(), clock.now()));
    if (driver.axis(0).fresh) ++fresh;
    next += 4000;
    clock.sleep_until(next);
  }
  CHECK(fresh >= 45);
  CHECK(emu.axis(0).armed());
  CHECK(emu.axis(0).input_torque == Approx(0.49).margin(1e-4));
  CHECK(driver.axis(0).feedback.position == Approx(0.1 * 48).margin(1e-5));
}

TEST_CASE("emulator: encoder frozen, feedback override, sc counted", "[hw][emulator]") {
  OdriveEmulator e;
  e.axis(0).physics.position = 2.0 * kTwoPi;
  e.axis(0).physics.velocity = 0.5 * kTwoPi;
  CHECK(talk(e, "f 0\n") == "2.000000 0.500000\r\n");
  e.freeze_encoder(0);
  e.axis(0).physics.position = 3.0 * kTwoPi;           // the motor moves on; the estimate does not
  CHECK(talk(e, "f 0\n") == "0.000000 0.000000\r\n");  // 0.5.2+: invalid estimate reads 0
  CHECK_FALSE(e.axis(0).armed());
  CHECK(talk(e, "r axis0.error\n") == "256\r\n");        // ENCODER_FAILED
  CHECK(talk(e, "r axis0.encoder.error\n") == "4\r\n");  // NO_RESPONSE
  CHECK(e.clear_errors_received() == 0);
  talk(e, "sc\n");
  CHECK(e.clear_errors_received() == 1);
  CHECK(e.axis(0).error == 0u);
  const std::string bad = "0.12";  // truncated, no line end
  e.set_feedback_override(reinterpret_cast<const std::uint8_t*>(bad.data()), bad.size());
  CHECK(talk(e, "f 0\n") == bad);
  CHECK(talk(e, "r vbus_voltage\n") == "24.000000\r\n");  // only `f` is replaced
  e.set_feedback_override(nullptr, 0);
  CHECK(talk(e, "f 0\n") == "0.000000 0.000000\r\n");
}

namespace {

// Case 12 of the fault campaign at the driver level: what the ODrive (or the wire) can send
// instead of an `f` reply, and the typed error each must give.
struct Malformed {
  const char* name;
  std::string bytes;
  odrive::Error expected;
};

std::vector<Malformed> malformed_replies() {
  return {
      {"truncated f (one field)", "0.123400\r\n", odrive::Error::kMissingField},
      {"no line end", "0.123400 0.567800", odrive::Error::kNoLineEnd},
      {"unknown command", "unknown command\r\n", odrive::Error::kUnknownCommand},
      {"stray byte",
       "0.123400 0.5678\x7f"
       "00\r\n",
       odrive::Error::kGarbled},
      {"nan", "nan 0.567800\r\n", odrive::Error::kNonFinite},
      {"1e39", "1e39 0.567800\r\n", odrive::Error::kOutOfRange},
      {"over-long line", std::string(300, '1') + "\r\n", odrive::Error::kOverlong},
      {"NUL", std::string("0.1234") + '\0' + "00 0.567800\r\n", odrive::Error::kGarbled},
  };
}

}  // namespace

TEST_CASE("driver + emulator: every malformed reply is a typed error, never 0.0",
          "[hw][emulator][e2e][fault]") {
  for (const Malformed& m : malformed_replies()) {
    INFO(m.name);
    // 921600 baud: even the 302-byte line arrives within the period (at 115200 it would take
    // 26 ms, and be a missing reply first).
    Loop l(false, 921600);
    l.emu.axis(0).physics.position = 0.75 * kTwoPi;
    l.emu.axis(0).physics.velocity = -0.5 * kTwoPi;
    REQUIRE(l.period(0.0f).ok());
    REQUIRE(l.period(0.0f).ok());  // a good reply: the feedback is known
    const odrive::Feedback good = l.driver.axis(0).feedback;
    REQUIRE(good.position == Approx(0.75 * kTwoPi).margin(1e-4));
    l.emu.set_feedback_override(reinterpret_cast<const std::uint8_t*>(m.bytes.data()),
                                m.bytes.size());
    REQUIRE(l.period(0.0f).ok());  // this period's request gets the malformed reply
    odrive::Result r = l.period(0.0f);
    // "No line end" is a missing reply the first time (tolerated once), then the error.
    if (r.ok() && m.expected == odrive::Error::kNoLineEnd) r = l.period(0.0f);
    CHECK(r.error == m.expected);
    CHECK_FALSE(l.driver.axis(0).fresh);
    // The bad bytes never became a value: the last good feedback is held (not 0.0).
    CHECK(l.driver.axis(0).feedback.position == good.position);
    CHECK(l.driver.axis(0).feedback.velocity == good.velocity);
    CHECK(std::string(r.status.message).size() > 0);
    // N = 2 in a row (max_silent_drops + 1): the driver's comm fault (the prototype actuator
    // latches kFaultCommLost on the first and gives up after comm_error_periods).
    const odrive::Result r2 = l.period(0.0f);
    CHECK_FALSE(r2.ok());
    CHECK(l.driver.comm_fault());
    CHECK(l.driver.axis(0).feedback.position == good.position);
  }
}
