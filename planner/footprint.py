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

The estimate errs on the side of too much; a scenario whose estimate exceeds the memory
limit is refused before it allocates (proactive.api).
"""

from __future__ import annotations

import os

PER_JOINT_STATE = {"vi": 800, "em": 2600}
"""Bytes per joint state of robot1's planning (model, messages, values, policies)."""


def footprint(sc) -> dict[str, float]:
    """Estimated bytes of the scenario's largest allocations, by part."""
    n = sc.floor.rows * sc.floor.cols
    K = n if sc.inference.kernels == "all" else len(sc.inference.kernels)
    parts = {"geodesic distances": 16.0 * n * n, "features": 40.0 * n * K}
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
