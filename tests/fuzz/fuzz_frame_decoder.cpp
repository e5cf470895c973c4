// SPDX-License-Identifier: MIT
// libFuzzer harness: the firmware link's frame decoder (include/dualmotor/link/cobs.hpp,
// frame.hpp) fed an arbitrary byte stream. Invariants: every result is a DecodeStatus value; a
// delivered frame has a known type and a body no longer than kMaxBodySize; a frame that decodes
// as a message re-encodes to a frame the decoder returns bit-identical; the statistics add up;
// COBS decoding of any input never writes beyond its buffer and decode(encode(x)) == x.
#include <array>
#include <cstring>

#include "dualmotor/link/cobs.hpp"
#include "dualmotor/link/frame.hpp"
#include "fuzz_common.hpp"

namespace link = dualmotor::link;
using dualmotor::fuzz::require;

namespace {

template <typename Msg>
void round_trip(const link::Frame& f) {
  Msg m;
  if (!link::decode(f, m)) return;
  std::array<std::uint8_t, link::kMaxFrameSize> wire{};
  const std::size_t n = link::encode(m, f.seq, wire.data(), wire.size());
  require(n > 0, "a decoded message re-encodes");
  link::FrameDecoder d;
  int frames = 0;
  d.feed(wire.data(), n, [&](link::DecodeStatus s, const link::Frame& g) {
    require(s == link::DecodeStatus::kFrame, "a re-encoded frame decodes");
    require(g.type == f.type && g.seq == f.seq && g.size == f.size, "same header");
    require(std::memcmp(g.body.data(), f.body.data(), f.size) == 0, "same body bytes");
    ++frames;
  });
  require(frames == 1, "one frame per encoding");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  link::FrameDecoder dec;
  std::uint32_t results = 0;
  dec.feed(data, size, [&](link::DecodeStatus s, const link::Frame& f) {
    require(static_cast<std::uint8_t>(s) < 8u, "a DecodeStatus value");
    ++results;
    if (!link::has_frame(s)) return;
    require(link::is_message_type(static_cast<std::uint8_t>(f.type)), "a known message type");
    require(f.size <= link::kMaxBodySize, "body within kMaxBodySize");
    round_trip<link::SensorInput>(f);
    round_trip<link::ControlOutput>(f);
    round_trip<link::EndOfRun>(f);
  });
  std::uint32_t counted = 0;
  for (std::size_t k = 1; k < 8; ++k) counted += dec.stats().count[k];
  require(counted == results, "the statistics count every result");

  // Raw COBS over the whole input (as one frame without delimiter).
  std::array<std::uint8_t, 300> out{};
  std::size_t n = 0;
  const link::CobsResult c = link::cobs_decode(data, size, out.data(), out.size(), n);
  if (c == link::CobsResult::kOk) {
    require(n <= out.size(), "decoded size within the buffer");
    std::array<std::uint8_t, link::cobs_max_encoded_size(300)> enc{};
    const std::size_t e = link::cobs_encode(out.data(), n, enc.data(), enc.size());
    require(e > 0 && e <= link::cobs_max_encoded_size(n), "encoding within its bound");
    for (std::size_t i = 0; i < e; ++i) require(enc[i] != 0u, "no zero in an encoding");
    std::array<std::uint8_t, 300> back{};
    std::size_t m = 0;
    require(link::cobs_decode(enc.data(), e, back.data(), back.size(), m) == link::CobsResult::kOk,
            "an encoding decodes");
    require(m == n && std::memcmp(back.data(), out.data(), n) == 0, "decode(encode(x)) == x");
  }
  return 0;
}
