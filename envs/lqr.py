"""Discrete-time linear-quadratic regulators (LQR): linear dynamics, quadratic cost, known optimum.

A linear policy ``a = -K s`` is optimal for an LQR, and the optimal gain ``K*`` follows from the
discrete algebraic Riccati equation, so an LQR measures how close a linear-policy learner gets to
the best policy in its own class -- the question Islam (2015, §3.1) asks of the linear policies of
the thesis MDPs, which have no closed-form optimum. See Bertsekas, *Dynamic Programming and
Optimal Control*, Vol. I, §4.1 (the Riccati equation) and Fazel et al. (2018), "Global Convergence
of Policy Gradient Methods for the Linear Quadratic Regulator" (policy gradients on LQR).

Importing :mod:`sb3_dpg_envs` registers (all with ``noise_std = 0.1``, ``s₀ ~ N(0, I)``, actions
in ``[-5, 5]^m``, ``Q = I``, ``R = I`` and a 50-step time limit):

- ``LQR1D-v0``: ``n = m = 1``, the integrator ``s' = s + a + w``;
- ``LQR2D-v0``: ``n = m = 2``, a sheared integrator ``A = [[1, 0.2], [0, 1]]``, ``B = I``;
- ``LQR4D-v0``: ``n = 4``, ``m = 2``, two lightly damped coupled oscillators (spectral radius
  0.96), each action pushing one oscillator's second coordinate;
- ``LQR-v0``: the generic family, ``gym.make("LQR-v0", n=3, m=2, matrix_seed=0)`` (random
  ``A`` scaled to spectral radius 0.95, random ``B``; these are the defaults) or
  ``gym.make("LQR-v0", A=..., B=..., Q=..., R=...)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np
import scipy.linalg

from .base import BatchMDP, _check_finite, _check_non_negative, _check_positive

__all__ = [
    "LQR",
    "LQR_ENV_IDS",
    "LQRParameters",
    "LQRSolution",
    "expected_cost",
    "fitted_gain",
    "gain_of",
    "lqr_parameters",
    "optimal_gain",
    "relative_gain_error",
]

START_DISTRIBUTIONS = ("normal", "uniform")


@dataclass(frozen=True)
class LQRParameters:
    """
    Everything the Riccati and Lyapunov equations need from an LQR.

    :param A: state matrix, ``(n, n)``
    :param B: input matrix, ``(n, m)``
    :param Q: state cost, ``(n, n)``, symmetric positive semi-definite
    :param R: action cost, ``(m, m)``, symmetric positive definite
    :param noise_std: ``σ_w``, the standard deviation of each coordinate of the process noise
    :param start_covariance: ``E[s₀ s₀ᵀ]`` of the start distribution (its mean is 0), ``(n, n)``
    """

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    noise_std: float
    start_covariance: np.ndarray

    @property
    def n(self) -> int:
        """:return: the state dimension"""
        return int(self.A.shape[0])

    @property
    def m(self) -> int:
        """:return: the action dimension"""
        return int(self.B.shape[1])


class LQRSolution(NamedTuple):
    """
    The optimum of a discounted LQR.

    :param gain: ``K*``, ``(m, n)``: the optimal policy is ``a = -K* s``
    :param discounted_cost: ``E[Σ_t γ^t (s_tᵀ Q s_t + a_tᵀ R a_t)]`` under ``K*``, from the start
        distribution, over an infinite horizon and without the action box (the optimal discounted
        return is its negative)
    :param value_matrix: ``P``, the Riccati solution: the optimal cost-to-go is ``sᵀ P s`` plus a
        constant from the noise
    """

    gain: np.ndarray
    discounted_cost: float
    value_matrix: np.ndarray


def random_matrices(n: int, m: int, matrix_seed: int, spectral_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Draw a random LQR system: ``A`` Gaussian, rescaled to the given spectral radius, and ``B``
    Gaussian with entries of variance ``1/n`` (so that ``B a`` is of the order of ``a``).

    :param n: state dimension
    :param m: action dimension
    :param matrix_seed: seed of the draw
    :param spectral_radius: largest eigenvalue modulus of ``A`` (below 1: stable without control)
    :return: ``(A, B)``
    """
    rng = np.random.default_rng(matrix_seed)
    A = rng.standard_normal((n, n))
    radius = float(np.max(np.abs(np.linalg.eigvals(A))))
    A *= spectral_radius / radius if radius > 0 else 1.0
    B = rng.standard_normal((n, m)) / np.sqrt(n)
    return A, B


def _square_matrix(name: str, value: Any, size: int) -> np.ndarray:
    matrix = _check_finite(name, value)
    matrix = matrix.reshape(1, 1) if matrix.ndim == 0 else matrix
    if matrix.shape != (size, size):
        raise ValueError(f"{name} must have shape ({size}, {size}), got {matrix.shape}")
    if not np.allclose(matrix, matrix.T):
        raise ValueError(f"{name} must be symmetric, got {matrix.tolist()}")
    return matrix


class LQR(BatchMDP):
    """
    A discrete-time linear-quadratic regulator with Gaussian process noise.

    - Dynamics ``s' = A s + B a + w``, ``w ~ N(0, noise_std² I)``.
    - Reward ``r = -(sᵀ Q s + aᵀ R a)`` on the state the action is taken in (always ``<= 0``).
    - Start ``s₀ ~ N(0, start_scale² I)`` (``start="normal"``) or uniform in
      ``[-start_scale, start_scale]^n`` (``start="uniform"``).
    - Actions in the box ``[-action_bound, action_bound]^m``, clipped. The box is several units
      wide so that the optimal policy of the unconstrained problem rarely leaves it (for the
      registered systems, ``|K* s|`` exceeds 5 for none of 10⁵ start states): the Riccati gain is
      then the optimum of the clipped problem too, up to those rare states.
    - Observations: the state itself, in an **unbounded** box ``(-∞, ∞)^n``. The noise is
      Gaussian, so no finite box contains every state; clipping the state into one would make
      the dynamics non-linear and the Riccati solution no longer the optimum, and a "large"
      finite box would only invite feature maps that tile it (RBF centres) to spend their
      centres on states that never occur. Linear features (``features="linear"``) need no
      bounds; RBF features need ``features_kwargs=dict(low=..., high=...)``.
    - Episodes end only by the time limit of the registration (``horizon`` steps by default).

    Either pass the matrices (``A`` and ``B``; ``Q`` and ``R`` default to identities) or their
    sizes ``n``, ``m`` and a ``matrix_seed`` for random ones (see :func:`random_matrices`).

    :param A: state matrix ``(n, n)``
    :param B: input matrix ``(n, m)``
    :param Q: state cost ``(n, n)``, symmetric positive semi-definite (default ``I``)
    :param R: action cost ``(m, m)``, symmetric positive definite (default ``I``)
    :param n: state dimension of a random system (without ``A``; default 3)
    :param m: action dimension of a random system (default ``min(n, 2)``)
    :param matrix_seed: seed of the random ``A`` and ``B`` (not of the episodes: ``reset(seed=...)``)
    :param spectral_radius: spectral radius of a random ``A``
    :param noise_std: ``σ_w`` of the process noise (0 makes the dynamics deterministic)
    :param start: ``"normal"`` or ``"uniform"``
    :param start_scale: standard deviation (normal) or half-width (uniform) of each start coordinate
    :param action_bound: half-width of the action box
    :param render_mode: ``None`` or ``"rgb_array"`` (the first one or two state coordinates in
        ``[-render_bound, render_bound]``)
    """

    horizon: ClassVar[int] = 50
    #: Half-width of the square the picture of ``render`` shows (states outside sit on its edge).
    render_bound: ClassVar[float] = 4.0

    def __init__(
        self,
        A: Any = None,
        B: Any = None,
        Q: Any = None,
        R: Any = None,
        *,
        n: int | None = None,
        m: int | None = None,
        matrix_seed: int = 0,
        spectral_radius: float = 0.95,
        noise_std: float = 0.1,
        start: str = "normal",
        start_scale: float = 1.0,
        action_bound: float = 5.0,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(render_mode)
        if A is None:
            if B is not None:
                raise ValueError("Pass both A and B, or neither (then n, m and matrix_seed draw random ones)")
            n_random = 3 if n is None else int(n)
            m_random = min(n_random, 2) if m is None else int(m)
            if n_random < 1 or m_random < 1:
                raise ValueError(f"A random LQR needs n >= 1 and m >= 1, got n={n!r}, m={m!r}")
            radius = _check_positive("spectral_radius", spectral_radius)
            A, B = random_matrices(n_random, m_random, matrix_seed, radius)
        elif B is None:
            raise ValueError("Pass B together with A")
        A = _check_finite("A", A)
        A = A.reshape(1, 1) if A.ndim == 0 else A
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be a square matrix, got shape {A.shape}")
        n_states = A.shape[0]
        B = _check_finite("B", B)
        B = B.reshape(n_states, -1) if B.ndim < 2 else B
        if B.ndim != 2 or B.shape[0] != n_states:
            raise ValueError(f"B must have shape ({n_states}, m), got {B.shape}")
        if (n is not None and int(n) != n_states) or (m is not None and int(m) != B.shape[1]):
            raise ValueError(f"n={n}, m={m} disagree with A {A.shape} and B {B.shape}")
        n_actions = B.shape[1]
        Q = np.eye(n_states) if Q is None else _square_matrix("Q", Q, n_states)
        R = np.eye(n_actions) if R is None else _square_matrix("R", R, n_actions)
        if np.min(np.linalg.eigvalsh(Q)) < -1e-12:
            raise ValueError(f"Q must be positive semi-definite, got {Q.tolist()}")
        if np.min(np.linalg.eigvalsh(R)) <= 0:
            raise ValueError(f"R must be positive definite, got {R.tolist()}")
        if start not in START_DISTRIBUTIONS:
            raise ValueError(f"start must be one of {START_DISTRIBUTIONS}, got {start!r}")
        self.A, self.B, self.Q, self.R = A, B, Q, R
        self.noise_std = _check_non_negative("noise_std", noise_std)
        self.start = start
        self.start_scale = _check_non_negative("start_scale", start_scale)
        self.action_bound = _check_positive("action_bound", action_bound)
        # Transposed once: the batch step multiplies rows of states and actions from the right.
        self._A_t, self._B_t = np.ascontiguousarray(A.T), np.ascontiguousarray(B.T)
        infinite = np.full(n_states, np.inf)
        bound = np.full(n_actions, self.action_bound)
        self._init_spaces(-infinite, infinite, -bound, bound)

    @property
    def parameters(self) -> LQRParameters:
        """:return: the matrices, the noise and the start covariance, for :func:`optimal_gain`"""
        variance = self.start_scale**2 if self.start == "normal" else self.start_scale**2 / 3.0
        return LQRParameters(self.A, self.B, self.Q, self.R, self.noise_std, variance * np.eye(self.obs_dim))

    def render(self) -> np.ndarray | None:
        """
        Draw the state as a marker: on a strip for one dimension, in a square of its first two
        coordinates otherwise, over ``[-render_bound, render_bound]`` (the observation box is unbounded).

        :return: an ``(H, W, 3)`` uint8 image with ``render_mode="rgb_array"``, else None
        """
        if self.render_mode != "rgb_array":
            return None
        height, width = (32, 256) if self.obs_dim == 1 else (160, 160)
        image = np.full((height, width, 3), 255, dtype=np.uint8)
        if self._states is None:
            return image
        place = np.clip((self._states[0, :2] + self.render_bound) / (2 * self.render_bound), 0.0, 1.0)
        col = int(place[0] * (width - 1))
        row = height // 2 if self.obs_dim == 1 else int((1.0 - place[1]) * (height - 1))
        image[max(row - 3, 0) : row + 4, max(col - 3, 0) : col + 4] = (200, 30, 30)
        return image

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """
        Draw start states from the start distribution.

        :param n: number of states
        :param rng: random generator
        :return: array of shape ``(n, obs_dim)``
        """
        if self.start == "normal":
            return self.start_scale * rng.standard_normal((n, self.obs_dim))
        return rng.uniform(-self.start_scale, self.start_scale, size=(n, self.obs_dim))

    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """
        ``r = -(sᵀ Q s + aᵀ R a)``.

        :param states: array of shape ``(n, obs_dim)``
        :param actions: array of shape ``(n, act_dim)``, inside the action box
        :return: array of shape ``(n,)``
        """
        return -(np.einsum("ij,jk,ik->i", states, self.Q, states) + np.einsum("ij,jk,ik->i", actions, self.R, actions))

    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        next_states = states @ self._A_t + actions @ self._B_t
        if self.noise_std > 0.0:
            next_states += self.noise_std * rng.standard_normal(next_states.shape)
        return next_states


# ----------------------------------------------------------------------------------------------
# The optimum and the gain a model applies
# ----------------------------------------------------------------------------------------------


def lqr_parameters(env_or_params: LQRParameters | LQR | gym.Env | str) -> LQRParameters:
    """
    :param env_or_params: :class:`LQRParameters`, an :class:`LQR` env (wrapped or not) or its
        registered id
    :return: the parameters of that LQR
    """
    if isinstance(env_or_params, LQRParameters):
        return env_or_params
    env = gym.make(env_or_params) if isinstance(env_or_params, str) else env_or_params
    unwrapped = getattr(env, "unwrapped", env)
    if not isinstance(unwrapped, LQR):
        raise TypeError(f"Expected an LQR environment or LQRParameters, got {type(unwrapped).__name__}")
    return unwrapped.parameters


def optimal_gain(env_or_params: LQRParameters | LQR | gym.Env | str, gamma: float = 0.99) -> LQRSolution:
    """
    The optimal gain of the discounted, infinite-horizon LQR, from the discrete algebraic Riccati
    equation (Bertsekas, *Dynamic Programming and Optimal Control*, Vol. I, §4.1).

    Discounting by ``γ`` is the undiscounted problem for ``(√γ A, √γ B)``: the cost-to-go
    ``V(s) = sᵀ P s + c`` satisfies ``P = Q + γAᵀPA - γ²AᵀPB (R + γBᵀPB)⁻¹ BᵀPA``, and
    ``K* = γ (R + γBᵀPB)⁻¹ BᵀPA``. The noise does not change ``K*`` (certainty equivalence); it
    adds ``γ σ_w² tr(P) / (1 - γ)`` to the cost.

    :param env_or_params: the LQR (see :func:`lqr_parameters`)
    :param gamma: discount factor in ``(0, 1]`` (1 needs ``noise_std = 0`` for a finite cost)
    :return: ``K*`` (the policy is ``a = -K* s``), the optimal discounted cost from the start
        distribution (no action box), and ``P``
    """
    params = lqr_parameters(env_or_params)
    if not 0.0 < gamma <= 1.0:
        raise ValueError(f"gamma must be in (0, 1], got {gamma}")
    root = np.sqrt(gamma)
    P = scipy.linalg.solve_discrete_are(root * params.A, root * params.B, params.Q, params.R)
    gain = np.linalg.solve(params.R + gamma * params.B.T @ P @ params.B, gamma * params.B.T @ P @ params.A)
    return LQRSolution(gain, _cost_from_value_matrix(P, params, gamma), P)


def _cost_from_value_matrix(P: np.ndarray, params: LQRParameters, gamma: float) -> float:
    """:return: ``tr(P Σ₀) + γ σ² tr(P) / (1 - γ)``, the discounted cost of a policy with cost-to-go matrix ``P``"""
    cost = float(np.trace(P @ params.start_covariance))
    if params.noise_std > 0.0:
        cost += np.inf if gamma >= 1.0 else gamma * params.noise_std**2 * float(np.trace(P)) / (1.0 - gamma)
    return cost


def expected_cost(
    env_or_params: LQRParameters | LQR | gym.Env | str, gain: np.ndarray, gamma: float = 0.99, horizon: int | None = None
) -> float:
    """
    The exact expected cost ``E[Σ_{t<H} γ^t (s_tᵀ Q s_t + a_tᵀ R a_t)]`` of the linear policy
    ``a = -K s`` from the start distribution, without the action box.

    With a horizon, the state covariance ``Σ_{t+1} = (A - BK) Σ_t (A - BK)ᵀ + σ² I`` is iterated;
    without one, the discounted Lyapunov equation ``P = Q + KᵀRK + γ (A - BK)ᵀ P (A - BK)`` is
    solved (infinite when ``√γ (A - BK)`` is not stable).

    :param env_or_params: the LQR (see :func:`lqr_parameters`)
    :param gain: ``K``, ``(m, n)``
    :param gamma: discount factor (1 with a horizon gives the undiscounted return's negative)
    :param horizon: number of steps ``H``, or ``None`` for an infinite horizon
    :return: the expected cost (the expected return is its negative)
    """
    params = lqr_parameters(env_or_params)
    gain = np.asarray(gain, dtype=np.float64).reshape(params.m, params.n)
    closed_loop = params.A - params.B @ gain
    step_cost = params.Q + gain.T @ params.R @ gain
    if horizon is None:
        if np.max(np.abs(np.linalg.eigvals(np.sqrt(gamma) * closed_loop))) >= 1.0:
            return float("inf")
        P = scipy.linalg.solve_discrete_lyapunov(np.sqrt(gamma) * closed_loop.T, step_cost)
        return _cost_from_value_matrix(P, params, gamma)
    covariance, noise = params.start_covariance, params.noise_std**2 * np.eye(params.n)
    cost, discount = 0.0, 1.0
    for _ in range(int(horizon)):
        cost += discount * float(np.trace(step_cost @ covariance))
        covariance = closed_loop @ covariance @ closed_loop.T + noise
        discount *= gamma
    return cost


def gain_of(model: Any) -> np.ndarray:
    """
    The linear gain ``K`` (``a = -K s``) that an sb3-dpg model with
    ``policy_kwargs=dict(features="linear", features_kwargs=dict(bias=False))`` applies.

    The policy acts in the normalised box: ``u = W s`` with ``W = model.policy.weight_matrix``
    (``(m, n)``), clipped to ``[-1, 1]^m`` and mapped affinely onto the action box,
    ``a = c + h ⊙ u`` (:meth:`~sb3_dpg.common.policies.LinearPolicy.to_env_actions`). For a box
    centred at 0 (``c = 0``) and inside it, ``a = diag(h) W s``, so ``K = -diag(h) W``.

    :param model: an sb3-dpg algorithm (or its ``LinearPolicy``) with bias-free linear features
    :return: ``K``, ``(m, n)``
    """
    from sb3_dpg.common.features import LinearFeatures  # lazily: sb3_dpg imports this package

    policy = getattr(model, "policy", model)
    feature_map = getattr(policy, "feature_map", None)
    if not isinstance(feature_map, LinearFeatures) or feature_map.bias:
        raise ValueError(
            "gain_of needs an sb3-dpg policy on bias-free linear features: "
            "policy_kwargs=dict(features='linear', features_kwargs=dict(bias=False)); "
            f"got {type(feature_map).__name__}{' with a bias' if getattr(feature_map, 'bias', False) else ''}. "
            "For any other model, fitted_gain estimates the gain from its actions."
        )
    if np.any(policy.action_centre != 0.0):
        raise ValueError(f"The action box is centred at {policy.action_centre}, not 0: the policy is affine, not linear")
    return -(policy.action_half_width[:, None] * policy.weight_matrix)


def fitted_gain(act: Callable[[np.ndarray], np.ndarray], states: np.ndarray) -> np.ndarray:
    """
    The least-squares linear gain of any policy: ``K = argmin Σ_i ‖a_i + K s_i‖²`` over the given
    states. For a linear policy inside its action box it is the policy's own gain; for a
    non-linear one (an MLP) it is the best linear description of it on those states.

    :param act: maps states ``(N, n)`` to actions ``(N, m)`` (e.g. deterministic ``predict``)
    :param states: ``(N, n)``, ``N >= n``, e.g. draws from the start distribution
    :return: ``K``, ``(m, n)``
    """
    states = np.asarray(states, dtype=np.float64)
    actions = np.asarray(act(states), dtype=np.float64).reshape(len(states), -1)
    solution, *_ = np.linalg.lstsq(states, -actions, rcond=None)
    return solution.T


def relative_gain_error(gain: np.ndarray, optimal: np.ndarray) -> float:
    """
    :param gain: a gain ``K``
    :param optimal: the optimal gain ``K*``
    :return: ``‖K - K*‖_F / ‖K*‖_F`` (0 at the optimum, 1 for ``K = 0``)
    """
    gain, optimal = np.asarray(gain, dtype=np.float64), np.asarray(optimal, dtype=np.float64)
    if gain.shape != optimal.shape:
        raise ValueError(f"The gains have different shapes: {gain.shape} and {optimal.shape}")
    scale = np.linalg.norm(optimal)
    if scale == 0.0:
        raise ValueError(
            "The optimal gain is zero (no state cost, or actions without effect), so a relative error is "
            "undefined: compare np.linalg.norm(gain - optimal) instead."
        )
    return float(np.linalg.norm(gain - optimal) / scale)


# ----------------------------------------------------------------------------------------------
# Registrations (made by sb3_dpg_envs/__init__.py)
# ----------------------------------------------------------------------------------------------

#: Two lightly damped oscillators, (s₀, s₁) and (s₂, s₃), each driven through its second coordinate
#: and coupled to the other (s₁ ← 0.1 s₂, s₃ ← 0.1 s₀); spectral radius 0.96, controllable.
_COUPLED_OSCILLATORS = (
    (0.95, 0.2, 0.0, 0.0),
    (-0.2, 0.95, 0.1, 0.0),
    (0.0, 0.0, 0.9, 0.3),
    (0.1, 0.0, -0.3, 0.9),
)

#: ``(id, kwargs)`` of the registered LQRs; every one has ``LQR.horizon`` steps.
REGISTRATIONS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("LQR1D-v0", {"A": ((1.0,),), "B": ((1.0,),)}),
    ("LQR2D-v0", {"A": ((1.0, 0.2), (0.0, 1.0)), "B": ((1.0, 0.0), (0.0, 1.0))}),
    ("LQR4D-v0", {"A": _COUPLED_OSCILLATORS, "B": ((0.0, 0.0), (1.0, 0.0), (0.0, 0.0), (0.0, 1.0))}),
    ("LQR-v0", {}),  # a random system: n = 3, m = 2, matrix_seed = 0 unless given
)

#: Registered ids of the LQR family.
LQR_ENV_IDS: tuple[str, ...] = tuple(env_id for env_id, _ in REGISTRATIONS)
