// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A boot record that survives a reset (not a power cycle): a few words at a fixed RAM address
/// outside .data/.bss/stack, which the startup code neither copies nor zeroes, sealed with a
/// check word. The firmware marks it "armed" when it starts its watchdog and "disarmed" on an
/// orderly stop, so that a boot that finds it armed knows the watchdog reset a hung MCU (a
/// board with a reset-cause register, e.g. the STM32's RCC_CSR.IWDGRSTF, reads that instead).
///
/// Such a boot starts in the safe state: the first control period reports kFaultOverrun, so
/// the safety monitor latches it (brake closed, EM1 holding at 0, EM2 0) until an operator
/// reset. Nothing resumes assistance by itself.

#include <cstdint>

namespace dualmotor::fw {

/// The record (all words; `check` seals the others).
struct BootRecord {
  std::uint32_t magic;      ///< kMagic when the record is in use
  std::uint32_t boots;      ///< boots since the record was created
  std::uint32_t armed;      ///< 1 while a watchdog runs (set before it starts)
  std::uint32_t nmi_count;  ///< watchdog early warnings (NMI) seen
  std::uint32_t hang_us;    ///< raw clock when the main loop stopped feeding [us] (test images)
  std::uint32_t nmi_us;     ///< raw clock at the NMI [us]
  std::uint32_t check;      ///< seal: XOR of the words above with kMagic rotated

  static constexpr std::uint32_t kMagic = 0x5AFEB007u;  ///< "in use" marker

  /// XOR seal of the other words.
  std::uint32_t seal_value() const noexcept {
    return (magic ^ boots ^ armed ^ nmi_count ^ hang_us ^ nmi_us) ^
           ((kMagic << 7) | (kMagic >> 25));
  }
  /// True when the record holds a sealed state from an earlier boot.
  bool valid() const noexcept { return magic == kMagic && check == seal_value(); }
  /// Re-seals after a change.
  void seal() noexcept { check = seal_value(); }
  /// A fresh record (no boot yet).
  void reset() noexcept {
    magic = kMagic;
    boots = 0;
    armed = 0;
    nmi_count = 0;
    hang_us = 0;
    nmi_us = 0;
    seal();
  }
};

/// The record at `addr` (a RAM address above the image's .bss and below its stack).
inline BootRecord& boot_record(std::uintptr_t addr) noexcept {
  return *reinterpret_cast<BootRecord*>(addr);
}

}  // namespace dualmotor::fw
