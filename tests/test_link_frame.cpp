// SPDX-License-Identifier: MIT
// Host tests of the host <-> MCU frame link: CRC and COBS known answers, round trips of seeded
// random frames, every decoder error class, and corruption of every byte of a frame.
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include <catch2/catch.hpp>

#include "dualmotor/link/cobs.hpp"
#include "dualmotor/link/crc.hpp"
#include "dualmotor/link/frame.hpp"
#include "support/alloc_counter.hpp"
#include "support/random.hpp"

namespace {

using dualmotor::link::DecodeStatus;
using Bytes = std::vector<std::uint8_t>;

Bytes cobs(const Bytes& in) {
  Bytes out(dualmotor::link::cobs_max_encoded_size(in.size()));
  const std::size_t n = dualmotor::link::cobs_encode(in.data(), in.size(), out.data(), out.size());
  out.resize(n);
  return out;
}

Bytes uncobs(const Bytes& in, dualmotor::link::CobsResult& r) {
  Bytes out(in.size() + 1);
  std::size_t n = 0;
  r = dualmotor::link::cobs_decode(in.data(), in.size(), out.data(), out.size(), n);
  out.resize(n);
  return out;
}

Bytes range(int first, int last) {  // first..last inclusive
  Bytes b;
  for (int i = first; i <= last; ++i) b.push_back(static_cast<std::uint8_t>(i));
  return b;
}

Bytes cat(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

float random_float(dualmotor::test::Rng& rng) {
  // Any bit pattern (NaNs and infinities included): the link must carry them unchanged.
  if (rng.integer(0, 3) == 0) {
    const auto u = static_cast<std::uint32_t>(rng.engine()());
    float f = 0.0F;
    std::memcpy(&f, &u, sizeof f);
    return f;
  }
  return static_cast<float>(rng.uniform(-1e4, 1e4));
}

std::int64_t random_tick(dualmotor::test::Rng& rng) {
  const auto hi = static_cast<std::uint64_t>(rng.engine()());
  const auto lo = static_cast<std::uint64_t>(rng.engine()());
  return static_cast<std::int64_t>((hi << 32) | lo);
}

dualmotor::link::SensorInput random_input(dualmotor::test::Rng& rng) {
  dualmotor::link::SensorInput s;
  s.measurements.time = random_tick(rng);
  s.measurements.theta1 = random_float(rng);
  s.measurements.theta2 = random_float(rng);
  s.measurements.w1 = random_float(rng);
  s.measurements.w2 = random_float(rng);
  s.measurements.encoder_stamp = random_tick(rng);
  s.measurements.force = random_float(rng);
  s.measurements.force_stamp = rng.integer(0, 4) == 0 ? dualmotor::kNoStamp : random_tick(rng);
  s.measurements.faults = static_cast<std::uint32_t>(rng.engine()());
  s.request = static_cast<std::uint8_t>(rng.integer(0, 255));
  s.value = random_float(rng);
  s.jog = random_float(rng);
  return s;
}

dualmotor::link::ControlOutput random_output(dualmotor::test::Rng& rng) {
  dualmotor::link::ControlOutput c;
  c.command.em1_mode =
      rng.integer(0, 1) == 0 ? dualmotor::Em1Mode::kVelocity : dualmotor::Em1Mode::kTorque;
  c.command.em1_velocity = random_float(rng);
  c.command.em1_torque = random_float(rng);
  c.command.em2_torque = random_float(rng);
  c.command.brake_torque = random_float(rng);
  c.command.brake_angle = random_float(rng);
  c.status.mode = static_cast<std::uint8_t>(rng.integer(0, 255));
  c.status.fault_cause = static_cast<std::uint8_t>(rng.integer(0, 255));
  c.status.fall_phase = static_cast<std::uint8_t>(rng.integer(0, 255));
  c.status.flags = static_cast<std::uint8_t>(rng.integer(0, 255));
  c.status.saturation = static_cast<std::uint32_t>(rng.engine()());
  return c;
}

void require_equal(const dualmotor::link::SensorInput& a, const dualmotor::link::SensorInput& b) {
  CHECK(a.measurements.time == b.measurements.time);
  CHECK(same_bits(a.measurements.theta1, b.measurements.theta1));
  CHECK(same_bits(a.measurements.theta2, b.measurements.theta2));
  CHECK(same_bits(a.measurements.w1, b.measurements.w1));
  CHECK(same_bits(a.measurements.w2, b.measurements.w2));
  CHECK(a.measurements.encoder_stamp == b.measurements.encoder_stamp);
  CHECK(same_bits(a.measurements.force, b.measurements.force));
  CHECK(a.measurements.force_stamp == b.measurements.force_stamp);
  CHECK(a.measurements.faults == b.measurements.faults);
  CHECK(a.request == b.request);
  CHECK(same_bits(a.value, b.value));
  CHECK(same_bits(a.jog, b.jog));
}

void require_equal(const dualmotor::link::ControlOutput& a,
                   const dualmotor::link::ControlOutput& b) {
  CHECK(a.command.em1_mode == b.command.em1_mode);
  CHECK(same_bits(a.command.em1_velocity, b.command.em1_velocity));
  CHECK(same_bits(a.command.em1_torque, b.command.em1_torque));
  CHECK(same_bits(a.command.em2_torque, b.command.em2_torque));
  CHECK(same_bits(a.command.brake_torque, b.command.brake_torque));
  CHECK(same_bits(a.command.brake_angle, b.command.brake_angle));
  CHECK(a.status.mode == b.status.mode);
  CHECK(a.status.fault_cause == b.status.fault_cause);
  CHECK(a.status.fall_phase == b.status.fall_phase);
  CHECK(a.status.flags == b.status.flags);
  CHECK(a.status.saturation == b.status.saturation);
}

// Feeds `bytes` and returns every non-kNeedMore result.
std::vector<DecodeStatus> feed_all(dualmotor::link::FrameDecoder& d, const Bytes& bytes) {
  std::vector<DecodeStatus> out;
  for (std::uint8_t b : bytes) {
    const DecodeStatus s = d.feed(b);
    if (s != DecodeStatus::kNeedMore) out.push_back(s);
  }
  return out;
}

// A frame with an arbitrary payload (header + body + CRC chosen by the test), COBS + 0x00.
Bytes raw_frame(const Bytes& payload) { return cat(cobs(payload), Bytes{0x00}); }

Bytes with_crc(Bytes p) {
  const std::uint16_t c = dualmotor::link::crc16(p.data(), p.size());
  p.push_back(static_cast<std::uint8_t>(c & 0xFFu));
  p.push_back(static_cast<std::uint8_t>(c >> 8));
  return p;
}

Bytes encoded(const dualmotor::link::SensorInput& s, std::uint16_t seq) {
  Bytes out(dualmotor::link::kMaxFrameSize);
  out.resize(dualmotor::link::encode(s, seq, out.data(), out.size()));
  return out;
}

}  // namespace

TEST_CASE("CRC-16/CCITT-FALSE known answers", "[link]") {
  const char* check = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(check);
  CHECK(dualmotor::link::crc16(p, 9) == 0x29B1u);
  CHECK(dualmotor::link::crc16(p, 0) == 0xFFFFu);  // empty input: the initial value
  // Incremental == one shot.
  CHECK(dualmotor::link::crc16_update(dualmotor::link::crc16(p, 4), p + 4, 5) == 0x29B1u);
  static constexpr std::array<std::uint8_t, 9> kCheck{'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  static_assert(dualmotor::link::crc16(kCheck.data(), kCheck.size()) == 0x29B1u,
                "usable in constant expressions");
  const std::uint8_t a = 'A';
  CHECK(dualmotor::link::crc16(&a, 1) == 0xB915u);
}

TEST_CASE("COBS known vectors", "[link]") {
  struct Vector {
    Bytes in;
    Bytes out;
  };
  const Bytes b01_fe = range(0x01, 0xFE);
  const std::vector<Vector> vectors = {
      {{}, {0x01}},
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x00, 0x11, 0x00}, {0x01, 0x02, 0x11, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
      {b01_fe, cat(Bytes{0xFF}, b01_fe)},
      {range(0x00, 0xFE), cat(Bytes{0x01, 0xFF}, b01_fe)},
      {range(0x01, 0xFF), cat(cat(Bytes{0xFF}, b01_fe), Bytes{0x02, 0xFF})},
      {cat(range(0x02, 0xFF), Bytes{0x00}), cat(cat(Bytes{0xFF}, range(0x02, 0xFF)), {0x01, 0x01})},
      {cat(range(0x03, 0xFF), Bytes{0x00, 0x01}),
       cat(cat(Bytes{0xFE}, range(0x03, 0xFF)), {0x02, 0x01})},
  };
  for (const Vector& v : vectors) {
    INFO("input of " << v.in.size() << " bytes");
    CHECK(cobs(v.in) == v.out);
    dualmotor::link::CobsResult r{};
    CHECK(uncobs(v.out, r) == v.in);
    CHECK(r == dualmotor::link::CobsResult::kOk);
    CHECK(v.out.size() <= dualmotor::link::cobs_max_encoded_size(v.in.size()));
  }
}

TEST_CASE("COBS rejects bad input and small buffers", "[link]") {
  dualmotor::link::CobsResult r{};
  uncobs({0x05, 0x11, 0x22}, r);  // the code announces 4 bytes, 2 follow
  CHECK(r == dualmotor::link::CobsResult::kTruncated);
  uncobs({0x02, 0x00}, r);
  CHECK(r == dualmotor::link::CobsResult::kZeroByte);
  uncobs({}, r);
  CHECK(r == dualmotor::link::CobsResult::kEmpty);
  std::array<std::uint8_t, 2> small{};
  std::size_t n = 0;
  const std::array<std::uint8_t, 4> enc{0x04, 0x11, 0x22, 0x33};
  CHECK(dualmotor::link::cobs_decode(enc.data(), enc.size(), small.data(), small.size(), n) ==
        dualmotor::link::CobsResult::kTooLong);
  const std::array<std::uint8_t, 3> in{0x11, 0x22, 0x33};
  CHECK(dualmotor::link::cobs_encode(in.data(), in.size(), small.data(), small.size()) == 0u);
  std::array<std::uint8_t, 4> exact{};
  CHECK(dualmotor::link::cobs_encode(in.data(), in.size(), exact.data(), exact.size()) == 4u);
}

TEST_CASE("COBS round trips random data of every length", "[link]") {
  dualmotor::test::Rng rng(7);
  for (int len = 0; len <= 600; ++len) {
    Bytes in(static_cast<std::size_t>(len));
    const int zero_odds = rng.integer(0, 3);  // all-zero, sparse or dense zeros
    for (auto& b : in) {
      b = rng.integer(0, 3) < zero_odds ? 0 : static_cast<std::uint8_t>(rng.integer(1, 255));
    }
    const Bytes e = cobs(in);
    INFO("length " << len);
    REQUIRE(!e.empty());
    CHECK(e.size() <= dualmotor::link::cobs_max_encoded_size(in.size()));
    for (std::uint8_t b : e) CHECK(b != 0u);
    dualmotor::link::CobsResult r{};
    CHECK(uncobs(e, r) == in);
    CHECK(r == dualmotor::link::CobsResult::kOk);
  }
}

TEST_CASE("Frames round trip for seeded random messages", "[link]") {
  dualmotor::test::Rng rng(20261214u);
  dualmotor::link::FrameDecoder dec;
  dualmotor::link::FrameEncoder enc_in;
  dualmotor::link::FrameEncoder enc_out;
  enc_out.set_next_sequence(0xFFF0u);  // crosses the 16-bit wrap
  dualmotor::link::FrameDecoder dec_out;
  const int cases = dualmotor::test::random_cases(2000);
  std::size_t allocs = 0;
  for (int i = 0; i < cases; ++i) {
    const auto s = random_input(rng);
    std::array<std::uint8_t, dualmotor::link::kMaxFrameSize> buf{};
    const std::size_t n =
        dualmotor::test::counted(allocs, [&] { return enc_in.encode(s, buf.data(), buf.size()); });
    REQUIRE(n > 0u);
    REQUIRE(n <= dualmotor::link::kMaxFrameSize);
    for (std::size_t k = 0; k + 1 < n; ++k) REQUIRE(buf[k] != 0u);
    REQUIRE(buf[n - 1] == 0u);
    int frames = 0;
    dualmotor::link::SensorInput got;
    dualmotor::test::counted(allocs, [&] {
      dec.feed(buf.data(), n, [&](DecodeStatus st, const dualmotor::link::Frame& f) {
        if (st == DecodeStatus::kFrame && dualmotor::link::decode(f, got)) ++frames;
      });
      return 0;
    });
    REQUIRE(frames == 1);
    CHECK(dec.frame().seq == static_cast<std::uint16_t>(i));
    require_equal(s, got);

    const auto c = random_output(rng);
    const std::size_t m = enc_out.encode(c, buf.data(), buf.size());
    REQUIRE(m > 0u);
    dualmotor::link::ControlOutput back;
    DecodeStatus last = DecodeStatus::kNeedMore;
    for (std::size_t k = 0; k < m; ++k) last = dec_out.feed(buf[k]);
    REQUIRE(last == DecodeStatus::kFrame);
    REQUIRE(dualmotor::link::decode(dec_out.frame(), back));
    require_equal(c, back);
  }
  CHECK(allocs == 0u);
  CHECK(dec.stats()[DecodeStatus::kFrame] == static_cast<std::uint32_t>(cases));
  CHECK(dec.stats()[DecodeStatus::kBadCrc] == 0u);
}

TEST_CASE("A typed decode refuses the other type and an invalid em1_mode", "[link]") {
  dualmotor::test::Rng rng(3);
  dualmotor::link::FrameDecoder dec;
  const Bytes f = encoded(random_input(rng), 0);
  REQUIRE(feed_all(dec, f) == std::vector<DecodeStatus>{DecodeStatus::kFrame});
  dualmotor::link::ControlOutput c;
  CHECK_FALSE(dualmotor::link::decode(dec.frame(), c));

  Bytes body(dualmotor::link::kControlOutputSize, 0);
  body[0] = 2;  // not an Em1Mode
  Bytes out(dualmotor::link::kMaxFrameSize);
  out.resize(dualmotor::link::encode_frame(dualmotor::link::MessageType::kControlOutput, 1,
                                           body.data(), body.size(), out.data(), out.size()));
  REQUIRE(feed_all(dec, out) == std::vector<DecodeStatus>{DecodeStatus::kFrame});
  CHECK_FALSE(dualmotor::link::decode(dec.frame(), c));
  body[0] = 1;
  out.assign(dualmotor::link::kMaxFrameSize, 0);
  out.resize(dualmotor::link::encode_frame(dualmotor::link::MessageType::kControlOutput, 2,
                                           body.data(), body.size(), out.data(), out.size()));
  REQUIRE(feed_all(dec, out) == std::vector<DecodeStatus>{DecodeStatus::kFrame});
  CHECK(dualmotor::link::decode(dec.frame(), c));
  CHECK(c.command.em1_mode == dualmotor::Em1Mode::kTorque);
}

TEST_CASE("Encoding into a too small buffer fails without output", "[link]") {
  dualmotor::link::SensorInput s;
  std::array<std::uint8_t, dualmotor::link::kMaxFrameSize> buf{};
  const std::size_t full = dualmotor::link::encode(s, 0, buf.data(), buf.size());
  REQUIRE(full > 0u);
  CHECK(dualmotor::link::encode(s, 0, buf.data(), full - 1) == 0u);
  CHECK(dualmotor::link::encode(s, 0, buf.data(), full) == full);
  dualmotor::link::FrameEncoder e;
  CHECK(e.encode(s, buf.data(), 3) == 0u);
  CHECK(e.next_sequence() == 0u);  // a failed encode does not use up a number
  const std::array<std::uint8_t, dualmotor::link::kMaxBodySize + 1> big{};
  CHECK(dualmotor::link::encode_frame(dualmotor::link::MessageType::kSensorInput, 0, big.data(),
                                      big.size(), buf.data(), buf.size()) == 0u);
}

TEST_CASE("Every decoder error class", "[link]") {
  dualmotor::test::Rng rng(11);
  dualmotor::link::FrameDecoder dec;
  const Bytes good = encoded(random_input(rng), 0);
  using V = std::vector<DecodeStatus>;

  SECTION("bad CRC") {
    Bytes p = with_crc({0x01, 0x00, 0x00});
    p.insert(p.begin() + 3, dualmotor::link::kSensorInputSize, 0x5A);  // body after the CRC
    CHECK(feed_all(dec, raw_frame(p)) == V{DecodeStatus::kBadCrc});
  }
  SECTION("truncated: shorter than header + CRC") {
    CHECK(feed_all(dec, raw_frame({0x01, 0x00, 0x00, 0x12})) == V{DecodeStatus::kTruncated});
  }
  SECTION("truncated: shorter than its type's body") {
    Bytes p{0x01, 0x07, 0x00};
    p.insert(p.end(), dualmotor::link::kSensorInputSize - 1, 0x33);
    CHECK(feed_all(dec, raw_frame(with_crc(p))) == V{DecodeStatus::kTruncated});
  }
  SECTION("over-long: longer than its type's body") {
    Bytes p{0x02, 0x07, 0x00};
    p.insert(p.end(), dualmotor::link::kControlOutputSize + 1, 0x33);
    CHECK(feed_all(dec, raw_frame(with_crc(p))) == V{DecodeStatus::kOverLong});
  }
  SECTION("over-long: no delimiter within kMaxFrameSize, then resynchronised") {
    Bytes junk(3 * dualmotor::link::kMaxFrameSize, 0x42);
    junk.push_back(0x00);
    CHECK(feed_all(dec, cat(junk, good)) == V{DecodeStatus::kOverLong, DecodeStatus::kFrame});
  }
  SECTION("COBS error: a code byte runs past the delimiter") {
    Bytes bad{0x10, 0x01, 0x02, 0x00};
    CHECK(feed_all(dec, bad) == V{DecodeStatus::kCobsError});
  }
  SECTION("unknown type") {
    Bytes p{0x7E, 0x00, 0x00, 0x01, 0x02};
    CHECK(feed_all(dec, raw_frame(with_crc(p))) == V{DecodeStatus::kUnknownType});
  }
  SECTION("out of sequence: delivered, then followed") {
    const auto s = random_input(rng);
    const Bytes all = cat(cat(cat(encoded(s, 5), encoded(s, 6)), encoded(s, 9)), encoded(s, 10));
    CHECK(feed_all(dec, all) == V{DecodeStatus::kFrame, DecodeStatus::kFrame,
                                  DecodeStatus::kOutOfSequence, DecodeStatus::kFrame});
    CHECK(dec.frame().seq == 10u);
    CHECK(dec.expected_sequence() == 11u);
    CHECK(dec.stats()[DecodeStatus::kOutOfSequence] == 1u);
    dec.reset();  // after a reset any number is in sequence
    CHECK(feed_all(dec, encoded(s, 3)) == V{DecodeStatus::kFrame});
  }
  SECTION("a repeated frame is out of sequence") {
    CHECK(feed_all(dec, cat(good, good)) == V{DecodeStatus::kFrame, DecodeStatus::kOutOfSequence});
  }
  SECTION("empty frames are skipped, a partial frame is dropped at the next delimiter") {
    Bytes cut(good.begin(), good.begin() + 20);
    cut.push_back(0x00);
    const V r = feed_all(dec, cat(cat(Bytes{0x00, 0x00}, cut), good));
    REQUIRE(r.size() == 2u);
    CHECK(r[0] != DecodeStatus::kFrame);
    CHECK_FALSE(dualmotor::link::has_frame(r[0]));
    CHECK(r[1] == DecodeStatus::kFrame);
  }
  for (int s = 0; s <= 7; ++s) CHECK(std::strlen(to_string(static_cast<DecodeStatus>(s))) > 0u);
}

TEST_CASE("Corrupting any byte of a frame is detected", "[link]") {
  // Every position (delimiter excluded) XOR every non-zero value: no frame may be delivered,
  // and the following good frame must still decode (resynchronisation at the next 0x00).
  dualmotor::test::Rng rng(99);
  const int frames = dualmotor::test::random_cases(500) / 100 + 2;
  std::uint32_t cases = 0;
  for (int k = 0; k < frames; ++k) {
    const Bytes good = encoded(random_input(rng), static_cast<std::uint16_t>(k));
    for (std::size_t pos = 0; pos + 1 < good.size(); ++pos) {
      for (int x = 1; x < 256; ++x) {
        Bytes bad = good;
        bad[pos] = static_cast<std::uint8_t>(bad[pos] ^ x);
        dualmotor::link::FrameDecoder dec;
        const auto r = feed_all(dec, cat(bad, good));
        INFO("frame " << k << " byte " << pos << " xor " << x);
        REQUIRE(!r.empty());
        for (std::size_t i = 0; i + 1 < r.size(); ++i)
          REQUIRE_FALSE(dualmotor::link::has_frame(r[i]));
        REQUIRE(r.back() == DecodeStatus::kFrame);
        ++cases;
      }
    }
  }
  CHECK(cases > 10000u);
}
