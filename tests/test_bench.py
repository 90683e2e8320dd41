"""Smoke tests: the bench scripts behind `make bench` run end to end on tiny budgets and
print their tables (their timings are not checked here; bench/results.md holds them)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import pytest

from tests.helpers import ROOT


def bench(script: str, *args: str, timeout: float = 300) -> str:
    r = subprocess.run([sys.executable, str(ROOT / "bench" / script), *args], cwd=ROOT,
                       capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def test_large_floor_bench_reports_each_size_and_writes_the_scaling_plot(tmp_path):
    plot = tmp_path / "scaling.png"
    out = bench("large.py", "--sizes", "3", "5", "--slips", "0", "0.2", "--em-iterations", "3",
                "--plot", str(plot), "--a2", "laplace+exact")
    for size in ("| 3x3 | 82 |", "| 5x5 | 626 |"):
        assert out.count(size) == 2  # one row per slip
    assert "(same policy: True)" in out
    assert "A.2 32x32 single-robot fit, laplace+exact" in out
    assert plot.stat().st_size > 10_000


@pytest.mark.ray
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed")
def test_distributed_bench_runs_ray_and_the_pool_to_the_same_numbers():
    out = bench("distributed.py", "--trials", "1", "--set", "loop.batches=2",
                "--set", "loop.trajectories=2")
    rows = [line for line in out.splitlines() if line.startswith("| Ray") or
            line.startswith("| local")]
    assert len(rows) == 3 and all(line.rstrip().endswith("| True |") for line in rows)
    assert "against Ray on 1" in out


def test_planner_bench_reports_vi_and_em_per_floor():
    out = bench("planner.py", "--sizes", "3", "4", "--repeats", "1", "--hiive-timeout", "60")
    rows = [line for line in out.splitlines() if line.startswith("| 3x3 |") or
            line.startswith("| 4x4 |")]
    assert len(rows) == 2 and "| 82 |" in rows[0] and "| 257 |" in rows[1]


def test_exploration_bench_times_every_design_against_passive():
    out = bench("exploration.py", "--repeats", "1", "--batches", "2")
    for design in ("passive", "bonus-thesis", "bonus-variance", "thompson", "voi"):
        assert f"| {design} |" in out
    assert "| passive | " in out and "1.00x" in out


def test_solves_bench_compares_lu_and_bicgstab_on_each_floor():
    out = bench("solves.py", "corridor-bay", "chaser", "--repeats", "1")
    rows = {line.split(" | ")[0].lstrip("| "): line.split(" | ") for line in out.splitlines()
            if line.startswith("| corridor-bay |") or line.startswith("| chaser |")}
    assert rows["corridor-bay"][1] == "785" and rows["corridor-bay"][-1].startswith("LU")
    assert rows["chaser"][1] == "1297" and rows["chaser"][-1].startswith("BiCGSTAB")
    assert all(float(r[6]) <= 1e-10 for r in rows.values())  # the two agree


def _rows(out: str, section: str) -> dict[str, list[str]]:
    """The table rows of one section of bench/fuzz.py's output, by robot."""
    part = out[out.index(f"### {section}"):]
    part = part[:part.index("###", 4)] if "###" in part[4:] else part
    rows = [line.strip("|").split(" | ") for line in part.splitlines()
            if line.startswith("| ") and not line.startswith("| robot")]
    return {r[0].strip(): [c.strip() for c in r[1:]] for r in rows}


def test_fuzz_bench_reports_no_abort_and_runs_the_loop_with_random_robots():
    out = bench("fuzz.py", "--moves", "40", "--fuzz-batch", "2", "--batches", "3",
                "--trajectories", "2", "--length", "4", "--calibration-samples", "5")
    fuzzed, looped = _rows(out, "(a)"), _rows(out, "(b)")
    assert set(fuzzed) == set(looped) == {"gantry", "wheeled", "diffdrive"}
    for robot, cols in fuzzed.items():
        moves, aborts, off_slot = int(cols[1]), int(cols[2]), int(cols[6])
        assert moves >= 40 and aborts == 0 and off_slot == 0, (robot, cols)
    for robot, cols in looped.items():
        assert cols[0] == "3 / 3" and int(cols[3]) > 0 and int(cols[4]) == 0, (robot, cols)


@pytest.mark.slow
def test_the_loop_with_random_robots_completes_30_batches_on_every_robot():
    out = bench("fuzz.py", "--skip-fuzz", timeout=1800)
    looped = _rows(out, "(b)")
    assert set(looped) == {"gantry", "wheeled", "diffdrive"}
    for robot, cols in looped.items():
        assert cols[0] == "30 / 30" and int(cols[4]) == 0, (robot, cols)


def test_factory_bench_times_both_arms_per_size_and_writes_the_scaling_plot(tmp_path):
    plot = tmp_path / "factory.png"
    out = bench("factory.py", "--sizes", "10", "--batches", "1", "--plot", str(plot))
    assert out.count("| 10x10 | 10,001 |") == 2  # passive and voi
    assert "failed" not in out and plot.stat().st_size > 0
