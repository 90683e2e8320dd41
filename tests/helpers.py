"""Helpers shared by test modules: the repository root and the real CLI in a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def proactive(*args, cwd=None, env=None, timeout=300, **kw) -> subprocess.CompletedProcess:
    """``python -m proactive.cli ARGS`` with this interpreter (the installed package)."""
    return subprocess.run([sys.executable, "-m", "proactive.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or ROOT, timeout=timeout,
                          env={**os.environ, **(env or {})}, **kw)


def offscreen_problem() -> str | None:
    """Why MuJoCo's offscreen rendering cannot run here with MUJOCO_GL=egl (None when it
    can), probed in a process of its own; any other failure of the probe (an import
    error, say) fails the calling test instead of skipping it."""
    r = subprocess.run([sys.executable, "-c", "from proactive.viz.video import check_rendering; "
                        "check_rendering()"], capture_output=True, text=True, cwd=ROOT,
                       env={**os.environ, "MUJOCO_GL": "egl"}, timeout=120)
    if r.returncode == 0:
        return None
    last = (r.stderr.strip().splitlines() or ["?"])[-1]
    assert "RenderUnavailable" in last, r.stderr[-2000:]
    return last


OIL = 12
"""The centre of the 5x5 floor of :func:`wheeled_scenario`."""


def wheeled_scenario(robot: str = "wheeled", **floor):
    """A 5x5 floor (slip 0, ``floor`` keys added) for a robot on wheels: one thread, no
    calibration cache, the robot's own move time (its least, rounded up)."""
    from proactive.config import scenario_from_dict

    return scenario_from_dict({"floor": {"rows": 5, "cols": 5, "slip": 0.0, **floor},
                               "physics": {"robot": robot, "threads": 1, "cache": ""}})


def end_cells(pf, cell: int, action: int, count: int = 100, seed: int = 0):
    """(count,) cells where ``count`` single-robot moves of ``action`` from ``cell`` end."""
    import numpy as np

    end, _ = pf.sample_moves(np.full((count, 1), cell), np.full((count, 1), action),
                             np.random.default_rng(seed))
    return end[:, 0]


def oil_floor(robot: str = "wheeled"):
    """The one-robot physics floor of :func:`wheeled_scenario` with oil (0.05) on OIL."""
    from proactive.sim.motion import make_floor
    from proactive.sim.wheeled import physics_floor

    sc = wheeled_scenario(robot, patches=[{"cells": [OIL], "friction": 0.05, "label": "oil"}])
    return physics_floor(make_floor(sc.floor), sc.physics, n_robots=1)
