import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from proactive.sim.grid import Grid


def test_conventions_on_a_rectangular_floor():
    g = Grid(3, 4, 0.5)
    assert g.n == 12
    r, c = g.to_rc(np.arange(12))
    assert (r[:4] == 0).all() and (c[:4] == [0, 1, 2, 3]).all()  # row 0 first, west to east
    # cell 0 is north-west: smallest x, largest y
    xy = g.to_xy(np.arange(12))
    assert np.allclose(xy[0], [0.25, 1.25])
    assert np.allclose(xy[11], [1.75, 0.25])
    assert xy[0, 1] > xy[4, 1]  # row 1 is south of row 0


@given(st.integers(1, 9), st.integers(1, 9), st.floats(0.1, 3.0))
def test_cell_xy_round_trip(rows, cols, h):
    g = Grid(rows, cols, h)
    cells = np.arange(g.n)
    assert (g.from_xy(g.to_xy(cells)) == cells).all()
    r, c = g.to_rc(cells)
    assert (g.to_cell(r, c) == cells).all()
    # any point inside a cell maps to that cell
    jitter = np.random.default_rng(0).uniform(-0.49, 0.49, (g.n, 2)) * h
    assert (g.from_xy(g.to_xy(cells) + jitter) == cells).all()


def test_off_floor_points_are_minus_one():
    g = Grid(2, 3, 1.0)
    assert (g.from_xy([[-0.1, 0.5], [0.5, 2.1], [3.2, 0.5], [0.5, -0.01]]) == -1).all()
