"""A physics run folder loaded for replay: poses, batches, posteriors and the floor's
MjModel (rebuilt from the run's scenario.toml)."""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from proactive.config import Scenario, ScenarioError

HOLD = 0.5
"""Seconds each trajectory's last pose is held before the next trajectory starts."""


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
    from proactive.sim.abstraction import PhysicsModelError
    from proactive.sim.motion import make_floor
    from proactive.sim.physics import physics_params
    from proactive.sim.wheeled import physics_floor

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
        params = replace(physics_params(sc.physics, sc.floor.cell_size), threads=1)
        pf = physics_floor(floor, params, n_robots=R, goals=goals)
    except PhysicsModelError as err:
        raise ScenarioError(str(folder / "scenario.toml"), err.key, err.problem) from None
    return Run(folder, sc, poses, rate, tuple(pf.robots), bounds, batches, cstep, policy,
               omega, per_batch, pf)
