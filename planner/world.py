"""Everything the loops need, built once from a scenario: floor, features, truth."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inference.features import fixed_features, kernel_centres
from planner.robot2 import single_robot_policy
from sim.grid import Grid
from sim.motion import Floor


@dataclass(frozen=True)
class SingleWorld:
    """A single-robot world.

    floor: the discrete floor; centres: (K,) kernel centres; F: (n, 5, K) features
    robot1 uses; pi2: (n, 5) robot2's hidden policy; scored: (n,) cells the L1 is
    summed over (not sinks, not shelves); start_cells: (n,) cells a trajectory may
    start from (not shelves; the thesis's uniform starts include hazards).
    """

    floor: Floor
    centres: np.ndarray
    F: np.ndarray
    pi2: np.ndarray
    scored: np.ndarray
    start_cells: np.ndarray


def make_floor(cfg) -> Floor:
    """The discrete floor of a scenario's [floor] section."""
    return Floor(Grid(cfg.rows, cfg.cols, cfg.cell_size), tuple(cfg.obstacles),
                 tuple(cfg.shelves), cfg.slip)


def single_world(sc) -> SingleWorld:
    """Build the single-robot world of scenario ``sc`` (scenarios.config.Scenario)."""
    floor = make_floor(sc.floor)
    centres = kernel_centres(floor, sc.inference.kernels)
    F = fixed_features(floor, centres, sc.inference.sigma)
    return SingleWorld(floor=floor, centres=centres, F=F, pi2=single_robot_policy(floor, sc.robot2),
                       scored=floor.free, start_cells=~floor.shelf)


def start_weights(world: SingleWorld, start) -> np.ndarray:
    """The start distribution (n,) for robot2.start: a fixed cell or "uniform"."""
    w = np.zeros(world.floor.n)
    if isinstance(start, str):
        w[world.start_cells] = 1.0
    else:
        w[start] = 1.0
    return w / w.sum()
