"""proactive: active policy inference on a physics-grounded factory floor.

The entry points of scenario scripts::

    import proactive
    sc = proactive.load_scenario("scenarios/ch4-multi.toml", overrides={"loop.batches": 3})
    run = proactive.run(sc, out="runs/ch4")     # a Run: summary, paths, trajectories, ...
    run.replay(); run.video()                   # physics runs
    doc = proactive.sweep(sc, trials=10, out="runs/ch4-sweep")

Every user mistake raises :class:`ScenarioError` with a one-line message.  The
subpackages are ``proactive.sim`` (the floor, motion models, MuJoCo), ``proactive.inference``
(robot2's policy from its cells), ``proactive.planner`` (robot1's planners and the loops),
``proactive.runs`` (run folders, sweeps), ``proactive.viz`` (plots, replay, video).
"""

from proactive.threads import one_blas_thread as _one_blas_thread

_one_blas_thread()  # before numpy loads, where it can (every subpackage import runs this first)

__version__ = "0.3.0"

_API = {
    "load_scenario": "proactive.api", "scenario_from_dict": "proactive.config",
    "run": "proactive.api", "sweep": "proactive.api", "plan": "proactive.api",
    "infer": "proactive.api", "Run": "proactive.api", "open_run": "proactive.api",
    "ScenarioError": "proactive.config", "Scenario": "proactive.config",
    "Floor": "proactive.config", "Robot1": "proactive.config", "Robot2": "proactive.config",
    "Inference": "proactive.config", "Loop": "proactive.config",
    "Physics": "proactive.config", "Patch": "proactive.config",
    "builtin_scenarios": "proactive.api", "scenario_schema": "proactive.config",
    "generate_floor": "proactive.generate", "generate_floors": "proactive.generate",
    "parallel_env": "proactive.runs.assemble",
}
__all__ = sorted(_API)


def __getattr__(name: str):
    """The API names, imported on first use (``import proactive`` itself stays light)."""
    if name in _API:
        import importlib

        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'proactive' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
