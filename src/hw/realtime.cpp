// SPDX-License-Identifier: MIT
// SCHED_FIFO and mlockall, reported rather than required.
#include "dualmotor/platform/linux/realtime.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

namespace dualmotor::platform {

RealtimeReport try_realtime(int priority, bool lock_memory) noexcept {
  RealtimeReport r;
  const int lo = ::sched_get_priority_min(SCHED_FIFO);
  const int hi = ::sched_get_priority_max(SCHED_FIFO);
  const int prio = priority < lo ? lo : (priority > hi ? hi : priority);
  sched_param sp{};
  sp.sched_priority = prio;
  const int e = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
  r.fifo = e == 0;
  r.fifo_errno = e;
  if (lock_memory) {
    r.locked = ::mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    r.lock_errno = r.locked ? 0 : errno;
  }
  std::snprintf(r.message, sizeof r.message, "SCHED_FIFO %d: %s%s%s; mlockall: %s%s%s", prio,
                r.fifo ? "granted" : "refused (", r.fifo ? "" : std::strerror(r.fifo_errno),
                r.fifo ? "" : ")",
                !lock_memory ? "not requested" : (r.locked ? "granted" : "refused ("),
                (lock_memory && !r.locked) ? std::strerror(r.lock_errno) : "",
                (lock_memory && !r.locked) ? ")" : "");
  return r;
}

}  // namespace dualmotor::platform
