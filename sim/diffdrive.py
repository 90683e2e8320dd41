"""The differential-drive robot on the physics floor (``physics.robot = "diffdrive"``).

``DiffDriveFloor`` is :class:`sim.wheeled.WheeledFloor` with the robot of
``models/diffdrive.xml``: two driven wheels on an axle across the chassis and two ball
casters, so the base moves along its heading or turns on the spot, never sideways.  Its
heading is East (0) between moves.  A move East or West drives forward or backward; a
move North or South turns on the spot to face it (a quarter turn, minimum-jerk in the
heading, ``TURN_SHARE`` of the move), drives (``DIFF_DRIVE_SHARE``), turns back to East,
and settles on the nearest of the move's slots like the swerve robot.  The turns are
where the floor shows: on oil the wheels cannot give the chassis the torque to turn
on time, the base drives off at an angle or late, and a North or South move ends
short or beside its target more often than an East or West move, which never turns.

The controller closes the loop at 50 Hz: the forward speed is the reference path's
along the heading plus a pull on the position error along the heading (capped at 1.2
cells/s); the yaw rate is the reference turn's plus a pull onto the reference heading
(capped at ``_MAX_YAW_RATE``); each wheel's velocity servo runs at
(v -+ omega * half track) / radius.  The disturbance, model variants, threads and end
reading are the swerve robot's (sim/wheeled.py).
"""

from __future__ import annotations

import mujoco
import numpy as np

from proactive.sim.timing import DIFF_DRIVE_SHARE, TURN_SHARE
from proactive.sim.wheeled import WheeledFloor, min_jerk_at

__all__ = ["DiffDriveFloor"]

_GAIN = 3.0
"""1/s: the pull of the forward speed onto the reference position."""
_MAX_SPEED = 1.2
"""Cells per second the forward speed is capped at."""
_YAW_GAIN = 6.0
"""1/s: the pull of the yaw rate onto the reference heading."""
_MAX_YAW_RATE = 6.0
"""rad/s the yaw-rate command is capped at."""


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


class DiffDriveFloor(WheeledFloor):
    """A MuJoCo floor with one or two differential-drive robots that execute grid actions;
    the attributes of :class:`sim.wheeled.WheeledFloor`, with ``half_track`` (m) and
    ``drive`` (R, 2) the left and right wheels' actuators."""

    ROBOT = "diffdrive"

    def _drive_layout(self, m: mujoco.MjModel, find) -> None:
        r0 = self.robots[0]
        left = find("body", f"{r0}/wheel_left")
        self.half_track = float(abs(m.body_pos[left][1]))
        self.radius = float(m.geom_size[m.body_geomadr[left], 0])
        self.drive = np.array([[find("actuator", f"{r}/drive_left"),
                                find("actuator", f"{r}/drive_right")] for r in self.robots])

    def _begin(self, cells, actions, held) -> dict:
        move = super()._begin(cells, actions, held)
        d = move["goal"] - move["start"]  # (B, R, 2)
        # a quarter turn to face North or South; East and West drive along the heading
        move["turn"] = np.where(np.abs(d[..., 1]) > np.abs(d[..., 0]),
                                np.sign(d[..., 1]) * (np.pi / 2), 0.0)
        return move

    def _control(self, ctrl: np.ndarray, k0: int, xy: np.ndarray, yaw: np.ndarray,
                 move: dict) -> None:
        """The wheel speeds for the chunk from step k0: turn, drive, turn back, settle."""
        dt, total = self.params.timestep, self.timeline.total
        T = total * dt
        t_turn, t_drive = TURN_SHARE * T, DIFF_DRIVE_SHARE * T
        t = k0 * dt
        turn = move["turn"]
        zero = np.zeros_like(xy)
        if t < t_turn:  # face the move
            shape, rate = min_jerk_at(t / t_turn, t_turn)
            ref, vel, head, head_rate = move["start"], zero, turn * shape, turn * rate
        elif t < t_turn + t_drive:
            shape, rate = min_jerk_at((t - t_turn) / t_drive, t_drive)
            d = move["goal"] - move["start"]
            ref, vel = move["start"] + d * shape, d * rate
            head, head_rate = turn, np.zeros_like(turn)
        elif t < 2 * t_turn + t_drive:  # back to East
            shape, rate = min_jerk_at((t - t_turn - t_drive) / t_turn, t_turn)
            ref, vel, head, head_rate = move["goal"], zero, turn * (1 - shape), -turn * rate
        else:
            ref, vel = self._settle_target(move, xy), zero
            head, head_rate = np.zeros_like(turn), np.zeros_like(turn)
        c, s = np.cos(yaw), np.sin(yaw)
        err = ref - xy
        v = vel[..., 0] * c + vel[..., 1] * s + _GAIN * (err[..., 0] * c + err[..., 1] * s)
        cap = _MAX_SPEED * self.grid.cell_size
        v = np.clip(v, -cap, cap)
        om = np.clip(head_rate + _YAW_GAIN * _wrap(head - yaw), -_MAX_YAW_RATE, _MAX_YAW_RATE)
        b, r = self.half_track, self.radius
        wheels = np.stack([(v - om * b) / r, (v + om * b) / r], axis=-1)  # (B, R, 2)
        ctrl[:, self.drive.ravel()] = wheels.reshape(len(ctrl), -1)
