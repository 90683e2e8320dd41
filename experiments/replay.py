"""A sweep's trial replayed batch by batch, for the scripts that look inside one
(batch_trace.py, evpi_check.py, voi_choice.py): run from the repository root as
``python experiments/<script>.py``, which puts this folder on the import path."""

from __future__ import annotations

import argparse

from proactive.config import load_scenario
from proactive.inference.result import FitResult
from proactive.planner.multi import MultiSteps
from proactive.runs.trials import arm_scenario, trial_seeds


def trial_parser(doc: str) -> argparse.ArgumentParser:
    """The arguments every replay takes: the scenario file, --trial and --set."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--trial", type=int, required=True, help="the sweep's trial index")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="key=value, as proactive sweep --set (e.g. seed=1)")
    return ap


def trial_steps(args: argparse.Namespace) -> MultiSteps:
    """The voi arm's loop for the sweep's trial ``args.trial`` (its own trial seed)."""
    sc = load_scenario(args.scenario, overrides=args.overrides)
    return MultiSteps(arm_scenario(sc, trial_seeds(sc.seed, args.trial + 1)[args.trial], "voi"))


def replay(steps: MultiSteps, batches: int, head: bool = True) -> FitResult | None:
    """Run ``batches`` batches as the sweep does, printing each batch's probes, exact goal
    probability and regret (after a "batch b" line of its own where ``head``); the last
    fit (None for no batch)."""
    rolls, res = [], None
    for b in range(1, batches + 1):
        if head:
            print(f"batch {b}")
        chosen = steps.plan(b)
        rolls.append(steps.roll(b, chosen))
        data = steps.data(rolls)
        res = steps.fit(b, data, res)
        rec = steps.record(b, chosen, rolls[-1], data, res)
        print(f"{'  ' if head else f'batch {b}: '}{rec['probes']} probes, exact goal "
              f"probability {rec['goal_probability']:.3f}, regret {rec['regret']:.3f}")
    return res
