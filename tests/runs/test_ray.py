"""Sweeps on Ray (planner/sweep.py ``RayExecutor``, ``proactive sweep --executor ray``).

One local Ray instance (2 CPUs, started the way RayExecutor starts its own) is shared by
the in-process tests; the CLI test starts and stops its own in a subprocess.  Without
Ray installed only the missing-Ray error path runs.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import time

import pytest

from proactive import cli
from proactive.config import ScenarioError, load_scenario
from proactive.runs.sweep import RAY_MISSING, RayExecutor, SerialExecutor, make_executor, run_sweep
from tests.helpers import proactive
from tests.runs.test_sweep import TWO, kill_after_first_trial, numbers

pytestmark = pytest.mark.ray

HAVE_RAY = importlib.util.find_spec("ray") is not None
needs_ray = pytest.mark.skipif(not HAVE_RAY, reason="ray is not installed (pip install '.[ray]')")

TINY = TWO.replace("batches = 3", "batches = 2")  # 3x3 floor, robot1 "vi", 2 x 2 trajectories


@pytest.fixture
def tiny(tmp_path):
    p = tmp_path / "scenario.toml"
    p.write_text(TINY)
    return p


@pytest.fixture(scope="module")
def ray_local():
    """A local Ray instance of 2 CPUs for this module (RayExecutor reuses it)."""
    import ray

    assert not ray.is_initialized()
    assert RayExecutor(2)._connect()
    yield ray
    ray.shutdown()


def test_missing_ray_is_a_one_line_usage_error(tiny, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ScenarioError) as err:
        make_executor("ray", 2)
    assert str(err.value) == f"executor: ray: {RAY_MISSING}"
    rc = cli.main(["sweep", str(tiny), "--trials", "1", "--out", str(tmp_path / "sw"),
                   "--quiet", "--executor", "ray"])
    e = capsys.readouterr().err
    assert rc == 2 and e == f"proactive: error: --executor: ray: {RAY_MISSING}\n"
    assert "pip install '.[ray]'" in e


def test_address_needs_the_ray_executor():
    with pytest.raises(ScenarioError, match="address: auto: needs executor=.ray."):
        make_executor("local", 2, "auto")


@needs_ray
def test_interrupted_ray_sweep_resumes_with_the_local_numbers(tiny, tmp_path):
    trials = 6
    out = tmp_path / "killed"
    # killing the process group stops the driver and the Ray instance it started
    finished = kill_after_first_trial(out, tiny, "--trials", trials, "--executor", "ray",
                                      "--workers", 2, timeout=90)
    assert 1 <= finished < 2 * trials
    r = proactive("sweep", tiny, "--trials", trials, "--out", out, "--quiet",
                  "--executor", "ray", "--workers", 2)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    resumed = json.loads((out / "sweep.json").read_text())
    assert resumed["reused"] >= finished and resumed["timings"]["workers"] == 2
    whole = run_sweep(load_scenario(tiny), trials, tmp_path / "whole",
                      executor=make_executor("local", 1), progress=False)
    assert numbers(resumed) == numbers(whole)


@needs_ray
def test_local_instance_is_loopback_only_with_the_asked_cpus(ray_local):
    ctx = ray_local.get_runtime_context()
    assert ctx.gcs_address.startswith("127.0.0.1:")
    assert ray_local.cluster_resources().get("CPU") == 2
    assert not ray_local.cluster_resources().get("GPU")


@needs_ray
def test_ray_sweep_equals_the_serial_sweep(ray_local, tiny, tmp_path):
    sc = load_scenario(tiny)
    a = run_sweep(sc, 3, tmp_path / "serial", executor=SerialExecutor(), progress=False)
    b = run_sweep(sc, 3, tmp_path / "ray", executor=RayExecutor(2), progress=False)
    assert numbers(b) == numbers(a)
    stored = json.loads((tmp_path / "ray" / "sweep.json").read_text())
    assert stored["aggregates"] == a["aggregates"] and numbers(stored) == numbers(a)
    assert stored["timings"]["workers"] == 2 and stored["reused"] == 0
    assert len(list((tmp_path / "ray" / "trials").glob("[0-9]*-*.json"))) == 6
    assert ray_local.is_initialized()  # an instance it did not start is left running
    again = run_sweep(sc, 3, tmp_path / "ray", executor=RayExecutor(2), progress=False)
    assert again["reused"] == 6 and numbers(again) == numbers(a)


@needs_ray
def test_results_stream_as_they_finish_single_threaded(ray_local):
    def job(x):
        import time

        time.sleep(x)
        return x, os.environ.get("OMP_NUM_THREADS"), os.environ.get("OPENBLAS_NUM_THREADS")

    ex = RayExecutor(2)
    t0 = time.monotonic()
    got = []
    for r in ex.map_unordered(job, [4.0, 0.0, 0.0]):
        got.append((r, time.monotonic() - t0))
    assert [r for r, _ in got] == [(0.0, "1", "1")] * 2 + [(4.0, "1", "1")]
    assert got[0][1] < got[-1][1] - 2  # the quick runs came back before the slow one ended
    assert ray_local.is_initialized()


@needs_ray
def test_ray_sweep_with_more_arms_equals_the_serial_sweep(ray_local, tiny, tmp_path):
    sc = load_scenario(tiny)
    arms = ("passive", "bonus-thesis", "active")
    a = run_sweep(sc, 2, tmp_path / "serial", arms=arms, progress=False)
    b = run_sweep(sc, 2, tmp_path / "ray", arms=arms, executor=RayExecutor(2), progress=False)
    assert numbers(b) == numbers(a) and b["arms"] == list(arms)
    assert [e["arm"] for e in b["entries"]] == [*arms, *arms]
    assert b["aggregates"]["bonus-thesis"]["final"]["cumulative_regret"] is not None
