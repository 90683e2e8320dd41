"""The one error of a bad scenario: ScenarioError, one line "<file>: <key>: <problem>"."""

from __future__ import annotations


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
