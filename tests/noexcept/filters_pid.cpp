// SPDX-License-Identifier: MIT
// Compiled with -fno-exceptions -fno-rtti: filters and PID for float and double.
#include <dualmotor/control/filters.hpp>
#include <dualmotor/control/pid.hpp>

namespace {
template <typename S>
S exercise_filters_pid() {
  dualmotor::LowPass1<S> lp1;
  dualmotor::LowPass2<S> lp2;
  dualmotor::HighPass1<S> hp1;
  dualmotor::Derivative<S> der;
  dualmotor::Pid<S> pid;
  lp1.reset();
  lp2.reset();
  hp1.reset();
  der.reset();
  pid.reset();
  pid.enable(S(0.1));
  pid.reset_to(S(0.1), S(0));
  const auto out = pid.step(S(1), S(0), S(0), S(0.004));
  dualmotor::Validation v;
  lp2.config().validate_rate(v, "q", S(0.004));
  return lp1.step(S(1), S(0.004)) + lp2.step(S(1), S(0.004)) + hp1.step(S(1), S(0.004)) +
         der.step(S(1), S(0.004)) + out.output + (pid.config().validate().ok() ? S(1) : S(0)) +
         (lp1.config().validate().ok() ? S(1) : S(0)) + (v.ok() ? S(1) : S(0));
}
}  // namespace

float dualmotor_noexcept_filters_pid_float() { return exercise_filters_pid<float>(); }
double dualmotor_noexcept_filters_pid_double() { return exercise_filters_pid<double>(); }
