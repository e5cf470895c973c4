# SPDX-License-Identifier: MIT
"""The Monte-Carlo campaign: same records on Dask, locally and from the C++ CLI, whatever the
worker count and chunking; resume skips finished chunks; bad input is refused by name."""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import dualmotor
from dualmotor import campaign

pytest.importorskip("distributed")

# Small and cheap: 5 samples per arm of each set at the default 2 kHz physics.
SPEC = dict(samples=5, chunk=2, seed=3)
CLI = Path(dualmotor.__file__).resolve().parents[2] / "src" / "dualmotor"


def _sorted(rec):
    order = np.lexsort((rec["index"], rec["detector"], rec["law"], rec["set"]))
    return rec[order]


def _bits(rec):
    return _sorted(rec).view(np.uint8).tobytes()


@pytest.fixture(scope="module")
def dask_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign_dask")
    info = campaign.run(campaign.CampaignSpec(**SPEC), str(out), n_workers=2, processes=False,
                        progress=False)
    assert info["runs_computed"] == info["runs"] == 10 * len(campaign.CampaignSpec(**SPEC).arm_pairs())
    assert info["workers"] == 2
    return out


def test_local_run_gives_the_same_records_as_two_dask_workers(dask_dir, tmp_path):
    spec = campaign.CampaignSpec(**dict(SPEC, chunk=3))  # other chunking, one thread
    campaign.run_local(spec, str(tmp_path), threads=1, progress=False)
    a, b = campaign.load(str(dask_dir)), campaign.load(str(tmp_path))
    assert a.dtype == campaign.DTYPE and a.size == b.size
    assert _bits(a) == _bits(b)
    falls = campaign.select(a, "falls", "paper", "paper_speed")
    assert np.all(falls["assisted"] == 1) and np.all(falls["detected"] == 1)
    assert np.all(np.isfinite(falls["drop_onset"]))


def test_resume_skips_finished_chunks_and_gives_identical_records(dask_dir, tmp_path):
    for f in dask_dir.iterdir():
        (tmp_path / f.name).write_bytes(f.read_bytes())
    man = json.loads((tmp_path / "manifest.json").read_text())
    name = sorted(man["chunks"])[1]
    os.remove(tmp_path / man["chunks"][name]["file"])  # an interrupted chunk
    info = campaign.run_local(campaign.CampaignSpec(**SPEC), str(tmp_path), progress=False)
    assert info["runs_computed"] == man["chunks"][name]["count"]
    assert info["chunks_resumed"] == len(man["chunks"]) - 1
    assert _bits(campaign.load(str(tmp_path))) == _bits(campaign.load(str(dask_dir)))
    with pytest.raises(ValueError, match="other options"):
        campaign.run_local(campaign.CampaignSpec(**dict(SPEC, seed=4)), str(tmp_path),
                           progress=False)


@pytest.mark.skipif(not CLI.exists(), reason="dualmotor CLI not built")
def test_cli_resumes_the_dask_directory_with_the_same_records(dask_dir, tmp_path):
    for f in dask_dir.iterdir():
        (tmp_path / f.name).write_bytes(f.read_bytes())
    man = json.loads((tmp_path / "manifest.json").read_text())
    names = sorted(man["chunks"])
    for name in names[:2]:
        os.remove(tmp_path / man["chunks"][name]["file"])  # the CLI must recompute these
    arms = campaign.CampaignSpec(**SPEC).arm_pairs()
    r = subprocess.run([str(CLI), "campaign", "--samples", "5", "--seed", "3", "--chunk", "2",
                        "--law", ",".join(sorted({a for a, _ in arms})),
                        "--detector", ",".join(sorted({d for _, d in arms})),
                        "--threads", "2", "--quiet", "--json", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["runs_computed"] == sum(man["chunks"][n]["count"] for n in names[:2])
    assert out["chunks_resumed"] == len(names) - 2
    assert _bits(campaign.load(str(tmp_path))) == _bits(campaign.load(str(dask_dir)))


@pytest.mark.skipif(not CLI.exists(), reason="dualmotor CLI not built")
@pytest.mark.parametrize("args, name", [
    (["--physics-rate", "2500"], "--physics-rate"),
    (["--samples", "0"], "--samples"),
    (["--servo-delay", "0.02,2"], "--servo-delay"),
    (["--law", "fast"], "--law"),
])
def test_cli_refuses_bad_input_naming_the_option(args, name):
    r = subprocess.run([str(CLI), "campaign", "--quiet"] + args, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2
    assert name in r.stderr


def test_bad_options_raise_value_error_with_the_name():
    with pytest.raises(ValueError, match="mass"):
        campaign.CampaignSpec(samples=2, mass=(10.0, 50.0))
    with pytest.raises(ValueError, match="unknown campaign option 'colour'"):
        campaign.CampaignSpec(samples=2, colour=1)
    with pytest.raises(ValueError, match="samples"):
        campaign.CampaignSpec(samples=0)


def test_summary_counts_every_arm(dask_dir):
    rec = campaign.load(str(dask_dir))
    rows = campaign.summarize(rec)
    assert {(r["law"], r["detector"]) for r in rows} == set(campaign.arms_of(rec))
    for r in rows:
        assert r["falls"] == 5 and r["normal"] == 5
        if r["assisted"]:  # the planner's interlock may refuse every case of a tiny sample
            assert 0.0 <= r["kept"] <= 1.0
        assert r["refused"] == 1.0 - r["assisted"] / 5
        assert r["false_alarms"] == sum(r["false_alarms_by_type"].values())
