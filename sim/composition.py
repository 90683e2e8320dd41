"""Floor composition: one MuJoCo model of a factory floor and its robots, built with
``mujoco.MjSpec``: a plane textured one square per cell, border walls, shelves as solid
boxes, hazard (sink) cells and goal cells as flat non-colliding markers, and the robot of
``models/robot.xml`` attached once per robot with the prefixes ``robot1/`` and ``robot2/``
(a single-robot floor has only ``robot2/``, the robot whose cells the single-robot
scenarios observe).  Stepping it is sim.physics.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from proactive.sim.abstraction import PhysicsModelError
from proactive.sim.motion import Floor
from proactive.sim.settings import PhysicsParams
from proactive.sim.timing import ON_WHEELS, with_robot_timing

__all__ = ["DIFFDRIVE_XML", "MODELS", "ROBOT1_RGB", "ROBOT2_RGB", "ROBOT_MODELS", "ROBOT_XML",
           "PhysicsParams", "compose", "home_cells", "load_robot", "physics_params"]

MODELS = Path(str(resources.files("proactive.models")))
"""The bundled MJCF folder (package data; an installed wheel unpacks it to disk)."""
ROBOT_XML = MODELS / "robot.xml"
"""The bundled gantry robot (physics.robot = "gantry")."""
WHEELED_XML = MODELS / "wheeled.xml"
"""The bundled wheeled robot (physics.robot = "wheeled")."""
DIFFDRIVE_XML = MODELS / "diffdrive.xml"
"""The bundled differential-drive robot (physics.robot = "diffdrive")."""
ROBOT_MODELS = {"gantry": ROBOT_XML, "wheeled": WHEELED_XML, "diffdrive": DIFFDRIVE_XML}
"""The bundled MJCF of each physics.robot."""
WHEEL_CONTACT = 2
"""Contact bit of the wheels: the floor and its patches have it as conaffinity."""

ROBOT2_RGB = (0.95, 0.55, 0.1)
"""The shell colour of models/robot.xml (orange), which robot2 keeps."""
ROBOT1_RGB = (0.15, 0.45, 0.95)
"""Robot1's shell colour (blue) on a two-robot floor."""


def physics_params(cfg: PhysicsParams | None, cell_size: float) -> PhysicsParams:
    """The physics settings ``cfg`` (a PhysicsParams, or a scenario's ``[physics]``
    section, which has the same keys), or the defaults for None, with the timing it
    leaves to the robot filled in for cells of ``cell_size`` m (a scenario's section has
    it filled in already, and comes back as it is)."""
    return with_robot_timing(PhysicsParams() if cfg is None else cfg, cell_size)


def _first_line(err: BaseException, limit: int = 300) -> str:
    """An exception's message on one line (MuJoCo's span several), at most limit chars."""
    text = " ".join(str(err).split()) or type(err).__name__
    return text if len(text) <= limit else text[:limit - 3] + "..."


def load_robot(path: str | os.PathLike | None = None, key: str = "physics.robot_xml"
               ) -> mujoco.MjSpec:
    """The robot MJCF as a spec (the bundled one when path is None or "").

    A file that cannot be read or parsed raises PhysicsModelError(key, ...).
    """
    path = Path(path) if path else ROBOT_XML
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # mujoco raises ValueError with the parser's message
        raise PhysicsModelError(key, f"cannot load robot MJCF {path}: {_first_line(err)}"
                                ) from None


def _scale_robot(robot: mujoco.MjSpec, scale: float) -> None:
    """Scale a robot's geometry (bodies, geoms, sites) by ``scale`` in place."""
    if scale == 1.0:
        return
    for body in robot.bodies[1:]:
        body.pos = np.asarray(body.pos) * scale
    for geom in robot.geoms:
        geom.pos = np.asarray(geom.pos) * scale
        geom.size = np.asarray(geom.size) * scale
    for site in robot.sites:
        site.pos = np.asarray(site.pos) * scale
        site.size = np.asarray(site.size) * scale


def _footprint(robot: mujoco.MjSpec) -> float:
    """Radius (m) in the floor plane of the robot's colliding geoms around its base."""
    r = 0.0
    for g in robot.geoms:
        if not (g.contype or g.conaffinity):
            continue
        size = np.asarray(g.size)
        if g.type == mujoco.mjtGeom.mjGEOM_BOX:
            extent = math.hypot(size[0], size[1])
        elif g.type in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE,
                        mujoco.mjtGeom.mjGEOM_CYLINDER):
            extent = size[0]
        else:
            extent = float(np.max(size[:2]))
        r = max(r, math.hypot(*np.asarray(g.pos)[:2]) + extent)
    return r


def home_cells(floor: Floor, n_robots: int) -> tuple[int, ...]:
    """Where each robot is attached (its qpos = 0 pose): distinct cells that are not shelves,
    robot1 first and robot2 last in row-major order."""
    free = np.flatnonzero(~floor.shelf)
    if len(free) < n_robots:
        raise PhysicsModelError("floor.shelves", f"{n_robots} robots need {n_robots} cells "
                                f"that are not shelves, the floor has {len(free)}")
    return (int(free[-1]),) if n_robots == 1 else (int(free[0]), int(free[-1]))


TILE_DEPTH = 0.02
"""m: the thickness of the floor tiles the wheels roll on (their tops at z = 0)."""


def _add_tiles(world, floor: Floor) -> None:
    """The surface the wheels touch: per row, one box per run of cells of equal friction
    (``tile_<row>_<first column>``), tops flush at z = 0, invisible (group 3)."""
    grid, h = floor.grid, floor.grid.cell_size
    mu = floor.cell_friction.reshape(grid.rows, grid.cols)
    for r in range(grid.rows):
        c0 = 0
        for c in range(1, grid.cols + 1):
            if c < grid.cols and mu[r, c] == mu[r, c0]:
                continue
            x0, y = grid.to_xy(r * grid.cols + c0)
            x1, _ = grid.to_xy(r * grid.cols + c - 1)
            world.add_geom(name=f"tile_{r}_{c0}", type=mujoco.mjtGeom.mjGEOM_BOX,
                           pos=[(x0 + x1) / 2, y, -TILE_DEPTH / 2],
                           size=[(c - c0) * h / 2, h / 2, TILE_DEPTH / 2],
                           rgba=[0, 0, 0, 0], contype=0, conaffinity=WHEEL_CONTACT,
                           priority=2, group=3, friction=[float(mu[r, c0]), 0.005, 0.0001])
            c0 = c


def compose(floor: Floor, params: PhysicsParams | None = None, *, n_robots: int = 2,
            goals: Sequence[int] = (), robot_xml: str | os.PathLike | None = None
            ) -> tuple[mujoco.MjSpec, tuple[str, ...]]:
    """The floor's MjSpec and its robots' names ("robot1", "robot2"; one robot: "robot2").

    Raises PhysicsModelError when the robot cannot be loaded or does not fit the floor.
    """
    grid, h = floor.grid, floor.grid.cell_size
    p = physics_params(params, h)
    width, depth = grid.cols * h, grid.rows * h
    xml = robot_xml if robot_xml else p.robot_xml
    wheeled = p.robot in ON_WHEELS
    default = ROBOT_MODELS[p.robot]
    key = "physics.robot_xml" if xml else f"models/{default.name}"
    xml = xml or str(default)
    robot = load_robot(xml, key)
    try:  # on its own first: copy and attach silently drop elements that do not resolve
        robot.compile()
    except Exception as err:
        raise PhysicsModelError(key, f"robot MJCF {xml} does not compile: "
                                f"{_first_line(err)}") from None
    names = ("robot2",) if n_robots == 1 else ("robot1", "robot2")
    if n_robots not in (1, 2):
        raise ValueError(f"n_robots must be 1 or 2, got {n_robots}")
    roots = list(robot.worldbody.bodies)
    if len(roots) != 1:
        raise PhysicsModelError(key, f"the robot MJCF must have one body under <worldbody>, "
                                f"got {len(roots)}")
    base = roots[0].name or "base"
    roots[0].name = base
    design = next((float(nu.data[0]) for nu in robot.numerics if nu.name == "cell_size"
                   and len(nu.data)), h)
    _scale_robot(robot, h / design)
    for j in robot.joints:
        if j.type == mujoco.mjtJoint.mjJNT_SLIDE:
            j.actfrcrange = [-p.max_force, p.max_force]
            j.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
    radius = _footprint(robot)
    if not 0 < radius < 0.5 * h:
        raise PhysicsModelError(key, f"the robot's footprint radius {radius:.3g} m must be "
                                f"positive and below half a cell ({0.5 * h:.3g} m): robots in "
                                "neighbouring cells would touch")
    reach = min((float(a.ctrlrange[1] - a.ctrlrange[0]) / 2 for a in robot.actuators
                 if a.trntype == mujoco.mjtTrn.mjTRN_JOINT and a.target in ("x", "y")
                 and a.gaintype == mujoco.mjtGain.mjGAIN_FIXED and a.biasprm[1] != 0),
                default=math.inf)
    if max(width, depth) > reach:
        key_f = "floor.cols" if width >= depth else "floor.rows"
        raise PhysicsModelError(key_f, f"the floor is {width:g} x {depth:g} m but the robot's "
                                f"drive reaches only +-{reach:g} m from its home cell "
                                f"(position ctrlrange in {xml})")

    spec = mujoco.MjSpec()
    spec.modelname = "factory_floor"
    spec.compiler.degree = False
    spec.option.timestep = p.timestep
    spec.option.integrator = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                              "euler": mujoco.mjtIntegrator.mjINT_EULER,
                              "rk4": mujoco.mjtIntegrator.mjINT_RK4}[p.integrator]
    if p.cone == "elliptic":
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    if any(floor.slope):  # a tilted floor in the floor's frame: gravity leans downhill
        sx, sy = floor.slope
        spec.option.gravity = -9.81 * np.array([sx, sy, 1.0]) / math.sqrt(1 + sx * sx + sy * sy)
    spec.stat.center = [width / 2, depth / 2, 0.0]
    spec.stat.extent = max(width, depth)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    world = spec.worldbody
    # one checker square per cell (texrepeat 1/h, as the renderer shows); the plane is centred on
    # the floor's south-west corner (a cell corner) and spans a whole number of 2x2 tiles
    tile = 2 * h
    half = tile * math.ceil(max(width, depth) / tile)
    spec.add_texture(name="cells", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, mark=mujoco.mjtMark.mjMARK_EDGE,
                     rgb1=[0.62, 0.62, 0.6], rgb2=[0.52, 0.52, 0.5], markrgb=[0.3, 0.3, 0.3],
                     width=256, height=256)
    spec.add_material(name="cells", textures=["", "cells"], texuniform=True,
                      texrepeat=[2 / tile, 2 / tile])
    spec.add_material(name="wall", rgba=[0.35, 0.38, 0.42, 1])
    spec.add_material(name="shelf", rgba=[0.55, 0.38, 0.2, 1])
    spec.add_material(name="hazard", rgba=[0.85, 0.1, 0.1, 1])
    spec.add_material(name="goal", rgba=[0.1, 0.7, 0.25, 1])
    world.add_light(name="sun", pos=[width / 2, depth / 2, 3 + max(width, depth)],
                    dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    # the plane and the patches are drawn; the wheels (the gantry never touches the floor)
    # roll on flush tiles, one per run of equal friction along a row, whose friction
    # decides (priority over the wheels' own): no ledge at a patch's edge, whose impact
    # the solver resolved differently at every timestep
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[half, half, 0.05],
                   material="cells", contype=0, conaffinity=0, priority=1,
                   friction=[floor.friction, 0.005, 0.0001])
    for i, patch in enumerate(floor.patches):
        rgba = [0.08, 0.1, 0.22, 0.85] if patch.friction < 0.3 else [0.3, 0.45, 0.75, 0.6]
        for c in patch.cells:
            x, y = grid.to_xy(c)
            world.add_geom(name=f"patch_{i}_{c}", type=mujoco.mjtGeom.mjGEOM_BOX,
                           pos=[x, y, 0.0005], size=[h / 2, h / 2, 0.0005], rgba=rgba,
                           contype=0, conaffinity=0, priority=2, group=1,
                           friction=[patch.friction, 0.005, 0.0001])
    if wheeled:
        _add_tiles(world, floor)
    wall_h, thick = 0.5 * h * 2, 0.2 * h
    for name, pos, size in (
            ("wall_north", [width / 2, depth + thick, wall_h / 2], [width / 2 + 2 * thick, thick]),
            ("wall_south", [width / 2, -thick, wall_h / 2], [width / 2 + 2 * thick, thick]),
            ("wall_east", [width + thick, depth / 2, wall_h / 2], [thick, depth / 2]),
            ("wall_west", [-thick, depth / 2, wall_h / 2], [thick, depth / 2])):
        world.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos,
                       size=[size[0], size[1], wall_h / 2], material="wall",
                       friction=[0.5, 0.005, 0.0001])
    for c in floor.shelves:
        x, y = grid.to_xy(c)
        world.add_geom(name=f"shelf_{c}", type=mujoco.mjtGeom.mjGEOM_BOX,
                       pos=[x, y, 0.7 * h], size=[h / 2, h / 2, 0.7 * h], material="shelf",
                       friction=[0.5, 0.005, 0.0001])
    for c in floor.obstacles:
        x, y = grid.to_xy(c)
        world.add_geom(name=f"hazard_{c}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[x, y, 0.002],
                       size=[0.46 * h, 0.46 * h, 0.002], material="hazard", contype=0,
                       conaffinity=0, group=1)
    for i, c in enumerate(goals):
        x, y = grid.to_xy(c)
        world.add_geom(name=f"goal_{i}_{c}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                       pos=[x, y, 0.003], size=[0.3 * h, 0.003, 0], material="goal",
                       contype=0, conaffinity=0, group=1)
    robot.option.timestep = spec.option.timestep  # the floor's options win; say so quietly
    robot.option.integrator = spec.option.integrator
    robot.option.cone = spec.option.cone
    robot.option.gravity = spec.option.gravity
    for name, home in zip(names, home_cells(floor, n_robots), strict=True):
        x, y = grid.to_xy(home)
        frame = world.add_frame(name=f"{name}_home", pos=[x, y, 0.0])
        spec.attach(robot.copy(), prefix=f"{name}/", frame=frame)
    if n_robots == 2:  # tell the robots apart in replays and videos: robot1 blue
        for m in spec.materials:
            if m.name.startswith("robot1/") and tuple(m.rgba[:3]) == ROBOT2_RGB:
                m.rgba = [*ROBOT1_RGB, m.rgba[3]]
    xbody = mujoco.mjtObj.mjOBJ_XBODY
    for name in names:
        for kind, tag in ((mujoco.mjtSensor.mjSENS_FRAMEPOS, "pos"),
                          (mujoco.mjtSensor.mjSENS_FRAMEXAXIS, "xaxis"),
                          (mujoco.mjtSensor.mjSENS_FRAMEZAXIS, "zaxis")):
            spec.add_sensor(name=f"{name}/{tag}", type=kind, objtype=xbody,
                            objname=f"{name}/{base}")
    if n_robots == 2:
        spec.add_sensor(name="robots_contact", type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=xbody, objname=f"robot1/{base}", reftype=xbody,
                        refname=f"robot2/{base}", intprm=[1, 0, 1])
    return spec, names
