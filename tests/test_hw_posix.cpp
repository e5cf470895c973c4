// SPDX-License-Identifier: MIT
// POSIX platform layer: serial loopback over a pseudo-terminal pair with deadlines, the
// monotonic clock, the real-time helpers and the jitter statistics.
#include <catch2/catch.hpp>

#include <sched.h>
#include <sys/mman.h>

#include <cstring>
#include <string>

#include "dualmotor/platform/linux/monotonic_clock.hpp"
#include "dualmotor/platform/linux/posix_serial.hpp"
#include "dualmotor/platform/linux/pty.hpp"
#include "dualmotor/platform/linux/realtime.hpp"
#include "support/alloc_counter.hpp"

namespace pf = dualmotor::platform;
using dualmotor::Tick;
using dualmotor::hw::Code;

TEST_CASE("posix serial: loopback over a pty with deadlines", "[hw][posix][pty]") {
  pf::PtyPair pty;
  const dualmotor::hw::Status ps = pty.open();
  INFO(ps.message);
  REQUIRE(ps.ok());
  REQUIRE(std::strlen(pty.slave_path()) > 0);
  pf::MonotonicClock clock;
  pf::SerialConfig host_cfg;
  host_cfg.path = pty.slave_path();  // opened by path, like a real port
  host_cfg.baud = 115200;
  pf::PosixSerial host(host_cfg, clock);
  pf::SerialConfig dev_cfg;
  dev_cfg.fd = pty.master();
  pf::PosixSerial dev(dev_cfg, clock);
  const dualmotor::hw::Status hs = host.open();
  INFO(hs.message);
  REQUIRE(hs.ok());
  REQUIRE(dev.open().ok());

  const std::string msg = "c 0 0.5\nf 0\n";
  REQUIRE(
      host.write(reinterpret_cast<const std::uint8_t*>(msg.data()), msg.size(), clock.now() + 10000)
          .ok());
  std::string got;
  const Tick deadline = clock.now() + 100000;
  while (got.size() < msg.size()) {
    std::uint8_t buf[64];
    std::size_t n = 0;
    REQUIRE(dev.read(buf, sizeof buf, n, deadline).ok());
    if (n == 0) break;
    got.append(reinterpret_cast<const char*>(buf), n);
  }
  CHECK(got == msg);  // raw mode: no echo, no \n -> \r\n translation

  // The other direction, with binary bytes.
  const std::uint8_t bin[] = {0x00, 0x11, 0x13, 0x0d, 0xff, '\n'};
  REQUIRE(dev.write(bin, sizeof bin, clock.now() + 10000).ok());
  std::uint8_t rb[16];
  std::size_t n = 0;
  std::size_t total = 0;
  while (total < sizeof bin) {
    REQUIRE(host.read(rb + total, sizeof rb - total, n, clock.now() + 100000).ok());
    if (n == 0) break;
    total += n;
  }
  REQUIRE(total == sizeof bin);
  CHECK(std::memcmp(rb, bin, sizeof bin) == 0);

  // Timeout path: nothing to read, returns with 0 bytes within the deadline (+ scheduling).
  const Tick t0 = clock.now();
  REQUIRE(host.read(rb, sizeof rb, n, t0 + 20000).ok());
  const Tick waited = clock.now() - t0;
  CHECK(n == 0);
  CHECK(waited >= 19000);
  CHECK(waited < 20000 + 15000);
  // A deadline in the past returns at once.
  const Tick t1 = clock.now();
  REQUIRE(host.read(rb, sizeof rb, n, t1 - 1).ok());
  CHECK(clock.now() - t1 < 5000);

  // flush_input discards what is pending.
  REQUIRE(dev.write(bin, sizeof bin, clock.now() + 10000).ok());
  clock.sleep_until(clock.now() + 2000);
  host.flush_input();
  REQUIRE(host.read(rb, sizeof rb, n, clock.now()).ok());
  CHECK(n == 0);

  host.close();
  CHECK_FALSE(host.is_open());
  CHECK(host.write(bin, 1, clock.now()).code == Code::kNotOpen);
  CHECK(host.read(rb, 1, n, clock.now()).code == Code::kNotOpen);
}

TEST_CASE("posix serial: refusals carry a message", "[hw][posix]") {
  pf::MonotonicClock clock;
  pf::SerialConfig c;
  c.path = "/dev/does-not-exist-dualmotor";
  c.baud = 9600;
  pf::PosixSerial s(c, clock);
  dualmotor::hw::Status st = s.open();
  CHECK(st.code == Code::kInvalidArgument);
  CHECK(std::string(st.message).find("9600") != std::string::npos);
  CHECK_FALSE(pf::serial_baud_supported(250000));
  CHECK(pf::serial_baud_supported(921600));
  pf::SerialConfig c2 = c;
  c2.baud = 115200;
  pf::PosixSerial s2(c2, clock);
  st = s2.open();
  CHECK(st.code == Code::kError);
  CHECK(std::string(st.message).find("No such file") != std::string::npos);
}

TEST_CASE("monotonic clock: sleeps to absolute deadlines", "[hw][posix]") {
  pf::MonotonicClock clock;
  const Tick a = clock.now();
  const Tick b = clock.now();
  CHECK(b >= a);
  REQUIRE(clock.sleep_until(a + 3000));
  const Tick c = clock.now();
  CHECK(c >= a + 3000);
  CHECK(c < a + 3000 + 20000);
  CHECK(clock.sleep_until(a));  // past deadline: at once
}

TEST_CASE("realtime: SCHED_FIFO and mlockall are tried, never required", "[hw][posix]") {
  sched_param old{};
  int policy = 0;
  REQUIRE(pthread_getschedparam(pthread_self(), &policy, &old) == 0);
  const pf::RealtimeReport r = pf::try_realtime(50, true);
  CHECK(std::strlen(r.message) > 10);
  INFO(r.message);
  CHECK((r.fifo || r.fifo_errno != 0));
  CHECK((r.locked || r.lock_errno != 0));
  // Undo, so that the rest of the test run is ordinary.
  pthread_setschedparam(pthread_self(), policy, &old);
  if (r.locked) munlockall();
}

TEST_CASE("jitter statistics from a fixed histogram", "[hw][posix]") {
  pf::JitterStats<1000> j(1);
  CHECK(j.median() == 0);
  std::size_t allocs = 0;
  for (Tick v = 100; v >= 1; --v) {
    dualmotor::test::counted(allocs, [&] {
      j.add(v);
      return 0;
    });
  }
  CHECK(allocs == 0);
  CHECK(j.count() == 100);
  CHECK(j.min() == 1);
  CHECK(j.max() == 100);
  CHECK(j.median() == 50);
  CHECK(j.p99() == 99);
  j.add(5000);  // beyond the histogram
  CHECK(j.overflow() == 1);
  CHECK(j.max() == 5000);
  CHECK(j.quantile(1.0) == 5000);
  pf::JitterStats<100> w(10);  // 10 us bins: conservative upper value
  w.add(12);
  CHECK(w.median() == 12);  // capped at max
  w.add(31);
  w.add(33);
  w.add(90);
  CHECK(w.median() == 39);  // bin [30, 39]: its largest value
  j.reset();
  CHECK(j.count() == 0);
}
