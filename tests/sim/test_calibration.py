"""Slip calibration from physics: cell classes, measured rates against Table 2.1, the cache."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import proactive.sim.calibration as calibration  # noqa: E402
from proactive.sim.calibration import (  # noqa: E402
    calibrate,
    calibration_rows,
    calibration_table,
    categorise,
    cell_classes,
    class_counts,
    outcome_slots,
    wilson,
)
from proactive.sim.grid import EAST, NORTH, SOUTH, STAY, WEST, Grid  # noqa: E402
from proactive.sim.motion import Floor  # noqa: E402
from proactive.sim.physics import PhysicsParams  # noqa: E402

FAST = PhysicsParams(threads=1)


def test_cell_classes_name_edges_corners_shelves_and_hazards():
    labels, names = cell_classes(Floor(Grid(5, 5), (), (), 0.2))
    assert sorted(names) == sorted(["interior", "edge N", "edge S", "edge E", "edge W",
                                    "corner NE", "corner NW", "corner SE", "corner SW"])
    assert names[labels[12]] == "interior" and names[labels[0]] == "corner NW"
    assert names[labels[2]] == "edge N" and names[labels[24]] == "corner SE"
    # 0 1 2 / 3 [4] 5 / 6 7 (8): shelf 4, hazard 8
    labels, names = cell_classes(Floor(Grid(3, 3), (8,), (4,), 0.2))
    assert labels[4] == labels[8] == -1
    assert names[labels[1]] == "edge N, shelf S" and names[labels[5]] == "edge E, shelf W, hazard S"
    assert names[labels[7]] == "edge S, shelf N, hazard E"


def test_categorise_relative_outcomes():
    floor = Floor(Grid(3, 3), (), (), 0.2)
    s = np.array([4, 4, 4, 4, 4, 0, 0])
    a = np.array([NORTH, NORTH, NORTH, NORTH, EAST, NORTH, WEST])
    s2 = np.array([1, 3, 5, 4, 1, 0, 0])
    assert categorise(floor, s, a, s2).tolist() == [0, 1, 2, 3, 1, 3, 3]
    assert categorise(floor, np.array([4]), np.array([SOUTH]), np.array([0])).tolist() == [4]


def test_wilson_interval():
    lo, hi = wilson(np.array([0, 80, 100]), np.array([100, 100, 100]))
    assert lo[0] == 0 and 0 < hi[0] < 0.04
    assert lo[1] < 0.8 < hi[1] and hi[1] - lo[1] == pytest.approx(0.155, abs=0.01)
    assert hi[2] == pytest.approx(1.0) and lo[2] > 0.96


def test_slip_zero_calibrates_to_the_nominal_model_exactly(tmp_path):
    floor = Floor(Grid(3, 4, 0.5), obstacles=(6,), shelves=(1,), slip=0.0)
    T, counts = calibrate(floor, FAST, samples=8, cache="")
    np.testing.assert_array_equal(T, floor.dense())
    assert counts.shape == (12, 5, 12) and counts.sum() == 8 * 5 * len(cell_classes(floor)[1])
    assert counts[[1, 6]].sum() == 0  # shelves and sinks are not simulated


def test_outcome_slots_of_the_nominal_T_are_the_floors():
    floor = Floor(Grid(3, 4, 0.5), obstacles=(6,), shelves=(1,), slip=0.3)
    np.testing.assert_allclose(outcome_slots(floor, floor.dense()), floor.outcome_slots)


def test_slip_rates_of_the_interior_match_table_2_1():
    floor = Floor(Grid(3, 3, 0.5), (), (), 0.2)
    T, counts = calibrate(floor, FAST, samples=100, cache="")
    np.testing.assert_allclose(T.sum(axis=-1), 1.0)
    per, names = class_counts(floor, counts)
    inner = per[names.index("interior"), 1:, :4].sum(axis=0)  # pooled over the moves
    n = inner.sum()
    assert n == 400 and inner[3] == 0
    rates = inner[:3] / n
    sigma = np.sqrt(np.array([0.8, 0.1, 0.1]) * np.array([0.2, 0.9, 0.9]) / n)
    assert (np.abs(rates - [0.8, 0.1, 0.1]) < 4 * sigma).all(), rates
    assert T[4, STAY, 4] == 1.0
    table = calibration_table(floor, counts)
    assert "interior" in table and "corner NW" in table and len(table.splitlines()) == 2 + 9 * 5
    rows = calibration_rows(floor, counts)
    assert {r["action"] for r in rows} == {"Stay", "North", "South", "East", "West"}


def test_calibrations_are_cached_by_floor_and_physics(tmp_path, monkeypatch):
    floor = Floor(Grid(2, 2, 0.5), (), (), 0.2)
    T, counts = calibrate(floor, FAST, samples=4, cache=tmp_path)
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz"

    def no_physics(*args, **kwargs):
        raise AssertionError("recalibrated although cached")
    monkeypatch.setattr(calibration, "physics_floor", no_physics)
    T2, counts2 = calibrate(floor, FAST, samples=4, cache=tmp_path)
    np.testing.assert_array_equal(T, T2)
    np.testing.assert_array_equal(counts, counts2)
    calibrate(floor, PhysicsParams(threads=2, cache=str(tmp_path)), samples=4)  # threads: same
    monkeypatch.undo()
    calibrate(floor, FAST, samples=5, cache=tmp_path)  # other parameters: a new entry
    assert len(list(tmp_path.iterdir())) == 2


def test_calibration_is_deterministic_without_a_cache():
    floor = Floor(Grid(2, 3, 0.5), (), (), 0.5)
    a = calibrate(floor, FAST, samples=6, cache="")
    b = calibrate(floor, PhysicsParams(threads=2), samples=6, cache="")
    np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.slow
def test_default_sample_count_pins_interior_rates_to_three_hundredths():
    floor = Floor(Grid(5, 5, 0.5), (13, 14, 20), (), 0.2)
    T, counts = calibrate(floor, PhysicsParams(), cache="")
    per, names = class_counts(floor, counts)
    for a in (NORTH, SOUTH, EAST, WEST):
        c = per[names.index("interior"), a]
        n = c.sum()
        lo, hi = wilson(c[:3], np.full(3, n))
        assert (hi - lo).max() < 0.06
        assert (np.abs(c[:3] / n - [0.8, 0.1, 0.1]) < 0.05).all()


@pytest.mark.usefixtures("quiet_mujoco")
def test_settings_under_which_the_physics_fails_are_refused_before_a_run():
    from proactive.sim.physics import PhysicsBlowUp

    floor = Floor(Grid(2, 2, 0.5), (), (), 0.2)
    with pytest.raises(PhysicsBlowUp, match="calibration moves failed numerically") as err:
        calibrate(floor, PhysicsParams(threads=1, noise=1e5), samples=4, cache="")
    assert "physics.noise" in str(err.value) and "\n" not in str(err.value)

