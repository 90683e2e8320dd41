"""From a scenario to the layers below it: the one place where a Scenario is taken apart.

sim, inference and planner never see a scenario.  Here its sections are handed to them,
each to the code that reads it: [floor] to the discrete floor (sim.motion.make_floor),
[physics] to the backend and its calibration, [robot1] and [robot2] to the world and
robot1's planner, [inference] to the features and the fits, [loop] to the loops, the
seed to their random streams.  The loop a scenario asks for (``loop.algorithm``, one
robot or two) is picked by :func:`run_scenario`.
"""

from __future__ import annotations

import time

import numpy as np

from proactive.config import Scenario
from proactive.planner.backend import Backend, make_backend, shows
from proactive.planner.loops import RunOutput, infer_batch, run_batch
from proactive.planner.multi import MultiSteps, run_joint_batch, run_multi
from proactive.planner.single import run_single, run_update
from proactive.planner.world import MultiWorld, SingleWorld, make_multi_world, make_single_world
from proactive.sim.motion import Floor, make_floor


def backend(sc: Scenario, progress: bool = False) -> tuple[Backend, Floor]:
    """The scenario's backend (``loop.backend``) and the floor model that inference and
    planning use (progress: show the physics backend's calibration)."""
    goals = tuple(g for g in (sc.robot1.goal if sc.robot1 else None, sc.robot2.goal)
                  if g is not None)
    return make_backend(sc.loop.backend, make_floor(sc.floor), sc.physics, goals, progress)


def single_world(sc: Scenario, progress: bool = False) -> SingleWorld:
    """The single-robot world of scenario ``sc``; progress: show the physics backend's
    calibration."""
    rollouts, floor = backend(sc, progress)
    return make_single_world(floor, sc.robot2, sc.inference, rollouts)


def multi_world(sc: Scenario, progress: bool = False) -> MultiWorld:
    """The two-robot world of scenario ``sc`` (which has a [robot1] section); progress:
    show the physics backend's calibration."""
    rollouts, floor = backend(sc, progress)
    return make_multi_world(floor, sc.robot1, sc.robot2, sc.inference, rollouts)


def multi_steps(sc: Scenario, progress=None) -> MultiSteps:
    """Algorithm 4's batches (planner.multi.MultiSteps) on the two-robot world of ``sc``."""
    return MultiSteps(multi_world(sc, shows(progress)), sc.robot1, sc.inference, sc.loop,
                      seed=sc.seed)


def run_scenario(sc: Scenario, progress=None, *, algorithm: str | None = None) -> RunOutput:
    """Run scenario ``sc``'s loop (``loop.algorithm``, or ``algorithm`` when given; ``batch``
    with a [robot1] section is the two-robot data set of Ch. 3) and return what it
    produced.  ``progress``: a tqdm bar of the batches (and a calibration bar when it is
    shown)."""
    started = time.perf_counter()
    alg = sc.loop.algorithm if algorithm is None else algorithm
    two, show = sc.robot1 is not None, shows(progress)
    if alg == "multi" or (alg == "batch" and two):
        world = multi_world(sc, show)
        loop = run_multi if alg == "multi" else run_joint_batch
        return loop(world, sc.robot1, sc.inference, sc.loop, seed=sc.seed, progress=progress,
                    started=started)
    world = single_world(sc, show)
    if alg == "batch":
        return run_batch(world, sc.inference, sc.loop, seed=sc.seed, start=sc.robot2.start,
                         progress=progress, started=started)
    loop = run_single if alg == "single" else run_update
    return loop(world, sc.inference, sc.loop, seed=sc.seed, start=sc.robot2.start,
                progress=progress, started=started)


def infer_scenario(sc: Scenario, states: np.ndarray, progress=None) -> RunOutput:
    """Fit robot2's policy to given trajectories (D, T+1) on the floor of ``sc`` and
    evaluate against its robot2."""
    started = time.perf_counter()
    world = single_world(sc, shows(progress))
    return infer_batch(world, states, sc.inference, seed=sc.seed, progress=progress,
                       started=started)


def parallel_env(sc: Scenario, *, max_steps: int = 50, seed: int | None = None):
    """The PettingZoo environment (sim.pettingzoo_env.FloorParallelEnv) of a two-robot
    scenario: its floor, its [physics] section, robot1's and robot2's goals and starts
    ("uniform" draws at each reset).  seed: default the scenario's seed."""
    from proactive.sim.pettingzoo_env import FloorParallelEnv

    if sc.robot1 is None:
        raise ValueError(f"scenario {sc.name!r} has no [robot1] section: the environment "
                         "needs two robots")
    return FloorParallelEnv(make_floor(sc.floor), sc.physics,
                            goals=(sc.robot1.goal, sc.robot2.goal),
                            starts=(sc.robot1.start, sc.robot2.start), max_steps=max_steps,
                            seed=sc.seed if seed is None else seed)
