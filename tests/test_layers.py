"""The layers hold: every import of one proactive layer from another points down the
stack atomic <- sim <- inference <- planner <- config <- runs <- viz <- api / cli
(docs/architecture.md §2).  Read from the source with ast, imports inside functions included."""

from __future__ import annotations

import ast

from tests.helpers import ROOT

LAYERS = ["atomic", "sim", "inference", "planner", "config", "runs", "viz", "api", "cli"]
"""Bottom to top; a module may import its own layer and the layers below it."""

FOLDERS = {"config": "app/config", "sim": "sim", "inference": "inference",
           "planner": "planner", "runs": "app/runs", "viz": "app/viz"}


def _layer_of_module(name: str) -> str | None:
    parts = name.split(".")
    if parts[0] != "proactive" or len(parts) < 2:
        return None
    return parts[1] if parts[1] in LAYERS else None


def _files():
    for layer, folder in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            yield layer, path
    for layer in ("atomic", "api", "cli"):
        yield layer, ROOT / "app" / f"{layer}.py"


def test_imports_point_down_the_layers():
    bad = []
    for layer, path in _files():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for name in names:
                target = _layer_of_module(name)
                if target is not None and LAYERS.index(target) > LAYERS.index(layer):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} ({layer}) imports "
                               f"{name} ({target})")
    assert not bad, "\n".join(bad)


def test_the_check_sees_a_violation(tmp_path):
    # the check itself can fail: a sim module importing the planner is caught
    tree = ast.parse("def f():\n    from proactive.planner.world import make_floor\n")
    node = next(n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom))
    assert LAYERS.index(_layer_of_module(node.module)) > LAYERS.index("sim")
