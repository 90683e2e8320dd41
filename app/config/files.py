"""Scenario files and overrides (TOML text in, TOML text out)."""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import tomli_w

from proactive.config.errors import ScenarioError, unknown_key
from proactive.config.fields import _dotted, keys
from proactive.config.scenario import Scenario, _table, scenario_from_dict
from proactive.config.sections import _SECTION_TYPES, N_ACTIONS, SECTIONS, Patch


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
                                    f"e.g. {key}.{keys(_SECTION_TYPES[key])[0]}=...")
            if key not in keys(Scenario):
                raise ScenarioError("overrides", key, "unknown top-level key (top-level keys: "
                                    f"{', '.join(keys(Scenario))})")
            out[key] = value
            continue
        section, name = parts[0], ".".join(parts[1:])
        if section not in _SECTION_TYPES:
            raise ScenarioError("overrides", key, f"unknown section {section!r} "
                                f"(sections: {', '.join(SECTIONS)})")
        if len(parts) > 2 or name not in keys(_SECTION_TYPES[section]):
            raise unknown_key("overrides", section, name, keys(_SECTION_TYPES[section]))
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


def _plain(v: Any) -> Any:
    """A field's value as tomli-w writes it: tuples as lists, patches as tables."""
    if isinstance(v, Patch):
        return {k: _plain(getattr(v, k)) for k in keys(Patch)}
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def scenario_to_toml(s: Scenario) -> str:
    """The fully resolved scenario (every key, defaults filled) as TOML text (tomli-w).

    Reading it back (load_scenario / scenario_from_dict) gives an equal Scenario.
    None values (no [robot1], no robot2.theta) are left out; ``source`` is not written;
    robot2.theta is written as one array of 5 weights per kernel.
    """
    doc: dict[str, Any] = {"name": s.name, "seed": s.seed}
    for section in SECTIONS:
        obj = getattr(s, section)
        if obj is None:
            continue
        table = doc[section] = {}
        for key in keys(type(obj)):
            v = getattr(obj, key)
            if v is None:
                continue
            if section == "robot2" and key == "theta":
                v = tuple(v[i:i + N_ACTIONS] for i in range(0, len(v), N_ACTIONS))
            table[key] = _plain(v)
    return tomli_w.dumps(doc)
