"""The robots' keyframe tracks: recorded poses simplified (Ramer-Douglas-Peucker on time)
into three.js typed-array tracks."""

from __future__ import annotations

import math

import numpy as np

from proactive.viz.replay.run import HOLD, Run

POSITION_TOLERANCE = 0.01
"""Largest position error (in cells) of the simplified keyframes."""


YAW_TOLERANCE = 0.02
"""Largest yaw error (radians) of the simplified keyframes."""


_JUMP = 0.2
"""Frames (of the recorded frame rate) over which robots jump to the next start."""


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
