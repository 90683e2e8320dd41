"""The pages and pictures of the site that the code defines, written before Sphinx reads
the sources (docs/conf.py calls :func:`write_all`):

- ``cli.md``: every subcommand of ``proactive`` with its usage and options, from
  ``proactive.cli.build_parser`` (argparse: the one place they are written);
- ``keys.md``: every scenario key with its default and meaning, from the pydantic sections'
  field docs (``proactive.config.docs.keys_markdown``);
- ``scenarios.md``: the bundled scenarios, each with the first line of its opening comment;
- ``first-run/``: a small run folder of a bundled scenario (its plots and an excerpt of its
  summary.json) for the getting-started page;
- ``figures/``: the concept page's figures, drawn from the code's own floor, motion model
  and a few short runs.

Everything is rebuilt from scratch on every ``make docs``: nothing here is edited by hand.
"""

from __future__ import annotations

import argparse
import json
import shutil
from importlib import resources
from pathlib import Path

import numpy as np


def write_all(out: Path) -> None:
    """Write every generated page and picture into ``out`` (replaced whole)."""
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    (out / "cli.md").write_text(cli_markdown())
    (out / "keys.md").write_text(keys_page())
    (out / "scenarios.md").write_text(scenarios_markdown())
    first_run(out / "first-run")
    import figures

    figures.write_figures(out / "figures")


# ----------------------------------------------------------------------------- the CLI


def _cell(text: str) -> str:
    """Text for one Markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _flags(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest.upper()}`"
    names = ", ".join(f"`{o}`" for o in action.option_strings)
    if action.nargs == 0:
        return names
    meta = action.metavar or (action.dest.upper() if not action.choices else
                              "{" + ",".join(map(str, action.choices)) + "}")
    if action.nargs in ("+", "*"):
        meta = f"{meta} ..."
    return f"{names} `{meta}`"


def _default(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, argparse.SUPPRESS) or action.required:
        return "required" if action.required else ""
    if action.default == []:
        return ""
    d = action.default
    return f"`{' '.join(map(str, d)) if isinstance(d, list) else d}`"


def cli_markdown() -> str:
    """Every subcommand: its help line, usage and a table of its arguments."""
    from proactive.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    lines = [f"{parser.description}", "", "```text", parser.format_usage().strip(), "```", ""]
    for name, sp in sub.choices.items():
        fmt = sp._get_formatter()
        lines += [f"## proactive {name}", "", f"{helps.get(name, '').rstrip('.')}.", "",
                  "```text", sp.format_usage().strip(), "```", "",
                  "| argument | default | meaning |", "|---|---|---|"]
        for action in sp._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            text = fmt._expand_help(action) if action.help else ""
            lines.append(f"| {_flags(action)} | {_default(action)} | {_cell(text)} |")
        lines.append("")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- scenario keys


def keys_page() -> str:
    """keys_markdown's tables, each section under a heading of its own."""
    from proactive.config.docs import keys_markdown

    out = []
    for line in keys_markdown().splitlines():
        if line and not line.startswith("|"):
            name = "top-level" if line == "top level" else line.split("]")[0].strip("[")
            out += [f"(key-{name})=", f"## {line}"]
        else:
            out.append(line)
    return "\n".join(out) + "\n"


def scenarios_markdown() -> str:
    """A table of the bundled scenarios: name, what its opening comment says it shows."""
    from proactive.api import builtin_scenarios

    folder = resources.files("proactive.scenarios")
    rows = ["| scenario | what it is |", "|---|---|"]
    for name in builtin_scenarios():
        text = (folder / f"{name}.toml").read_text()
        comment = []
        for line in text.splitlines():
            if not line.startswith("#"):
                break
            body = line.lstrip("#").strip()
            if not body:
                break
            comment.append(body)
        first = " ".join(comment)
        first = first.split(":", 1)[1].strip() if first.startswith(name + ":") else first
        rows.append(f"| `{name}` | {_cell(first)} |")
    return "\n".join(rows) + "\n"


# ----------------------------------------------------------------------------- a first run


FIRST_RUN = {"scenario": "corridor-bay", "overrides": {"loop.batches": 8}}
"""The getting-started page's run: the demo's floor, a short loop on the discrete backend."""


def first_run(out: Path) -> None:
    """A run folder of FIRST_RUN, and its summary.json with the batches cut to the first."""
    import proactive

    sc = proactive.load_scenario(FIRST_RUN["scenario"], overrides=FIRST_RUN["overrides"])
    run = proactive.run(sc, out=out)
    summary = dict(run.summary)
    summary["batches"] = summary["batches"][:1] + ["... one entry per batch"]
    summary["versions"] = {k: "..." for k in summary["versions"]}
    (out / "summary-excerpt.json").write_text(json.dumps(summary, indent=2, default=_plain))
    with open(out / "metrics.csv") as fh:
        head = [next(fh) for _ in range(3)]
    (out / "metrics-excerpt.csv").write_text("".join(head))
    z = run.trajectories
    (out / "arrays.txt").write_text("\n".join(
        [f"trajectories.npz  {k:<16} {v.dtype} {v.shape}" for k, v in z.items()]
        + [f"posterior.npz     {k:<16} {v.dtype} {v.shape}" for k, v in run.posterior.items()])
        + "\n")


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(type(v))
