// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Test doubles for the transport interfaces: a byte stream with scripted, time-stamped
/// replies and a captured transmit side, a PWM output, digital lines, a quadrature counter and
/// an HX711 chip model on two pins. Fixed-capacity buffers only (no heap), so they can be used
/// inside allocation-guarded tests.

#include <cstddef>
#include <cstdint>

#include "dualmotor/clock.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw {

/// A ByteStream for tests. Bytes injected with inject() become readable at a Tick of the
/// attached ManualClock (at once without a clock). A read that has to wait advances the clock
/// to the first byte's time, or to the deadline when nothing comes before it — so timing tests
/// run instantly but see the time they would have waited. Written bytes are captured.
class FakeByteStream final : public ByteStream {
 public:
  /// Receive capacity [bytes].
  static constexpr std::size_t kRxCapacity = 2048;
  /// Transmit capture capacity [bytes].
  static constexpr std::size_t kTxCapacity = 2048;

  /// A stream without a clock (injected bytes are readable at once).
  FakeByteStream() noexcept = default;
  /// A stream whose time is `clock` (not owned).
  explicit FakeByteStream(ManualClock& clock) noexcept : clock_(&clock) {}

  Status open() noexcept override {
    if (fail_open_) return Status::failure(Code::kError, "fake: open refused");
    open_ = true;
    return Status::success();
  }
  void close() noexcept override { open_ = false; }
  bool is_open() const noexcept override { return open_; }

  Status write(const std::uint8_t* data, std::size_t n, Tick deadline,
               std::size_t* written = nullptr) noexcept override {
    if (written != nullptr) *written = 0;
    if (!open_) return Status::failure(Code::kNotOpen, "fake: write while closed");
    if (next_write_error_ != Code::kOk) {
      const Code c = next_write_error_;
      next_write_error_ = Code::kOk;
      return Status::failure(c, "fake: injected write error");
    }
    std::size_t room = kTxCapacity - tx_size_;
    if (write_limit_ < room) room = write_limit_;
    const std::size_t k = n < room ? n : room;
    for (std::size_t i = 0; i < k; ++i) tx_[tx_size_++] = data[i];
    write_limit_ -= (write_limit_ == kUnlimited) ? 0 : k;
    ++writes_;
    if (written != nullptr) *written = k;
    if (k < n) {
      if (clock_ != nullptr) clock_->sleep_until(deadline);
      return Status::failure(Code::kTimeout, "fake: write buffer full at deadline");
    }
    return Status::success();
  }

  Status read(std::uint8_t* data, std::size_t cap, std::size_t& got,
              Tick deadline) noexcept override {
    got = 0;
    if (!open_) return Status::failure(Code::kNotOpen, "fake: read while closed");
    if (next_read_error_ != Code::kOk) {
      const Code c = next_read_error_;
      next_read_error_ = Code::kOk;
      return Status::failure(c, "fake: injected read error");
    }
    ++reads_;
    if (rx_head_ == rx_tail_) {
      if (clock_ != nullptr) clock_->sleep_until(deadline);
      return Status::success();
    }
    const Tick now = clock_ != nullptr ? clock_->now() : 0;
    const Tick first = rx_at_[rx_head_];
    if (clock_ != nullptr && first > now) {
      if (first > deadline) {
        clock_->sleep_until(deadline);
        return Status::success();
      }
      clock_->sleep_until(first);
    }
    const Tick t = clock_ != nullptr ? clock_->now() : 0;
    while (got < cap && rx_head_ != rx_tail_ && (clock_ == nullptr || rx_at_[rx_head_] <= t)) {
      data[got++] = rx_[rx_head_++];
    }
    if (rx_head_ == rx_tail_) rx_head_ = rx_tail_ = 0;
    return Status::success();
  }

  void flush_input() noexcept override {
    const Tick t = clock_ != nullptr ? clock_->now() : 0;
    while (rx_head_ != rx_tail_ && (clock_ == nullptr || rx_at_[rx_head_] <= t)) ++rx_head_;
    if (rx_head_ == rx_tail_) rx_head_ = rx_tail_ = 0;
    ++flushes_;
  }

  /// Queues n bytes to be readable from Tick `at` (default: now). @return false when full.
  bool inject(const std::uint8_t* p, std::size_t n, Tick at = kNoStamp) noexcept {
    if (at == kNoStamp) at = clock_ != nullptr ? clock_->now() : 0;
    if (rx_tail_ + n > kRxCapacity) compact();
    if (rx_tail_ + n > kRxCapacity) return false;
    for (std::size_t i = 0; i < n; ++i) {
      rx_[rx_tail_] = p[i];
      rx_at_[rx_tail_] = at;
      ++rx_tail_;
    }
    return true;
  }
  /// Same for a NUL-terminated string.
  bool inject(const char* s, Tick at = kNoStamp) noexcept {
    std::size_t n = 0;
    while (s[n] != '\0') ++n;
    return inject(reinterpret_cast<const std::uint8_t*>(s), n, at);
  }
  /// Bytes queued and not yet read.
  std::size_t rx_pending() const noexcept { return rx_tail_ - rx_head_; }

  /// Captured transmitted bytes.
  const std::uint8_t* tx_data() const noexcept { return tx_; }
  /// Number of captured bytes.
  std::size_t tx_size() const noexcept { return tx_size_; }
  /// Forgets the captured bytes.
  void clear_tx() noexcept { tx_size_ = 0; }

  /// Accept at most `n` more bytes; later writes time out (a full UART buffer).
  void set_write_limit(std::size_t n) noexcept { write_limit_ = n; }
  /// The next write fails with `c`.
  void fail_next_write(Code c) noexcept { next_write_error_ = c; }
  /// The next read fails with `c`.
  void fail_next_read(Code c) noexcept { next_read_error_ = c; }
  /// open() fails while set.
  void set_fail_open(bool f) noexcept { fail_open_ = f; }
  /// Calls of write(), read() and flush_input() so far.
  std::size_t writes() const noexcept { return writes_; }
  /// See writes().
  std::size_t reads() const noexcept { return reads_; }
  /// See writes().
  std::size_t flushes() const noexcept { return flushes_; }

 private:
  static constexpr std::size_t kUnlimited = static_cast<std::size_t>(-1);
  void compact() noexcept {
    std::size_t j = 0;
    for (std::size_t i = rx_head_; i < rx_tail_; ++i, ++j) {
      rx_[j] = rx_[i];
      rx_at_[j] = rx_at_[i];
    }
    rx_head_ = 0;
    rx_tail_ = j;
  }

  ManualClock* clock_ = nullptr;
  bool open_ = false;
  bool fail_open_ = false;
  Code next_write_error_ = Code::kOk;
  Code next_read_error_ = Code::kOk;
  std::size_t write_limit_ = kUnlimited;
  std::uint8_t rx_[kRxCapacity] = {};
  Tick rx_at_[kRxCapacity] = {};
  std::size_t rx_head_ = 0;
  std::size_t rx_tail_ = 0;
  std::uint8_t tx_[kTxCapacity] = {};
  std::size_t tx_size_ = 0;
  std::size_t writes_ = 0;
  std::size_t reads_ = 0;
  std::size_t flushes_ = 0;
};

/// A PwmOut that records what it was told.
class FakePwm final : public PwmOut {
 public:
  Status open(float frequency) noexcept override {
    if (fail_) return Status::failure(Code::kError, "fake pwm: failure injected");
    frequency_ = frequency;
    open_ = true;
    duty_ = 0.0f;
    pulse_us_ = 0.0f;
    return Status::success();
  }
  void close() noexcept override {
    open_ = false;
    duty_ = 0.0f;
  }
  Status set_pulse_us(float pulse_us) noexcept override {
    if (!open_) return Status::failure(Code::kNotOpen, "fake pwm: not open");
    if (fail_) return Status::failure(Code::kError, "fake pwm: failure injected");
    pulse_us_ = pulse_us;
    ++updates_;
    return Status::success();
  }
  Status set_duty(float duty) noexcept override {
    if (!open_) return Status::failure(Code::kNotOpen, "fake pwm: not open");
    if (fail_) return Status::failure(Code::kError, "fake pwm: failure injected");
    duty_ = duty;
    ++updates_;
    return Status::success();
  }
  /// True while open.
  bool is_open() const noexcept { return open_; }
  /// Frequency given to open() [Hz].
  float frequency() const noexcept { return frequency_; }
  /// Last duty in [0, 1].
  float duty() const noexcept { return duty_; }
  /// Last pulse width [us].
  float pulse_us() const noexcept { return pulse_us_; }
  /// Number of set_duty()/set_pulse_us() calls.
  std::size_t updates() const noexcept { return updates_; }
  /// Makes every call fail while set.
  void set_fail(bool f) noexcept { fail_ = f; }
  /// The timer lost its compare values (a supply brown-out reset the peripheral): the line
  /// stays low (no pulses) until the next set_duty()/set_pulse_us(); still open.
  void reset_output() noexcept {
    duty_ = 0.0f;
    pulse_us_ = 0.0f;
  }

 private:
  bool open_ = false;
  bool fail_ = false;
  float frequency_ = 0.0f;
  float duty_ = 0.0f;
  float pulse_us_ = 0.0f;
  std::size_t updates_ = 0;
};

/// A DigitalOut that records its level and the number of edges.
class FakeDigitalOut final : public DigitalOut {
 public:
  Status set(bool high) noexcept override {
    if (fail_) return Status::failure(Code::kError, "fake out: failure injected");
    if (high != level_) ++edges_;
    level_ = high;
    return Status::success();
  }
  /// Current level.
  bool level() const noexcept { return level_; }
  /// Level changes so far.
  std::size_t edges() const noexcept { return edges_; }
  /// Makes set() fail while set.
  void set_fail(bool f) noexcept { fail_ = f; }

 private:
  bool level_ = false;
  bool fail_ = false;
  std::size_t edges_ = 0;
};

/// A DigitalIn whose level the test sets.
class FakeDigitalIn final : public DigitalIn {
 public:
  Status get(bool& high) noexcept override {
    if (fail_) return Status::failure(Code::kError, "fake in: failure injected");
    high = level_;
    return Status::success();
  }
  /// Sets the level read next.
  void set_level(bool high) noexcept { level_ = high; }
  /// Makes get() fail while set.
  void set_fail(bool f) noexcept { fail_ = f; }

 private:
  bool level_ = false;
  bool fail_ = false;
};

/// A PwmIn whose measured duty the test sets.
class FakePwmIn final : public PwmIn {
 public:
  Status read_duty(float& duty) noexcept override {
    if (fail_) return Status::failure(Code::kError, "fake pwm in: failure injected");
    duty = duty_;
    return Status::success();
  }
  /// Sets the duty read next, in [0, 1].
  void set_duty(float d) noexcept { duty_ = d; }
  /// Makes read_duty() fail while set.
  void set_fail(bool f) noexcept { fail_ = f; }

 private:
  float duty_ = 0.5f;
  bool fail_ = false;
};

/// A QuadratureCounter whose count and stamp the test sets.
class FakeCounter final : public QuadratureCounter {
 public:
  Status read(std::uint32_t& count, Tick& stamp) noexcept override {
    if (fail_) return Status::failure(Code::kError, "fake counter: failure injected");
    count = count_;
    stamp = stamp_;
    return Status::success();
  }
  /// Sets the next reading.
  void set(std::uint32_t count, Tick stamp) noexcept {
    count_ = count;
    stamp_ = stamp;
  }
  /// Makes read() fail while set.
  void set_fail(bool f) noexcept { fail_ = f; }

 private:
  std::uint32_t count_ = 0;
  Tick stamp_ = 0;
  bool fail_ = false;
};

/// An HX711 chip on two pins: DOUT (DigitalIn, low = ready) and PD_SCK (DigitalOut). Each
/// rising SCK edge shifts out the next of 24 data bits (MSB first); the number of pulses in a
/// read (25/26/27) selects the gain of the next conversion (A128/B32/A64), which the test can
/// inspect. The test loads conversions with set_conversion().
class FakeHx711 {
 public:
  /// The DOUT pin.
  class Dout final : public DigitalIn {
   public:
    /// Owned by `chip`.
    explicit Dout(FakeHx711& chip) noexcept : chip_(chip) {}
    Status get(bool& high) noexcept override {
      high = chip_.dout_level();
      return Status::success();
    }

   private:
    FakeHx711& chip_;
  };
  /// The PD_SCK pin.
  class Sck final : public DigitalOut {
   public:
    /// Owned by `chip`.
    explicit Sck(FakeHx711& chip) noexcept : chip_(chip) {}
    Status set(bool high) noexcept override {
      chip_.sck(high);
      return Status::success();
    }

   private:
    FakeHx711& chip_;
  };

  FakeHx711() noexcept = default;
  FakeHx711(const FakeHx711&) = delete;
  FakeHx711& operator=(const FakeHx711&) = delete;

  /// The DOUT line.
  DigitalIn& dout() noexcept { return dout_; }
  /// The PD_SCK line.
  DigitalOut& sck_pin() noexcept { return sck_; }
  /// Makes a conversion ready with the 24-bit raw `value` (the low 24 bits are used).
  void set_conversion(std::uint32_t value) noexcept {
    data_ = value & 0xFFFFFFu;
    ready_ = true;
    pulses_ = 0;
  }
  /// True while a conversion waits to be read.
  bool ready() const noexcept { return ready_; }
  /// Pulses counted in the last completed read (0 before any).
  int last_pulses() const noexcept { return last_pulses_; }
  /// Pulses counted in the current read so far.
  int pulses() const noexcept { return pulses_; }
  /// Completes a read: latches the pulse count (call after the driver's read).
  void end_read() noexcept {
    last_pulses_ = pulses_;
    pulses_ = 0;
  }

 private:
  bool dout_level() const noexcept {
    if (pulses_ == 0) return !ready_;  // low = ready
    if (pulses_ > 24) return true;
    return ((data_ >> (24 - pulses_)) & 1u) != 0u;
  }
  void sck(bool high) noexcept {
    if (high && !level_) {
      ++pulses_;
      if (pulses_ == 24) ready_ = false;
      if (pulses_ >= 25) last_pulses_ = pulses_;
    }
    level_ = high;
  }

  Dout dout_{*this};
  Sck sck_{*this};
  std::uint32_t data_ = 0;
  bool ready_ = false;
  bool level_ = false;
  int pulses_ = 0;
  int last_pulses_ = 0;
};

}  // namespace dualmotor::hw
