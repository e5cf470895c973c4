#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""docs/performance.md from the benchmark JSON (scripts/bench.sh writes it; `make bench` runs
both). One command:

    python3 scripts/perf_report.py --json build/release/bench/json --build build/release \
        --out docs/performance.md

Reads the Google Benchmark JSON files (bench_*.json, aggregates of repetitions), the callgrind
instruction counts (callgrind_{float,double}.txt + .bench.json) and the Python comparison
(python.json); writes the tables, the machine, the ratios, the targets and the Cortex-M4F
estimate. The M4F measurements come from bench/M4F.md and the profiling notes from
bench/PROFILING.md (both appended verbatim).
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import re
import subprocess
import sys

# Cortex-M4F model for the estimate (see the text written under "Cortex-M4F estimate").
M4_HZ = 168e6
CPI_LO, CPI_HI = 1.1, 1.8          # cycles per (Thumb-2) instruction, straight-line FP code
ISA_LO, ISA_HI = 0.8, 1.5          # Thumb-2 instructions per x86-64 instruction (excl. libm)
LIBM_CYC_LO, LIBM_CYC_HI = 60, 250  # cycles per tanhf/expm1f/expf call on an M4F (newlib/CMSIS)
LIBM_FUNCS = ("tanhf", "expm1f", "expf", "logf", "sqrtf", "tanh", "expm1", "exp", "log", "sqrt",
              "__tanhf", "__expm1f", "__expf", "__ieee754_expf", "__ieee754_exp")


def load(path):
    with open(path) as f:
        return json.load(f)


def aggregates(doc):
    """name -> {'median': entry, 'mean': entry, 'stddev': entry} (or the single run)."""
    out = {}
    for b in doc.get("benchmarks", []):
        name = b.get("run_name", b["name"])
        kind = b.get("aggregate_name", "single") if b.get("run_type") == "aggregate" else "single"
        out.setdefault(name, {})[kind] = b
    return out


def pick(agg, kind="median"):
    return agg.get(kind) or agg.get("single") or agg.get("mean")


def ns(entry, key="cpu_time"):
    unit = entry.get("time_unit", "ns")
    f = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[unit]
    return entry[key] * f


def fmt(x, digits=1):
    if x is None:
        return "n/a"
    if abs(x) >= 1e4:
        return f"{x:,.0f}"
    return f"{x:.{digits}f}"


def machine(build):
    info = {}
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in lscpu.splitlines():
            k, _, v = line.partition(":")
            info[k.strip()] = v.strip()
    except OSError:
        pass
    cache = {}
    cc = os.path.join(build, "CMakeCache.txt")
    if os.path.exists(cc):
        for line in open(cc):
            m = re.match(r"([A-Za-z_]+):[A-Z]+=(.*)", line.strip())
            if m:
                cache[m.group(1)] = m.group(2)
    compiler = cache.get("CMAKE_CXX_COMPILER", "c++")
    try:
        ver = subprocess.run([compiler, "--version"], capture_output=True, text=True,
                             check=False).stdout.splitlines()[0]
    except (OSError, IndexError):
        ver = compiler
    bt = cache.get("CMAKE_BUILD_TYPE", "?")
    flags = (cache.get("CMAKE_CXX_FLAGS", "") + " " +
             cache.get(f"CMAKE_CXX_FLAGS_{bt.upper()}", "")).strip()
    return {
        "cpu": info.get("Model name", "?") + f" (family {info.get('CPU family', '?')}, model "
               f"{info.get('Model', '?')}, stepping {info.get('Stepping', '?')})",
        "cores": info.get("CPU(s)", "?"),
        "threads_per_core": info.get("Thread(s) per core", "?"),
        # lscpu names the vendor when it can; a guest whose vendor is hidden still has the flag.
        "hypervisor": info.get("Hypervisor vendor") or (
            "yes, vendor not reported" if "hypervisor" in info.get("Flags", "").split()
            else "none"),
        "compiler": ver,
        "build_type": bt,
        "flags": flags,
    }


def callgrind_counts(out_path):
    """(total Ir, {libm function: calls}, {libm function: inclusive Ir}) from a callgrind
    output file (events: Ir)."""
    if not os.path.exists(out_path):
        return None, {}, {}
    names = {}
    callee = caller = None
    calls, incl = {}, {}
    total = None
    pending = None
    for line in open(out_path, errors="replace"):
        if line.startswith(("fn=", "cfn=")):
            key, _, rest = line.rstrip("\n").partition("=")
            m = re.match(r"\((\d+)\)(?: (.*))?", rest)
            if m:
                if m.group(2):
                    names[m.group(1)] = m.group(2)
                name = names.get(m.group(1), "")
            else:
                name = rest
            if key == "cfn":
                callee = name.split("@")[0]
            else:
                caller = name.split("@")[0]
            continue
        if line.startswith("calls="):
            pending = int(line.split("=")[1].split()[0])
            continue
        if pending is not None:
            # The cost line after calls=: "<position> <inclusive Ir>".
            parts = line.split()
            # Calls made from the library's code only (tanhf calling expm1f is one call).
            if callee in LIBM_FUNCS and caller not in LIBM_FUNCS:
                calls[callee] = calls.get(callee, 0) + pending
                if len(parts) >= 2:
                    incl[callee] = incl.get(callee, 0) + int(parts[1])
            pending = None
            continue
        if line.startswith("summary:") or line.startswith("totals:"):
            total = int(line.split()[1])
    return total, calls, incl


PY_LABELS = {
    "pid_binding": "Pid.step() through the bindings",
    "pid_python": "Pid.step(), pure Python (dmref.Pid)",
    "force_binding": "ForceController.step() through the bindings (b + c + e)",
    "force_python": "ForceController.step(), pure Python (dmref.ForceController)",
    "step_binding": "one physics step through the bindings: SimulatedActuator.advance(dt_physics)",
    "step_python": "one physics step's mechanics, pure Python (dmref.Mechanics)",
    "scenario_run": "whole scenario through the bindings: ScenarioRunner.run() (C++ loop)",
}


def python_section(p, runs):
    """The "Python" section from bench_python.py's JSON (method 2: blocks, one physics step
    and the whole scenario through the bindings) and, for the binding overhead, the C++
    figures of the Google Benchmark suites (another run)."""
    L = []
    w = L.append
    w("## Python")
    w("")
    if p.get("method") != 2:
        w("python.json is from the previous method (whole-trial pure-Python transcription); "
          "re-run bench/python/bench_python.py.")
        w("")
        return L
    r, c = p["results"], p["context"]
    w(f"bench/python/bench_python.py, one run ({c.get('cpu', '?')}, {c.get('cpus', '?')} CPUs; "
      f"Python {c['python']}, load average at start "
      f"{', '.join(f'{x:.2f}' for x in c['load_avg'])}), best of {c['repeat']} repetitions of "
      f"{c['calls']} calls per block/step figure; the scenario is the {c['duration_s']:.0f} s "
      f"complete trial at {c['control_rate_hz']:.0f} Hz / {c['physics_rate_hz']:.0f} Hz. The "
      "pure-Python reference (bench/python/dmref.py) is limited to the blocks and the "
      "physics step compared here; tests/python/test_bench_python_equivalence.py checks it "
      "against the bindings to 1e-9 over seeded random cases. The pure-Python physics step is "
      "the plant's mechanics only (strap, free velocity, brake stick/slip, positions) fed with "
      "the drivers', friction lines' and servo's outputs recorded from the binding, while the "
      "binding's step also runs those sub-models, the patient and the sensors: its ratio is a "
      "lower bound.")
    w("")
    w("| what | per call | real-time factor |")
    w("| --- | --- | --- |")
    for k, label in PY_LABELS.items():
        if k not in r:
            continue
        per = r[k]["per_call_ns"]
        per_s = f"{per / 1e3:.2f} µs" if per >= 1e3 else f"{per:.0f} ns"
        rt = p.get("real_time_factor", {}).get(k)
        w(f"| {label} | {per_s} per {r[k]['per']} | {fmt(rt, 0) + '×' if rt else '-'} |")
    w("")
    w("| ratio | value |")
    w("| --- | --- |")
    for k, v in p["ratios"].items():
        w(f"| {k} (same run) | {v:.2f} |")
    for key, cname, label in (("pid_binding", "BM_Pid<double>", "Pid.step()"),
                              ("step_binding", "BM_PlantStep", "physics step")):
        agg = runs.get(cname)
        if agg and key in r:
            w(f"| {label}: binding / C++ ({cname}, bench suites, another run) | "
              f"{r[key]['per_call_ns'] / ns(pick(agg)):.1f} |")
    agg = runs.get("BM_CompleteTrial60s<double>/real_time")
    if agg and "scenario_run" in r:
        e = pick(agg)
        cpp = ns(e, "real_time") / (c["duration_s"] * c["control_rate_hz"])
        w(f"| scenario: ScenarioRunner.run() from Python / BM_CompleteTrial60s<double> "
          f"(another run) | {r['scenario_run']['per_call_ns'] / cpp:.2f} |")
    w("")
    return L


def main(argv=None):
    ap = argparse.ArgumentParser(description="docs/performance.md from the benchmark JSON")
    ap.add_argument("--json", default="build/release/bench/json")
    ap.add_argument("--build", default="build/release")
    ap.add_argument("--out", default="docs/performance.md")
    ap.add_argument("--notes", default=os.path.join(os.path.dirname(__file__), "..", "bench",
                                                    "PROFILING.md"))
    a = ap.parse_args(argv)

    runs = {}
    ctx = None
    suite_load = {}
    for p in sorted(glob.glob(os.path.join(a.json, "bench_*.json"))):
        d = load(p)
        ctx = ctx or d.get("context", {})
        suite_load[os.path.basename(p)[:-5]] = d.get("context", {}).get("load_avg", [])
        runs.update(aggregates(d))
    if not runs:
        sys.exit(f"perf_report: no bench_*.json in {a.json} (run scripts/bench.sh)")
    mach = machine(a.build)
    L = []
    w = L.append
    w("<!-- Generated by scripts/perf_report.py from the benchmark JSON; do not edit. -->")
    w("# Performance")
    w("")
    w("Measured with `make bench` (scripts/bench.sh: Release build, Google Benchmark, "
      "callgrind, the Python comparison); this page is generated from the JSON by "
      "`python3 scripts/perf_report.py`. Times are CPU time per call, the **median of the "
      "repetitions** (± the standard deviation of the repetitions); every benchmark also "
      "reports allocations per call (all 0).")
    w("")
    w("## Machine and conditions")
    w("")
    reps = None
    for v in runs.values():
        m = v.get("median")
        if m and "repetitions" in m:
            reps = m["repetitions"]
            break
    la = ctx.get("load_avg", []) if ctx else []
    w("| | |")
    w("| --- | --- |")
    w(f"| CPU | {mach['cpu']} ({mach['cores']} cores, {mach['threads_per_core']} thread/core, "
      f"hypervisor: {mach['hypervisor']}) |")
    if ctx:
        w(f"| clock (Google Benchmark) | {ctx.get('mhz_per_cpu', '?')} MHz, "
          f"{ctx.get('num_cpus', '?')} CPUs |")
        w(f"| date | {ctx.get('date', '?')} |")
        w(f"| load average at start | {', '.join(f'{x:.2f}' for x in la)} |")
        w("| load average (1 min) at the start of each suite | " +
          ", ".join(f"{k} {v[0]:.2f}" for k, v in suite_load.items() if v) +
          " (the benchmarks themselves load one core: ~1.0 means the machine was otherwise "
          "idle; above that, other people's jobs were running on the second core) |")
    lt = os.path.join(a.json, "load.txt")
    if os.path.exists(lt):
        for line in open(lt):
            line = line.strip()
            if line:
                k, _, v = line.partition(":")
                w(f"| {k.strip()} | {v.strip()} |")
    w(f"| compiler | {mach['compiler']} |")
    w(f"| build | {mach['build_type']}, flags `{mach['flags']}` (no -march: generic x86-64) |")
    w(f"| repetitions | {reps if reps else 1} per benchmark, pinned with taskset to one core |")
    if ctx and ctx.get("library_build_type") == "debug":
        w("| note | the distribution's libbenchmark reports itself as a debug build: this "
          "affects the harness's own loop, not the code measured |")
    w("")

    def row(name, label=None):
        agg = runs.get(name)
        if not agg:
            return None
        e = pick(agg)
        sd = agg.get("stddev")
        s = f" ± {fmt(ns(sd))}" if sd else ""
        allocs = e.get("allocs_per_iter")
        return f"| {label or name} | {fmt(ns(e))}{s} | {fmt(allocs, 0) if allocs is not None else '-'} |"

    # ---- lift controller per mode ----
    w("## Lift controller: full step per mode")
    w("")
    w("`LiftController::step` replayed over the recorded inputs of the 60 s complete trial "
      "(1 kHz control, 10 kHz physics, sensor noise, slow load cell): for each mode, the "
      "controller is taken as it was at the start of the longest stretch of that mode and the "
      "stretch is replayed cyclically (bench/bench_lift_controller.cpp).")
    w("")
    w("| mode | double [ns] | float [ns] | allocs |")
    w("| --- | --- | --- | --- |")
    cases = ["transfer", "assistance_open_loop", "assistance_friction_comp",
             "assistance_friction_comp_offset", "assistance_pid", "assistance_dob",
             "assistance_friction_offset_dob", "fall_arrest", "fall_recovery", "fault"]
    for c in cases:
        d = runs.get(f"BM_LiftStep<double>/{c}")
        f = runs.get(f"BM_LiftStep<float>/{c}")
        if not d and not f:
            continue
        cell = []
        for agg in (d, f):
            if not agg:
                cell.append("n/a")
                continue
            e = pick(agg)
            sd = agg.get("stddev")
            cell.append(fmt(ns(e)) + (f" ± {fmt(ns(sd))}" if sd else ""))
        al = pick(d or f).get("allocs_per_iter", 0)
        w(f"| {c.replace('_', ' ')} | {cell[0]} | {cell[1]} | {fmt(al, 0)} |")
    w("")

    # ---- latency ----
    worst = {}
    for sc in ("double", "float"):
        best = None
        for c in cases:
            agg = runs.get(f"BM_LiftStep<{sc}>/{c}")
            if agg:
                v = ns(pick(agg))
                if best is None or v > best[0]:
                    best = (v, c)
        if best:
            worst[sc] = best
    if worst:
        w("Slowest mode: " + "; ".join(f"{sc} {fmt(v)} ns ({c.replace('_', ' ')})"
                                       for sc, (v, c) in worst.items()) + ".")
        w("")
    w("## Latency distribution of the full step")
    w("")
    w("Every step of the 60 s complete trial (all modes, 59 987 steps) timed individually, 10 "
      "passes per repetition (~600 000 samples): `lfence; rdtsc` before and `rdtscp; lfence` "
      "after the call, converted with the TSC rate calibrated against steady_clock; the timer's "
      "own cost (median of an empty window, reported) is subtracted. Cross-check: the median of "
      "per-batch means over batches of 64 steps timed with steady_clock (no per-step "
      "overhead). Percentiles are the median over the repetitions. The maximum is dominated by "
      "interrupts and by the other load on the shared machine (a preempted step), not by the "
      "code: it is reported, not a target.")
    w("")
    w("| scalar | median [ns] | p99 [ns] | p99.9 [ns] | max [ns] | mean [ns] | batch-64 median [ns] | timer overhead [ns] |")
    w("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for s in ("double", "float"):
        agg = runs.get(f"BM_LiftStepLatency<{s}>/iterations:10")
        if not agg:
            continue
        e = pick(agg)
        w(f"| {s} | {fmt(e['median_ns'])} | {fmt(e['p99_ns'])} | {fmt(e['p99_9_ns'])} | "
          f"{fmt(e['max_ns'])} | {fmt(e['mean_ns'])} | {fmt(e['batch64_median_ns'])} | "
          f"{fmt(e['timer_overhead_ns'])} |")
    w("")

    # ---- blocks ----
    w("## Blocks")
    w("")
    w("Each block's step with inputs cycling through 4096 pseudo-random values in realistic "
      "ranges (bench/bench_blocks.cpp); 1 ms period.")
    w("")
    w("| block | double [ns] | float [ns] |")
    w("| --- | --- | --- |")
    blocks = []
    for name in runs:
        m = re.match(r"BM_(\w+?)(<double>|/double|<float>)?(/.*)?$", name)
        if not name.startswith("BM_") or "LiftStep" in name or "Plant" in name or \
                "Sim" in name or "Closed" in name or "Trial" in name or "Dynamics" in name or \
                "Validate" in name:
            continue
        base = re.sub(r"<(double|float)>", "", name)
        if base not in blocks:
            blocks.append(base)
    for b in blocks:
        cells = []
        for s in ("double", "float"):
            nm = b.replace("BM_ForceController/", f"BM_ForceController<{s}>/")
            if nm == b:
                nm = f"{b}<{s}>"
            agg = runs.get(nm)
            cells.append(fmt(ns(pick(agg)), 1) if agg else "n/a")
        w(f"| {b[3:]} | {cells[0]} | {cells[1]} |")
    w("")

    # ---- simulator ----
    w("## Simulator")
    w("")
    w("Driven by the commands recorded in the 60 s complete trial (every regime: brake stuck "
      "and slipping, assistance, free fall, contact). A control period is 10 physics steps "
      "plus sensor sampling; the closed-loop period adds the controller and the recorder; the "
      "complete trial is the ScenarioRunner over 60 s at 1 kHz / 10 kHz (the runner is built "
      "outside the timed region), wall-clock time.")
    w("")
    w("| benchmark | time | allocs |")
    w("| --- | --- | --- |")
    for name, label in (("BM_PlantStep", "one physics step [ns]"),
                        ("BM_SimControlPeriod<double>", "one control period, double [ns]"),
                        ("BM_SimControlPeriod<float>", "one control period, float [ns]"),
                        ("BM_ClosedLoopPeriod<double>", "closed-loop period, double [ns]"),
                        ("BM_ClosedLoopPeriod<float>", "closed-loop period, float [ns]")):
        r = row(name, label)
        if r:
            w(r)
    rtf = {}
    for s in ("double", "float"):
        agg = runs.get(f"BM_CompleteTrial60s<{s}>/real_time")
        if agg:
            e = pick(agg)
            rtf[s] = e["real_time_factor"]
            cpu_ms = ns(e, "cpu_time") / 1e6
            w(f"| 60 s complete trial, {s} [ms] | {fmt(ns(e, 'real_time') / 1e6)} wall-clock "
              f"(real-time factor **{fmt(e['real_time_factor'], 0)}×**); CPU time "
              f"{fmt(cpu_ms)} ms ({fmt(60e3 / cpu_ms, 0)}×) | "
              f"{fmt(e.get('allocs_per_iter', 0), 0)} |")
    w("")

    # ---- measured on the M4F (bench/M4F.md, verbatim) ----
    m4f = os.path.join(os.path.dirname(__file__), "..", "bench", "M4F.md")
    if os.path.exists(m4f):
        with open(m4f, encoding="utf-8") as f:
            lines = f.read().splitlines()
        w("\n".join(x for x in lines if not x.startswith("<!--")).strip("\n"))
        w("")

    # ---- instruction counts and M4F ----
    w("## Instruction counts and a Cortex-M4F @ 168 MHz estimate")
    w("")
    ic = {}
    for s in ("float", "double", "float_assist_combo"):
        total, calls, incl = callgrind_counts(os.path.join(a.json, f"callgrind_{s}.out"))
        bj = os.path.join(a.json, f"callgrind_{s}.bench.json")
        steps = None
        if os.path.exists(bj):
            for b in load(bj).get("benchmarks", []):
                steps = b.get("steps_per_pass", steps)
        if total and steps:
            ic[s] = (total / steps, sum(incl.values()) / steps, sum(calls.values()) / steps,
                     calls)
    if ic:
        w("callgrind (valgrind 3.19) over one replay pass of the whole 60 s trial "
          "(`replay_pass`, bench/bench_latency.cpp): x86-64 instructions per full step, "
          "averaged over all modes, and the part spent inside libm.")
        w("")
        w("| step | instructions / step | of which in libm | libm calls / step | libm calls in the pass |")
        w("| --- | --- | --- | --- | --- |")
        label = {"float": "float, whole trial (all modes)",
                 "double": "double, whole trial (all modes)",
                 "float_assist_combo": "float, Assistance with b+c+e (the most expensive mode)"}
        for s, (per, lib, ncalls, calls) in ic.items():
            detail = ", ".join(f"{k} {v}" for k, v in sorted(calls.items())) or "none"
            w(f"| {label[s]} | {fmt(per, 0)} | {fmt(lib, 0)} | {ncalls:.3f} | {detail} |")
        w("")
    est = {k: v for k, v in ic.items() if k.startswith("float")}
    if est:
        w("**Method.** The estimate scales the measured x86-64 instruction count of the "
          "`float` step, which is what firmware would run: (1) instructions outside libm × "
          f"{ISA_LO}–{ISA_HI} Thumb-2 instructions per x86-64 instruction (both are "
          "load/store-and-operate code here; Thumb-2 needs more instructions for 32-bit "
          "constants and fewer for compare-and-branch) × a CPI of "
          f"{CPI_LO}–{CPI_HI} for the M4F (single-cycle FPU add/mul/MAC, 2-cycle loads, "
          "14-cycle VDIV/VSQRT, branches 1–3 cycles, flash wait states mostly hidden by the "
          "STM32F4 ART accelerator); (2) plus each libm call made by the library (counted by "
          "callgrind from the caller side; callgrind attributes the out-of-line part of "
          "`ForceController::step` twice per call, so this count is up to 2× high, which only "
          "raises the upper bound) "
          f"at {LIBM_CYC_LO}–{LIBM_CYC_HI} cycles on an M4F (tanhf/expm1f in "
          "newlib or a CMSIS-DSP-style approximation). The result is a range, not a "
          "measurement: the uncertainty is about a factor 2 either way (instruction "
          "selection, the compiler's use of VFMA, memory placement of the state in "
          "RAM/CCM), and it must be confirmed on the target with the DWT cycle counter.")
        w("")
        w("| float step | cycles (low – high) | µs at 168 MHz | share of a 1 kHz period | "
          "share of a 250 Hz period |")
        w("| --- | --- | --- | --- | --- |")
        for k, (per, lib, calls, _) in est.items():
            core = per - lib
            lo = core * ISA_LO * CPI_LO + calls * LIBM_CYC_LO
            hi = core * ISA_HI * CPI_HI + calls * LIBM_CYC_HI
            name = "average over the trial" if k == "float" else "Assistance, b+c+e (worst mode)"
            w(f"| {name} | {fmt(lo, 0)} – {fmt(hi, 0)} | {lo / M4_HZ * 1e6:.1f} – "
              f"{hi / M4_HZ * 1e6:.1f} | {lo / M4_HZ * 1e5:.2f} – {hi / M4_HZ * 1e5:.2f} % | "
              f"{lo / M4_HZ * 2.5e4:.2f} – {hi / M4_HZ * 2.5e4:.2f} % |")
        w("")

    # ---- python ----
    pyj = os.path.join(a.json, "python.json")
    if os.path.exists(pyj):
        L.extend(python_section(load(pyj), runs))

    # ---- targets ----
    w("## Targets (issue 6)")
    w("")
    w("| target | measured | met |")
    w("| --- | --- | --- |")
    dd = runs.get("BM_LiftStepLatency<double>/iterations:10")
    if dd:
        e = pick(dd)
        sl = worst.get("double")
        slow = f"; slowest mode {fmt(sl[0])} ns ({sl[1].replace('_', ' ')})" if sl else ""
        ok = e["median_ns"] < 100 and (not sl or sl[0] < 100)
        w(f"| full step, double, median well under 100 ns | {fmt(e['median_ns'])} ns over all "
          f"modes{slow} | {'yes' if ok else 'no'} |")
        w(f"| p99.9 < 1 µs | {fmt(e['p99_9_ns'])} ns | {'yes' if e['p99_9_ns'] < 1000 else 'no'} |")
    allocs = [pick(v).get("allocs_per_iter", 0) for v in runs.values() if pick(v)]
    w(f"| zero allocations per step | max over all benchmarks: {fmt(max(allocs), 3)} | "
      f"{'yes' if max(allocs) == 0 else 'no'} |")
    if "double" in rtf:
        w(f"| 60 s trial at 1 kHz / 10 kHz faster than 2000× real time | {fmt(rtf['double'], 0)}× "
          f"(double), {fmt(rtf.get('float'), 0)}× (float) | "
          f"{'yes' if rtf['double'] > 2000 else '**no** (see below)'} |")
    w("")
    if os.path.exists(a.notes):
        w(open(a.notes).read().rstrip())
        w("")
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as f:
        f.write("\n".join(L) + "\n")
    print(f"perf_report: wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
