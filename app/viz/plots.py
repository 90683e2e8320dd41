"""Headless figures of floors, policies and inference histories (thesis Figs 2.1, 2.2, 2.4-2.8).

Conventions: a floor has ``rows`` x ``cols`` cells numbered row-major, cell 0 is the
north-west (top-left) corner and row 0 is drawn at the top, so North points up on the
image. Actions are ordered ``Stay, North, South, East, West`` (indices 0..4).

Every function writes one PNG to ``path`` (creating parent folders), closes its figure and
returns the path as a :class:`pathlib.Path`. Grid figures use a fixed layout (see
:func:`_grid_layout`) so a cell maps to a known pixel rectangle of the saved image.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from proactive.sim.grid import XY  # noqa: E402
from proactive.viz.glyphs import arrow_outline  # noqa: E402

__all__ = [
    "ACTION_NAMES",
    "ACTION_COLORS",
    "plot_policy",
    "plot_policy_pair",
    "plot_visits",
    "plot_fit_history",
    "plot_nu_history",
    "plot_heatmap",
]

ACTION_NAMES: tuple[str, ...] = ("Stay", "North", "South", "East", "West")
#: One fixed colour per action (deterministic, tab10).
ACTION_COLORS: tuple[str, ...] = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd")

#: Unit step of each action in image coordinates (dx to the east, dy to the north).

DPI = 100
OBSTACLE_COLOR = (0.85, 0.12, 0.12)
SHELF_COLOR = (0.3, 0.3, 0.3)
SLIPPERY_COLOR = (0.55, 0.68, 0.9)
"""Cells of a friction patch (oil, wet)."""
GOAL_COLOR = (1.0, 0.88, 0.15)
HIGHLIGHT_COLOR = (0.68, 0.85, 0.98)
KERNEL_COLOR = (0.1, 0.3, 0.95)
GRID_COLOR = (0.75, 0.75, 0.75)
#: Above this many cells, per-cell text (indices, counts) is skipped.
MAX_TEXT_CELLS = 400

# Layout constants, in inches.
_MARGIN = 0.15
_TITLE = 0.45
_GAP = 0.35
_CBAR_GAP = 0.12
_CBAR_W = 0.18
_CBAR_LABELS = 0.75


@dataclass(frozen=True)
class _Layout:
    """Figure size and axes rectangles, all in inches: rect = (left, bottom, width, height)."""

    fig_w: float
    fig_h: float
    cell: float
    panels: tuple[tuple[float, float, float, float], ...]
    cbar: tuple[float, float, float, float] | None


def _grid_layout(rows: int, cols: int, n_panels: int = 1, colorbar: bool = False) -> _Layout:
    """Fixed layout of ``n_panels`` grid axes side by side (optionally each with a colour bar)."""
    cell = float(np.clip(7.0 / max(rows, cols), 0.22, 0.9))
    gw, gh = cols * cell, rows * cell
    extra = (_CBAR_GAP + _CBAR_W + _CBAR_LABELS) if colorbar else 0.0
    panels = []
    x = _MARGIN
    for _ in range(n_panels):
        panels.append((x, _MARGIN, gw, gh))
        x += gw + extra + _GAP
    fig_w = x - _GAP + _MARGIN
    fig_h = _MARGIN + gh + _TITLE
    cbar = (_MARGIN + gw + _CBAR_GAP, _MARGIN, _CBAR_W, gh) if colorbar else None
    return _Layout(fig_w, fig_h, cell, tuple(panels), cbar)


def _cell_center_px(layout: _Layout, rows: int, cols: int, cell: int, panel: int = 0,
                    dpi: int = DPI) -> tuple[float, float]:
    """Pixel (x from left, y from top) of ``cell``'s centre in the saved image."""
    r, c = divmod(int(cell), cols)
    left, bottom, _, _ = layout.panels[panel]
    x_in = left + (c + 0.5) * layout.cell
    y_in = bottom + (rows - r - 0.5) * layout.cell
    return x_in * dpi, (layout.fig_h - y_in) * dpi


def _new_grid_figure(rows: int, cols: int, n_panels: int = 1, colorbar: bool = False):
    """Figure, grid axes list, colour-bar axes (or None) and layout from :func:`_grid_layout`."""
    lay = _grid_layout(rows, cols, n_panels, colorbar)
    fig = plt.figure(figsize=(lay.fig_w, lay.fig_h), dpi=DPI)
    axes = []
    for rect in lay.panels:
        ax = fig.add_axes(_frac(rect, lay))
        ax.set_xlim(0, cols)
        ax.set_ylim(0, rows)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        axes.append(ax)
    cax = fig.add_axes(_frac(lay.cbar, lay)) if lay.cbar is not None else None
    return fig, axes, cax, lay


def _frac(rect: tuple[float, float, float, float], lay: _Layout) -> list[float]:
    left, bottom, w, h = rect
    return [left / lay.fig_w, bottom / lay.fig_h, w / lay.fig_w, h / lay.fig_h]


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(path, dpi=DPI, format="png")
    finally:
        plt.close(fig)
    return path


def _cells(cells: Iterable[int] | None, n: int, what: str) -> list[int]:
    out = [int(c) for c in (cells if cells is not None else ())]
    for c in out:
        if not 0 <= c < n:
            raise ValueError(f"{what} cell {c} is outside the floor (0..{n - 1})")
    return out


def _check_floor(rows: int, cols: int) -> int:
    if int(rows) < 1 or int(cols) < 1:
        raise ValueError(f"floor must have rows, cols >= 1, got {rows}x{cols}")
    return int(rows) * int(cols)


def _xy(cell: int, rows: int, cols: int) -> tuple[float, float]:
    """Lower-left corner, in data coordinates, of ``cell``."""
    r, c = divmod(cell, cols)
    return float(c), float(rows - 1 - r)


def _fill(ax: Axes, cell: int, rows: int, cols: int, color, **kw) -> None:
    ax.add_patch(Rectangle(_xy(cell, rows, cols), 1, 1, facecolor=color, edgecolor="none", **kw))


def _outline(ax: Axes, cell: int, rows: int, cols: int, color, lw: float, **kw) -> None:
    x, y = _xy(cell, rows, cols)
    inset = 0.04
    ax.add_patch(Rectangle((x + inset, y + inset), 1 - 2 * inset, 1 - 2 * inset,
                           facecolor="none", edgecolor=color, linewidth=lw, **kw))


def _grid_lines(ax: Axes, rows: int, cols: int) -> None:
    lw = 0.6 if rows * cols <= MAX_TEXT_CELLS else 0.3
    for c in range(cols + 1):
        ax.plot([c, c], [0, rows], color=GRID_COLOR, linewidth=lw, zorder=1.5)
    for r in range(rows + 1):
        ax.plot([0, cols], [r, r], color=GRID_COLOR, linewidth=lw, zorder=1.5)


def _cell_indices(ax: Axes, rows: int, cols: int, cell_in: float,
                  light: Iterable[int] = ()) -> None:
    """Tiny cell numbers in each top-left corner (light grey on the cells in ``light``)."""
    if rows * cols > MAX_TEXT_CELLS:
        return
    size = max(3.0, 0.16 * cell_in * 72)
    light = set(light)
    for s in range(rows * cols):
        x, y = _xy(s, rows, cols)
        color = (0.9, 0.9, 0.9) if s in light else (0.35, 0.35, 0.35)
        ax.text(x + 0.04, y + 0.96, str(s), fontsize=size, color=color,
                ha="left", va="top", zorder=6)


def _arrow_polygons(cx: np.ndarray, cy: np.ndarray, direction: np.ndarray,
                    length: np.ndarray) -> np.ndarray:
    """Arrow outlines (m, 7, 2) from centres (m,) along unit ``direction`` with lengths (m,)
    (in cells)."""
    head = np.minimum(0.16, 0.45 * length)  # head length, never longer than the arrow
    return arrow_outline(np.column_stack([cx, cy]), direction, length, head=head,
                         half_shaft=0.022, half_head=0.55 * head + 0.02)


def _draw_policy(ax: Axes, rows: int, cols: int, pi: np.ndarray, cell_in: float, *,
                 obstacles: Sequence[int], shelves: Sequence[int], goal: int | None,
                 kernels: Sequence[int], title: str, highlight: int | None,
                 slippery: Sequence[int] = ()) -> None:
    """Draw policy ``pi`` (n, 5) on a prepared grid axes; ``slippery`` cells (a friction
    patch) light blue, hatched."""
    n = rows * cols
    pi = np.asarray(pi, dtype=float)
    if pi.shape != (n, 5):
        raise ValueError(f"pi must have shape ({n}, 5) for a {rows}x{cols} floor, got {pi.shape}")
    obst = _cells(obstacles, n, "obstacle")
    shel = _cells(shelves, n, "shelf")
    kern = _cells(kernels, n, "kernel")
    blocked = set(obst) | set(shel)

    if goal is not None:
        _fill(ax, _cells([goal], n, "goal")[0], rows, cols, GOAL_COLOR, zorder=1)
    if highlight is not None:
        h = _cells([highlight], n, "highlight")[0]
        _fill(ax, h, rows, cols, HIGHLIGHT_COLOR, zorder=1.1)
        if goal is not None and int(goal) == h:  # keep the goal visible as a yellow frame
            _outline(ax, h, rows, cols, GOAL_COLOR, lw=max(1.0, 4 * cell_in), zorder=1.2)
    for s in _cells(slippery, n, "slippery"):
        x0, y0 = _xy(s, rows, cols)
        ax.add_patch(Rectangle((x0, y0), 1, 1, facecolor=SLIPPERY_COLOR, edgecolor="white",
                               hatch="///", linewidth=0, zorder=1.05))
    for s in obst:
        _fill(ax, s, rows, cols, OBSTACLE_COLOR, zorder=2)
    for s in shel:
        _fill(ax, s, rows, cols, SHELF_COLOR, zorder=2)
    _grid_lines(ax, rows, cols)

    free = np.array([s for s in range(n) if s not in blocked], dtype=int)
    if free.size:
        r, c = np.divmod(free, cols)
        cx, cy = c + 0.5, rows - r - 0.5
        polys, colors = [], []
        for a in range(1, 5):
            p = np.clip(pi[free, a], 0.0, 1.0)
            keep = p >= 0.02
            if keep.any():
                polys.append(_arrow_polygons(cx[keep], cy[keep], XY[a], 0.45 * p[keep]))
                alpha = np.clip(p[keep], 0.2, 1.0)
                colors.append(np.column_stack([np.zeros((alpha.size, 3)), alpha]))
        if polys:
            ax.add_collection(PolyCollection(list(np.concatenate(polys)),
                                             facecolors=np.vstack(colors), edgecolors="none",
                                             zorder=4))
        p_stay = np.clip(pi[free, 0], 0.0, 1.0)
        keep = p_stay >= 0.02
        if keep.any():
            # marker diameter proportional to P(Stay): at most 0.4 of a cell
            diam_pt = 0.4 * cell_in * 72 * p_stay[keep]
            ax.scatter(cx[keep], cy[keep], s=diam_pt**2, c="black", linewidths=0, zorder=5)
    for s in kern:
        x0, y0 = _xy(s, rows, cols)
        ax.add_patch(Circle((x0 + 0.5, y0 + 0.5), 0.3, facecolor="none", edgecolor=KERNEL_COLOR,
                            linewidth=max(0.6, 1.8 * cell_in), zorder=3))
    _cell_indices(ax, rows, cols, cell_in, light=blocked)
    if title:
        ax.set_title(title, fontsize=10)


def plot_policy(path, rows: int, cols: int, pi: np.ndarray, *, obstacles: Sequence[int] = (),
                shelves: Sequence[int] = (), goal: int | None = None, kernels: Sequence[int] = (),
                title: str = "", highlight: int | None = None,
                slippery: Sequence[int] = ()) -> Path:
    """Policy map (Figs 2.1/2.8): ``pi`` has shape (rows*cols, 5), rows summing to 1.

    Obstacles red, shelves dark grey, goal yellow, ``highlight`` light blue, ``slippery``
    (friction patch) cells hatched blue. In every free cell
    an arrow per move action (length and alpha proportional to its probability, North up) and a
    black dot whose diameter is proportional to P(Stay); blue rings mark kernel centres.
    """
    return _policy_panels(path, rows, cols, [(pi, title)], obstacles=obstacles,
                          shelves=shelves, goal=goal, kernels=kernels, highlight=highlight,
                          slippery=slippery)


def plot_policy_pair(path, rows: int, cols: int, pi_true: np.ndarray, pi_hat: np.ndarray, *,
                     obstacles: Sequence[int] = (), shelves: Sequence[int] = (),
                     goal: int | None = None, kernels: Sequence[int] = (),
                     titles: tuple[str, str] = ("hidden", "inferred"),
                     highlight: int | None = None, slippery: Sequence[int] = ()) -> Path:
    """Hidden (left) and inferred (right) policies, each (rows*cols, 5), side by side."""
    return _policy_panels(path, rows, cols, list(zip((pi_true, pi_hat), titles, strict=True)),
                          obstacles=obstacles, shelves=shelves, goal=goal, kernels=kernels,
                          highlight=highlight, slippery=slippery)


def _policy_panels(path, rows: int, cols: int, panels: list, **draw) -> Path:
    """One grid panel per (pi, title), side by side, saved to path."""
    _check_floor(rows, cols)
    fig, axes, _, lay = _new_grid_figure(rows, cols, n_panels=len(panels))
    try:
        for ax, (pi, title) in zip(axes, panels, strict=True):
            _draw_policy(ax, rows, cols, pi, lay.cell, title=title, **draw)
    except Exception:
        plt.close(fig)
        raise
    return _save(fig, path)


def _draw_heat(fig, ax: Axes, cax: Axes, rows: int, cols: int, values: np.ndarray, *,
               obstacles: Sequence[int], shelves: Sequence[int], cmap: str, label: str,
               title: str, text: str | None, cell_in: float) -> None:
    """Per-cell heat map of ``values`` (n,) with colour bar; ``text`` is a format or None."""
    n = rows * cols
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape != (n,):
        raise ValueError(f"values must have shape ({n},) for a {rows}x{cols} floor, got {v.shape}")
    obst = _cells(obstacles, n, "obstacle")
    shel = _cells(shelves, n, "shelf")
    vmin, vmax = float(v.min()), float(v.max())
    if vmax <= vmin:
        vmax = vmin + 1.0
    im = ax.imshow(v.reshape(rows, cols), cmap=cmap, vmin=vmin, vmax=vmax, origin="upper",
                   extent=(0, cols, 0, rows), interpolation="nearest", zorder=1)
    cb = fig.colorbar(im, cax=cax)
    cb.ax.tick_params(labelsize=7)
    if label:
        cb.set_label(label, fontsize=8)
    _grid_lines(ax, rows, cols)
    lw = max(1.0, 3.0 * cell_in)
    for s in shel:
        x, y = _xy(s, rows, cols)
        ax.add_patch(Rectangle((x, y), 1, 1, facecolor="none", edgecolor=SHELF_COLOR, hatch="xx",
                               linewidth=0.5, zorder=2))
    for s in obst:
        _outline(ax, s, rows, cols, OBSTACLE_COLOR, lw=lw, zorder=3)
    if text is not None and n <= MAX_TEXT_CELLS:
        cm = plt.get_cmap(cmap)
        digits = max(len(format(x, text)) for x in v)
        size = max(4.0, min(0.25, 0.55 / digits) * cell_in * 72)
        for s in range(n):
            x, y = _xy(s, rows, cols)
            rgba = to_rgba(cm((v[s] - vmin) / (vmax - vmin)))
            lum = 0.299 * rgba[0] + 0.587 * rgba[1] + 0.114 * rgba[2]
            ax.text(x + 0.5, y + 0.5, format(v[s], text), fontsize=size, ha="center",
                    va="center", color="black" if lum > 0.5 else "white", zorder=4)
    if title:
        ax.set_title(title, fontsize=10)


def _draw_kernel_widths(ax: Axes, rows: int, cols: int, kernels: Sequence[int], sigma,
                        cell_in: float) -> None:
    """A blue circle of radius sigma_l (in cells) round each kernel centre (Fig A.3)."""
    kern = _cells(kernels, rows * cols, "kernel")
    widths = np.broadcast_to(np.asarray(sigma, dtype=float), (len(kern),))
    for s, w in zip(kern, widths, strict=True):
        x0, y0 = _xy(s, rows, cols)
        ax.add_patch(Circle((x0 + 0.5, y0 + 0.5), w, facecolor="none", edgecolor=KERNEL_COLOR,
                            linewidth=max(0.8, 1.8 * cell_in), zorder=5))
        ax.plot(x0 + 0.5, y0 + 0.5, "+", color=KERNEL_COLOR, ms=max(3.0, 8 * cell_in), zorder=5)
    ax.set_xlim(0, cols)
    ax.set_ylim(0, rows)


def plot_visits(path, rows: int, cols: int, counts: np.ndarray, *, obstacles: Sequence[int] = (),
                shelves: Sequence[int] = (), title: str = "state visitation count",
                kernels: Sequence[int] = (), sigma=None) -> Path:
    """Visit counts (Figs 2.2, A.3): ``counts`` (rows*cols,) as a heat map with the count in
    each cell; with ``sigma`` (scalar or one per kernel) a circle of radius sigma round each
    kernel centre."""
    _check_floor(rows, cols)
    c = np.rint(np.asarray(counts, dtype=float)).astype(int)
    fig, (ax,), cax, lay = _new_grid_figure(rows, cols, colorbar=True)
    try:
        _draw_heat(fig, ax, cax, rows, cols, c, obstacles=obstacles, shelves=shelves,
                   cmap="viridis", label="visits", title=title, text=".0f", cell_in=lay.cell)
        if sigma is not None:
            _draw_kernel_widths(ax, rows, cols, kernels, sigma, lay.cell)
    except Exception:
        plt.close(fig)
        raise
    return _save(fig, path)


def plot_heatmap(path, rows: int, cols: int, values: np.ndarray, *, obstacles: Sequence[int] = (),
                 shelves: Sequence[int] = (), title: str = "", cmap: str = "viridis",
                 label: str = "") -> Path:
    """Generic per-cell heat map of ``values`` (rows*cols,) with a colour bar labelled ``label``."""
    _check_floor(rows, cols)
    fig, (ax,), cax, lay = _new_grid_figure(rows, cols, colorbar=True)
    try:
        _draw_heat(fig, ax, cax, rows, cols, values, obstacles=obstacles, shelves=shelves,
                   cmap=cmap, label=label, title=title, text=None, cell_in=lay.cell)
    except Exception:
        plt.close(fig)
        raise
    return _save(fig, path)


def plot_fit_history(path, loglik: np.ndarray, l1: np.ndarray, *,
                     loglik_best: np.ndarray | None = None, title: str = "") -> Path:
    """Figs 2.4-2.5: log-likelihood (iters,) [and best sampled (iters,)] over L1 norm (iters,)."""
    ll = np.asarray(loglik, dtype=float).reshape(-1)
    err = np.asarray(l1, dtype=float).reshape(-1)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.0), dpi=DPI)
    ax1.plot(np.arange(ll.size), ll, color=ACTION_COLORS[0], linewidth=1.5, label="log-likelihood")
    if loglik_best is not None:
        best = np.asarray(loglik_best, dtype=float).reshape(-1)
        ax1.plot(np.arange(best.size), best, color=ACTION_COLORS[1], linewidth=1.0,
                 linestyle="--", label="best sampled")
        ax1.legend(fontsize=8, loc="lower right")
    ax1.set_ylabel("log-likelihood")
    ax1.grid(True, alpha=0.3)
    ax2.plot(np.arange(err.size), err, color=ACTION_COLORS[3], linewidth=1.5)
    ax2.set_ylabel(r"$L_1$ norm ($\pi$ vs $\hat\pi$)")
    ax2.set_xlabel("iteration")
    ax2.grid(True, alpha=0.3)
    if title:
        ax1.set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_nu_history(path, nu: np.ndarray, *, kernel_labels: Sequence[str] | None = None,
                    title: str = "") -> Path:
    """Figs 2.6-2.7: ``nu`` (iterations, W), W = K*5 with column l*5 + a = (kernel l, action a).

    One thin line per parameter coloured by action. With ``kernel_labels`` (K,) and
    W <= 50, each line is tagged at its right end with its kernel's label.
    """
    nu = np.asarray(nu, dtype=float)
    if nu.ndim == 1:
        nu = nu[:, None]
    if nu.ndim != 2 or nu.shape[1] % 5:
        raise ValueError(f"nu must have shape (iterations, K*5), got {nu.shape}")
    iters, w = nu.shape
    k = w // 5
    if kernel_labels is not None and len(kernel_labels) != k:
        raise ValueError(f"kernel_labels must have {k} entries, got {len(kernel_labels)}")
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=DPI)
    x = np.arange(iters)
    lw = 0.8 if w <= 100 else 0.4
    tag = kernel_labels is not None and w <= 50 and iters > 0
    for j in range(w):
        ax.plot(x, nu[:, j], color=ACTION_COLORS[j % 5], linewidth=lw, alpha=0.85)
        if tag:
            ax.text(x[-1], nu[-1, j], f" {kernel_labels[j // 5]}", fontsize=5,
                    color=ACTION_COLORS[j % 5], va="center", ha="left", clip_on=False)
    if tag:
        ax.set_xlim(0, max(1, iters - 1) * 1.07)
    handles = [Line2D([0], [0], color=c, linewidth=2) for c in ACTION_COLORS]
    ax.legend(handles, ACTION_NAMES, fontsize=8, loc="upper right", title="action",
              title_fontsize=8)
    ax.set_xlabel("iteration")
    ax.set_ylabel("nu (std of theta)")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _draw_curves(ax: Axes, x: np.ndarray, series: dict, *, xlabel: str, ylabel: str,
                 title: str, ylim: tuple[float, float] | None) -> None:
    for i, (label, ys) in enumerate(series.items()):
        color = f"C{i}"
        if isinstance(ys, tuple):
            y, lo, hi = (np.asarray(v, dtype=float) for v in ys)
            ax.fill_between(x, lo, hi, color=color, alpha=0.2, linewidth=0)
        else:
            y = np.asarray(ys, dtype=float)
        ax.plot(x, y, color=color, label=label, linewidth=1.6)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(frameon=False)


def plot_curves(path, x: np.ndarray, series: dict, *, xlabel: str = "batch", ylabel: str = "",
                title: str = "", ylim: tuple[float, float] | None = None) -> Path:
    """Lines with optional bands: series maps a label to y (N,) or (y, lo, hi) arrays
    (e.g. a mean and its 95% interval over trials, Figs 4.3–4.7)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    try:
        _draw_curves(ax, x, series, xlabel=xlabel, ylabel=ylabel, title=title, ylim=ylim)
        fig.tight_layout()
        return _save(fig, path)
    finally:
        plt.close(fig)


def plot_curve_panels(path, x: np.ndarray, panels: Sequence[dict], *, xlabel: str = "batch",
                      ylabels: Sequence[str] | None = None,
                      titles: Sequence[str] | None = None) -> Path:
    """Side-by-side panels of :func:`plot_curves` series sharing x: ``panels[i]`` is the
    series dict of panel i, with ``ylabels[i]`` and ``titles[i]``."""
    if not panels:
        raise ValueError("plot_curve_panels needs at least one panel")
    k = len(panels)
    ylabels = list(ylabels) if ylabels is not None else [""] * k
    titles = list(titles) if titles is not None else [""] * k
    if len(ylabels) != k or len(titles) != k:
        raise ValueError(f"{k} panels need {k} ylabels and titles")
    fig, axes = plt.subplots(1, k, figsize=(6.4 * k, 3.8), squeeze=False)
    try:
        for ax, series, ylabel, title in zip(axes[0], panels, ylabels, titles, strict=True):
            _draw_curves(ax, x, series, xlabel=xlabel, ylabel=ylabel, title=title, ylim=None)
        fig.tight_layout()
        return _save(fig, path)
    finally:
        plt.close(fig)
