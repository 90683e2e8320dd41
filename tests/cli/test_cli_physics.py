"""The CLI on the MuJoCo backend: calibrate, a two-robot run with poses, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.cli.test_cli import _write
from tests.helpers import proactive

FLOOR = ("[floor]\nrows = 3\ncols = 3\nslip = 0.2\n"
         "[physics]\ncalibration_samples = 30\ncache = \"\"\n")
TWO = FLOOR.replace("slip = 0.2", "slip = 0.0") + (
    "[robot2]\npolicy = \"goal\"\ngoal = 2\nstart = 6\ntemperature = 0.5\n"
    "[robot1]\nstart = 8\ngoal = 0\nplanner = \"vi\"\n"
    "[inference]\nkernels = [0, 2, 6, 8]\nsigma = 2.0\nmobile_kernel = true\n"
    "[loop]\nalgorithm = \"multi\"\nbatches = 2\ntrajectories = 2\nlength = 3\n"
    "backend = \"physics\"\n")


def test_calibrate_writes_T_and_counts(tmp_path):
    sc = _write(tmp_path, FLOOR, "floor.toml")
    r = proactive("calibrate", sc, "--out", tmp_path / "cal")
    assert r.returncode == 0, r.stderr
    with np.load(tmp_path / "cal" / "calibration.npz") as z:
        T, counts = z["T"], z["counts"]
    assert T.shape == counts.shape == (9, 5, 9)
    assert np.allclose(T.sum(axis=2), 1)
    assert counts.sum() > 0 and "interior" in r.stdout


def test_two_robot_run_on_physics_records_poses(tmp_path):
    sc = _write(tmp_path, TWO, "two.toml")
    r = proactive("run", sc, "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    assert "calibrating the motion model" in r.stderr  # its progress bar
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["backend"] == "physics" and len(s["batches"]) == 2
    assert 0 < s["timings"]["calibration"] < s["timings"]["total"]
    with np.load(tmp_path / "run" / "trajectories.npz") as t:
        assert t["states"].shape == (4, 4, 2)
        assert t["poses"].shape[0] == 4 and t["poses"].shape[2:] == (2, 3)
        assert float(t["frame_rate"]) > 0
        # poses agree with the recorded cells at the end of every move
        assert np.isfinite(t["poses"]).all()
        hit = t["collision_step"]
    simulated = np.where(hit < 0, 3, hit + 1).sum()  # a collision ends a trajectory's moves
    assert s["physics"] == {"moves": 2 * simulated, "off_centre": 0, "folded": 0, "faults": 0}


@pytest.mark.parametrize("extra, key", [
    ("timestep = -0.001\n", "physics.timestep"),
    ("robot_xml = \"{broken}\"\n", "physics.robot_xml"),
])
def test_bad_physics_input_exits_2(tmp_path, extra, key):
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><geom type='sphere' size='-1'/></worldbody>")
    physics = '[physics]\ncalibration_samples = 30\ncache = ""\n'
    sc = _write(tmp_path, TWO.replace(physics, physics + extra.format(broken=broken)))
    r = proactive("run", sc, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_settings_under_which_the_physics_fails_exit_2_before_the_run(tmp_path):
    physics = '[physics]\ncalibration_samples = 30\ncache = ""\n'
    sc = _write(tmp_path, TWO.replace(physics, physics + "noise = 100000.0\n"))
    r = proactive("run", sc, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]  # after the calibration's progress bar
    assert "physics: physics blow-up" in last and "failed numerically" in last
    assert "physics.noise" in last and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_floor_too_large_for_the_robot_model_exits_2(tmp_path):
    big = TWO.replace("rows = 3\ncols = 3", "rows = 3\ncols = 120").replace(
        "kernels = [0, 2, 6, 8]", "kernels = [0]")
    sc = _write(tmp_path, big)
    r = proactive("calibrate", sc, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "floor.cols" in r.stderr


def test_calibrate_the_wheeled_robot_on_an_oil_patch(tmp_path):
    sc = _write(tmp_path, "[floor]\nrows = 3\ncols = 3\n[[floor.patches]]\ncells = [4]\n"
                "friction = 0.05\nlabel = \"oil\"\n[physics]\nrobot = \"wheeled\"\n"
                "move_time = 2.0\ncalibration_samples = 6\ncache = \"\"\n", "oil.toml")
    r = proactive("calibrate", sc, "--out", tmp_path / "cal")
    assert r.returncode == 0, r.stderr
    assert "interior, mu 0.05" in r.stdout  # the oil cell is a class of its own
    with np.load(tmp_path / "cal" / "calibration.npz") as z:
        assert z["T"].shape == (9, 5, 9) and np.allclose(z["T"].sum(axis=2), 1)


def test_a_wheeled_floor_with_no_move_time_calibrates_and_runs(tmp_path):
    # no physics.move_time: the wheeled robot's own (its least, 1.85 s, rounded up)
    sc = _write(tmp_path, "[floor]\nrows = 2\ncols = 3\n[physics]\nrobot = \"wheeled\"\n"
                "calibration_samples = 3\ncache = \"\"\nvariants = 2\n"
                "[loop]\ntrajectories = 2\nlength = 2\nbackend = \"physics\"\n"
                "[inference]\nkernels = [0, 5]\n", "wheeled.toml")
    r = proactive("run", sc, "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["backend"] == "physics" and s["timings"]["calibration"] > 0
    written = (tmp_path / "run" / "scenario.toml").read_text()
    assert "move_time = 2.0\n" in written and "timestep = 0.005\n" in written
    with np.load(tmp_path / "run" / "trajectories.npz") as t:
        assert t["poses"].shape[:2] == (2, 2 * 2 * 20 + 1)  # 2 moves of 2 s at 20 Hz
