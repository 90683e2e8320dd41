"""Pick the loop a scenario asks for (``loop.algorithm``, one or two robots)."""

from __future__ import annotations

from proactive.planner.loops import RunOutput, run_batch
from proactive.planner.multi import run_joint_batch, run_multi
from proactive.planner.single import run_single, run_update


def run_scenario(sc, progress=None) -> RunOutput:
    """Run scenario ``sc`` on the discrete backend and return what the loop produced."""
    alg, two = sc.loop.algorithm, sc.robot1 is not None
    if alg == "batch":
        return run_joint_batch(sc, progress) if two else run_batch(sc, progress)
    if alg == "multi":
        return run_multi(sc, progress)
    if alg == "single":
        return run_single(sc, progress)
    return run_update(sc, progress)
