#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Exact instructions per LiftController step on the M4F, per mode, from a QEMU trace of the
firmware `bench` image (bench/M4F.md): every instruction executed between the bench's two SysTick
reads around `ctl.step()` (no SysTick quantisation). Usage:

    qemu-system-arm -M mps2-an386 -display none -monitor none -serial none -icount shift=0 \
        -chardev stdio,id=shc -semihosting-config enable=on,target=native,chardev=shc \
        -kernel build/fw/bench.elf -d exec,nochain,in_asm -D /tmp/q.log
    python3 bench/m4f_trace.py /tmp/q.log

The log is about 400 MB. The mode of each step is the one after it, from the bench scenario's
fixed transitions (steps 350, 1138, 1565, 2338, 2650), as the bench image itself counts.

    python3 bench/m4f_trace.py /tmp/q.log --split SafetyMonitor

also splits each mode's mean into the instructions of functions whose mangled name contains the
given text and the rest, and leaves interrupt handlers (`*_Handler`) out of both (a tick that
lands inside a SysTick read would otherwise count as a second read). The functions must be out
of line: for the safety monitor, build a copy of the tree with `__attribute__((noinline))` on
`SafetyMonitor::step` (and, where they exist, `screen` and `supervise`); docs/performance.md,
"The step without the safety monitor".
"""
import collections
import re
import sys

log = sys.argv[1]
split = sys.argv[3] if len(sys.argv) > 3 and sys.argv[2] == '--split' else None
CNT = '_ZN9dualmotor2fw12SysTickClock6countsEv'
trace = re.compile(r'^Trace \d+: (0x[0-9a-f]+) \[[0-9a-f]+/([0-9a-f]+)/[^\]]*\] (\S+)')
cnt = {}; cur_n = 0; in_block = False; pending = None
wins = []; acc = 0; prev = None; calls = 0
mon = []; macc = 0
with open(log, errors='replace') as f:
    for line in f:
        if line.startswith('IN: '):
            cur_n = 0; in_block = True; continue
        if in_block:
            if line.startswith('0x'): cur_n += 1; continue
            if line.strip() == '': in_block = False; pending = cur_n; continue
        m = trace.match(line)
        if not m: continue
        host, sym = m.group(1), m.group(3)
        if pending is not None: cnt[host] = pending; pending = None
        n = cnt.get(host, 0)
        if split and sym.endswith('_Handler'): continue
        if sym == CNT and prev != CNT:
            calls += 1
            wins.append(acc); acc = 0
            mon.append(macc); macc = 0
        elif sym != CNT:
            acc += n
            if split and split in sym: macc += n
        prev = sym
# wins[i] = instructions between counts call i-1's exit and call i's entry (i >= 1).
# calls: 6 calibration + t0, t1 = 8; then c0, c1, l0, l1 per iteration
loop = wins[9:]
per_iter = 4
step = [loop[i * per_iter] for i in range(2800)]
mstep = [mon[9:][i * per_iter] for i in range(2800)]
def mode(k):
    if k < 350: return 'Transfer'
    if k < 1138: return 'Assistance'
    if k < 1565: return 'FallArrest'
    if k < 2338: return 'FallRecovery'
    if k < 2650: return 'Transfer'
    return 'Fault'
print('counts() calls', calls, 'expected', 8 + 4 * 2800)
s = collections.defaultdict(list)
ms = collections.defaultdict(list)
for i, n in enumerate(step):
    s[mode(i)].append(n); ms[mode(i)].append(mstep[i])
if split: print(f'mode steps mean max | in {split} | the rest')
for md in ['Transfer', 'Assistance', 'FallArrest', 'FallRecovery', 'Fault']:
    v = s[md]; w = ms[md]
    extra = f' | {sum(w)/len(w):.1f} | {(sum(v)-sum(w))/len(v):.1f}' if split else ''
    print(f'{md} {len(v)} {sum(v)/len(v):.1f} {max(v)}{extra}')
extra = f' | {sum(mstep)/len(mstep):.1f} | {(sum(step)-sum(mstep))/len(step):.1f}' if split else ''
print(f'all {len(step)} {sum(step)/len(step):.1f} {max(step)}{extra}')
