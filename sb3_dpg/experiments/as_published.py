"""
The thesis's experiments as its author's MATLAB code ran them, beside the corrected algorithms.

R. Islam, "Improving Convergence of Deterministic Policy Gradient Algorithms in Reinforcement
Learning", UCL 2015, chapter 4, was produced by MATLAB code published with it
(github.com/Riashat/Policy-Gradient-Reinforcement-Learning, one folder per algorithm and MDP). That
code differs from the thesis's text, and from this project's algorithms, in ways that decide
several of the thesis's claims. This module rebuilds the code's procedure out of the project's
pieces, one switch at a time, so that each difference can be turned on alone:

===================  ============================================  =================================================
switch               corrected (this project)                      as published (the code)
===================  ============================================  =================================================
``noise``            ``a = μ(s) + σ N(0, 1)``                      ``a = μ(s) + σ U[0, 1)`` (one-sided, mean σ/2)
``width``            RBF width from the centres' spacing           RBF width ``= σ`` (``Kernels_State(sigma)``)
``centres``          a grid, ``θ₀ = 0``                            random centres (25 / 25 / 100), ``θ₀ ~ U[±0.1]``
``baseline``         ``ψ(s) = [φ(s), 1]``                          none
``critic_features``  ``(a - μ(s)) φ(s)``                           ``a φ(s)`` (``PhiSA``)
``critic``           LSTD-Q on ``ψ(s')``, γ, ridge 0.03, κ = 0.9   next *row* as successor, γ = 0.98, ridge 1e-5
``estimator``        the critic fitted on the trial's transitions  fresh start states and re-drawn actions
``rejection``        every step is taken                           a step is undone if the return estimate falls
``evaluation``       10 greedy episodes                            ``H`` rollouts; under rejection the kept estimate
``mdp``              the thesis's text (``ToyMDP-v0`` ...)         the code's (``ToyMDPAsPublished-v0`` ...)
``constants``        tuned σ and step sizes, normalised actions    the code's σ, step formulas and constants
===================  ============================================  =================================================

The first nine are fields of :class:`Procedure`, read by :class:`AsPublishedDPG` and
:class:`AsPublishedSPG` (subclasses of :class:`~sb3_dpg.dpg.DPG` and :class:`~sb3_dpg.spg.SPG`);
``mdp`` and ``constants`` choose the environment and the constructor arguments. The author's
estimator (``Rho_Integrator.m``, ``pg_gradient.m``, ``TD.m``): 10 start states × 10 behaviour
actions (weight 1/100 each) and the trajectory's ``H - 1`` successor states × 10 fresh actions
(weight 1 each, a sum), the critic refitted by ``TD.m`` on each block with rewards ``r(s)`` from the
MDP's reward function, ``g = Σ weight · ∇μ (∇μᵀ w)``; the natural direction is ``w`` fitted on
the successor states with one fresh action each (``QFunctionLeastSquares.m``).

Command line (``python -m sb3_dpg.experiments.as_published --help``)::

    python -m sb3_dpg.experiments.as_published reproduce 4-22 --out results/as-published/fig-4-22
    python -m sb3_dpg.experiments.as_published ablation --claims 1,2,3,4 --out results/as-published/ablation
    python -m sb3_dpg.experiments.as_published matrix results/as-published/ablation
    python -m sb3_dpg.experiments.as_published levels
    python -m sb3_dpg.experiments.as_published saved path/to/Policy-Gradient-Reinforcement-Learning
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import hashlib
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import sb3_dpg
from sb3_dpg.common.callbacks import GreedyEvalCallback, copy_training_env, summarise_evaluation
from sb3_dpg.common.evaluation import Evaluation, GreedyEvaluator, batch_dynamics_of
from sb3_dpg.common.features import FeatureMap
from sb3_dpg.common.lstd import CriticFit, LSTDQCritic
from sb3_dpg.common.step_rules import (
    AdaptiveInitialSchedule,
    ClassicalMomentum,
    DecaySchedule,
    DirectionEstimate,
    EstimateFn,
    GradientAscent,
    ModifiedSchedule,
    StepRule,
    StepUpdate,
)
from sb3_dpg.dpg import DPG
from sb3_dpg.dpg.policies import LinearDeterministicPolicy
from sb3_dpg.experiments import configurations
from sb3_dpg.spg import SPG
from sb3_dpg.spg.policies import LinearGaussianPolicy

if TYPE_CHECKING:
    import pandas as pd

# ============================================================================================ noise


class BlockUniformNoise:
    """
    One-sided uniform behaviour noise ``σ·U[0, 1)``, the author's ``action + sigma*rand(size(action))``
    (``AgentFunctions.m``, every folder, DPG and SPG alike): mean ``σ/2``, never negative.

    The same interface as :class:`~sb3_dpg.common.noise.BlockNormalNoise`, which the learning loop
    draws from: values are drawn a block at a time and handed out a step at a time.

    :param seed: seed (or ``SeedSequence``) of the generator
    :param block_size: values drawn per call of the generator
    """

    def __init__(self, seed: int | np.random.SeedSequence | None = None, block_size: int = 512) -> None:
        if block_size < 1:
            raise ValueError(f"block_size must be >= 1, got {block_size}")
        self.generator = np.random.default_rng(seed)
        self.block_size = int(block_size)

    def rows(self, shape: tuple[int, ...], scale: float) -> Iterator[np.ndarray]:
        """
        :param shape: the shape of one step's noise, ``(n_envs, action_dim)``
        :param scale: ``σ``
        :return: an endless iterator of ``σ·u``, ``u ~ U[0, 1)`` of that shape
        """
        size = math.prod(shape)
        per_block = max(self.block_size // size, 1)
        while True:
            block = scale * self.generator.random((per_block, *shape))
            yield from block

    def sample(self, shape: tuple[int, ...], scale: float) -> np.ndarray:
        """:return: ``σ·u`` of the given shape, drawn at once"""
        return scale * self.generator.random(shape)


# ========================================================================================= features


class KernelFeatures(FeatureMap):
    """
    Gaussian kernel features on given centres, ``φ_i(s) = exp(-½ Σ_d (Δ_d(s, c_i) / w_d)²)``, as the
    author's ``GaussianKernel.m`` computes them (Islam 2015, eq. 3.2-3.3): ``exp(-d²/(2 bwidth²))``.

    ``Δ_d`` is the difference along dimension ``d``, taken the shortest way round for the
    ``periodic`` dimensions (Cart Pole's angle). A zero width is the code's ``bwidth = σ = 0``: every
    feature is ``exp(-d²/0) = exp(-∞) = 0`` (the code's ``exp(NaN)`` at ``d = 0`` exactly has
    probability zero and is given the same value), so the policy is ``μ ≡ 0`` and nothing can move it.

    :param centres: ``(n, obs_dim)``
    :param widths: one width per dimension (or one for all), ``>= 0``; all zero or all positive
    :param periodic: ``{dimension: period}``
    """

    def __init__(
        self, centres: np.ndarray, widths: float | Sequence[float] | np.ndarray, periodic: Mapping[int, float] | None = None
    ) -> None:
        centres = np.asarray(centres, dtype=np.float64)
        if centres.ndim != 2 or len(centres) < 1:
            raise ValueError(f"centres must be a non-empty (n, obs_dim) array, got shape {centres.shape}")
        widths = np.broadcast_to(np.asarray(widths, dtype=np.float64), (centres.shape[1],)).copy()
        if not (np.all(np.isfinite(widths)) and np.all(widths >= 0)) or (np.any(widths == 0) and np.any(widths > 0)):
            raise ValueError(f"widths must be finite and all zero or all positive, got {widths}")
        periods = np.zeros(centres.shape[1])
        for dimension, period in (periodic or {}).items():
            periods[int(dimension)] = float(period)
        self.centres = centres
        self.widths = widths
        self.periods = periods
        self.n_features = len(centres)
        self._zero = not np.any(widths)
        inverse_widths = np.where(widths > 0, 1.0 / np.where(widths > 0, widths, 1.0), 0.0)
        # Per dimension: the scale of an observation, the scaled centres, the scaled period (0: none).
        self._inverse_widths = inverse_widths
        self._scaled_centres = np.ascontiguousarray((centres * inverse_widths).T)
        self._scaled_periods = periods * inverse_widths

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        observations = np.asarray(observations, dtype=np.float64).reshape(-1, self.centres.shape[1])
        if self._zero:
            return np.zeros((len(observations), self.n_features))
        total: np.ndarray | None = None
        for dimension in range(self.centres.shape[1]):
            # (N, n) differences one dimension at a time: no (N, n, d) temporaries.
            difference = observations[:, dimension : dimension + 1] * self._inverse_widths[dimension]
            difference = difference - self._scaled_centres[dimension]
            period = self._scaled_periods[dimension]
            if period > 0:
                np.abs(difference, out=difference)
                np.minimum(difference, period - difference, out=difference)  # CartPole.m: min(2π - |Δ|, |Δ|)
            difference *= difference
            total = difference if total is None else np.add(total, difference, out=total)
        assert total is not None
        total *= -0.5
        return np.exp(total, out=total)

    def arrays(self) -> dict[str, np.ndarray]:
        return {"centres": self.centres, "widths": self.widths, "periods": self.periods}


class NoFeatures(FeatureMap):
    """No features at all: the author's critic has no baseline (value) term, ``ψ(s) = []``."""

    n_features = 0

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        return np.zeros((len(np.asarray(observations)), 0))


@dataclasses.dataclass(frozen=True)
class FeatureGeometry:
    """
    Where the author's code puts its RBF centres for an MDP, and how it measures distance.

    :param low: lower corner of the box the centres are drawn from (``uniform_state``)
    :param high: its upper corner
    :param n_centres: the number of random centres (``centres = 25`` / ``100`` in the run scripts)
    :param distance_scales: the distance is ``Σ_d (Δ_d / scale_d)²`` (Cart Pole: ``θ̇`` counts a half)
    :param periodic: ``{dimension: period}``
    :param grid_centres: centres per dimension of this project's grid (its figures' protocol)
    """

    low: tuple[float, ...]
    high: tuple[float, ...]
    n_centres: int
    distance_scales: tuple[float, ...]
    periodic: Mapping[int, float] = dataclasses.field(default_factory=dict)
    grid_centres: int = 20

    def grid(self) -> tuple[np.ndarray, np.ndarray]:
        """:return: this project's grid over the box and the spacing per dimension"""
        axes = [np.linspace(lo, hi, self.grid_centres) for lo, hi in zip(self.low, self.high, strict=True)]
        centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(self.low))
        spacing = (np.asarray(self.high) - np.asarray(self.low)) / max(self.grid_centres - 1, 1)
        return centres, spacing

    def random(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """:return: the code's uniformly drawn centres and the spacing of a grid of as many"""
        low, high = np.asarray(self.low), np.asarray(self.high)
        centres = rng.uniform(low, high, size=(self.n_centres, len(low)))
        per_dimension = round(self.n_centres ** (1.0 / len(low)))
        return centres, (high - low) / max(per_dimension - 1, 1)


def feature_geometry(env: gym.Env) -> FeatureGeometry:
    """
    :param env: a thesis MDP (the text's or the code's)
    :return: the author's feature geometry for it: Toy ``U[-4, 4]``, 25 centres; Grid World the
        code's box (``[0, 4]²``) or the env's, 25 centres; Cart Pole ``[-π, π] × [-4π, 4π]`` (the
        env's box for the text's MDP), 100 centres, ``Δθ`` wrapped and ``Δθ̇`` halved (``CartPole.m``)
    """
    unwrapped = env.unwrapped
    box = getattr(unwrapped, "feature_box", None)
    space = env.observation_space
    assert isinstance(space, spaces.Box)
    low, high = (tuple(float(v) for v in corner) for corner in (box if box is not None else (space.low, space.high)))
    name = type(unwrapped).__name__
    if name.startswith("CartPole"):
        return FeatureGeometry(low, high, 100, (1.0, 2.0), {0: 2.0 * np.pi}, grid_centres=10)
    if len(low) == 2:
        return FeatureGeometry(low, high, 25, (1.0, 1.0), grid_centres=5)
    return FeatureGeometry(low, high, 25, (1.0,) * len(low), grid_centres=20)


# ========================================================================================= critic


def next_row_td(features: np.ndarray, rewards: np.ndarray, gamma: float = 0.98, ridge: float = 1e-5) -> np.ndarray:
    """
    The author's ``TD.m``: the "successor" features of each row are the next row's, and the last
    row's are ones (the file's own comment: "incorrect here"); ``A = Ψᵀ(Ψ - γ Ψ_next) + λ I``,
    ``b = Ψᵀ r``, ``w = A \\ b``. Nothing is kept between calls.

    :param features: ``Ψ``, ``(N, k)``
    :param rewards: ``(N,)``
    :param gamma: the critic's own discount (the code's ``LS_gamma = 0.98``)
    :param ridge: ``λ`` (``1e-5``; ``1e-4`` in the adaptive natural Cart Pole folder)
    :return: ``w``
    """
    successor = np.empty_like(features)
    successor[:-1] = features[1:]
    successor[-1] = 1.0
    A = features.T @ (features - gamma * successor)
    A.ravel()[:: A.shape[0] + 1] += ridge
    b = features.T @ rewards
    try:
        solution = np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        solution = np.linalg.lstsq(A, b, rcond=None)[0]
    return solution if np.all(np.isfinite(solution)) else np.linalg.lstsq(A, b, rcond=None)[0]


class NextRowTDCritic(LSTDQCritic):
    """
    :func:`next_row_td` as the critic of the project's loop: the rows are the trial's transitions in
    order, ``[f_c, ψ]`` of the next row stands in for the successor's features, and no statistics
    are kept across trials. (:meth:`fit` ignores ``next_value``.)

    :param n_compatible: compatible features
    :param n_value: baseline features
    :param gamma: the critic's discount (0.98)
    :param ridge: ``λ`` (1e-5)
    """

    def __init__(self, n_compatible: int, n_value: int, gamma: float = 0.98, ridge: float = 1e-5) -> None:
        super().__init__(n_compatible, n_value, gamma=gamma, ridge=ridge, forgetting=0.0)

    def fit(
        self,
        compatible: np.ndarray,
        value: np.ndarray,
        next_value: np.ndarray,
        rewards: np.ndarray,
        sample_weights: np.ndarray | None = None,
        instruments: np.ndarray | None = None,
    ) -> CriticFit:
        if instruments is not None:
            raise ValueError(
                "the as-published critic regresses on the next row's features and takes no instruments: "
                "use critic_instruments='features'"
            )
        features = np.concatenate([compatible, value], axis=1)
        if sample_weights is not None:
            features = features * np.sqrt(sample_weights)[:, None]
            rewards = rewards * np.sqrt(sample_weights)
        solution = next_row_td(features, rewards, self.gamma, self.ridge)
        return self._finish(solution, float("nan"), False)


# ========================================================================================= policies


class _AsPublishedPolicyMixin:
    """
    The policy-side switches: actions in the env's own units (the code's ``θᵀφ(s)`` is the force, the
    Grid World action, ..., sent unclipped to the MDP, which clips as the code does), the critic's
    features and the critic itself.
    """

    n_params: int
    action_dim: int
    n_features: int
    critic: LSTDQCritic
    _constructor_kwargs: dict[str, Any]
    value_map: FeatureMap

    def _setup_as_published(self, action_units: str, critic: str, critic_gamma: float, critic_ridge: float) -> None:
        if action_units not in ("normalised", "env"):
            raise ValueError(f"action_units must be 'normalised' or 'env', got {action_units!r}")
        if critic not in ("lstdq", "next_row"):
            raise ValueError(f"critic must be 'lstdq' or 'next_row', got {critic!r}")
        self.action_units = action_units
        self.critic_kind = critic
        if critic == "next_row":
            self.critic = NextRowTDCritic(self.n_params, self.value_map.n_features, critic_gamma, critic_ridge)
            for name, array in self.critic.arrays().items():
                self._register_numpy_buffer(f"critic_{name}", array)  # type: ignore[attr-defined]
        self._constructor_kwargs.update(
            action_units=action_units, critic=critic, critic_gamma=critic_gamma, critic_ridge_as_published=critic_ridge
        )

    def to_env_actions(self, actions: np.ndarray) -> np.ndarray:
        if self.action_units == "env":
            return np.array(actions, dtype=np.float64)
        return super().to_env_actions(actions)  # type: ignore[misc]

    def row_features(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        """:return: the features the author's critic is fitted on (``PhiSA`` / ``DlogPiDTheta``)"""
        return self.compatible_features(phi, actions, mean)  # type: ignore[attr-defined]

    def gradient_rows(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        """:return: the rows ``G`` of the author's ``g = Σ weight · G (G w)`` (``GradQAction`` / ``DlogPiDTheta``)"""
        raise NotImplementedError


class AsPublishedDeterministicPolicy(_AsPublishedPolicyMixin, LinearDeterministicPolicy):
    """
    :class:`~sb3_dpg.dpg.policies.LinearDeterministicPolicy` with the author's switches.

    :param observation_space: a flat Box
    :param action_space: a flat, bounded Box
    :param lr_schedule: unused
    :param action_units: ``"normalised"`` (the project's ``[-1, 1]`` box) or ``"env"`` (the code's)
    :param critic_features: ``"compatible"``, ``(a - μ(s)) φ(s)``, or ``"action"``, the code's ``a φ(s)``
    :param critic: ``"lstdq"`` or ``"next_row"`` (:class:`NextRowTDCritic`)
    :param critic_gamma: the next-row critic's discount
    :param critic_ridge_as_published: the next-row critic's ridge
    :param kwargs: see :class:`~sb3_dpg.common.policies.LinearPolicy`
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        action_units: str = "normalised",
        critic_features: str = "compatible",
        critic: str = "lstdq",
        critic_gamma: float = 0.98,
        critic_ridge_as_published: float = 1e-5,
        **kwargs: Any,
    ) -> None:
        if critic_features not in ("compatible", "action"):
            raise ValueError(f"critic_features must be 'compatible' or 'action', got {critic_features!r}")
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)
        self.critic_features = critic_features
        self._setup_as_published(action_units, critic, critic_gamma, critic_ridge_as_published)
        self._constructor_kwargs.update(critic_features=critic_features)

    def compatible_features(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        if self.critic_features == "action":
            # ∂/∂a of a·φ(s)ᵀw is φ(s)ᵀw, as for (a - μ)·φ(s)ᵀw: the gradient g = M̂ w keeps its form.
            return (actions[:, :, None] * phi[:, None, :]).reshape(len(phi), self.n_params)
        return super().compatible_features(phi, actions, mean)

    def gradient_rows(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        # ∇θμ(s) = I_m ⊗ φ(s); the code's "Q value" is φ(s)ᵀw (GradQAction · w).
        return np.kron(np.eye(self.action_dim), phi[:, None, :]).reshape(len(phi) * self.action_dim, self.n_params)


class AsPublishedGaussianPolicy(_AsPublishedPolicyMixin, LinearGaussianPolicy):
    """
    :class:`~sb3_dpg.spg.policies.LinearGaussianPolicy` with the author's switches. The author's
    stochastic policy is ``μ(s) + σ U[0, 1)`` (``uniform_target=True``) while its score is still the
    Gaussian one, ``(a - μ)/σ² φ(s)`` (``DlogPiDTheta``).

    :param observation_space: a flat Box
    :param action_space: a flat, bounded Box
    :param lr_schedule: unused
    :param uniform_target: sample the target policy as ``μ + σ U[0, 1)``
    :param action_units: see :class:`AsPublishedDeterministicPolicy`
    :param critic: see :class:`AsPublishedDeterministicPolicy`
    :param critic_gamma: see :class:`AsPublishedDeterministicPolicy`
    :param critic_ridge_as_published: see :class:`AsPublishedDeterministicPolicy`
    :param kwargs: see :class:`~sb3_dpg.spg.policies.LinearGaussianPolicy`
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        uniform_target: bool = False,
        action_units: str = "normalised",
        critic: str = "lstdq",
        critic_gamma: float = 0.98,
        critic_ridge_as_published: float = 1e-5,
        **kwargs: Any,
    ) -> None:
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)
        self.uniform_target = bool(uniform_target)
        self._setup_as_published(action_units, critic, critic_gamma, critic_ridge_as_published)
        self._constructor_kwargs.update(uniform_target=uniform_target)

    def sample_target(self, mean: np.ndarray, rng: Any) -> np.ndarray:
        if self.uniform_target:
            return mean + self.std * rng.random(mean.shape)
        return super().sample_target(mean, rng)

    def gradient_rows(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        return self.compatible_features(phi, actions, mean)


# ======================================================================================= step rules


class AuthorAdaptiveStep(StepRule):
    """
    The code's adaptive step (``PGDeterministic.m`` of the adaptive folders; Islam 2015, eq. 2.23-2.26):
    ``Δθ = (c/√p) d / (gᵀd)`` with ``p = t + 1`` (the loops run ``p = 2 … T + 1``), no floor on
    ``gᵀd``, no sign test, no cap: ``gᵀw`` of the adaptive natural step comes from two different
    fits and can be negative, which turns the step round. Only a non-finite step is dropped (the
    base class's guard); the rejection rule is the code's only other protection.

    :param c: the scale of ``ε = c/√p``
    """

    def __init__(self, c: float = 256.0) -> None:
        super().__init__(max_step_norm=None)
        if not (math.isfinite(c) and c > 0):
            raise ValueError(f"c must be positive, got {c}")
        self.c = float(c)

    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        estimate = estimate_at(theta)
        metric = float(estimate.gradient @ estimate.direction)
        size = self.c / math.sqrt(self.t + 1) / metric if metric != 0.0 else math.inf
        return StepUpdate(size * estimate.direction, size, estimate)


class NesterovCheckMomentum(ClassicalMomentum):
    """
    The one folder whose Nesterov step looks ahead (``Momentum Based/Nesterov's Check/Code/PGDeterministic.m``):
    the gradient is taken at ``θ + μv``, ``v ← μv + α g``, and the new parameters are
    ``(θ + μv) + v``, so ``μv`` is counted twice. That loop has no rejection rule.

    :param schedule: ``α_p``
    :param momentum: ``μ``
    """

    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        velocity = np.zeros_like(theta) if self.velocity is None else self.velocity
        estimate = estimate_at(theta + self.momentum * velocity)
        alpha = self.schedule(self.t, estimate)
        self.velocity = self.momentum * velocity + alpha * estimate.direction
        return StepUpdate(self.momentum * velocity + self.velocity, alpha, estimate)


class _ShiftedModifiedSchedule(ModifiedSchedule):
    """The code's ``A/(1 + 10p/T)`` with ``p = t + 1`` (``Adaptive Start Step Only/*/PGDeterministic.m``)."""

    def _scale(self, t: int) -> float:
        return super()._scale(t + 1)


class _ShiftedAdaptiveInitialSchedule(AdaptiveInitialSchedule):
    """The code's ``A = 1/(g₁ᵀg₁)``, ``A/(1 + 10p/T)`` with ``p = t + 1`` (``Adaptive Start Step Only/aDPG``)."""

    def _scale(self, t: int) -> float:
        return super()._scale(t + 1)


def author_step_rule(kind: str, *values: float) -> StepRule:
    """
    The code's step rules, with its trial counter ``p = t + 1``.

    :param kind: ``"decay"`` (``a/(p + b)``, written ``(a/b)/(1 + p/b)`` in the code; values
        ``a, b``), ``"adaptive"`` (values ``c``), ``"momentum"`` (``v ← μv + g/(p + b)``,
        ``θ ← θ + v``: the classical momentum that every "Nesterov" folder runs, its look-ahead line
        being commented out; values ``μ, b``), ``"nesterov_check"`` (:class:`NesterovCheckMomentum`;
        values ``μ, b``), ``"modified"`` (``A/(1 + 10p/T)``; values ``A``) or
        ``"adaptive_initial"`` (the same with ``A = 1/(g₁ᵀg₁)``; no values)
    :param values: the constants
    :return: the rule
    """
    if kind == "decay":
        a, b = values
        return GradientAscent(DecaySchedule(a, b + 1.0))
    if kind == "adaptive":
        (c,) = values
        return AuthorAdaptiveStep(c)
    if kind == "momentum":
        momentum, b = values
        return ClassicalMomentum(DecaySchedule(1.0, b + 1.0), momentum=momentum)
    if kind == "nesterov_check":
        momentum, b = values
        return NesterovCheckMomentum(DecaySchedule(1.0, b + 1.0), momentum=momentum)
    if kind == "modified":
        (initial,) = values
        return GradientAscent(_ShiftedModifiedSchedule(initial))
    if kind == "adaptive_initial":
        return GradientAscent(_ShiftedAdaptiveInitialSchedule())
    raise ValueError(f"Unknown step rule {kind!r}: 'decay', 'adaptive', 'momentum', 'modified' or 'adaptive_initial'")


# ======================================================================================= procedure


@dataclasses.dataclass(frozen=True)
class Procedure:
    """
    Which parts of the learning procedure follow the author's code (see the module docstring).
    ``Procedure()`` is this project's corrected algorithm; :meth:`published` is the code's.

    :param noise: ``"gaussian"`` or ``"uniform"`` (``σ·U[0, 1)``, one-sided)
    :param width: ``"spacing"`` (RBF width from the centres' spacing) or ``"sigma"`` (width = σ)
    :param centres: ``"grid"`` (the project's grid, ``θ₀ = 0``) or ``"author"`` (the code's random
        centres and count, ``θ₀ ~ U[-0.1, 0.1]``)
    :param baseline: keep the baseline ``ψ(s) = [φ(s), 1]`` in the critic
    :param critic_features: ``"compatible"`` (``(a - μ)φ``) or ``"action"`` (``aφ``; DPG only)
    :param critic: ``"lstdq"`` or ``"next_row"`` (:class:`NextRowTDCritic`)
    :param estimator: ``"trajectory"`` (the critic on the trial's transitions) or ``"author"`` (the
        code's rows; they have no successor states, so their critic is always :func:`next_row_td`)
    :param rejection: undo a step whose return estimate is lower than the one before it
    :param evaluation: ``"loop"`` (the greedy episodes of a
        :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`) or ``"author"`` (``H`` rollouts of the
        code's ``agent.policy``, noisy for SPG; the kept estimate under rejection), what
        :class:`AsPublishedEvalCallback` reports
    """

    noise: str = "gaussian"
    width: str = "spacing"
    centres: str = "grid"
    baseline: bool = True
    critic_features: str = "compatible"
    critic: str = "lstdq"
    estimator: str = "trajectory"
    rejection: bool = False
    evaluation: str = "loop"

    def __post_init__(self) -> None:
        choices = {
            "noise": ("gaussian", "uniform"),
            "width": ("spacing", "sigma"),
            "centres": ("grid", "author"),
            "critic_features": ("compatible", "action"),
            "critic": ("lstdq", "next_row"),
            "estimator": ("trajectory", "author"),
            "evaluation": ("loop", "author"),
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"Procedure.{name} must be one of {allowed}, got {getattr(self, name)!r}")

    @classmethod
    def corrected(cls) -> Procedure:
        """:return: this project's procedure"""
        return cls()

    @classmethod
    def published(cls) -> Procedure:
        """:return: the author's procedure"""
        return cls(
            noise="uniform",
            width="sigma",
            centres="author",
            baseline=False,
            critic_features="action",
            critic="next_row",
            estimator="author",
            rejection=True,
            evaluation="author",
        )

    def switched(self, *names: str) -> Procedure:
        """
        :param names: fields of :data:`SWITCHES`
        :return: this procedure with those fields set as the author's code has them
        """
        published = Procedure.published()
        unknown = [name for name in names if name not in SWITCHES]
        if unknown:
            raise ValueError(f"Unknown switches {unknown}; choose from {SWITCHES}")
        return dataclasses.replace(self, **{name: getattr(published, name) for name in names})

    def reverted(self, *names: str) -> Procedure:
        """:return: this procedure with those fields set as this project has them"""
        corrected = Procedure.corrected()
        return dataclasses.replace(self, **{name: getattr(corrected, name) for name in names})


#: The procedure's switches, in the order of the module docstring's table.
SWITCHES: tuple[str, ...] = tuple(field.name for field in dataclasses.fields(Procedure))


# ====================================================================================== algorithms


class _AsPublishedAlgorithm:
    """
    The algorithm-side switches of :class:`Procedure`, for :class:`AsPublishedDPG` and
    :class:`AsPublishedSPG`: features, behaviour noise, the author's estimator, the rejection rule
    and the return estimates of the author's evaluation (which :class:`AsPublishedEvalCallback`
    reports). The smallest methods of the loop are overridden: ``_policy_kwargs`` (features, critic),
    ``set_random_seed`` (noise, the estimates' generator) and ``train`` (estimator, rejection).
    """

    procedure: Procedure
    policy: Any
    seed: int | None
    env: Any
    n_trials: int
    num_timesteps: int
    logger: Any
    gamma: float

    def _init_as_published(
        self,
        procedure: Procedure | None,
        action_units: str,
        n_start_states: int,
        n_row_actions: int,
        next_row_gamma: float,
        next_row_ridge: float,
        init_scale: float,
        collect_greedy: bool,
    ) -> None:
        self.procedure = Procedure.published() if procedure is None else procedure
        self.action_units = action_units
        self.n_start_states = int(n_start_states)
        self.n_row_actions = int(n_row_actions)
        self.next_row_gamma = float(next_row_gamma)
        self.next_row_ridge = float(next_row_ridge)
        self.init_scale = float(init_scale)
        self.n_rejected = 0
        self._initial_estimate: Any = None
        self._kept_estimate: Any = None
        self._rows_rng: np.random.Generator | None = None
        self._return_evaluator: GreedyEvaluator | None = None
        self._return_rng: np.random.Generator | None = None
        self._mdp_env: gym.Env | None = None
        self._mdp_cache: Any = None
        self.collect_greedy = bool(collect_greedy)
        self._collecting_greedy = False

    # ------------------------------------------------------------------ construction

    def _copy_of_mdp(self) -> gym.Env:
        """:return: a fresh copy of the training env, which the return estimates roll out on"""
        if self._mdp_env is None:
            self._mdp_env = copy_training_env(self.env)
            if self._mdp_env is None:
                raise ValueError("The as-published procedure needs the MDP: train on a DummyVecEnv or an env with a spec")
        return self._mdp_env

    def _training_gym_env(self) -> gym.Env:
        envs = getattr(self.env, "envs", None)
        return envs[0] if envs else self._copy_of_mdp()

    def _author_features(self) -> FeatureMap | dict[str, Any]:
        """:return: the policy's feature map, or ``features_kwargs`` of the project's RBF"""
        geometry = feature_geometry(self._training_gym_env())
        procedure = self.procedure
        space = self.observation_space  # type: ignore[attr-defined]
        finite_box = bool(np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high)))
        if procedure.width == "spacing" and procedure.centres == "grid":
            kwargs: dict[str, Any] = {"n_centres": geometry.grid_centres}
            if not finite_box:
                kwargs.update(low=geometry.low, high=geometry.high)
            return kwargs
        if procedure.centres == "author":
            rng = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(4)[3])
            centres, spacing = geometry.random(rng)
            periodic: Mapping[int, float] = geometry.periodic
        else:
            centres, spacing = geometry.grid()
            periodic = {}
        if procedure.width == "sigma":
            widths = self.behaviour_scale * np.asarray(geometry.distance_scales)  # type: ignore[attr-defined]
        else:
            widths = spacing
        return KernelFeatures(centres, widths, periodic)

    def _procedure_policy_kwargs(self) -> dict[str, Any]:
        procedure = self.procedure
        features = self._author_features()
        kwargs: dict[str, Any] = dict(
            action_units=self.action_units,
            critic=procedure.critic,
            critic_gamma=self.next_row_gamma,
            critic_ridge_as_published=self.next_row_ridge,
        )
        if isinstance(features, FeatureMap):
            kwargs["features"] = features
        else:
            kwargs["features_kwargs"] = features
        if not procedure.baseline:
            kwargs["value_features"] = NoFeatures()
        if procedure.centres == "author":
            kwargs["init_scale"] = self.init_scale
        return kwargs

    def set_random_seed(self, seed: int | None = None) -> None:
        """
        The base class's seeding, then the author's generators: uniform behaviour noise (the same
        seed stream as the Gaussian noise it replaces), the return estimates (the stream a
        :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback` takes by default, which
        :class:`AsPublishedEvalCallback` shares) and the rows of the author's estimator.

        :param seed: the seed
        """
        super().set_random_seed(seed)  # type: ignore[misc]
        streams = np.random.SeedSequence(seed).spawn(3)
        if self.procedure.noise == "uniform":
            self._behaviour_noise = BlockUniformNoise(streams[0])
        self._return_rng = np.random.default_rng(streams[1])
        self._rows_rng = np.random.default_rng(streams[2])

    # ------------------------------------------------------------------ the author's pieces

    def _mdp(self) -> Any:
        if self._mdp_cache is None:
            dynamics = batch_dynamics_of(self._training_gym_env())
            if dynamics is None:
                raise ValueError("The author's estimator and evaluation need an MDP with batch dynamics (the thesis's MDPs)")
            self._mdp_cache = dynamics[0]
        return self._mdp_cache

    def _noise(self, shape: tuple[int, ...]) -> np.ndarray:
        assert self._rows_rng is not None
        sigma = self.behaviour_scale  # type: ignore[attr-defined]
        draw = self._rows_rng.random if self.procedure.noise == "uniform" else self._rows_rng.standard_normal
        return sigma * draw(shape)

    def _rows(self, states: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:return: ``φ(s)``, ``μ_θ(s)`` and fresh behaviour actions on the given states"""
        phi = self.policy.feature_map(states)
        mean = self.policy.mean_actions(phi, theta)
        return phi, mean, mean + self._noise(mean.shape)

    def _row_fit(self, states: np.ndarray, phi: np.ndarray, mean: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """The author's ``TD.m`` on rows: features of the rows, rewards ``r(s)`` of the MDP; :return: ``w``"""
        policy = self.policy
        features = policy.row_features(phi, actions, mean)
        if self.procedure.baseline:
            features = np.concatenate([features, policy.value_features(states, phi)], axis=1)
        rewards = np.asarray(self._mdp().reward(states, policy.to_env_actions(actions)), dtype=np.float64)
        return next_row_td(features, rewards, self.next_row_gamma, self.next_row_ridge)[: policy.n_params]

    def _author_estimate(self, theta: np.ndarray, successors: np.ndarray) -> DirectionEstimate:
        """
        The author's gradient (``pg_gradient.m`` over ``Rho_Integrator.m``'s rows) and, for the
        natural direction, ``w`` of one more fit (``QFunctionLeastSquares.m``).

        :param theta: the parameters
        :param successors: the trajectory's successor states ``s_2 … s_H``
        :return: ``(g, d)``
        """
        assert self._rows_rng is not None
        policy = self.policy
        mdp = self._mdp()
        # Rows of the code: state index fastest (sub2ind([states actions], i, j)), so a row's
        # "next row" in TD.m is the next state with the same round of actions.
        start = np.tile(mdp.sample_initial_states(self.n_start_states, self._rows_rng), (self.n_row_actions, 1))
        blocks = ((start, 1.0 / len(start)), (np.tile(successors, (self.n_row_actions, 1)), 1.0))
        gradient = np.zeros(policy.n_params)
        for states, weight in blocks:
            phi, mean, actions = self._rows(states, theta)
            w = self._row_fit(states, phi, mean, actions)
            rows = policy.gradient_rows(phi, actions, mean)
            gradient += weight * (rows.T @ (rows @ w))
        if self.direction != "natural":  # type: ignore[attr-defined]
            return DirectionEstimate(gradient, gradient)
        phi, mean, actions = self._rows(successors, theta)
        return DirectionEstimate(gradient, self._row_fit(successors, phi, mean, actions))

    def _return_estimates(self, *thetas: np.ndarray) -> list[Evaluation]:
        """
        The code's ``estCumRwd``: ``H`` rollouts of ``H`` steps of ``agent.policy`` (greedy for DPG,
        ``μ + noise`` for SPG) from the start distribution, discounted with γ, for each parameter
        vector (all rollouts advance together, each block of ``H`` with its own θ).

        :param thetas: parameter vectors
        :return: one :class:`~sb3_dpg.common.evaluation.Evaluation` of ``H`` rollouts per vector
        """
        policy = self.policy
        env = self._copy_of_mdp()
        if self._return_evaluator is None or self._return_evaluator.env is not env:
            self._return_evaluator = GreedyEvaluator(env)
        assert self._return_evaluator.batched is not None, "the author's evaluation needs batch dynamics"
        horizon = self._return_evaluator.batched[1]
        # Row k of the batch follows θ number k // H: its weights are row k of this stack.
        weights = np.repeat(
            np.stack([theta.reshape(policy.action_dim, policy.n_features) for theta in thetas]), horizon, axis=0
        )
        rng = self._return_rng
        assert rng is not None
        stochastic = isinstance(policy, LinearGaussianPolicy)

        def act(observations: np.ndarray) -> np.ndarray:
            mean = np.einsum("kn,kmn->km", policy.feature_map(observations), weights)
            return policy.to_env_actions(policy.sample_target(mean, rng) if stochastic else mean)

        result = self._return_evaluator(act, horizon * len(thetas), self.gamma, rng)
        return [
            Evaluation(result.discounted_returns[block], result.returns[block], result.lengths[block])
            for block in (slice(k * horizon, (k + 1) * horizon) for k in range(len(thetas)))
        ]

    # ------------------------------------------------------------------ the loop

    @property
    def behaviour_scale(self) -> float:
        """:return: the behaviour noise's scale; 0 while a greedy-collecting configuration collects"""
        return 0.0 if self._collecting_greedy else super().behaviour_scale  # type: ignore[misc]

    def collect_trial(self, callback: Any) -> bool:
        """The loop's collection; with ``collect_greedy`` (vanilla DPG on Grid World) without noise."""
        self._collecting_greedy = self.collect_greedy
        try:
            return super().collect_trial(callback)  # type: ignore[misc]
        finally:
            self._collecting_greedy = False

    def train(self) -> None:
        """One trial: the loop's update or the author's, then the rejection rule if it is on."""
        procedure = self.procedure
        theta_before = self.policy.theta.copy()
        if self.n_trials == 0 and procedure.evaluation == "author":
            (self._initial_estimate,) = self._return_estimates(theta_before)
        if procedure.estimator == "author":
            self._train_author()
        else:
            super().train()  # type: ignore[misc]
        if procedure.rejection:
            self._reject_if_worse(theta_before)

    def _train_author(self) -> None:
        if self.n_envs != 1:  # type: ignore[attr-defined]
            raise ValueError("The author's estimator reads one trajectory per trial: use one env")
        batch = self._trial_buffer.batch(self.policy.value_features)  # type: ignore[attr-defined]
        if not self._check_finite(batch):  # type: ignore[attr-defined]
            return
        # The code's trajectory has H states s_1 … s_H; its successors are s_2 … s_H (trajectory_data.m).
        successors = np.asarray(batch.observations[1 : len(batch)], dtype=np.float64)
        theta = self.policy.theta
        update = self.step_rule.step(theta.copy(), lambda point: self._author_estimate(point, successors))  # type: ignore[attr-defined]
        theta += update.delta
        exploration = getattr(self, "exploration", None)
        if exploration is not None:
            exploration.end_trial()
        self.n_trials += 1
        self._n_updates += 1  # type: ignore[attr-defined]
        empty = np.zeros(0)
        fit = CriticFit(update.estimate.direction, empty, float("nan"), False)
        self._pending_diagnostics = (update, fit, len(batch))  # type: ignore[attr-defined]

    def _reject_if_worse(self, theta_before: np.ndarray) -> None:
        """
        The code's rule (``PGDeterministic.m``, ``PGStochastic.m``): estimate the return before and
        after the step, keep the new θ only if its estimate is not lower, and report the kept one.
        A momentum rule's velocity is left as it is, as in the code.
        """
        before, after = self._return_estimates(theta_before, self.policy.theta)
        if float(np.mean(after.discounted_returns)) < float(np.mean(before.discounted_returns)):
            self.policy.theta[...] = theta_before
            self.n_rejected += 1
            self._kept_estimate = before
        else:
            self._kept_estimate = after
        self.logger.record("train/rejected_steps", self.n_rejected)

    def author_evaluation(self) -> list[Evaluation]:
        """
        The author's evaluation of the current θ: the kept estimate under rejection, else fresh
        return estimates; preceded, at the first evaluation, by the estimate before learning.

        :return: the estimates to report, in order
        """
        reports = []
        if self._initial_estimate is not None:
            reports.append(self._initial_estimate)
            self._initial_estimate = None
        kept = self._kept_estimate if self.procedure.rejection else None
        reports.append(kept if kept is not None else self._return_estimates(self.policy.theta)[0])
        return reports

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_return_evaluator", "_mdp_env", "_mdp_cache"]  # type: ignore[misc]


class AsPublishedDPG(_AsPublishedAlgorithm, DPG):
    """
    :class:`~sb3_dpg.dpg.DPG` with the author's procedure, switch by switch (:class:`Procedure`).
    ``AsPublishedDPG(env, procedure=Procedure())`` learns exactly what ``DPG(env)`` learns.

    :param policy: ``"LinearPolicy"`` (:class:`AsPublishedDeterministicPolicy`), or the env
    :param env: the environment or its id
    :param procedure: the switches (default :meth:`Procedure.published`)
    :param action_units: ``"normalised"`` or ``"env"`` (the code's units: ``θᵀφ`` is the action)
    :param n_start_states: fresh start states of the author's estimator (10)
    :param n_row_actions: behaviour actions per state of the author's estimator (10)
    :param next_row_gamma: γ of the code's critic (0.98)
    :param next_row_ridge: ridge of the code's critic (1e-5)
    :param init_scale: ``θ₀ ~ U[-init_scale, init_scale]`` with the author's centres (0.1)
    :param collect_greedy: collect the trajectory with ``μ_θ`` itself (the vanilla Grid World folder's
        ``pull_trajs(@agent.policy, ...)``); the estimator's rows keep their noise
    :param kwargs: see :class:`~sb3_dpg.dpg.DPG`
    """

    policy_aliases: ClassVar[dict[str, type]] = {"LinearPolicy": AsPublishedDeterministicPolicy}

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        procedure: Procedure | None = None,
        action_units: str = "normalised",
        n_start_states: int = 10,
        n_row_actions: int = 10,
        next_row_gamma: float = 0.98,
        next_row_ridge: float = 1e-5,
        init_scale: float = 0.1,
        collect_greedy: bool = False,
        **kwargs: Any,
    ) -> None:
        self._init_as_published(
            procedure, action_units, n_start_states, n_row_actions, next_row_gamma, next_row_ridge, init_scale, collect_greedy
        )
        next_row = self.procedure.critic == "next_row" or self.procedure.estimator == "author"
        if next_row and kwargs.get("critic_instruments", "features") != "features":
            raise ValueError(
                "the author's next-row critic takes no instruments: use critic_instruments='features' "
                "with Procedure(critic='next_row') or Procedure(estimator='author')"
            )
        super().__init__(policy, env, **kwargs)

    def _policy_kwargs(self) -> dict[str, Any]:
        return {
            **super()._policy_kwargs(),
            **self._procedure_policy_kwargs(),
            "critic_features": self.procedure.critic_features,
        }


class AsPublishedSPG(_AsPublishedAlgorithm, SPG):
    """
    :class:`~sb3_dpg.spg.SPG` with the author's procedure (:class:`Procedure`). With uniform noise
    the target policy is ``μ + σ_π U[0, 1)`` (the code's ``agent.policy``), sampled on-policy.
    ``critic_features`` does not apply: the code's SPG critic uses the Gaussian score.

    :param policy: ``"LinearPolicy"`` (:class:`AsPublishedGaussianPolicy`), or the env
    :param env: the environment or its id
    :param procedure: the switches (default :meth:`Procedure.published`)
    :param action_units: see :class:`AsPublishedDPG`
    :param n_start_states: see :class:`AsPublishedDPG`
    :param n_row_actions: see :class:`AsPublishedDPG`
    :param next_row_gamma: see :class:`AsPublishedDPG`
    :param next_row_ridge: see :class:`AsPublishedDPG`
    :param init_scale: see :class:`AsPublishedDPG`
    :param collect_greedy: see :class:`AsPublishedDPG`
    :param kwargs: see :class:`~sb3_dpg.spg.SPG`
    """

    policy_aliases: ClassVar[dict[str, type]] = {"LinearPolicy": AsPublishedGaussianPolicy}

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        procedure: Procedure | None = None,
        action_units: str = "normalised",
        n_start_states: int = 10,
        n_row_actions: int = 10,
        next_row_gamma: float = 0.98,
        next_row_ridge: float = 1e-5,
        init_scale: float = 0.1,
        collect_greedy: bool = False,
        **kwargs: Any,
    ) -> None:
        self._init_as_published(
            procedure, action_units, n_start_states, n_row_actions, next_row_gamma, next_row_ridge, init_scale, collect_greedy
        )
        super().__init__(policy, env, **kwargs)

    def _policy_kwargs(self) -> dict[str, Any]:
        return {
            **super()._policy_kwargs(),
            **self._procedure_policy_kwargs(),
            "uniform_target": self.procedure.noise == "uniform",
        }


class AsPublishedEvalCallback(GreedyEvalCallback):
    """
    The evaluation a :class:`Procedure` chooses, as a callback: a
    :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback` for ``evaluation="loop"``; for ``"author"``,
    the code's return estimates (:meth:`AsPublishedDPG.author_evaluation`), with the estimate
    before learning recorded as trial 0. Unless given a seed it draws from the model's generator of
    return estimates, the one the rejection rule draws from too (one generator for both, as the
    evaluation of the loop and the code's estimates shared one before evaluation became a callback).

    :param kwargs: see :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`
    """

    model: Any

    def _init_callback(self) -> None:
        super()._init_callback()
        if self.seed is None:
            self._rng = self.model._return_rng

    def _evaluate_policy(self) -> dict[str, float]:
        if self.model.procedure.evaluation != "author":
            return super()._evaluate_policy()
        *before, now = self.model.author_evaluation()
        self.history.extend({"trial": 0, "timesteps": 0, **summarise_evaluation(estimate)} for estimate in before)
        return summarise_evaluation(now)


# ================================================================================== configurations

TOY, TOY_NO_BLOBS = "ToyMDPAsPublished-v0", "ToyMDPNoBlobsAsPublished-v0"
GRID_WORLD, CART_POLE = "GridWorldMDPAsPublished-v0", "CartPoleMDPAsPublished-v0"

#: The corrected MDP (the thesis's text) of each as-published one.
CORRECTED_ENV: dict[str, str] = {
    TOY: "ToyMDP-v0",
    TOY_NO_BLOBS: "ToyMDPNoBlobs-v0",
    GRID_WORLD: "GridWorldMDP-v0",
    CART_POLE: "CartPoleMDP-v0",
}


@dataclasses.dataclass(frozen=True)
class AuthorConfig:
    """
    One curve as the author's code ran it.

    :param family: ``"DPG"`` or ``"SPG"``
    :param direction: ``"vanilla"`` or ``"natural"``
    :param sigma: the code's ``sigma``: the behaviour noise's scale, the stochastic policy's for SPG,
        and the RBF width
    :param step: :func:`author_step_rule`'s arguments
    :param env_id: the MDP the curve was run on
    :param source: the folder, and where the constants come from
    :param kwargs: further constructor arguments (``collect_greedy``, ``next_row_ridge``, a procedure change)
    """

    family: str
    direction: str
    sigma: float
    step: tuple[Any, ...]
    env_id: str
    source: str
    kwargs: Mapping[str, Any] = dataclasses.field(default_factory=dict)


_VPG, _NPG, _NAG = (
    "Vanilla Policy Gradients",
    "Natural Policy Gradients",
    "Policy Gradient With Nesterovs Accelerated Gradient",
)
_AS = "Adaptive Step Size/Adaptive Step Size With Average Reward Metric"

#: The Figure 4-22 labels (:data:`~sb3_dpg.experiments.configurations.FIGURE_4_22`) as the code ran them on the Toy MDP.
TOY_4_22: dict[str, AuthorConfig] = {
    "SPG": AuthorConfig(
        "SPG",
        "vanilla",
        0.5,
        ("decay", 10, 100),
        TOY,
        f"{_VPG}/SPG/Toy MDP/With Local Reward Blobs: run script σ ∈ {{0.4, 0.5}}; its saved result σ = 0.5, a = 10, b = 100",
    ),
    "NSPG": AuthorConfig(
        "SPG",
        "natural",
        0.5,
        ("decay", 10, 100),
        TOY,
        "Momentum Based/Natural Policy Gradients/SPG: run script σ = 0.5, a = 10, b = 100 (25 experiments)",
    ),
    "ASPG": AuthorConfig(
        "SPG",
        "vanilla",
        0.4,
        ("adaptive", 512),
        TOY,
        f"{_AS}/Adaptive Policy Gradient(aPG)/SPG: run script σ = 0.4, c ∈ {{128, 256, 512}}; saved result c = 512",
    ),
    "ANSPG": AuthorConfig(
        "SPG",
        "natural",
        0.45,
        ("adaptive", 512),
        TOY,
        f"{_AS}/Adaptive Natural Policy Gradient (aNPG)/SPG: run script σ = 0.45; saved result c = 512",
    ),
    "SPG momentum": AuthorConfig(
        "SPG",
        "vanilla",
        0.5,
        ("momentum", 0.999, 1000),
        TOY,
        f"{_NAG}/SPG/Toy MDP (look-ahead commented out): σ = 0.5; Figure 4-15's 'SPG Classical M=0.999 1/(p+1000)'",
    ),
    "SPG Nesterov": AuthorConfig(
        "SPG",
        "vanilla",
        0.5,
        ("momentum", 0.999, 100),
        TOY,
        "Momentum Based/Nesterovs Optimization Method/SPG: saved result 'E=0.01 M=0.999' (1/(p+100)); the same "
        "classical momentum as 'SPG momentum'",
    ),
    "DPG": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("decay", 1, 100),
        TOY,
        f"{_VPG}/DPG/Toy MDP/With Local Reward Blobs: σ = 0.3 from Figure 4-22's legend; b = 100 from §4.3.1 "
        "('b = 100 or b = 50 ... outperforms'); a = 1 (not given; the grid's first value)",
    ),
    "NDPG": AuthorConfig(
        "DPG",
        "natural",
        0.25,
        ("decay", 10, 200),
        TOY,
        "Momentum Based/Natural Policy Gradients/DPG: run script σ = 0.25, a = 10, b = 200 (Figure 4-22's legend: σ = 0.25)",
    ),
    "ADPG": AuthorConfig(
        "DPG",
        "vanilla",
        0.4,
        ("adaptive", 256),
        TOY_NO_BLOBS,
        f"{_AS}/Adaptive Policy Gradient(aPG)/DPG/Toy With Blob: its Toy.m has the blob terms commented out; "
        "σ = 0.4; 'DPG Comparison Results' plots c = 256 and 512",
    ),
    "ANDPG": AuthorConfig(
        "DPG",
        "natural",
        0.3,
        ("adaptive", 256),
        TOY,
        f"{_AS}/Adaptive Natural Policy Gradient (aNPG)/DPG/With Local Blobs: σ = 0.3; "
        "'DPG Comparison Results' plots c = 256 and 512",
    ),
    "DPG momentum": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("momentum", 0.999, 100),
        TOY,
        f"{_NAG}/DPG/Toy MDP/With Multiple Local Blobs (look-ahead commented out): μ = 0.999 of Figures 4-13 and "
        "4-15; b = 100 chosen from their b ∈ {10, 100, 1000}",
    ),
    "DPG Nesterov": AuthorConfig(
        "DPG",
        "vanilla",
        0.35,
        ("nesterov_check", 0.999, 100),
        TOY,
        "Momentum Based/Nesterov's Check: the only look-ahead, with no rejection rule; its saved run σ = 0.35, "
        "μ = 0.999, b = 100",
        {"procedure_changes": {"rejection": False}},
    ),
    "DPG σ=0": AuthorConfig("DPG", "vanilla", 0.0, ("decay", 1, 100), TOY, "as 'DPG' with σ = 0 (Figure 4-22's legend)"),
    "NDPG σ=0": AuthorConfig("DPG", "natural", 0.0, ("decay", 10, 200), TOY, "as 'NDPG' with σ = 0 (Figure 4-22's legend)"),
}

#: Figure 4-23's curves (and 4-25's) as the code ran them on the Grid World.
GRID_WORLD_4_23: dict[str, AuthorConfig] = {
    "DPG": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("decay", 1, 100),
        GRID_WORLD,
        f"saved 'All Results DPG Grid World MDP.mat' of the aPG and aNPG Grid World folders (σ = 0.3, a = 1, b = 100, "
        f"5 × 500); {_VPG}/DPG/Grid World collects with the greedy policy",
        {"collect_greedy": True},
    ),
    "NDPG": AuthorConfig(
        "DPG",
        "natural",
        0.3,
        ("decay", 1, 100),
        GRID_WORLD,
        f"{_NPG}/DPG/Grid World (a 2-run smoke test there): the vanilla run's σ, a, b",
    ),
    "ADPG": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("adaptive", 512),
        GRID_WORLD,
        f"{_AS}/Adaptive Policy Gradient(aPG)/Grid World: σ = 0.3, c = 512",
    ),
    "ANDPG": AuthorConfig(
        "DPG",
        "natural",
        0.3,
        ("adaptive", 1000),
        GRID_WORLD,
        f"{_AS}/Adaptive Natural Policy Gradient (aNPG)/Grid World: σ = 0.3, c = 1000",
    ),
    "DPG Nesterov": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("momentum", 0.999, 100),
        GRID_WORLD,
        f"{_NAG}/DPG/Grid World (look-ahead commented out; a 2-run smoke test there): μ = 0.999, b = 100, σ = 0.3",
    ),
    "DPG modified": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("modified", 0.01),
        GRID_WORLD,
        "no Grid World code for §4.8: the vanilla run with α = A/(1 + 10p/T), A = a/b = 0.01 of its 1/(p + 100)",
        {"collect_greedy": True},
    ),
    "NDPG modified": AuthorConfig(
        "DPG", "natural", 0.3, ("modified", 0.01), GRID_WORLD, "as 'DPG modified', natural direction"
    ),
}

#: Figure 4-24's curves as the code ran them on the Cart Pole.
CART_POLE_4_24: dict[str, AuthorConfig] = {
    "DPG": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("decay", 10, 1000),
        CART_POLE,
        f"saved 'All Results DPG Cart Pole MDP.mat' of {_AS}/Adaptive Natural Policy Gradient (aNPG)/Cart Pole "
        "(σ = 0.3, a = 10, b = 1000)",
    ),
    "NDPG": AuthorConfig("DPG", "natural", 0.3, ("decay", 10, 1000), CART_POLE, "the vanilla run's σ, a, b"),
    "ADPG": AuthorConfig(
        "DPG",
        "vanilla",
        0.9,
        ("adaptive", 2500),
        CART_POLE,
        f"{_AS}/Adaptive Policy Gradient(aPG)/Cart Pole: σ = 0.9, c = 2500",
    ),
    "ANDPG": AuthorConfig(
        "DPG",
        "natural",
        0.5,
        ("adaptive", 2500),
        CART_POLE,
        f"{_AS}/Adaptive Natural Policy Gradient (aNPG)/Cart Pole: σ = 0.5, c = 2500, critic ridge 1e-4",
        {"next_row_ridge": 1e-4},
    ),
}

#: Every table, by the MDP kind its curves run on.
TABLES: dict[str, dict[str, AuthorConfig]] = {"toy": TOY_4_22, "grid_world": GRID_WORLD_4_23, "cart_pole": CART_POLE_4_24}


def mdp_kind(env: Any) -> str:
    """:return: ``"toy"``, ``"grid_world"`` or ``"cart_pole"`` for an env, its id or its name"""
    name = (
        env
        if isinstance(env, str)
        else getattr(getattr(env, "spec", None), "id", None) or type(getattr(env, "unwrapped", env)).__name__
    )
    folded = str(name).casefold()
    for kind, key in (("grid_world", "grid"), ("cart_pole", "cartpole"), ("toy", "toy")):
        if key in folded:
            return kind
    raise ValueError(f"{name!r} is not one of the thesis's MDPs (Toy, Grid World, Cart Pole)")


def author_config(label: str, env: Any = TOY) -> AuthorConfig:
    """
    :param label: a Figure 4-22 label (or 4-23 / 4-24 / 4-25's on those MDPs)
    :param env: the MDP (its kind picks the table)
    :return: the configuration
    """
    table = TABLES[mdp_kind(env)]
    if label not in table:
        raise ValueError(f"No as-published configuration {label!r} on {env!r}; choose one of {list(table)}")
    return table[label]


def make_model(label: str, env: Any, seed: int | None = None, procedure: Procedure | None = None, **overrides: Any) -> Any:
    """
    A Figure 4-22 curve (or a 4-23 / 4-24 one) as the author's code ran it.

    :param label: a key of :data:`TOY_4_22`, :data:`GRID_WORLD_4_23` or :data:`CART_POLE_4_24`
    :param env: the environment or its id (:attr:`AuthorConfig.env_id` is the MDP the curve was run on)
    :param seed: the seed
    :param procedure: the switches; default :meth:`Procedure.published` (with the configuration's changes)
    :param overrides: constructor arguments that win
    :return: an :class:`AsPublishedDPG` or :class:`AsPublishedSPG`, ready to ``learn`` (with an
        :class:`AsPublishedEvalCallback` for its learning curve)
    """
    config = author_config(label, env)
    kwargs = dict(config.kwargs)
    changes = kwargs.pop("procedure_changes", {})
    if procedure is None:
        procedure = dataclasses.replace(Procedure.published(), **changes)
    common: dict[str, Any] = dict(
        direction=config.direction,
        step_rule=author_step_rule(*config.step),
        procedure=procedure,
        action_units="env",
        seed=seed,
        **kwargs,
    )
    if config.family == "SPG":
        if config.sigma <= 0:
            raise ValueError(f"{label}: SPG needs σ > 0")
        return AsPublishedSPG(env, **{**common, "policy_std": config.sigma, "behaviour_std": None, **overrides})
    return AsPublishedDPG(env, **{**common, "behaviour_std": config.sigma, **overrides})


#: Curves of the ablation that are not Figure 4-22 labels: the corrected algorithm's settings and the code's.
EXTRA_CORRECTED: dict[str, tuple[str, dict[str, Any]]] = {
    "DPG CM μ=0.999, b=10": ("DPG", {"step_rule": "momentum", "step_rule_kwargs": {"momentum": 0.999, "a": 1.0, "b": 10.0}}),
}
TOY_4_22_EXTRA: dict[str, AuthorConfig] = {
    "DPG CM μ=0.999, b=10": AuthorConfig(
        "DPG",
        "vanilla",
        0.3,
        ("momentum", 0.999, 10),
        TOY,
        f"{_NAG}/DPG/Toy MDP: Figure 4-15's first DPG momentum curve 'M=0.999, StepSize = 1/(p+10)'",
    ),
}
TABLES["toy"] = {**TOY_4_22, **TOY_4_22_EXTRA}

_NATURAL_ALGORITHMS = ("NDPG", "ANDPG", "NSPG", "ANSPG")


def corrected_kwargs(label: str) -> tuple[str, dict[str, Any]]:
    """
    The corrected algorithm of a curve, as docs/RESULTS.md ran it, in constructor arguments of
    :class:`AsPublishedDPG` / :class:`AsPublishedSPG`: the class's pinned ``thesis_settings`` (decay
    or adaptive step, σ = 0.4, the critic with forgetting 0.9), the configuration's own arguments,
    and the class's tuned decay constants spelt out.

    :param label: a Figure 4-22 label or a key of :data:`EXTRA_CORRECTED`
    :return: the family (``"DPG"``/``"SPG"``) and the arguments
    """
    from sb3_dpg import ALGORITHMS

    if label in configurations.FIGURE_4_22:
        algorithm, given = configurations.FIGURE_4_22[label]
    elif label in EXTRA_CORRECTED:
        algorithm, given = EXTRA_CORRECTED[label]
    else:
        raise ValueError(f"No corrected configuration {label!r}")
    cls = ALGORITHMS[algorithm]
    kwargs: dict[str, Any] = {
        "direction": "natural" if algorithm in _NATURAL_ALGORITHMS else "vanilla",
        **copy.deepcopy(getattr(cls, "thesis_settings", {})),
        **copy.deepcopy(given),
    }
    if kwargs.get("step_rule", "decay") == "decay":
        kwargs["step_rule"] = "decay"
        kwargs["step_rule_kwargs"] = {**cls.default_decay, **(kwargs.get("step_rule_kwargs") or {})}
    return "DPG" if issubclass(cls, DPG) else "SPG", kwargs


# ========================================================================================== runs

#: Bumped when the procedure changes what a run learns: run ids hash it, so stale results are rerun.
REVISION = 1
#: The columns of the ablation: the corrected algorithm, each switch alone, the code.
MODEL_SWITCHES = ("mdp", "constants")


@dataclasses.dataclass(frozen=True)
class Run:
    """
    One run of one curve.

    :param curve: the legend entry
    :param label: the configuration (a key of the as-published tables or :func:`corrected_kwargs`)
    :param column: ``"published"``, ``"published-<switch>,..."`` (the code with switches reverted),
        ``"corrected"`` or ``"corrected+<switch>,..."`` (switches of :data:`SWITCHES` or :data:`MODEL_SWITCHES`)
    :param env_id: the MDP
    :param seed: the seed
    :param trials: learning trials
    :param sigma: σ instead of the configuration's (the σ sweeps)
    """

    curve: str
    label: str
    column: str
    env_id: str
    seed: int
    trials: int
    sigma: float | None = None

    @property
    def run_id(self) -> str:
        """:return: 12 hex digits of a hash of what decides the result"""
        content = {**dataclasses.asdict(self), "curve": None, "revision": REVISION, "version": sb3_dpg.__version__}
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode("utf-8")).hexdigest()[:12]

    def switches(self) -> tuple[str, ...]:
        """:return: the switches named in :attr:`column`"""
        _, _, names = self.column.partition("+") if self.column.startswith("corrected") else self.column.partition("-")
        return tuple(name for name in names.split(",") if name)


def build_model(run: Run) -> Any:
    """:return: the model of a run, seeded, ready to ``learn``"""
    switches = run.switches()
    if run.column.startswith("published"):
        config = author_config(run.label, run.env_id)
        changes = dict(config.kwargs.get("procedure_changes", {}))
        procedure = dataclasses.replace(Procedure.published(), **changes).reverted(*[s for s in switches if s in SWITCHES])
        overrides: dict[str, Any] = {}
        if run.sigma is not None:
            overrides["policy_std" if config.family == "SPG" else "behaviour_std"] = run.sigma
        return make_model(run.label, run.env_id, seed=run.seed, procedure=procedure, **overrides)
    if not run.column.startswith("corrected"):
        raise ValueError(f"Unknown column {run.column!r}")
    family, kwargs = corrected_kwargs(run.label)
    procedure = Procedure.corrected().switched(*[s for s in switches if s in SWITCHES])
    if "constants" in switches:
        config = author_config(run.label, run.env_id)
        kwargs = {key: value for key, value in kwargs.items() if key not in ("step_rule", "step_rule_kwargs")}
        kwargs.update(step_rule=author_step_rule(*config.step), action_units="env")
        kwargs.update({key: value for key, value in config.kwargs.items() if key != "procedure_changes"})
        kwargs["policy_std" if family == "SPG" else "behaviour_std"] = config.sigma
    if run.sigma is not None:
        kwargs["policy_std" if family == "SPG" else "behaviour_std"] = run.sigma
    cls = AsPublishedSPG if family == "SPG" else AsPublishedDPG
    return cls(run.env_id, procedure=procedure, seed=run.seed, **kwargs)


def execute(run: Run) -> list[dict[str, Any]]:
    """
    Train one run.

    :return: one row per evaluation (trial 0 is the code's estimate before learning, with the author's evaluation)
    """
    start = time.perf_counter()
    model = build_model(run)
    horizon = gym.spec(run.env_id).max_episode_steps
    assert horizon is not None
    evaluation = AsPublishedEvalCallback()
    model.learn(run.trials * horizon, callback=evaluation)
    duration = time.perf_counter() - start
    prefix = {
        "run_id": run.run_id,
        "config": run.curve,
        "label": run.label,
        "column": run.column,
        "env": run.env_id,
        "seed": run.seed,
        "duration": round(duration, 3),
        "rejected": getattr(model, "n_rejected", 0),
    }
    return [{**prefix, **entry} for entry in evaluation.history]


_ROW_FIELDS = (
    "run_id",
    "config",
    "label",
    "column",
    "env",
    "seed",
    "duration",
    "rejected",
    "trial",
    "timesteps",
    "discounted_return",
    "discounted_return_std",
    "mean_reward",
)


def _execute_to(run: Run, runs_dir: str) -> tuple[Run, float]:
    from sb3_dpg.experiments.results import write_rows

    rows = execute(run)
    write_rows(Path(runs_dir) / f"{run.run_id}.csv", rows, _ROW_FIELDS)
    return run, float(rows[0]["duration"]) if rows else 0.0


def run_all(runs: Sequence[Run], out_dir: str | os.PathLike[str], workers: int | None = None) -> pd.DataFrame:
    """
    Run what is not finished yet (resumably: a run's CSV under ``<out_dir>/runs`` means done; finished
    runs of the same id in sibling directories are copied) and load every run's rows.

    :param runs: the runs (duplicates are run once)
    :param out_dir: the results directory
    :param workers: worker processes (default all cores; 1 runs in this process)
    :return: the tidy rows of all the runs, labelled with each run's curve
    """
    import shutil

    import pandas as pd

    from sb3_dpg.experiments.results import MANIFEST, RUNS_DIR, write_text

    out_dir = Path(out_dir)
    runs_dir = out_dir / RUNS_DIR
    runs_dir.mkdir(parents=True, exist_ok=True)
    write_text(out_dir / MANIFEST, json.dumps({"as_published_runs": sorted({run.run_id for run in runs})}) + "\n")
    unique = list({run.run_id: run for run in runs}.values())
    siblings = [path / RUNS_DIR for path in sorted(out_dir.parent.iterdir()) if path != out_dir and (path / RUNS_DIR).is_dir()]
    pending = []
    for run in unique:
        target = runs_dir / f"{run.run_id}.csv"
        if target.is_file():
            continue
        source = next((sibling / target.name for sibling in siblings if (sibling / target.name).is_file()), None)
        if source is not None:
            shutil.copyfile(source, target)
        else:
            pending.append(run)
    workers = workers or os.cpu_count() or 1
    start = time.perf_counter()
    done = 0
    if pending:
        print(f"  {len(pending)} run(s) to do, {len(unique) - len(pending)} done before", flush=True)
        outcomes: Any
        if workers == 1:
            outcomes = (_execute_to(run, str(runs_dir)) for run in pending)
        else:
            pool = ProcessPoolExecutor(max_workers=min(workers, len(pending)))
            outcomes = (
                future.result() for future in as_completed([pool.submit(_execute_to, run, str(runs_dir)) for run in pending])
            )
        for _ in outcomes:
            done += 1
            if done == len(pending) or done % max(len(pending) // 10, 1) == 0:
                print(f"  [{done}/{len(pending)}] runs done, {time.perf_counter() - start:.0f} s", flush=True)
        if workers != 1:
            pool.shutdown()
    frames = []
    for run in runs:
        frame = pd.read_csv(runs_dir / f"{run.run_id}.csv")
        frames.append(frame.assign(config=run.curve))
    return pd.concat(frames, ignore_index=True)


# ========================================================================================= levels


def reference_levels(env_id: str) -> dict[str, float]:
    """
    Discounted returns (γ = 0.99) of scripted action sequences on an MDP without its noise (start
    at the origin, no transition noise): on the Toy MDPs, never moving (what ``θ = 0`` does), going
    to the -3 blob and staying, and going to the goal at 3 and staying (the optimum); on the Grid
    World, standing still and going to the goal. (The code's own reference lines, ``rwdBlob1`` …
    ``totalReward``, are undiscounted sums along one noisy path.)

    :param env_id: a Toy or Grid World MDP (a Cart Pole gives the thesis's optimum, 52)
    :return: label → return
    """
    kind = mdp_kind(env_id)
    if kind == "cart_pole":
        return {"thesis optimum": 52.0}
    env = gym.make(env_id, noise_std=0.0, start_std=0.0)
    dynamics = batch_dynamics_of(env)
    assert dynamics is not None
    mdp, horizon = dynamics
    if kind == "toy":
        scripts = {
            "start (θ = 0)": [0.0],
            "−3 blob": [-1.0, -1.0, -1.0, 0.0],
            "optimum": [1.0, 1.0, 1.0, 0.0],
            "always +1": [1.0],
        }
    else:
        still, right, up = (4.5, 2.5, 0.5) if "AsPublished" in env_id else (0.5, 2.5, 3.5)
        scripts = {"start (still)": [still], "optimum": [right, right, right, up, up, up, still]}
    levels = {}
    rng = np.random.default_rng(0)
    for name, script in scripts.items():
        states = mdp.sample_initial_states(1, rng)
        total = 0.0
        for step in range(horizon):
            states, rewards, _ = mdp.batch_step(states, np.array([[script[min(step, len(script) - 1)]]]), rng)
            total += 0.99**step * float(rewards[0])
        levels[name] = round(total, 2)
    return levels


# ======================================================================================== figures

_SIGMAS = tuple(round(0.05 * k, 2) for k in range(11))


@dataclasses.dataclass(frozen=True)
class AsPublishedFigure:
    """
    A figure of the thesis rerun as the code ran it.

    :param figure: its id
    :param title: its caption (shortened)
    :param curves: ``(legend, label, sigma)``; each curve runs on its configuration's MDP
    :param kind: the MDP kind (``"toy"``, ``"grid_world"``, ``"cart_pole"``)
    :param seeds: seeds per curve
    :param trials: learning trials
    """

    figure: str
    title: str
    curves: tuple[tuple[str, str, float | None], ...]
    kind: str
    seeds: int
    trials: int

    def runs(self, seeds: int | None = None) -> list[Run]:
        """:return: the figure's runs, curves in legend order, seeds innermost"""
        table = TABLES[self.kind]
        return [
            Run(legend, label, "published", table[label].env_id, seed, self.trials, sigma)
            for legend, label, sigma in self.curves
            for seed in range(self.seeds if seeds is None else seeds)
        ]


def _toy_figure(figure: str, title: str, labels: Sequence[str]) -> AsPublishedFigure:
    curves = tuple(
        (f"{label} [on {TABLES['toy'][label].env_id}]" if TABLES["toy"][label].env_id != TOY else label, label, None)
        for label in labels
    )
    return AsPublishedFigure(figure, title, curves, "toy", 10, 200)


#: The figures of chapter 4 rerun as published (Toy: 10 seeds, as the adaptive runs; Grid World 5; Cart Pole 3).
AS_PUBLISHED_FIGURES: dict[str, AsPublishedFigure] = {
    "4-5": AsPublishedFigure(
        "4-5", "Effect of exploration on vanilla DPG", tuple((f"σ={s:g}", "DPG", s) for s in _SIGMAS), "toy", 5, 200
    ),
    "4-11": AsPublishedFigure(
        "4-11", "Effect of exploration on natural DPG", tuple((f"σ={s:g}", "NDPG", s) for s in _SIGMAS), "toy", 5, 200
    ),
    "4-19": _toy_figure("4-19", "Adaptive deterministic policy gradients", ("ADPG", "ANDPG", "DPG")),
    "4-20": _toy_figure(
        "4-20", "Adaptive vs grid-searched step sizes", ("SPG", "ASPG", "NSPG", "ANSPG", "DPG", "ADPG", "NDPG", "ANDPG")
    ),
    "4-21": _toy_figure(
        "4-21", "Deterministic policy gradients", ("DPG", "NDPG", "ADPG", "ANDPG", "DPG momentum", "DPG Nesterov")
    ),
    "4-22": _toy_figure("4-22", "All fourteen algorithms on the Toy MDP", tuple(TOY_4_22)),
    "4-23": AsPublishedFigure(
        "4-23",
        "Comparing algorithms on Grid World",
        tuple((label, label, None) for label in ("DPG", "NDPG", "ADPG", "ANDPG", "DPG Nesterov")),
        "grid_world",
        5,
        500,
    ),
    "4-24": AsPublishedFigure(
        "4-24",
        "Comparison of algorithms on the Cart Pole MDP",
        # The curve the thesis discusses (§4.7.2); a run of 1800 trials as published costs minutes, so the
        # others (make_model("ADPG" | "DPG" | "NDPG", CART_POLE)) are not in the recipe.
        tuple((label, label, None) for label in ("ANDPG",)),
        "cart_pole",
        3,
        1800,
    ),
    "4-25": AsPublishedFigure(
        "4-25",
        "Modified step size on Grid World",
        (
            ("DPG, modified step", "DPG modified", None),
            ("NDPG, modified step", "NDPG modified", None),
            ("DPG, decay step (4-23)", "DPG", None),
        ),
        "grid_world",
        3,
        1500,
    ),
}


def summarise_curves(results: pd.DataFrame, trials: int) -> pd.DataFrame:
    """
    Per curve, in legend order: the estimate before learning (trial 0), the final return (trial
    ``T``), the mean over trials ``1 … T/4`` (speed) and over the last tenth (the level reached),
    each the mean over seeds with a bootstrap 95% interval, and the steps the rejection rule undid
    per run.

    :param results: tidy rows of :func:`run_all`
    :param trials: ``T``
    :return: one row per curve
    """
    import pandas as pd

    early_end = max(math.ceil(0.25 * trials), 1)
    late_start = trials - math.ceil(0.1 * trials) + 1
    windows = {
        "start": results["trial"] == 0,
        "final": results["trial"] == trials,
        "early": (results["trial"] >= 1) & (results["trial"] <= early_end),
        "late": results["trial"] >= late_start,
    }
    records = []
    for curve in dict.fromkeys(results["config"]):
        record: dict[str, Any] = {"curve": curve, "trials": trials, "early_trials": early_end, "late_from_trial": late_start}
        rows = results["config"] == curve
        record["seeds"] = results.loc[rows, "run_id"].nunique()
        record["rejected"] = float(results[rows].groupby("run_id")["rejected"].first().mean())
        for name, window in windows.items():
            per_run = results[rows & window].groupby("run_id")["discounted_return"].mean().to_numpy()
            if per_run.size:
                value, low, high = bootstrap_statistic({"x": per_run}, lambda means: means["x"])
            else:  # no trial 0 without the author's evaluation
                value = low = high = float("nan")
            record.update({f"{name}_mean": value, f"{name}_ci_low": low, f"{name}_ci_high": high})
        records.append(record)
    return pd.DataFrame.from_records(records)


def _text_table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> str:
    widths = [max(len(cell) for cell in column) for column in zip(header, *lines, strict=True)]
    return "\n".join(
        "  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)).rstrip() for line in (header, *lines)
    )


def _with_interval(row: Any, name: str) -> str:
    mean, low, high = (getattr(row, f"{name}_{part}") for part in ("mean", "ci_low", "ci_high"))
    return f"{mean:.2f} [{low:.2f}, {high:.2f}]"


def format_curve_table(table: pd.DataFrame) -> str:
    """:return: :func:`summarise_curves` as aligned text (the rows of docs/AS_PUBLISHED.md's tables)"""
    if not len(table):
        return ""
    first = table.iloc[0]
    header = (
        "curve",
        "seeds",
        "start (trial 0)",
        f"final (trial {first.trials}) [95% CI]",
        f"mean, trials 1–{first.early_trials} [95% CI]",
        f"mean, trials {first.late_from_trial}–{first.trials} [95% CI]",
        "steps undone",
    )
    lines = [
        (
            str(row.curve),
            str(row.seeds),
            f"{row.start_mean:.2f}",
            *(_with_interval(row, name) for name in ("final", "early", "late")),
            f"{row.rejected:.0f}",
        )
        for row in table.itertuples()
    ]
    return _text_table(header, lines)


def _plot_levels(kind: str) -> dict[str, float]:
    if kind == "toy":
        levels = reference_levels(TOY)
        return {f"{name} (blobs 0.3/0.2/0.2)": value for name, value in levels.items()} | {
            "optimum without blobs": reference_levels(TOY_NO_BLOBS)["optimum"]
        }
    if kind == "grid_world":
        return reference_levels(GRID_WORLD)
    return reference_levels(CART_POLE)


def _style_plot(plot: Any, n_curves: int, sweep: bool) -> None:
    """The code's y-axis; past ten unrelated curves, tab10 colours with a second line style (not a sweep's colour map)."""
    axes = plot.axes[0]
    axes.set_ylabel("estimated discounted return (H rollouts)")
    if sweep or n_curves <= 10:
        return
    from matplotlib import colormaps

    palette = colormaps["tab10"]
    for index, (line, band) in enumerate(zip(axes.get_lines()[:n_curves], axes.collections[:n_curves], strict=True)):
        line.set_color(palette(index % 10))
        line.set_linestyle(("-", "--")[index // 10 % 2])
        band.set_facecolor(palette(index % 10))
    axes.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))


def reproduce_as_published(
    figure: str,
    out: str | os.PathLike[str],
    seeds: int | None = None,
    workers: int | None = None,
    figure_png: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """
    Rerun a figure as the author's code ran it: ``<out>/results.csv`` (every evaluation; trial 0 is
    the estimate before learning), ``figure.png`` and ``summary.csv`` (trial 0 left out), printed
    with the wall time. Resumable; runs of the same id in sibling directories are reused.

    :param figure: a key of :data:`AS_PUBLISHED_FIGURES`, or ``"all"`` (each in ``<out>/fig-<id>``)
    :param out: the output directory
    :param seeds: seeds per curve (default the figure's)
    :param workers: worker processes (default all cores)
    :param figure_png: also write the plot there (e.g. ``docs/figures/as-published-4-22.png``)
    :return: ``figure, out, wall_time, runs, summary`` (a DataFrame)
    """
    from sb3_dpg.experiments.plotting import plot_learning_curves

    if figure == "all":
        outcomes = {key: reproduce_as_published(key, Path(out) / f"fig-{key}", seeds, workers) for key in AS_PUBLISHED_FIGURES}
        return {"figures": outcomes, "wall_time": sum(outcome["wall_time"] for outcome in outcomes.values())}
    if figure not in AS_PUBLISHED_FIGURES:
        raise ValueError(f"No as-published recipe for figure {figure!r}; choose one of {list(AS_PUBLISHED_FIGURES)} or 'all'")
    recipe = AS_PUBLISHED_FIGURES[figure]
    out = Path(out)
    start = time.perf_counter()
    runs = recipe.runs(seeds)
    n_seeds = recipe.seeds if seeds is None else seeds
    print(
        f"Figure {figure} as published: {recipe.title} — {len(recipe.curves)} curve(s) × {n_seeds} seed(s) × "
        f"{recipe.trials} trials → {out}",
        flush=True,
    )
    results = run_all(runs, out, workers)
    results.to_csv(out / "results.csv", index=False)
    title = (
        f"Figure {figure} as published: {recipe.title}\n"
        f"{n_seeds} seeds, the code's evaluation (kept estimates), mean ± 95% bootstrap CI"
    )
    plot = plot_learning_curves(results, reference_levels=_plot_levels(recipe.kind), title=title)
    _style_plot(plot, len(recipe.curves), sweep=figure in ("4-5", "4-11"))
    plot.savefig(out / "figure.png", format="png")
    if figure_png is not None:
        Path(figure_png).parent.mkdir(parents=True, exist_ok=True)
        plot.savefig(figure_png, format="png")
    table = summarise_curves(results, recipe.trials)
    table.to_csv(out / "summary.csv", index=False)
    wall_time = time.perf_counter() - start
    print(format_curve_table(table))
    print(f"Figure {figure} as published: {wall_time:.1f} s wall time ({len(runs)} runs)", flush=True)
    return {"figure": figure, "out": out, "wall_time": wall_time, "runs": len(runs), "summary": table}


# ======================================================================================== ablation


@dataclasses.dataclass(frozen=True)
class Claim:
    """
    One of the thesis's six claims, as a statistic of some curves (means over seeds of each run's
    early or late return), with the rule that turns its bootstrap interval into a verdict.

    :param number: the claim's number
    :param text: the claim
    :param kind: the MDP kind
    :param curves: the curves it needs
    :param trials: learning trials
    :param seeds: seeds per curve
    """

    number: str
    text: str
    kind: str
    curves: tuple[str, ...]
    trials: int
    seeds: int


CLAIMS: dict[str, Claim] = {
    "1": Claim(
        "1", "σ = 0 settles in the worst blob (the -3 blob); exploration does better", "toy", ("DPG σ=0", "DPG"), 200, 5
    ),
    "2": Claim(
        "2", "adaptive natural DPG beats every other DPG variant on Toy", "toy", ("DPG", "NDPG", "ADPG", "ANDPG"), 200, 5
    ),
    "3": Claim("3", "adaptive steps match the grid-searched step", "toy", ("DPG", "NDPG", "ADPG", "ANDPG"), 200, 5),
    "4": Claim("4", "momentum rises fastest but settles in a worse optimum", "toy", ("DPG", "DPG CM μ=0.999, b=10"), 200, 5),
    "5": Claim(
        "5",
        "adaptive DPGs beat vanilla, natural and Nesterov on Grid World",
        "grid_world",
        ("DPG", "NDPG", "ADPG", "ANDPG", "DPG Nesterov"),
        500,
        3,
    ),
    "6": Claim("6", "adaptive natural DPG approaches 52 on Cart Pole without tuning", "cart_pole", ("ANDPG",), 1800, 3),
}

#: The ablation's columns: the corrected algorithm, with one switch of the code at a time, and the code.
ABLATION_COLUMNS: tuple[str, ...] = (
    "corrected",
    *(f"corrected+{name}" for name in (*SWITCHES, *MODEL_SWITCHES)),
    "corrected+mdp,constants",
    "published",
)
#: The columns of the Grid World and Cart Pole claims (their runs cost minutes): the corrected algorithm,
#: on the code's MDP, with the code's constants too, and the code.
LONG_CLAIM_COLUMNS: tuple[str, ...] = ("corrected", "corrected+mdp", "corrected+mdp,constants", "published")
#: Claim 6 without its corrected column: docs/RESULTS.md's Figure 4-24 has it (3 seeds × 1800 trials, the same statistic).
CLAIM_6_COLUMNS: tuple[str, ...] = LONG_CLAIM_COLUMNS[1:]
#: Extra columns for claim 1: the code with its width untied from σ, or with the corrected compatible features.
CLAIM_1_EXTRA_COLUMNS: tuple[str, ...] = ("published-width", "published-critic_features")

_CORRECTED_ENV_OF_KIND = {"toy": "ToyMDP-v0", "grid_world": "GridWorldMDP-v0", "cart_pole": "CartPoleMDP-v0"}


def claim_runs(claim: Claim, columns: Sequence[str], seeds: int | None = None) -> list[Run]:
    """:return: the runs of a claim's curves in the given columns"""
    table = TABLES[claim.kind]
    runs = []
    for column in columns:
        for curve in claim.curves:
            published_env = table[curve].env_id
            author_mdp = column.startswith("published") or "mdp" in Run("", "", column, "", 0, 0).switches()
            env_id = published_env if author_mdp else _CORRECTED_ENV_OF_KIND[claim.kind]
            for seed in range(claim.seeds if seeds is None else seeds):
                runs.append(Run(f"{curve} | {column}", curve, column, env_id, seed, claim.trials))
    return runs


def _run_values(results: pd.DataFrame, trials: int) -> pd.DataFrame:
    """:return: per run: its curve, column, env, early mean (trials 1…T/4) and late mean (the last tenth)"""
    early_end = max(math.ceil(0.25 * trials), 1)
    late_start = trials - math.ceil(0.1 * trials) + 1
    grouped = results.groupby("run_id")
    frame = grouped[["label", "column", "env"]].first()
    frame["early"] = (
        results[(results["trial"] >= 1) & (results["trial"] <= early_end)].groupby("run_id")["discounted_return"].mean()
    )
    frame["late"] = results[results["trial"] >= late_start].groupby("run_id")["discounted_return"].mean()
    return frame


def bootstrap_statistic(
    samples: Mapping[str, np.ndarray],
    statistic: Callable[[Mapping[str, float]], float],
    n_resamples: int = 2000,
    seed: int = 0,
) -> tuple[float, float, float]:
    """
    A statistic of several curves' means, with a percentile-bootstrap 95% interval: each curve's
    seeds are resampled independently (the curves' runs are independent).

    :param samples: curve → one value per seed
    :param statistic: curve means → the statistic
    :return: the statistic, and its interval's ends
    """
    rng = np.random.default_rng(seed)
    point = statistic({name: float(np.mean(values)) for name, values in samples.items()})
    draws = np.empty(n_resamples)
    for index in range(n_resamples):
        draws[index] = statistic(
            {name: float(np.mean(values[rng.integers(0, len(values), len(values))])) for name, values in samples.items()}
        )
    low, high = np.percentile(draws, [2.5, 97.5])
    return point, float(low), float(high)


def _sign_verdict(low: float, high: float, positive: str = "holds", negative: str = "fails") -> str:
    if low > 0:
        return positive
    if high < 0:
        return negative
    return "not shown"


def evaluate_claim(claim: Claim, values: pd.DataFrame, column: str) -> list[dict[str, Any]]:
    """
    :param claim: the claim
    :param values: :func:`_run_values` of its runs
    :param column: the column
    :return: one row per statistic: ``claim, column, statistic, value, ci_low, ci_high, verdict``
    """
    rows = values[values["column"] == column]

    def samples(window: str, curves: Sequence[str] = claim.curves) -> dict[str, np.ndarray]:
        return {curve: rows.loc[rows["label"] == curve, window].to_numpy(dtype=float) for curve in curves}

    def row(statistic: str, result: tuple[float, float, float], verdict: str) -> dict[str, Any]:
        value, low, high = result
        return {
            "claim": claim.number,
            "column": column,
            "statistic": statistic,
            "value": value,
            "ci_low": low,
            "ci_high": high,
            "verdict": verdict,
        }

    late = samples("late")
    if claim.number == "1":
        env_of = rows.groupby("label")["env"].first()
        blob = reference_levels(env_of["DPG σ=0"])["−3 blob"]
        at_blob = bootstrap_statistic(late, lambda m: m["DPG σ=0"] - blob)
        gain = bootstrap_statistic(late, lambda m: m["DPG"] - m["DPG σ=0"])
        reads = "holds" if at_blob[1] > -0.5 and at_blob[2] < 0.5 and gain[1] > 0 else "fails"
        return [
            row("σ=0 level − its MDP's −3-blob level", at_blob, reads),
            row("DPG − DPG σ=0 (late)", gain, _sign_verdict(gain[1], gain[2])),
        ]
    if claim.number == "2":
        result = bootstrap_statistic(late, lambda m: m["ANDPG"] - max(m["DPG"], m["NDPG"], m["ADPG"]))
        out = [row("ANDPG − best other (late)", result, _sign_verdict(result[1], result[2]))]
        env_of = rows.groupby("label")["env"].first()
        optimum = {curve: reference_levels(env_of[curve])["optimum"] for curve in claim.curves}
        share = bootstrap_statistic(
            late, lambda m: m["ANDPG"] / optimum["ANDPG"] - max(m[c] / optimum[c] for c in ("DPG", "NDPG", "ADPG"))
        )
        out.append(row("same, as fractions of each MDP's optimum", share, _sign_verdict(share[1], share[2])))
        # Figure 4-19's comparison, and 'DPG Comparison Results' of the code: the two adaptive curves.
        pair = bootstrap_statistic(late, lambda m: m["ANDPG"] - m["ADPG"])
        out.append(row("ANDPG − ADPG (late)", pair, _sign_verdict(pair[1], pair[2])))
        pair_share = bootstrap_statistic(late, lambda m: m["ANDPG"] / optimum["ANDPG"] - m["ADPG"] / optimum["ADPG"])
        out.append(
            row("ANDPG − ADPG, as fractions of each MDP's optimum", pair_share, _sign_verdict(pair_share[1], pair_share[2]))
        )
        return out
    if claim.number == "3":
        out = []
        for adaptive, tuned in (("ADPG", "DPG"), ("ANDPG", "NDPG")):
            result = bootstrap_statistic(late, lambda m, a=adaptive, t=tuned: m[a] - m[t])
            out.append(row(f"{adaptive} − {tuned} (late)", result, "fails" if result[2] < 0 else "holds"))
        return out
    if claim.number == "4":
        early = samples("early")
        momentum = claim.curves[1]
        rise = bootstrap_statistic(early, lambda m: m[momentum] - m["DPG"])
        settle = bootstrap_statistic(late, lambda m: m["DPG"] - m[momentum])
        return [
            row("momentum − DPG (early)", rise, _sign_verdict(rise[1], rise[2])),
            row("DPG − momentum (late)", settle, _sign_verdict(settle[1], settle[2])),
        ]
    if claim.number == "5":
        result = bootstrap_statistic(late, lambda m: min(m["ADPG"], m["ANDPG"]) - max(m["DPG"], m["NDPG"], m["DPG Nesterov"]))
        return [row("worse adaptive − best other (late)", result, _sign_verdict(result[1], result[2]))]
    result = bootstrap_statistic(late, lambda m: m["ANDPG"])
    # "Close to the optimal cumulative reward of 52" (§4.7.2), read as within 10% of it.
    near = 0.9 * 52.0
    return [row("ANDPG late level (thesis: ≈ 52)", result, _sign_verdict(result[1] - near, result[2] - near))]


def ablation(
    claims: Sequence[str] = ("1", "2", "3", "4"),
    out: str | os.PathLike[str] = "results/as-published/ablation",
    seeds: int | None = None,
    workers: int | None = None,
    columns: Sequence[str] | None = None,
) -> pd.DataFrame:
    """
    Each claim × each column of :data:`ABLATION_COLUMNS` (plus :data:`CLAIM_1_EXTRA_COLUMNS` for
    claim 1; :data:`LONG_CLAIM_COLUMNS` for the Grid World and Cart Pole claims): its statistic
    with a bootstrap 95% interval over seeds and the verdict. Writes ``<out>/ablation-<claims>.csv``
    and, per curve and column, the early and late means (``<out>/ablation-curves-<claims>.csv``),
    and prints both.

    :param claims: claim numbers
    :param out: the output directory (runs are shared with sibling directories)
    :param seeds: seeds per curve (default each claim's: Toy 5, Grid World 3, Cart Pole 3)
    :param workers: worker processes
    :param columns: the columns (default all)
    :return: the table
    """
    import pandas as pd

    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    levels: list[dict[str, Any]] = []
    for number in claims:
        claim = CLAIMS[str(number)]
        if columns is not None:
            claim_columns = list(columns)
        elif claim.kind == "toy":
            claim_columns = [*ABLATION_COLUMNS, *(CLAIM_1_EXTRA_COLUMNS if claim.number == "1" else ())]
        else:
            claim_columns = list(CLAIM_6_COLUMNS if claim.number == "6" else LONG_CLAIM_COLUMNS)
        print(f"Claim {claim.number}: {claim.text}", flush=True)
        results = run_all(claim_runs(claim, claim_columns, seeds), out, workers)
        values = _run_values(results, claim.trials)
        for column in claim_columns:
            rows.extend(evaluate_claim(claim, values, column))
            for curve in claim.curves:
                mask = (values["column"] == column) & (values["label"] == curve)
                runs = values[mask]
                level = bootstrap_statistic({"x": runs["late"].to_numpy(dtype=float)}, lambda means: means["x"])
                early = float(runs["early"].mean())
                levels.append(
                    {
                        "claim": claim.number,
                        "column": column,
                        "curve": curve,
                        "env": runs["env"].iloc[0],
                        "early": early,
                        "late": level[0],
                        "late_ci_low": level[1],
                        "late_ci_high": level[2],
                    }
                )
    table = pd.DataFrame.from_records(rows)
    Path(out).mkdir(parents=True, exist_ok=True)
    name = "ablation-" + "-".join(str(c) for c in claims) + ".csv"
    table.to_csv(Path(out) / name, index=False)
    curve_table = pd.DataFrame.from_records(levels).drop_duplicates(["column", "curve"])
    curve_table.to_csv(Path(out) / name.replace("ablation-", "ablation-curves-"), index=False)
    curve_lines = [
        (row.column, row.curve, row.env, f"{row.early:.2f}", f"{row.late:.2f} [{row.late_ci_low:.2f}, {row.late_ci_high:.2f}]")
        for row in curve_table.itertuples()
    ]
    print(_text_table(("column", "curve", "MDP", "early mean", "late mean [95% CI]"), curve_lines))
    lines = [
        (row.claim, row.column, row.statistic, f"{row.value:+.2f}", f"[{row.ci_low:+.2f}, {row.ci_high:+.2f}]", row.verdict)
        for row in table.itertuples()
    ]
    print(_text_table(("claim", "column", "statistic", "value", "95% CI", "verdict"), lines))
    print(
        f"Ablation of claims {', '.join(claims)}: {time.perf_counter() - start:.1f} s wall time; {Path(out) / name}",
        flush=True,
    )
    return table


_VERDICT_MARKS = {"holds": "✓", "fails": "✗", "not shown": "·"}
#: Short headers of the claims' statistics in :func:`ablation_matrix`.
_SHORT_STATISTICS = {
    "σ=0 level − its MDP's −3-blob level": "1: σ=0 − blob",
    "DPG − DPG σ=0 (late)": "1: DPG − σ=0",
    "ANDPG − best other (late)": "2: ANDPG − best",
    "same, as fractions of each MDP's optimum": "2: same, ÷ optimum",
    "ANDPG − ADPG (late)": "2: ANDPG − ADPG",
    "ANDPG − ADPG, as fractions of each MDP's optimum": "2: same, ÷ optimum ",
    "ADPG − DPG (late)": "3: ADPG − DPG",
    "ANDPG − NDPG (late)": "3: ANDPG − NDPG",
    "momentum − DPG (early)": "4: CM − DPG, early",
    "DPG − momentum (late)": "4: DPG − CM, late",
    "worse adaptive − best other (late)": "5: adaptive − others",
    "ANDPG late level (thesis: ≈ 52)": "6: ANDPG level",
}


def ablation_matrix(table: pd.DataFrame) -> str:
    """
    :param table: rows of :func:`ablation` (several claims)
    :return: a Markdown table: one row per column of the ablation, one column per statistic, each
        cell the value, its 95% interval and the verdict (✓ holds, ✗ fails, · not shown)
    """
    statistics = list(dict.fromkeys(table["statistic"]))
    order = [*ABLATION_COLUMNS, *CLAIM_1_EXTRA_COLUMNS]
    columns = sorted(dict.fromkeys(table["column"]), key=lambda name: order.index(name) if name in order else len(order))
    header = ["", *(_SHORT_STATISTICS.get(name, name) for name in statistics)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for column in columns:
        cells = [f"`{column}`"]
        for statistic in statistics:
            match = table[(table["column"] == column) & (table["statistic"] == statistic)]
            if match.empty:
                cells.append("")
                continue
            row = match.iloc[0]
            cells.append(f"{row['value']:+.2f} [{row['ci_low']:+.2f}, {row['ci_high']:+.2f}] {_VERDICT_MARKS[row['verdict']]}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# ================================================================================ the code's results

_AS_DIR = "Adaptive Step Size/Adaptive Step Size With Average Reward Metric"
#: Learning curves the author's code saved (``.mat`` files of the code's repository): file → variables.
SAVED_CURVES: dict[str, tuple[str, ...]] = {
    f"{_AS_DIR}/DPG Comparison Results/Results With Blobs.mat": (
        "aDPG_c_256",
        "aDPG_c_512",
        "aNDPG_c_256",
        "aNDPG_c_512",
        "aNestDPG_c_256",
        "aNestDPG_c_512",
    ),
    f"{_AS_DIR}/Adaptive Classical Momentum/DPG/Classical Momentum/With Local Blobs/Code/"
    "Average Results for current Step-Size params.mat": ("cumulativeReward",),
    "Vanilla Policy Gradients/DPG/Toy MDP/With Local Reward Blobs/Code/All Results DPG Toy MDP.mat": ("meanReward",),
    "Momentum Based/Natural Policy Gradients/DPG/Toy MDP/With Blobs/All NDPG Results.mat": ("NDPG_1", "NDPG_2"),
    "Momentum Based/Natural Policy Gradients/SPG/Exp 2 SPG Average Over 25.mat": ("meanReward",),
    f"{_AS_DIR}/Adaptive Natural Policy Gradient (aNPG)/Grid World MDP/Code/All Results DPG Grid World MDP.mat": (
        "meanReward",
    ),
    f"{_AS_DIR}/Adaptive Policy Gradient(aPG)/Grid World MDP/Code/All Results Grid World Adaptive DPG.mat": ("meanReward",),
    f"{_AS_DIR}/Adaptive Natural Policy Gradient (aNPG)/Grid World MDP/Code/All Results Grid World Adaptive NDPG.mat": (
        "meanReward",
    ),
    f"{_AS_DIR}/Adaptive Natural Policy Gradient (aNPG)/Cart Pole MDP/Averaged Result/Averaged Result.mat": (
        "CartPole_1",
        "CartPole_2",
        "CartPole_3",
        "CartPole_4",
        "meanCumRwd",
    ),
}


def saved_curves(repository: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """
    The learning curves the author's code saved, summarised: first and last point, minimum and
    maximum (of the mean over the saved runs when a file holds one row per run).

    :param repository: a checkout of github.com/Riashat/Policy-Gradient-Reinforcement-Learning
    :return: one row per file and variable
    """
    from scipy.io import loadmat

    rows = []
    for relative, names in SAVED_CURVES.items():
        path = Path(repository) / relative
        if not path.is_file():
            rows.append({"file": relative, "variable": "(missing)"})
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the files hold MATLAB objects scipy cannot read (not the curves)
            data = loadmat(path)
        for name in names:
            curve = np.asarray(data[name], dtype=np.float64)
            runs = curve.shape[0] if curve.ndim == 2 else 1
            mean = curve.mean(axis=0) if curve.ndim == 2 else curve.ravel()
            rows.append(
                {
                    "file": relative,
                    "variable": name,
                    "runs": runs,
                    "points": mean.size,
                    "first": float(mean[0]),
                    "last": float(mean[-1]),
                    "min": float(mean.min()),
                    "max": float(mean.max()),
                }
            )
    return rows


# ==================================================================================== command line


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m sb3_dpg.experiments.as_published {reproduce,ablation,levels} ...``"""
    parser = argparse.ArgumentParser(prog="python -m sb3_dpg.experiments.as_published", description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    reproduce = commands.add_parser("reproduce", help="rerun a thesis figure as the author's code ran it")
    reproduce.add_argument("figure", help=f"one of {', '.join(AS_PUBLISHED_FIGURES)} or all")
    reproduce.add_argument("--out", help="output directory (default results/as-published/fig-FIGURE)")
    reproduce.add_argument("--seeds", type=int, help="seeds per curve (default the figure's)")
    reproduce.add_argument("--workers", type=int, help="worker processes (default all cores)")
    reproduce.add_argument("--png", help="also write the plot here")
    study = commands.add_parser("ablation", help="each claim × each switch of the author's procedure")
    study.add_argument("--claims", default="1,2,3,4", help="comma-separated claim numbers (1-6)")
    study.add_argument("--out", default="results/as-published/ablation", help="output directory")
    study.add_argument("--seeds", type=int, help="seeds per curve (default Toy 5, Grid World 3, Cart Pole 3)")
    study.add_argument("--workers", type=int, help="worker processes (default all cores)")
    study.add_argument("--columns", help="comma-separated columns (default all)")
    saved = commands.add_parser("saved", help="summarise the learning curves the author's code saved (.mat files)")
    saved.add_argument("repository", help="a checkout of github.com/Riashat/Policy-Gradient-Reinforcement-Learning")
    matrix = commands.add_parser("matrix", help="the ablation's tables of a directory as one Markdown table")
    matrix.add_argument("out", nargs="?", default="results/as-published/ablation", help="the ablation's directory")
    levels = commands.add_parser("levels", help="reference returns of the MDPs (start, -3 blob, optimum)")
    levels.add_argument("envs", nargs="*", default=["ToyMDP-v0", TOY, TOY_NO_BLOBS, GRID_WORLD])
    args = parser.parse_args(argv)
    if args.command == "reproduce":
        out = args.out or f"results/as-published/fig-{args.figure}"
        outcome = reproduce_as_published(args.figure, out, args.seeds, args.workers, args.png)
        if args.figure == "all":
            print(f"All figures as published: {outcome['wall_time']:.1f} s")
    elif args.command == "ablation":
        ablation(
            [c.strip() for c in args.claims.split(",") if c.strip()],
            args.out,
            args.seeds,
            args.workers,
            [c.strip() for c in args.columns.split(",")] if args.columns else None,
        )
    elif args.command == "matrix":
        import pandas as pd

        frames = [pd.read_csv(path, dtype={"claim": str}) for path in sorted(Path(args.out).glob("ablation-[0-9]*.csv"))]
        print(ablation_matrix(pd.concat(frames, ignore_index=True)))
    elif args.command == "saved":
        for row in saved_curves(args.repository):
            if "runs" not in row:
                print(f"{row['file']}: missing")
                continue
            print(
                f"{row['file']} :: {row['variable']}: {row['runs']} run(s) × {row['points']} points, "
                f"first {row['first']:.2f}, last {row['last']:.2f}, min {row['min']:.2f}, max {row['max']:.2f}"
            )
    else:
        for env_id in args.envs:
            print(f"{env_id}: " + ", ".join(f"{name} = {value:g}" for name, value in reference_levels(env_id).items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
