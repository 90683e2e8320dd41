"""Tests for scenarios.plots: files, shapes, cell colours and arrow directions read by pixel."""

from __future__ import annotations

import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np
import pytest

from proactive.viz import plots as P

FLOORS = [(3, 4), (5, 5)]


def _read(path) -> np.ndarray:
    assert path.is_file() and path.stat().st_size > 0
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    return img[..., :3]


def _expected_shape(rows, cols, n_panels=1, colorbar=False):
    lay = P._grid_layout(rows, cols, n_panels, colorbar)
    return lay, (round(lay.fig_h * P.DPI), round(lay.fig_w * P.DPI))


def _px(img, lay, rows, cols, cell, dx=0.0, dy=0.0, panel=0):
    """RGB at the point (dx, dy) cells from ``cell``'s centre (dx east, dy north)."""
    x, y = P._cell_center_px(lay, rows, cols, cell, panel=panel)
    x += dx * lay.cell * P.DPI
    y -= dy * lay.cell * P.DPI
    return img[int(round(y)), int(round(x))]


def _patch(img, lay, rows, cols, cell, dx, dy, panel=0, half=2):
    """Median RGB of a small square patch around the point of :func:`_px`."""
    x, y = P._cell_center_px(lay, rows, cols, cell, panel=panel)
    x = int(round(x + dx * lay.cell * P.DPI))
    y = int(round(y - dy * lay.cell * P.DPI))
    return np.median(img[y - half:y + half + 1, x - half:x + half + 1].reshape(-1, 3), axis=0)


def _is_red(rgb):
    return rgb[0] > 0.7 and rgb[1] < 0.35 and rgb[2] < 0.35


def _is_yellow(rgb):
    return rgb[0] > 0.85 and rgb[1] > 0.75 and rgb[2] < 0.4


def _is_white(rgb):
    return bool(np.all(rgb > 0.95))


def _is_dark(rgb):
    return bool(np.all(rgb < 0.3))


def _policy(n, action):
    pi = np.zeros((n, 5))
    pi[:, action] = 1.0
    return pi


@pytest.fixture(autouse=True)
def _no_leaked_figures():
    yield
    assert plt.get_fignums() == []


@pytest.mark.parametrize("rows,cols", FLOORS)
def test_plot_policy_colours_and_shape(tmp_path, rows, cols):
    n = rows * cols
    obstacle, goal, shelf, here = cols + 1, cols - 1, n - 1, n - cols
    rng = np.random.default_rng(1)
    pi = rng.dirichlet(np.ones(5), size=n)
    out = P.plot_policy(tmp_path / "sub" / "policy.png", rows, cols, pi, obstacles=[obstacle],
                        shelves=[shelf], goal=goal, kernels=[0, goal], title="t", highlight=here)
    assert out == tmp_path / "sub" / "policy.png"
    img = _read(out)
    lay, shape = _expected_shape(rows, cols)
    assert img.shape[:2] == shape
    # the grid itself has the floor's aspect: cols wide, rows high
    assert (lay.panels[0][2] / lay.panels[0][3]) == pytest.approx(cols / rows)
    assert _is_red(_px(img, lay, rows, cols, obstacle))
    assert _is_red(_patch(img, lay, rows, cols, obstacle, 0.2, -0.2))
    # corner regions of the goal cell (away from the arrows on the axes through the centre)
    assert _is_yellow(_patch(img, lay, rows, cols, goal, 0.38, -0.38))
    assert _is_yellow(_patch(img, lay, rows, cols, goal, -0.38, -0.2))
    sh = _px(img, lay, rows, cols, shelf)
    assert np.all(np.abs(sh - sh.mean()) < 0.05) and 0.15 < sh.mean() < 0.45  # dark grey
    hl = _patch(img, lay, rows, cols, here, 0.38, -0.38)
    assert hl[2] > 0.9 and hl[0] < 0.8  # light blue
    # an ordinary free cell keeps a white background in its corners
    assert _is_white(_patch(img, lay, rows, cols, 1, 0.38, -0.38))


@pytest.mark.parametrize("rows,cols", FLOORS)
@pytest.mark.parametrize("action,dx,dy", [(1, 0, 1), (2, 0, -1), (3, 1, 0), (4, -1, 0)])
def test_plot_policy_arrows_point_the_right_way(tmp_path, rows, cols, action, dx, dy):
    n = rows * cols
    out = P.plot_policy(tmp_path / "p.png", rows, cols, _policy(n, action))
    img = _read(out)
    lay, _ = _expected_shape(rows, cols)
    for cell in range(n):
        assert _is_dark(_px(img, lay, rows, cols, cell, 0.2 * dx, 0.2 * dy)), cell
        assert _is_white(_px(img, lay, rows, cols, cell, -0.2 * dx, -0.2 * dy)), cell
        # perpendicular side stays empty
        assert _is_white(_px(img, lay, rows, cols, cell, 0.25 * dy, 0.25 * dx)), cell


def test_plot_policy_stay_dot_scales_with_probability(tmp_path):
    rows, cols = 3, 4
    n = rows * cols
    pi = _policy(n, 0)
    pi[1] = [0.1, 0.9, 0, 0, 0]
    img = _read(P.plot_policy(tmp_path / "p.png", rows, cols, pi))
    lay, _ = _expected_shape(rows, cols)
    assert _is_dark(_px(img, lay, rows, cols, 0, 0.15, 0))  # big dot, radius 0.2 cell
    assert _is_white(_px(img, lay, rows, cols, 1, 0.15, 0))  # small dot
    assert _is_white(_px(img, lay, rows, cols, 0, 0.0, 0.3))  # no arrows when Stay is certain


def test_plot_policy_obstacle_has_no_arrows(tmp_path):
    rows, cols = 3, 4
    img = _read(P.plot_policy(tmp_path / "p.png", rows, cols, _policy(12, 1), obstacles=[5]))
    lay, _ = _expected_shape(rows, cols)
    assert _is_red(_px(img, lay, rows, cols, 5, 0.0, 0.2))


def test_plot_policy_rejects_bad_shapes(tmp_path):
    with pytest.raises(ValueError):
        P.plot_policy(tmp_path / "p.png", 3, 4, np.full((11, 5), 0.2))
    with pytest.raises(ValueError):
        P.plot_policy(tmp_path / "p.png", 3, 4, np.full((12, 5), 0.2), obstacles=[12])
    assert not (tmp_path / "p.png").exists()


def test_plot_policy_large_floor(tmp_path):
    rows, cols = 32, 32
    pi = np.random.default_rng(0).dirichlet(np.ones(5), size=rows * cols)
    img = _read(P.plot_policy(tmp_path / "big.png", rows, cols, pi, obstacles=[33], goal=31,
                              kernels=[0, 500]))
    lay, shape = _expected_shape(rows, cols)
    assert img.shape[:2] == shape and max(shape) <= 1000
    assert _is_red(_px(img, lay, rows, cols, 33))


def test_plot_policy_is_deterministic(tmp_path):
    pi = np.random.default_rng(3).dirichlet(np.ones(5), size=25)
    a = _read(P.plot_policy(tmp_path / "a.png", 5, 5, pi, goal=4, kernels=[0]))
    b = _read(P.plot_policy(tmp_path / "b.png", 5, 5, pi, goal=4, kernels=[0]))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("rows,cols", FLOORS)
def test_plot_policy_pair(tmp_path, rows, cols):
    n = rows * cols
    out = P.plot_policy_pair(tmp_path / "pair.png", rows, cols, _policy(n, 1), _policy(n, 3),
                             obstacles=[cols + 1], goal=0, kernels=[n - 1])
    img = _read(out)
    lay, shape = _expected_shape(rows, cols, n_panels=2)
    assert img.shape[:2] == shape and shape[1] > 1.8 * shape[0] * cols / (rows + 1)
    for panel in (0, 1):
        assert _is_red(_px(img, lay, rows, cols, cols + 1, panel=panel))
        assert _is_yellow(_patch(img, lay, rows, cols, 0, 0.38, -0.38, panel=panel))
    # left panel: hidden (North), right panel: inferred (East)
    assert _is_dark(_px(img, lay, rows, cols, n - 2, 0, 0.2, panel=0))
    assert _is_white(_px(img, lay, rows, cols, n - 2, 0.2, 0, panel=0))
    assert _is_dark(_px(img, lay, rows, cols, n - 2, 0.2, 0, panel=1))
    assert _is_white(_px(img, lay, rows, cols, n - 2, 0, 0.2, panel=1))


@pytest.mark.parametrize("rows,cols", FLOORS)
def test_plot_visits(tmp_path, rows, cols):
    n = rows * cols
    counts = np.arange(n) * 7
    out = P.plot_visits(tmp_path / "v.png", rows, cols, counts, obstacles=[1], shelves=[n - 1])
    img = _read(out)
    lay, shape = _expected_shape(rows, cols, colorbar=True)
    assert img.shape[:2] == shape and shape[1] > shape[0] * cols / (rows + 1)
    # red outline just inside the obstacle cell's west edge; no red elsewhere in that cell
    assert _is_red(_patch(img, lay, rows, cols, 1, -0.44, 0.3, half=1))
    assert not _is_red(_px(img, lay, rows, cols, 1, 0.3, 0.3))
    # heat map colours are those of the colormap: lowest count dark purple, highest yellow-ish
    lo = _patch(img, lay, rows, cols, 0, 0.35, -0.35)
    hi = _patch(img, lay, rows, cols, n - 2, 0.35, -0.35)
    assert lo[2] > lo[1] and hi[1] > hi[2]


@pytest.mark.parametrize("rows,cols", FLOORS)
def test_plot_heatmap(tmp_path, rows, cols):
    n = rows * cols
    values = np.linspace(0.0, 1.0, n)
    out = P.plot_heatmap(tmp_path / "h.png", rows, cols, values, obstacles=[cols],
                         shelves=[2], title="Omega", cmap="Greys", label="sum_a Omega")
    img = _read(out)
    lay, shape = _expected_shape(rows, cols, colorbar=True)
    assert img.shape[:2] == shape
    first = _px(img, lay, rows, cols, 0)
    last = _px(img, lay, rows, cols, n - 1)
    assert first.mean() > 0.9 and last.mean() < 0.1  # Greys: 0 white, 1 black
    assert _is_red(_patch(img, lay, rows, cols, cols, -0.44, 0.0, half=1))


def test_plot_heatmap_constant_and_large(tmp_path):
    _read(P.plot_heatmap(tmp_path / "c.png", 3, 4, np.zeros(12)))
    img = _read(P.plot_heatmap(tmp_path / "l.png", 32, 32, np.arange(1024.0)))
    assert img.shape[:2] == _expected_shape(32, 32, colorbar=True)[1]
    with pytest.raises(ValueError):
        P.plot_heatmap(tmp_path / "bad.png", 3, 4, np.zeros(11))


@pytest.mark.parametrize("best", [False, True])
def test_plot_fit_history(tmp_path, best):
    it = np.arange(40)
    loglik = -100 * np.exp(-it / 8) - 10
    l1 = 8 * np.exp(-it / 12)
    out = P.plot_fit_history(tmp_path / "f" / "fit.png", loglik, l1,
                             loglik_best=loglik + 2 if best else None, title="fit")
    img = _read(out)
    assert img.shape[1] > img.shape[0]


@pytest.mark.parametrize("k", [1, 7])
def test_plot_nu_history(tmp_path, k):
    nu = np.exp(-np.arange(30)[:, None] / np.linspace(3, 30, 5 * k)[None, :])
    labels = [f"c{i}" for i in range(k)]
    img = _read(P.plot_nu_history(tmp_path / "nu.png", nu, kernel_labels=labels, title="nu"))
    assert img.shape[1] > img.shape[0]
    _read(P.plot_nu_history(tmp_path / "nu2.png", nu))


def test_plot_nu_history_rejects_bad_width(tmp_path):
    with pytest.raises(ValueError):
        P.plot_nu_history(tmp_path / "nu.png", np.ones((4, 7)))
    with pytest.raises(ValueError):
        P.plot_nu_history(tmp_path / "nu.png", np.ones((4, 10)), kernel_labels=["a"])


def test_plot_curve_panels(tmp_path):
    x = np.arange(1, 5)
    one = _read(P.plot_curves(tmp_path / "one.png", x, {"a": x * 1.0}))
    two = _read(P.plot_curve_panels(
        tmp_path / "p" / "two.png", x,
        [{"value": x * 1.0, "oracle": np.full(4, 5.0)},
         {"regret": (x * 0.5, x * 0.4, x * 0.6), "cumulative": np.cumsum(x * 0.5)}],
        ylabels=["value", "regret"], titles=["values", "regret"]))
    assert two.shape[0] == one.shape[0] and two.shape[1] == 2 * one.shape[1]
    with pytest.raises(ValueError):
        P.plot_curve_panels(tmp_path / "bad.png", x, [])
    with pytest.raises(ValueError):
        P.plot_curve_panels(tmp_path / "bad.png", x, [{"a": x}], ylabels=["a", "b"])


def test_two_robot_run_plots_regret(tmp_path):
    from proactive import api
    from tests.runs.test_sweep import ONE, TWO

    run = api.run(api.load_scenario(_toml(TWO)), tmp_path / "two")
    img = _read(run.plots / "regret.png")
    assert img.shape[1] > 2 * img.shape[0]  # two panels side by side
    one = api.run(api.load_scenario(_toml(ONE)), tmp_path / "one")
    assert (one.plots / "l1.png").is_file() and not (one.plots / "regret.png").exists()
    single = api.run(api.load_scenario(_toml(TWO.replace("batches = 3", "batches = 1"))),
                     tmp_path / "single")
    assert not (single.plots / "regret.png").exists()  # one batch: no curves


def _toml(text):
    import tomllib

    return tomllib.loads(text)


def test_one_arrow_geometry_for_plots_and_replay():
    from proactive.sim.grid import XY
    from proactive.viz.glyphs import HEAD, SHAFT, arrow_outline

    c = np.array([[1.0, 2.0], [0.0, 0.0]])
    for d in XY[1:]:
        out = arrow_outline(c, d, np.array([0.5, 0.2]), head=np.array([0.1, 0.2]),
                            half_shaft=0.02, half_head=0.06, start=0.1)
        assert out.shape == (2, 7, 2)
        assert np.allclose(out[:, 3], c + 0.6 * d * [[1], [0]] + 0.3 * d * [[0], [1]])  # tips
        for piece in (SHAFT, HEAD):  # convex and counter-clockwise: every turn is a left one
            p = out[0, piece]
            e = np.roll(p, -1, axis=0) - p
            f = np.roll(e, -1, axis=0)
            assert (e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0] > 0).all()
        left = np.array([-d[1], d[0]])
        assert np.allclose((out[0, 0] - c[0]) @ left, 0.02)  # left of the direction first


def test_robot2_given_robot1_slices_the_joint_policy():
    from proactive.sim.joint import robot2_given_robot1, shown_cell

    n = 3
    pi = np.random.default_rng(0).dirichlet(np.ones(5), size=n * n + 1)
    got = robot2_given_robot1(pi, n, 1)
    assert np.array_equal(got[[0, 2]], pi[[3, 5]]) and np.allclose(got[1], 0.2)
    assert shown_cell(4, n * n) == 4 and shown_cell("uniform", n * n) == n * n - 1


def test_friction_patches_are_drawn_on_policy_plots(tmp_path):
    pi = np.full((9, 5), 0.2)
    a = mpimg.imread(P.plot_policy(tmp_path / "a.png", 3, 3, pi))
    b = mpimg.imread(P.plot_policy(tmp_path / "b.png", 3, 3, pi, slippery=[4]))
    assert a.shape == b.shape
    diff = np.abs(a[..., :3] - b[..., :3]).sum(axis=-1) > 0.1
    rows, cols = np.nonzero(diff)
    h, w = diff.shape
    # the change lies in the middle third of the picture: cell 4 of the 3x3 floor
    assert diff.mean() > 0.01
    assert h / 4 < rows.mean() < 3 * h / 4 and w / 4 < cols.mean() < 3 * w / 4
