"""Scenario files: TOML text -> validated, frozen dataclasses (docs/architecture.md §6).

This module is the only place that validates a scenario; code downstream trusts a
:class:`Scenario`.  Each section is a frozen pydantic (v2) dataclass: a field's type and
bounds are its annotation (``rows: COUNT``, ``slip: number(ge=0, le=1) = 0.2``), its doc
string is its description, and pydantic checks the value (TOML's, or a Python value from
code) when the section is constructed.  A section checks its own fields; the
:class:`Scenario` then checks every cell against the floor and the rules across fields,
in a fixed order.  So a scenario built in
code (``Scenario(floor=Floor(rows=3, cols=3), ...)``) is refused exactly where the same
values in a TOML file are.  Two defaults depend on the floor and are filled in by the
Scenario: ``robot2.goal`` = ``cols - 1`` (the north-east corner) and ``robot1.start`` =
``n - 1`` (the south-east corner).

Bad input raises :class:`ScenarioError`, whose text is one line
``"<file>: <section.key>: <problem>"``.

Cells are row-major with cell 0 the north-west corner; actions are ordered
``Stay, North, South, East, West`` everywhere.
"""

from proactive.config.docs import keys_markdown
from proactive.config.errors import CODE, ScenarioError
from proactive.config.files import apply_overrides, load_scenario, scenario_to_toml
from proactive.config.scenario import Scenario, resolve_kernels, scenario_from_dict
from proactive.config.schema import scenario_schema
from proactive.config.sections import (
    ALGORITHMS,
    BACKENDS,
    BONUSES,
    ESTIMATORS,
    EXPLORATIONS,
    LIKELIHOODS,
    N_ACTIONS,
    PLANNERS,
    POLICIES,
    PRIOR_WIDTHS,
    ROBOTS,
    SECTIONS,
    Floor,
    Inference,
    Loop,
    Patch,
    Physics,
    Robot1,
    Robot2,
)

__all__ = [
    "ALGORITHMS", "BACKENDS", "BONUSES", "CODE", "ESTIMATORS", "EXPLORATIONS", "Floor",
    "Inference", "LIKELIHOODS", "Loop", "N_ACTIONS", "PLANNERS", "POLICIES", "PRIOR_WIDTHS",
    "Patch", "Physics", "ROBOTS", "Robot1", "Robot2", "SECTIONS", "Scenario",
    "ScenarioError", "apply_overrides", "keys_markdown", "load_scenario", "resolve_kernels",
    "scenario_from_dict", "scenario_schema", "scenario_to_toml",
]
