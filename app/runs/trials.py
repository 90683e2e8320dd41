"""One run of a sweep: trial seeds, arms (what each sets on [loop]), the scenario's
fingerprint, and running one (trial, arm)."""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Iterable
from typing import Any

import numpy as np

from proactive.config import BONUSES, EXPLORATIONS, Scenario, scenario_to_toml
from proactive.inference.activity import omega, start_distribution
from proactive.planner.world import MultiWorld
from proactive.runs.assemble import run_scenario

ARMS = ("active", "passive")
"""A sweep's default arms, in the order entries are sorted."""


KNOWN_ARMS = ("passive", "active",
              *(e for e in EXPLORATIONS if e != "bonus"),
              *(f"bonus-{b}" for b in BONUSES))
"""Every arm name :func:`arm_overrides` knows."""


ARM_FIELDS = ("active", "exploration", "bonus")
"""The ``[loop]`` fields an arm may set (normalised in :func:`fingerprint`)."""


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
