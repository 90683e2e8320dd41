"""Field types: each scenario field's type and bounds as a pydantic (v2) annotation, and
the one-line problem of a value pydantic refuses.

Scalars are strict (no "3" for 3, no true for 1, no 5.0 for an integer); NumPy numbers
count, and integers are accepted for floats and stored as floats.  Every type carries an
:class:`Expect`, the words of its messages ("must be an integer >= 1, got float 1.5").
Cells are checked for type here and against the floor by the Scenario (the marker
:class:`OnFloor`), since a section alone does not know its floor.
"""

from __future__ import annotations

import numbers
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

import annotated_types as at
from pydantic import (
    AfterValidator,
    AllowInfNan,
    BeforeValidator,
    ConfigDict,
    Strict,
    ValidationError,
    model_validator,
)
from pydantic.dataclasses import dataclass as pydantic_dataclass
from pydantic_core import ArgsKwargs

from proactive.config.errors import CODE, ScenarioError, unknown_key

N_ACTIONS = 5
"""Actions per cell: Stay, North, South, East, West."""


@dataclass(frozen=True)
class Expect:
    """Annotation marker: what a field's value must be, for messages.  ``bounds`` alone
    is said when only the bounds are broken ("must be >= 1, got 0")."""

    what: str
    bounds: str = ""

    @property
    def text(self) -> str:
        return f"{self.what} {self.bounds}" if self.bounds else self.what


@dataclass(frozen=True)
class OnFloor:
    """Annotation marker: the field holds cells (or a word), checked against the floor."""


def _show(v: Any) -> str:
    """A short, one-line description of a raw value for messages."""
    kind = {bool: "boolean", int: "integer", float: "float", str: "string",
            list: "array", tuple: "array", dict: "table"}.get(type(v), type(v).__name__)
    if isinstance(v, bool):
        text = "true" if v else "false"
    elif isinstance(v, dict):
        return "a table"
    elif isinstance(v, tuple):
        text = repr(list(v))
    else:
        text = repr(v)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{kind} {text}"


def _integral(v: Any) -> Any:
    """NumPy (any Integral but bool) integers as int; anything else as it is."""
    return int(v) if isinstance(v, numbers.Integral) and not isinstance(v, bool) else v


def _real(v: Any) -> Any:
    """Real numbers (ints, NumPy floats; not bools) as float; anything else as it is."""
    return float(v) if isinstance(v, numbers.Real) and not isinstance(v, bool) else v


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


def _limits(gt=None, ge=None, lt=None, le=None) -> list:
    return [c for c, x in ((at.Gt, gt), (at.Ge, ge), (at.Lt, lt), (at.Le, le)) if x is not None
            for c in [c(x)]]


def integer(ge: int | None = None) -> Any:
    """An integer (>= ge)."""
    return Annotated[int, Strict(), *_limits(ge=ge), BeforeValidator(_integral),
                     Expect("an integer", _bounds(ge=ge))]


def number(gt=None, ge=None, lt=None, le=None) -> Any:
    """A finite real number within the bounds, stored as float."""
    return Annotated[float, Strict(), AllowInfNan(False), *_limits(gt, ge, lt, le),
                     BeforeValidator(_real), Expect("a finite number", _bounds(gt, ge, lt, le))]


Boolean = Annotated[bool, Strict(), Expect("true or false")]


def choice(*options: str) -> Any:
    """One of the words ``options``."""
    return Annotated[Literal[options], Expect(f"one of {' | '.join(options)}")]


def _no_controls(v: str) -> str:
    if not v.isprintable():
        raise ValueError(f"must be a string without control characters, got {_show(v)}")
    return v


Text = Annotated[str, Strict(), AfterValidator(_no_controls),
                 Expect("a string without control characters")]


def _folder_name(v: str) -> str:
    if not v.strip():
        raise ValueError(f"must be a non-empty string, got {_show(v)}")
    if v in (".", "..") or any(c in v for c in "/\\") or not v.isprintable():
        raise ValueError("must be usable as a folder name (no '/', '\\' or control "
                         f"characters), got {_show(v)}")
    return v


Name = Annotated[str, Strict(), AfterValidator(_folder_name), Expect("a non-empty string")]

_Int = Annotated[int, Strict(), BeforeValidator(_integral)]
Cell = Annotated[_Int, OnFloor(), Expect("a cell (an integer)")]


def _distinct(nonempty: bool) -> Callable[[tuple], tuple]:
    def check(v: tuple) -> tuple:
        if nonempty and not v:
            raise ValueError("must not be empty")
        seen: set[int] = set()
        for c in v:
            if c in seen:
                raise ValueError(f"cell {c} is listed twice")
            seen.add(c)
        return v
    return check


def _array(v: Any) -> Any:
    """An array: TOML gives lists, code may give tuples (a string is not an array)."""
    return tuple(v) if isinstance(v, (list, tuple)) else v


def cells(nonempty: bool = False) -> Any:
    """An array of distinct cells."""
    return Annotated[tuple[_Int, ...], BeforeValidator(_array), AfterValidator(_distinct(
        nonempty)), OnFloor(), Expect("an array of cells (integers)")]


def cell_or(word: str) -> Any:
    """A cell or the literal ``word``."""
    return Annotated[Union[Literal[word], _Int], OnFloor(),  # noqa: UP007
                     Expect(f'a cell (an integer) or "{word}"')]


def cells_or(word: str) -> Any:
    """A non-empty array of distinct cells or the literal ``word``."""
    return Annotated[Union[Literal[word], cells(nonempty=True)], OnFloor(),  # noqa: UP007
                     Expect(f'an array of cells or "{word}"')]


def integer_or(word: str, ge: int) -> Any:
    """An integer >= ge or the literal ``word``."""
    return Annotated[Union[Literal[word], integer(ge=ge)],  # noqa: UP007
                     Expect(f'an integer >= {ge} or "{word}"')]


def number_or(word: str, gt: float) -> Any:
    """A finite number > gt or the literal ``word``."""
    return Annotated[Union[Literal[word], number(gt=gt)],  # noqa: UP007
                     Expect(f'a number > {gt} or "{word}"')]


_Finite = number()


def floats(length: int) -> Any:
    """An array of ``length`` finite numbers."""
    return Annotated[tuple[_Finite, ...], BeforeValidator(_array), at.Len(length, length),
                     Expect(f"an array of {length} finite numbers")]


MAX_GRADE = 0.25
"""The steepest floor grade (rise over run, about 14 degrees) a scenario may set."""


def _within_grade(v: tuple[float, ...]) -> tuple[float, ...]:
    if any(abs(x) > MAX_GRADE for x in v):
        raise ValueError(f"must be two grades (rise over run) within +-{MAX_GRADE:g}, "
                         f"got {_show(v)}")
    return v


Slope = Annotated[floats(2), AfterValidator(_within_grade)]
"""Two grades (rise over run) towards East and North, each within +-MAX_GRADE."""


def _rows_of_weights(v: Any) -> Any:
    """An array of arrays of N_ACTIONS numbers flattened kernel-major; else as it is."""
    if isinstance(v, (list, tuple)) and v and all(
            isinstance(r, (list, tuple)) and len(r) == N_ACTIONS for r in v):
        return tuple(x for r in v for x in r)
    return _array(v)


Theta = Annotated[tuple[_Finite, ...], BeforeValidator(
    _rows_of_weights, json_schema_input_type=list[float] | list[list[float]]), Expect(
    f"an array of finite numbers or an array of arrays of {N_ACTIONS} numbers")]
"""A flat array of numbers, or an array of arrays of 5 numbers (one per kernel)."""

Widths = Annotated[Union[number(gt=0), Annotated[  # noqa: UP007
    tuple[number(gt=0), ...], BeforeValidator(_array), at.MinLen(1)]],
    Expect("a finite number > 0 or a non-empty array of numbers > 0")]
"""A number > 0, or an array of numbers > 0 (one per kernel; length checked later)."""

def _distinct_widths(v: tuple[float, ...]) -> tuple[float, ...]:
    if len(set(v)) != len(v):
        raise ValueError(f"must list each width once, got {_show(v)}")
    return v


ScaleMixture = Annotated[tuple[number(ge=0), ...], BeforeValidator(_array), at.MinLen(1),
                         AfterValidator(_distinct_widths),
                         Expect("a non-empty array of distinct numbers >= 0")]
"""The widths of a scale mixture's components, each >= 0 (0: a spike), each once."""

SharedWidths = Annotated[tuple[number(gt=0), ...], BeforeValidator(_array),
                         AfterValidator(_distinct_widths),
                         Expect("an array of distinct numbers > 0 (or [] for none)")]
"""The widths of the scale mixture's shared-strength components, each > 0, each once."""


def maybe(kind: Any) -> Any:
    """``kind`` or None (for defaults the Scenario fills in), with its markers."""
    markers = [m for m in typing.get_args(kind)[1:] if isinstance(m, (Expect, OnFloor))]
    return Annotated[kind | None, *markers]  # noqa: UP007


UNIT_OPEN = number(gt=0, lt=1)
POSITIVE = number(gt=0)
NONNEG = number(ge=0)
COUNT = integer(ge=1)

_BOUND_ERRORS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")


def problem(field_info: Any, errors: Sequence[dict], raw: Any) -> str:
    """The one-line problem of a field's value from pydantic's ``errors`` (all of them at
    this field): our own check's text where one of ours refused it, only the bounds where
    the value had the right type, else what the value must be and what it is."""
    kind = field_info.annotation
    classes = [a.__name__ for a in (kind, *typing.get_args(kind))
               if isinstance(a, type) and a is not type(None)]
    expect = next((m for m in field_info.metadata if isinstance(m, Expect)),
                  Expect(f"a {classes[0] if classes else 'value'}"))
    for err in errors:
        if err["type"] == "value_error":
            return str(err["ctx"]["error"])
    if len(errors) == 1 and len(errors[0]["loc"]) == 1 and errors[0]["type"] in _BOUND_ERRORS:
        v = errors[0]["input"]
        return f"must be {expect.bounds}, got {float(v)!r}" if isinstance(v, float) else \
            f"must be {expect.bounds}, got {v}"
    return f"must be {expect.text}, got {_show(raw)}"


def first_problem(cls: type, err: ValidationError, raw: dict) -> tuple[str, str]:
    """(field name, problem) of the first field pydantic refused in constructing ``cls``
    from keyword arguments ``raw``; unknown and missing keys as "unknown" / "missing"."""
    errors = err.errors(include_url=False)
    positional = [e for e in errors if e["type"] == "unexpected_positional_argument"]
    errors = positional or errors
    name = str(errors[0]["loc"][0])
    if errors[0]["type"] == "unexpected_keyword_argument":
        return name, "unknown"
    if errors[0]["type"] == "missing":
        return name, "missing"
    if errors[0]["type"] == "unexpected_positional_argument":
        return name, "positional"
    mine = [e for e in errors if e["loc"] and e["loc"][0] == name]
    return name, problem(cls.__pydantic_fields__[name], mine, raw.get(name))


def _dotted(section: str, key: str) -> str:
    return f"{section}.{key}" if section else key


CONFIG = ConfigDict(extra="forbid", use_attribute_docstrings=True)
"""The sections' pydantic config: unknown keys refused, field docs from the doc strings."""


def checked_dataclass(cls: type) -> type:
    """A frozen, keyword-only pydantic dataclass whose fields pydantic checks on
    construction (a section of a scenario, a patch, the scenario itself)."""
    return pydantic_dataclass(frozen=True, kw_only=True, config=CONFIG)(cls)


def keys(cls: type) -> tuple[str, ...]:
    """The scenario keys of a section class, in field (file and validation) order."""
    return tuple(n for n in cls.__pydantic_fields__ if n not in getattr(cls, "NOT_KEYS", ()))


@checked_dataclass
class _Section:
    """Base of the scenario's tables: a value pydantic refuses raises ScenarioError
    (``<code>: section.key: problem``) instead of pydantic's multi-line ValidationError.
    Cells are checked against the floor later, by the Scenario that holds the section."""

    SECTION = ""
    """The scenario table this section is ("floor", "robot2", ...)."""

    @model_validator(mode="wrap")
    @classmethod
    def _one_line(cls, data: Any, handler: Callable) -> Any:
        try:
            return handler(data)
        except ValidationError as err:
            if not err.errors()[0]["loc"]:
                raise  # not a table: the section holding this one says so, at its key
            raw = data.kwargs if isinstance(data, ArgsKwargs) else data
            name, text = first_problem(cls, err, raw if isinstance(raw, dict) else {})
            if text == "unknown":
                raise unknown_key(CODE, cls.SECTION, name, keys(cls)) from None
            if text == "positional":
                raise ScenarioError(CODE, cls.SECTION or "-", "takes keyword arguments only "
                                    f"({', '.join(keys(cls)[:2])}, ...)") from None
            if text == "missing":
                raise ScenarioError(CODE, _dotted(cls.SECTION, name), "missing (required)") \
                    from None
            raise ScenarioError(CODE, _dotted(cls.SECTION, name), text) from None
