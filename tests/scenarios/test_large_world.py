"""App. A.2's 32x32 single-robot world: it runs, fits, and draws Figs A.3-A.6."""

from __future__ import annotations

import json

import numpy as np

from proactive.config import load_scenario
from proactive.runs.assemble import single_world
from tests.helpers import SCENARIOS, proactive

A2 = SCENARIOS / "a2-large.toml"


def test_a2_world_matches_the_thesis_description():
    sc = load_scenario(A2)
    w = single_world(sc)
    assert w.floor.n == 32 * 32 and w.F.shape == (1024, 5, 18)
    assert len(set(sc.inference.sigma)) == 3  # kernels of several sizes
    # south-west quadrant (rows 15-31, columns 0-16): robot2 always moves North
    rows, cols = np.divmod(np.arange(1024), 32)
    sw = (rows >= 15) & (cols <= 16)
    assert (w.pi2[sw].argmax(axis=1) == 1).all() and (w.pi2[sw].max(axis=1) == 1).all()


def test_a2_run_fits_and_draws_figures_a3_to_a6(tmp_path):
    out = tmp_path / "a2"
    r = proactive("run", A2, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["converged"] and 0 < s["final_error_fraction"] < 0.5
    for fig in ("visits", "policy", "start_distribution", "error"):
        assert (out / "plots" / f"{fig}.png").stat().st_size > 10_000, fig
    data = np.load(out / "trajectories.npz")
    assert data["states"].shape == (150, 6)
