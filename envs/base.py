"""A Gymnasium environment whose dynamics are written once, vectorised over a batch of states.

The MDPs of Islam (2015), "Improving Convergence of Deterministic Policy Gradient Algorithms in
Reinforcement Learning", UCL, section 3.2, are small enough that a learner gains far more from
stepping many episodes in one numpy call than from a Python loop over
:class:`gymnasium.Env` instances. :class:`BatchMDP` therefore exposes the transition as a batch
function and implements the ordinary single-environment ``reset``/``step`` on top of it, so the
two paths cannot drift apart.
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class BatchMDP(gym.Env[np.ndarray, np.ndarray], abc.ABC):
    """Abstract base of the thesis MDPs (Islam 2015, §3.2): batch dynamics plus a Gymnasium facade.

    State and observation coincide: the state is stored already wrapped or clipped into the
    observation box, in float64, and observed as its float32 cast. Subclasses set
    ``observation_space``, ``action_space`` (float32 :class:`~gymnasium.spaces.Box` with finite
    bounds) and ``horizon``, and implement :meth:`sample_initial_states`, :meth:`reward` and
    :meth:`_transition`. The episode only ends by the time limit, which the registration adds as
    a :class:`~gymnasium.wrappers.TimeLimit` of ``horizon`` steps; ``terminated`` is part of the
    batch API so that MDPs with true terminal states fit the same interface.
    """

    #: Episode length used by the thesis, and ``max_episode_steps`` at registration.
    horizon: ClassVar[int]
    #: Whether ``terminated`` can ever be true. The thesis MDPs end only by the time limit, which
    #: lets a batched evaluation skip the per-step termination bookkeeping.
    can_terminate: ClassVar[bool] = False
    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    observation_space: spaces.Box
    action_space: spaces.Box

    def __init__(self, render_mode: str | None = None) -> None:
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        # Kept as a batch of one, so that ``step`` hands it to ``batch_step`` without reshaping.
        self._states: np.ndarray | None = None

    def _init_spaces(self, obs_low: np.ndarray, obs_high: np.ndarray, act_low: np.ndarray, act_high: np.ndarray) -> None:
        """
        Build the float32 spaces and cache the float64 action bounds used for clipping.

        :param obs_low: Lower bound of the observation box.
        :param obs_high: Upper bound of the observation box.
        :param act_low: Lower bound of the action box.
        :param act_high: Upper bound of the action box.
        """
        # Rounding to float32 is monotone, so a float64 state inside [low, high] casts to a float32
        # observation inside the float32-rounded box: ``observation_space.contains`` always holds.
        self.observation_space = spaces.Box(
            np.asarray(obs_low, dtype=np.float32), np.asarray(obs_high, dtype=np.float32), dtype=np.float32
        )
        self.action_space = spaces.Box(
            np.asarray(act_low, dtype=np.float32), np.asarray(act_high, dtype=np.float32), dtype=np.float32
        )
        self.obs_dim: int = int(self.observation_space.shape[0])
        self.act_dim: int = int(self.action_space.shape[0])
        # Clip with the bounds the user sees (the float32 box), in float64 for the dynamics.
        self._act_low = self.action_space.low.astype(np.float64)
        self._act_high = self.action_space.high.astype(np.float64)

    # ----------------------------------------------------------------------------------------
    # Batch API
    # ----------------------------------------------------------------------------------------
    @abc.abstractmethod
    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """
        Draw ``n`` states from the start distribution.

        :param n: Number of states.
        :param rng: Random generator to draw from.
        :return: float64 array of shape ``(n, obs_dim)``.
        """

    @abc.abstractmethod
    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """
        Reward of taking (already clipped) ``actions`` in ``states``.

        :param states: float64 array of shape ``(n, obs_dim)``.
        :param actions: float64 array of shape ``(n, act_dim)``, inside the action box.
        :return: float64 array of shape ``(n,)``.
        """

    @abc.abstractmethod
    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """
        Successor states; must not modify ``states`` in place.

        :param states: float64 array of shape ``(n, obs_dim)``.
        :param actions: float64 array of shape ``(n, act_dim)``, inside the action box.
        :param rng: Random generator for the transition noise.
        :return: New float64 array of shape ``(n, obs_dim)``, inside the observation box.
        """

    def batch_step(
        self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Advance a batch of states by one step.

        The reward is that of the state the action is taken in, before the transition
        (Islam 2015, §3.2). The environment's own state is not touched.

        :param states: Current states, shape ``(n, obs_dim)``.
        :param actions: Actions, shape ``(n, act_dim)`` (or anything of ``n * act_dim`` elements);
            clipped to the action box here (infinities are clipped too; NaN is not checked for,
            on the hot path, and must not be sent).
        :param rng: Random generator for the transition noise.
        :return: ``(next_states, rewards, terminated)`` of shapes ``(n, obs_dim)``, ``(n,)`` and
            ``(n,)`` (bool; all False for the thesis MDPs).
        """
        states = np.asarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != self.obs_dim:
            raise ValueError(f"states must have shape (n, {self.obs_dim}), got {states.shape}")
        n = states.shape[0]
        actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(n, self.act_dim), self._act_low, self._act_high)
        return self.batch_step_unchecked(states, actions, rng)

    def batch_step_unchecked(
        self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        :meth:`batch_step` for a caller that guarantees its preconditions: float64 ``states`` of
        shape ``(n, obs_dim)`` and float64 ``actions`` of shape ``(n, act_dim)`` already inside the
        action box (as a policy's clipped actions are). Nothing is checked or clipped, which is a
        sixth of a batched step: a greedy evaluation every trial takes one per episode step.
        """
        rewards = self.reward(states, actions)
        next_states = self._transition(states, actions, rng)
        return next_states, rewards, np.zeros(len(states), dtype=bool)

    def observe(self, states: np.ndarray) -> np.ndarray:
        """
        Observations of a batch of states (the float32 cast of the state).

        :param states: States, shape ``(n, obs_dim)``.
        :return: float32 array of shape ``(n, obs_dim)``.
        """
        return np.asarray(states).astype(np.float32)

    # ----------------------------------------------------------------------------------------
    # Gymnasium API
    # ----------------------------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray | None:
        """The current float64 state (a copy), or None before the first ``reset``."""
        return None if self._states is None else self._states[0].copy()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """
        Start an episode from the start distribution.

        :param seed: Seed for ``self.np_random`` (only re-seeded when given).
        :param options: Unused.
        :return: ``(observation, info)``.
        """
        super().reset(seed=seed)
        self._states = self.sample_initial_states(1, self.np_random)
        return self.observe(self._states)[0], {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """
        Take one action; the same code as :meth:`batch_step` on a batch of one.

        :param action: Action of shape ``(act_dim,)``; clipped to the action box.
        :return: ``(observation, reward, terminated, truncated, info)``; ``truncated`` is always
            False here, the registered environments add the time limit.
        """
        if self._states is None:
            raise gym.error.ResetNeeded(f"{type(self).__name__}: call reset() before step().")
        next_states, rewards, terminated = self.batch_step(
            self._states, np.asarray(action, dtype=np.float64).reshape(1, -1), self.np_random
        )
        self._states = next_states
        return self.observe(next_states)[0], float(rewards[0]), bool(terminated[0]), False, {}

    def render(self) -> np.ndarray | None:
        """
        Draw the state as a picture: a marker at the state's place in the observation box
        (a strip for one dimension, a square for two).

        :return: an ``(H, W, 3)`` uint8 image with ``render_mode="rgb_array"``, else None.
        """
        if self.render_mode != "rgb_array":
            return None
        height, width = (32, 256) if self.obs_dim == 1 else (160, 160)
        image = np.full((height, width, 3), 255, dtype=np.uint8)
        if self._states is None:
            return image
        low, high = self.observation_space.low, self.observation_space.high
        place = (self._states[0] - low) / (high - low)
        col = int(np.clip(place[0], 0.0, 1.0) * (width - 1))
        row = height // 2 if self.obs_dim == 1 else int((1.0 - np.clip(place[1], 0.0, 1.0)) * (height - 1))
        image[max(row - 3, 0) : row + 4, max(col - 3, 0) : col + 4] = (200, 30, 30)
        return image


def _check_finite(name: str, value: Any) -> np.ndarray:
    """
    Convert a constructor parameter to a float64 array and insist that it is finite.

    :param name: Parameter name, for the error message.
    :param value: Scalar or sequence.
    :return: The float64 array.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real number or sequence of them, got {value!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def _check_non_negative(name: str, value: float) -> float:
    """
    Validate a scalar that must be finite and >= 0 (a noise standard deviation).

    :param name: Parameter name, for the error message.
    :param value: The value.
    :return: The value as a float.
    """
    arr = _check_finite(name, value)
    if arr.ndim != 0 or arr < 0:
        raise ValueError(f"{name} must be a non-negative scalar, got {value!r}")
    return float(arr)


def _check_positive(name: str, value: float) -> float:
    """
    Validate a scalar that must be finite and > 0.

    :param name: Parameter name, for the error message.
    :param value: The value.
    :return: The value as a float.
    """
    arr = _check_finite(name, value)
    if arr.ndim != 0 or arr <= 0:
        raise ValueError(f"{name} must be a positive scalar, got {value!r}")
    return float(arr)
