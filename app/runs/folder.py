"""Run folders (docs/architecture.md §6), written atomically: a temporary sibling folder is
filled and renamed into place only when complete, so a failed run leaves nothing.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import platform
import shutil
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np

from proactive.config import ScenarioError


def versions() -> dict[str, str]:
    """Python and package versions, for summary.json."""
    out = {"python": platform.python_version(), "platform": platform.platform()}
    for pkg in ("proactive", "numpy", "scipy", "mujoco", "matplotlib"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


@contextlib.contextmanager
def atomic_folder(out: str | os.PathLike, force: bool = False):
    """Yield a temporary folder that becomes ``out`` when the block succeeds.

    An existing ``out`` is an error unless ``force``; then it is replaced only after
    the new folder is complete.
    """
    out = Path(out)
    if out.exists() and not force:
        raise ScenarioError(str(out), "out", "already exists (pass force=True to replace it)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; a run folder is not
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old.{os.getpid()}")
        out.rename(old)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _jsonable(v):
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def write_summary(folder: Path, summary: dict) -> None:
    (folder / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")


def write_metrics(folder: Path, batches: list[dict]) -> None:
    """metrics.csv: one row per batch, the same fields as summary.json's ``batches``."""
    keys = list(batches[0])
    with open(folder / "metrics.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for b in batches:
            w.writerow({k: "" if b[k] is None else b[k] for k in keys})
