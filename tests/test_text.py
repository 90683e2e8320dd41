"""The project's text speaks of what it does, not of how it was made.

Scanned: README.md, EXPERIMENTS.md, the documentation site's sources (docs/: pages,
configuration, generators, tutorials), the scenario files, the MJCF models, the
docstrings and comments of every Python file (the package, bench/, experiments/,
examples/, tests/, docs/), the comments of the shell scripts and the Makefile, the CLI's
help texts, the generated scenario-key tables and the JSON Schema of scenario files.
None of them may name a working period of the project, an issue or pull-request number, a
calendar date, a commit, or a default "of before".  CHANGELOG.md is the one place for
history, by version; it is held to the first two rules only.
"""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import tokenize
from pathlib import Path

import pytest

from tests.helpers import ROOT

HISTORY = [
    (re.compile(r"\bsessions?\b", re.I), "a working period"),
    (re.compile(r"\b(?:issues?|pull requests?|PRs?|tickets?)\s*(?:#\s*)?(?:\d+|\"[^\"]+\")",
                re.I), "an issue number"),
    (re.compile(r"\b20\d\d-[01]\d-[0-3]\d\b"), "a date"),
    (re.compile(r"\bcommit\s+[0-9a-f]{7,40}\b", re.I), "a commit"),
    (re.compile(r"\b(?:today|yesterday)\b", re.I), "a day"),
    (re.compile(r"\b(?:earlier|old|previous|former)\s+defaults?\b", re.I), "a default of before"),
]
CHANGELOG_RULES = HISTORY[:2]

SKIP_DIRS = {".git", ".venv", "build", "dist", "_build", "_generated", "runs", "__pycache__",
             ".pytest_cache", ".ruff_cache", ".hypothesis"}
GENERATED = {ROOT / "docs" / "tutorials", ROOT / "docs" / "sg_execution_times.rst"}


def _files(*patterns: str) -> list[Path]:
    out = []
    for pattern in patterns:
        for p in sorted(ROOT.glob(pattern)):
            rel = p.relative_to(ROOT)
            if (p.is_file() and not SKIP_DIRS.intersection(rel.parts)
                    and not any(part.endswith(".egg-info") for part in rel.parts)
                    and not any(p == g or g in p.parents for g in GENERATED)):
                out.append(p)
    return out


def _hits(text: str, where: str, rules=HISTORY, first_line: int = 1) -> list[str]:
    found = []
    for i, line in enumerate(text.splitlines(), start=first_line):
        for rx, what in rules:
            m = rx.search(line)
            if m:
                found.append(f"{where}:{i}: {what}: {m.group(0)!r} in {line.strip()[:100]!r}")
    return found


def python_text(source: str) -> list[tuple[int, str]]:
    """(line, text) of every comment and docstring of a Python source: module, class and
    function docstrings, and the bare strings that document an attribute or a field."""
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            out.append((tok.start[0], tok.string))
    for node in ast.walk(ast.parse(source)):
        if (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)):
            out.append((node.lineno, node.value.value))
    return out


def shell_comments(source: str) -> list[tuple[int, str]]:
    """(line, text) of the comments of a shell script or Makefile (from a ``#`` that starts
    a word to the end of the line)."""
    out = []
    for i, line in enumerate(source.splitlines(), start=1):
        m = re.search(r"(?:^|\s)(#.*)$", line)
        if m:
            out.append((i, m.group(1)))
    return out


def test_python_docstrings_and_comments():
    found = []
    for p in _files("**/*.py"):
        rel = str(p.relative_to(ROOT))
        for line, text in python_text(p.read_text()):
            found += _hits(text, rel, first_line=line)
    assert not found, "\n".join(found)


def test_prose_scenarios_and_models():
    found = []
    for p in _files("README.md", "EXPERIMENTS.md", "docs/**/*.md", "docs/**/*.rst",
                    "docs/**/*.txt", "scenarios/*.toml", "models/*.xml", "pyproject.toml"):
        found += _hits(p.read_text(), str(p.relative_to(ROOT)))
    assert not found, "\n".join(found)


def test_shell_scripts_and_makefile_comments():
    found = []
    for p in _files("**/*.sh", "Makefile", ".ci/run"):
        for line, text in shell_comments(p.read_text()):
            found += _hits(text, str(p.relative_to(ROOT)), first_line=line)
    assert not found, "\n".join(found)


def test_generated_key_tables_schema_and_cli_help():
    from proactive.cli import build_parser
    from proactive.config import keys_markdown, scenario_schema

    parser = build_parser()
    helps = [parser.format_help()]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps += [sub.format_help() for sub in action.choices.values()]
    found = (_hits(keys_markdown(), "proactive.config.keys_markdown()")
             + _hits(json.dumps(scenario_schema(), indent=1), "proactive.scenario_schema()")
             + _hits("\n".join(helps), "proactive --help"))
    assert not found, "\n".join(found)


def test_the_changelog_keeps_its_history_by_version_only():
    path = ROOT / "CHANGELOG.md"
    text = path.read_text()
    assert not _hits(text, "CHANGELOG.md", CHANGELOG_RULES), \
        "\n".join(_hits(text, "CHANGELOG.md", CHANGELOG_RULES))
    versions = re.findall(r"^## \[(\d+\.\d+\.\d+)\]", text, re.M)
    assert versions, "CHANGELOG.md has no version headings"
    import proactive

    assert versions[0] == proactive.__version__, (versions[0], proactive.__version__)


# Inputs the scan must catch, each a word of how the project was made, put together from
# pieces so that no file of the project spells one out.
_ORDINAL, _SITTING, _TICKET = "six" + "teenth", "ses" + "sion", "iss" + "ue"


@pytest.mark.parametrize("text, caught", [
    (f"the default since the {_ORDINAL} {_SITTING}", True),
    (f"see {_TICKET} 11's targets", True),
    ('(issue "Scale")', True),
    ("run on 2026-12-13", True),
    ("the numbers are in git history, commit 9b84778", True),
    ("with today's defaults", True),
    ("how the earlier defaults behaved", True),
    ("a batch of five trajectories; the first batch explores", False),
    ("Robot1 takes the long way round the shelves", False),
])
def test_the_scan_catches_history_words_and_passes_plain_text(text, caught):
    assert bool(_hits(text, "<text>")) is caught


def test_comments_and_docstrings_are_found_but_code_strings_are_not():
    source = ('"""Module doc."""\n'
              'x = 1  # a comment\n'
              'y: int = 2\n'
              '"""An attribute\'s doc."""\n'
              'def f():\n'
              '    """A function\'s doc."""\n'
              '    return dict(scope="the session fixture")\n')
    texts = [t for _, t in python_text(source)]
    assert "Module doc." in texts and "# a comment" in texts
    assert "An attribute's doc." in texts and "A function's doc." in texts
    assert not any("session" in t for t in texts)
