"""Sweeps over trials (DESIGN.md §6 ``sweep``; thesis Figs 4.2-4.7, A.5, A.6, 3.3).

A sweep runs one scenario ``trials`` times in each of its arms (default ``active`` and
``passive``), every arm of a trial on the same trial seed.  An arm names what it sets on
``[loop]`` (:func:`arm_overrides`): ``passive`` (``active = false``), ``active`` (the
scenario's own exploration and bonus), ``thompson`` and ``voi`` (that exploration), and
``bonus-thesis``, ``bonus-info``, ``bonus-variance`` (exploration "bonus" with that bonus).
Trial seeds come from ``SeedSequence(seed).spawn``, so trial i's seed does not depend on
how many trials there are: a sweep grown from 10 to 20 trials keeps the first 10.

Folder layout (``out``)::

    scenario.toml               the scenario as resolved (root seed included)
    trials/<ttt>-<arm>.json     one finished run: trial, seed, arm, fingerprint, settings, summary
    trials/<ttt>-<arm>.npz      its per-cell arrays (uncertainty, error map, ...)
    sweep.json                  arms, entries (sorted by trial, arm) and aggregates per arm
    plots/*.png                 curves with 95% bands and mean maps (proactive.viz.sweep_plots)

Every trial file is written to a temporary name and ``os.replace``-d into place as soon
as its run comes back, the ``.npz`` before the ``.json`` (the json marks the run
finished).  Rerunning a sweep into the same folder reuses every finished run whose
scenario fingerprint (``scenario_to_toml`` with seed, ``loop.trials`` and every loop field
an arm may set normalised), trial seed and arm settings (the run's own ``loop.active``,
``loop.exploration``, ``loop.bonus``) match; so a folder can be rerun with more arms and
keeps the runs of the arms it has, and a killed sweep loses only the runs that were in
flight.

Runs are farmed out through an :class:`Executor` (``map_unordered``); a new backend is
one class plus one branch in :func:`make_executor`.  Backends: ``local`` (this process,
or a spawned process pool) and ``ray`` (:class:`RayExecutor`: a local Ray instance or
a Ray cluster; needs the ``ray`` extra).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import multiprocessing
import os
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from proactive.atomic import TEMPORARY, atomic_path
from proactive.config import BONUSES, EXPLORATIONS, Scenario, ScenarioError, scenario_to_toml
from proactive.inference.activity import omega, start_distribution
from proactive.planner.algorithms import run_scenario
from proactive.planner.world import MultiWorld

ARMS = ("active", "passive")
"""A sweep's default arms, in the order entries are sorted."""

KNOWN_ARMS = ("passive", "active",
              *(e for e in EXPLORATIONS if e != "bonus"),
              *(f"bonus-{b}" for b in BONUSES))
"""Every arm name :func:`arm_overrides` knows."""

ARM_FIELDS = ("active", "exploration", "bonus")
"""The ``[loop]`` fields an arm may set (normalised in :func:`fingerprint`)."""

EXECUTORS = ("local", "ray")
"""Executor kinds :func:`make_executor` knows."""

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")
"""Set to 1 in pool workers so K workers on K cores do not oversubscribe them."""

_ARRAYS = ("omega_map", "error_map", "start_distribution", "pi_hat")


# ----------------------------------------------------------------------------- seeds, one run


def trial_seeds(seed: int, trials: int) -> list[int]:
    """Per-trial seeds (uint32) from ``SeedSequence(seed).spawn(trials)``.

    Child i has spawn key (i,), so ``trial_seeds(s, n)[i] == trial_seeds(s, m)[i]``.
    """
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(trials)]


def arm_overrides(arm: str) -> dict[str, Any]:
    """The ``[loop]`` fields arm ``arm`` sets (a subset of ARM_FIELDS):

    passive: active False; active: active True (the scenario's own exploration and bonus);
    thompson, voi: active True, exploration that name; bonus-<kind> (thesis, info,
    variance): active True, exploration "bonus", bonus <kind>.  ValueError otherwise.
    """
    if arm == "passive":
        return {"active": False}
    if arm == "active":
        return {"active": True}
    if arm in EXPLORATIONS and arm != "bonus":
        return {"active": True, "exploration": arm}
    kind = arm.removeprefix("bonus-") if isinstance(arm, str) else None
    if arm != kind and kind in BONUSES:
        return {"active": True, "exploration": "bonus", "bonus": kind}
    raise ValueError(f"unknown arm {arm!r} (known: {', '.join(KNOWN_ARMS)})")


def check_arms(arms: Iterable[str]) -> tuple[str, ...]:
    """``arms`` as a tuple, in the order given; ValueError when it is empty, repeats an
    arm or names one :func:`arm_overrides` does not know."""
    arms = (arms,) if isinstance(arms, str) else tuple(arms)
    if not arms:
        raise ValueError("a sweep needs at least one arm")
    for arm in arms:
        arm_overrides(arm)
    dup = sorted({a for a in arms if arms.count(a) > 1})
    if dup:
        raise ValueError(f"arm {dup[0]!r} is given more than once")
    return arms


def arm_scenario(sc: Scenario, seed: int, arm: str) -> Scenario:
    """``sc`` with root seed ``seed`` and the loop fields of :func:`arm_overrides`."""
    return dataclasses.replace(sc, seed=int(seed),
                               loop=dataclasses.replace(sc.loop, **arm_overrides(arm)))


def arm_settings(sc: Scenario, arm: str) -> dict[str, Any]:
    """The ARM_FIELDS values a run of ``arm`` in sweep ``sc`` has (stored with each run
    and compared on reuse, since the fingerprint leaves them out)."""
    loop = dataclasses.replace(sc.loop, **arm_overrides(arm))
    return {k: getattr(loop, k) for k in ARM_FIELDS}


_NORMAL_LOOP = {"active": True, "exploration": "bonus", "bonus": "variance", "trials": 1}


def fingerprint(sc: Scenario) -> str:
    """sha256 of the scenario's TOML with seed, loop.trials and the loop fields an arm may
    set (ARM_FIELDS) normalised: equal for every run of one sweep, whatever its arms,
    different for any other scenario."""
    norm = dataclasses.replace(sc, seed=0, loop=dataclasses.replace(sc.loop, **_NORMAL_LOOP))
    return hashlib.sha256(scenario_to_toml(norm).encode()).hexdigest()


def _cell_maps(sc: Scenario, out) -> dict[str, np.ndarray]:
    """Per-cell (n,) arrays of robot2's cell: sum_a Omega, L1 error of pi_hat (NaN where
    no state is scored); for two robots both averaged over robot1's cell."""
    w = out.world
    n = w.floor.n
    om = omega(w.F, out.fit.nu, sc.inference.known_threshold)
    err = np.abs(w.pi2 - out.pi_hat).sum(axis=1)
    if isinstance(w, MultiWorld):
        om_cell = om[: n * n].sum(axis=1).reshape(n, n).mean(axis=0)
        scored = w.scored[: n * n].reshape(n, n)
        e = np.where(scored, err[: n * n].reshape(n, n), 0.0).sum(axis=0)
        k = scored.sum(axis=0)
        err_cell = np.where(k > 0, e / np.maximum(k, 1), np.nan)
        return {"omega_map": om_cell, "error_map": err_cell}
    return {"omega_map": om.sum(axis=1),
            "error_map": np.where(w.scored, err, np.nan),
            "start_distribution": start_distribution(om, w.start_cells)}


def run_trial(sc: Scenario, trial: int, seed: int, arm: str) -> dict:
    """Run ``sc`` with seed ``seed`` in ``arm`` (see :func:`arm_overrides`).

    Returns {"trial", "seed", "arm", "settings" (the run's ARM_FIELDS), "summary"
    (summary_of without "versions"), "arrays": {"omega_map" (n,), "error_map" (n,),
    "start_distribution" (n,) for one robot, "pi_hat" (|S|, 5) for trial 0 only}}.
    """
    from proactive.runs.report import summary_of

    run_sc = arm_scenario(sc, seed, arm)
    t0 = time.perf_counter()
    out = run_scenario(run_sc, None)
    out.timings.setdefault("total", time.perf_counter() - t0)
    summary = summary_of(run_sc, out)
    summary.pop("versions", None)
    arrays = _cell_maps(run_sc, out)
    if trial == 0:
        arrays["pi_hat"] = np.asarray(out.pi_hat)
    return {"trial": int(trial), "seed": int(seed), "arm": arm,
            "settings": {k: getattr(run_sc.loop, k) for k in ARM_FIELDS}, "summary": summary,
            "arrays": arrays}


def _run_task(task: tuple) -> dict:
    return run_trial(*task)


# ----------------------------------------------------------------------------- executors


class Executor(Protocol):
    """Runs ``fn`` over ``tasks`` and yields each result as soon as it is done (any order)."""

    workers: int

    def map_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        ...


class SerialExecutor:
    """In this process, one task after another (``--workers 1``)."""

    workers = 1

    def map_unordered(self, fn, tasks):
        for t in tasks:
            yield fn(t)


@contextlib.contextmanager
def _single_threaded_env():
    """THREAD_VARS = 1 while worker processes are started (they read it at import)."""
    old = {k: os.environ.get(k) for k in THREAD_VARS}
    os.environ.update({k: "1" for k in THREAD_VARS})
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _init_worker() -> None:
    os.environ.update({k: "1" for k in THREAD_VARS})
    parent = os.getppid()

    def watch() -> None:  # a killed sweep must not leave its workers running
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="sweep-parent-watch").start()


class LocalExecutor:
    """A ``ProcessPoolExecutor`` of ``workers`` fresh (spawned) processes on this machine,
    each with one BLAS / OpenMP thread."""

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)

    def map_unordered(self, fn, tasks):
        tasks = list(tasks)
        if not tasks:
            return
        ctx = multiprocessing.get_context("spawn")
        with _single_threaded_env():  # workers spawn during submit
            pool = cf.ProcessPoolExecutor(min(self.workers, len(tasks)), mp_context=ctx,
                                          initializer=_init_worker)
            futures = [pool.submit(fn, t) for t in tasks]
        ok = False
        try:
            for f in cf.as_completed(futures):
                yield f.result()
            ok = True
        finally:
            pool.shutdown(wait=ok, cancel_futures=True)


RAY_MISSING = "Ray is not installed: pip install '.[ray]'"


def _import_ray():
    """``import ray``, or ScenarioError("executor", "ray", RAY_MISSING)."""
    try:
        import ray
    except ImportError as err:
        raise ScenarioError("executor", "ray", RAY_MISSING) from err
    return ray


@contextlib.contextmanager
def _loopback_only():
    """While a local Ray instance starts: its node address (and so every server it
    starts) is 127.0.0.1 rather than this machine's network address.  Ray offers no
    public switch for this; the constant below is the one its own single-machine mode
    (macOS, Windows) uses.  Best effort: without it the instance binds the node address."""
    try:
        from ray._private import ray_constants
    except ImportError:
        yield
        return
    old = getattr(ray_constants, "ENABLE_RAY_CLUSTER", None)
    ray_constants.ENABLE_RAY_CLUSTER = False
    try:
        yield
    finally:
        if old is not None:
            ray_constants.ENABLE_RAY_CLUSTER = old


class RayExecutor:
    """Runs as Ray tasks (one CPU each, one BLAS / OpenMP thread) on a Ray cluster.

    ``address`` None: a fresh local instance of ``workers`` CPUs on 127.0.0.1 (no
    dashboard, worker output not forwarded), started when a sweep has runs to do and shut
    down when they are done, failed or interrupted.  ``address`` given ("auto" from a
    node of a cluster, "host:6379", or "ray://host:10001" for Ray Client): connects there
    and disconnects afterwards, leaving the cluster up; ``workers`` caps the runs in
    flight (so pass the CPUs to use).  Where Ray is already initialised in this process
    (``ray.init`` by the caller) that instance is used and left running.

    Results come back as they finish (``ray.wait``); a new run is submitted as each one
    finishes, so at most ``workers`` runs are in flight and none is lost but those.
    Without Ray installed the constructor raises ScenarioError (``executor``)."""

    def __init__(self, workers: int, address: str | None = None):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)
        self.address = address or None
        self._ray = _import_ray()

    def _connect(self) -> bool:
        """ray.init unless Ray is initialised already; True when we called it."""
        ray = self._ray
        if ray.is_initialized():
            return False
        if self.address is not None:
            try:
                ray.init(address=self.address)
            except (ConnectionError, ValueError, RuntimeError, ImportError) as err:
                raise ScenarioError("address", self.address,
                                    f"cannot connect to the Ray cluster: {err}") from err
            return True
        with _loopback_only():
            ray.init(address="local", num_cpus=self.workers, num_gpus=0,
                     include_dashboard=False, log_to_driver=False,
                     logging_level=logging.WARNING)
        return True

    def map_unordered(self, fn, tasks):
        tasks = list(tasks)
        if not tasks:
            return
        ray = self._ray
        started = self._connect()
        pending: list = []
        try:
            remote = ray.remote(fn).options(
                num_cpus=1, runtime_env={"env_vars": {k: "1" for k in THREAD_VARS}})
            todo = iter(tasks)
            pending = [remote.remote(t) for t in itertools.islice(todo, self.workers)]
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                for ref in ready:
                    pending.extend(remote.remote(t) for t in itertools.islice(todo, 1))
                    yield ray.get(ref)
        finally:
            for ref in pending:  # an error or interrupt: stop what is still in flight
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            if started:
                ray.shutdown()


def make_executor(kind: str = "local", workers: int = 1, address: str | None = None
                  ) -> Executor:
    """The executor for ``kind``, ``workers`` and ``address``
    (``address`` only for ``ray``)."""
    if kind == "local":
        if address is not None:
            raise ScenarioError("address", address, "needs executor='ray'")
        return SerialExecutor() if workers == 1 else LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(workers, address)
    raise ValueError(f"unknown executor {kind!r} (known: {', '.join(EXECUTORS)})")


# ----------------------------------------------------------------------------- trial files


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


# ----------------------------------------------------------------------------- aggregates


def mean_ci(values) -> dict:
    """Mean and 95% normal-approximation half width 1.96 * std(ddof=1) / sqrt(N) of
    values (N,) or (N, B) along axis 0; N = 1 gives width 0.  Returns lists for (N, B)."""
    a = np.asarray(values, dtype=float)
    n = a.shape[0]
    m = a.mean(axis=0)
    h = 1.96 * a.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.zeros_like(m)
    if a.ndim == 1:
        return {"mean": float(m), "ci": float(h)}
    return {"mean": m.tolist(), "ci": h.tolist(), "lo": (m - h).tolist(), "hi": (m + h).tolist()}


REGRET_KEYS = ("regret", "value", "decision_error", "cumulative_regret")
"""Per-batch aggregates of two-robot sweeps only (None for one robot)."""


def _per_batch(summary: dict, key: str) -> list[float]:
    bs = summary["batches"]
    if key in ("goal_fraction", "collision_fraction"):
        raw = "goal_reached" if key == "goal_fraction" else "collisions"
        cum = [b["trajectories"] for b in bs]
        per = np.diff([0, *cum])
        return [b[raw] / max(int(d), 1) for b, d in zip(bs, per, strict=True)]
    if key == "cumulative_regret":
        return np.cumsum(_per_batch(summary, "regret")).tolist()
    return [np.nan if b.get(key) is None else b[key] for b in bs]


def _has_regret(rows: list[dict]) -> bool:
    """Every batch of every run records regret (two-robot runs)."""
    return all(b.get("regret") is not None and b.get("oracle_value") is not None
               for s in rows for b in s["batches"])


def _excess_regret(entries: list[dict], arm: str) -> tuple[dict | None, float | None]:
    """(mean_ci over trials of arm's cumulative regret minus passive's on the same trial,
    that mean / the mean over those trials of passive's oracle value summed over batches);
    (None, None) without a passive arm or paired trials."""
    by = {(e["trial"], e["arm"]): e["summary"] for e in entries}
    trials = sorted(t for t, a in by if a == arm and (t, "passive") in by)
    pairs = [(by[(t, arm)], by[(t, "passive")]) for t in trials]
    if not pairs or not _has_regret([s for pair in pairs for s in pair]):
        return None, None
    def cum(s: dict) -> float:
        c = s.get("cumulative_regret")
        return float(sum(_per_batch(s, "regret")) if c is None else c)

    diff = [cum(a) - cum(p) for a, p in pairs]
    ex = mean_ci(diff)
    oracle = float(np.mean([sum(b["oracle_value"] for b in p["batches"]) for _, p in pairs]))
    return ex, (ex["mean"] / oracle if oracle != 0 and math.isfinite(oracle) else None)


def aggregate(entries: list[dict], arms: Iterable[str] | None = None) -> dict:
    """Per arm (``arms``, default those of ``entries`` in order of appearance):
    "runs", "batch", per-batch mean / 95% CI (:func:`mean_ci`) of l1 and error_fraction,
    and for two robots (None otherwise) of goal_fraction, collision_fraction, regret,
    value, decision_error and cumulative_regret (each run's running sum of regret);
    "final": the last batch's mean / CI of each of those, goal_reach_rate and
    collision_rate, cumulative_regret (of summary["cumulative_regret"]), and with a
    "passive" arm excess_regret (mean / CI over trials of the arm's cumulative regret
    minus passive's on the same trial; 0 for passive) and excess_regret_fraction (its
    mean over the mean of passive's oracle value summed over the run's batches)."""
    if arms is None:
        arms = dict.fromkeys(e["arm"] for e in entries)
    out: dict[str, Any] = {}
    for arm in arms:
        rows = [e["summary"] for e in entries if e["arm"] == arm]
        if not rows:
            continue
        multi = rows[0]["batches"][-1]["goal_reached"] is not None
        regret = multi and _has_regret(rows)
        agg: dict[str, Any] = {"runs": len(rows),
                               "batch": [b["batch"] for b in rows[0]["batches"]]}
        keys = ("l1", "error_fraction", "goal_fraction", "collision_fraction", *REGRET_KEYS)
        for key in keys:
            on = regret if key in REGRET_KEYS else (
                multi or key not in ("goal_fraction", "collision_fraction"))
            agg[key] = mean_ci([_per_batch(s, key) for s in rows]) if on else None
        final = {key: (None if agg[key] is None else
                       mean_ci([_per_batch(s, key)[-1] for s in rows])) for key in keys}
        for key in ("goal_reach_rate", "collision_rate"):
            final[key] = mean_ci([s[key] for s in rows]) if multi else None
        cum = [s.get("cumulative_regret") for s in rows]
        if regret and all(c is not None for c in cum):  # else the running sum's last batch
            final["cumulative_regret"] = mean_ci(cum)
        ex, frac = _excess_regret(entries, arm) if regret else (None, None)
        final["excess_regret"], final["excess_regret_fraction"] = ex, frac
        agg["final"] = final
        out[arm] = agg
    return out


def batches_to_reach(aggregates: dict) -> int | None:
    """First batch at which the active arm's mean error fraction <= the passive arm's
    final mean error fraction (None if never, or an arm is missing)."""
    if "active" not in aggregates or "passive" not in aggregates:
        return None
    target = aggregates["passive"]["final"]["error_fraction"]["mean"]
    act = aggregates["active"]
    for b, m in zip(act["batch"], act["error_fraction"]["mean"], strict=True):
        if m <= target:
            return int(b)
    return None


# ----------------------------------------------------------------------------- the sweep


def run_sweep(sc: Scenario, trials: int, out: str | os.PathLike, *,
              arms: Iterable[str] = ARMS, executor: Executor | None = None,
              progress: bool = True, force: bool = False) -> dict:
    """Run ``trials`` trials of ``sc`` in each of ``arms`` (:func:`arm_overrides`; ValueError
    for an unknown one) into folder ``out``; returns sweep.json.

    Finished runs already in ``out`` (same scenario fingerprint, root seed, trial seed and
    arm settings) are reused, whichever arms the sweep that made them had; a folder
    holding a sweep of another scenario or seed raises ScenarioError (``out``) unless
    ``force``, which discards the sweep files there first.
    sweep.json = {"scenario", "scenario_file", "seed", "trials", "arms" (in the order
    given), "fingerprint", "entries" (trial, seed, arm, summary; sorted by trial, then arm
    in the order of ``arms``), "aggregates" (per arm, :func:`aggregate`),
    "batches_to_reach" (active vs passive, None without both), "reused", "versions",
    "timings"}.
    """
    from tqdm import tqdm

    from proactive.runs.folder import versions

    arms = check_arms(arms)
    if trials < 1:
        raise ScenarioError(sc.source or sc.name, "trials", f"must be >= 1, got {trials}")
    t0 = time.perf_counter()
    out = Path(out)
    executor = executor if executor is not None else SerialExecutor()
    fp = fingerprint(sc)
    seeds = trial_seeds(sc.seed, trials)
    _prepare(out, sc, fp, force)
    tdir = out / "trials"

    settings = {arm: json.loads(_dump(arm_settings(sc, arm))) for arm in arms}
    done: dict[tuple[int, str], dict] = {}
    for t, s in enumerate(seeds):
        for arm in arms:
            rec = _read_trial(tdir, t, arm)
            if rec is not None and rec.get("fingerprint") == fp and rec.get("seed") == s \
                    and rec.get("arm") == arm and rec.get("trial") == t \
                    and rec.get("settings") == settings[arm]:
                done[(t, arm)] = rec
    reused = len(done)
    tasks = [(sc, t, s, arm) for t, s in enumerate(seeds) for arm in arms
             if (t, arm) not in done]
    with tqdm(total=len(arms) * trials, initial=reused, desc=f"sweep {sc.name}", unit="run",
              file=sys.stderr, disable=not progress, leave=False, dynamic_ncols=True) as bar:
        for rec in executor.map_unordered(_run_task, tasks):
            done[(rec["trial"], rec["arm"])] = _write_trial(tdir, rec, fp, sc.seed)
            bar.update(1)

    order = {arm: i for i, arm in enumerate(arms)}
    records = [done[k] for k in sorted(done, key=lambda k: (k[0], order[k[1]]))]
    entries = [{"trial": r["trial"], "seed": r["seed"], "arm": r["arm"],
                "summary": r["summary"]} for r in records]
    aggs = aggregate(entries, arms)
    doc = {"scenario": sc.name, "scenario_file": sc.source, "seed": sc.seed, "trials": trials,
           "arms": list(arms), "fingerprint": fp, "entries": entries, "aggregates": aggs,
           "batches_to_reach": batches_to_reach(aggs), "reused": reused,
           "versions": versions()}
    doc["timings"] = {"total": time.perf_counter() - t0,
                      "workers": getattr(executor, "workers", None)}
    _atomic_write(out / "sweep.json", lambda fh: fh.write(json.dumps(_jsonable(doc), indent=1)
                                                          + "\n"))
    return json.loads(json.dumps(_jsonable(doc)))
