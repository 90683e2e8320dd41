"""Field specs: a parser on each dataclass field checks (and normalises) its value on
construction.  A parser takes (raw value, floor) and returns the value to store or raises
_Bad(problem); floor is the scenario's Floor section, or None while a section checks
itself alone (then cells are checked for type only; the Scenario checks them against
its floor)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field, fields
from typing import Any

from proactive.config.errors import CODE, ScenarioError

N_ACTIONS = 5
"""Actions per cell: Stay, North, South, East, West."""


class _Bad(Exception):
    """One value's problem; the caller adds file and key."""


Parser = Callable[[Any, Any], Any]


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


@dataclass(frozen=True)
class Patch:
    """Cells of the floor with their own friction (oil, wet): ``[[floor.patches]]``."""

    cells: tuple[int, ...]
    """The patch's cells (not shelves)."""
    friction: float
    """Coefficient of friction between a wheel and the patch, > 0."""
    label: str = "patch"
    """What it is, for plots and replays ("oil", "wet", ...)."""


_PATCH_KEYS = ("cells", "friction", "label")


def _patches(v, env):
    """[[floor.patches]]: an array of tables {cells, friction, label?} (or Patch objects);
    no cell in two patches."""
    if not _is_list(v):
        raise _Bad(f"must be an array of tables ([[floor.patches]]), got {_show(v)}")
    out, seen = [], {}
    for i, p in enumerate(v, start=1):
        if isinstance(p, Patch):
            p = {"cells": p.cells, "friction": p.friction, "label": p.label}
        if not isinstance(p, dict):
            raise _Bad(f"patch {i} must be a table with cells and friction, got {_show(p)}")
        unknown = [k for k in p if k not in _PATCH_KEYS]
        if unknown:
            raise _Bad(f"patch {i}: unknown key {unknown[0]!r} (keys: {', '.join(_PATCH_KEYS)})")
        for key in ("cells", "friction"):
            if key not in p:
                raise _Bad(f"patch {i}: missing {key}")
        parsed = {}
        for key, parse in (("cells", _cells(nonempty=True)), ("friction", _number(gt=0)),
                           ("label", _text)):
            try:
                parsed[key] = parse(p.get(key, "patch"), env)
            except _Bad as err:
                raise _Bad(f"patch {i}: {key} {err}") from None
        cells, friction, label = parsed["cells"], parsed["friction"], parsed["label"]
        for c in cells:
            if c in seen:
                raise _Bad(f"cell {c} is in patch {seen[c]} and patch {i}")
            seen[c] = i
        out.append(Patch(cells, float(friction), label))
    return tuple(out)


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


MAX_GRADE = 0.25
"""The steepest floor grade (rise over run, about 14 degrees) a scenario may set."""


def _slope(v, env):
    """Two grades (rise over run) towards East and North, each within +-MAX_GRADE."""
    out = _floats(2)(v, env)
    if any(abs(x) > MAX_GRADE for x in out):
        raise _Bad(f"must be two grades (rise over run) within +-{MAX_GRADE:g}, "
                   f"got {_show(v)}")
    return out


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


def _dotted(section: str, key: str) -> str:
    return f"{section}.{key}" if section else key
