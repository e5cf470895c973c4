// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The CMSDK APB watchdog of mps2-an386 (0x40008000, clocked at the 25 MHz system clock; ARM
/// DDI0479C). The counter counts down from LOAD; at the first zero it raises its interrupt
/// (wired to the NMI on this board) and reloads; at the second zero, with the interrupt still
/// pending and RESEN set, it asserts the system reset. Feeding = clearing the interrupt, which
/// also reloads the counter. Registers are write-protected until 0x1ACCE551 is written to LOCK.
///
/// So a hung firmware gets the NMI after one timeout (its handler writes the safe outputs and
/// does not feed) and is reset after two.

#include <cstdint>

namespace dualmotor::fw {

/// The CMSDK APB watchdog.
class CmsdkWatchdog {
 public:
  static constexpr std::uintptr_t kBase = 0x40008000u;   ///< mps2-an386 address
  static constexpr std::uint32_t kUnlock = 0x1ACCE551u;  ///< LOCK value that unlocks

  /// Starts the watchdog with a timeout of `timeout_us` [us] to the NMI (the reset follows one
  /// more timeout later) at the watchdog clock `clock_hz` [Hz].
  void start(std::uint32_t timeout_us, std::uint32_t clock_hz) noexcept {
    const std::uint64_t ticks = static_cast<std::uint64_t>(timeout_us) * (clock_hz / 1000000u);
    load_ = ticks > 0xFFFFFFFFull ? 0xFFFFFFFFu : static_cast<std::uint32_t>(ticks);
    reg(kLock) = kUnlock;
    reg(kLoad) = load_;
    reg(kIntClr) = 1u;
    reg(kControl) = kIntEn | kResEn;
    reg(kLock) = 0u;
  }
  /// Feeds it: clears a pending interrupt and reloads the counter. @rt_safe
  void feed() noexcept {
    reg(kLock) = kUnlock;
    reg(kIntClr) = 1u;
    reg(kLock) = 0u;
  }
  /// The current count (ticks to the next expiry).
  static std::uint32_t value() noexcept { return reg(kValue); }
  /// True when the first expiry's interrupt is pending (raw status).
  static bool expired_once() noexcept { return (reg(kRis) & 1u) != 0u; }
  /// The reload value in use.
  std::uint32_t load() const noexcept { return load_; }

 private:
  static constexpr std::uintptr_t kLoad = kBase + 0x000u;
  static constexpr std::uintptr_t kValue = kBase + 0x004u;
  static constexpr std::uintptr_t kControl = kBase + 0x008u;
  static constexpr std::uintptr_t kIntClr = kBase + 0x00Cu;
  static constexpr std::uintptr_t kRis = kBase + 0x010u;
  static constexpr std::uintptr_t kLock = kBase + 0xC00u;
  static constexpr std::uint32_t kIntEn = 1u << 0;
  static constexpr std::uint32_t kResEn = 1u << 1;

  static volatile std::uint32_t& reg(std::uintptr_t a) noexcept {
    return *reinterpret_cast<volatile std::uint32_t*>(a);
  }

  std::uint32_t load_ = 0;
};

}  // namespace dualmotor::fw
