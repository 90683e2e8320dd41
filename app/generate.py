"""Generated factory floors: robot2 parked on a chokepoint that robot1's short way crosses.

Each floor is written the way a user writes a scenario -- floor, robot2, robot1, a few
kernel centres and the loop's size -- with no key of robot1's prior, so that what the
active loop does on it is what the defaults do.  Four families of layout, each with one
chokepoint cell X on robot1's short way, a way around it, and one side cell Y next to X
that robot2 may step into:

- ``corridor``: a one-cell corridor under an open top region, with a bay under X (a dead
  end) or a gap above X into the top region;
- ``doorway``: two rooms with a wall between them, the near door X with a niche beside it,
  and a far door;
- ``aisles``: warehouse racks with aisles and cross-aisles; X in an aisle, Y a gap in the
  rack beside it into the next aisle;
- ``chokepoint``: an open floor with a block of shelves that a one-cell tunnel crosses; X
  in the tunnel with a niche beside it, and the open floor around the block.

The layout is drawn in one orientation and then turned by one of the grid's eight
symmetries, so that the side cell lies in any direction.  robot2 (policy "reactive")
heads for X and parks there; how it reacts when robot1 comes close is one of REACTIONS,
with a strength in logits: the change of robot2's preference for staying next to robot1
over stepping away from it (kernel.reaction_unit).  The strength is 0 (robot2 ignores
robot1) or log-uniform on STRENGTHS; robot2's kernel width is one of MOBILE_SIGMAS, its
temperature one of TEMPERATURES, the floor's slip one of SLIPS.

Seeds below TEST_SEEDS.start are development seeds, to tune on; TEST_SEEDS are reported
once, with the code frozen.  The same seed gives the same floor.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from proactive.config import Scenario, ScenarioError, scenario_from_dict
from proactive.inference.features import reaction_unit
from proactive.sim.grid import MOVES

FAMILIES = ("corridor", "doorway", "aisles", "chokepoint")
REACTIONS = ("yields", "flees", "repulsive", "approaches", "ignores")
"""How robot2 reacts when robot1 comes close: yields (steps into the side cell), flees
(along robot1's way, away from it), repulsive (away from robot1 by any move, the
thesis's), approaches (towards robot1), ignores (does not react)."""
STRENGTHS = (0.5, 20.0)
"""Logits: the range of a reacting robot2's strength (log-uniform)."""
ZERO_STRENGTH = 1 / 6
"""The chance that a reaction other than ``ignores`` has strength 0 all the same."""
MOBILE_SIGMAS = (0.5, 1.0, 2.0)
TEMPERATURES = (0.1, 0.3)
SLIPS = (0.0, 0.1, 0.2)
DEV_SEEDS = range(0, 100_000)
TEST_SEEDS = range(100_000, 200_000)
BATCHES, TRAJECTORIES = 30, 5

FREE, SHELF = 0, 1


@dataclass(frozen=True)
class Layout:
    """A floor's cells before it is turned: shelves (R, C) bool, and the cells as (row,
    col): X the chokepoint, Y the side cell, start and goal robot1's."""

    shelves: np.ndarray
    X: tuple[int, int]
    Y: tuple[int, int]
    start: tuple[int, int]
    goal: tuple[int, int]


@dataclass(frozen=True)
class GeneratedFloor:
    """One generated floor: its scenario, the TOML text a user would write for it, and
    what was drawn (family, reaction, strength in logits, chokepoint and side cells, the
    short and long ways' lengths in moves)."""

    seed: int
    scenario: Scenario
    toml: str
    family: str
    reaction: str
    strength: float
    chokepoint: int
    side: int
    short_way: int
    long_way: int

    @property
    def split(self) -> str:
        """"test" for TEST_SEEDS, else "dev"."""
        return "test" if self.seed in TEST_SEEDS else "dev"


def _corridor(rng: np.random.Generator) -> Layout:
    C, top = int(rng.integers(6, 11)), int(rng.integers(1, 3))
    bay = bool(rng.integers(2))
    R = top + 2 + bay
    sh = np.zeros((R, C), dtype=bool)
    sh[top, 1:C - 1] = True
    x = int(rng.integers(2, C - 2))
    if bay:
        sh[top + 2, :] = True
        sh[top + 2, x] = False
        Y = (top + 2, x)
    else:
        sh[top, x] = False
        Y = (top, x)
    r = top + 1
    s = max(0, x - int(rng.integers(2, 4)))
    g = min(C - 1, x + int(rng.integers(2, 4)))
    return Layout(sh, (r, x), Y, (r, s), (r, g))


def _doorway(rng: np.random.Generator) -> Layout:
    R, wl, wr = int(rng.integers(6, 10)), int(rng.integers(2, 5)), int(rng.integers(2, 5))
    C, w = wl + 1 + wr, wl
    sh = np.zeros((R, C), dtype=bool)
    sh[:, w] = True
    far = int(rng.integers(2)) * (R - 1)  # the far door, at one end of the wall
    r = int(rng.integers(3, R - 2)) if far == 0 else int(rng.integers(1, R - 4))
    sh[far, w] = False
    sh[r, w] = False
    ny = r + 1 if far == 0 else r - 1  # the niche, on the side away from the far door
    sh[ny, w] = False
    sh[ny, w - 1] = sh[ny, w + 1] = True
    return Layout(sh, (r, w), (ny, w), (r, w - 2), (r, w + 2))


def _aisles(rng: np.random.Generator) -> Layout:
    R, aisles = int(rng.integers(7, 10)), int(rng.integers(2, 4))
    C = 2 * aisles - 1
    sh = np.zeros((R, C), dtype=bool)
    sh[1:R - 1, 1::2] = True
    a = 2 * int(rng.integers(aisles))
    r = int(rng.integers(3, R - 3))
    side = a + 1 if a + 1 < C else a - 1
    if a - 1 >= 0 and a + 1 < C and rng.integers(2):
        side = a - 1
    sh[r, side] = False
    return Layout(sh, (r, a), (r, side), (r - 2, a), (r + 2, a))


def _chokepoint(rng: np.random.Generator) -> Layout:
    R, C = int(rng.integers(9, 12)), int(rng.integers(7, 11))
    width = int(rng.integers(1, 4))
    c0 = int(rng.integers(2, C - width - 1))
    c1 = c0 + width - 1
    r = int(rng.integers(4, R - 4))
    sh = np.zeros((R, C), dtype=bool)
    sh[r - 3:r + 4, c0:c1 + 1] = True  # a block 7 cells tall, open floor around it
    x = c0 + width // 2
    sh[r, c0:c1 + 1] = False
    sh[r - 1, x] = False
    return Layout(sh, (r, x), (r - 1, x), (r, c0 - 2), (r, min(C - 1, c1 + 2)))


_LAYOUTS = {"corridor": _corridor, "doorway": _doorway, "aisles": _aisles,
            "chokepoint": _chokepoint}


def _turn(lay: Layout, k: int) -> Layout:
    """The layout under the grid symmetry k in 0..7 (bit 2: transpose, bit 0: flip the
    rows, bit 1: flip the columns)."""
    sh = lay.shelves.T if k & 4 else lay.shelves
    R, C = sh.shape

    def move(p: tuple[int, int]) -> tuple[int, int]:
        r, c = (p[1], p[0]) if k & 4 else p
        return (R - 1 - r if k & 1 else r, C - 1 - c if k & 2 else c)

    if k & 1:
        sh = sh[::-1]
    if k & 2:
        sh = sh[:, ::-1]
    return Layout(np.ascontiguousarray(sh), move(lay.X), move(lay.Y), move(lay.start),
                  move(lay.goal))


def _distances(free: np.ndarray, src: tuple[int, int], blocked=()) -> np.ndarray:
    """Moves from src to every cell over free cells avoiding ``blocked`` (inf: none)."""
    R, C = free.shape
    d = np.full((R, C), np.inf)
    d[src] = 0
    frontier = [src]
    while frontier:
        nxt = []
        for r, c in frontier:
            for dr, dc in MOVES[1:]:
                q = (r + int(dr), c + int(dc))
                if (0 <= q[0] < R and 0 <= q[1] < C and free[q] and q not in blocked
                        and d[q] == np.inf):
                    d[q] = d[r, c] + 1
                    nxt.append(q)
        frontier = nxt
    return d


def _action(a: tuple[int, int], b: tuple[int, int]) -> int:
    step = (b[0] - a[0], b[1] - a[1])
    return int(next(i for i in range(1, 5) if tuple(MOVES[i]) == step))


def reaction_direction(reaction: str, side: int, axis: tuple[int, ...]) -> np.ndarray:
    """Signs of robot2's mobile-kernel weights (5,) (Stay, N, S, E, W) for ``reaction``:
    side the action from X into the side cell, axis the actions from X along robot1's
    way.  Each weight multiplies the kernel at the move's destination, so a negative
    weight keeps robot2 from ending next to robot1 by that move."""
    d = np.full(5, -1.0)
    if reaction == "yields":
        d[side] = 0.0
    elif reaction == "flees":
        d[[a for a in range(1, 5) if a not in axis]] = -2.0
    elif reaction == "approaches":
        d[:] = 1.0
    elif reaction == "ignores":
        d[:] = 0.0
    return d


def _draw_reaction(rng: np.random.Generator) -> tuple[str, float]:
    reaction = REACTIONS[int(rng.integers(len(REACTIONS)))]
    if reaction == "ignores" or rng.random() < ZERO_STRENGTH:
        return "ignores", 0.0
    lo, hi = np.log(STRENGTHS)
    return reaction, float(np.exp(rng.uniform(lo, hi)))


def _layout(rng: np.random.Generator, family: str) -> tuple[Layout, int, int]:
    """A turned layout of ``family`` whose short way crosses X and whose way around is at
    least 3 moves longer; (layout, short, long) in moves."""
    while True:
        lay = _turn(_LAYOUTS[family](rng), int(rng.integers(8)))
        free = ~lay.shelves
        short = _distances(free, lay.start)[lay.goal]
        around = _distances(free, lay.start, blocked={lay.X})[lay.goal]
        if np.isfinite(around) and around >= short + 3:
            return lay, int(short), int(around)


def _document(seed: int, lay: Layout, family: str, reaction: str, strength: float,
              sigma2: float, temp2: float, slip: float, long_way: int) -> dict[str, Any]:
    """The scenario a user would write for this floor (a TOML document as a dict)."""
    R, C = lay.shelves.shape

    def cell(p: tuple[int, int]) -> int:
        return int(p[0] * C + p[1])

    X = lay.X
    axis = tuple(_action(X, q) for q in ((X[0] + dr, X[1] + dc) for dr, dc in MOVES[1:])
                 if 0 <= q[0] < R and 0 <= q[1] < C and not lay.shelves[q] and q != lay.Y)
    d = reaction_direction(reaction, _action(X, lay.Y), axis)
    theta = strength * temp2 / reaction_unit(sigma2) * d
    corners = [(0, 0), (0, C - 1), (R - 1, 0), (R - 1, C - 1)]
    kernels = sorted({cell(X), cell(lay.start), cell(lay.goal)}
                     | {cell(p) for p in corners if not lay.shelves[p]})
    return {
        "name": f"{family}-{seed}", "seed": int(seed),
        "floor": {"rows": R, "cols": C, "shelves": [int(c) for c in np.flatnonzero(lay.shelves)],
                  "slip": slip},
        "robot2": {"policy": "reactive", "goal": cell(X), "start": cell(X),
                   "temperature": temp2, "mobile_sigma": sigma2,
                   "mobile_theta": [round(float(t), 4) + 0.0 for t in theta]},
        "robot1": {"start": cell(lay.start), "goal": cell(lay.goal)},
        "inference": {"kernels": kernels},
        "loop": {"algorithm": "multi", "batches": BATCHES, "trajectories": TRAJECTORIES,
                 "length": max(10, long_way + 2)},
    }


def _toml(doc: dict[str, Any]) -> str:
    """A flat scenario document as TOML, one line a key (arrays on one line)."""
    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return json.dumps(v) if isinstance(v, str) else repr(v)

    lines = [f"{k} = {value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for section, table in doc.items():
        if isinstance(table, dict):
            lines += ["", f"[{section}]"] + [f"{k} = {value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def generate_floor(seed: int, family: str | None = None) -> GeneratedFloor:
    """The floor of ``seed`` (>= 0), of ``family`` (one of FAMILIES) or, by default, the
    family the seed draws.  The same seed and family give the same floor."""
    if family is not None and family not in FAMILIES:
        raise ScenarioError("generate", "family", f"unknown family {family!r} "
                            f"(families: {', '.join(FAMILIES)})")
    if int(seed) < 0:
        raise ScenarioError("generate", "seed", f"must be >= 0, got {seed}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x600D]))
    drawn = FAMILIES[int(rng.integers(len(FAMILIES)))]
    family = drawn if family is None else family
    lay, short, around = _layout(rng, family)
    reaction, strength = _draw_reaction(rng)
    sigma2 = float(rng.choice(MOBILE_SIGMAS))
    temp2 = float(rng.choice(TEMPERATURES))
    slip = float(rng.choice(SLIPS))
    doc = _document(seed, lay, family, reaction, strength, sigma2, temp2, slip, around)
    header = (f"# {family} floor {seed}: robot2 parks on cell {doc['robot2']['goal']}; its "
              f"reaction to robot1: {reaction}, {strength:.3g} logits;\n"
              f"# robot1's short way {short} moves, around the chokepoint {around}.\n"
              "# Written by `proactive generate`; no key of robot1's prior is set.\n")
    text = header + _toml(doc)
    C = lay.shelves.shape[1]
    return GeneratedFloor(
        seed=int(seed), scenario=scenario_from_dict(doc, f"<generated {seed}>"), toml=text,
        family=family, reaction=reaction, strength=strength,
        chokepoint=int(lay.X[0] * C + lay.X[1]), side=int(lay.Y[0] * C + lay.Y[1]),
        short_way=short, long_way=around)


def generate_floors(seeds, family: str | None = None) -> list[GeneratedFloor]:
    """generate_floor for each of ``seeds``."""
    return [generate_floor(s, family) for s in seeds]


def factory_floor(side: int, seed: int = 0) -> GeneratedFloor:
    """A factory-scale floor of ``side`` x ``side`` cells (>= 10): warehouse racks every
    other column between cross-aisles at the top, the middle and the bottom, robot2
    parked in an aisle beside a gap in its rack and yielding into it (a reaction of
    ``seed``'s strength), robot1 coming along that aisle from one side of robot2 to the
    other; written as generate_floor writes its floors."""
    if side < 10:
        raise ScenarioError("generate", "side", f"must be >= 10, got {side}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), side, 0xFAC7]))
    sh = np.zeros((side, side), dtype=bool)
    mid = side // 2
    for c in range(1, side - 1, 2):
        sh[1:side - 1, c] = True
        sh[mid, c] = False
    a = 2 * int(rng.integers(side // 4, side // 2 - 1))  # an aisle in the middle third
    r = int(rng.integers(3, mid))  # robot2 in the aisle's upper half
    sh[r, a + 1] = False  # the gap in the rack beside it
    lay = Layout(sh, (r, a), (r, a + 1), (r - 2, a), (r + 3, a))
    free = ~lay.shelves
    short = _distances(free, lay.start)[lay.goal]
    around = _distances(free, lay.start, blocked={lay.X})[lay.goal]
    strength = float(np.exp(rng.uniform(*np.log((3.0, 15.0)))))
    doc = _document(seed, lay, "factory", "yields", strength, 1.0, 0.1, 0.0, int(around))
    doc["name"] = f"factory-{side}-{seed}"
    text = (f"# factory floor {side}x{side} ({seed}): robot2 parks on cell "
            f"{doc['robot2']['goal']} and yields to robot1, {strength:.3g} logits;\n"
            f"# robot1's short way {int(short)} moves, around the chokepoint {int(around)}.\n"
            + _toml(doc))
    return GeneratedFloor(seed=int(seed), scenario=scenario_from_dict(doc, f"<factory {side}>"),
                          toml=text, family="factory", reaction="yields", strength=strength,
                          chokepoint=int(r * side + a), side=int(r * side + a + 1),
                          short_way=int(short), long_way=int(around))
