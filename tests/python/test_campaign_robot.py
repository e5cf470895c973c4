# SPDX-License-Identifier: MIT
"""The Python/Dask campaign on another robot file (issue 9): CampaignSpec(robot=...) runs the
robot's plant and controller, gives the C++ CLI's records for the same robot, seed and samples,
keeps the robot in the manifest so that a resume with another robot is refused, and names the
file and the JSON path of a robot that does not load."""
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import dualmotor as dm
from dualmotor import campaign

ROOT = Path(__file__).resolve().parents[2]
ALT = ROOT / "robots" / "alt_333_16.json"
CLI = Path(dm.__file__).resolve().parents[2] / "src" / "dualmotor"
# Small: 4 falls of the paper arm (the one every build has), seed 5, chunks of 2.
SPEC = dict(samples=4, chunk=2, seed=5, sets=("falls",), laws=("paper",),
            detectors=("paper_speed",))
SAMPLE_COLUMNS = ("index", "set", "mass", "onset_height", "servo_delay", "servo_rate")
OUTCOME_COLUMNS = ("drop_onset", "drop_detect", "peak_decel")


def _bits(rec):
    order = np.lexsort((rec["index"], rec["detector"], rec["law"], rec["set"]))
    return rec[order].view(np.uint8).tobytes()


@pytest.fixture(scope="module")
def alt_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign_alt")
    info = campaign.run_local(campaign.CampaignSpec(robot=str(ALT), **SPEC), str(out),
                              threads=1, progress=False)
    assert info["runs_computed"] == 4
    return out


@pytest.fixture(scope="module")
def proto_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign_proto")
    campaign.run_local(campaign.CampaignSpec(**SPEC), str(out), threads=1, progress=False)
    return out


def test_spec_takes_a_path_or_a_robot_and_carries_its_json_to_the_workers():
    by_path = campaign.CampaignSpec(robot=str(ALT), **SPEC)
    by_obj = campaign.CampaignSpec(robot=dm.load_robot(str(ALT)), **SPEC)
    assert by_path.robot == by_obj.robot and by_path.robot.name == "alt_333_16"
    opts = by_path.run_options(set="falls", law="paper", detector="paper_speed")
    assert isinstance(opts["robot"], str)  # JSON text: the workers need no file
    assert dm.Robot.from_json(opts["robot"]) == dm.load_robot(str(ALT))
    # The manifest holds the robot as the CLI writes it (robot_to_json: every field).
    assert by_path.canonical_options()["robot"] == json.loads(dm.load_robot(str(ALT)).to_json())
    # The prototype (built in, or its file under any name) adds nothing: the options stay
    # those of earlier prototype campaigns and of the CLI without --robot.
    for robot in (None, str(ROOT / "robots" / "prototype.json"), dm.prototype_robot()):
        spec = campaign.CampaignSpec(robot=robot, **SPEC)
        assert spec.robot_json is None and "robot" not in spec.canonical_options()
        assert "robot" not in spec.run_options()


def test_alt_robot_runs_other_outcomes_from_the_same_samples(alt_dir, proto_dir):
    alt, proto = campaign.load(str(alt_dir)), campaign.load(str(proto_dir))
    assert alt.size == proto.size == 4
    order_a, order_p = np.argsort(alt["index"]), np.argsort(proto["index"])
    # The sampled cases are a function of (seed, set, index) only ...
    for c in SAMPLE_COLUMNS:
        np.testing.assert_array_equal(alt[c][order_a], proto[c][order_p])
    # ... the outcomes are the other machine's: not one drop equals the prototype's.
    both = (alt["assisted"][order_a] == 1) & (proto["assisted"][order_p] == 1)
    assert np.count_nonzero(both) >= 2
    for c in OUTCOME_COLUMNS:
        a, p = alt[c][order_a][both], proto[c][order_p][both]
        assert np.all(np.isfinite(a)) and np.all(a != p), c


def test_alt_robot_campaign_equals_the_cli_and_resumes_across(alt_dir, tmp_path):
    if not CLI.exists():
        pytest.skip("dualmotor CLI not built")
    r = subprocess.run([str(CLI), "campaign", "--robot", str(ALT), "--samples", "4", "--seed",
                        "5", "--chunk", "2", "--set", "falls", "--law", "paper", "--detector",
                        "paper_speed", "--threads", "2", "--quiet", "--json", "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert _bits(campaign.load(str(tmp_path))) == _bits(campaign.load(str(alt_dir)))
    ours = json.loads((alt_dir / "manifest.json").read_text())
    theirs = json.loads((tmp_path / "manifest.json").read_text())
    assert ours["options"] == theirs["options"] and ours["options"]["robot"]["name"] == "alt_333_16"
    # The CLI's directory resumes in Python with nothing left to compute.
    info = campaign.run_local(campaign.CampaignSpec(robot=str(ALT), **SPEC), str(tmp_path),
                              progress=False)
    assert info["runs_computed"] == 0 and info["chunks_resumed"] == 2


def test_resume_with_another_robot_is_refused_by_name(alt_dir, proto_dir):
    with pytest.raises(ValueError, match="robot 'alt_333_16', not of the built-in prototype"):
        campaign.run_local(campaign.CampaignSpec(**SPEC), str(alt_dir), progress=False)
    with pytest.raises(ValueError, match="the built-in prototype, not of robot 'alt_333_16'"):
        campaign.run_local(campaign.CampaignSpec(robot=str(ALT), **SPEC), str(proto_dir),
                           progress=False)
    other = dm.load_robot(str(ALT))
    other.lift.unloading_force = 150.0  # the same name, other hardware: refused as well
    with pytest.raises(ValueError, match=r"the robots differ at lift\.unloading_force"):
        campaign.run_local(campaign.CampaignSpec(robot=other, **SPEC), str(alt_dir),
                           progress=False)


def test_bad_robot_path_or_json_names_the_file_and_the_field(tmp_path):
    missing = tmp_path / "no_such_robot.json"
    with pytest.raises(ValueError, match="no_such_robot.json"):
        campaign.CampaignSpec(robot=str(missing), **SPEC)
    bad = json.loads(ALT.read_text())
    bad["lift"]["actuator"]["R9"] = 1.0
    path = tmp_path / "bad_robot.json"
    path.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match=r"bad_robot.json.*lift\.actuator\.R9"):
        campaign.CampaignSpec(robot=str(path), **SPEC)
    bad = json.loads(ALT.read_text())
    bad["lift"]["actuator"]["R2"] = -3.0
    path.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match=r"lift\.actuator\.R2"):
        campaign.CampaignSpec(robot=str(path), **SPEC)
    with pytest.raises(ValueError, match="robot must be"):
        campaign.CampaignSpec(robot=42, **SPEC)
    # The chunk runner's own option: bad JSON text names the option and the path.
    with pytest.raises(ValueError, match=r"campaign option robot.*lift\.actuator\.R9"):
        campaign.run_chunk(dict(seed=1, robot=json.dumps(
            {"lift": {"actuator": {"R9": 1.0}}})), 0, 1)


def test_module_command_line_takes_robot(alt_dir, tmp_path, capsys):
    rc = campaign.main(["--no-dask", "--quiet", "--robot", str(ALT), "--out", str(tmp_path),
                        "--samples", "4", "--chunk", "2", "--seed", "5", "--set", "falls",
                        "--law", "paper", "--detector", "paper_speed"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "alt_333_16" and out["run"]["runs"] == 4
    assert _bits(campaign.load(str(tmp_path))) == _bits(campaign.load(str(alt_dir)))
    rc = campaign.main(["--no-dask", "--quiet", "--out", str(tmp_path), "--samples", "4",
                        "--chunk", "2", "--seed", "5", "--set", "falls", "--law", "paper",
                        "--detector", "paper_speed"])
    assert rc == 2 and "robot 'alt_333_16'" in capsys.readouterr().err
    rc = campaign.main(["--no-dask", "--quiet", "--robot", str(tmp_path / "nope.json"),
                        "--out", str(tmp_path / "x")])
    assert rc == 2 and "nope.json" in capsys.readouterr().err


def test_dask_worker_gets_the_robot_from_the_options(alt_dir, tmp_path):
    pytest.importorskip("distributed")
    info = campaign.run(campaign.CampaignSpec(robot=str(ALT), **SPEC), str(tmp_path),
                        n_workers=1, processes=False, progress=False)
    assert info["runs_computed"] == 4
    assert _bits(campaign.load(str(tmp_path))) == _bits(campaign.load(str(alt_dir)))
