"""Offscreen frames of a physics floor with MuJoCo's ``Renderer``: the cameras that the
videos (proactive.viz.video) and the PettingZoo env's ``rgb_array`` mode share.

``MUJOCO_GL`` is read once, when mujoco is first imported: offscreen rendering needs it
set to ``egl`` (with EGL installed) before then.  :func:`offscreen_problem` says why a
renderer cannot be made here, or None when it can.
"""

from __future__ import annotations

import math
import warnings

import mujoco

from proactive.sim.grid import Grid

__all__ = ["CAMERAS", "floor_camera", "gl_backend", "offscreen_problem"]

CAMERAS = ("top", "oblique", "track")
"""top: straight down on the whole floor, north up; oblique: the whole floor from the
south, 55 degrees up; track: follows robot2 from the south-east."""


def gl_backend() -> str:
    """The GL backend mujoco chose when it was first imported (egl, osmesa, glfw, ...)."""
    from mujoco import gl_context

    cls = getattr(gl_context, "GLContext", None)
    return "none (MUJOCO_GL=disable)" if cls is None else cls.__module__.rsplit(".", 1)[-1]


def offscreen_problem() -> str | None:
    """Why ``mujoco.Renderer`` cannot run here (a 16 x 16 test render), or None."""
    try:
        with warnings.catch_warnings():  # GLFW warns on stderr before it fails
            warnings.simplefilter("ignore")
            model = mujoco.MjModel.from_xml_string("<mujoco/>")
            mujoco.Renderer(model, 16, 16).close()
    except Exception as err:
        return (f"no offscreen OpenGL context with mujoco's GL backend {gl_backend()} "
                f"({type(err).__name__}: {err}); set MUJOCO_GL=egl (with EGL installed) "
                "before mujoco is first imported")
    return None


def floor_camera(kind: str, model: mujoco.MjModel, grid: Grid) -> mujoco.MjvCamera:
    """A free camera on the floor's centre (track: the caller moves its lookat onto
    robot2); sets the model's projection (nearly orthographic for top) and tones its
    headlight down, since the floor's own light already shines straight down.  The model's
    offscreen width and height must be the frames' already."""
    h = grid.cell_size
    width, depth = grid.cols * h, grid.rows * h
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [width / 2, depth / 2, 0.0]
    cam.azimuth = 90.0  # looking north: north is up in the frame
    model.vis.headlight.ambient[:] = 0.25
    model.vis.headlight.diffuse[:] = 0.1
    model.vis.headlight.specular[:] = 0.05
    aspect = model.vis.global_.offwidth / model.vis.global_.offheight
    half = 1.04 * max(depth / 2 + 0.4 * h, (width / 2 + 0.4 * h) / aspect)  # walls included
    if kind == "top":
        # nearly orthographic: a 10-degree perspective from far above (MuJoCo 3 and 4 read
        # an orthographic free camera's fovy differently; a perspective fovy means the same)
        model.vis.global_.orthographic = 0
        model.vis.global_.fovy = 10.0
        cam.elevation, cam.distance = -90.0, half / math.tan(math.radians(5.0))
        model.vis.map.zfar = max(float(model.vis.map.zfar), 2.0 * cam.distance / model.stat.extent)
        return cam
    model.vis.global_.orthographic = 0
    model.vis.global_.fovy = 45.0
    fovy = math.radians(45.0)
    if kind == "oblique":
        cam.elevation, cam.distance = -55.0, 1.15 * half / math.tan(fovy / 2)
    else:  # track
        cam.azimuth, cam.elevation, cam.distance = 120.0, -40.0, 5.0 * h
    return cam
