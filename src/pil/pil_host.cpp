// SPDX-License-Identifier: MIT
#include "pil_host.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/control/safety.hpp"
#include "dualmotor/link/frame.hpp"
#include "dualmotor/loop.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor/sim/schedule.hpp"
#include "dualmotor/sim/simulated_actuator.hpp"
#include "dualmotor_sim/scenario_io.hpp"

namespace dualmotor::pil {

bool parse_injection(const std::string& name, Injection& out) {
  static const std::pair<const char*, Injection> kNames[] = {
      {"none", Injection::kNone},
      {"sensor_crc", Injection::kSensorCrc},
      {"sensor_truncate", Injection::kSensorTruncate},
      {"sensor_sequence", Injection::kSensorSequence},
      {"sensor_drop", Injection::kSensorDrop},
      {"output_crc", Injection::kOutputCrc}};
  for (const auto& n : kNames) {
    if (name == n.first) {
      out = n.second;
      return true;
    }
  }
  return false;
}

const char* to_string(Injection i) {
  switch (i) {
    case Injection::kNone:
      return "none";
    case Injection::kSensorCrc:
      return "sensor_crc";
    case Injection::kSensorTruncate:
      return "sensor_truncate";
    case Injection::kSensorSequence:
      return "sensor_sequence";
    case Injection::kSensorDrop:
      return "sensor_drop";
    case Injection::kOutputCrc:
      return "output_crc";
  }
  return "?";
}

namespace {

using Clock = std::chrono::steady_clock;
constexpr Tick kPeriodUs = 4000;  // the image's control period (firmware/apps/pil/main.cpp)

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// QEMU as a child process, its UART0 on a unix socket we listen on, its semihosting output on a
/// pipe we read.
class Qemu {
 public:
  Qemu() = default;
  Qemu(const Qemu&) = delete;
  Qemu& operator=(const Qemu&) = delete;
  ~Qemu() { stop(); }

  bool start(const PilOptions& opt, std::string& err) {
    static int counter = 0;
    char path[108];
    std::snprintf(path, sizeof path, "/tmp/dualmotor-pil-%d-%d.sock", static_cast<int>(getpid()),
                  counter++);
    sock_path_ = path;
    ::unlink(path);
    listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path);
    if (listen_fd_ < 0 ||
        ::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
        ::listen(listen_fd_, 1) != 0) {
      err = std::string("pil: cannot listen on ") + path + ": " + std::strerror(errno);
      return false;
    }
    int out[2];
    if (::pipe2(out, O_CLOEXEC) != 0) {
      err = "pil: pipe failed";
      return false;
    }
    std::vector<std::string> args = {opt.qemu,
                                     "-M",
                                     "mps2-an386",
                                     "-display",
                                     "none",
                                     "-monitor",
                                     "none",
                                     "-chardev",
                                     std::string("socket,id=link,path=") + path,
                                     "-serial",
                                     "chardev:link",
                                     "-chardev",
                                     "stdio,id=shc,signal=off",
                                     "-semihosting-config",
                                     "enable=on,target=native,chardev=shc"};
    if (opt.icount) {
      args.emplace_back("-icount");
      args.emplace_back("shift=0");
    }
    args.emplace_back("-kernel");
    args.push_back(opt.image);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) {
      err = "pil: fork failed";
      return false;
    }
    if (pid_ == 0) {
      const int devnull = ::open("/dev/null", O_RDONLY);
      if (devnull >= 0) ::dup2(devnull, 0);
      ::dup2(out[1], 1);
      ::execvp(argv[0], argv.data());
      std::fprintf(stderr, "pil: cannot run %s: %s\n", argv[0], std::strerror(errno));
      ::_exit(127);
    }
    ::close(out[1]);
    out_fd_ = out[0];
    ::fcntl(out_fd_, F_SETFL, O_NONBLOCK);
    // QEMU connects at start-up (client mode): accept within 20 s.
    const auto t0 = Clock::now();
    while (seconds_since(t0) < 20.0) {
      pollfd p[2] = {{listen_fd_, POLLIN, 0}, {out_fd_, POLLIN, 0}};
      ::poll(p, 2, 100);
      drain_output(false);
      if ((p[0].revents & POLLIN) != 0) {
        fd_ = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        break;
      }
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        err = "pil: QEMU exited before connecting its UART: " + output_;
        return false;
      }
    }
    if (fd_ < 0) {
      err = "pil: QEMU did not connect its UART0 socket within 20 s";
      return false;
    }
    return true;
  }

  /// Sends all of `data`. @return false on a socket error.
  bool send(const std::uint8_t* data, std::size_t n) {
    while (n > 0) {
      const ssize_t w = ::send(fd_, data, n, MSG_NOSIGNAL);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) return false;
      data += w;
      n -= static_cast<std::size_t>(w);
    }
    return true;
  }

  /// Reads what arrives within `timeout` [s] (at least one byte, or 0 on timeout / -1 on error).
  long receive(std::uint8_t* buf, std::size_t cap, double timeout) {
    const auto t0 = Clock::now();
    for (;;) {
      const double left = timeout - seconds_since(t0);
      if (left <= 0) return 0;
      pollfd p[2] = {{fd_, POLLIN, 0}, {out_fd_, POLLIN, 0}};
      const int ms = static_cast<int>(std::min(left, 0.2) * 1000.0) + 1;
      ::poll(p, out_fd_ >= 0 ? 2 : 1, ms);
      drain_output(verbose_);
      if ((p[0].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
        const ssize_t r = ::recv(fd_, buf, cap, 0);
        if (r < 0 && errno == EINTR) continue;
        return r > 0 ? static_cast<long>(r) : -1;
      }
    }
  }

  /// Waits up to `timeout` [s] for QEMU to exit. @return its exit status, or -1 (then killed).
  int wait(double timeout) {
    const auto t0 = Clock::now();
    while (pid_ > 0) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        drain_output(verbose_);
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      if (seconds_since(t0) > timeout) break;
      pollfd p{out_fd_, POLLIN, 0};
      ::poll(&p, 1, 20);
      drain_output(verbose_);
    }
    stop();
    return -1;
  }

  void stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
      pid_ = -1;
    }
    drain_output(verbose_);
    for (int* fd : {&fd_, &listen_fd_, &out_fd_}) {
      if (*fd >= 0) ::close(*fd);
      *fd = -1;
    }
    if (!sock_path_.empty()) ::unlink(sock_path_.c_str());
    sock_path_.clear();
  }

  const std::string& output() const { return output_; }
  void set_verbose(bool v) { verbose_ = v; }

 private:
  void drain_output(bool echo) {
    if (out_fd_ < 0) return;
    char buf[4096];
    for (;;) {
      const ssize_t r = ::read(out_fd_, buf, sizeof buf);
      if (r <= 0) break;
      output_.append(buf, static_cast<std::size_t>(r));
      if (echo) std::fwrite(buf, 1, static_cast<std::size_t>(r), stdout);
    }
  }

  pid_t pid_ = -1;
  int listen_fd_ = -1;
  int fd_ = -1;
  int out_fd_ = -1;
  std::string sock_path_;
  std::string output_;
  bool verbose_ = false;
};

/// The controller of the host's ControlLoop: the MCU behind the link.
class RemoteController {
 public:
  RemoteController(Qemu& q, const sim::Scenario& s, sim::SimulatedActuator<float>& sim,
                   const PilOptions& opt)
      : q_(q),
        sched_(s),
        sim_(sim),
        opt_(opt),
        cfg_(LiftConfig<float>::prototype()),
        safe_(safe_command(cfg_.brake)) {}

  Command<float> step(const Measurements<float>& m, float dt) noexcept {
    (void)dt;
    const OperatorInput<float> op = sched_.next(sim_.time(), mode_, cfg_.transfer_speed);
    ++period_;
    if (failed_) return safe_;
    link::SensorInput in;
    in.measurements = m;
    in.request = static_cast<std::uint8_t>(op.request);
    in.value = op.value;
    in.jog = op.jog;
    const bool inject = opt_.inject != Injection::kNone && period_ - 1 == opt_.inject_period;
    if (inject && opt_.inject == Injection::kSensorSequence) {
      enc_.set_next_sequence(static_cast<std::uint16_t>(enc_.next_sequence() + 1u));
    }
    std::array<std::uint8_t, link::kMaxFrameSize> buf{};
    std::size_t n = enc_.encode(in, buf.data(), buf.size());
    if (inject && opt_.inject == Injection::kSensorCrc) {
      const std::size_t i = n / 2;  // a body byte (never the delimiter; stays non-zero)
      buf[i] = static_cast<std::uint8_t>(buf[i] ^ (buf[i] == 0x01u ? 0x02u : 0x01u));
    }
    if (inject && opt_.inject == Injection::kSensorTruncate) {
      n = n / 2;
      buf[n - 1] = 0x00u;
    }
    if (!(inject && opt_.inject == Injection::kSensorDrop) && !q_.send(buf.data(), n)) {
      return fail("socket closed while sending a SensorInput");
    }
    ++sent_;
    link::ControlOutput out;
    const char* why = receive(out, inject && opt_.inject == Injection::kOutputCrc);
    if (why != nullptr) return fail(why);
    status_ = out.status;
    mode_ = static_cast<Mode>(out.status.mode);
    return out.command;
  }

  /// After a host-side failure: waits for the MCU's answer to the period it cannot complete
  /// (its read times out) and returns its reported status. @return false when none came.
  bool confirm_mcu(link::ControllerStatus& st, Command<float>& cmd) {
    link::ControlOutput out;
    if (receive(out, false, true) != nullptr) return false;
    st = out.status;
    cmd = out.command;
    return true;
  }

  bool failed() const noexcept { return failed_; }
  long fail_period() const noexcept { return fail_period_; }
  const std::string& what() const noexcept { return what_; }
  const link::ControllerStatus& status() const noexcept { return status_; }
  Mode mode() const noexcept { return mode_; }
  const Command<float>& safe() const noexcept { return safe_; }
  long bad_frames() const noexcept { return bad_frames_; }

 private:
  Command<float> fail(const char* why) noexcept {
    failed_ = true;
    fail_period_ = period_ - 1;
    what_ = why;
    return safe_;
  }

  // Waits for one ControlOutput; nullptr when it came in sequence.
  const char* receive(link::ControlOutput& out, bool corrupt, bool any_seq = false) {
    const auto t0 = Clock::now();
    std::array<std::uint8_t, 256> buf{};
    for (;;) {
      while (pos_ < len_) {
        std::uint8_t b = buf_[pos_++];
        if (corrupt && b != 0u && b != 0x01u) {
          b = static_cast<std::uint8_t>(b ^ 0x01u);
          corrupt = false;
        }
        const link::DecodeStatus d = dec_.feed(b);
        if (d == link::DecodeStatus::kNeedMore) continue;
        if (d == link::DecodeStatus::kFrame ||
            (any_seq && d == link::DecodeStatus::kOutOfSequence)) {
          if (!link::decode(dec_.frame(), out)) {
            ++bad_frames_;
            return "a frame that is not a ControlOutput";
          }
          return nullptr;
        }
        ++bad_frames_;
        static char msg[64];
        std::snprintf(msg, sizeof msg, "ControlOutput rejected: %s", link::to_string(d));
        return msg;
      }
      const double left = opt_.reply_timeout - seconds_since(t0);
      const long r = q_.receive(buf.data(), buf.size(), left);
      if (r == 0) return "no ControlOutput before the reply timeout";
      if (r < 0) return "the MCU closed the link";
      std::copy(buf.begin(), buf.begin() + r, buf_.begin());
      pos_ = 0;
      len_ = static_cast<std::size_t>(r);
    }
  }

  Qemu& q_;
  sim::OperatorSchedule<float> sched_;
  sim::SimulatedActuator<float>& sim_;
  const PilOptions& opt_;
  LiftConfig<float> cfg_;
  Command<float> safe_;
  link::FrameEncoder enc_{};
  link::FrameDecoder dec_{};
  std::array<std::uint8_t, 256> buf_{};
  std::size_t pos_ = 0;
  std::size_t len_ = 0;
  Mode mode_ = Mode::kTransfer;
  link::ControllerStatus status_{};
  long period_ = 0;
  long sent_ = 0;
  bool failed_ = false;
  long fail_period_ = -1;
  std::string what_;
  long bad_frames_ = 0;
};

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_command(const Command<float>& a, const Command<float>& b, double& diff) {
  const float fa[] = {a.em1_velocity, a.em1_torque, a.em2_torque, a.brake_torque, a.brake_angle};
  const float fb[] = {b.em1_velocity, b.em1_torque, b.em2_torque, b.brake_torque, b.brake_angle};
  bool same = a.em1_mode == b.em1_mode;
  for (int i = 0; i < 5; ++i) {
    if (!same_bits(fa[i], fb[i])) same = false;
    diff = std::max(diff, std::abs(static_cast<double>(fa[i]) - static_cast<double>(fb[i])));
  }
  return same;
}

// Stopping distance of the first fall arrest: x0 at detection - lowest x0 until Transfer again.
struct StopTracker {
  bool detected = false;
  bool done = false;
  double x_detect = 0;
  double x_min = 0;
  void update(Mode mode, double x0) {
    if (done) return;
    if (!detected && mode == Mode::kFallArrest) {
      detected = true;
      x_detect = x0;
      x_min = x0;
    } else if (detected) {
      if (mode == Mode::kTransfer || mode == Mode::kAssistance) {
        done = true;
        return;
      }
      x_min = std::min(x_min, x0);
    }
  }
  double distance() const { return detected ? x_detect - x_min : 0.0; }
};

}  // namespace

PilResult run_pil(const PilOptions& opt) {
  PilResult res;
  const sim::ScenarioLoad load =
      opt.scenario.size() > 5 && opt.scenario.compare(opt.scenario.size() - 5, 5, ".json") == 0
          ? sim::load_scenario_file(opt.scenario)
          : sim::builtin_scenario(opt.scenario);
  if (!load.ok) {
    res.error = load.error;
    return res;
  }
  const sim::Scenario& s = load.scenario;
  if (std::llround(1e6 / s.sim.control_rate) != kPeriodUs) {
    res.error = "pil: the image runs at 250 Hz; the scenario's control rate differs";
    return res;
  }
  sim::SimConfig simcfg;
  if (!sim::make_sim_config(s, sim::prototype_sim_config(s.sim.seed), simcfg)) {
    res.error = "pil: the scenario's trajectory does not fit";
    return res;
  }

  Qemu q;
  q.set_verbose(opt.verbose);
  if (!q.start(opt, res.error)) return res;

  // The host's lift: the same construction and power-up wait as ScenarioRunner.
  sim::SimulatedActuator<float> sim(simcfg);
  sim::SimulatedClock<float> clock(sim);
  LoopConfig lc;
  lc.period = kPeriodUs;
  ControlLoop<float> loop(sim, clock, lc);
  const long total = static_cast<long>(std::lround(s.sim.duration * s.sim.control_rate));
  {
    Measurements<float> m;
    sim.measure(m);
    for (int k = 0; k < 1000 && m.force_stamp == kNoStamp; ++k) {
      sim.advance_to(sim.now() + lc.period);
      sim.measure(m);
      ++res.warmup;
    }
  }
  loop.start();
  RemoteController remote(q, s, sim, opt);

  std::unique_ptr<sim::ScenarioRunner<float>> ref;
  if (opt.compare) {
    ref = std::make_unique<sim::ScenarioRunner<float>>(s, simcfg, LiftConfig<float>::prototype());
  }

  StopTracker stop_pil;
  StopTracker stop_ref;
  Mode last_mode = Mode::kTransfer;
  Mode last_ref_mode = Mode::kTransfer;
  const auto t0 = Clock::now();
  long periods = total - res.warmup;
  if (opt.max_periods >= 0) periods = std::min(periods, opt.max_periods);
  for (long k = 0; k < periods; ++k) {
    const PeriodRecord<float>& r = loop.period(remote);
    ActuatorTruth tr;
    sim.truth(tr);
    ++res.periods;
    if (remote.failed()) {
      if (!res.link_error) {
        res.link_error = true;
        res.link_error_period = remote.fail_period();
        res.link_error_what = remote.what();
      }
      break;
    }
    const Mode mode = remote.mode();
    if (mode != last_mode || k == 0) res.modes.push_back({k, mode});
    last_mode = mode;
    if (mode == Mode::kFault && res.mcu_fault_period < 0) {
      res.mcu_fault_period = k;
      res.mcu_fault_cause = remote.status().fault_cause;
    }
    if (res.mcu_fault_period >= 0) {
      double d = 0;
      if (!same_command(r.command, remote.safe(), d)) res.safe_after_fault = false;
    }
    stop_pil.update(mode, tr.x0);
    if (ref && ref->step()) {
      const Mode rm = ref->controller().status().mode;
      if (rm != last_ref_mode || k == 0) res.ref_modes.push_back({k, rm});
      last_ref_mode = rm;
      if (rm != mode) {
        ++res.mode_mismatches;
        if (res.first_mode_mismatch < 0) res.first_mode_mismatch = k;
      }
      if (!same_command(r.command, ref->actuator().last_command(), res.max_command_diff)) {
        ++res.command_mismatches;
        if (res.first_command_mismatch < 0) res.first_command_mismatch = k;
      }
      ActuatorTruth rt;
      ref->actuator().truth(rt);
      res.max_x0_diff = std::max(res.max_x0_diff, std::abs(rt.x0 - tr.x0));
      stop_ref.update(rm, rt.x0);
    }
  }
  res.fall_detected = stop_pil.detected;
  res.stop_distance = stop_pil.distance();
  res.ref_stop_distance = stop_ref.distance();

  // A host-side link failure: the host holds the safe command; stop sending so that the MCU's
  // read times out (kFaultCommLost), and check that it reports Fault with the safe command.
  long expected = res.periods;
  if (remote.failed()) {
    link::ControllerStatus st;
    Command<float> cmd;
    if (remote.confirm_mcu(st, cmd)) {
      ++expected;
      res.mcu_fault_cause = st.fault_cause;
      if (static_cast<Mode>(st.mode) == Mode::kFault) res.mcu_fault_period = res.periods;
      double d = 0;
      if (!same_command(cmd, remote.safe(), d)) res.safe_after_fault = false;
    } else {
      res.error = "pil: the MCU did not answer after the host's link error";
    }
  }
  res.out_frames_bad = remote.bad_frames();
  res.wall_time = seconds_since(t0);

  link::EndOfRun end;
  end.periods = static_cast<std::uint32_t>(expected);
  std::array<std::uint8_t, link::kMaxFrameSize> buf{};
  link::FrameEncoder enc;
  const std::size_t n = enc.encode(end, buf.data(), buf.size());
  const std::uint8_t resync = 0x00u;  // ends any partial frame first (after a truncation)
  (void)q.send(&resync, 1);
  (void)q.send(buf.data(), n);
  res.qemu_status = q.wait(opt.icount ? 60.0 : 10.0);
  res.mcu_output = q.output();
  if (res.error.empty() && res.qemu_status != 0) {
    res.error = "pil: the image exited with status " + std::to_string(res.qemu_status);
  }
  res.ok = res.error.empty();
  return res;
}

}  // namespace dualmotor::pil
