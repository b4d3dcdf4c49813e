"""The Toy MDP of Islam (2015), §3.2.1: a noisy 1-D chain with a goal and local reward blobs."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from .base import BatchMDP, _check_finite, _check_non_negative, _check_positive


class ToyMDP(BatchMDP):
    """
    Toy MDP of Islam (2015), "Improving Convergence of Deterministic Policy Gradient Algorithms in
    Reinforcement Learning", UCL, §3.2.1.

    - State ``s ∈ [-bound, bound]`` (1-D), action ``a ∈ [-1, 1]`` (clipped).
    - Transition ``s' = s + a + ε``, ``ε ~ N(0, noise_std²)``; a successor outside
      ``[-bound, bound]`` is replaced by ``s' = 0``. That reset is part of the dynamics, not a
      termination: the episode goes on until the time limit.
    - Start ``s_0 ~ N(0, start_std²)``, clipped to the box.
    - Reward on the state the action is taken in:
      ``r(s) = exp(-|s - goal|) + Σ_k w_k exp(-|s - c_k|)``.

    The local blobs make the policy landscape multi-modal on purpose (§3.2.1). The default blob
    weights (0.4, 0.4, 0.4) are the thesis's; the author's code used (0.3, 0.2, 0.2). The variant
    without blobs is ``ToyMDP(blob_centres=(), blob_weights=())``.

    :param goal: Centre of the main reward peak.
    :param blob_centres: Centres ``c_k`` of the local reward blobs.
    :param blob_weights: Weights ``w_k`` of the local blobs, one per centre.
    :param noise_std: Standard deviation of the transition noise (0 makes it deterministic).
    :param start_std: Standard deviation of the start state around 0.
    :param bound: Half-width of the state interval.
    :param render_mode: ``None`` or ``"rgb_array"`` (a picture of where the state is).
    """

    horizon: ClassVar[int] = 20

    def __init__(
        self,
        *,
        goal: float = 3.0,
        blob_centres: Sequence[float] = (1.0, 2.0, -3.0),
        blob_weights: Sequence[float] = (0.4, 0.4, 0.4),
        noise_std: float = 0.02,
        start_std: float = 0.1,
        bound: float = 4.0,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(render_mode)
        goal_arr = _check_finite("goal", goal)
        if goal_arr.ndim != 0:
            raise ValueError(f"goal must be a scalar, got {goal!r}")
        centres = _check_finite("blob_centres", blob_centres).reshape(-1)
        weights = _check_finite("blob_weights", blob_weights).reshape(-1)
        if centres.shape != weights.shape:
            raise ValueError(
                f"blob_centres and blob_weights must have the same length, got {centres.size} centres "
                f"and {weights.size} blob_weights"
            )
        self.goal = float(goal_arr)
        self.blob_centres = tuple(float(c) for c in centres)
        self.blob_weights = tuple(float(w) for w in weights)
        self.noise_std = _check_non_negative("noise_std", noise_std)
        self.start_std = _check_non_negative("start_std", start_std)
        self.bound = _check_positive("bound", bound)

        # The goal is a blob of weight 1, so the whole reward is one broadcast and one product.
        self._peak_centres = np.concatenate(([self.goal], centres))
        self._peak_weights = np.concatenate(([1.0], weights))

        self._init_spaces(np.array([-self.bound]), np.array([self.bound]), np.array([-1.0]), np.array([1.0]))

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """
        Draw ``s_0 ~ N(0, start_std²)``, clipped to the state interval.

        :param n: Number of states.
        :param rng: Random generator.
        :return: Array of shape ``(n, 1)``.
        """
        states = self.start_std * rng.standard_normal((n, 1))
        return np.clip(states, -self.bound, self.bound, out=states)

    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """
        ``r(s) = exp(-|s - goal|) + Σ_k w_k exp(-|s - c_k|)``; the action does not enter.

        :param states: Array of shape ``(n, 1)``.
        :param actions: Array of shape ``(n, 1)`` (unused).
        :return: Array of shape ``(n,)``.
        """
        return np.exp(-np.abs(states - self._peak_centres)) @ self._peak_weights

    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        next_states = states + actions
        if self.noise_std > 0.0:
            next_states += self.noise_std * rng.standard_normal(next_states.shape)
        next_states[np.abs(next_states) > self.bound] = 0.0
        return next_states
