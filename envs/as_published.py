"""
The thesis's MDPs as the author's MATLAB code ran them (Islam 2015; the code is
github.com/Riashat/Policy-Gradient-Reinforcement-Learning).

The MDPs of ``envs/toy.py``, ``envs/grid_world.py`` and ``envs/cart_pole.py`` follow the thesis's
text (§3.2). The author's code differs from that text in its geometry, resets, noise and rewards;
the classes here follow the code (``Toy.m``, ``ContinuousGridWorldMDP.m``, ``CartPole.m``), so
that the figures can be rerun on the MDP each curve was actually run on:

- ``ToyMDPAsPublished-v0``: blob weights 0.3, 0.2, 0.2; only a successor above 4 is reset (to 0,
  before the noise); the start ``0.1·N(0, 1)`` is not clipped;
- ``ToyMDPNoBlobsAsPublished-v0``: the same chain with the blob terms commented out, as in the
  adaptive vanilla DPG runs (``Adaptive Policy Gradient(aPG)/DPG/Toy With Blob/Code/Toy.m``);
- ``GridWorldMDPAsPublished-v0``: the box ``[0, 4]²``, one start draw for both coordinates,
  actions ``[0,1]`` up, ``(1,2]`` down, ``(2,3]`` right, ``(3,4]`` left, ``(4,5]`` and anything
  outside ``[0, 5]`` still, squared-distance Gaussian rewards;
- ``CartPoleMDPAsPublished-v0``: ``U[-10, 10]`` noise on every force, no ``/2`` on the
  ``sin 2θ`` term, no speed limit.

States are not confined to a box (the Toy chain has no lower reset, Cart Pole no speed limit, and
the noise is added after a reset): the observation spaces are unbounded, and each class names the
box the code draws its random RBF centres from (``feature_box``, ``uniform_state`` in the code).
Each class implements the code's own action handling (clipping, or none), so ``batch_step`` and
``batch_step_unchecked`` are the same function and any action may be sent.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from gymnasium import spaces

from .base import BatchMDP, _check_finite, _check_non_negative, _check_positive
from .cart_pole import wrap_angle


class _AsPublishedMDP(BatchMDP):
    """
    Common part of the as-published MDPs: unbounded float32 observations, the code's own action
    handling in :meth:`batch_step_unchecked` (so nothing is clipped before it), and a picture of
    the state drawn within :attr:`feature_box`.
    """

    #: ``(low, high)`` of the box the code draws its random RBF centres from (``uniform_state``).
    feature_box: tuple[tuple[float, ...], tuple[float, ...]]

    def _init_unbounded_spaces(self, obs_dim: int, act_low: np.ndarray, act_high: np.ndarray) -> None:
        """
        :param obs_dim: state dimension
        :param act_low: the action box the thesis gives (the code may accept actions outside it)
        :param act_high: its upper corner
        """
        self._init_spaces(np.full(obs_dim, -np.inf), np.full(obs_dim, np.inf), act_low, act_high)

    def batch_step(
        self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Advance a batch of states by one step with the code's action handling (no clipping here).

        :param states: current states, shape ``(n, obs_dim)``
        :param actions: actions, ``n · act_dim`` values, in any range
        :param rng: generator for the transition noise
        :return: ``(next_states, rewards, terminated)``
        """
        states = np.asarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != self.obs_dim:
            raise ValueError(f"states must have shape (n, {self.obs_dim}), got {states.shape}")
        actions = np.asarray(actions, dtype=np.float64).reshape(len(states), self.act_dim)
        return self.batch_step_unchecked(states, actions, rng)

    def render(self) -> np.ndarray | None:
        """:return: the base class's picture, with the state placed within :attr:`feature_box`"""
        if self.render_mode != "rgb_array" or self._states is None:
            return super().render()
        low, high = (np.asarray(corner, dtype=np.float64) for corner in self.feature_box)
        states = self._states
        self._states = np.clip(states, low, high)
        bounded = self.observation_space
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        try:
            return super().render()
        finally:
            self._states, self.observation_space = states, bounded


class ToyMDPAsPublished(_AsPublishedMDP):
    """
    The Toy MDP of the author's ``Toy.m`` (Islam 2015, §3.2.1, as run).

    - ``s' = s + clip(a, -1, 1)``; a successor above ``reset_above`` (4) becomes 0; then the noise
      ``N(0, noise_std²)`` is added. Nothing resets below -4: the chain is open to the left.
    - Start ``s_0 = start_std · N(0, 1)`` (not clipped).
    - Reward on the state the action is taken in:
      ``r(s) = exp(-|s - 3|) + 0.3 exp(-|s - 1|) + 0.2 exp(-|s - 2|) + 0.2 exp(-|s + 3|)``.
    - The code's random RBF centres are drawn from ``U[-4, 4]`` (:attr:`feature_box`).

    :param goal: centre of the goal peak
    :param blob_centres: centres of the local blobs
    :param blob_weights: their weights (the code's 0.3, 0.2, 0.2; ``()`` for the no-blob variant)
    :param noise_std: transition noise
    :param start_std: standard deviation of the start state
    :param reset_above: a successor above this is reset to 0
    :param render_mode: ``None`` or ``"rgb_array"``
    """

    horizon: ClassVar[int] = 20
    feature_box = ((-4.0,), (4.0,))

    def __init__(
        self,
        *,
        goal: float = 3.0,
        blob_centres: Sequence[float] = (1.0, 2.0, -3.0),
        blob_weights: Sequence[float] = (0.3, 0.2, 0.2),
        noise_std: float = 0.02,
        start_std: float = 0.1,
        reset_above: float = 4.0,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(render_mode)
        centres = _check_finite("blob_centres", blob_centres).reshape(-1)
        weights = _check_finite("blob_weights", blob_weights).reshape(-1)
        if centres.shape != weights.shape:
            raise ValueError(f"blob_centres ({centres.size}) and blob_weights ({weights.size}) must have the same length")
        self.goal = float(_check_finite("goal", goal))
        self.blob_centres = tuple(float(c) for c in centres)
        self.blob_weights = tuple(float(w) for w in weights)
        self.noise_std = _check_non_negative("noise_std", noise_std)
        self.start_std = _check_non_negative("start_std", start_std)
        self.reset_above = float(_check_finite("reset_above", reset_above))
        self._peak_centres = np.concatenate(([self.goal], centres))
        self._peak_weights = np.concatenate(([1.0], weights))
        self._init_unbounded_spaces(1, np.array([-1.0]), np.array([1.0]))

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """:return: ``start_std · N(0, 1)``, shape ``(n, 1)``"""
        return self.start_std * rng.standard_normal((n, 1))

    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """:return: ``exp(-|s - goal|) + Σ_k w_k exp(-|s - c_k|)``, shape ``(n,)``; the action does not enter"""
        return np.exp(-np.abs(np.asarray(states, dtype=np.float64).reshape(-1, 1) - self._peak_centres)) @ self._peak_weights

    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        next_states = states + np.minimum(np.maximum(actions, -1.0), 1.0)
        next_states[next_states > self.reset_above] = 0.0
        if self.noise_std > 0.0:
            next_states += self.noise_std * rng.standard_normal(next_states.shape)
        return next_states


#: Displacement of the code's moves, by index: up, down, right, left, still.
_GRID_MOVES = np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]])


class GridWorldMDPAsPublished(_AsPublishedMDP):
    """
    The Grid World of the author's ``ContinuousGridWorldMDP.m`` (Islam 2015, §3.2.2, as run).

    - State in the box ``[0, 4]²``; start ``(z, z)·start_std`` with one draw ``z ~ N(0, 1)`` for
      both coordinates (``[0.1 0.1]*randn(1)``).
    - One action ``a``, not clipped: ``[0, 1]`` up (+y), ``(1, 2]`` down, ``(2, 3]`` right (+x),
      ``(3, 4]`` left, ``(4, 5]`` still, and anything outside ``[0, 5]`` still.
    - A move that leaves the box resets to ``(0, 0)``; then ``N(0, noise_std²)`` is added to each
      coordinate (so states can lie just outside the box, and the next move from there resets).
    - Reward on the state the action is taken in:
      ``exp(-scale·‖s - (3,3)‖²) + 0.4 exp(-scale·‖s - (1,1)‖²)`` with ``scale = 1/2`` as in the
      adaptive folders whose runs the thesis plots (the vanilla, natural and Nesterov folders have
      ``scale = 0.25²/2 = 0.03125``).

    :param goal: the goal
    :param distractor: the local blob
    :param distractor_weight: its weight
    :param reward_scale: ``scale`` above
    :param noise_std: move noise per coordinate
    :param start_std: scale of the start draw
    :param size: the box is ``[0, size]²``
    :param render_mode: ``None`` or ``"rgb_array"``
    """

    horizon: ClassVar[int] = 50
    feature_box = ((0.0, 0.0), (4.0, 4.0))

    def __init__(
        self,
        *,
        goal: Sequence[float] = (3.0, 3.0),
        distractor: Sequence[float] = (1.0, 1.0),
        distractor_weight: float = 0.4,
        reward_scale: float = 0.5,
        noise_std: float = 0.02,
        start_std: float = 0.1,
        size: float = 4.0,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(render_mode)
        self.goal = _check_finite("goal", goal).reshape(2)
        self.distractor = _check_finite("distractor", distractor).reshape(2)
        self.distractor_weight = float(_check_finite("distractor_weight", distractor_weight))
        self.reward_scale = _check_positive("reward_scale", reward_scale)
        self.noise_std = _check_non_negative("noise_std", noise_std)
        self.start_std = _check_non_negative("start_std", start_std)
        self.size = _check_positive("size", size)
        self.feature_box = ((0.0, 0.0), (self.size, self.size))
        self._init_unbounded_spaces(2, np.array([0.0]), np.array([5.0]))

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """:return: ``(z, z)·start_std``, one ``z ~ N(0, 1)`` per state, shape ``(n, 2)``"""
        return np.repeat(self.start_std * rng.standard_normal((n, 1)), 2, axis=1)

    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """:return: the two Gaussian blobs in squared distance, shape ``(n,)``; the action does not enter"""
        goal = np.sum((states - self.goal) ** 2, axis=1)
        distractor = np.sum((states - self.distractor) ** 2, axis=1)
        return np.exp(-self.reward_scale * goal) + self.distractor_weight * np.exp(-self.reward_scale * distractor)

    @staticmethod
    def move_index(actions: np.ndarray) -> np.ndarray:
        """
        :param actions: shape ``(n, 1)``, any values
        :return: the code's move per action, an index into up, down, right, left, still
        """
        a = actions[:, 0]
        index = np.full(len(a), 4, dtype=np.intp)  # still: (4, 5] and anything outside [0, 5]
        index[(a > 3.0) & (a <= 4.0)] = 3
        index[(a > 2.0) & (a <= 3.0)] = 2
        index[(a > 1.0) & (a <= 2.0)] = 1
        index[(a >= 0.0) & (a <= 1.0)] = 0
        return index

    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        next_states = states + _GRID_MOVES[self.move_index(actions)]
        outside = (next_states < 0.0) | (next_states > self.size)
        next_states[outside[:, 0] | outside[:, 1]] = 0.0
        if self.noise_std > 0.0:
            next_states += self.noise_std * rng.standard_normal(next_states.shape)
        return next_states


class CartPoleMDPAsPublished(_AsPublishedMDP):
    """
    The Cart Pole of the author's ``CartPole.m`` (the same in every folder; Islam 2015, §3.2.3, as run).

    - State ``(θ, θ̇)``, θ wrapped to ``[-π, π)``; start ``(-π, 0)`` (the code's ``mod(π + π, 2π) - π``).
    - The force is clipped to ``±max_force`` and then ``U[-force_noise, force_noise]`` is added,
      in training and in evaluation alike.
    - Explicit Euler step from the old state: ``θ' = wrap(θ + dt θ̇)``,
      ``θ̇' = θ̇ + dt (g sin θ - α m l θ̇² sin 2θ - α cos θ u) / (4l/3 - α m l cos² θ)`` with
      ``α = 1/(m + M)``: the ``sin 2θ`` term has no ``/2``, and θ̇ is not limited.
    - Reward on the state the action is taken in: ``(1 + cos θ)/2``.
    - The code's random RBF centres are drawn from ``[-π, π] × [-4π, 4π]`` (:attr:`feature_box`),
      with the distance ``Δθ_wrapped² + Δθ̇²/4``.

    :param pole_mass: ``m``
    :param cart_mass: ``M``
    :param pole_length: ``l``
    :param gravity: ``g``
    :param dt: Euler step
    :param max_force: the clip on the force
    :param force_noise: half-width of the uniform force noise
    :param render_mode: ``None`` or ``"rgb_array"``
    """

    horizon: ClassVar[int] = 100
    feature_box = ((-np.pi, -4.0 * np.pi), (np.pi, 4.0 * np.pi))

    def __init__(
        self,
        *,
        pole_mass: float = 2.0,
        cart_mass: float = 8.0,
        pole_length: float = 0.5,
        gravity: float = 9.8,
        dt: float = 0.1,
        max_force: float = 50.0,
        force_noise: float = 10.0,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(render_mode)
        self.pole_mass = _check_positive("pole_mass", pole_mass)
        self.cart_mass = _check_positive("cart_mass", cart_mass)
        self.pole_length = _check_positive("pole_length", pole_length)
        self.gravity = float(_check_finite("gravity", gravity))
        self.dt = _check_positive("dt", dt)
        self.max_force = _check_positive("max_force", max_force)
        self.force_noise = _check_non_negative("force_noise", force_noise)
        self._alpha = 1.0 / (self.pole_mass + self.cart_mass)
        self._aml = self._alpha * self.pole_mass * self.pole_length
        self._init_unbounded_spaces(2, np.array([-self.max_force]), np.array([self.max_force]))
        self._start = np.array([[-np.pi, 0.0]])  # the code's mod(π + π, 2π) - π

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """:return: ``(-π, 0)`` repeated, shape ``(n, 2)`` (deterministic)"""
        return np.repeat(self._start, n, axis=0)

    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """:return: ``(1 + cos θ)/2``, shape ``(n,)``"""
        return 0.5 * (1.0 + np.cos(states[:, 0]))

    def forces(self, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """:return: the clipped force plus the uniform noise, shape ``(n,)``"""
        force = np.minimum(np.maximum(actions[:, 0], -self.max_force), self.max_force)
        if self.force_noise > 0.0:
            force = force + rng.uniform(-self.force_noise, self.force_noise, size=force.shape)
        return force

    def angular_acceleration(self, states: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """:return: the code's ``θ̈`` (``sin 2θ`` without ``/2``), shape ``(n,)``"""
        theta, theta_dot = states[:, 0], states[:, 1]
        numerator = (
            self.gravity * np.sin(theta)
            - self._aml * theta_dot**2 * np.sin(2.0 * theta)
            - self._alpha * np.cos(theta) * forces
        )
        return numerator / (4.0 * self.pole_length / 3.0 - self._aml * np.cos(theta) ** 2)

    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        theta_ddot = self.angular_acceleration(states, self.forces(actions, rng))
        next_states = np.empty_like(states)
        next_states[:, 0] = wrap_angle(states[:, 0] + self.dt * states[:, 1])
        next_states[:, 1] = states[:, 1] + self.dt * theta_ddot
        return next_states


#: ``(id, entry point, horizon, kwargs)`` of the as-published MDPs, registered by the package.
REGISTRATIONS: tuple[tuple[str, str, int, dict[str, object]], ...] = (
    ("ToyMDPAsPublished-v0", "sb3_dpg_envs.as_published:ToyMDPAsPublished", ToyMDPAsPublished.horizon, {}),
    (
        "ToyMDPNoBlobsAsPublished-v0",
        "sb3_dpg_envs.as_published:ToyMDPAsPublished",
        ToyMDPAsPublished.horizon,
        {"blob_centres": (), "blob_weights": ()},
    ),
    ("GridWorldMDPAsPublished-v0", "sb3_dpg_envs.as_published:GridWorldMDPAsPublished", GridWorldMDPAsPublished.horizon, {}),
    ("CartPoleMDPAsPublished-v0", "sb3_dpg_envs.as_published:CartPoleMDPAsPublished", CartPoleMDPAsPublished.horizon, {}),
)
