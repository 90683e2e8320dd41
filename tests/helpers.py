"""Helpers shared by test modules: the repository root and the real CLI in a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def proactive(*args, cwd=None, env=None, timeout=300, **kw) -> subprocess.CompletedProcess:
    """``python -m proactive.cli ARGS`` with this interpreter (the installed package)."""
    return subprocess.run([sys.executable, "-m", "proactive.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or ROOT, timeout=timeout,
                          env={**os.environ, **(env or {})}, **kw)
