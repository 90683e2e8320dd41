"""Slip calibration: T(s'|s,a) measured from physics rollouts, by cell class.

Cells are grouped into classes by what lies next to them, north, south, east and west:
open floor, a wall (the floor's edge), a shelf, or a hazard — "interior", "edge N",
"corner NE", "shelf E", "hazard S", "edge N, shelf E", ...  Hazard and shelf cells
themselves are not simulated (hazards are sinks, shelves are never occupied; both get a
self-loop, as in ``Floor.successors``).

For every (class, action) the physics runs ``samples`` moves of one robot, from rest at
the class's cells in turn, and sorts each outcome relative to the move:

    intended  the nominal target (Floor.neighbours[s, a]) when it is not s
    left      the neighbour to the left of the move (LEFT[a]) when it is not s
    right     the neighbour to the right (RIGHT[a]) when it is not s
    stay      s itself
    other     anything else (a physics fault; reported, left out of T)

The class's outcome distribution is then spread onto every cell of the class
(T[s, a, Floor.neighbours[s, a]] = P(intended), ...).  ``counts`` (n, 5, n) keeps the raw
outcomes at the cells actually simulated.

Calibrations are cached on disk under ``physics.cache`` keyed by a hash of the floor,
the physics parameters, the robot MJCF and the MuJoCo version.  With ``rng=None`` the
random stream is derived from that key, so a calibration is a pure function of its
inputs and the cache only saves time.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
from pathlib import Path

import mujoco
import numpy as np

from proactive.atomic import atomic_path
from proactive.sim.abstraction import PhysicsBlowUp, nearest_slot
from proactive.sim.composition import ROBOT_MODELS
from proactive.sim.grid import ACTIONS, EAST, LEFT, N_ACTIONS, NORTH, RIGHT, SOUTH, STAY, WEST
from proactive.sim.motion import Floor
from proactive.sim.physics import PhysicsParams, physics_params
from proactive.sim.timing import ON_WHEELS
from proactive.sim.wheeled import physics_floor

OUTCOMES = ("intended", "left", "right", "stay", "other")
"""Relative outcome categories, in column order."""
VERSION = 2
"""Bumped when the physics or the calibration procedure changes (invalidates caches)."""
MAX_FAULT_SHARE = 0.01
"""Calibration moves may fail numerically (and are left out of the counts) up to this
share; more means the physics settings are unstable, and calibrate raises PhysicsBlowUp."""
_DIRS = ((NORTH, "N"), (SOUTH, "S"), (EAST, "E"), (WEST, "W"))


def cell_classes(floor: Floor) -> tuple[np.ndarray, list[str]]:
    """Class of each cell: labels (n,) into names (-1 for hazard and shelf cells).

    A class is the cell's surroundings (walls, shelves, hazards next to it) and, on a floor
    with friction patches, the friction of the cell and of each neighbour that differs
    from it ("mu 0.05, N mu 1"): a move's outcome depends on the floor it starts on and
    the one it heads for."""
    mu = floor.cell_friction
    patched = bool(floor.patches)
    nb = floor.neighbours
    g = floor.grid
    row, col = g.to_rc(np.arange(floor.n))
    labels = np.full(floor.n, -1)
    names: list[str] = []
    for s in range(floor.n):
        if floor.sink[s] or floor.shelf[s]:
            continue
        kinds: dict[str, str] = {}
        for a, d in _DIRS:
            r2, c2 = row[s] + (a == SOUTH) - (a == NORTH), col[s] + (a == EAST) - (a == WEST)
            if not g.inside(r2, c2):
                kinds[d] = "wall"
            elif floor.shelf[g.to_cell(r2, c2)]:
                kinds[d] = "shelf"
            elif floor.sink[nb[s, a]]:
                kinds[d] = "hazard"
        name = _class_name(kinds)
        if patched:
            name += f", mu {mu[s]:g}" + "".join(
                f", {d} mu {mu[nb[s, a]]:g}" for a, d in _DIRS
                if nb[s, a] != s and mu[nb[s, a]] != mu[s])
        if name not in names:
            names.append(name)
        labels[s] = names.index(name)
    return labels, names


def _class_name(kinds: dict[str, str]) -> str:
    walls = "".join(d for d in "NSEW" if kinds.get(d) == "wall")
    parts = []
    if walls:
        parts.append({1: "edge", 2: "corner"}.get(len(walls), "walls") + " " + walls)
    for kind in ("shelf", "hazard"):
        dirs = "".join(d for d in "NSEW" if kinds.get(d) == kind)
        if dirs:
            parts.append(f"{kind} {dirs}")
    return ", ".join(parts) or "interior"


def categorise(floor: Floor, s: np.ndarray, a: np.ndarray, s_next: np.ndarray) -> np.ndarray:
    """Outcome category (index into OUTCOMES) of moves s -a-> s_next (any equal shapes)."""
    nb = floor.neighbours
    s, a, s_next = np.asarray(s), np.asarray(a), np.asarray(s_next)
    cat = np.full(s.shape, 4)
    for k, target in ((2, nb[s, RIGHT[a]]), (1, nb[s, LEFT[a]]), (0, nb[s, a])):
        cat = np.where(s_next == target, k, cat)
    return np.where(s_next == s, 3, cat)


def fold_to_slots(floor: Floor, counts: np.ndarray) -> np.ndarray:
    """Counts (n, 5, n) with every outcome outside a move's four slots (the intended,
    left and right neighbours and the start cell: an overshoot, a diagonal end) moved to
    the nearest slot (Manhattan distance; ties to the earlier of intended, left, right,
    stay; sim.abstraction.nearest_slot).  The floors read every move onto a slot already,
    so only counts from elsewhere change."""
    s, a, s2 = np.nonzero(counts)
    other = categorise(floor, s, a, s2) == len(OUTCOMES) - 1
    if not other.any():
        return counts
    s, a, s2 = s[other], a[other], s2[other]
    nearest = nearest_slot(floor, s, a, s2)
    out = counts.copy()
    moved = counts[s, a, s2]
    out[s, a, s2] = 0
    np.add.at(out, (s, a, nearest), moved)
    return out


def class_counts(floor: Floor, counts: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Per (class, action) outcome counts (C, 5, 5 categories) from raw counts (n, 5, n)."""
    labels, names = cell_classes(floor)
    out = np.zeros((len(names), N_ACTIONS, len(OUTCOMES)), dtype=np.int64)
    s, a, s2 = np.nonzero(counts)
    keep = labels[s] >= 0
    s, a, s2 = s[keep], a[keep], s2[keep]
    np.add.at(out, (labels[s], a, categorise(floor, s, a, s2)), counts[s, a, s2])
    return out, names


def spread(floor: Floor, per_class: np.ndarray) -> np.ndarray:
    """T (n, 5, n) from per-class outcome counts (C, 5, 5): every class's distribution
    over intended/left/right/stay (other left out) on all of its cells."""
    labels, _ = cell_classes(floor)
    nb = floor.neighbours
    n = floor.n
    T = np.zeros((n, N_ACTIONS, n))
    nominal = floor.dense()
    for s in range(n):
        if labels[s] < 0:
            T[s, :, s] = 1.0
            continue
        for a in range(N_ACTIONS):
            c = per_class[labels[s], a, :4].astype(float)
            if c.sum() == 0:  # never simulated: fall back to the nominal model's row
                T[s, a] = nominal[s, a]
                continue
            p = c / c.sum()
            for k, target in enumerate((nb[s, a], nb[s, LEFT[a]], nb[s, RIGHT[a]], s)):
                T[s, a, target] += p[k]
    return T


def outcome_slots(floor: Floor, T: np.ndarray) -> np.ndarray:
    """T (n, 5, n) in the slot form of ``Floor.outcome_slots`` (n, 5 actions, 5 slots):
    P(the outcome is nominal neighbour slot c | cell, action), the first of coinciding slots
    carrying the probability.  Calibrated outcomes are all nominal neighbours, so this is
    exact; sim.joint's joint model takes this form."""
    nb = floor.neighbours
    same = nb[:, :, None] == nb[:, None, :]
    first = ~np.tril(same, -1).any(axis=2)  # (n, 5 slots)
    s = np.arange(floor.n)[:, None, None]
    a = np.arange(N_ACTIONS)[None, :, None]
    return np.where(first[:, None, :], T[s, a, nb[:, None, :]], 0.0)


def nominal_per_class(floor: Floor) -> np.ndarray:
    """(C, 5, 5) the nominal model's outcome probabilities per class and action."""
    labels, names = cell_classes(floor)
    T = floor.dense()
    out = np.zeros((len(names), N_ACTIONS, len(OUTCOMES)))
    for c in range(len(names)):
        s = int(np.flatnonzero(labels == c)[0])
        for a in range(N_ACTIONS):
            cat = categorise(floor, np.full(floor.n, s), np.full(floor.n, a), np.arange(floor.n))
            np.add.at(out[c, a], cat, T[s, a])
    return out


# ----------------------------------------------------------------------------- the run


WHEELED_ONLY = ("robot", "payload", "wheel_friction_spread", "variants")
"""[physics] keys that only the wheeled robot reads (left out of the gantry's cache key,
so that its calibrations, and the numbers that come from them, stay as they were)."""
LATER = ("cone", "integrator")
"""Keys left out of the key at their default, for the same reason: the calibrations made
before they existed keep their keys."""


def cache_key(floor: Floor, params: PhysicsParams, samples: int) -> str:
    """Hex digest identifying a calibration: floor, physics parameters, robot MJCF bytes,
    MuJoCo version and the calibration code version (threads and cache do not count)."""
    params = physics_params(params, floor.grid.cell_size)
    wheeled = params.robot in ON_WHEELS
    xml = Path(params.robot_xml) if params.robot_xml else ROBOT_MODELS[params.robot]
    try:
        robot = hashlib.sha256(xml.read_bytes()).hexdigest()
    except OSError:
        robot = str(xml)
    g = floor.grid
    floor_doc = [g.rows, g.cols, g.cell_size, list(floor.obstacles), list(floor.shelves),
                 "-" if wheeled else floor.slip]  # the wheeled robot does not draw slips
    skip = {"threads", "cache"} | ({"disturbance"} if wheeled else set(WHEELED_ONLY))
    physics = {k: v for k, v in vars(params).items() if k not in skip
               and not (k in LATER and v == getattr(type(params)(), k))}
    if wheeled:  # the floor's friction decides; the gantry never touches the floor
        floor_doc.append([float(mu) for mu in floor.cell_friction])
        floor_doc.append("flush tiles")  # the wheels roll on flush tiles: no ledge at a patch
    if any(floor.slope):
        floor_doc.append(["slope", *map(float, floor.slope)])
    doc = {"floor": floor_doc, "physics": physics, "samples": samples, "robot": robot,
           "mujoco": mujoco.__version__, "version": VERSION}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def calibrate(floor: Floor, physics=None, samples: int | None = None, rng=None, *,
              cache: str | os.PathLike | None = None, progress: bool = False
              ) -> tuple[np.ndarray, np.ndarray]:
    """Measure T(s'|s,a) on the physics floor: returns T (n, 5, n) and counts (n, 5, n).

    physics: PhysicsParams or a [physics] section (None: defaults); samples: moves per
    (cell class, action) (default ``physics.calibration_samples``); rng: seed or Generator
    (None: derived from the cache key, and the result is cached); cache: folder overriding
    ``physics.cache`` ("" disables caching).  Moves that fail numerically are left out of
    the counts; more than MAX_FAULT_SHARE of them raise PhysicsBlowUp.
    """
    params = physics_params(physics, floor.grid.cell_size)
    samples = params.calibration_samples if samples is None else int(samples)
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    key = cache_key(floor, params, samples)
    folder = params.cache if cache is None else os.fspath(cache)
    path = Path(folder).expanduser() / f"calibration-{key[:24]}.npz" if folder else None
    use_cache = path is not None and rng is None
    if use_cache and path.exists():
        try:
            with np.load(path) as z:
                if str(z["key"]) == key:
                    return z["T"], z["counts"]
        except (OSError, ValueError, KeyError):
            pass  # unreadable: recalibrate and overwrite
    gen = np.random.default_rng(int(key[:16], 16) if rng is None else rng)
    labels, names = cell_classes(floor)
    cells, actions = [], []
    for c in range(len(names)):
        members = np.flatnonzero(labels == c)
        for a in range(N_ACTIONS):
            cells.append(members[np.arange(samples) % len(members)])
            actions.append(np.full(samples, a))
    cells, actions = np.concatenate(cells), np.concatenate(actions)
    pf = physics_floor(floor, params, n_robots=1)
    end = np.empty_like(cells)
    chunk = 4096
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(cells), desc="calibrating the motion model", unit="move",
                   file=sys.stderr, leave=False)
    for lo in range(0, len(cells), chunk):
        sl = slice(lo, lo + chunk)
        end[sl] = pf.sample_moves(cells[sl, None], actions[sl, None], gen)[0][:, 0]
        if bar is not None:
            bar.update(len(cells[sl]))
    if bar is not None:
        bar.close()
    failed = end < 0  # reset after a numerical failure: not an outcome
    if failed.mean() > MAX_FAULT_SHARE:
        raise PhysicsBlowUp(f"physics blow-up: {int(failed.sum())} of {len(end)} calibration "
                            "moves failed numerically (NaN, a solver warning, a robot through "
                            "a wall): the physics is unstable with these settings (try a "
                            "smaller physics.noise, disturbance, max_force or timestep)")
    counts = np.zeros((floor.n, N_ACTIONS, floor.n), dtype=np.int64)
    np.add.at(counts, (cells[~failed], actions[~failed], end[~failed]), 1)
    T = spread(floor, class_counts(floor, fold_to_slots(floor, counts))[0])
    if use_cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, T=T, counts=counts, key=np.array(key))
    return T, counts


# ----------------------------------------------------------------------------- the report


def wilson(k: np.ndarray, n: np.ndarray, z: float = 1.96) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval (lo, hi) for k successes out of n (arrays; n = 0 gives 0, 1)."""
    k, n = np.asarray(k, float), np.asarray(n, float)
    safe = np.maximum(n, 1)
    p = k / safe
    denom = 1 + z**2 / safe
    centre = (p + z**2 / (2 * safe)) / denom
    half = z * np.sqrt(p * (1 - p) / safe + z**2 / (4 * safe**2)) / denom
    return np.where(n > 0, centre - half, 0.0), np.where(n > 0, centre + half, 1.0)


def calibration_rows(floor: Floor, counts: np.ndarray) -> list[dict]:
    """One dict per (class, action): class, action, n, and per outcome the measured rate,
    its 95% Wilson interval, the nominal rate and whether the nominal rate lies inside."""
    per, names = class_counts(floor, counts)
    nominal = nominal_per_class(floor)
    labels, _ = cell_classes(floor)
    rows = []
    for c, name in enumerate(names):
        for a in range(N_ACTIONS):
            n = int(per[c, a].sum())
            lo, hi = wilson(per[c, a], np.full(len(OUTCOMES), n))
            row = {"class": name, "cells": int((labels == c).sum()), "action": ACTIONS[a],
                   "n": n}
            for k, out in enumerate(OUTCOMES):
                rate = float(per[c, a, k] / n) if n else math.nan
                row[out] = {"rate": rate, "lo": float(lo[k]), "hi": float(hi[k]),
                            "nominal": float(nominal[c, a, k]),
                            "agrees": bool(lo[k] <= nominal[c, a, k] + 1e-12
                                           and nominal[c, a, k] - 1e-12 <= hi[k])}
            rows.append(row)
    return rows


def calibration_table(floor: Floor, counts: np.ndarray, *, moves_only: bool = False) -> str:
    """A plain-text table of the measured outcome rates per (class, action) with 95%
    intervals and the nominal model's rate in brackets; '*' marks a nominal rate outside
    the interval.  moves_only drops the Stay rows."""
    rows = calibration_rows(floor, counts)
    w = max([22] + [len(r["class"]) for r in rows])
    head = (f"{'class':<{w}} {'cells':>5} {'action':<6} {'n':>5}  "
            + "  ".join(f"{o:^27}" for o in OUTCOMES[:4]) + f"  {'other':>5}")
    lines = [head, "-" * len(head)]
    for row in rows:
        if moves_only and row["action"] == ACTIONS[STAY]:
            continue
        cols = []
        for out in OUTCOMES[:4]:
            r = row[out]
            flag = " " if r["agrees"] else "*"
            cols.append(f"{r['rate']:.3f} [{r['lo']:.3f},{r['hi']:.3f}]({r['nominal']:.2f}){flag}"
                        .rjust(27))
        other = round(row["other"]["rate"] * row["n"]) if row["n"] else 0
        lines.append(f"{row['class']:<{w}} {row['cells']:>5} {row['action']:<6} {row['n']:>5}  "
                     + "  ".join(cols) + f"  {other:>5}")
    return "\n".join(lines)
