"""Scenario files: TOML text -> validated, frozen dataclasses (DESIGN.md §6).

This module is the only place that validates a scenario; code downstream trusts a
:class:`Scenario`.  Each field holds its type, its doc string and its check in one place:
``_spec(parser, default)`` puts a parser on the field, which takes the raw value (TOML's,
or a Python value from code) and returns the value to store or raises.  A section checks
its own fields when it is constructed; the :class:`Scenario` then checks every cell
against the floor and the rules across fields, in a fixed order.  So a scenario built in
code (``Scenario(floor=Floor(rows=3, cols=3), ...)``) is refused exactly where the same
values in a TOML file are.  Two defaults depend on the floor and are filled in by the
Scenario: ``robot2.goal`` = ``cols - 1`` (the north-east corner) and ``robot1.start`` =
``n - 1`` (the south-east corner).

Bad input raises :class:`ScenarioError`, whose text is one line
``"<file>: <section.key>: <problem>"``.

Cells are row-major with cell 0 the north-west corner; actions are ordered
``Stay, North, South, East, West`` everywhere.
"""

from __future__ import annotations

import difflib
import math
import numbers
import os
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

N_ACTIONS = 5
"""Actions per cell: Stay, North, South, East, West."""

POLICIES = ("goal", "repulsive", "attracted", "stuck", "theta")
PLANNERS = ("em", "vi")
LIKELIHOODS = ("exact", "outcome")
ESTIMATORS = ("laplace", "pgpe")
ALGORITHMS = ("single", "update", "multi", "batch")
BACKENDS = ("discrete", "physics")
BONUSES = ("thesis", "info", "variance")
EXPLORATIONS = ("bonus", "thompson", "voi")
PRIOR_WIDTHS = ("fixed", "evidence")
SECTIONS = ("floor", "robot2", "robot1", "inference", "loop", "physics")
"""The scenario's tables, in file (and validation) order; only ``floor`` is required."""


class ScenarioError(Exception):
    """Bad user input.  ``str(err)`` is one line: ``"<file>: <key>: <problem>"``.

    ``key`` is the dotted key (``"inference.temperature"``), a section name, or ``"-"``
    when no key applies (unreadable file).  ``file`` is ``"overrides"`` for a malformed
    override (the CLI says ``--set``).
    """

    def __init__(self, file: str, key: str, problem: str):
        self.file = _one_line(str(file))
        self.key = _one_line(str(key))
        self.problem = _one_line(str(problem))
        super().__init__(f"{self.file}: {self.key}: {self.problem}")

    def __reduce__(self):  # keeps the exception picklable (sweep executors)
        return type(self), (self.file, self.key, self.problem)


# ----------------------------------------------------------------------------- parsers
# A parser takes (raw value, floor) and returns the value to store or raises _Bad(problem).
# floor is the scenario's Floor section, or None while a section checks itself alone (then
# cells are checked for type only; the Scenario checks them against its floor).


class _Bad(Exception):
    """One value's problem; the caller adds file and key."""


Parser = Callable[[Any, Any], Any]
CODE = "<code>"
"""The file named in messages about a scenario built in code."""


def _one_line(text: str) -> str:
    """text with any line breaks (\\n, \\r, U+2028, ...) turned into spaces."""
    lines = text.splitlines()
    return text if lines == [text] else " ".join(line.strip() for line in lines)


def _show(v: Any) -> str:
    """A short, one-line description of a raw value for messages."""
    kind = {bool: "boolean", int: "integer", float: "float", str: "string",
            list: "array", dict: "table"}.get(type(v), type(v).__name__)
    if isinstance(v, bool):
        text = "true" if v else "false"
    elif isinstance(v, dict):
        return "a table"
    else:
        text = repr(v)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{kind} {text}"


def _is_int(v: Any) -> bool:
    """An integer, not a boolean (NumPy integers count)."""
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    """A real number, not a boolean (NumPy numbers count)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _is_list(v: Any) -> bool:
    """An array: TOML gives lists, code may give tuples."""
    return isinstance(v, (list, tuple))


def _bounds(gt=None, ge=None, lt=None, le=None) -> str:
    lo = f"({gt}" if gt is not None else f"[{ge}" if ge is not None else None
    hi = f"{lt})" if lt is not None else f"{le}]" if le is not None else None
    if lo and hi:
        return f"in {lo}, {hi}"
    if lo:
        return f"> {gt}" if gt is not None else f">= {ge}"
    if hi:
        return f"< {lt}" if lt is not None else f"<= {le}"
    return ""


def _in_bounds(x, gt=None, ge=None, lt=None, le=None) -> bool:
    return ((gt is None or x > gt) and (ge is None or x >= ge)
            and (lt is None or x < lt) and (le is None or x <= le))


def _integer(ge: int | None = None) -> Parser:
    rng = _bounds(ge=ge)

    def parse(v, env):
        if not _is_int(v):
            raise _Bad(f"must be an integer{' ' * bool(rng)}{rng}, got {_show(v)}")
        if not _in_bounds(v, ge=ge):
            raise _Bad(f"must be {rng}, got {v}")
        return int(v)
    return parse


def _number(gt=None, ge=None, lt=None, le=None) -> Parser:
    rng = _bounds(gt, ge, lt, le)

    def parse(v, env):
        if not _is_num(v) or not math.isfinite(v):
            raise _Bad(f"must be a finite number{' ' * bool(rng)}{rng}, got {_show(v)}")
        if not _in_bounds(v, gt, ge, lt, le):
            raise _Bad(f"must be {rng}, got {float(v)!r}")
        return float(v)
    return parse


def _boolean(v, env):
    if not isinstance(v, bool):
        raise _Bad(f"must be true or false, got {_show(v)}")
    return v


def _choice(*options: str) -> Parser:
    def parse(v, env):
        if not isinstance(v, str) or v not in options:
            raise _Bad(f"must be one of {' | '.join(options)}, got {_show(v)}")
        return v
    return parse


def _name(v, env):
    if not isinstance(v, str) or not v.strip():
        raise _Bad(f"must be a non-empty string, got {_show(v)}")
    if v in (".", "..") or any(c in v for c in "/\\") or not v.isprintable():
        raise _Bad(f"must be usable as a folder name (no '/', '\\' or control characters), "
                   f"got {_show(v)}")
    return v


def _text(v, env):
    if not isinstance(v, str) or not v.isprintable():
        raise _Bad(f"must be a string without control characters, got {_show(v)}")
    return v


def _on_floor(c, floor) -> int:
    c = int(c)
    if floor is not None and not 0 <= c < floor.n:
        raise _Bad(f"cell {c} is off the floor (cells are 0..{floor.n - 1})")
    return c


def _cell(v, env):
    if not _is_int(v):
        raise _Bad(f"must be a cell (an integer), got {_show(v)}")
    return _on_floor(v, env)


def _cells(nonempty: bool = False) -> Parser:
    def parse(v, env):
        if not _is_list(v) or not all(_is_int(c) for c in v):
            raise _Bad(f"must be an array of cells (integers), got {_show(v)}")
        if nonempty and not v:
            raise _Bad("must not be empty")
        seen: set[int] = set()
        for c in v:
            _on_floor(c, env)
            if c in seen:
                raise _Bad(f"cell {c} is listed twice")
            seen.add(c)
        return tuple(int(c) for c in v)
    return parse


def _word_or(word: str, accepts: Callable[[Any], bool], parse: Parser, what: str) -> Parser:
    """The literal ``word``, or a value that ``accepts`` lets through to ``parse``."""
    def parsed(v, env):
        if v == word:
            return word
        if not accepts(v):
            raise _Bad(f'must be {what} or "{word}", got {_show(v)}')
        return parse(v, env)
    return parsed


def _cell_or(word: str) -> Parser:
    return _word_or(word, _is_int, _on_floor, "a cell (an integer)")


def _cells_or(word: str) -> Parser:
    return _word_or(word, _is_list, _cells(nonempty=True), "an array of cells")


def _number_or(word: str, gt: float) -> Parser:
    return _word_or(word, _is_num, _number(gt=gt), f"a number > {gt}")


def _finite_list(v: Any) -> bool:
    return _is_list(v) and all(_is_num(x) and math.isfinite(x) for x in v)


def _floats(length: int) -> Parser:
    def parse(v, env):
        if not _finite_list(v) or len(v) != length:
            raise _Bad(f"must be an array of {length} finite numbers, got {_show(v)}")
        return tuple(float(x) for x in v)
    return parse


def _theta(v, env):
    """A flat array of numbers, or an array of arrays of 5 numbers (one per kernel)."""
    if _finite_list(v):
        return tuple(float(x) for x in v)
    if _is_list(v) and all(_finite_list(r) and len(r) == N_ACTIONS for r in v):
        return tuple(float(x) for r in v for x in r)
    raise _Bad(f"must be an array of finite numbers or an array of arrays of {N_ACTIONS} "
               f"numbers, got {_show(v)}")


def _widths(v, env):
    """A number > 0, or an array of numbers > 0 (one per kernel; length checked later)."""
    if _is_num(v):
        return _POSITIVE(v, env)
    if not _finite_list(v) or not v or any(x <= 0 for x in v):
        raise _Bad(f"must be a number > 0 or a non-empty array of numbers > 0, got {_show(v)}")
    return tuple(float(x) for x in v)


_UNIT_OPEN = _number(gt=0, lt=1)
_POSITIVE = _number(gt=0)
_NONNEG = _number(ge=0)
_COUNT = _integer(ge=1)



def _spec(parse: Parser, default: Any = MISSING):
    """A dataclass field whose value ``parse`` checks (and normalises) on construction."""
    return field(default=default, metadata={"parse": parse})


class _Section:
    """Checks its fields on construction, each by the parser on its field.  Cells are
    checked against the floor later, by the Scenario that holds the section."""

    SECTION = ""
    """The scenario table this section is ("floor", "robot2", ...)."""

    def __post_init__(self) -> None:
        _check_fields(self, None)


def _check_fields(obj, floor, file: str = CODE) -> None:
    """Run each field's parser on its value and store what it returns; a field that is
    None by default may stay None.  A problem raises ScenarioError(file, section.key)."""
    for f in fields(obj):
        parse = f.metadata.get("parse")
        v = getattr(obj, f.name)
        if parse is None or (v is None and f.default is None):
            continue
        try:
            value = parse(v, floor)
        except _Bad as err:
            raise ScenarioError(file, _dotted(obj.SECTION, f.name), str(err)) from None
        object.__setattr__(obj, f.name, value)


# ----------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class Floor(_Section):
    """The factory floor: a rows x cols grid of cells, cell 0 north-west, row-major."""

    SECTION = "floor"

    rows: int = _spec(_COUNT)
    """Number of rows, north to south (>= 1; rows * cols >= 2). Required."""
    cols: int = _spec(_COUNT)
    """Number of columns, west to east (>= 1). Required."""
    obstacles: tuple[int, ...] = _spec(_cells(), ())
    """Hazard cells; they are sinks: a robot that enters one stays there forever."""
    shelves: tuple[int, ...] = _spec(_cells(), ())
    """Blocking cells: a move into one is a Stay; never occupied."""
    slip: float = _spec(_number(ge=0, le=1), 0.2)
    """Total perpendicular slip probability of a move, in [0, 1] (Table 2.1: 0.2)."""
    cell_size: float = _spec(_POSITIVE, 0.5)
    """Side of one cell in metres (physics backend), > 0."""

    @property
    def n(self) -> int:
        """Number of cells, rows * cols."""
        return self.rows * self.cols


@dataclass(frozen=True)
class Robot2(_Section):
    """The uncontrollable robot: its hidden policy is the ground truth for evaluation."""

    SECTION = "robot2"

    policy: str = _spec(_choice(*POLICIES), "goal")
    """Hidden policy: goal | repulsive | attracted | stuck | theta (DESIGN.md §4)."""
    goal: int | None = _spec(_cell, None)
    """robot2's goal cell; None (absent) is cols - 1, the north-east corner."""
    temperature: float = _spec(_NONNEG, 0.0)
    """Softmax temperature of the hidden policy, >= 0; 0 takes the argmax."""
    gamma: float = _spec(_UNIT_OPEN, 0.9)
    """Discount of robot2's own value iteration, in (0, 1)."""
    start: int | str = _spec(_cell_or("uniform"), "uniform")
    """Start cell of every trajectory, or "uniform" over all cells but shelves (hazards
    included, as in the thesis's Fig. 2.2)."""
    stuck_cells: tuple[int, ...] = _spec(_cells(), ())
    """Cells where robot2 Stays with probability 1 (policy "stuck", which needs them)."""
    kernels: str | tuple[int, ...] = _spec(_cells_or("all"), "all")
    """Centres of the fixed kernels of the theta/repulsive/attracted policies: "all" or cells."""
    sigma: float = _spec(_POSITIVE, 2.0)
    """Width of those kernels, > 0 (Table 3.1: 2.0)."""
    mobile_sigma: float = _spec(_POSITIVE, 1.0)
    """Width of the mobile kernel centred on robot1, > 0 (Table 3.1: 1.0)."""
    mobile_theta: tuple[float, ...] = _spec(_floats(N_ACTIONS), (0.0, -0.9, -0.9, -0.9, -0.9))
    """Mobile-kernel weights for Stay, North, South, East, West (Table 3.1); 5 numbers."""
    theta: tuple[float, ...] | None = _spec(_theta, None)
    """Policy "theta": K*5 weights, kernel-major (index l*5 + a), K = number of kernels."""


@dataclass(frozen=True)
class Robot1(_Section):
    """The controllable robot (two-robot scenarios only)."""

    SECTION = "robot1"

    start: int | str | None = _spec(_cell_or("uniform"), None)
    """Start cell, or "uniform" (with robot2's start, uniform over distinct cell pairs);
    None (absent) is n - 1, the south-east corner."""
    goal: int = _spec(_cell, 0)
    """Goal cell: reward 1 for Stay on it."""
    planner: str = _spec(_choice(*PLANNERS), "em")
    """Planner: em (Toussaint & Storkey) | vi (value iteration)."""
    gamma: float = _spec(_UNIT_OPEN, 0.9)
    """Discount, in (0, 1) (Table 3.2: 0.9)."""
    em_iterations: int = _spec(_COUNT, 100)
    """EM iterations Z, >= 1 (Table 3.2: 100)."""
    horizon: int = _spec(_COUNT, 15)
    """EM planning horizon H, >= 1 (Table 3.2: 15)."""
    em_tolerance: float = _spec(_NONNEG, 1e-3)
    """EM stops early once an iteration raises the reward likelihood by less than this
    fraction of it, >= 0 (0: always Z iterations, as the thesis; its scenarios set 0)."""


@dataclass(frozen=True)
class Inference(_Section):
    """How robot1 infers robot2's policy (Ch. 2 and 4)."""

    SECTION = "inference"

    kernels: str | tuple[int, ...] = _spec(_cells_or("all"), "all")
    """Centres of the fixed Gaussian kernels: "all" (every cell) or a list of cells."""
    sigma: float | tuple[float, ...] = _spec(_widths, 1.1)
    """Kernel width sigma_l, > 0 (Table 2.2: 1.1): one number for every kernel, or one per
    kernel listed in ``kernels`` (kernels of several sizes, App. A.2)."""
    mobile_kernel: bool = _spec(_boolean, False)
    """Add the mobile kernel centred on robot1's cell (§3.2.1); needs [robot1]."""
    mobile_sigma: float = _spec(_POSITIVE, 2.0)
    """Width of the mobile kernel, > 0."""
    temperature: float = _spec(_POSITIVE, 0.1)
    """Temperature kappa of the inferred policy (Eq. 2.4), > 0."""
    likelihood: str = _spec(_choice(*LIKELIHOODS), "exact")
    """exact (hidden action summed out) | outcome (the thesis's Eq. 2.10)."""
    estimator: str = _spec(_choice(*ESTIMATORS), "laplace")
    """laplace (MAP + curvature) | pgpe (the thesis's Sect. 2.3.1)."""
    samples: int = _spec(_COUNT, 5000)
    """PGPE samples m per iteration, >= 1."""
    step: float | str = _spec(_number_or("auto", gt=0), 1e-5)
    """PGPE step lambda, > 0, or "auto" (Eq. 4.4)."""
    step_scale: float = _spec(_POSITIVE, 10.0)
    """Gamma of Eq. 4.4 (used when step = "auto"), > 0."""
    momentum: float = _spec(_number(ge=0, lt=1), 0.0)
    """PGPE momentum eta, in [0, 1)."""
    mu0: float = _spec(_number(), 0.0)
    """Prior / initial parameter mean."""
    nu0: float = _spec(_POSITIVE, 1.0)
    """Prior / initial parameter standard deviation, > 0."""
    mobile_nu0: float = _spec(_NONNEG, 0.0)
    """Prior width of the mobile kernel's weights (robot2's reaction to robot1), >= 0;
    0 uses nu0.  Passive data says nothing about them until robot1 comes close to robot2,
    so this width is how strongly robot1 believes, before it has looked, that robot2 may
    react: a design choice of the active loop (see EXPERIMENTS.md)."""
    prior_width: str = _spec(_choice(*PRIOR_WIDTHS), "fixed")
    """fixed (the prior is N(mu0, nu0^2), the thesis's) | evidence (laplace: the width of
    the fixed kernels' weights is re-estimated from the data at every fit by empirical
    Bayes, starting from nu0; the mobile kernel's keeps mobile_nu0)."""
    nu_min: float = _spec(_NONNEG, 0.2)
    """Lower bound on parameter standard deviations (Eq. 2.12), >= 0."""
    history: int = _spec(_COUNT, 60)
    """Moving-average buffer Lambda of HIST(L), >= 1."""
    tolerance: float = _spec(_NONNEG, 0.001)
    """Termination when the change of HIST(L) is below zeta, >= 0."""
    min_iterations: int = _spec(_COUNT, 120)
    """Iterations before termination may trigger, >= 1."""
    max_iterations: int = _spec(_COUNT, 5000)
    """Hard cap on iterations, >= min_iterations."""
    known_threshold: float = _spec(_NONNEG, 0.4)
    """vartheta of Eq. 4.2: a parameter is unknown when nu_w > vartheta, >= 0."""
    prior_start: bool = _spec(_boolean, True)
    """laplace + exact: also start Newton from the prior mean (theta = mu0), besides the
    outcome fit and the last posterior, and keep the best posterior of all starts (false:
    faster, but on ch2 and ch4-multi it ends in worse modes; see EXPERIMENTS.md)."""


@dataclass(frozen=True)
class Loop(_Section):
    """The closed loop around inference (Alg. 1, 3, 4, or one batch of data)."""

    SECTION = "loop"

    algorithm: str = _spec(_choice(*ALGORITHMS), "batch")
    """single (Alg. 1) | update (Alg. 3) | multi (Alg. 4, needs [robot1]) | batch (one data set)."""
    batches: int = _spec(_COUNT, 1)
    """Number of batches B, >= 1."""
    trajectories: int = _spec(_COUNT, 5000)
    """Trajectories per batch, >= 1."""
    length: int = _spec(_COUNT, 10)
    """Steps per trajectory tau, >= 1."""
    active: bool = _spec(_boolean, True)
    """Exploration (multi: loop.exploration) or uncertainty-driven starts (single, update);
    false is the passive arm."""
    exploration: str = _spec(_choice(*EXPLORATIONS), "voi")
    """How the active multi-robot arm explores: bonus (plan with a reward bonus, of kind
    loop.bonus) | thompson (plan against robot2's policy at a draw from the posterior) |
    voi (value of information: a few trajectories probe robot2 only while what they could
    reveal may change robot1's plan and is worth more than it costs; planner/exploration.py)."""
    hypotheses: int = _spec(_COUNT, 8)
    """voi: posterior draws K that the value of information is computed over, >= 1."""
    probes: int = _spec(_integer(ge=0), 1)
    """voi: trajectories of a batch that follow the probe plan when the batch explores
    (the rest follow the exploit plan), >= 0; 0: the whole batch probes."""
    voi_tolerance: float = _spec(_NONNEG, 0.1)
    """voi: explore only while the expected value of perfect information, summed over the
    batches left, exceeds this fraction of one batch's exploit value, >= 0."""
    bonus: str = _spec(_choice(*BONUSES), "variance")
    """Bonus of the active multi-robot arm: thesis (Eq. 4.5, Omega over unknown
    parameters) | info (expected information gain about theta from robot2's next move) |
    variance (expected reduction of the policy's posterior variance summed over states)."""
    bonus_weight: float = _spec(_NONNEG, 1.0)
    """epsilon of Eq. 4.5, >= 0."""
    backend: str = _spec(_choice(*BACKENDS), "discrete")
    """discrete (sampled T) | physics (MuJoCo)."""
    trials: int = _spec(_COUNT, 1)
    """Independent trials (sweeps), >= 1."""


@dataclass(frozen=True)
class Physics(_Section):
    """The MuJoCo backend (loop.backend = "physics" and ``calibrate``); see sim/physics.py."""

    SECTION = "physics"

    move_time: float = _spec(_POSITIVE, 1.0)
    """Seconds one grid move takes (departure, drive, settling), > 0."""
    timestep: float = _spec(_POSITIVE, 0.005)
    """Physics step in seconds, > 0 and at most move_time / 20."""
    frame_rate: float = _spec(_POSITIVE, 20.0)
    """Rate (Hz) at which robot poses are recorded for replays, > 0 and at most 1 / timestep."""
    max_force: float = _spec(_POSITIVE, 100.0)
    """Force limit (N) of each drive axis of a robot, > 0."""
    disturbance: float = _spec(_NONNEG, 1.0)
    """Scale of the slip shove, >= 0: 1 is the shove sized to carry a robot into the
    perpendicular neighbour cell (it happens with probability floor.slip); 0 turns slips off."""
    noise: float = _spec(_NONNEG, 0.05)
    """Standard deviation of the small random force on every robot, as a fraction of
    max_force, >= 0."""
    calibration_samples: int = _spec(_COUNT, 800)
    """Physics moves per (cell class, action) when calibrating T, >= 1 (800 gives +-0.03 on
    interior rates at 95%)."""
    threads: int = _spec(_integer(ge=0), 0)
    """Simulation threads (one MjData each), >= 0; 0 uses one per CPU core."""
    cache: str = _spec(_text, "~/.cache/proactive/calibration")
    """Folder of cached calibrations (keyed by a hash of floor and physics); "" disables."""
    robot_xml: str = _spec(_text, "")
    """The robot MJCF (a path; relative paths start at the working directory); "" is the
    bundled models/robot.xml."""


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One fully resolved scenario; constructing one validates it (ScenarioError)."""

    SECTION = ""

    name: str = _spec(_name, "scenario")
    """Run-folder prefix; when loaded and absent, the file's stem."""
    seed: int = _spec(_integer(ge=0), 0)
    """Root seed of every random stream, >= 0."""
    floor: Floor
    """The floor."""
    robot2: Robot2 = Robot2()
    """The uncontrollable robot."""
    robot1: Robot1 | None = None
    """The controllable robot; None in single-robot scenarios."""
    inference: Inference = Inference()
    """Inference settings."""
    loop: Loop = Loop()
    """Loop settings."""
    physics: Physics = Physics()
    """Physics backend settings."""
    source: str = field(default="", compare=False)
    """The path the scenario was read from ("" for a dict); not part of equality."""

    def __post_init__(self) -> None:
        file = self.source or CODE
        for section, cls in _SECTION_TYPES.items():
            obj = getattr(self, section)
            if not isinstance(obj, cls) and not (obj is None and section == "robot1"):
                raise ScenarioError(file, section, f"must be a {cls.__name__}, got "
                                    f"{type(obj).__name__}")
        f = self.floor
        filled = set()
        if self.robot2.goal is None:
            object.__setattr__(self, "robot2", replace(self.robot2, goal=f.cols - 1))
            filled.add("robot2.goal")
        if self.robot1 is not None and self.robot1.start is None:
            object.__setattr__(self, "robot1", replace(self.robot1, start=f.n - 1))
            filled.add("robot1.start")
        _check_fields(self, f, file)
        for section in SECTIONS:
            obj = getattr(self, section)
            if obj is not None:
                _check_fields(obj, f, file)
        _cross_checks(self, file, filled)


def resolve_kernels(kernels: str | Sequence[int], n: int) -> tuple[int, ...]:
    """Kernel centre cells: every cell for "all", else the given cells."""
    return tuple(range(n)) if kernels == "all" else tuple(kernels)


_SECTION_TYPES: dict[str, type] = {
    "floor": Floor, "robot2": Robot2, "robot1": Robot1, "inference": Inference, "loop": Loop,
    "physics": Physics,
}

_SPECS: dict[type, dict[str, Parser]] = {
    cls: {f.name: f.metadata["parse"] for f in fields(cls) if "parse" in f.metadata}
    for cls in (Scenario, *_SECTION_TYPES.values())
}
"""Per dataclass: its keys, in field (and validation) order, and their parsers."""


# ----------------------------------------------------------------------------- validation


def _dotted(section: str, key: str) -> str:
    return f"{section}.{key}" if section else key


def _unknown(file: str, section: str, key: Any, known: Sequence[str]) -> ScenarioError:
    close = difflib.get_close_matches(str(key), known, n=1)
    hint = f" (did you mean {_dotted(section, close[0])}?)" if close else ""
    return ScenarioError(file, _dotted(section, str(key)), f"unknown key{hint}")


def _table(file: str, key: str, v: Any) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        what = "a scenario must be a table" if key == "-" else f"must be a table [{key}]"
        raise ScenarioError(file, key, f"{what}, got {_show(v)}")
    return v


def _section(cls: type, section: str, raw: Mapping[str, Any], file: str):
    """The section ``cls`` of a scenario table: unknown and missing keys, then the fields'
    own checks (as ScenarioError naming ``file``)."""
    known = list(_SPECS[cls])
    for key in raw:
        if key not in known:
            raise _unknown(file, section, key, known)
    for f in fields(cls):
        if f.default is MISSING and f.name not in raw:
            raise ScenarioError(file, _dotted(section, f.name), "missing (required)")
    try:
        return cls(**raw)
    except ScenarioError as err:
        raise ScenarioError(file, err.key, err.problem) from None


def _free(file: str, key: str, cell: int, floor: Floor, filled: set[str]) -> None:
    what = ("an obstacle (a sink)" if cell in floor.obstacles
            else "a shelf" if cell in floor.shelves else None)
    if what:
        default = f" ({key} is not set; {cell} is its default)" if key in filled else ""
        raise ScenarioError(file, key, f"cell {cell} is {what}; pick a free cell{default}")


def _cross_checks(s: Scenario, file: str, filled: set[str]) -> None:
    """Rules across fields, in a fixed order (after every field passed on its own)."""
    f, r2, r1, inf, loop = s.floor, s.robot2, s.robot1, s.inference, s.loop
    if f.n < 2:
        raise ScenarioError(file, "floor.cols", f"the floor needs at least 2 cells, "
                            f"got {f.rows}x{f.cols}")
    both = sorted(set(f.obstacles) & set(f.shelves))
    if both:
        raise ScenarioError(file, "floor.shelves", f"cell {both[0]} is also an obstacle")
    if len(f.obstacles) + len(f.shelves) >= f.n:
        raise ScenarioError(file, "floor.obstacles", "every cell is an obstacle or a shelf; "
                            "at least one must be free")
    _free(file, "robot2.goal", r2.goal, f, filled)
    if isinstance(r2.start, int):
        _free(file, "robot2.start", r2.start, f, filled)
    for c in r2.stuck_cells:
        if c in f.shelves:
            raise ScenarioError(file, "robot2.stuck_cells", f"cell {c} is a shelf")
    if r2.policy == "stuck" and not r2.stuck_cells:
        raise ScenarioError(file, "robot2.stuck_cells", 'must not be empty for policy "stuck"')
    k2 = f.n if r2.kernels == "all" else len(r2.kernels)
    if r2.policy == "theta" and r2.theta is None:
        raise ScenarioError(file, "robot2.theta", f'missing: policy "theta" needs {k2}*5 = '
                            f"{k2 * N_ACTIONS} weights ({k2} robot2 kernels x 5 actions)")
    if r2.theta is not None and len(r2.theta) != k2 * N_ACTIONS:
        raise ScenarioError(file, "robot2.theta", f"must have {k2}*5 = {k2 * N_ACTIONS} weights "
                            f"({k2} robot2 kernels x 5 actions), got {len(r2.theta)}")
    if r2.policy in ("repulsive", "attracted") and r1 is None:
        raise ScenarioError(file, "robot2.policy", f'policy "{r2.policy}" reacts to robot1 and '
                            "needs a [robot1] section")
    if r1 is not None:
        if isinstance(r1.start, int):
            _free(file, "robot1.start", r1.start, f, filled)
        _free(file, "robot1.goal", r1.goal, f, filled)
        if isinstance(r1.start, int) and r1.start == r2.start:
            raise ScenarioError(file, "robot1.start", f"cell {r1.start} is robot2's start "
                                "(robot1 starts on robot2's cell)")
    k_inf = f.n if inf.kernels == "all" else len(inf.kernels)
    if isinstance(inf.sigma, tuple) and len(inf.sigma) != k_inf:
        raise ScenarioError(file, "inference.sigma", f"must have one width per kernel "
                            f"({k_inf}), got {len(inf.sigma)}")
    if inf.mobile_kernel and r1 is None:
        raise ScenarioError(file, "inference.mobile_kernel", "true needs a [robot1] section "
                            "(the mobile kernel is centred on robot1)")
    if inf.max_iterations < inf.min_iterations:
        raise ScenarioError(file, "inference.max_iterations", f"must be >= min_iterations "
                            f"({inf.min_iterations}), got {inf.max_iterations}")
    if loop.algorithm == "multi" and r1 is None:
        raise ScenarioError(file, "loop.algorithm", '"multi" needs a [robot1] section')
    ph = s.physics
    if ph.timestep > ph.move_time / 20:
        raise ScenarioError(file, "physics.timestep", f"must be at most move_time / 20 = "
                            f"{ph.move_time / 20!r} (a move needs 20 steps), got {ph.timestep!r}")
    if ph.frame_rate * ph.timestep > 1:
        raise ScenarioError(file, "physics.frame_rate", f"must be at most 1 / timestep = "
                            f"{1 / ph.timestep!r} Hz (one frame per physics step), "
                            f"got {ph.frame_rate!r}")


def scenario_from_dict(raw: Mapping[str, Any], file: str = "<dict>") -> Scenario:
    """Validate a parsed scenario (as tomllib returns it) and fill in the defaults.

    ``file`` names the source in messages; unless it looks like ``"<...>"`` it is also
    the scenario's ``source`` and its stem the default ``name``.
    """
    file = str(file)
    is_path = not (file.startswith("<") and file.endswith(">"))
    raw = _table(file, "-", raw)
    for key in raw:
        if key not in _SPECS[Scenario] and key not in _SECTION_TYPES:
            raise _unknown(file, "", key, [*_SPECS[Scenario], *SECTIONS])
    if "floor" not in raw:
        raise ScenarioError(file, "floor", "missing required section [floor] (rows and cols)")
    values: dict[str, Any] = {"name": Path(file).stem if is_path else "scenario"}
    values |= {k: v for k, v in raw.items() if k in _SPECS[Scenario]}
    for section, cls in _SECTION_TYPES.items():
        if section in raw or section != "robot1":  # [robot1] is the one optional section
            table = _table(file, section, raw.get(section, {}))
            values[section] = _section(cls, section, table, file)
    try:
        return Scenario(**values, source=file if is_path else "")
    except ScenarioError as err:
        raise ScenarioError(file, err.key, err.problem) from None


# ----------------------------------------------------------------------------- files and --set


def _toml_error_key(text: str, err: tomllib.TOMLDecodeError) -> str:
    """Best-effort dotted key of the line a TOML syntax error points at, else "-"."""
    m = re.search(r"at line (\d+)", str(err))
    if not m:
        return "-"
    lines = text.splitlines()[: int(m.group(1))]
    key = re.match(r"\s*([A-Za-z0-9_-]+)\s*=", lines[-1]) if lines else None
    if not key:
        return "-"
    headers = [h.group(1) for line in lines[:-1]
               if (h := re.match(r"\s*\[\s*([A-Za-z0-9_-]+)\s*\]", line))]
    return _dotted(headers[-1] if headers else "", key.group(1))


def _override_value(text: str) -> Any:
    """A --set value: a TOML value if it parses as one, else the plain string."""
    try:
        doc = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text
    return doc["v"] if list(doc) == ["v"] else text


def _override_items(overrides: Mapping[str, Any] | Sequence[str]) -> list[tuple[str, Any]]:
    """(dotted key, value) pairs: a mapping's values as they are; each "section.key=value"
    string's value parsed as TOML (a bare word stays a string)."""
    if isinstance(overrides, Mapping):
        return [(str(k).strip(), v) for k, v in overrides.items()]
    items = []
    for item in [overrides] if isinstance(overrides, str) else overrides:
        key, eq, text = str(item).partition("=")
        key = key.strip()
        if not eq or not key:
            raise ScenarioError("overrides", key or "-",
                                f"expected section.key=value, got {item!r}")
        items.append((key, _override_value(text.strip())))
    return items


def apply_overrides(raw: Mapping[str, Any], overrides: Mapping[str, Any] | Sequence[str],
                    file: str = "<dict>") -> dict:
    """A copy of raw with each override applied in order: "section.key=value" strings (or
    "name=x", "seed=3"), as ``--set`` takes them, or a mapping {"section.key": value}.

    A malformed override raises ScenarioError with file "overrides"; the values themselves
    are validated later, with the rest of the scenario.
    """
    out = {k: dict(v) if isinstance(v, Mapping) else v for k, v in raw.items()}
    for key, value in _override_items(overrides):
        parts = key.split(".")
        if len(parts) == 1:
            if key in SECTIONS:
                raise ScenarioError("overrides", key, f"is a section; set one of its keys, "
                                    f"e.g. {key}.{next(iter(_SPECS[_SECTION_TYPES[key]]))}=...")
            if key not in _SPECS[Scenario]:
                raise ScenarioError("overrides", key, "unknown top-level key (top-level keys: "
                                    f"{', '.join(_SPECS[Scenario])})")
            out[key] = value
            continue
        section, name = parts[0], ".".join(parts[1:])
        if section not in _SECTION_TYPES:
            raise ScenarioError("overrides", key, f"unknown section {section!r} "
                                f"(sections: {', '.join(SECTIONS)})")
        if len(parts) > 2 or name not in _SPECS[_SECTION_TYPES[section]]:
            raise _unknown("overrides", section, name, list(_SPECS[_SECTION_TYPES[section]]))
        table = out.setdefault(section, {})
        _table(file, section, table)  # the file's [section] may not be a table
        table[name] = value
    return out


def load_scenario(path: str | os.PathLike, overrides: Mapping[str, Any] | Sequence[str] = (),
                  seed: int | None = None) -> Scenario:
    """Read a scenario file, apply --set overrides and --seed, validate, fill defaults."""
    file = os.fsdecode(path)
    try:
        data = Path(file).read_bytes()
    except OSError as err:
        raise ScenarioError(file, "-", f"cannot read the file: {err.strerror or err}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(file, "-", "not a TOML file (not UTF-8 text)") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(file, _toml_error_key(text, err), f"invalid TOML: {err}") from None
    raw = apply_overrides(raw, overrides, file)
    if seed is not None:
        raw["seed"] = seed
    return scenario_from_dict(raw, file)


def _toml_char(c: str) -> str:
    """One character of a TOML basic string, escaped where TOML requires it."""
    if c in '"\\':
        return "\\" + c
    if c.isprintable():
        return c
    return f"\\u{ord(c):04X}" if ord(c) < 0x10000 else f"\\U{ord(c):08X}"


def _toml_value(v: Any) -> str:
    """One value (bool, int, float, str, or a sequence of them) as TOML."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)  # shortest round-tripping form: 1e-05, 0.1, -0.9
    if isinstance(v, str):
        return '"' + "".join(_toml_char(c) for c in v) + '"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def scenario_to_toml(s: Scenario) -> str:
    """The fully resolved scenario (every key, defaults filled) as TOML text.

    Reading it back (load_scenario / scenario_from_dict) gives an equal Scenario.
    None values (no [robot1], no robot2.theta) are left out; ``source`` is not written.
    """
    out = [f"name = {_toml_value(s.name)}", f"seed = {_toml_value(s.seed)}"]
    for section in SECTIONS:
        obj = getattr(s, section)
        if obj is None:
            continue
        out += ["", f"[{section}]"]
        for key in _SPECS[type(obj)]:
            v = getattr(obj, key)
            if v is None:
                continue
            if section == "robot2" and key == "theta":  # one row of 5 weights per kernel
                rows = [v[i:i + N_ACTIONS] for i in range(0, len(v), N_ACTIONS)]
                out.append("theta = [\n" + "".join(f"  {_toml_value(r)},\n" for r in rows) + "]")
            else:
                out.append(f"{key} = {_toml_value(v)}")
    return "\n".join(out) + "\n"


_SPECIAL_DEFAULTS = {("floor", "rows"): "required", ("floor", "cols"): "required",
                     ("robot2", "goal"): "cols - 1", ("robot1", "start"): "rows * cols - 1",
                     ("robot2", "theta"): "—", ("", "name"): "file name"}


def _field_docs(cls: type) -> dict[str, str]:
    """The doc string under each field of a dataclass, read from its source, one line."""
    import ast
    import inspect
    import textwrap

    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, nxt in zip(body, body[1:], strict=False):
        if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(
                getattr(nxt, "value", None), ast.Constant) and isinstance(nxt.value.value, str):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def keys_markdown() -> str:
    """The scenario keys as the README's tables (one per section): key, default, meaning,
    from the dataclasses' fields and doc strings (the one place they are written)."""
    out = []
    for section, cls in [("", Scenario), *_SECTION_TYPES.items()]:
        title = {"": "top level", "robot1": "[robot1] (two-robot scenarios only)"}.get(
            section, f"[{section}]")
        out += [title, "", "| key | default | meaning |", "|---|---|---|"]
        docs = _field_docs(cls)
        for key in _SPECS[cls]:
            f = next(x for x in fields(cls) if x.name == key)
            default = _SPECIAL_DEFAULTS.get((section, key))
            if default is None:
                default = f"`{_toml_value(f.default)}`"
            doc = docs.get(key, "").replace(" | ", " / ")
            out.append(f"| `{key}` | {default} | {doc} |")
        out.append("")
    return "\n".join(out)
