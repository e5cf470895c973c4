// SPDX-License-Identifier: MIT
// termios serial port with poll() deadlines.
#include "dualmotor/platform/linux/posix_serial.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

namespace dualmotor::platform {
namespace {

hw::Status errno_status(hw::Code code, const char* what, const char* path, int err) noexcept {
  hw::Status s;
  s.code = code;
  std::snprintf(s.message, sizeof s.message, "serial %s: %s: %s", path != nullptr ? path : "fd",
                what, std::strerror(err));
  return s;
}

speed_t speed_of(std::uint32_t baud) noexcept {
  switch (baud) {
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 576000:
      return B576000;
    case 921600:
      return B921600;
    default:
      return B0;
  }
}

// Milliseconds until `deadline`, rounded up so that poll() never returns early; 0 if passed.
int poll_timeout_ms(Clock& clock, Tick deadline) noexcept {
  const Tick left = deadline - clock.now();
  if (left <= 0) return 0;
  const Tick ms = (left + 999) / 1000;
  return ms > 1000000 ? 1000000 : static_cast<int>(ms);
}

}  // namespace

bool serial_baud_supported(std::uint32_t baud) noexcept { return speed_of(baud) != B0; }

PosixSerial::PosixSerial(const SerialConfig& cfg, Clock& clock) noexcept
    : cfg_(cfg), clock_(clock) {}

PosixSerial::~PosixSerial() { close(); }

hw::Status PosixSerial::open() noexcept {
  if (fd_ >= 0) return hw::Status::success();
  const speed_t speed = speed_of(cfg_.baud);
  if (speed == B0) {
    hw::Status s;
    s.code = hw::Code::kInvalidArgument;
    std::snprintf(s.message, sizeof s.message,
                  "serial: baud %u not supported (115200, 230400, 460800, 500000, 576000, "
                  "921600)",
                  static_cast<unsigned>(cfg_.baud));
    return s;
  }
  int fd = cfg_.fd;
  owned_ = false;
  if (fd < 0) {
    if (cfg_.path == nullptr)
      return hw::Status::failure(hw::Code::kInvalidArgument, "serial: no path and no fd");
    fd = ::open(cfg_.path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return errno_status(hw::Code::kError, "open", cfg_.path, errno);
    owned_ = true;
  } else {
    const int fl = ::fcntl(fd, F_GETFL);
    if (fl < 0 || ::fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0)
      return errno_status(hw::Code::kError, "fcntl O_NONBLOCK", cfg_.path, errno);
  }
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    const int err = errno;
    if (owned_) ::close(fd);
    return errno_status(hw::Code::kError, "tcgetattr", cfg_.path, err);
  }
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &t) != 0) {
    const int err = errno;
    if (owned_) ::close(fd);
    return errno_status(hw::Code::kError, "tcsetattr", cfg_.path, err);
  }
  ::tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  return hw::Status::success();
}

void PosixSerial::close() noexcept {
  if (fd_ >= 0 && owned_) ::close(fd_);
  fd_ = -1;
}

hw::Status PosixSerial::write(const std::uint8_t* data, std::size_t n, Tick deadline,
                              std::size_t* written) noexcept {
  std::size_t done = 0;
  if (written != nullptr) *written = 0;
  if (fd_ < 0) return hw::Status::failure(hw::Code::kNotOpen, "serial: write while closed");
  while (done < n) {
    const ssize_t r = ::write(fd_, data + done, n - done);
    if (r > 0) {
      done += static_cast<std::size_t>(r);
      if (written != nullptr) *written = done;
      continue;
    }
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK)
      return errno_status(hw::Code::kError, "write", cfg_.path, errno);
    const int ms = poll_timeout_ms(clock_, deadline);
    if (ms == 0) {
      hw::Status s;
      s.code = hw::Code::kTimeout;
      std::snprintf(s.message, sizeof s.message, "serial: write timed out after %zu of %zu bytes",
                    done, n);
      return s;
    }
    pollfd p{fd_, POLLOUT, 0};
    const int pr = ::poll(&p, 1, ms);
    if (pr < 0 && errno != EINTR) return errno_status(hw::Code::kError, "poll", cfg_.path, errno);
    if (pr > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0 && (p.revents & POLLOUT) == 0)
      return hw::Status::failure(hw::Code::kError, "serial: write: device hung up");
  }
  return hw::Status::success();
}

hw::Status PosixSerial::read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                             Tick deadline) noexcept {
  got = 0;
  if (fd_ < 0) return hw::Status::failure(hw::Code::kNotOpen, "serial: read while closed");
  if (cap == 0) return hw::Status::success();
  for (;;) {
    const ssize_t r = ::read(fd_, data, cap);
    if (r > 0) {
      got = static_cast<std::size_t>(r);
      return hw::Status::success();
    }
    if (r < 0 && errno == EINTR) continue;
    // EIO: the other end of a pty is closed — nothing to read, like an unplugged cable.
    if (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EIO)
      return errno_status(hw::Code::kError, "read", cfg_.path, errno);
    const int ms = poll_timeout_ms(clock_, deadline);
    if (ms == 0) return hw::Status::success();
    pollfd p{fd_, POLLIN, 0};
    const int pr = ::poll(&p, 1, ms);
    if (pr < 0 && errno != EINTR) return errno_status(hw::Code::kError, "poll", cfg_.path, errno);
    if (pr > 0 && (p.revents & POLLIN) == 0) {
      // Hang-up or error without data: wait out the deadline instead of spinning.
      const int left = poll_timeout_ms(clock_, deadline);
      if (left > 0) ::poll(nullptr, 0, left);
      return hw::Status::success();
    }
  }
}

void PosixSerial::flush_input() noexcept {
  if (fd_ < 0) return;
  if (::tcflush(fd_, TCIFLUSH) == 0) return;
  std::uint8_t sink[256];
  while (::read(fd_, sink, sizeof sink) > 0) {
  }
}

}  // namespace dualmotor::platform
