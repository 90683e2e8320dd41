"""Replays of a physics run folder in MeshCat (DESIGN.md §8).

``write_replay_html`` writes ONE self-contained HTML file: MeshCat's viewer script and
every scene command are inlined, so it opens from disk with no server and no network.
``serve_replay`` shows the same scene live in MeshCat on 127.0.0.1 until Ctrl-C.

The scene comes from the compiled MjModel of the run's floor (``sim.physics.PhysicsFloor``
rebuilt from the run's scenario.toml): every visible geom (groups 0-2, MuJoCo's default)
of type plane, box, cylinder, sphere, capsule or ellipsoid, with its size, colour and the
plane's checker texture.  MuJoCo's sizes are halves and its cylinders run along z; MeshCat
boxes take full lengths and its cylinders run along y, so cylinders get a quarter turn
about x.  The floor is shifted so that its centre is MeshCat's origin (where the orbit
camera looks).

Timeline.  All trajectories of the run play one after another, in the order of
trajectories.npz (batch by batch): trajectory k starts at ``k * (duration + HOLD)``
seconds, holds its last pose for ``HOLD`` seconds, then the robots jump to the next start.
The robots' poses are keyframes of ONE ``meshcat.animation.Animation`` (set once), with
redundant keyframes dropped: a key is kept only where linear interpolation between the
kept keys would be off by more than ``POSITION_TOLERANCE`` cells or ``YAW_TOLERANCE``
radians (Ramer-Douglas-Peucker on time): a 30-batch ch4-multi run (300 trajectories,
60300 frames per robot) keeps about 26000 position and 900 orientation keys per robot, and
its page is about 2 MB, 0.85 MB of which is MeshCat's viewer script.
Tracks are written as typed arrays (three.js's ``times``/``values`` form of a keyframe
track) rather than MeshCat's per-key dictionaries.

Overlays (under ``replay/overlay``, each can be hidden in MeshCat's scene tree):
``policy`` draws robot2's inferred policy as arrows (length ~ probability, a square for
Stay) given robot1 at its start cell (outlined in white; single-robot runs: the policy
itself); ``omega`` is a blue heat map of Omega summed over actions and averaged over
robot1's cell (darker = more uncertain, one colour scale for the whole run).  Per batch
overlays: when posterior.npz holds per-batch arrays ``pi_hat_batches`` (B, S, 5) and
``omega_batches`` (B, S, 5), there is one overlay per batch and a boolean ``visible``
track in the same Animation shows batch b's overlay exactly while batch b's trajectories
play.  Run folders that hold only the final posterior (``pi_hat``, ``omega``) get one
overlay, labelled "final posterior", shown throughout.

MeshCat's ``Visualizer.static_html()`` asks a running server for its scene; here the
commands are recorded in-process (``_Recorder``, no server, no port) and written into the
page that server would write (its viewer script inline), except that they are decoded
synchronously, in order (the server's page fetch()es data: URLs, which may resolve late).

The page adds a caption (batch, trajectory, time, the batch's metrics) and accepts a URL
hash ``#t=SECONDS`` that pauses the animation at that time (``replay.html#t=12.5``).
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from proactive.atomic import atomic_path
from proactive.config import Scenario, ScenarioError
from proactive.sim.grid import XY
from proactive.sim.joint import robot2_given_robot1, shown_cell
from proactive.viz.glyphs import HEAD, SHAFT, arrow_outline

__all__ = ["HOLD", "Run", "build_scene", "load_run", "replay_html", "serve_replay", "simplify",
           "write_replay_html"]

HOLD = 0.5
"""Seconds each trajectory's last pose is held before the next trajectory starts."""
POSITION_TOLERANCE = 0.01
"""Largest position error (in cells) of the simplified keyframes."""
YAW_TOLERANCE = 0.02
"""Largest yaw error (radians) of the simplified keyframes."""
_JUMP = 0.2
"""Frames (of the recorded frame rate) over which robots jump to the next start."""
_VISIBLE_GROUPS = 3
"""Geom groups 0, 1, 2 are drawn (MuJoCo's default mjvOption.geomgroup)."""
"""World directions (x east, y north) of Stay, North, South, East, West."""


# ----------------------------------------------------------------------------- the run


def _meshcat():
    """meshcat, imported with its server module's pyzmq deprecation warning silenced."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated",
                                DeprecationWarning)
        import meshcat
    return meshcat


@dataclass
class Run:
    """A physics run folder, loaded for replay."""

    folder: Path
    scenario: Scenario
    poses: np.ndarray
    """(D, F, R, 3) x, y, yaw per frame; R = 2 (robot1, robot2) or 1 (robot2)."""
    frame_rate: float
    robots: tuple[str, ...]
    bounds: np.ndarray
    """(B + 1,) batch b (1-based) covers trajectories bounds[b-1]:bounds[b]."""
    batches: list[dict]
    collision_step: np.ndarray
    """(D,) the move in which the robots touched, -1 if never."""
    policy: np.ndarray | None
    """(K, S, 5) robot2's inferred policy per overlay (K = B batches, or 1 = final)."""
    omega: np.ndarray | None
    """(K, S, 5) Omega per overlay."""
    per_batch: bool
    physics: object
    """sim.physics.PhysicsFloor of the run's floor (its ``model`` is the MjModel)."""

    @property
    def duration(self) -> float:
        """Seconds of one trajectory (its frames)."""
        return (self.poses.shape[1] - 1) / self.frame_rate

    @property
    def period(self) -> float:
        """Seconds from one trajectory's start to the next's."""
        return self.duration + HOLD


def _load_npz(folder: Path, name: str) -> dict[str, np.ndarray]:
    path = folder / name
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception as err:  # OSError, BadZipFile, ValueError, EOFError
        raise ScenarioError(str(path), "-", f"not a readable .npz file ({err})") from None


def load_run(run_dir: str | os.PathLike) -> Run:
    """Read a physics run folder; bad input raises ScenarioError (one line)."""
    from proactive.config import load_scenario
    from proactive.planner.world import make_floor
    from proactive.sim.abstraction import PhysicsModelError
    from proactive.sim.physics import PhysicsFloor, physics_params

    folder = Path(run_dir)
    if not folder.is_dir():
        raise ScenarioError(str(folder), "-", "not a run folder (no such directory)")
    missing = [f for f in ("summary.json", "trajectories.npz", "scenario.toml")
               if not (folder / f).is_file()]
    if missing:
        raise ScenarioError(str(folder), missing[0], "not a run folder (missing "
                            f"{', '.join(missing)}; write one with proactive run)")
    sc = load_scenario(folder / "scenario.toml")
    try:
        summary = json.loads((folder / "summary.json").read_text())
        batches = list(summary["batches"])
        bounds = np.array([0] + [int(b["trajectories"]) for b in batches])
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ScenarioError(str(folder / "summary.json"), "batches",
                            f"unreadable batch list ({err})") from None
    traj = _load_npz(folder, "trajectories.npz")
    tfile = str(folder / "trajectories.npz")
    if "poses" not in traj:
        raise ScenarioError(tfile, "poses", "the run has no recorded poses (a discrete-backend "
                            "run); replays need a run with loop.backend = \"physics\"")
    poses = np.asarray(traj["poses"], dtype=float)
    if poses.ndim == 3:  # (D, F, 3): one robot
        poses = poses[:, :, None]
    if poses.ndim != 4 or poses.shape[2] not in (1, 2) or poses.shape[3] != 3 \
            or poses.shape[1] < 2 or poses.shape[0] < 1:
        raise ScenarioError(tfile, "poses", f"expected shape (D, frames, R, 3) with R = 1 or 2, "
                            f"got {tuple(traj['poses'].shape)}")
    if not np.isfinite(poses).all():
        raise ScenarioError(tfile, "poses", "NaN or infinite poses")
    rate = float(traj.get("frame_rate", np.array(sc.physics.frame_rate)))
    if not rate > 0:
        raise ScenarioError(tfile, "frame_rate", f"must be > 0, got {rate}")
    D, R = poses.shape[0], poses.shape[2]
    if bounds[-1] != D or (np.diff(bounds) < 0).any():
        raise ScenarioError(str(folder / "summary.json"), "batches", f"trajectory counts "
                            f"{bounds[1:].tolist()} do not match the {D} trajectories")
    cstep = np.asarray(traj.get("collision_step", np.full(D, -1)), dtype=np.int64).reshape(-1)
    if len(cstep) != D:
        cstep = np.full(D, -1)
    floor = make_floor(sc.floor)
    n = floor.n
    policy = omega = None
    per_batch = False
    if (folder / "posterior.npz").is_file():
        post = _load_npz(folder, "posterior.npz")
        S = n if R == 1 else n * n
        pfile = str(folder / "posterior.npz")
        if "pi_hat_batches" in post and "omega_batches" in post:
            policy, omega, per_batch = post["pi_hat_batches"], post["omega_batches"], True
            want = (len(batches), S, 5)
        elif "pi_hat" in post and "omega" in post:
            policy, omega = post["pi_hat"][None], post["omega"][None]
            want = (1, S, 5)
        if policy is not None:
            names = ("pi_hat_batches", "omega_batches") if per_batch else ("pi_hat", "omega")
            for key, arr in zip(names, (policy, omega), strict=True):
                if arr.shape != want or not np.isfinite(arr).all():
                    raise ScenarioError(pfile, key, f"expected finite values of shape "
                                        f"{want[1:]}, got {tuple(arr.shape[1:])}")
    goals = tuple(g for g in (sc.robot1.goal if sc.robot1 else None, sc.robot2.goal)
                  if g is not None)
    try:
        pf = PhysicsFloor(floor, replace(physics_params(sc.physics), threads=1),
                          n_robots=R, goals=goals)
    except PhysicsModelError as err:
        raise ScenarioError(str(folder / "scenario.toml"), err.key, err.problem) from None
    return Run(folder, sc, poses, rate, tuple(pf.robots), bounds, batches, cstep, policy,
               omega, per_batch, pf)


# ----------------------------------------------------------------------------- keyframes


def simplify(t: np.ndarray, v: np.ndarray, tol: float, max_step: float = math.inf
             ) -> np.ndarray:
    """Indices of the keys to keep so that linear interpolation in time between kept keys
    stays within ``tol`` (max-norm) of every value, and no two kept keys differ by more
    than ``max_step`` in any component.  t: (N,), v: (N, k).  Keeps both ends."""
    v = np.asarray(v, dtype=float).reshape(len(t), -1)
    keep = np.zeros(len(t), bool)
    keep[[0, -1]] = True
    stack = [(0, len(t) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        w = (t[i + 1:j] - t[i]) / (t[j] - t[i])
        err = np.abs(v[i + 1:j] - (v[i] + w[:, None] * (v[j] - v[i]))).max(axis=1)
        k = int(np.argmax(err))
        if err[k] > tol or np.abs(v[j] - v[i]).max() > max_step:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return np.flatnonzero(keep)


class _Track:
    """A three.js keyframe track as typed arrays (``times``, ``values``)."""

    def __init__(self, name: str, jstype: str, times, values):
        self.name, self.jstype = name, jstype
        self.times, self.values = np.asarray(times, np.float32), values

    def lower(self) -> dict:
        import umsgpack

        if isinstance(self.values, np.ndarray):  # 0x17: Float32Array in MeshCat's msgpack
            values = umsgpack.Ext(0x17, np.ascontiguousarray(self.values, "<f4").tobytes())
        else:
            values = list(self.values)
        return {"name": "." + self.name, "type": self.jstype,
                "times": umsgpack.Ext(0x17, self.times.astype("<f4").tobytes()),
                "values": values}


def _robot_tracks(run: Run, r: int, z: float) -> tuple[_Track, _Track]:
    """Position and quaternion tracks (times in frames) of robot r over the whole run."""
    D, F = run.poses.shape[:2]
    per = F - 1 + HOLD * run.frame_rate  # frames from one trajectory's start to the next
    tol = POSITION_TOLERANCE * run.physics.grid.cell_size
    frames = np.arange(F, dtype=float)
    tracks = {"position": ([], []), "quaternion": ([], [])}
    for k in range(D):
        xy = run.poses[k, :, r, :2]
        yaw = np.unwrap(run.poses[k, :, r, 2])
        ip = simplify(frames, xy, tol)
        iq = simplify(frames, yaw[:, None], YAW_TOLERANCE, max_step=math.pi / 2)
        t0 = k * per
        for name, idx, values in (("position", ip, np.c_[xy[ip], np.full(len(ip), z)]),
                                  ("quaternion", iq, _quat(yaw[iq]))):
            tt, vv = tracks[name]
            # hold the last pose until _JUMP frames before the next trajectory starts
            tt.append(np.r_[t0 + frames[idx], t0 + per - _JUMP])
            vv.append(np.vstack([values, values[-1:]]))
    (pt, pv), (qt, qv) = tracks["position"], tracks["quaternion"]
    return (_Track("position", "vector3", np.concatenate(pt), np.concatenate(pv)),
            _Track("quaternion", "quaternion", np.concatenate(qt), np.concatenate(qv)))


def _quat(yaw: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions (x, y, z, w) of rotations by yaw about z (three.js order)."""
    yaw = np.asarray(yaw, float)
    z = np.zeros_like(yaw)
    return np.stack([z, z, np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)


# ----------------------------------------------------------------------------- geometry


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _pose(pos, mat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.asarray(mat, float).reshape(3, 3)
    T[:3, 3] = pos
    return T


def _material(model, g: int):
    """A MeshLambertMaterial with the geom's colour (its material's rgba if it has one)
    and, for a textured 2D material, the texture as a PNG repeated like MuJoCo does."""
    import meshcat.geometry as mg
    import mujoco

    mat = int(model.geom_matid[g])
    rgba = np.asarray(model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g], float)
    opts = {"opacity": float(rgba[3])} if rgba[3] < 1 else {}
    if mat >= 0:
        tex = np.atleast_1d(model.mat_texid[mat])
        tid = int(tex[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] if tex.size > 1 else tex[0])
        if tid >= 0 and int(model.tex_type[tid]) == int(mujoco.mjtTexture.mjTEXTURE_2D):
            from PIL import Image

            w, h, c = (int(model.tex_width[tid]), int(model.tex_height[tid]),
                       int(model.tex_nchannel[tid]))
            a = int(model.tex_adr[tid])
            img = np.asarray(model.tex_data[a:a + w * h * c], np.uint8).reshape(h, w, c)
            buf = io.BytesIO()
            Image.fromarray(img[..., :3] if c >= 3 else img[..., 0]).save(buf, "PNG",
                                                                          optimize=True)
            rep = np.asarray(model.mat_texrepeat[mat], float)
            if model.mat_texuniform[mat]:  # texrepeat per metre: repeats over the extent
                size = np.where(model.geom_size[g][:2] > 0, model.geom_size[g][:2],
                                model.stat.extent)
                # MuJoCo draws a plane's uniform texture once per 2 / texrepeat metres
                # (measured on its offscreen render), other geoms once per 1 / texrepeat
                plane = int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_PLANE)
                rep = rep * size * (1 if plane else 2)
            opts["map"] = mg.ImageTexture(mg.PngImage(buf.getvalue()), wrap=[1000, 1000],
                                          repeat=[float(rep[0]), float(rep[1])])
    color = int(np.clip(rgba[0] * 255, 0, 255)) << 16 | int(np.clip(rgba[1] * 255, 0, 255)) \
        << 8 | int(np.clip(rgba[2] * 255, 0, 255))
    return mg.MeshLambertMaterial(color=color, **opts)


def _geom_parts(model, g: int) -> list[tuple[object, np.ndarray]]:
    """MeshCat geometries and their transforms in the geom's frame (MuJoCo -> MeshCat)."""
    import meshcat.geometry as mg
    import mujoco

    T = mujoco.mjtGeom
    kind, size = int(model.geom_type[g]), np.asarray(model.geom_size[g], float)
    if kind == T.mjGEOM_PLANE:
        sx, sy = (s if s > 0 else model.stat.extent for s in size[:2])
        thick = 0.002 * max(sx, sy)
        off = np.eye(4)
        off[2, 3] = -thick / 2  # the top face is the plane
        return [(mg.Box([2 * sx, 2 * sy, thick]), off)]
    if kind == T.mjGEOM_BOX:  # MuJoCo: half sizes; MeshCat: full lengths
        return [(mg.Box(list(2 * size)), np.eye(4))]
    if kind == T.mjGEOM_SPHERE:
        return [(mg.Sphere(size[0]), np.eye(4))]
    if kind == T.mjGEOM_ELLIPSOID:
        return [(mg.Ellipsoid(list(size)), np.eye(4))]
    if kind in (T.mjGEOM_CYLINDER, T.mjGEOM_CAPSULE):  # MuJoCo: along z; MeshCat: along y
        parts = [(mg.Cylinder(2 * size[1], size[0]), _rot_x(math.pi / 2))]
        if kind == T.mjGEOM_CAPSULE:
            for sign in (-1, 1):
                end = np.eye(4)
                end[2, 3] = sign * size[1]
                parts.append((mg.Sphere(size[0]), end))
        return parts
    return []  # meshes, height fields, SDFs: not in the floor's model


def _clean(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _add_geoms(vis, model, geoms, frame: np.ndarray) -> None:
    """Set each geom under ``vis``; frame: 4x4 world -> parent (inverse of its pose)."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for g in geoms:
        parts = _geom_parts(model, g)
        if not parts:
            continue
        name = _clean(model.geom(g).name or f"geom{g}")
        T = frame @ _pose(data.geom_xpos[g], data.geom_xmat[g])
        mat = _material(model, g)
        node = vis[name]
        if len(parts) == 1:
            geom, local = parts[0]
            node.set_object(geom, mat)
            node.set_transform(T @ local)
            continue
        node.set_transform(T)
        for i, (geom, local) in enumerate(parts):
            node[f"part{i}"].set_object(geom, mat)
            node[f"part{i}"].set_transform(local)


# ----------------------------------------------------------------------------- overlays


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


# ----------------------------------------------------------------------------- the scene


def build_scene(vis, run: Run) -> dict:
    """Send the replay's scene and its one Animation to a MeshCat Visualizer.

    Returns the caption data of the HTML page (timeline, batches, overlay notes).
    """
    _meshcat()
    import meshcat.animation as ma
    import mujoco

    pf, model = run.physics, run.physics.model
    grid = pf.grid
    width, depth = grid.cols * grid.cell_size, grid.rows * grid.cell_size
    centre = np.array([width / 2, depth / 2, 0.0])
    root = vis["replay"]
    shift = np.eye(4)
    shift[:3, 3] = -centre
    root.set_transform(shift)
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    L = max(width, depth)  # the camera (y up in its parent): 70 degrees above the south
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 1.3 * L, 0.47 * L])

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    bases = {}
    for r in run.robots:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{r}/base")
        if b < 0:  # a custom robot: the root body of the robot's x joint
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{r}/x")
            b = int(model.body_rootid[model.jnt_bodyid[j]])
        bases[r] = b
    visible = [g for g in range(model.ngeom) if model.geom_group[g] < _VISIBLE_GROUPS
               and (model.mat_rgba[model.geom_matid[g]][3] if model.geom_matid[g] >= 0
                    else model.geom_rgba[g][3]) > 0]
    root_of = model.body_rootid[model.geom_bodyid[visible]] if visible else np.array([])
    static = [g for g, rt in zip(visible, root_of, strict=True) if rt not in bases.values()]
    _add_geoms(root["floor"], model, static, np.eye(4))

    anim = ma.Animation(default_framerate=run.frame_rate)
    for i, r in enumerate(run.robots):
        b = bases[r]
        body = _pose(data.xpos[b], data.xmat[b])
        node = root[r]
        mine = [g for g, rt in zip(visible, root_of, strict=True) if rt == b]
        _add_geoms(node, model, mine, np.linalg.inv(body))
        first = run.poses[0, 0, i]
        node.set_transform(_pose([first[0], first[1], data.xpos[b][2]], _yaw_mat(first[2])))
        pos, quat = _robot_tracks(run, i, float(data.xpos[b][2]))
        anim.clips[node.path] = ma.AnimationClip(
            tracks={"position": pos, "quaternion": quat}, fps=run.frame_rate, name=r)

    caption = _overlays(root["overlay"], anim, run)
    vis.set_animation(anim, play=True, repetitions=1)
    return caption


def _yaw_mat(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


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


# ----------------------------------------------------------------------------- static HTML


class _Recorder:
    """A stand-in for meshcat's ViewerWindow that keeps the packed commands in order,
    so a scene can be written as a static page without starting a server."""

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower(), force_float_precision="single"))


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#replay-caption {{ position: fixed; left: 8px; top: 8px; max-width: 46em; padding: 6px 9px;
  font: 13px/1.35 sans-serif; color: #111; background: rgba(255, 255, 255, 0.82);
  border-radius: 4px; pointer-events: none; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="replay-caption"></div>
<script>
{viewer}
</script>
<script type="application/json" id="replay-info">{info}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) {{
    var bin = atob(commands[i]), bytes = new Uint8Array(bin.length);
    for (var j = 0; j < bin.length; j++) bytes[j] = bin.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
}})();
</script>
<script>
(function () {{
  var info = JSON.parse(document.getElementById("replay-info").textContent);
  var caption = document.getElementById("replay-caption");
  var anim = viewer.animator;
  function seekHash() {{
    var m = /(?:^#|[#&])t=([0-9.eE+-]+)/.exec(window.location.hash);
    if (!m) return;
    var t = parseFloat(m[1]);
    if (!isFinite(t)) return;
    anim.pause();
    anim.seek(t);
    anim.display_progress(t);
  }}
  function now() {{
    return anim.actions.reduce(function (acc, a) {{ return Math.max(acc, a.time); }}, 0);
  }}
  function fmt(x, d) {{ return (x === null || x === undefined) ? "-" : Number(x).toFixed(d); }}
  function describe(t) {{
    var k = Math.min(info.trajectories - 1, Math.max(0, Math.floor(t / info.period)));
    var b = 0;
    while (b + 1 < info.bounds.length - 1 && k >= info.bounds[b + 1]) b++;
    var bt = info.batches[b] || {{}};
    var s = "<b>" + info.scenario + "</b> &middot; batch " + (b + 1) + "/" +
      (info.bounds.length - 1) + " &middot; trajectory " + (k + 1) + "/" + info.trajectories +
      " &middot; t = " + t.toFixed(1) + " s";
    if (info.robots && info.robots.length === 2)
      s += " &middot; <span style='color:#2673f2'>&#9679; robot1</span> " +
        "<span style='color:#f28c1a'>&#9679; robot2</span>";
    var move = Math.floor((t - k * info.period) / info.move_time);
    if (info.collision_step[k] >= 0 && move >= info.collision_step[k])
      s += " &middot; <b>collision</b> in move " + (info.collision_step[k] + 1);
    s += "<br>batch L1 " + fmt(bt.l1, 2) + ", error fraction " + fmt(bt.error_fraction, 3);
    if (bt.goal_reached !== null && bt.goal_reached !== undefined)
      s += ", goal reached " + bt.goal_reached + ", collisions " + bt.collisions;
    if (bt.value !== null && bt.value !== undefined)
      s += "<br>robot1's plan: value " + fmt(bt.value, 3) + " of the oracle's " +
        fmt(bt.oracle_value, 3) + (bt.explored ? " (an exploring batch)" : "");
    var ov = info.overlay;
    if (ov) {{
      s += "<br>arrows: robot2's inferred policy" + (ov.robot1_cell === null ? "" :
        " given robot1 at cell " + ov.robot1_cell + " (outlined)") +
        "; blue: &Omega; summed over actions" + (ov.robot1_cell === null ? "" :
        ", mean over robot1's cell") + " (darkest = " + ov.omega_max.toFixed(2) + ")" +
        (ov.per_batch ? "; per batch" : "; final posterior (per-batch posteriors not recorded)");
    }}
    return s;
  }}
  var last = null;
  function tick() {{
    var s = describe(now());
    if (s !== last) {{ caption.innerHTML = s; last = s; }}
    window.requestAnimationFrame(tick);
  }}
  seekHash();
  window.addEventListener("hashchange", seekHash);
  tick();
}})();
</script>
</body>
</html>
"""


def _viewer_js() -> str:
    meshcat = _meshcat()

    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8").replace("</script", "<\\/script")


def replay_html(run: Run) -> str:
    """The replay page of a loaded run, as text."""
    meshcat = _meshcat()

    rec = _Recorder()
    info = build_scene(meshcat.Visualizer(window=rec), run)
    cmds = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in rec.commands)
    return _PAGE.format(title=html.escape(f"replay: {run.scenario.name}"), viewer=_viewer_js(),
                        info=json.dumps(info).replace("</", "<\\/"), commands=cmds)


def write_replay_html(run_dir: str | os.PathLike, html_path: str | os.PathLike | None = None
                      ) -> Path:
    """Write the self-contained replay page of a physics run folder (default
    RUN_DIR/replay.html); bad input raises ScenarioError.  Returns the file's path."""
    run = load_run(run_dir)
    out = Path(html_path) if html_path is not None else run.folder / "replay.html"
    text = replay_html(run)
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return out


# ----------------------------------------------------------------------------- live


def _bridge_main() -> None:
    """A MeshCat server whose web server, like its ZMQ socket, listens on 127.0.0.1 only
    (meshcat's own server listens on every interface)."""
    _meshcat()
    import tornado.web
    from meshcat.servers import zmqserver as zs

    class LocalApp(tornado.web.Application):
        def listen(self, port, address="127.0.0.1", **kwargs):
            return super().listen(port, address="127.0.0.1", **kwargs)

    class LocalBridge(zs.ZMQWebSocketBridge):
        def make_app(self):
            return LocalApp([
                (r"/static/(.*)", zs.StaticFileHandlerNoCache,
                 {"path": zs.VIEWER_ROOT, "default_filename": zs.VIEWER_HTML}),
                (r"/", zs.WebSocketHandler, {"bridge": self})])

    bridge = LocalBridge(host="127.0.0.1")
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


def _start_server() -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-u", "-m", "proactive.viz.replay",
                             "--meshcat-server"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    zmq_url = None
    deadline = time.monotonic() + 30
    while zmq_url is None:
        line = proc.stdout.readline().decode("utf-8", "replace").strip()
        if line.startswith("zmq_url="):
            zmq_url = line.split("=", 1)[1]
        elif proc.poll() is not None or time.monotonic() > deadline:
            _stop(proc)
            raise RuntimeError("the MeshCat server did not start")
    proc.stdout.readline()  # web_url=...
    return proc, zmq_url


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server process (Visualizer.close() is broken in meshcat 0.3.2)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdout:
        proc.stdout.close()


def serve_replay(run_dir: str | os.PathLike, *, ready=None) -> None:
    """Show a run's replay live in MeshCat on 127.0.0.1: prints the URL and blocks until
    Ctrl-C, then stops the server.  ``ready(url)``, if given, is called once the scene is
    loaded instead of blocking (tests)."""
    meshcat = _meshcat()
    from meshcat.visualizer import ViewerWindow

    run = load_run(run_dir)
    proc, zmq_url = _start_server()
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # it prints the URL; we do below
            window = ViewerWindow(zmq_url=zmq_url, start_server=False, server_args=[])
        vis = meshcat.Visualizer(window=window)
        build_scene(vis, run)
        url = window.web_url
        print(f"replay of {run.folder} at {url} (Ctrl-C to stop)", flush=True)
        if ready is not None:
            ready(url)
            return
        def interrupt(signum, frame):
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGTERM, interrupt)  # kill PID stops it cleanly too
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
        finally:
            signal.signal(signal.SIGTERM, previous)
    finally:
        _stop(proc)


if __name__ == "__main__":
    if sys.argv[1:] == ["--meshcat-server"]:
        _bridge_main()
    else:
        sys.exit("usage: proactive replay RUN_DIR [--html FILE | --serve]")
