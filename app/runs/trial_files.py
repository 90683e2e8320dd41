"""A sweep folder's files: one .json and one .npz per finished run, written whole, read
back on reuse; preparing a folder (refusing another scenario's or seed's)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from proactive.atomic import TEMPORARY, atomic_path
from proactive.config import Scenario, ScenarioError, scenario_to_toml

_ARRAYS = ("omega_map", "error_map", "start_distribution", "pi_hat")


def _atomic_write(path: Path, write: Callable[[Any], None], binary: bool = False) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb" if binary else "w") as fh:
        write(fh)


def _jsonable(v):
    from proactive.runs.folder import _jsonable as conv

    return conv(v)


def _dump(obj) -> str:
    return json.dumps(_jsonable(obj), indent=1) + "\n"


def _stem(trial: int, arm: str) -> str:
    return f"{trial:03d}-{arm}"


def _write_trial(folder: Path, rec: dict, fp: str, root_seed: int) -> dict:
    """Write one finished run (npz first, then json) and return its stored record."""
    stem = _stem(rec["trial"], rec["arm"])
    _atomic_write(folder / f"{stem}.npz", lambda fh: np.savez_compressed(fh, **rec["arrays"]),
                  binary=True)
    doc = {"trial": rec["trial"], "seed": rec["seed"], "arm": rec["arm"],
           "root_seed": root_seed, "fingerprint": fp, "settings": rec["settings"],
           "summary": rec["summary"]}
    doc = json.loads(_dump(doc))  # what a rerun will read back
    _atomic_write(folder / f"{stem}.json", lambda fh: fh.write(_dump(doc)))
    return doc | {"arrays": {k: np.asarray(v) for k, v in rec["arrays"].items()}}


def _read_trial(folder: Path, trial: int, arm: str) -> dict | None:
    """A stored run, or None when it is missing or unreadable (then it is recomputed)."""
    stem = _stem(trial, arm)
    try:
        doc = json.loads((folder / f"{stem}.json").read_text())
        with np.load(folder / f"{stem}.npz") as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError):
        return None
    if not isinstance(doc, dict) or "summary" not in doc or "omega_map" not in arrays:
        return None
    return doc | {"arrays": arrays}


def sweep_records(out: str | os.PathLike, doc: dict) -> list[dict]:
    """The stored runs of sweep.json ``doc`` in folder ``out``, each entry with its
    ``arrays`` (sorted by trial, arm); runs whose files are gone are left out."""
    tdir = Path(out) / "trials"
    recs = (_read_trial(tdir, e["trial"], e["arm"]) for e in doc["entries"])
    return [r for r in recs if r is not None]


def _stored_docs(folder: Path) -> Iterator[tuple[Path, dict]]:
    if not folder.is_dir():
        return
    for p in sorted(folder.glob("[0-9]*-*.json")):
        try:
            doc = json.loads(p.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(doc, dict):
            yield p, doc


_OURS = ("trials", "plots", "sweep.json", "scenario.toml")


def _prepare(out: Path, sc: Scenario, fp: str, force: bool) -> None:
    """Make ``out`` ready: new, empty, or a sweep of this scenario and root seed."""
    if out.exists() and not out.is_dir():
        raise ScenarioError(str(out), "out", "exists and is not a folder")
    if out.is_dir() and force:
        for name in _OURS:
            p = out / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
    elif out.is_dir():
        if any(out.iterdir()) and not ((out / "trials").is_dir() or (out / "sweep.json").exists()):
            raise ScenarioError(str(out), "out", "exists and is not a sweep folder "
                                "(pass force=True to write the sweep into it)")
        docs = [d for _, d in _stored_docs(out / "trials")]
        with contextlib.suppress(OSError, ValueError):
            if (out / "sweep.json").exists():
                docs.append(json.loads((out / "sweep.json").read_text()))
        for d in docs:
            if d.get("fingerprint") != fp:
                raise ScenarioError(str(out), "out", "holds a sweep of another scenario "
                                    "(pass force=True to replace it)")
        for d in docs:
            seed = d.get("root_seed", d.get("seed"))
            if seed != sc.seed:
                raise ScenarioError(str(out), "out", f"holds a sweep with seed {seed}, not "
                                    f"{sc.seed} (pass force=True to replace it)")
    (out / "trials").mkdir(parents=True, exist_ok=True)
    for p in (out / "trials").glob(TEMPORARY):  # left by a killed sweep
        with contextlib.suppress(OSError):
            p.unlink()
    _atomic_write(out / "scenario.toml", lambda fh: fh.write(scenario_to_toml(sc)))
