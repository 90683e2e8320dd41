"""The scenario keys as Markdown tables (the README's), from the fields and their docs."""

from __future__ import annotations

from dataclasses import fields

from proactive.config.files import _toml_value
from proactive.config.scenario import _SPECS, Scenario
from proactive.config.sections import _SECTION_TYPES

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
