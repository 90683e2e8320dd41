"""Overlays on the floor: robot2's inferred policy as arrows and Omega as a heat map, one
per batch, shown while the batch plays."""

from __future__ import annotations

import math

import numpy as np

from proactive.sim.grid import XY
from proactive.sim.joint import robot2_given_robot1, shown_cell
from proactive.viz.glyphs import HEAD, SHAFT, arrow_outline
from proactive.viz.replay.keyframes import _Track
from proactive.viz.replay.run import HOLD, Run


def _quads(centres: np.ndarray, half: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned squares (vertices (4N, 3), faces (2N, 3))."""
    off = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * half
    v = (centres[:, None, :] + off[None]).reshape(-1, 2)
    v = np.c_[v, np.full(len(v), z)]
    base = 4 * np.arange(len(centres))[:, None]
    f = (base[:, None] + np.array([[0, 1, 2], [0, 2, 3]])[None]).reshape(-1, 3)
    return v, f


def _polys(polys: list[np.ndarray], colors: list, z: float):
    """Convex polygons (each (k, 2)) -> a triangle mesh with per-vertex colours."""
    verts, faces, cols = [], [], []
    base = 0
    for p, c in zip(polys, colors, strict=True):
        k = len(p)
        verts.append(np.c_[p, np.full(k, z)])
        faces.append(base + np.c_[np.zeros(k - 2), np.arange(1, k - 1), np.arange(2, k)])
        cols.append(np.tile(c, (k, 1)))
        base += k
    return np.vstack(verts), np.vstack(faces).astype(np.uint32), np.vstack(cols)


def _arrow(c: np.ndarray, d: np.ndarray, length: float, h: float) -> list[np.ndarray]:
    """An arrow from near c along unit d, ``length`` long: a shaft (if any) and a head,
    each a convex polygon."""
    head = min(0.16 * h, length)
    outline = arrow_outline(c, d, length, head=head, half_shaft=0.025 * h,
                            half_head=0.07 * h, start=0.08 * h)[0]
    return ([outline[SHAFT]] if length > head else []) + [outline[HEAD]]


def _policy_mesh(run: Run, pi: np.ndarray, z: float):
    """Arrows of robot2's policy per cell (given robot1 at its start cell for two robots)."""
    fl = run.physics.floor
    h, n = fl.grid.cell_size, fl.n
    c1 = None
    if pi.shape[0] != n:  # joint states s1 * n + s2
        c1 = shown_cell(run.scenario.robot1.start, n)
        pi = robot2_given_robot1(pi, n, c1)
    xy = fl.grid.to_xy(np.arange(n))
    polys, colors = [], []
    ink = np.array([0.08, 0.08, 0.12])
    for c in range(n):
        if fl.shelf[c] or c == c1:
            continue
        p = pi[c]
        if p[0] > 0.02:  # Stay: a square of area ~ p
            s = 0.1 * h * math.sqrt(p[0])
            polys.append(xy[c] + np.array([[-s, -s], [s, -s], [s, s], [-s, s]]))
            colors.append(ink)
        for a in range(1, 5):
            if p[a] > 0.02:
                for poly in _arrow(xy[c], XY[a], 0.38 * h * p[a], h):
                    polys.append(poly)
                    colors.append(ink)
    if c1 is not None:  # robot1's cell: a white outline
        x, y = xy[c1]
        a, b, w = 0.48 * h, 0.42 * h, 0.06 * h
        for px, py, hx, hy in ((0, b, a, w / 2), (0, -b, a, w / 2), (b, 0, w / 2, a),
                               (-b, 0, w / 2, a)):
            polys.append(np.array([[x + px - hx, y + py - hy], [x + px + hx, y + py - hy],
                                   [x + px + hx, y + py + hy], [x + px - hx, y + py + hy]]))
            colors.append(np.ones(3))
    return _polys(polys, colors, z), c1


def _omega_cells(run: Run, om: np.ndarray) -> np.ndarray:
    """(n,) sum over actions of Omega, averaged over robot1's cell for two robots."""
    n = run.physics.floor.n
    per = om.sum(axis=1)
    return per if len(per) == n else per.reshape(n, n).mean(axis=0)


def _omega_mesh(run: Run, values: np.ndarray, vmax: float, z: float):
    fl = run.physics.floor
    cells = np.flatnonzero(~fl.shelf)
    v, f = _quads(fl.grid.to_xy(cells), 0.49 * fl.grid.cell_size, z)
    u = np.clip(values[cells] / vmax, 0, 1) if vmax > 0 else np.zeros(len(cells))
    lo, hi = np.array([0.93, 0.96, 1.0]), np.array([0.03, 0.19, 0.55])
    col = lo + u[:, None] * (hi - lo)
    return v, f, np.repeat(col, 4, axis=0)


def _overlays(node, anim, run: Run) -> dict:
    import meshcat.animation as ma
    import meshcat.geometry as mg

    D, F = run.poses.shape[:2]
    per = F - 1 + HOLD * run.frame_rate
    info = {"scenario": run.scenario.name, "frame_rate": run.frame_rate,
            "period": run.period, "trajectories": int(D),
            "bounds": run.bounds.tolist(), "collision_step": run.collision_step.tolist(),
            "move_time": float(run.physics.timeline.total * run.physics.params.timestep),
            "batches": [{k: b.get(k) for k in ("batch", "l1", "error_fraction", "goal_reached",
                                                 "collisions", "value", "oracle_value",
                                                 "explored")} for b in run.batches],
            "robots": list(run.robots), "overlay": None}
    if run.policy is None:
        return info
    h = run.physics.grid.cell_size
    values = [_omega_cells(run, om) for om in run.omega]
    vmax = float(max(v.max() for v in values))
    K = len(run.policy)
    c1 = None
    for k in range(K):
        label = f"batch_{k + 1:02d}" if run.per_batch else "final"
        (pv, pfc, pcol), c1 = _policy_mesh(run, run.policy[k], 0.03 * h)
        pol = node["policy"][label]
        pol.set_object(mg.TriangularMeshGeometry(pv, pfc, pcol),
                       mg.MeshBasicMaterial(vertexColors=True))
        ov, of, ocol = _omega_mesh(run, values[k], vmax, 0.02 * h)
        omg = node["omega"][label]
        omg.set_object(mg.TriangularMeshGeometry(ov, of, ocol),
                       mg.MeshBasicMaterial(vertexColors=True, opacity=0.6))
        if run.per_batch and K > 1:  # shown exactly while batch k's trajectories play
            lo, hi = run.bounds[k] * per, run.bounds[k + 1] * per
            times, vals = [0.0, lo, hi], [k == 0, True, k == K - 1]
            for target in (pol, omg):
                anim.clips[target.path] = ma.AnimationClip(
                    tracks={"visible": _Track("visible", "boolean", times, vals)},
                    fps=run.frame_rate, name=f"{label}_{target.path.entries[-2]}")
    info["overlay"] = {"per_batch": run.per_batch, "robot1_cell": c1, "omega_max": vmax}
    return info
