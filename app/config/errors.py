"""The one error of a bad scenario: ScenarioError, one line "<file>: <key>: <problem>"."""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any


class ScenarioError(Exception):
    """Bad user input.  ``str(err)`` is one line: ``"<file>: <key>: <problem>"``.

    ``key`` is the dotted key (``"inference.temperature"``), a section name, or ``"-"``
    when no key applies (unreadable file).  ``file`` is ``"overrides"`` for a malformed
    override (the CLI says ``--set``).
    """

    def __init__(self, file: str, key: str, problem: str):
        self.file = _one_line(str(file))
        self.key = _one_line(str(key))
        self.problem = _one_line(str(problem))
        super().__init__(f"{self.file}: {self.key}: {self.problem}")

    def __reduce__(self):  # keeps the exception picklable (sweep executors)
        return type(self), (self.file, self.key, self.problem)


CODE = "<code>"
"""The file named in messages about a scenario built in code."""


def _one_line(text: str) -> str:
    """text with any line breaks (\\n, \\r, U+2028, ...) turned into spaces."""
    lines = text.splitlines()
    return text if lines == [text] else " ".join(line.strip() for line in lines)


RETIRED = {
    "inference.mobile_nu0": "removed; robot1's prior of robot2's reaction is a scale mixture "
                            "(inference.reaction_prior, its widths inference.reaction_widths "
                            "in logits)",
    "inference.mobile_mu0": "removed; the scale mixture of robot2's reaction "
                            "(inference.reaction_prior) is centred on 0",
    "inference.mobile_react": "removed; the scale mixture's spike (width 0 in "
                              "inference.reaction_widths) is the robot2 that ignores robot1",
    "loop.voi_widen": "removed; voi's hypotheses come from the scale mixture's posterior "
                      "(inference.reaction_prior)",
    "loop.voi_posterior": "removed; voi's hypotheses are drawn from each component of the "
                          "scale mixture's exact posterior (inference.reaction_prior)",
    "loop.voi_looks": "removed; a probe that only goes and looks at robot2 is one of voi's "
                      "candidates, valued like the others",
    "loop.voi_simulations": "removed; voi simulates a fixed number of batches per hypothesis",
    "loop.replan": "removed; voi plans each batch once, before it",
    "loop.goal_floor": "removed; voi keeps loop.exploit_share of a batch's trajectories on "
                       "the task, and no floor under its goals measured better",
    "loop.warmup": "removed; every design explores from the first batch",
    "inference.collision_penalty": "removed; robot1 learns whether robot2 drives into it "
                                   "(a belief that it never does measured worse)",
}
"""Keys that scenarios once had, and what took their place."""


def unknown_key(file: str, section: str, key: Any, known: Sequence[str]) -> ScenarioError:
    """The error of a key no section has: what replaced it where it was removed, else the
    closest known key as a hint."""
    if f"{section}.{key}" in RETIRED:
        return ScenarioError(file, f"{section}.{key}", RETIRED[f"{section}.{key}"])
    close = difflib.get_close_matches(str(key), known, n=1)
    dotted = f"{section}.{key}" if section else str(key)
    hint = f" (did you mean {section + '.' if section else ''}{close[0]}?)" if close else ""
    return ScenarioError(file, dotted, f"unknown key{hint}")
