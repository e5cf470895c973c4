# SPDX-License-Identifier: MIT
"""The Monte-Carlo fall-safety campaign (issue #14), on Dask ``distributed`` or locally.

A campaign is a set of *arms* (sample set x arrest law x fall detector) over the same sampled
cases; each arm's samples ``0 .. n-1`` are cut into chunks of ``chunk`` samples. One chunk is one
task: the C++ runner (``dualmotor._dualmotor._campaign_run``, no GIL) simulates its samples and
returns one numpy column per record field. Every sample is a pure function of
``(seed, set, index)``, so the records do not depend on the chunking or on the number of
workers.

Results go to a directory: one ``.npy`` file per chunk (a structured array of ``<f8`` fields,
``numpy.load(path)`` reads it without pickle) plus ``manifest.json`` (options, columns, finished
chunks), both written atomically as each chunk finishes. Running again on the same directory
skips the finished chunks; ``dualmotor campaign --out DIR`` (the C++ command line) reads and
writes the same layout and gives the same records.

Example::

    from dualmotor import campaign
    spec = campaign.CampaignSpec(samples=400, seed=1)
    campaign.run(spec, "build/campaign_run")                  # LocalCluster on this machine
    campaign.run(spec, "out", scheduler="tcp://10.0.0.5:8786")  # a running cluster
    recs = campaign.load("build/campaign_run")
    for row in campaign.summarize(recs):
        print(row)

Another robot: ``CampaignSpec(samples=400, robot="robots/alt_333_16.json")`` (a path or a
``dualmotor.Robot``; default: the built-in prototype). The robot travels to the workers as its
JSON text inside the options (the workers need no file) and, unless it is the prototype, is
part of the manifest's options, as with ``dualmotor campaign --robot FILE``: a directory is
resumed only with the same robot.

Command line: ``python3 -m dualmotor.campaign --out DIR [--robot FILE] [--scheduler ADDRESS]
...`` (docs/campaign.md).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from . import _dualmotor as _dm

SCHEMA = "dualmotor.campaign/1"
COLUMNS: List[str] = list(_dm._campaign_columns())
DTYPE = np.dtype([(c, "<f8") for c in COLUMNS])
SET_CODES = {"falls": 0, "normal": 1}
LAW_CODES = {"paper": 0, "planner": 1}
DETECTOR_CODES = {"paper_speed": 0, "predictive": 1}
FALL_TYPES = ("legs give way", "free fall", "stumble")
NORMAL_TYPES = ("sit-down", "stand-up", "walking", "recovered stumble")


def _load_robot(robot) -> "_dm.Robot":
    # A path (str or os.PathLike), a Robot, or None (the built-in prototype).
    if robot is None:
        return _dm.prototype_robot()
    if isinstance(robot, _dm.Robot):
        return _dm.Robot.from_json(robot.to_json(), "robot")  # a validated copy
    if isinstance(robot, (str, os.PathLike)):
        return _dm.load_robot(os.fspath(robot))  # ValueError naming the file and the field
    raise ValueError(f"robot must be a robot file's path or a dualmotor.Robot, not "
                     f"{type(robot).__name__}")


def _is_prototype(robot: "_dm.Robot") -> bool:
    # The prototype's mechanics under any name (the CLI's rule for the manifest).
    proto = _dm.prototype_robot()
    proto.name, proto.notes = robot.name, robot.notes
    return robot == proto


def _wire(options: dict) -> dict:
    # The options as the C++ runner takes them: a Robot becomes its JSON text.
    out = dict(options)
    if isinstance(out.get("robot"), _dm.Robot):
        out["robot"] = out["robot"].to_json()
    return out


def arms_available() -> bool:
    """True when the lift controller has the planner law and the predictive detector."""
    return bool(_dm._campaign_arms_available())


class CampaignSpec:
    """What a campaign runs.

    Parameters
    ----------
    samples : int
        Samples per arm of the falls set.
    normal_samples : int, optional
        Samples per arm of the normal-movement set (default: ``samples``).
    chunk : int
        Samples per task / per ``.npy`` file.
    sets, laws, detectors : sequence of str
        Arms: every combination runs. ``None`` for laws/detectors: all this build has.
    options : dict
        Record-defining options of the C++ runner: ``seed``, ``physics_rate`` [Hz] (default
        2000, see docs/campaign.md for its tolerance against 10 kHz), ``a_d`` [m/s^2] (the paper
        law), ``budget`` [m], ``duration`` [s], ``early_stop``, ``informed_planner``, and the
        sampled ranges as ``(min, max)``: ``mass`` [kg], ``onset_height`` [m], ``unloading``
        [N], ``brake_scale``, ``servo_delay`` [s], ``servo_rate`` [rad/s], ``detect_scale``,
        ``debounce`` [s], ``load_cell_noise`` [N], ``mass_error`` (weighing error, entered /
        true - 1); ``load_cell_fast_fraction``,
        ``encoder_fast_fraction``.
    robot : str, os.PathLike or dualmotor.Robot, optional
        The nominal robot the hardware is sampled around (its ``sim`` section is the true
        plant, its ``lift`` section the controller, identified on its own plant once per
        worker process): a robot file (``robots/*.json``) or a Robot; default: the built-in
        prototype. ValueError naming the file and the JSON path when it does not load.
    """

    samples: int = 200
    normal_samples: Optional[int] = None
    chunk: int = 64
    sets: Sequence[str] = ("falls", "normal")
    laws: Optional[Sequence[str]] = None
    detectors: Optional[Sequence[str]] = None
    options: Dict[str, object]
    robot: "_dm.Robot"
    robot_json: Optional[str]

    def __init__(self, samples=200, normal_samples=None, chunk=64, sets=("falls", "normal"),
                 laws=None, detectors=None, robot=None, **options):
        self.samples = int(samples)
        self.normal_samples = None if normal_samples is None else int(normal_samples)
        self.chunk = int(chunk)
        self.sets = tuple(sets)
        self.laws = None if laws is None else tuple(laws)
        self.detectors = None if detectors is None else tuple(detectors)
        self.options = dict(options)
        self.robot = _load_robot(robot)
        # None for the prototype: its options stay those of earlier prototype campaigns.
        self.robot_json = None if _is_prototype(self.robot) else self.robot.to_json()
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field and its valid range."""
        if not 1 <= self.samples <= 10_000_000:
            raise ValueError(f"samples = {self.samples} must lie in [1, 10000000]")
        if self.normal_samples is not None and not 1 <= self.normal_samples <= 10_000_000:
            raise ValueError(f"normal_samples = {self.normal_samples} must lie in [1, 10000000]")
        if not 1 <= self.chunk <= 100_000:
            raise ValueError(f"chunk = {self.chunk} must lie in [1, 100000]")
        for s in self.sets:
            if s not in SET_CODES:
                raise ValueError(f"sets: '{s}' must be 'falls' or 'normal'")
        for key in ("set", "law", "detector"):
            if key in self.options:
                raise ValueError(f"option '{key}' is per arm: use sets=, laws=, detectors=")
        for law, det in self.arm_pairs():
            _dm._campaign_options(self.run_options(law=law, detector=det))  # ValueError

    def arm_pairs(self) -> List[Tuple[str, str]]:
        full = arms_available()
        laws = self.laws if self.laws is not None else (("paper", "planner") if full else ("paper",))
        dets = self.detectors if self.detectors is not None else (
            ("paper_speed", "predictive") if full else ("paper_speed",))
        return [(law, det) for law in laws for det in dets]

    def run_options(self, **arm) -> dict:
        """The options a chunk runs with (`arm`: set, law, detector): the spec's options plus
        ``robot``, the robot's JSON text, unless it is the prototype."""
        out = dict(self.options, **arm)
        if self.robot_json is not None:
            out["robot"] = self.robot_json
        return out

    def canonical_options(self) -> dict:
        """The record-defining options as the manifest stores them (same as the C++ CLI's):
        with ``robot`` (the robot file as JSON) unless the robot is the prototype."""
        out = json.loads(_dm._campaign_options(dict(self.options)))
        if self.robot_json is not None:
            out["robot"] = json.loads(self.robot_json)
        return out

    def chunks(self) -> List[dict]:
        """Every chunk of every arm: name, set, law, detector, start, count."""
        out = []
        for s in self.sets:
            n = self.normal_samples if (s == "normal" and self.normal_samples) else self.samples
            for law, det in self.arm_pairs():
                for k, start in enumerate(range(0, n, self.chunk)):
                    out.append(dict(name=f"{s}-{law}-{det}-{k:05d}", set=s, law=law, detector=det,
                                    start=start, count=min(self.chunk, n - start)))
        return out


def run_chunk(options: dict, start: int, count: int, threads: int = 1) -> np.ndarray:
    """Runs one chunk (C++, without the GIL) and returns its records as a structured array.
    ``options["robot"]``: a Robot or its JSON text (default: the prototype)."""
    cols = _dm._campaign_run(_wire(options), int(start), int(count), int(threads))
    rec = np.empty(count, dtype=DTYPE)
    for c in COLUMNS:
        rec[c] = cols[c]
    return rec


def run_samples(options: dict, samples: dict, threads: int = 1) -> np.ndarray:
    """Runs explicit samples (a dict of sample columns, e.g. :func:`samples` edited)."""
    cols = _dm._campaign_run_samples(_wire(options), samples, int(threads))
    rec = np.empty(len(cols["index"]), dtype=DTYPE)
    for c in COLUMNS:
        rec[c] = cols[c]
    return rec


def samples(options: dict, start: int, count: int) -> dict:
    """The sampled inputs (dict of columns) of samples [start, start + count) of an arm."""
    return _dm._campaign_samples(_wire(options), int(start), int(count))


# ---- the result directory ----

def _write_atomic(path: str, write) -> None:
    tmp = path + ".tmp"
    with open(tmp, "wb") as fh:
        write(fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _read_manifest(out_dir: str, spec: CampaignSpec) -> dict:
    path = os.path.join(out_dir, "manifest.json")
    options = spec.canonical_options()
    if os.path.exists(path):
        with open(path, encoding="utf-8") as fh:
            man = json.load(fh)
        theirs = man.get("options") or {}
        if theirs.get("robot") != options.get("robot"):
            def name(r):
                return "the built-in prototype" if r is None else f"robot '{r.get('name')}'"
            where = _first_difference(theirs.get("robot") or {}, options.get("robot") or {})
            raise ValueError(f"{out_dir} holds a campaign of {name(theirs.get('robot'))}, not of "
                             f"{name(options.get('robot'))} (the robots differ at {where}); use "
                             "another directory")
        if man.get("options") != options or man.get("chunk_size") != spec.chunk:
            raise ValueError(f"{out_dir} holds a campaign with other options or chunk size "
                             f"({man.get('options')}, chunk {man.get('chunk_size')}); "
                             "use another directory")
        return man
    return {"schema": SCHEMA, "options": options, "chunk_size": spec.chunk, "columns": COLUMNS,
            "chunks": {}}


def _first_difference(a: dict, b: dict, path: str = "") -> str:
    # The JSON path of the first field that differs between two robot files.
    for k in list(a) + [k for k in b if k not in a]:
        p = f"{path}.{k}" if path else k
        if k not in a or k not in b:
            return p
        if a[k] != b[k]:
            if isinstance(a[k], dict) and isinstance(b[k], dict):
                return _first_difference(a[k], b[k], p)
            return p
    return path or "the top level"


def _finished(out_dir: str, man: dict, chunk: dict) -> bool:
    entry = man["chunks"].get(chunk["name"])
    if entry is None or entry.get("count") != chunk["count"]:
        return False
    path = os.path.join(out_dir, entry["file"])
    try:
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
    except (OSError, ValueError):
        return False
    return arr.dtype == DTYPE and arr.shape == (chunk["count"],)


def _save_chunk(out_dir: str, man: dict, chunk: dict, rec: np.ndarray) -> None:
    name = chunk["name"]
    _write_atomic(os.path.join(out_dir, name + ".npy"), lambda fh: np.save(fh, rec))
    man["chunks"][name] = {"file": name + ".npy", "set": chunk["set"], "law": chunk["law"],
                           "detector": chunk["detector"], "start": chunk["start"],
                           "count": chunk["count"]}
    text = (json.dumps(man, indent=1) + "\n").encode()
    _write_atomic(os.path.join(out_dir, "manifest.json"), lambda fh: fh.write(text))


class _Progress:
    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.enabled = total, 0, enabled
        self.t0 = time.monotonic()

    def __call__(self, n: int) -> None:
        self.done += n
        if self.enabled:
            el = time.monotonic() - self.t0
            print(f"\rcampaign: {100 * self.done / max(self.total, 1):5.1f} % ({self.done}/"
                  f"{self.total} runs, {self.done / max(el, 1e-9):.0f} runs/s, {el:.0f} s)",
                  end="" if self.done < self.total else "\n", file=sys.stderr, flush=True)


def _task(options: dict, start: int, count: int):
    # Runs on a Dask worker: returns plain numpy arrays (no pickled objects of ours).
    t0 = time.perf_counter()
    rec = run_chunk(options, start, count, 1)
    return rec, time.perf_counter() - t0


def run(spec: CampaignSpec, out_dir: str, scheduler: Optional[str] = None,
        n_workers: Optional[int] = None, processes: bool = True, progress: bool = True,
        client=None) -> dict:
    """Runs the campaign on Dask ``distributed`` into `out_dir` (resuming finished chunks).

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); ``None``: a ``LocalCluster`` on
        this machine with `n_workers` single-threaded workers (default: the core count).
    processes : bool
        LocalCluster workers as processes (True) or threads of this process (False: cheaper to
        start; the runner releases the GIL).
    client : distributed.Client, optional
        Use this client instead (the caller owns it).

    Returns
    -------
    dict
        ``runs``, ``runs_computed``, ``chunks_resumed``, ``wall_time`` [s], ``task_time`` [s]
        (sum of the chunks' run times on the workers), ``workers``.
    """
    from distributed import Client, LocalCluster, as_completed

    os.makedirs(out_dir, exist_ok=True)
    man = _read_manifest(out_dir, spec)
    chunks = spec.chunks()
    todo = [c for c in chunks if not _finished(out_dir, man, c)]
    resumed = len(chunks) - len(todo)
    runs_todo = sum(c["count"] for c in todo)
    own_cluster = own_client = None
    t0 = time.monotonic()
    task_time = 0.0
    try:
        if client is None:
            if scheduler is None:
                n = n_workers or os.cpu_count() or 1
                own_cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                           dashboard_address=None)
                own_client = client = Client(own_cluster)
            else:
                own_client = client = Client(scheduler)
        workers = len(client.scheduler_info().get("workers", {}))
        bar = _Progress(runs_todo, progress)
        if resumed and progress:
            print(f"campaign: resuming, {resumed} of {len(chunks)} chunks already done",
                  file=sys.stderr)
        futures = {}
        for c in todo:
            opts = spec.run_options(set=c["set"], law=c["law"], detector=c["detector"])
            f = client.submit(_task, opts, c["start"], c["count"], key=f"campaign-{c['name']}",
                              pure=False)
            futures[f] = c
        t0 = time.monotonic()
        for fut in as_completed(list(futures)):
            c = futures[fut]
            rec, dt = fut.result()
            task_time += dt
            _save_chunk(out_dir, man, c, rec)
            bar(c["count"])
            fut.release()
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
    wall = time.monotonic() - t0
    return {"runs": sum(c["count"] for c in chunks), "runs_computed": runs_todo,
            "chunks_resumed": resumed, "wall_time": wall, "task_time": task_time,
            "workers": workers}


def run_local(spec: CampaignSpec, out_dir: str, threads: int = 0, progress: bool = True) -> dict:
    """Runs the campaign without Dask (C++ threads inside each chunk), same directory layout."""
    os.makedirs(out_dir, exist_ok=True)
    man = _read_manifest(out_dir, spec)
    chunks = spec.chunks()
    todo = [c for c in chunks if not _finished(out_dir, man, c)]
    bar = _Progress(sum(c["count"] for c in todo), progress)
    t0 = time.monotonic()
    for c in todo:
        opts = spec.run_options(set=c["set"], law=c["law"], detector=c["detector"])
        _save_chunk(out_dir, man, c, run_chunk(opts, c["start"], c["count"], threads))
        bar(c["count"])
    return {"runs": sum(c["count"] for c in chunks), "runs_computed": sum(c["count"] for c in todo),
            "chunks_resumed": len(chunks) - len(todo), "wall_time": time.monotonic() - t0}


def load(out_dir: str) -> np.ndarray:
    """Every finished record of a campaign directory, in manifest (chunk-name) order."""
    with open(os.path.join(out_dir, "manifest.json"), encoding="utf-8") as fh:
        man = json.load(fh)
    parts = [np.load(os.path.join(out_dir, man["chunks"][k]["file"]), allow_pickle=False)
             for k in sorted(man["chunks"])]
    return np.concatenate(parts) if parts else np.empty(0, dtype=DTYPE)


def to_hdf5(out_dir: str, path: str) -> None:
    """Copies a campaign directory into one HDF5 file (one dataset per column; needs h5py)."""
    import h5py

    rec = load(out_dir)
    with open(os.path.join(out_dir, "manifest.json"), encoding="utf-8") as fh:
        man = json.load(fh)
    with h5py.File(path, "w") as h5:
        h5.attrs["manifest"] = json.dumps(man)
        for c in COLUMNS:
            h5.create_dataset(c, data=rec[c], compression="gzip")


# ---- summaries and figures ----

def _arm_label(law: str, det: str) -> str:
    return f"{law} law + {det.replace('_', ' ')} detector"


def arms_of(rec: np.ndarray) -> List[Tuple[str, str]]:
    """The (law, detector) pairs present in `rec`, in a fixed order."""
    names_l = {v: k for k, v in LAW_CODES.items()}
    names_d = {v: k for k, v in DETECTOR_CODES.items()}
    pairs = sorted({(int(a), int(b)) for a, b in zip(rec["law"], rec["detector"])})
    return [(names_l[a], names_d[b]) for a, b in pairs]


def select(rec: np.ndarray, set_name: str, law: str, det: str) -> np.ndarray:
    """The records of one arm."""
    m = ((rec["set"] == SET_CODES[set_name]) & (rec["law"] == LAW_CODES[law])
         & (rec["detector"] == DETECTOR_CODES[det]))
    return rec[m]


def _q(x: np.ndarray, q: float) -> float:
    x = x[np.isfinite(x)]
    return float(np.quantile(x, q)) if x.size else float("nan")


def summarize(rec: np.ndarray, budget: float = 0.40) -> List[dict]:
    """Per arm: fraction of falls kept within the budget, distances, decelerations, contact,
    false alarms on the normal set. Runs not in Assistance at the onset are counted apart."""
    rows = []
    for law, det in arms_of(rec):
        row = {"law": law, "detector": det}
        f = select(rec, "falls", law, det)
        fa = f[f["assisted"] == 1]
        if f.size:
            row.update(
                falls=int(f.size), assisted=int(fa.size),
                refused=float(np.mean(f["assisted"] == 0)),
                kept=float(np.mean((fa["drop_onset"] <= budget) & (fa["contact"] == 0)))
                if fa.size else float("nan"),
                kept_x0=float(np.mean((fa["drop_onset_x0"] <= budget) & (fa["contact"] == 0)))
                if fa.size else float("nan"),
                detected=float(np.mean(fa["detected"])) if fa.size else float("nan"),
                contact=float(np.mean(fa["contact"])) if fa.size else float("nan"),
                faults=int(np.count_nonzero(f["fault"])),
                drop_onset_median=_q(fa["drop_onset"], 0.5), drop_onset_p95=_q(fa["drop_onset"], 0.95),
                drop_detect_median=_q(fa["drop_detect"], 0.5),
                drop_detect_p95=_q(fa["drop_detect"], 0.95),
                detect_latency_median=_q(fa["detect_latency"], 0.5),
                peak_decel_median=_q(fa["peak_decel"], 0.5), peak_decel_p95=_q(fa["peak_decel"], 0.95),
                mean_decel_median=_q(fa["mean_decel"], 0.5), mean_decel_p95=_q(fa["mean_decel"], 0.95),
            )
            # Peak deceleration of the arrests that did not reach the contact (the brake's own).
            nc = fa[fa["contact"] == 0]
            row["peak_decel_no_contact_median"] = _q(nc["peak_decel"], 0.5)
            row["peak_decel_no_contact_p95"] = _q(nc["peak_decel"], 0.95)
            row["kept_by_type"] = {
                FALL_TYPES[t]: float(np.mean(((fa["drop_onset"] <= budget) & (fa["contact"] == 0))
                                             [fa["type"] == t])) if np.any(fa["type"] == t) else None
                for t in range(3)}
        n = select(rec, "normal", law, det)
        na = n[n["assisted"] == 1]
        if n.size:
            row.update(normal=int(n.size), normal_assisted=int(na.size),
                       false_alarms=int(np.sum(na["detected"])),
                       false_alarm_rate=float(np.mean(na["detected"])) if na.size else float("nan"))
            row["false_alarms_by_type"] = {
                NORMAL_TYPES[t]: int(np.sum(na["detected"][na["type"] == t])) for t in range(4)}
        rows.append(row)
    return rows


def plot_boundary(rec: np.ndarray, path: str, budget: float = 0.40, bins: Tuple[int, int] = (8, 8),
                  theory: bool = True, robot=None) -> None:
    """The failure boundary: share of falls kept within the budget over (servo delay, mass),
    one panel per arm, with the 50 % contour and (theory) the planner model's largest
    arrestable mass at <= 2 m/s^2 for a 0.90 m/s and a 0.45 m/s detection, on `robot` (a
    path or a Robot, the campaign's; default: the prototype)."""
    model = None if robot is None else _load_robot(robot)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arms = arms_of(rec)
    fig, axes = plt.subplots(1, len(arms), figsize=(4.6 * len(arms) + 1, 4.2), squeeze=False)
    f_all = rec[(rec["set"] == 0) & (rec["assisted"] == 1)]
    d_edges = np.linspace(np.min(f_all["servo_delay"]), np.max(f_all["servo_delay"]), bins[0] + 1)
    m_edges = np.linspace(np.min(f_all["mass"]), np.max(f_all["mass"]), bins[1] + 1)
    im = None
    for ax, (law, det) in zip(axes[0], arms):
        f = select(rec, "falls", law, det)
        f = f[f["assisted"] == 1]
        ok = (f["drop_onset"] <= budget) & (f["contact"] == 0)
        tot, _, _ = np.histogram2d(f["servo_delay"], f["mass"], [d_edges, m_edges])
        good, _, _ = np.histogram2d(f["servo_delay"][ok], f["mass"][ok], [d_edges, m_edges])
        with np.errstate(invalid="ignore", divide="ignore"):
            frac = np.where(tot > 0, good / tot, np.nan)
        im = ax.pcolormesh(1000 * d_edges, m_edges, frac.T, vmin=0, vmax=1, cmap="RdYlGn",
                           shading="flat")
        dc = 0.5 * (d_edges[1:] + d_edges[:-1])
        mc = 0.5 * (m_edges[1:] + m_edges[:-1])
        if np.nanmax(np.nan_to_num(frac, nan=0)) >= 0.5 and np.nanmin(np.nan_to_num(frac, nan=1)) < 0.5:
            ax.contour(1000 * dc, mc, np.nan_to_num(frac.T, nan=0.0), levels=[0.5], colors="k",
                       linewidths=1.5)
        ax.plot(1000 * f["servo_delay"][~ok], f["mass"][~ok], "x", ms=2.5, color="0.25", alpha=0.5)
        if theory:
            dd = np.linspace(d_edges[0], d_edges[-1], 40)
            for v, lost, style, lab in ((0.90, 0.041, "--", "model: 0.90 m/s detection"),
                                        (0.45, 0.010, ":", "model: 0.45 m/s detection")):
                mm = [_dm._campaign_boundary_mass(d, v, lost, 2.0, budget, model) for d in dd]
                ax.plot(1000 * dd, mm, style, color="navy", lw=1.5, label=lab)
        ax.set_ylim(m_edges[0], m_edges[-1])
        ax.set_xlabel("servo delay [ms]")
        ax.set_ylabel("patient mass [kg]")
        ax.set_title(_arm_label(law, det), fontsize=9)
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.colorbar(im, ax=axes[0].tolist(), label=f"share of falls kept within {budget:.2f} m")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_distributions(rec: np.ndarray, path: str, budget: float = 0.40) -> None:
    """Histograms per arm: drop from the onset, and mean / peak deceleration of the arrests."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 3.8))
    for law, det in arms_of(rec):
        f = select(rec, "falls", law, det)
        f = f[f["assisted"] == 1]
        lab = _arm_label(law, det)
        ax[0].hist(f["drop_onset"], bins=30, histtype="step", label=lab)
        ax[1].hist(f["mean_decel"][np.isfinite(f["mean_decel"])], bins=30, histtype="step", label=lab)
        nc = f[f["contact"] == 0]
        ax[2].hist(nc["peak_decel"], bins=30, histtype="step", label=lab)
    ax[0].axvline(budget, color="k", lw=1)
    ax[0].set_xlabel("CoM drop from the onset [m]")
    ax[1].set_xlabel("mean deceleration: peak speed / time to the lowest point [m/s^2]")
    ax[2].set_xlabel("peak deceleration (20 ms), arrests without contact [m/s^2]")
    for a in ax:
        a.set_ylabel("falls")
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---- command line ----

def _pair(text: str) -> Tuple[float, float]:
    parts = [float(p) for p in text.split(",")]
    if len(parts) == 1:
        return (parts[0], parts[0])
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"'{text}' must be MIN,MAX")
    return (parts[0], parts[1])


def main(argv: Optional[Iterable[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python3 -m dualmotor.campaign",
                                description="Monte-Carlo fall-safety campaign on Dask distributed")
    p.add_argument("--out", required=True, help="result directory (resumes when it exists)")
    p.add_argument("--robot", help="robot description file (default: the built-in prototype)")
    p.add_argument("--scheduler", help="scheduler address (default: a LocalCluster here)")
    p.add_argument("--workers", type=int, help="LocalCluster workers (default: core count)")
    p.add_argument("--no-dask", action="store_true", help="run locally without Dask")
    p.add_argument("--samples", type=int, default=200)
    p.add_argument("--normal-samples", type=int)
    p.add_argument("--chunk", type=int, default=64)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--set", default="falls,normal")
    p.add_argument("--law", default="all")
    p.add_argument("--detector", default="all")
    p.add_argument("--physics-rate", type=float, default=2000.0)
    p.add_argument("--a-d", type=float, default=1.0)
    p.add_argument("--mass", type=_pair)
    p.add_argument("--servo-delay", type=_pair)
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(list(argv) if argv is not None else None)
    opts = {"seed": a.seed, "physics_rate": a.physics_rate, "a_d": a.a_d}
    if a.mass:
        opts["mass"] = a.mass
    if a.servo_delay:
        opts["servo_delay"] = a.servo_delay
    try:
        spec = CampaignSpec(samples=a.samples, normal_samples=a.normal_samples, chunk=a.chunk,
                            sets=a.set.split(","),
                            laws=None if a.law == "all" else a.law.split(","),
                            detectors=None if a.detector == "all" else a.detector.split(","),
                            robot=a.robot, **opts)
        if a.no_dask:
            info = run_local(spec, a.out, progress=not a.quiet)
        else:
            info = run(spec, a.out, scheduler=a.scheduler, n_workers=a.workers,
                       progress=not a.quiet)
    except ValueError as e:
        print(f"dualmotor.campaign: {e}", file=sys.stderr)
        return 2
    out = {"run": info, "robot": spec.robot.name,
           "summary": summarize(load(a.out), spec.options.get("budget", 0.40))}
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
