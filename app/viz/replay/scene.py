"""The whole replay scene on a MeshCat visualizer: floor, robots, their animation, overlays."""

from __future__ import annotations

import math

import numpy as np

from proactive.viz.replay.geometry import _VISIBLE_GROUPS, _add_geoms, _pose
from proactive.viz.replay.keyframes import _robot_tracks
from proactive.viz.replay.overlays import _overlays
from proactive.viz.replay.run import Run, _meshcat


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
