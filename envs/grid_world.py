"""The Grid World MDP of Islam (2015), §3.2.2: a continuous 2-D grid with a goal and a distractor."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from .base import BatchMDP, _check_finite, _check_non_negative, _check_positive

#: Displacement of each discrete move: still, left (-x), right (+x), up (+y), down (-y).
_MOVES = np.array([[0.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


class GridWorldMDP(BatchMDP):
    """
    Grid World MDP of Islam (2015), "Improving Convergence of Deterministic Policy Gradient
    Algorithms in Reinforcement Learning", UCL, §3.2.2.

    - State ``s ∈ [-bound, bound]²``; start ``(0, 0) + N(0, start_std²)`` per coordinate, clipped.
    - One continuous action ``a ∈ [0, 5]`` (clipped); ``k = ⌊a⌋`` picks a move, with ``a = 5``
      counting as 4: 0 still, 1 left (-x), 2 right (+x), 3 up (+y), 4 down (-y).
    - ``s' = s + move_k + ε``, ``ε ~ N(0, noise_std² I)``; the noise applies to every action,
      including "still". A successor with any coordinate outside the box is replaced by
      ``(0, 0)``; that is part of the dynamics, not a termination.
    - Reward on the state the action is taken in:
      ``r(s) = exp(-‖s - goal‖/2) + distractor_weight · exp(-‖s - distractor‖/2)``.

    :param goal: Position of the main reward peak.
    :param distractor: Position of the local reward blob.
    :param distractor_weight: Weight of the local blob.
    :param noise_std: Standard deviation of the move noise per coordinate (0: deterministic).
    :param start_std: Standard deviation of the start state around the origin.
    :param bound: Half-width of the square state box.
    :param render_mode: ``None`` or ``"rgb_array"`` (a picture of where the state is).
    """

    horizon: ClassVar[int] = 50

    def __init__(
        self,
        *,
        goal: Sequence[float] = (3.0, 3.0),
        distractor: Sequence[float] = (1.0, 1.0),
        distractor_weight: float = 0.5,
        noise_std: float = 0.02,
        start_std: float = 0.1,
        bound: float = 4.0,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(render_mode)
        goal_arr = _check_finite("goal", goal)
        if goal_arr.shape != (2,):
            raise ValueError(f"goal must be a 2-D point, got {goal!r}")
        distractor_arr = _check_finite("distractor", distractor)
        if distractor_arr.shape != (2,):
            raise ValueError(f"distractor must be a 2-D point, got {distractor!r}")
        weight_arr = _check_finite("distractor_weight", distractor_weight)
        if weight_arr.ndim != 0:
            raise ValueError(f"distractor_weight must be a scalar, got {distractor_weight!r}")
        self.goal = goal_arr
        self.distractor = distractor_arr
        self.distractor_weight = float(weight_arr)
        self.noise_std = _check_non_negative("noise_std", noise_std)
        self.start_std = _check_non_negative("start_std", start_std)
        self.bound = _check_positive("bound", bound)

        self._init_spaces(np.full(2, -self.bound), np.full(2, self.bound), np.array([0.0]), np.array([5.0]))

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """
        Draw ``(0, 0) + N(0, start_std² I)``, clipped to the box.

        :param n: Number of states.
        :param rng: Random generator.
        :return: Array of shape ``(n, 2)``.
        """
        states = self.start_std * rng.standard_normal((n, 2))
        return np.clip(states, -self.bound, self.bound, out=states)

    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """
        ``r(s) = exp(-‖s - goal‖/2) + w · exp(-‖s - distractor‖/2)``; the action does not enter.

        :param states: Array of shape ``(n, 2)``.
        :param actions: Array of shape ``(n, 1)`` (unused).
        :return: Array of shape ``(n,)``.
        """
        to_goal = states - self.goal
        to_distractor = states - self.distractor
        return np.exp(-0.5 * np.hypot(to_goal[:, 0], to_goal[:, 1])) + self.distractor_weight * np.exp(
            -0.5 * np.hypot(to_distractor[:, 0], to_distractor[:, 1])
        )

    @staticmethod
    def move_index(actions: np.ndarray) -> np.ndarray:
        """
        Discrete move selected by clipped actions: ``⌊a⌋`` with ``a = 5`` counted as 4.

        :param actions: Actions inside ``[0, 5]``, shape ``(n, 1)``.
        :return: Integer array of shape ``(n,)`` with values in 0..4.
        """
        # The actions are non-negative after clipping, so truncation towards zero is the floor.
        return np.minimum(actions[:, 0], 4.0).astype(np.intp)

    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        next_states = states + _MOVES[self.move_index(actions)]
        if self.noise_std > 0.0:
            next_states += self.noise_std * rng.standard_normal(next_states.shape)
        outside = np.abs(next_states) > self.bound
        next_states[outside.any(axis=1)] = 0.0
        return next_states
