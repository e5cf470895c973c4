#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Exact instructions per LiftController step on the M4F, per mode, from a QEMU trace of the
firmware `bench` image (bench/M4F.md): every instruction executed between the bench's two SysTick
reads around `ctl.step()` (no SysTick quantisation). Interrupt handlers (`*_Handler`) are left
out: a tick that lands inside a SysTick read would otherwise count as a second read. Usage:

    firmware/tools/run-qemu.sh build/fw/bench.elf /dev/null -d exec,nochain,in_asm -D /tmp/q.log
    python3 bench/m4f_trace.py /tmp/q.log

The log is about 400 MB (a FIFO works: bench/like_for_like.sh uses one). The mode of each step is
the one after it, from the bench scenario's fixed transitions (steps 350, 1138, 1565, 2338,
2650), as the bench image itself counts. Like-for-like comparisons with an older tree:
bench/like_for_like.sh.
"""
import collections
import re
import sys

log = sys.argv[1]
CNT = '_ZN9dualmotor2fw12SysTickClock6countsEv'
trace = re.compile(r'^Trace \d+: (0x[0-9a-f]+) \[[0-9a-f]+/([0-9a-f]+)/[^\]]*\] (\S+)')
cnt = {}; cur_n = 0; in_block = False; pending = None
wins = []; acc = 0; prev = None; calls = 0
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
        if sym.endswith('_Handler'): continue
        if sym == CNT and prev != CNT:
            calls += 1
            wins.append(acc); acc = 0
        elif sym != CNT:
            acc += n
        prev = sym
# wins[i] = instructions between counts call i-1's exit and call i's entry (i >= 1).
# calls: 6 calibration + t0, t1 = 8; then c0, c1, l0, l1 per iteration
loop = wins[9:]
per_iter = 4
step = [loop[i * per_iter] for i in range(2800)]
def mode(k):
    if k < 350: return 'Transfer'
    if k < 1138: return 'Assistance'
    if k < 1565: return 'FallArrest'
    if k < 2338: return 'FallRecovery'
    if k < 2650: return 'Transfer'
    return 'Fault'
print('counts() calls', calls, 'expected', 8 + 4 * 2800)
if calls != 8 + 4 * 2800:
    sys.exit('m4f_trace: the SysTick reads do not match the bench loop; the windows would be wrong')
s = collections.defaultdict(list)
for i, n in enumerate(step):
    s[mode(i)].append(n)
for md in ['Transfer', 'Assistance', 'FallArrest', 'FallRecovery', 'Fault']:
    v = s[md]
    print(f'{md} {len(v)} {sum(v)/len(v):.1f} {max(v)}')
print(f'all {len(step)} {sum(step)/len(step):.1f} {max(step)}')
