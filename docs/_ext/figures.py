"""The concept page's figures (docs/concepts.md), drawn from the code: the floor of a bundled
scenario, its motion model, the joint state's index, and robot1's belief and value of
information over two short runs of the active loop.  docs/_ext/generated.py calls
:func:`write_figures` on every ``make docs``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch, Rectangle  # noqa: E402

import proactive  # noqa: E402
from proactive.viz.plots import GOAL_COLOR, OBSTACLE_COLOR, SHELF_COLOR  # noqa: E402

ROBOT1, ROBOT2 = "#2673f2", "#f28c1a"  # the replays' and videos' colours
RUNS = {"corridor-bay": "robot2 gives way (corridor-bay)",
        "corridor-parked": "robot2 ignores robot1 (corridor-parked)"}
BATCHES = 10


def write_figures(out: Path) -> None:
    """Every figure of the concept page, as PNGs in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    floor_figure(out / "floor.png")
    motion_figure(out / "motion.png")
    joint_figure(out / "joint.png")
    runs = {name: proactive.run(proactive.load_scenario(
        name, overrides={"loop.batches": BATCHES}), out=out / "runs" / name).summary
        for name in RUNS}
    belief_figure(out / "belief.png", runs)
    voi_figure(out / "voi.png", runs)


def _xy(cell: int, cols: int, rows: int) -> tuple[int, int]:
    """The lower-left corner of a cell in plot units (row 0 at the top)."""
    return cell % cols, rows - 1 - cell // cols


def _centre(cell: int, cols: int, rows: int) -> tuple[float, float]:
    x, y = _xy(cell, cols, rows)
    return x + 0.5, y + 0.5


def _draw_floor(ax, sc, *, numbers: bool = True) -> None:
    fl = sc.floor
    R, C = fl.rows, fl.cols
    for c in range(R * C):
        x, y = _xy(c, C, R)
        face = (SHELF_COLOR if c in fl.shelves else OBSTACLE_COLOR if c in fl.obstacles
                else "white")
        ax.add_patch(Rectangle((x, y), 1, 1, facecolor=face, edgecolor="0.75", lw=0.8))
        if numbers:
            ax.text(x + 0.06, y + 0.94, str(c), fontsize=7, va="top",
                    color="white" if c in fl.shelves else "0.35")
    ax.set_xlim(0, C)
    ax.set_ylim(0, R)
    ax.set_aspect("equal")
    ax.axis("off")


def _robot(ax, cell, cols, rows, colour, label) -> None:
    cx, cy = _centre(cell, cols, rows)
    ax.add_patch(Circle((cx, cy), 0.3, facecolor=colour, edgecolor="black", lw=0.8, zorder=4))
    ax.text(cx, cy, label, ha="center", va="center", fontsize=8, color="white", zorder=5,
            weight="bold")


def floor_figure(path: Path) -> None:
    """corridor-bay: cells, shelves, robot1's start and goal, robot2 parked, both ways."""
    sc = proactive.load_scenario("corridor-bay")
    R, C = sc.floor.rows, sc.floor.cols
    fig, ax = plt.subplots(figsize=(7.0, 4.4), dpi=100)
    _draw_floor(ax, sc)
    gx, gy = _xy(sc.robot1.goal, C, R)
    ax.add_patch(Rectangle((gx, gy), 1, 1, facecolor=GOAL_COLOR, edgecolor="0.75", zorder=1))
    _robot(ax, sc.robot1.start, C, R, ROBOT1, "1")
    _robot(ax, sc.robot2.start, C, R, ROBOT2, "2")
    short = [14, 15, 16, 17, 18, 19, 20]
    long = [14, 7, 0, 1, 2, 3, 4, 5, 6, 13, 20]
    for way, style, colour in ((short, "-", "0.2"), (long, ":", ROBOT1)):
        pts = np.array([_centre(c, C, R) for c in way])
        ax.plot(pts[:, 0], pts[:, 1] - 0.12 * (style == "-"), style, color=colour, lw=1.6,
                zorder=3)
    ax.text(3.5, -0.25, "robot1 (blue) from 14 to its goal 20 (yellow): 6 moves through the "
            "corridor, 10 over the top row;\nrobot2 (orange) parked at 17, the bay 24 below "
            "it; shelves dark grey", ha="center", va="top", fontsize=8)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def motion_figure(path: Path) -> None:
    """Table 2.1 on a floor of slip 0.2: an intended move North, and one into a wall."""
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.2), dpi=100)
    for ax, (title, centre, wall) in zip(axes, (("North in the open", 4, False),
                                                ("North from the top row", 1, True)),
                                         strict=True):
        sc = proactive.Scenario(floor=proactive.Floor(rows=3, cols=3, slip=0.2))
        _draw_floor(ax, sc, numbers=False)
        cx, cy = _centre(centre, 3, 3)
        ax.add_patch(Circle((cx, cy), 0.22, facecolor=ROBOT2, edgecolor="black", zorder=4))
        moves = [((0, 1), "0.8"), ((1, 0), "0.1"), ((-1, 0), "0.1")]
        for (dx, dy), p in moves:
            tx, ty = cx + dx, cy + dy
            if wall and dy:  # off the floor: the move is a Stay
                ax.text(cx, cy - 0.42, f"stay {p}", ha="center", fontsize=8)
                continue
            ax.add_artist(FancyArrowPatch((cx, cy), (tx, ty), arrowstyle="-|>",
                                          mutation_scale=12, lw=1.4 if dy else 0.9,
                                          color="black", shrinkA=8, shrinkB=6))
            ax.text(tx, ty + 0.25, p, ha="center", fontsize=8)
        ax.set_title(title, fontsize=9)
        ax.set_ylim(-0.1, 3.1)
    fig.suptitle("an intended North move on a floor with slip 0.2", fontsize=9)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def joint_figure(path: Path) -> None:
    """Two robots on a 3x3 floor: their joint index, and a swap, which is a collision."""
    n = 9
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.4), dpi=100)
    sc = proactive.Scenario(floor=proactive.Floor(rows=3, cols=3, slip=0.0))
    s1, s2 = 3, 5
    for ax, title in zip(axes, (f"joint state s1 * n + s2 = {s1} * {n} + {s2} = {s1 * n + s2}",
                                f"a swap (s1' = s2, s2' = s1) is the collision sink {n * n}"),
                         strict=True):
        _draw_floor(ax, sc)
        ax.set_title(title, fontsize=8.5)
    _robot(axes[0], s1, 3, 3, ROBOT1, "1")
    _robot(axes[0], s2, 3, 3, ROBOT2, "2")
    a, b = 3, 4
    _robot(axes[1], a, 3, 3, ROBOT1, "1")
    _robot(axes[1], b, 3, 3, ROBOT2, "2")
    for (p, q), colour in (((a, b), ROBOT1), ((b, a), ROBOT2)):
        (x0, y0), (x1, y1) = _centre(p, 3, 3), _centre(q, 3, 3)
        off = 0.38 if colour == ROBOT1 else -0.38
        axes[1].add_artist(FancyArrowPatch((x0, y0 + off), (x1, y1 + off), arrowstyle="-|>",
                                           mutation_scale=12, color=colour, lw=1.4))
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def belief_figure(path: Path, runs: dict) -> None:
    """The posterior weights of the reaction prior's components, batch by batch."""
    inf = proactive.Inference()
    labels = [("spike (ignores robot1)" if w == 0 else f"width {w:g} logits")
              for w in inf.reaction_widths]
    labels += [f"width {w:g}, shared strength" for w in inf.shared_widths]
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.0), dpi=100, sharey=True)
    for ax, (name, summary) in zip(axes, runs.items(), strict=True):
        w = np.array([b["reaction_weights"] for b in summary["batches"]])
        batch = np.arange(1, len(w) + 1)
        bottom = np.zeros(len(w))
        colours = plt.get_cmap("viridis")(np.linspace(0.05, 0.95, len(labels)))
        for j, label in enumerate(labels):
            ax.bar(batch, w[:, j], bottom=bottom, color=colours[j], label=label, width=0.8)
            bottom += w[:, j]
        ax.set_title(RUNS[name], fontsize=9)
        ax.set_xlabel("after batch")
        ax.set_xticks(batch)
    axes[0].set_ylabel("posterior weight")
    axes[0].set_ylim(0, 1)
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def voi_figure(path: Path, runs: dict) -> None:
    """Expected value of perfect information per batch, and the batches that probed."""
    fig, ax = plt.subplots(figsize=(6.4, 3.0), dpi=100)
    for (name, summary), colour in zip(runs.items(), (ROBOT1, ROBOT2), strict=True):
        b = summary["batches"]
        batch = np.arange(1, len(b) + 1)
        evpi = np.array([x["evpi"] or 0.0 for x in b])
        ax.plot(batch, evpi, "-o", color=colour, ms=3, label=RUNS[name])
        probed = np.array([bool(x["probes"]) for x in b])
        ax.plot(batch[probed], evpi[probed], "s", mfc="none", mec="black", ms=9)
    ax.plot([], [], "s", mfc="none", mec="black", label="a batch that probed")
    ax.set_xlabel("batch")
    ax.set_ylabel("EVPI (value, one batch)")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
