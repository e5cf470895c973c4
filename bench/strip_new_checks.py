#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Measurement only: removes from a COPY of the source tree the per-period functions that issues 13
and 14 added to LiftController::step after bc01d98, so that the refactored step (issue 10) can be
compared like for like with bc01d98's. Never run it on a working tree you want to keep.

    python3 bench/strip_new_checks.py COPY

What it removes (each is new safety function, not the refactor's plumbing):
- SafetyMonitor::screen() (issue 13: NaN load-cell samples, encoder spikes and mismatches): the
  controller reads the raw measurements instead;
- SafetyMonitor::supervise() and the Supervision it is given (issue 13: EM1 tracking, strap slack);
- the load-cell saturation tolerance (issue 13) and the EM2 fall allowance (issue 14) set each
  period;
- the fall arrest's brake check, escalation, brake proof, lowering and brake fault (issue 13,
  case 17), and the saturation bit and fault they raise;
- the paper detector's peak hold for the height lost (issue 14).
What stays: everything bc01d98 also did, in the refactored form, and the smaller issue 12/13
additions that are not worth a patch (the top travel and overload limits of TransferMode, the
saturated-cell speed, the combined passes() test's screening flag).

Each edit is an exact text replacement; the script stops with the text it did not find when the
code has moved on (update the patterns, not the tree). bench/like_for_like.sh uses it.
"""
import sys

root = sys.argv[1] if len(sys.argv) > 1 else sys.exit(__doc__)


def read(path):
    with open(f'{root}/{path}', encoding='utf-8') as f:
        return f.read()


def write(path, text):
    with open(f'{root}/{path}', 'w', encoding='utf-8') as f:
        f.write(text)


def replace(path, pairs):
    s = read(path)
    for old, new in pairs:
        if old not in s:
            sys.exit(f'strip_new_checks: {path}: not found: {old[:70]!r}')
        s = s.replace(old, new, 1)
    write(path, s)


def cut(path, start, end, repl):
    """Replaces the text from `start` up to and including the first `end` after it."""
    s = read(path)
    i = s.find(start)
    j = s.find(end, i) if i >= 0 else -1
    if i < 0 or j < 0:
        sys.exit(f'strip_new_checks: {path}: not found: {start[:70]!r} ... {end[:40]!r}')
    write(path, s[:i] + repl + s[j + len(end):])


safety = 'include/dualmotor/control/safety.hpp'
cut(safety, 'Measurements<S> screen(const Measurements<S>& raw) noexcept {', '    return m;\n  }\n',
    'Measurements<S> screen(const Measurements<S>& raw) noexcept { return raw; }\n')
cut(safety, 'const SafetyFault& supervise(const Supervision<S>& in, S dt) noexcept {',
    '    return latched_;\n  }\n',
    'const SafetyFault& supervise(const Supervision<S>& in, S dt) noexcept {\n'
    '    (void)in;\n    (void)dt;\n    return latched_;\n  }\n')

lc = 'include/dualmotor/control/lift_controller.hpp'
replace(lc, [('    const Measurements<S> m = safety_.screen(raw);',
              '    const Measurements<S>& m = raw;')])
cut(lc, '    const bool w2_fast_down', ': S(0));\n', '')
cut(lc, '    Supervision<S> sup;', 'safety_.supervise(sup, dt);\n', '')
cut(lc, '    safety_.tolerate_force_saturation(', ');\n', '')
cut(lc, '    if (fsm_.mode() == Mode::kFallArrest && arrest_.last().brake_fault) {',
    '      return safe_command(cfg_.brake);\n    }\n', '')

fa = 'include/dualmotor/control/fall.hpp'
replace(fa, [
    ('    if (is_finite(in.x0)) x_last_ = in.x0;\n', ''),
    ('        if (!check_.escalated) em2_loop(in.v0, o);\n        check_brake(in, o, h);\n'
     '        if (check_.escalated) escalate(in, o, h);\n', '        em2_loop(in.v0, o);\n'),
    ('          if (check_.escalated && check_ramp_) w1_ref_ = w1_esc_;\n', ''),
    ('        if (check_.escalated) rate = em1_limit_accel_;  // no brake: EM1 to rest at its limit\n',
     ''),
    ('        if (!check_.escalated && (cfg_.method == ArrestLaw::kPlanner || !cfg_.law.max_force)) {',
     '        if (cfg_.method == ArrestLaw::kPlanner || !cfg_.law.max_force) {'),
    (' &&\n                          (!check_.escalated || proof_ == Proof::kPassed);', ';'),
    ('    if (check_.escalated && phase_ != FallPhase::kStopped) give_up(o, h);\n', ''),
    ('    o.brake_ineffective = check_.escalated;\n', ''),
])
cut(fa, '        if (check_.escalated) {\n          // EM2 keeps the patient;',
    '        } else {\n          em2_loop(in.v0, o);\n        }\n', '        em2_loop(in.v0, o);\n')

lm = 'include/dualmotor/control/lift_modes.hpp'
replace(lm, [('    if (last_.brake_ineffective) sat |= kSatBrakeIneffective;\n', '')])
cut(lm, '    if (is_finite(in.x0)) {\n      const S sunk', '      have_peak_ = true;\n    }\n', '')
print(f'strip_new_checks: {root}: issue 13/14 per-period functions removed')
