"""EM planning: Toussaint & Storkey (ICML 2006), thesis Sect. 3.1.1.

The infinite-horizon discounted MDP is read as a mixture of finite-time MDPs with
time prior P(T) = (1 - gamma) gamma^T that emit a binary reward only at their final
step, with P(r=1 | s, a) = (R - min R) / (max R - min R).  Maximising the
likelihood of reward P(r=1; pi) over the policy by EM gives, per iteration,

* E-step (truncated at the horizon H), with P_pi = sum_a diag(pi[:, a]) P[a]:
  forward  alpha_0 = start,              alpha_{t+1} = P_pi.T @ alpha_t,
  backward beta_0 = sum_a pi * P(r|s,a), beta_{tau+1} = P_pi @ beta_tau,
  alpha_hat = sum_{t<H} gamma^t alpha_t, beta_hat = sum_{tau<H} gamma^tau beta_tau;
* M-step: pi_new(a|s) ∝ pi_old(a|s) [P(r|s,a) + gamma sum_s' P(s'|s,a) beta_hat(s')]
  at every state with alpha_hat(s) > 0 (the factor alpha_hat(s) of the paper's update
  cancels in the per-state normalisation).

The result is a stochastic policy.  A state keeps its current policy when

* it is never reached from the start distribution within H - 1 steps
  (alpha_hat(s) = 0), or
* no reward is reachable from it within H steps (the bracket is 0 for every action):
  this is thesis Remark 3.1.1 -- with a short horizon and a sparse reward, far states
  keep the (uniform) initial policy, whose argmax is the first action, Stay.

Speed: the union sparsity pattern of the P[a] is built once; each iteration only
refills its values to form P_pi (one sparse product), and the messages are summed by
Horner's rule, beta_hat = beta_0 + gamma P_pi (beta_0 + gamma P_pi (...)), so the
H - 1 backward steps are H - 1 calls of scipy's CSR kernel over nnz(union) entries,
each accumulating into a copy of beta_0 in place.  Policies are held action-major
(A, S) inside the loop.  The forward messages only decide *where* alpha_hat > 0, which
depends on the support of pi alone (up to floating-point underflow), so they are
recomputed only when that support
changes, and never when ``start`` has full support (then alpha_hat >= alpha_0 > 0).
The likelihood uses the identity
sum_{T<H} P(T) alpha_T . beta_0 = (1 - gamma) start . beta_hat  (alpha_T . beta_0 =
start . beta_T), exact for the truncated mixture T < H.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix, diags, identity, vstack
from scipy.sparse.linalg import splu

from proactive.sim.joint import FactoredModel

try:  # scipy's compiled CSR/CSC mat-vec kernels (private, stable since scipy 0.x)
    from scipy.sparse._sparsetools import csc_matvec as _csc_matvec
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover
    _csr_matvec = _csc_matvec = None

#: Largest S for which policy_value uses a sparse direct solve (larger: fixed point).
DIRECT_MAX_STATES = 4096


@dataclass
class EMResult:
    pi: np.ndarray  # (S, A) stochastic policy, rows sum to 1
    V: np.ndarray  # (S,) exact value of pi under the original reward R
    likelihood: np.ndarray  # (Z,) P(r=1; pi) of the policy entering each iteration
    iterations: int
    seconds: float  # wall time of the EM iterations (setup included, V excluded)


def reward_probability(R: np.ndarray) -> np.ndarray:
    """P(r=1 | s, a) (S, A): R rescaled to [0, 1]; all zeros when R is constant."""
    R = np.asarray(R, dtype=float)
    lo, hi = R.min(), R.max()
    if hi <= lo:
        return np.zeros_like(R)
    return (R - lo) / (hi - lo)


def policy_matrix(P: Sequence[csr_matrix], pi: np.ndarray) -> csr_matrix:
    """P_pi (S, S) = sum_a diag(pi[:, a]) P[a]."""
    out = diags(pi[:, 0]) @ P[0]
    for a in range(1, len(P)):
        out = out + diags(pi[:, a]) @ P[a]
    return csr_matrix(out)


def _discounted_sum(step, x0: np.ndarray, gamma: float, horizon: int) -> np.ndarray:
    """sum_{t<H} gamma^t x_t with x_{t+1} = step(x_t)."""
    x = np.asarray(x0, dtype=float)
    out = x.copy()
    g = 1.0
    for _ in range(horizon - 1):
        x = step(x)
        g *= gamma
        out += g * x
    return out


def forward_messages(P_pi: csr_matrix, start: np.ndarray, gamma: float,
                     horizon: int) -> np.ndarray:
    """alpha_hat (S,) = sum_{t<H} gamma^t alpha_t, alpha_0 = start, alpha_{t+1} = P_pi.T alpha_t.

    alpha_t(s) is the probability of being in s at time t: mass moves along P_pi's
    rows, alpha_{t+1}(s') = sum_s P_pi[s, s'] alpha_t(s).
    """
    PT = P_pi.T
    return _discounted_sum(lambda a: PT @ a, start, gamma, horizon)


def backward_messages(P_pi: csr_matrix, beta0: np.ndarray, gamma: float,
                      horizon: int) -> np.ndarray:
    """beta_hat (S,) = sum_{tau<H} gamma^tau beta_tau, beta_{tau+1} = P_pi beta_tau."""
    return _discounted_sum(lambda b: P_pi @ b, beta0, gamma, horizon)


def _csr_add(M: csr_matrix, x: np.ndarray, out: np.ndarray) -> None:
    """out += M @ x for a canonical CSR M, in place: scipy's own CSR kernel without the
    per-call checks and allocation of ``M @ x``, which at a few thousand states cost as
    much as the product itself."""
    if _csr_matvec is None:  # pragma: no cover - scipy moved its private kernels
        out += M @ x
    else:
        _csr_matvec(M.shape[0], M.shape[1], M.indptr, M.indices, M.data, x, out)


def _csc_add(M: csr_matrix, x: np.ndarray, out: np.ndarray) -> None:
    """out += M.T @ x in place (scipy's CSC kernel on M's arrays)."""
    if _csc_matvec is None:  # pragma: no cover
        out += M.T @ x
    else:
        _csc_matvec(M.shape[1], M.shape[0], M.indptr, M.indices, M.data, x, out)


def _matvec(M: csr_matrix, x: np.ndarray, out: np.ndarray) -> np.ndarray:
    """out = M @ x in place."""
    out.fill(0.0)
    _csr_add(M, x, out)
    return out


def _canonical(m) -> csr_matrix:
    m = csr_matrix(m, dtype=float, copy=True)
    m.sum_duplicates()  # sorted indices, no duplicates
    return m


class _Messages:
    """P_pi = sum_c diag(W[c]) M_c for a policy, on the union sparsity pattern of the
    M_c, refilled in place: for per-action matrices M_a = P[a] and W = pi.T; for a joint
    floor's SlotModel the slot blocks M_c = B_c and W = model.weights(pi).T.

    Policies are kept action-major, piT (A, S), so that sums over actions add whole
    rows.  The refill is one sparse product, data = G @ W.ravel(), with G (nnz(union),
    C S) holding M_c[s, s'] at (entry of (s, s'), c S + s): each entry sums its C terms
    in the order c = 0, 1, ...  Every product uses scipy's CSR/CSC kernels in place
    (_matvec), so an EM iteration allocates only a few (A, S) arrays.
    """

    def __init__(self, P):
        self.model = P if isinstance(P, FactoredModel) else None
        mats = [_canonical(m) for m in (P.blocks() if self.model is not None else P)]
        S, C = mats[0].shape[0], len(mats)
        pattern = _canonical(sum(csr_matrix((np.ones(m.nnz), m.indices, m.indptr),
                                            shape=(S, S)) for m in mats))
        key = self._keys(pattern)
        rows = np.concatenate([np.searchsorted(key, self._keys(m)) for m in mats])
        cols = np.concatenate([c * S + np.repeat(np.arange(S, dtype=np.int64),
                                                 np.diff(m.indptr))
                               for c, m in enumerate(mats)])
        self.G = _canonical(coo_matrix((np.concatenate([m.data for m in mats]),
                                        (rows, cols)), shape=(pattern.nnz, C * S)))
        self.P_pi = csr_matrix((np.zeros(pattern.nnz), pattern.indices, pattern.indptr),
                               shape=(S, S))
        self.S, self.A = S, (P.A if self.model is not None else C)
        self.stack = None if self.model is not None else vstack(mats, format="csr")
        self._gM = csr_matrix((np.zeros(pattern.nnz), pattern.indices, pattern.indptr),
                              shape=(S, S))  # gamma P_pi
        self._x, self._y = np.empty(S), np.empty(S)

    @staticmethod
    def _keys(m: csr_matrix) -> np.ndarray:
        rows = np.repeat(np.arange(m.shape[0], dtype=np.int64), np.diff(m.indptr))
        return rows * m.shape[1] + m.indices

    def set_policy(self, piT: np.ndarray) -> csr_matrix:
        """Refill and return P_pi (S, S) for the action-major policy piT (A, S)."""
        if self.model is not None:
            w = self.model.weights(piT.T).T.ravel()  # (C S,) slot-major
        else:
            w = np.ascontiguousarray(piT, dtype=float).ravel()
        _matvec(self.G, w, self.P_pi.data)
        return self.P_pi

    def expect_T(self, v: np.ndarray) -> np.ndarray:
        """(A, S): sum_s' P(s'|s, a) v(s')."""
        if self.model is not None:
            return self.model.expect_T(v)
        return _matvec(self.stack, v, np.empty(self.A * self.S)).reshape(self.A, self.S)

    def _horner(self, kernel, M_data: np.ndarray, x0: np.ndarray, gamma: float,
                horizon: int) -> np.ndarray:
        """sum_{t<H} gamma^t M^t x0 = x0 + gamma M (x0 + gamma M (...)): H - 1 steps
        y = x0 + (gamma M) x, each one kernel call accumulating into a copy of x0."""
        x, y = self._x, self._y
        x[:] = x0
        if horizon > 1:
            gM = self._gM
            np.multiply(M_data, gamma, out=gM.data)
            for _ in range(horizon - 1):
                y[:] = x0
                kernel(gM, x, y)
                x, y = y, x
        return x.copy()

    def backward(self, beta0: np.ndarray, gamma: float, horizon: int) -> np.ndarray:
        """backward_messages on the current P_pi."""
        return self._horner(_csr_add, self.P_pi.data, beta0, gamma, horizon)

    def forward(self, start: np.ndarray, gamma: float, horizon: int) -> np.ndarray:
        """forward_messages on the current P_pi."""
        return self._horner(_csc_add, self.P_pi.data, start, gamma, horizon)


def _evaluate(P_pi: csr_matrix, r: np.ndarray, gamma: float, tol: float) -> np.ndarray:
    """Solve (I - gamma P_pi) V = r: a sparse direct solve for small S, else fixed-point
    steps V <- r + gamma P_pi V until the sup-norm error bound
    gamma / (1 - gamma) |V_new - V| <= tol * max(1, |V|)."""
    S = len(r)
    if S <= DIRECT_MAX_STATES:
        # joint states s1 * n + s2 keep P_pi banded, so the natural order factors with
        # little fill: 0.7 ms at 626 states against spsolve's 6 ms (COLAMD and checks)
        M = identity(S, format="csc") - gamma * P_pi.tocsc()
        return np.asarray(splu(M, permc_spec="NATURAL").solve(r), dtype=float)
    V = r.copy()
    while True:
        V_new = r + gamma * (P_pi @ V)
        step = np.max(np.abs(V_new - V))
        if not np.isfinite(step):
            raise ValueError("policy evaluation diverged (non-finite reward?)")
        V = V_new
        if gamma / (1.0 - gamma) * step <= tol * max(1.0, np.max(np.abs(V))):
            return V


def _evaluate_block(P_pi: csr_matrix, r: np.ndarray, gamma: float, tol: float,
                    states: np.ndarray) -> np.ndarray:
    """_evaluate's fixed-point steps on the joint states ``states`` (k,) alone, where
    every other state leads only to the collision sink and has no reward (its value
    stays 0): each entry computed as the whole steps compute it, so the same steps and
    the same value (S,), bit for bit."""
    k = len(states)
    at = np.full(len(r), k, dtype=P_pi.indices.dtype)  # k: every other state (value 0)
    at[states] = np.arange(k)
    sub = P_pi[states]
    sub = csr_matrix((sub.data, at[sub.indices], sub.indptr), shape=(k, k + 1))
    rb = r[states]
    V = np.append(rb, 0.0)
    while True:
        V_new = rb + gamma * (sub @ V)
        step = np.max(np.abs(V_new - V[:k]))
        if not np.isfinite(step):
            raise ValueError("policy evaluation diverged (non-finite reward?)")
        V[:k] = V_new
        if gamma / (1.0 - gamma) * step <= tol * max(1.0, np.max(np.abs(V_new))):
            out = np.zeros(len(r))
            out[states] = V_new
            return out


def switched_value(P_first: csr_matrix, r_first: np.ndarray, V_after: np.ndarray,
                   trigger: np.ndarray, gamma: float, *, tol: float = 1e-10) -> np.ndarray:
    """Exact value (S,) of a policy that follows ``first`` until it has taken a step from a
    ``trigger`` state (S,) bool, and from then on a policy whose value is ``V_after``
    (sim.rollout.SwitchingPolicy).  With P_first, r_first ``first``'s transitions and
    reward, V(s) = r_first(s) + gamma sum_s' P_first(s, s') (V_after(s') if trigger(s)
    else V(s')), i.e. (I - gamma D_n P_first) V = r_first + gamma D_t P_first V_after with
    D_t = diag(trigger), D_n = I - D_t."""
    t = np.asarray(trigger, dtype=float)
    P_keep = diags(1.0 - t) @ P_first
    rhs = r_first + gamma * t * (P_first @ V_after)
    return _evaluate(P_keep.tocsr(), rhs, gamma, tol)


def policy_value(P: Sequence[csr_matrix], R: np.ndarray, gamma: float, pi: np.ndarray,
                 *, tol: float = 1e-10) -> np.ndarray:
    """Exact value (S,) of the stochastic policy pi (S, A) under reward R (S, A).

    Solves (I - gamma P_pi) V = R_pi with R_pi(s) = sum_a pi(a|s) R(s, a): a sparse direct
    solve up to DIRECT_MAX_STATES states; beyond, fixed-point steps to sup-norm error
    <= tol * max(1, |V|) (about log(tol) / log(gamma) sparse mat-vecs).
    """
    if not 0.0 <= gamma < 1.0:
        raise ValueError("gamma must lie in [0, 1)")
    return _evaluate(policy_transitions(P, pi), (pi * R).sum(axis=1), gamma, tol)


def policy_transitions(P, pi: np.ndarray) -> csr_matrix:
    """P_pi (S, S) = sum_a diag(pi[:, a]) P[a] for per-action matrices P or a joint
    floor's SlotModel (sim.joint), pi (S, A)."""
    if isinstance(P, FactoredModel):
        return PolicyEvaluator(P).transitions(pi)
    return policy_matrix(P, pi)


class PolicyEvaluator:
    """Many policies on one model (per-action matrices or a SlotModel): the union
    sparsity pattern is built once, each policy only refills P_pi's values."""

    def __init__(self, P):
        self._m = _Messages(P)
        self._block = P.block_states() if hasattr(P, "block_states") else None

    def transitions(self, pi: np.ndarray) -> csr_matrix:
        """P_pi (S, S) for pi (S, A); the returned matrix is refilled by the next call."""
        return self._m.set_policy(np.ascontiguousarray(np.asarray(pi, dtype=float).T))

    def value(self, R: np.ndarray, gamma: float, pi: np.ndarray, *,
              tol: float = 1e-10) -> np.ndarray:
        """Exact value (S,) of pi (S, A) under reward R (S, A), as policy_value."""
        if not 0.0 <= gamma < 1.0:
            raise ValueError("gamma must lie in [0, 1)")
        r = (pi * R).sum(axis=1)
        P_pi, states = self.transitions(pi), self._block
        if states is None or len(r) <= DIRECT_MAX_STATES:
            return _evaluate(P_pi, r, gamma, tol)
        off = np.ones(len(r), dtype=bool)
        off[states] = False
        if np.any(r[off]):
            return _evaluate(P_pi, r, gamma, tol)
        return _evaluate_block(P_pi, r, gamma, tol, states)


def em_plan(P: Sequence[csr_matrix], R: np.ndarray, gamma: float, *, horizon: int,
            iterations: int, start: np.ndarray | None = None,
            pi0: np.ndarray | None = None, tolerance: float = 0.0) -> EMResult:
    """Z = ``iterations`` EM iterations with message horizon H = ``horizon`` (>= 1).

    P[a] (S, S) is action a's transition matrix (rows sum to 1), A = len(P), or a joint
    floor's SlotModel (sim.joint); R (S, A);
    start (S,) is alpha_0 (default uniform; normalised); pi0 (S, A) is the initial
    policy (default uniform).  States not reached from ``start`` within H - 1 steps,
    and states with no reward within H steps, keep their policy (see module doc).
    ``tolerance`` > 0 stops after the first iteration z >= 1 whose policy raised the
    likelihood by at most ``tolerance`` times its value (EM's likelihood never falls);
    0 runs all Z iterations.
    """
    t0 = time.perf_counter()
    A, S = (P.A, P.S) if isinstance(P, FactoredModel) else (len(P), P[0].shape[0])
    R = np.asarray(R, dtype=float)
    if R.shape != (S, A):
        raise ValueError(f"R has shape {R.shape}, expected {(S, A)}")
    if not 0.0 < gamma < 1.0:
        raise ValueError("gamma must lie in (0, 1)")
    if horizon < 1 or iterations < 0 or tolerance < 0:
        raise ValueError("horizon must be >= 1, iterations >= 0 and tolerance >= 0")
    start = np.full(S, 1.0 / S) if start is None else np.asarray(start, dtype=float)
    if start.shape != (S,) or (start < 0).any() or start.sum() <= 0:
        raise ValueError("start must be a non-negative (S,) vector with positive mass")
    start = start / start.sum()
    pi = np.full((S, A), 1.0 / A) if pi0 is None else np.array(pi0, dtype=float)
    if pi.shape != (S, A) or (pi < 0).any() or (pi.sum(axis=1) <= 0).any():
        raise ValueError("pi0 must be a non-negative (S, A) array with positive rows")
    pi /= pi.sum(axis=1, keepdims=True)

    ops = _Messages(P)
    piT = np.ascontiguousarray(pi.T)  # (A, S)
    rpT = np.ascontiguousarray(reward_probability(R).T)
    reached = np.ones(S, dtype=bool)  # alpha_hat > 0
    forward = bool((start <= 0).any())  # else alpha_hat >= alpha_0 > 0 everywhere
    support = -1  # nonzeros of pi when alpha_hat was last computed
    likelihood = np.zeros(iterations)
    done = iterations
    for z in range(iterations):
        ops.set_policy(piT)
        beta_hat = ops.backward((piT * rpT).sum(axis=0), gamma, horizon)
        likelihood[z] = (1.0 - gamma) * np.sum(start * beta_hat)  # no BLAS call
        if tolerance > 0 and z > 0 and \
                likelihood[z] - likelihood[z - 1] <= tolerance * likelihood[z]:
            done = z
            break
        if forward and np.count_nonzero(piT) != support:
            # where alpha_hat > 0 depends on the support of pi only, and the update's
            # products can only shrink it, so a change shows in the count
            reached = ops.forward(start, gamma, horizon) > 0
            support = np.count_nonzero(piT)
        w = ops.expect_T(beta_hat)
        w *= gamma
        w += rpT
        w *= piT
        norm = w.sum(axis=0)
        update = reached & (norm > 0)
        np.divide(w, norm, out=piT, where=update)
    seconds = time.perf_counter() - t0
    V = _evaluate(ops.set_policy(piT), (piT * R.T).sum(axis=0), gamma, 1e-10)
    pi = np.ascontiguousarray(piT.T)
    return EMResult(pi=pi, V=V, likelihood=likelihood[:done], iterations=done, seconds=seconds)
