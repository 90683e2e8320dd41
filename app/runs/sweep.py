"""Sweeps over trials (docs/architecture.md §6 ``sweep``; thesis Figs 4.2-4.7, A.5, A.6, 3.3).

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

import json
import os
import sys
import time
from collections.abc import Iterable
from pathlib import Path

from proactive.config import Scenario, ScenarioError
from proactive.runs.aggregates import (  # noqa: F401
    REGRET_KEYS,
    aggregate,
    batches_to_reach,
    mean_ci,
)
from proactive.runs.executors import (  # noqa: F401
    EXECUTORS,
    RAY_MISSING,
    THREAD_VARS,
    Executor,
    LocalExecutor,
    RayExecutor,
    SerialExecutor,
    make_executor,
)
from proactive.runs.trial_files import (  # noqa: F401
    _atomic_write,
    _dump,
    _jsonable,
    _prepare,
    _read_trial,
    _write_trial,
    sweep_records,
)
from proactive.runs.trials import (  # noqa: F401
    ARM_FIELDS,
    ARMS,
    KNOWN_ARMS,
    _run_task,
    arm_overrides,
    arm_scenario,
    arm_settings,
    check_arms,
    fingerprint,
    run_trial,
    trial_seeds,
)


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
