"""Robot2's built-in hidden policies (docs/architecture.md §4): the ground truth robot1 must
infer."""

from __future__ import annotations

import numpy as np

from proactive.inference.features import fixed_features, kernel_centres
from proactive.inference.policy import greedy_policy, log_softmax_policy, softmax_policy
from proactive.planner.vi import sparse_value_iteration
from proactive.sim.grid import STAY
from proactive.sim.motion import Floor


def goal_q(floor: Floor, goal: int, gamma: float) -> np.ndarray:
    """Q (n, 5) of robot2's own MDP: reward 1 for Stay on ``goal``, sinks absorbing."""
    R = np.zeros((floor.n, 5))
    R[goal, STAY] = 1.0
    _, Q, _, _ = sparse_value_iteration(floor.sparse(), R, gamma, tol=1e-12)
    return Q


def from_q(Q: np.ndarray, temperature: float) -> np.ndarray:
    """Argmax (temperature 0, ties to the earlier action) or softmax(Q / temperature)."""
    if temperature == 0:
        return greedy_policy(Q)
    return np.exp(log_softmax_policy(Q, temperature))


def goal_policy(floor: Floor, goal: int, gamma: float, temperature: float) -> np.ndarray:
    """``goal``: robot2 heads for its goal and stays there, avoiding hazards."""
    return from_q(goal_q(floor, goal, gamma), temperature)


def stuck_policy(floor: Floor, goal: int, gamma: float, temperature: float,
                 stuck_cells) -> np.ndarray:
    """``stuck``: the goal policy, except Stay with probability 1 in ``stuck_cells``."""
    pi = goal_policy(floor, goal, gamma, temperature)
    pi[list(stuck_cells)] = np.eye(5)[STAY]
    return pi


def theta_policy(floor: Floor, kernels, sigma: float, theta, temperature: float) -> np.ndarray:
    """``theta``: softmax policy of an explicit theta (K*5,) on fixed kernels."""
    F = fixed_features(floor, kernel_centres(floor, kernels), sigma)
    theta = np.asarray(theta, dtype=float)
    if temperature == 0:
        return greedy_policy(np.einsum("sal,la->sa", F, theta.reshape(-1, 5)))
    return softmax_policy(F, theta, temperature)


def single_robot_policy(floor: Floor, r2) -> np.ndarray:
    """The (n, 5) hidden policy for a single-robot scenario section ``r2`` (config.Robot2)."""
    if r2.policy == "goal":
        return goal_policy(floor, r2.goal, r2.gamma, r2.temperature)
    if r2.policy == "stuck":
        return stuck_policy(floor, r2.goal, r2.gamma, r2.temperature, r2.stuck_cells)
    if r2.policy == "theta":
        return theta_policy(floor, r2.kernels, r2.sigma, r2.theta, r2.temperature)
    raise ValueError(f"robot2.policy {r2.policy!r} depends on robot1 and needs a two-robot loop")


def fixed_theta_for_goal(floor: Floor, goal: int, gamma: float, kernels, sigma: float,
                         kappa: float, weight: float = 10.0) -> np.ndarray:
    """theta*_FIXED of Table 3.1: the thesis fits its Ch. 2 inference to the goal
    policy.  We take the MAP of the concave outcome likelihood with every free cell
    observed ``weight`` times taking the goal policy's action, under a N(0, 1) prior,
    at temperature ``kappa``.  Returns (K*5,)."""
    from proactive.inference.data import Transitions
    from proactive.inference.laplace import fit_laplace

    F = fixed_features(floor, kernel_centres(floor, kernels), sigma)
    cells = np.flatnonzero(floor.free)
    label = goal_policy(floor, goal, gamma, 0.0)[cells].argmax(axis=1)
    data = Transitions(cells, F[cells], np.ones((len(cells), 5)), label,
                       np.full(len(cells), weight), len(cells))
    W = F.shape[2] * 5
    return fit_laplace(data, kappa, "outcome", mu0=np.zeros(W), nu0=1.0).mu


def mobile_policy(floor: Floor, r2) -> np.ndarray:
    """``repulsive`` / ``attracted`` (Table 3.1) / ``reactive``: pi2 over joint states (n*n, 5).

    Q(s, a) = theta*_FIXED . phi_fixed(s2, a) + theta_mobile[a] phi_mobile(s1, s2, a),
    fixed kernels r2.kernels of width r2.sigma, mobile kernel of width
    r2.mobile_sigma, theta_mobile = r2.mobile_theta (-|.| for repulsive, +|.| for
    attracted, as given for reactive), softmax at r2.temperature.
    """
    from proactive.inference.features import joint_features

    kappa = r2.temperature if r2.temperature > 0 else 1.0
    theta_fixed = fixed_theta_for_goal(floor, r2.goal, r2.gamma, r2.kernels, r2.sigma, kappa)
    mob = np.asarray(r2.mobile_theta, dtype=float)
    if r2.policy == "attracted":
        mob = np.abs(mob)
    elif r2.policy == "repulsive":
        mob = -np.abs(mob)
    F = joint_features(floor, kernel_centres(floor, r2.kernels), r2.sigma, r2.mobile_sigma)
    theta = np.concatenate([theta_fixed, mob])
    return softmax_policy(F, theta, kappa)


def joint_robot_policy(floor: Floor, r2) -> np.ndarray:
    """robot2's hidden policy over joint states (n*n, 5) for a two-robot scenario."""
    if r2.policy in ("repulsive", "attracted", "reactive"):
        return mobile_policy(floor, r2)
    return np.tile(single_robot_policy(floor, r2), (floor.n, 1))
