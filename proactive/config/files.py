"""Scenario files and overrides (TOML text in, TOML text out)."""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from proactive.config.errors import ScenarioError
from proactive.config.fields import _dotted
from proactive.config.scenario import _SPECS, Scenario, _table, _unknown, scenario_from_dict
from proactive.config.sections import _SECTION_TYPES, N_ACTIONS, SECTIONS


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
        tables = []
        for key in _SPECS[type(obj)]:
            v = getattr(obj, key)
            if v is None:
                continue
            if section == "floor" and key == "patches":  # arrays of tables come last
                tables += [["", "[[floor.patches]]", f"cells = {_toml_value(p.cells)}",
                            f"friction = {_toml_value(p.friction)}",
                            f"label = {_toml_value(p.label)}"] for p in v]
            elif section == "robot2" and key == "theta":  # one row of 5 weights per kernel
                rows = [v[i:i + N_ACTIONS] for i in range(0, len(v), N_ACTIONS)]
                out.append("theta = [\n" + "".join(f"  {_toml_value(r)},\n" for r in rows) + "]")
            else:
                out.append(f"{key} = {_toml_value(v)}")
        for table in tables:
            out += table
    return "\n".join(out) + "\n"
