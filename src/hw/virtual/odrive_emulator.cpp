// SPDX-License-Identifier: MIT
// ODrive 0.5.x ASCII protocol emulator (device side of the virtual prototype).
#include "odrive_emulator.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <unistd.h>

namespace dualmotor::hw::emu {
namespace {

constexpr double kTwoPi = 6.283185307179586476925;
constexpr std::size_t kMaxReply = 64;

bool is_line_end(std::uint8_t c) { return c == '\r' || c == '\n' || c == '!'; }

// Parses an axis number token; false when it is not an unsigned integer.
bool parse_axis(const char* s, unsigned& axis, const char** rest) {
  char* end = nullptr;
  if (*s < '0' || *s > '9') return false;
  const unsigned long v = std::strtoul(s, &end, 10);
  if (end == s) return false;
  axis = static_cast<unsigned>(v);
  *rest = end;
  return true;
}

// Parses up to `max` floats after `s` (sscanf-like: %f accepts nan/inf).
int parse_floats(const char* s, double* out, int max) {
  int n = 0;
  while (n < max) {
    while (*s == ' ') ++s;
    if (*s == '\0') break;
    char* end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s) return -1;
    out[n++] = v;
    s = end;
  }
  while (*s == ' ') ++s;
  return *s == '\0' ? n : -1;
}

}  // namespace

OdriveEmulator::OdriveEmulator() noexcept : OdriveEmulator(Config{}) {}

OdriveEmulator::OdriveEmulator(const Config& cfg) noexcept : cfg_(cfg) {
  for (auto& a : axes_) a.current_state = cfg_.start_armed ? 8u : 1u;
}

void OdriveEmulator::receive(const std::uint8_t* p, std::size_t n, Tick now) noexcept {
  update(now);
  if (unplugged_) return;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t c = p[i];
    if (is_line_end(c)) {
      if (discard_) {
        discard_ = false;
        ++lines_dropped_;
      } else if (line_len_ > 0) {
        line_[line_len_] = '\0';
        process_line(line_, line_len_, now);
      }
      line_len_ = 0;
      continue;
    }
    if (discard_) continue;
    if (line_len_ >= kMaxLine) {  // over-long: reset and discard through the next line end
      line_len_ = 0;
      discard_ = true;
      continue;
    }
    line_[line_len_++] = static_cast<char>(c);
  }
}

void OdriveEmulator::process_line(char* line, std::size_t n, Tick now) noexcept {
  if (drop_lines_ > 0) {
    --drop_lines_;
    ++lines_dropped_;
    return;
  }
  // Comment.
  for (std::size_t i = 0; i < n; ++i) {
    if (line[i] == ';') {
      line[i] = '\0';
      n = i;
      break;
    }
  }
  // Checksum.
  bool use_checksum = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (line[i] != '*') continue;
    unsigned x = 0;
    for (std::size_t k = 0; k < i; ++k) x ^= static_cast<unsigned char>(line[k]);
    const char* digits = line + i + 1;
    char* end = nullptr;
    const unsigned long sent = std::strtoul(digits, &end, 10);
    if (end == digits || *end != '\0' || sent != x) {
      ++lines_dropped_;
      return;
    }
    line[i] = '\0';
    n = i;
    use_checksum = true;
    break;
  }
  // Leading blanks are not commands.
  std::size_t start = 0;
  while (start < n && line[start] == ' ') ++start;
  if (start == n) return;
  ++lines_processed_;
  execute(line + start, use_checksum, now);
}

void OdriveEmulator::feed(std::size_t axis, Tick now) noexcept { axes_[axis].last_feed = now; }

void OdriveEmulator::execute(const char* cmd, bool cs, Tick now) noexcept {
  char buf[96];
  const char c0 = cmd[0];
  const char* args = cmd + 1;
  auto axis_cmd = [&](int nmin, int nmax, double* vals, unsigned& axis) -> int {
    // Returns -1 after replying with an error, else the number of values parsed.
    if (*args != ' ') {
      reply("invalid command format", cs, now);
      return -1;
    }
    const char* rest = nullptr;
    const char* a = args + 1;
    if (!parse_axis(a, axis, &rest)) {
      reply("invalid command format", cs, now);
      return -1;
    }
    const int k = nmax > 0 ? parse_floats(rest, vals, nmax) : (parse_floats(rest, vals, 0));
    if (k < nmin) {
      reply("invalid command format", cs, now);
      return -1;
    }
    if (axis >= 2) {
      std::snprintf(buf, sizeof buf, "invalid motor %u", axis);
      reply(buf, cs, now);
      return -1;
    }
    return k;
  };
  double v[3] = {0.0, 0.0, 0.0};
  unsigned axis = 0;
  switch (c0) {
    case 'p': {
      const int k = axis_cmd(1, 3, v, axis);
      if (k < 0) return;
      OdriveAxisEmu& a = axes_[axis];
      a.control_mode = OdriveControlMode::kPosition;
      a.input_pos = v[0];
      feed(axis, now);
      if (!std::isfinite(v[0])) inject_axis_error(axis, kEmuAxisErrorMotorFailed);
      return;
    }
    case 'v': {
      const int k = axis_cmd(1, 2, v, axis);
      if (k < 0) return;
      OdriveAxisEmu& a = axes_[axis];
      a.control_mode = OdriveControlMode::kVelocity;
      a.input_vel = v[0];
      feed(axis, now);
      if (!std::isfinite(v[0])) inject_axis_error(axis, kEmuAxisErrorMotorFailed);
      return;
    }
    case 'c': {
      const int k = axis_cmd(1, 1, v, axis);
      if (k < 0) return;
      OdriveAxisEmu& a = axes_[axis];
      a.control_mode = OdriveControlMode::kTorque;
      a.input_torque = v[0];
      feed(axis, now);
      if (!std::isfinite(v[0])) inject_axis_error(axis, kEmuAxisErrorMotorFailed);
      return;
    }
    case 'f': {
      if (axis_cmd(0, 0, v, axis) < 0) return;
      const OdriveAxisEmu& a = axes_[axis];
      if (override_len_ > 0) {  // a malformed reply, byte for byte (no line end added)
        queue(override_, override_len_, now + reply_delay_);
        return;
      }
      if (a.encoder_frozen) {
        // The estimate no longer updates; firmware >= 0.5.2 reports an invalid estimate as 0.
        std::snprintf(buf, sizeof buf, "%f %f", 0.0, 0.0);
      } else {
        std::snprintf(buf, sizeof buf, "%f %f", a.physics.position / kTwoPi,
                      a.physics.velocity / kTwoPi);
      }
      reply(buf, cs, now);
      return;
    }
    case 'u': {
      if (axis_cmd(0, 0, v, axis) < 0) return;
      feed(axis, now);
      return;
    }
    case 'r': {
      if (args[0] != ' ' || args[1] == '\0') {
        reply("invalid command format", cs, now);
        return;
      }
      char value[32];
      if (!read_property(args + 1, value, sizeof value)) {
        reply("invalid property", cs, now);
        return;
      }
      value[9] = '\0';  // the firmware's char response[10]
      reply(value, cs, now);
      return;
    }
    case 'w': {
      char name[80];
      char value[40];
      if (std::sscanf(args, " %79s %39s", name, value) != 2) {
        reply("invalid command format", cs, now);
        return;
      }
      if (!write_property(name, value, now)) reply("invalid property", cs, now);
      return;
    }
    case 's':
      if (cmd[1] == 'c' && cmd[2] == '\0') {
        for (auto& a : axes_) a.error = 0;
        ++clear_errors_;
        return;
      }
      if ((cmd[1] == 's' || cmd[1] == 'e' || cmd[1] == 'r') && cmd[2] == '\0') return;
      reply("unknown command", cs, now);
      return;
    default:
      reply("unknown command", cs, now);
  }
}

bool OdriveEmulator::read_property(const char* name, char* out, std::size_t cap) noexcept {
  if (std::strcmp(name, "vbus_voltage") == 0) {
    std::snprintf(out, cap, "%f", cfg_.vbus_voltage);
    return true;
  }
  if (std::strncmp(name, "axis", 4) != 0 || (name[4] != '0' && name[4] != '1') || name[5] != '.')
    return false;
  const OdriveAxisEmu& a = axes_[name[4] - '0'];
  const char* p = name + 6;
  if (std::strcmp(p, "error") == 0) {
    std::snprintf(out, cap, "%u", a.error);
  } else if (std::strcmp(p, "encoder.error") == 0) {
    std::snprintf(out, cap, "%u", a.encoder_error);
  } else if (std::strcmp(p, "current_state") == 0) {
    std::snprintf(out, cap, "%u", a.current_state);
  } else if (std::strcmp(p, "config.enable_watchdog") == 0) {
    std::snprintf(out, cap, "%d", a.watchdog_enabled ? 1 : 0);
  } else if (std::strcmp(p, "config.watchdog_timeout") == 0) {
    std::snprintf(out, cap, "%f", a.watchdog_timeout);
  } else if (std::strcmp(p, "controller.input_torque") == 0) {
    std::snprintf(out, cap, "%f", a.input_torque);
  } else if (std::strcmp(p, "motor.config.torque_constant") == 0) {
    std::snprintf(out, cap, "%f", a.torque_constant);
  } else if (std::strcmp(p, "encoder.pos_estimate") == 0) {
    std::snprintf(out, cap, "%f", a.physics.position / kTwoPi);
  } else if (std::strcmp(p, "encoder.vel_estimate") == 0) {
    std::snprintf(out, cap, "%f", a.physics.velocity / kTwoPi);
  } else {
    return false;
  }
  return true;
}

bool OdriveEmulator::write_property(const char* name, const char* value, Tick now) noexcept {
  if (std::strncmp(name, "axis", 4) != 0 || (name[4] != '0' && name[4] != '1') || name[5] != '.')
    return false;
  const std::size_t i = static_cast<std::size_t>(name[4] - '0');
  OdriveAxisEmu& a = axes_[i];
  const char* p = name + 6;
  const double v = std::strtod(value, nullptr);
  if (std::strcmp(p, "config.enable_watchdog") == 0) {
    a.watchdog_enabled = v != 0.0;
    feed(i, now);
  } else if (std::strcmp(p, "config.watchdog_timeout") == 0) {
    a.watchdog_timeout = v;
  } else if (std::strcmp(p, "requested_state") == 0) {
    const unsigned s = static_cast<unsigned>(v);
    if (s == 8u) {
      if (a.error == 0u) {
        a.current_state = 8u;
        feed(i, now);
      }
    } else {
      a.current_state = 1u;
    }
  } else if (std::strcmp(p, "error") == 0) {
    a.error = static_cast<std::uint32_t>(v);
    if (a.error != 0u) a.current_state = 1u;
  } else if (std::strcmp(p, "controller.input_torque") == 0) {
    a.input_torque = v;
  } else if (std::strcmp(p, "motor.config.torque_constant") == 0) {
    a.torque_constant = v;
  } else {
    return false;
  }
  return true;
}

void OdriveEmulator::inject_axis_error(std::size_t axis, std::uint32_t bits) noexcept {
  OdriveAxisEmu& a = axes_[axis < 2 ? axis : 0];
  a.error |= bits;
  a.current_state = 1u;
}

void OdriveEmulator::freeze_encoder(std::size_t axis) noexcept {
  OdriveAxisEmu& a = axes_[axis < 2 ? axis : 0];
  a.encoder_frozen = true;
  a.encoder_error |= kEmuEncoderErrorNoResponse;
  inject_axis_error(axis, kEmuAxisErrorEncoderFailed);
}

void OdriveEmulator::set_feedback_override(const std::uint8_t* p, std::size_t n) noexcept {
  override_len_ = n < sizeof override_ ? n : sizeof override_;
  for (std::size_t i = 0; i < override_len_; ++i) override_[i] = p[i];
}

void OdriveEmulator::update(Tick now) noexcept {
  for (auto& a : axes_) {
    if (!a.watchdog_enabled || a.current_state != 8u || a.watchdog_timeout <= 0.0) continue;
    const Tick limit = static_cast<Tick>(a.watchdog_timeout * 1e6 + 0.5);
    if (now - a.last_feed > limit) {
      a.error |= 0x800u;
      a.current_state = 1u;
    }
  }
}

void OdriveEmulator::reply(const char* text, bool cs, Tick now) noexcept {
  char buf[kMaxReply + 16];
  std::size_t n = std::strlen(text);
  if (n > kMaxReply - 2) n = kMaxReply - 2;
  std::memcpy(buf, text, n);
  if (cs) {
    unsigned x = 0;
    for (std::size_t i = 0; i < n; ++i) x ^= static_cast<unsigned char>(buf[i]);
    if (corrupt_reply_checksum_) x ^= 0x5Au;
    n += static_cast<std::size_t>(std::snprintf(buf + n, sizeof buf - n, "*%u", x));
  }
  if (n > kMaxReply - 2) n = kMaxReply - 2;
  buf[n++] = '\r';
  buf[n++] = '\n';
  queue(reinterpret_cast<const std::uint8_t*>(buf), n, now + reply_delay_);
}

void OdriveEmulator::inject_garbage(const std::uint8_t* p, std::size_t n, Tick now) noexcept {
  queue(p, n, now);
}

void OdriveEmulator::queue(const std::uint8_t* p, std::size_t n, Tick at) noexcept {
  if (tx_tail_ + n > kTxCapacity && tx_head_ > 0) {
    std::size_t j = 0;
    for (std::size_t i = tx_head_; i < tx_tail_; ++i, ++j) {
      tx_[j] = tx_[i];
      tx_at_[j] = tx_at_[i];
    }
    tx_head_ = 0;
    tx_tail_ = j;
  }
  for (std::size_t i = 0; i < n && tx_tail_ < kTxCapacity; ++i) {
    tx_[tx_tail_] = p[i];
    tx_at_[tx_tail_] = at;
    ++tx_tail_;
  }
}

std::size_t OdriveEmulator::transmit(std::uint8_t* out, std::size_t cap, Tick now) noexcept {
  std::size_t n = 0;
  if (unplugged_) return 0;
  while (n < cap && tx_head_ < tx_tail_ && tx_at_[tx_head_] <= now) out[n++] = tx_[tx_head_++];
  if (tx_head_ == tx_tail_) tx_head_ = tx_tail_ = 0;
  return n;
}

bool OdriveEmulator::pump_fd(int fd, Tick now) noexcept {
  std::uint8_t buf[512];
  for (;;) {
    const ssize_t r = ::read(fd, buf, sizeof buf);
    if (r > 0) {
      receive(buf, static_cast<std::size_t>(r), now);
      continue;
    }
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EIO) return false;
    break;
  }
  update(now);
  // Write what is due; keep the rest (transmit() only hands out due bytes).
  const std::size_t n = transmit(buf, sizeof buf, now);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd, buf + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    return false;  // a full pty buffer drops the rest (the emulator has no flow control)
  }
  return true;
}

}  // namespace dualmotor::hw::emu
