"""Shapes that the plots and the replay both draw: one geometry, two renderers."""

from __future__ import annotations

import numpy as np

SHAFT = [6, 5, 1, 0]
"""Indices of an arrow outline's shaft, a convex quad (counter-clockwise)."""
HEAD = [4, 3, 2]
"""Indices of an arrow outline's head, a triangle (counter-clockwise)."""


def arrow_outline(centre: np.ndarray, direction: np.ndarray, length: np.ndarray, *,
                  head: np.ndarray, half_shaft: np.ndarray | float,
                  half_head: np.ndarray | float, start: float = 0.0) -> np.ndarray:
    """Arrow outlines (m, 7, 2): from ``centre + start * direction`` (centre (m, 2),
    direction a unit (2,)) ``length`` (m,) long, the last ``head`` (m,) of it the head.
    Points: tail left, shaft end left, head left, tip, head right, shaft end right, tail
    right (left of the direction of travel first); SHAFT and HEAD split it into convex
    pieces."""
    centre = np.atleast_2d(np.asarray(centre, dtype=float))
    length = np.broadcast_to(np.asarray(length, dtype=float), centre.shape[:1])
    head = np.broadcast_to(np.asarray(head, dtype=float), length.shape)
    hs = np.broadcast_to(np.asarray(half_shaft, dtype=float), length.shape)
    hh = np.broadcast_to(np.asarray(half_head, dtype=float), length.shape)
    zero, neck = np.zeros_like(length), length - head
    along = start + np.stack([zero, neck, neck, length, neck, neck, zero], axis=1)
    across = np.stack([hs, hs, hh, zero, -hh, -hs, -hs], axis=1)
    d = np.asarray(direction, dtype=float)
    left = np.array([-d[1], d[0]])
    return centre[:, None, :] + along[..., None] * d + across[..., None] * left
