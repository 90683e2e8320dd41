"""What a scenario will allocate, estimated from its sizes before anything is built.

The big arrays, in bytes (n cells, K kernels, S = n^2 + 1 joint states):

* the geodesic distances between cells, dense (n, n) float64 and the same again while
  ``min(d, d.T)`` forms: 16 n^2;
* robot2's features (n, 5, K) float64, and for a single robot its data and fit: 40 n K;
* the fits' Hessians, (W, W) float64 with W = 5 (K [+1]) weights, a few of them alive at
  once (the Newton step, its Cholesky factor, the covariance): 24 W^2, for robot1's
  estimate and, for robot2's policies with fixed kernels fitted to its goal (repulsive,
  attracted), for that fit too;
* two robots: robot1's joint model and planner, per joint state: about 800 bytes with
  value iteration and 2,600 with EM (measured on the 32x32 floor by bench/large.py:
  0.76 and 2.5 GiB peak for 1,048,577 states), and the mobile kernel (n^2, 5).

and what the sizes of the loop, the physics and a sweep ask for, with D = batches x
trajectories (one batch for the ``batch`` algorithm), T steps a trajectory and R robots:

* the trajectories: STEP_BYTES R D (T + 1) (their cells and actions, and the
  transitions the fit reads), and on the physics backend their poses,
  POSE_BYTES R D (T f + 1) with f frames a move (move_time x frame_rate);
* the batches' records: BATCH_BYTES a batch, and on two-robot floors of at most
  PER_BATCH_LIMIT joint states each batch's pi2_hat and Omega, 40 n^2;
* the physics backend's calibration: CALIBRATION_MOVE_BYTES a move, for 5 actions x
  calibration_samples moves in each of at most n cell classes, and the measured model,
  T and counts (n, 5, n): 80 n^2;
* a sweep: one run in each worker at once, and SWEEP_RECORD_BYTES per batch of every
  trial and arm in sweep.json.

The estimate errs on the side of too much; a scenario whose estimate exceeds the memory
limit is refused before it allocates (proactive.api).
"""

from __future__ import annotations

import os

from proactive.planner.multi import PER_BATCH_LIMIT

PER_JOINT_STATE = {"vi": 800, "em": 2600}
"""Bytes per joint state of robot1's planning (model, messages, values, policies)."""
STEP_BYTES = 48
"""Bytes per robot and recorded step of a trajectory (measured peaks: 37 for one robot
and 76 for two per step, 100,000 trajectories of 10 and 40 steps on a 4x4 floor)."""
POSE_BYTES = 48
"""Bytes per robot and recorded frame of a physics trajectory: (x, y, yaw) float64, held
twice (the batch's and the run's)."""
BATCH_BYTES = 8192
"""Bytes per batch besides its trajectories: its record (about 1.8 KB in memory), its
metrics row, random streams and timings."""
CALIBRATION_MOVE_BYTES = 48
"""Bytes per simulated calibration move: its cell, action and end (int64) and their
temporaries."""
SWEEP_RECORD_BYTES = 4096
"""Bytes per batch of each trial and arm of a sweep: its record in sweep.json's entries
(about 1.8 KB), the file's text and the aggregates' arrays."""
TASKS = ("run", "plan", "infer", "calibrate")
"""What the estimate is for: a loop (run), a plan, a fit to given data, a calibration."""


def footprint(sc, task: str = "run", *, trials: int = 0, arms: int = 1,
              workers: int = 1) -> dict[str, float]:
    """Estimated bytes of the scenario's largest allocations, by part, for ``task`` (one
    of TASKS); ``trials`` > 0: a sweep of that many trials in ``arms`` arms, ``workers``
    runs at once."""
    if task not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, got {task!r}")
    n = sc.floor.rows * sc.floor.cols
    parts = {"geodesic distances": 16.0 * n * n}
    physics = sc.loop.backend == "physics" and task != "infer"
    if physics or task == "calibrate":
        parts |= _calibration(sc, n)
    if task == "calibrate":
        return parts
    parts |= _model(sc, n)
    if task == "run":
        parts |= _loop(sc, n, physics)
    if trials:
        parts = {k: v * max(1, min(workers, trials * arms)) for k, v in parts.items()}
        batches = sc.loop.batches if sc.loop.algorithm != "batch" else 1
        parts["sweep records"] = float(SWEEP_RECORD_BYTES) * trials * arms * batches
    return parts


def _model(sc, n: int) -> dict[str, float]:
    """The floor's features, fits and (two robots) joint model and planner."""
    K = n if sc.inference.kernels == "all" else len(sc.inference.kernels)
    parts = {"features": 40.0 * n * K}
    W = 5 * (K + int(bool(sc.inference.mobile_kernel)))
    parts["fit"] = 24.0 * W * W
    if sc.robot2.policy in ("repulsive", "attracted", "reactive"):
        K2 = n if sc.robot2.kernels == "all" else len(sc.robot2.kernels)
        parts["robot2's policy fit"] = 24.0 * (5 * K2) ** 2
    if sc.robot1 is not None:
        S = n * n + 1
        parts["joint model and planner"] = float(PER_JOINT_STATE[sc.robot1.planner]) * S
        parts["mobile kernel"] = 40.0 * n * n
    return parts


def _loop(sc, n: int, physics: bool) -> dict[str, float]:
    """The loop's trajectories and batch records."""
    loop, R = sc.loop, 1 if sc.robot1 is None else 2
    batches = loop.batches if loop.algorithm != "batch" else 1
    D = float(batches) * loop.trajectories
    parts = {"trajectories": float(STEP_BYTES) * R * D * (loop.length + 1)}
    if physics:
        per_move = sc.physics.move_time * sc.physics.frame_rate
        parts["poses"] = float(POSE_BYTES) * R * D * (loop.length * per_move + 1)
    per_batch = float(BATCH_BYTES)
    if R == 2 and n * n <= PER_BATCH_LIMIT:
        per_batch += 40.0 * n * n
    parts["batch records"] = per_batch * batches
    return parts


def _calibration(sc, n: int) -> dict[str, float]:
    """The physics backend's calibration moves and its measured model."""
    moves = 5.0 * n * sc.physics.calibration_samples
    return {"calibration moves": CALIBRATION_MOVE_BYTES * moves,
            "calibrated model": 80.0 * n * n}


def memory_limit() -> float:
    """Bytes a run may use: PROACTIVE_MEMORY_LIMIT (GiB) when set, else 80% of the
    machine's physical memory."""
    env = os.environ.get("PROACTIVE_MEMORY_LIMIT")
    if env:
        return float(env) * 2**30
    try:
        return 0.8 * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - no sysconf
        return float("inf")
