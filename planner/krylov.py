"""BiCGSTAB for robot1's policy evaluations on large joint floors: M x = b with
M = I - gamma P_pi (S, S) sparse.

SciPy's BiCGSTAB takes its shadow residual from the first residual, b itself.  A reward
lives on the goal's joint states only, so b is zero almost everywhere, and the residual
soon lies where b is zero: the shadow's product with it vanishes and the method breaks
down (a third of voi's solves on a 16 x 16 factory floor), leaving the system to a GMRES
as costly as every BiCGSTAB together.  A dense random shadow residual (the same one for
every system of a size, so every solve is deterministic) does not break down there.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.linalg.blas import daxpy as axpy

RESTARTS = 3
"""Breakdowns (a vanishing shadow product) a solve restarts from before it gives up."""


@lru_cache(maxsize=4)
def shadow(size: int) -> np.ndarray:
    """The shadow residual (size,) for systems of ``size`` unknowns: standard normal,
    seeded by the size."""
    r = np.random.default_rng(size).standard_normal(size)
    r.setflags(write=False)
    return r


def bicgstab(M, b: np.ndarray, atol: float, x0: np.ndarray | None = None,
             maxiter: int = 2000) -> tuple[np.ndarray, bool]:
    """(x, converged): x (S,) with |b - M x|_2 <= atol, from x0 (default 0), by BiCGSTAB
    with the shadow residual ``shadow(S)`` (after a breakdown, the residual of then).
    The vector updates run in place (BLAS axpy), a pass over memory each."""
    x = np.zeros(len(b)) if x0 is None else np.array(x0, dtype=float)
    r = b - M @ x if x0 is not None else np.array(b, dtype=float)
    rt = shadow(len(b))
    tol2 = atol * atol
    p, s = np.zeros_like(x), np.empty_like(x)
    restarts, it = 0, 0
    while it < maxiter and float(r @ r) > tol2:
        rho_prev = alpha = omega = 1.0
        v = np.zeros_like(x)
        p[:] = 0.0
        while it < maxiter:
            it += 1
            rho = float(rt @ r)
            if rho == 0.0 or omega == 0.0:
                break
            beta = (rho / rho_prev) * (alpha / omega)
            axpy(v, p, a=-omega)  # p = r + beta (p - omega v)
            p *= beta
            p += r
            v = M @ p
            alpha = rho / float(rt @ v)
            np.copyto(s, r)
            axpy(v, s, a=-alpha)  # s = r - alpha v
            if float(s @ s) <= tol2:
                axpy(p, x, a=alpha)
                return x, True
            t = M @ s
            tt = float(t @ t)
            omega = float(t @ s) / tt if tt > 0.0 else 0.0
            axpy(p, x, a=alpha)
            axpy(s, x, a=omega)
            np.copyto(r, s)
            axpy(t, r, a=-omega)  # r = s - omega t
            rho_prev = rho
            if float(r @ r) <= tol2:
                return x, True
        restarts += 1
        if restarts > RESTARTS:
            break
        rt = r.copy()
    r = b - M @ x
    return x, bool(float(r @ r) <= tol2)
