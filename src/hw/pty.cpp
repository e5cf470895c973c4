// SPDX-License-Identifier: MIT
// openpty pair in raw mode.
#include "dualmotor/platform/linux/pty.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <initializer_list>

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

namespace dualmotor::platform {

hw::Status PtyPair::open() noexcept {
  close();
  int m = -1;
  int s = -1;
  if (::openpty(&m, &s, nullptr, nullptr, nullptr) != 0) {
    hw::Status st;
    st.code = hw::Code::kError;
    std::snprintf(st.message, sizeof st.message, "pty: openpty: %s", std::strerror(errno));
    path_[0] = '\0';
    return st;
  }
  for (int fd : {m, s}) {
    termios t{};
    if (::tcgetattr(fd, &t) == 0) {
      ::cfmakeraw(&t);
      ::tcsetattr(fd, TCSANOW, &t);
    }
    ::fcntl(fd, F_SETFD, FD_CLOEXEC);
  }
  const int fl = ::fcntl(m, F_GETFL);
  ::fcntl(m, F_SETFL, fl | O_NONBLOCK);
  if (::ttyname_r(s, path_, sizeof path_) != 0) path_[0] = '\0';
  master_ = m;
  slave_ = s;
  return hw::Status::success();
}

void PtyPair::close() noexcept {
  if (master_ >= 0) ::close(master_);
  if (slave_ >= 0) ::close(slave_);
  master_ = -1;
  slave_ = -1;
  path_[0] = '\0';
}

}  // namespace dualmotor::platform
