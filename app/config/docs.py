"""The scenario keys as Markdown tables (the README's), from the fields and their docs."""

from __future__ import annotations

import json
from typing import Any

from proactive.config.fields import keys
from proactive.config.scenario import Scenario
from proactive.config.sections import _SECTION_TYPES

_SPECIAL_DEFAULTS = {("floor", "rows"): "required", ("floor", "cols"): "required",
                     ("robot2", "goal"): "cols - 1", ("robot1", "start"): "rows * cols - 1",
                     ("robot2", "theta"): "—", ("", "name"): "file name",
                     ("inference", "mobile_kernel"): "true with [robot1]",
                     ("robot1", "horizon"): "from the floor",
                     ("robot1", "em_iterations"): "max(100, 2 * horizon)",
                     ("physics", "move_time"): "from the robot",
                     ("physics", "timestep"): "min(0.005, move_time / 20)"}


def _inline(v: Any) -> str:
    """A default as an inline TOML value (JSON's spelling of these values is TOML's)."""
    return json.dumps(list(v) if isinstance(v, tuple) else v)


def keys_markdown() -> str:
    """The scenario keys as the README's tables (one per section): key, default, meaning,
    from the fields' pydantic descriptions (their doc strings: the one place they are written)."""
    out = []
    for section, cls in [("", Scenario), *_SECTION_TYPES.items()]:
        title = {"": "top level", "robot1": "[robot1] (two-robot scenarios only)"}.get(
            section, f"[{section}]")
        out += [title, "", "| key | default | meaning |", "|---|---|---|"]
        for key in keys(cls):
            info = cls.__pydantic_fields__[key]
            default = _SPECIAL_DEFAULTS.get((section, key))
            if default is None:
                default = f"`{_inline(info.default)}`"
            doc = " ".join((info.description or "").split()).replace(" | ", " / ")
            out.append(f"| `{key}` | {default} | {doc} |")
        out.append("")
    return "\n".join(out)
