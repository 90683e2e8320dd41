"""The Scenario: its sections checked against the floor and against each other, in a fixed
order; built from a dict (a parsed TOML file) with one-line errors and "did you mean" hints."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import field, replace
from pathlib import Path
from typing import Any

from proactive.config.errors import CODE, ScenarioError, unknown_key
from proactive.config.fields import (
    Name,
    OnFloor,
    _dotted,
    _Section,
    _show,
    checked_dataclass,
    integer,
    keys,
)
from proactive.config.reach import default_em_iterations, default_horizon, farthest_start
from proactive.config.sections import (
    _SECTION_TYPES,
    N_ACTIONS,
    SECTIONS,
    Floor,
    Inference,
    Loop,
    Patch,
    Physics,
    Robot1,
    Robot2,
)
from proactive.sim.timing import (
    MAX_ACCELERATION,
    ON_WHEELS,
    WHEELED_MAX_TIMESTEP,
    least_move_time,
    with_robot_timing,
)


@checked_dataclass
class Scenario(_Section):
    """One fully resolved scenario; constructing one validates it (ScenarioError)."""

    NOT_KEYS = (*SECTIONS, "source")
    """Fields that are not top-level keys: the sections (tables) and ``source``."""

    name: Name = "scenario"
    """Run-folder prefix; when loaded and absent, the file's stem."""
    seed: integer(ge=0) = 0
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
        f = self.floor
        filled = set()
        if self.robot2.goal is None:
            object.__setattr__(self, "robot2", replace(self.robot2, goal=f.cols - 1))
            filled.add("robot2.goal")
        if self.robot1 is not None and self.robot1.start is None:
            object.__setattr__(self, "robot1", replace(self.robot1, start=f.n - 1))
            filled.add("robot1.start")
        if self.inference.mobile_kernel is None:
            object.__setattr__(self, "inference", replace(
                self.inference, mobile_kernel=self.robot1 is not None))
        if self.robot1 is not None:
            object.__setattr__(self, "robot1", _em_defaults(self.robot1, f))
        object.__setattr__(self, "physics", with_robot_timing(self.physics, f.cell_size))
        for name in SECTIONS:
            obj = getattr(self, name)
            if obj is not None:
                _on_floor(obj, f, file)
        _cross_checks(self, file, filled)


def _em_defaults(r1: Robot1, floor: Floor) -> Robot1:
    """robot1 with its EM horizon and iterations filled in where absent (from the floor:
    app/config/reach.py); cells are not checked yet, so a start or goal off the
    floor gets the least horizon and is refused later."""
    if r1.horizon is None:
        way = None
        if 0 <= r1.goal < floor.n and (r1.start == "uniform" or 0 <= r1.start < floor.n):
            way = farthest_start(floor, r1.start, r1.goal)
        r1 = replace(r1, horizon=default_horizon(way[0] if way else 0, floor.slip))
    if r1.em_iterations is None:
        r1 = replace(r1, em_iterations=default_em_iterations(r1.horizon))
    return r1


def resolve_kernels(kernels: str | Sequence[int], n: int) -> tuple[int, ...]:
    """Kernel centre cells: every cell for "all", else the given cells."""
    return tuple(range(n)) if kernels == "all" else tuple(kernels)


def _on_floor(obj: _Section, floor: Floor, file: str) -> None:
    """Every cell of a section's cell fields (those marked OnFloor) is on the floor."""
    def check(key: str, c: int, where: str = "") -> None:
        if not 0 <= c < floor.n:
            raise ScenarioError(file, key, f"{where}cell {c} is off the floor "
                                f"(cells are 0..{floor.n - 1})")

    for name, info in type(obj).__pydantic_fields__.items():
        if not any(isinstance(m, OnFloor) for m in info.metadata):
            continue
        key, v = _dotted(obj.SECTION, name), getattr(obj, name)
        for i, item in enumerate(v if isinstance(v, tuple) else (v,), start=1):
            if isinstance(item, Patch):
                for c in item.cells:
                    check(key, c, f"patch {i}: cells: ")
            elif isinstance(item, int):
                check(key, item)


def _table(file: str, key: str, v: Any) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        what = "a scenario must be a table" if key == "-" else f"must be a table [{key}]"
        raise ScenarioError(file, key, f"{what}, got {_show(v)}")
    return v


def _section(cls: type, section: str, raw: Mapping[str, Any], file: str):
    """The section ``cls`` of a scenario table: unknown and missing keys, then the fields'
    own checks (as ScenarioError naming ``file``)."""
    known = keys(cls)
    for key in raw:
        if key not in known:
            raise unknown_key(file, section, key, known)
    for name, info in cls.__pydantic_fields__.items():
        if info.is_required() and name not in raw:
            raise ScenarioError(file, _dotted(section, name), "missing (required)")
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
    for p in f.patches:
        shelf = sorted(set(p.cells) & set(f.shelves))
        if shelf:
            raise ScenarioError(file, "floor.patches", f"cell {shelf[0]} of patch "
                                f"{p.label!r} is a shelf")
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
    if r2.policy in ("repulsive", "attracted", "reactive") and r1 is None:
        raise ScenarioError(file, "robot2.policy", f'policy "{r2.policy}" reacts to robot1 and '
                            "needs a [robot1] section")
    if r1 is not None:
        if isinstance(r1.start, int):
            _free(file, "robot1.start", r1.start, f, filled)
        _free(file, "robot1.goal", r1.goal, f, filled)
        if isinstance(r1.start, int) and r1.start == r2.start:
            raise ScenarioError(file, "robot1.start", f"cell {r1.start} is robot2's start "
                                "(robot1 starts on robot2's cell)")
        way = farthest_start(f, r1.start, r1.goal)
        if r1.planner == "em" and way is not None and r1.horizon <= way[0]:
            moves, cell = way
            raise ScenarioError(file, "robot1.horizon", f"must be at least {moves + 1} "
                                f"(robot1's {moves} moves from cell {cell} to its goal "
                                f"{r1.goal}, and the Stay there: EM sees no reward beyond "
                                f"its horizon), got {r1.horizon}")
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
    if ph.robot in ON_WHEELS:
        if ph.timestep > WHEELED_MAX_TIMESTEP:
            raise ScenarioError(file, "physics.timestep", f"the {ph.robot} robot needs at "
                                f"most {WHEELED_MAX_TIMESTEP:g} s (coarser, its outcome "
                                "rates on a slippery patch drift further from a fine step's: "
                                "0.056 at 10 ms; experiments/wheeled_floor.py), "
                                f"got {ph.timestep!r}")
        need = least_move_time(ph.robot, f.cell_size)
        if ph.move_time < need:
            raise ScenarioError(file, "physics.move_time", f"the {ph.robot} robot needs at "
                                f"least {need:.3g} s per move on cells of {f.cell_size:g} m "
                                f"(its wheels' peak acceleration is at most "
                                f"{MAX_ACCELERATION:g} m/s^2), got {ph.move_time!r}")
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
        if key not in keys(Scenario) and key not in _SECTION_TYPES:
            raise unknown_key(file, "", key, [*keys(Scenario), *SECTIONS])
    if "floor" not in raw:
        raise ScenarioError(file, "floor", "missing required section [floor] (rows and cols)")
    values: dict[str, Any] = {"name": Path(file).stem if is_path else "scenario"}
    values |= {k: v for k, v in raw.items() if k in keys(Scenario)}
    for section, cls in _SECTION_TYPES.items():
        if section in raw or section != "robot1":  # [robot1] is the one optional section
            table = _table(file, section, raw.get(section, {}))
            values[section] = _section(cls, section, table, file)
    try:
        return Scenario(**values, source=file if is_path else "")
    except ScenarioError as err:
        raise ScenarioError(file, err.key, err.problem) from None
