from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proactive.sim.grid import EAST, NORTH, SOUTH, STAY, WEST, Grid
from proactive.sim.motion import Floor


def outcome(floor, cell, action):
    T = floor.dense()[cell, action]
    return {int(c): round(float(p), 10) for c, p in enumerate(T) if p > 0}


def test_table_2_1_east_action(ch2_floor):
    f = Floor(Grid(5, 5), (), (), 0.2)
    # middle (cell 12): N .1, S .1, E .8
    assert outcome(f, 12, EAST) == {7: 0.1, 17: 0.1, 13: 0.8}
    # right column (cell 14): N .1, S .1, Stay .8
    assert outcome(f, 14, EAST) == {9: 0.1, 19: 0.1, 14: 0.8}
    # top row (cell 2): S .1, E .8, Stay .1
    assert outcome(f, 2, EAST) == {7: 0.1, 3: 0.8, 2: 0.1}
    # upper right corner (cell 4): S .1, Stay .9
    assert outcome(f, 4, EAST) == {9: 0.1, 4: 0.9}


def test_stay_is_certain_and_sinks_absorb(ch2_floor):
    assert outcome(ch2_floor, 12, STAY) == {12: 1.0}
    for a in range(5):
        assert outcome(ch2_floor, 13, a) == {13: 1.0}
    # a move into a sink enters it
    assert outcome(ch2_floor, 12, EAST)[13] == pytest.approx(0.8)


def test_shelves_block_moves():
    f = Floor(Grid(3, 3), (), (4,), 0.2)
    assert outcome(f, 1, SOUTH) == {1: 0.8, 2: 0.1, 0: 0.1}
    assert outcome(f, 3, EAST) == {3: 0.8, 0: 0.1, 6: 0.1}
    assert f.dense()[:, :, 4].sum() == pytest.approx(1.0 * 5)  # only the shelf's own self-loop


@st.composite
def floors(draw):
    rows, cols = draw(st.integers(1, 6)), draw(st.integers(2, 6))
    n = rows * cols
    cells = draw(st.lists(st.integers(0, n - 1), unique=True, max_size=n - 1))
    k = draw(st.integers(0, len(cells)))
    return Floor(Grid(rows, cols), tuple(cells[:k]), tuple(cells[k:]), draw(st.floats(0, 1)))


@settings(max_examples=60, deadline=None)
@given(floors())
def test_every_transition_row_sums_to_one(f):
    T = f.dense()
    assert np.allclose(T.sum(axis=2), 1.0)
    assert (T >= 0).all()
    # nothing ever moves onto a shelf from another cell
    for s in f.shelves:
        assert np.allclose(np.delete(T[:, :, s], s, axis=0), 0)


def bfs(f, src):
    d = np.full(f.n, np.inf)
    d[src] = 0
    if f.shelf[src]:
        return d
    q = deque([src])
    while q:
        u = q.popleft()
        if f.sink[u] and u != src:
            continue  # paths end in hazards, never pass through them
        for a in (NORTH, SOUTH, EAST, WEST):
            v = int(f.neighbours[u, a])
            if v != u and not f.shelf[v] and d[v] == np.inf:
                if f.sink[u]:
                    continue
                d[v] = d[u] + 1
                q.append(v)
    return d


@settings(max_examples=40, deadline=None)
@given(floors())
def test_geodesic_matches_breadth_first_search(f):
    D = np.array([bfs(f, s) for s in range(f.n)])
    expect = np.minimum(D, D.T)
    assert np.array_equal(f.geodesic, expect)


def test_geodesic_goes_around_hazards():
    f = Floor(Grid(3, 3), (1, 4), (), 0.0)
    # from 0 to 2 the direct row is blocked by hazards at 1 and 4: 0-3-6-7-8-5-2
    assert f.geodesic[0, 2] == 6
    assert f.geodesic[0, 1] == 1  # a hazard is an end point


def test_nominal_action(ch2_floor):
    s = np.array([12, 12, 12, 12, 12, 4, 0])
    s2 = np.array([12, 7, 17, 13, 11, 4, 24])
    assert ch2_floor.nominal_action(s, s2).tolist() == [STAY, NORTH, SOUTH, EAST, WEST, STAY, -1]


@settings(max_examples=40, deadline=None)
@given(floors())
def test_sparse_form_equals_dense(f):
    T = f.dense()
    for a, P in enumerate(f.sparse()):
        assert np.array_equal(P.toarray(), T[:, a])
