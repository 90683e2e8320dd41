"""A sweep's aggregates per arm: means with 95% bands per batch, excess regret over
passive, batches to reach a level."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np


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


REGRET_KEYS = ("regret", "value", "decision_error", "cumulative_regret", "goal_probability")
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
    value, decision_error, cumulative_regret (each run's running sum of regret) and
    goal_probability (the exact expected goal reach of the batch's plans);
    "final": the last batch's mean / CI of each of those, goal_reach_rate and
    collision_rate, cumulative_regret (of summary["cumulative_regret"]),
    lowest_goal_probability (its least over every trial's batches; goal_probability and it
    are None where a run predates the key), and with a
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
        exact = regret and all(b.get("goal_probability") is not None  # None: a run that
                               for s in rows for b in s["batches"])  # predates the key
        for key in keys:
            on = regret if key in REGRET_KEYS else (
                multi or key not in ("goal_fraction", "collision_fraction"))
            on = on and (key != "goal_probability" or exact)
            agg[key] = mean_ci([_per_batch(s, key) for s in rows]) if on else None
        final = {key: (None if agg[key] is None else
                       mean_ci([_per_batch(s, key)[-1] for s in rows])) for key in keys}
        for key in ("goal_reach_rate", "collision_rate"):
            final[key] = mean_ci([s[key] for s in rows]) if multi else None
        cum = [s.get("cumulative_regret") for s in rows]
        if regret and all(c is not None for c in cum):  # else the running sum's last batch
            final["cumulative_regret"] = mean_ci(cum)
        final["lowest_goal_probability"] = (float(min(
            p for s in rows for p in _per_batch(s, "goal_probability"))) if exact else None)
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
