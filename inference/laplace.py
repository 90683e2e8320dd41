"""The default estimator: MAP under a Gaussian prior, uncertainty from curvature.

Maximises  L(theta) - |theta - mu0|^2 / (2 nu0^2)  by Newton's method with
Levenberg damping (which copes with the indefinite Hessians of the ``exact``
likelihood) on the analytic gradient and Hessian, then takes
nu = sqrt(diag(H^-1)), H the Hessian of the negative log posterior at the MAP
(the Laplace approximation), so nu is a real posterior width that Omega
(Eq. 4.1) can use.

The ``exact`` likelihood is a log of a mixture and has local optima, so for it we
start from the concave ``outcome`` fit and from every candidate in ``starts`` (the
last batch's posterior in the loops), and keep the highest posterior.
"""

from __future__ import annotations

import time

import numpy as np

from proactive.inference.data import Transitions
from proactive.inference.likelihood import derivatives
from proactive.inference.prior import Coupling, coupled
from proactive.inference.result import FitError, FitResult


def _newton(fgh, x: np.ndarray, max_iterations: int, gtol: float):
    """Levenberg-damped Newton minimisation of f with gradient and Hessian from ``fgh``.

    The damping lam is raised until H + lam I is positive definite and the step
    decreases f, and lowered after every accepted step, so near a maximum of the
    posterior it is plain Newton.  Returns (x, f, iterations, converged, path).
    """
    f, g, H = fgh(x)
    eye = np.eye(len(x))
    lam, path = 0.0, [x.copy()]
    for it in range(1, max_iterations + 1):
        if np.max(np.abs(g)) <= gtol:
            down = _descent_from_saddle(fgh, x, f, H)
            if down is None:
                return x, f, it - 1, True, path
            x, f, g, H = down
            path.append(x.copy())
            continue
        for _ in range(60):
            A = H + lam * eye
            try:
                np.linalg.cholesky(A)  # positive definite?
            except np.linalg.LinAlgError:
                lam = max(10.0 * lam, 1e-6 * (1.0 + np.abs(np.diag(H)).max()))
                continue
            step = -np.linalg.solve(A, g)
            if lam == 0.0 and -(g @ step) <= 1e-12 * (1.0 + abs(f)):
                # the Newton decrement: f cannot fall further than rounding at a maximum
                return x, f, it - 1, True, path
            f_new, g_new, H_new = fgh(x + step)
            if np.isfinite(f_new) and f_new <= f + 1e-4 * (g @ step):
                break
            lam = max(10.0 * lam, 1e-6 * (1.0 + np.abs(np.diag(H)).max()))
        else:
            return x, f, it, False, path
        x, f, g, H = x + step, f_new, g_new, H_new
        lam /= 10.0
        path.append(x.copy())
    return x, f, max_iterations, bool(np.max(np.abs(g)) <= gtol), path


def _descent_from_saddle(fgh, x: np.ndarray, f: float, H: np.ndarray):
    """Where the gradient vanishes but H is not positive definite (a saddle of the exact
    likelihood's mixture, not a minimum of f): (x, f, g, H) a step along the most negative
    curvature that lowers f, or None at a minimum (or where no such step lowers f)."""
    try:
        np.linalg.cholesky(H)
        return None
    except np.linalg.LinAlgError:
        pass
    w, V = np.linalg.eigh(H)
    v = V[:, 0]
    for t in 0.5 ** np.arange(11):
        for sign in (1.0, -1.0):
            y = x + sign * t * v
            f_y, g_y, H_y = fgh(y)
            if np.isfinite(f_y) and f_y < f - 1e-9 * (1.0 + abs(f)):
                return y, f_y, g_y, H_y
    return None


def prior_precision(nu0, W: int, coupling: Coupling | None = None
                    ) -> tuple[np.ndarray, np.ndarray | None]:
    """(P (W, W), prec (W,) or None): the prior's precision matrix and, for the independent
    prior, its diagonal."""
    if coupled(coupling):
        return coupling.precision(np.broadcast_to(np.asarray(nu0, dtype=float), (W,))), None
    prec = np.broadcast_to(1.0 / np.asarray(nu0, dtype=float) ** 2, (W,))
    return np.diag(prec), prec


def _map(data: Transitions, start: np.ndarray, kappa: float, kind: str, mu0: np.ndarray,
         nu0, max_iterations: int, tol: float, coupling: Coupling | None = None):
    """MAP from ``start``: minimises the negative log posterior (prior N(mu0, diag(nu0^2)),
    nu0 a number or one width per weight, its interaction weights correlated by
    ``coupling``)."""
    P, prec = prior_precision(nu0, len(start), coupling)

    def fgh(th):
        L, g, H = derivatives(data, th, kappa, kind)
        d = th - mu0
        Pd = prec * d if prec is not None else P @ d
        return -L + 0.5 * Pd @ d, -g + Pd, -H + P

    return _newton(fgh, np.array(start, dtype=float), max_iterations, tol)


def fit_laplace(data: Transitions, kappa: float, kind: str, *, mu0: np.ndarray, nu0,
                starts: list[np.ndarray] | None = None, max_iterations: int = 500,
                tol: float = 1e-6, progress=None, outcome_start: bool = True,
                coupling: Coupling | None = None) -> FitResult:
    """MAP + Laplace fit from each of ``starts`` (default: the prior mean mu0); the prior
    is N(mu0, diag(nu0^2)) with nu0 a number or one width per weight (W,), its
    interaction weights correlated by ``coupling`` (inference.prior; None: independent).

    For ``exact`` the candidates are the concave ``outcome`` fit (from mu0; not with
    ``outcome_start`` false, for a fit warm-started where it was) and the given starts
    (e.g. the last batch's posterior); theta = mu0 itself is not one, since from there
    Newton on the mixture likelihood often ends in a poor mode.
    """
    t0 = time.perf_counter()
    W = data.F.shape[2] * data.F.shape[1]
    mu0 = np.broadcast_to(np.asarray(mu0, dtype=float), (W,)).copy()
    starts = [np.array(s, dtype=float) for s in (starts or [])]
    if kind == "exact" and (outcome_start or not starts):
        starts.insert(0, _map(data, mu0, kappa, "outcome", mu0, nu0, max_iterations, tol,
                              coupling)[0])
    elif not starts:
        starts = [mu0]
    found = []
    for s in starts:
        x, f, nit, ok, path = _map(data, s, kappa, kind, mu0, nu0, max_iterations, tol,
                                   coupling)
        if progress is not None:
            progress.update(1)
        if np.isfinite(f) and all(f < g[1] - 1e-9 for g in found):
            found.append((x, f, nit, ok, path))
    if not found:
        raise FitError(f"laplace: the {kind} posterior is not finite from any start")
    P = prior_precision(nu0, W, coupling)[0]

    def cov_at(th):
        H = -derivatives(data, th, kappa, kind)[2] + P
        try:
            Linv = np.linalg.inv(np.linalg.cholesky(H))
        except np.linalg.LinAlgError:
            return None
        return Linv.T @ Linv

    def nu_at(th):
        c = cov_at(th)
        return np.full(W, np.nan) if c is None else np.sqrt(np.diag(c))

    # the best start's end first, then each earlier best: the first that is a maximum
    # (Newton can stop on a saddle of the exact likelihood's mixture)
    for candidate in reversed(found):
        cov = cov_at(candidate[0])
        if cov is not None:
            x, f, nit, ok, path = candidate
            break
    else:
        raise FitError("laplace: the Hessian at the MAP is not positive definite from any "
                       "start; the fit did not reach a maximum")
    nu = np.sqrt(np.diag(cov))
    thetas = np.array(path)

    def history() -> dict[str, np.ndarray]:  # for plots; computed when first asked for
        return {"mu": thetas, "nu": np.array([nu_at(th) for th in thetas[:-1]] + [nu]),
                "loglik": np.array([derivatives(data, th, kappa, kind, hessian=False)[0]
                                    for th in thetas])}

    L = derivatives(data, x, kappa, kind, hessian=False)[0]
    out = FitResult(mu=x, nu=nu, loglik=L, iterations=nit, converged=ok, estimator="laplace",
                    likelihood=kind, seconds=time.perf_counter() - t0, history=history,
                    info={"log_posterior": float(-f), "starts": len(starts)}, cov=cov)
    return out.check_finite()
