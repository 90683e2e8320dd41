"""Shared fixtures: small floors and the thesis's ch2 world."""

from __future__ import annotations

import numpy as np
import pytest

from proactive.sim.grid import Grid
from proactive.sim.motion import Floor


@pytest.fixture(scope="session")
def ch2_floor() -> Floor:
    return Floor(Grid(5, 5), (13, 14, 20), (), 0.2)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


@pytest.fixture
def quiet_mujoco():
    """MuJoCo's own warning text (printed, and appended to MUJOCO_LOG.TXT) muted."""
    import mujoco

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: None)
    yield
    mujoco.set_mju_user_warning(previous)
