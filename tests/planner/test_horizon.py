"""EM with the horizon the floor gives it plans as VI does where the thesis's H = 15 sees
no goal at all (app/config/reach.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from proactive.config import scenario_from_dict
from proactive.planner.multi import plan
from proactive.runs.assemble import multi_world

FLOOR = {"rows": 10, "cols": 10, "slip": 0.0}  # robot1 18 moves from its goal


def value(sc) -> float:
    w = multi_world(sc)
    _, V, _ = plan(w, w.pi2, sc.robot1)
    return float(np.append(w.starts, 0) @ V)


def test_em_on_the_default_horizon_reaches_a_far_goal():
    em = scenario_from_dict({"floor": FLOOR, "robot1": {"planner": "em"}})
    vi = scenario_from_dict({"floor": FLOOR, "robot1": {"planner": "vi"}})
    short = scenario_from_dict({"floor": FLOOR, "robot1": {"planner": "vi", "horizon": 15}})
    assert em.robot1.horizon == 21
    assert value(em) == pytest.approx(value(vi), rel=0.01) and value(vi) > 0.1
    # the thesis's horizon (let through only with VI) leaves EM blind to the goal
    w = multi_world(short)
    _, V, _ = plan(w, w.pi2, dataclasses.replace(short.robot1, planner="em"))
    assert float(np.append(w.starts, 0) @ V) < 0.05 * value(vi)
