"""The Cart Pole MDP used by Islam (2015), §3.2.3: swing-up of the LSPI inverted pendulum on a cart."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .base import BatchMDP, _check_finite, _check_positive

_TWO_PI = 2.0 * np.pi


def wrap_angle(theta: np.ndarray) -> np.ndarray:
    """
    Wrap angles to ``[-π, π)``.

    :param theta: Angles in radians (any shape).
    :return: New array of wrapped angles; ``π`` itself maps to ``-π``.
    """
    wrapped = np.mod(theta + np.pi, _TWO_PI) - np.pi
    # np.mod can round a tiny negative dividend up to exactly 2π, which would give +π.
    wrapped[wrapped >= np.pi] -= _TWO_PI
    return wrapped


class CartPoleMDP(BatchMDP):
    """
    Cart Pole MDP of Islam (2015), "Improving Convergence of Deterministic Policy Gradient
    Algorithms in Reinforcement Learning", UCL, §3.2.3.

    The thesis took this MDP from its research group's library without describing it; this is
    the inverted pendulum on a cart of the LSPI benchmark (Wang, Tanaka and Griffin 1996;
    Lagoudakis and Parr 2003), posed as a swing-up task from the hanging position.

    - State ``(θ, θ̇)`` with ``θ`` wrapped to ``[-π, π)`` (0 is upright).
    - Start hanging down: ``θ = π`` (stored wrapped as ``-π``), ``θ̇ = 0``; deterministic.
    - Force ``u ∈ [-max_force, max_force]`` (clipped); with ``α = 1/(m + M)``,
      ``θ̈ = (g sin θ - α m l θ̇² sin(2θ)/2 - α cos θ · u) / (4l/3 - α m l cos² θ)``.
    - Explicit Euler step of length ``dt``: ``θ' = θ + dt θ̇``, ``θ̇' = θ̇ + dt θ̈`` (both from the
      old state), then ``θ'`` is wrapped and ``θ̇'`` clipped to ``[-max_speed, max_speed]``.
      The speed limit is a choice of this implementation, not of the thesis or LSPI: it keeps
      the observation box finite (as the RBF features need). With the default parameters the
      unforced pole passes the bottom at about 7.9 rad/s when falling from upright, so 10 rad/s
      leaves room for a swing-up; the limit binds only for policies that keep pumping energy in
      (bang-bang pumping reaches about 23 rad/s within 100 steps without it).
    - Reward on the state the action is taken in: ``r = (1 + cos θ)/2`` (1 upright, 0 hanging).
    - No transition noise and no termination: the episode ends at the time limit.

    :param pole_mass: Pole mass ``m`` (kg).
    :param cart_mass: Cart mass ``M`` (kg).
    :param pole_length: Pole length ``l`` (m).
    :param gravity: Gravitational acceleration ``g`` (m/s²).
    :param dt: Euler time step (s).
    :param max_force: Bound of the force ``u`` (N).
    :param max_speed: Bound of the angular velocity ``θ̇`` (rad/s).
    :param render_mode: ``None`` or ``"rgb_array"`` (a picture of the phase-space point).
    """

    horizon: ClassVar[int] = 100

    def __init__(
        self,
        *,
        pole_mass: float = 2.0,
        cart_mass: float = 8.0,
        pole_length: float = 0.5,
        gravity: float = 9.8,
        dt: float = 0.1,
        max_force: float = 50.0,
        max_speed: float = 10.0,
        render_mode: str | None = None,
    ) -> None:
        super().__init__(render_mode)
        self.pole_mass = _check_positive("pole_mass", pole_mass)
        self.cart_mass = _check_positive("cart_mass", cart_mass)
        self.pole_length = _check_positive("pole_length", pole_length)
        gravity_arr = _check_finite("gravity", gravity)
        if gravity_arr.ndim != 0:
            raise ValueError(f"gravity must be a scalar, got {gravity!r}")
        self.gravity = float(gravity_arr)
        self.dt = _check_positive("dt", dt)
        self.max_force = _check_positive("max_force", max_force)
        self.max_speed = _check_positive("max_speed", max_speed)

        self._alpha = 1.0 / (self.pole_mass + self.cart_mass)
        self._aml = self._alpha * self.pole_mass * self.pole_length
        self._four_l_thirds = 4.0 * self.pole_length / 3.0

        # θ stays in [-π, π) in float64; float32(±π) rounds outwards, so the float32 box with
        # those bounds contains every float32-cast observation (including one that rounds to π).
        self._init_spaces(
            np.array([-np.pi, -self.max_speed]),
            np.array([np.pi, self.max_speed]),
            np.array([-self.max_force]),
            np.array([self.max_force]),
        )
        self._start = np.array([[float(wrap_angle(np.array([np.pi]))[0]), 0.0]])

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """
        The hanging start ``(-π, 0)``, repeated; deterministic, ``rng`` is not used.

        :param n: Number of states.
        :param rng: Random generator (unused).
        :return: Array of shape ``(n, 2)``.
        """
        return np.repeat(self._start, n, axis=0)

    def reward(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """
        ``r = (1 + cos θ)/2``; the action does not enter.

        :param states: Array of shape ``(n, 2)``.
        :param actions: Array of shape ``(n, 1)`` (unused).
        :return: Array of shape ``(n,)``.
        """
        return 0.5 * (1.0 + np.cos(states[:, 0]))

    def angular_acceleration(self, states: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """
        ``θ̈`` of the LSPI cart-pole model.

        :param states: Array of shape ``(n, 2)``.
        :param forces: Forces ``u``, shape ``(n,)``.
        :return: Array of shape ``(n,)``.
        """
        theta = states[:, 0]
        theta_dot = states[:, 1]
        sin = np.sin(theta)
        cos = np.cos(theta)
        numerator = (
            self.gravity * sin - self._aml * theta_dot**2 * sin * cos - self._alpha * cos * forces
        )  # sin(2θ)/2 = sin θ cos θ
        return numerator / (self._four_l_thirds - self._aml * cos**2)

    def _transition(self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        theta_ddot = self.angular_acceleration(states, actions[:, 0])
        next_states = np.empty_like(states)
        next_states[:, 0] = wrap_angle(states[:, 0] + self.dt * states[:, 1])
        next_states[:, 1] = np.minimum(np.maximum(states[:, 1] + self.dt * theta_ddot, -self.max_speed), self.max_speed)
        return next_states
