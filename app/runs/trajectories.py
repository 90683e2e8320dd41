"""Trajectory files (docs/architecture.md §6): ``.npz``, never pickled.

``states`` int (D, T+1) of robot2's cells for a single robot, or (D, T+1, 2) with
columns (robot1, robot2); optional ``actions1`` int (D, T).
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from proactive.config import ScenarioError
from proactive.sim.motion import Floor


def save_trajectories(path: str | os.PathLike, states: np.ndarray, **extra: np.ndarray) -> None:
    """Write a trajectory file (extra arrays, e.g. ``actions1``, alongside ``states``)."""
    np.savez_compressed(path, states=np.asarray(states, dtype=np.int64),
                        **{k: np.asarray(v) for k, v in extra.items() if v is not None})


def load_trajectories(path: str | os.PathLike, floor: Floor, robots: int = 1) -> np.ndarray:
    """Read and check ``states`` from a trajectory file; bad input -> ScenarioError."""
    file = os.fsdecode(path)
    try:
        with np.load(Path(file), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
        raise ScenarioError(file, "-", f"not a readable .npz trajectory file ({err})") from None
    if "states" not in arrays:
        raise ScenarioError(file, "states", f"missing array (found: {sorted(arrays) or 'none'})")
    states = check_states(arrays["states"], floor, file, robots)
    if "actions1" in arrays:
        a1 = arrays["actions1"]
        if a1.shape != states.shape[:2] or not np.issubdtype(a1.dtype, np.integer) or (
                a1.size and (a1.min() < 0 or a1.max() > 4)):
            raise ScenarioError(file, "actions1", f"expected int actions 0..4 of shape (D, T) = "
                                f"{(states.shape[0], states.shape[1] - 1)}, got "
                                f"{tuple(a1.shape)} {a1.dtype}")
    return states


def check_states(states: np.ndarray, floor: Floor, file: str = "<array>", robots: int = 1
                 ) -> np.ndarray:
    """``states`` (D, T+1) or, for two robots, (D, T+1, 2) as int64, checked against the
    floor; bad input -> ScenarioError(file, "states", ...)."""
    states = np.asarray(states)
    want = "(D, T+1)" if robots == 1 else "(D, T+1, 2)"
    ok_shape = (states.ndim == 2 if robots == 1 else states.ndim == 3 and states.shape[2] == 2)
    if not ok_shape or states.shape[0] < 1 or states.shape[1] < 2:
        raise ScenarioError(file, "states", f"expected shape {want} with D >= 1 and T+1 >= 2, "
                            f"got {tuple(states.shape)}")
    if not np.issubdtype(states.dtype, np.integer):
        raise ScenarioError(file, "states", f"expected integer cells, got dtype {states.dtype}")
    bad = (states < 0) | (states >= floor.n)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ScenarioError(file, "states", f"cell {int(states[idx])} at index {idx} is off the "
                            f"floor (cells 0..{floor.n - 1})")
    on_shelf = floor.shelf[states]
    if on_shelf.any():
        idx = tuple(int(i) for i in np.argwhere(on_shelf)[0])
        raise ScenarioError(file, "states", f"cell {int(states[idx])} at index {idx} is a shelf")
    return states.astype(np.int64)
