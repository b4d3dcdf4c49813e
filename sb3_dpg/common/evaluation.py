"""Greedy-policy evaluation: the thesis's "cumulative reward" (Islam 2015, §3.4)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit
from stable_baselines3.common.monitor import Monitor

# Wrappers that neither change observations nor rewards: an env wrapped only in these can be
# evaluated through its batch dynamics.
_TRANSPARENT_WRAPPERS = (TimeLimit, OrderEnforcing, PassiveEnvChecker, Monitor)


@runtime_checkable
class BatchDynamics(Protocol):
    """
    An environment whose dynamics advance a whole batch of episodes in one numpy step.

    Optional, for cheaper evaluations: ``batch_step_unchecked`` (``batch_step`` for float64 states
    and actions already in the box, used by a :class:`GreedyEvaluator` told that the policy clips)
    and ``can_terminate = False`` (episodes end only by the time limit).
    """

    horizon: int

    def sample_initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray: ...

    def batch_step(
        self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def observe(self, states: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Evaluation:
    """
    Returns of greedy episodes.

    :param discounted_returns: ``Σ_t γ^t r_t`` per episode
    :param returns: undiscounted ``Σ_t r_t`` per episode
    :param lengths: episode lengths
    """

    discounted_returns: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray


def batch_dynamics_of(env: gym.Env) -> tuple[BatchDynamics, int] | None:
    """
    :param env: an evaluation environment
    :return: its batch dynamics and horizon, if it has them and no wrapper changes what it returns
    """
    horizon = None
    layer = env
    while isinstance(layer, gym.Wrapper):
        if not isinstance(layer, _TRANSPARENT_WRAPPERS):
            return None
        if isinstance(layer, TimeLimit):
            horizon = layer._max_episode_steps
        layer = layer.env
    if not isinstance(layer, BatchDynamics):
        return None
    return layer, int(horizon if horizon is not None else layer.horizon)


class GreedyEvaluator:
    """
    Runs the greedy policy on one evaluation environment, repeatedly.

    What does not change between evaluations -- whether the env has batch dynamics and the
    discount of each step -- is worked out once, for an evaluation every trial.

    :param env: the evaluation environment (not the training env)
    :param actions_in_box: the policies evaluated return actions inside the action box, so an MDP
        with ``batch_step_unchecked`` can skip re-checking and re-clipping them
    """

    def __init__(self, env: gym.Env, actions_in_box: bool = False) -> None:
        self.env = env
        self.batched = batch_dynamics_of(env)
        self.actions_in_box = actions_in_box
        self._discounts: dict[tuple[float, int], np.ndarray] = {}

    def discounts(self, gamma: float, horizon: int) -> np.ndarray:
        """:return: ``[0, 1, γ, γ², …]`` (``horizon + 1`` entries), each the running product, as a loop would form it"""
        key = (gamma, horizon)
        if key not in self._discounts:
            discounts = np.zeros(horizon + 1)
            discount = 1.0
            for step in range(1, horizon + 1):
                discounts[step] = discount
                discount *= gamma
            self._discounts[key] = discounts
        return self._discounts[key]

    def __call__(
        self, act: Callable[[np.ndarray], np.ndarray], n_episodes: int, gamma: float, rng: np.random.Generator
    ) -> Evaluation:
        """
        Run ``n_episodes`` greedy episodes from the start distribution (see :func:`evaluate_greedy`).

        :param act: maps observations ``(N, obs_dim)`` to clipped actions ``(N, action_dim)``
        :param n_episodes: number of episodes
        :param gamma: discount factor of the reported discounted return
        :param rng: generator for the start states and the transition noise
        :return: the episodes' returns
        """
        if self.batched is None:
            return _evaluate_sequential(act, self.env, n_episodes, gamma, rng)
        mdp, horizon = self.batched
        batch_step = getattr(mdp, "batch_step_unchecked", mdp.batch_step) if self.actions_in_box else mdp.batch_step
        return _evaluate_batch(act, mdp, batch_step, horizon, n_episodes, self.discounts(gamma, horizon), rng)


def evaluate_greedy(
    act: Callable[[np.ndarray], np.ndarray],
    env: gym.Env,
    n_episodes: int,
    gamma: float,
    rng: np.random.Generator,
) -> Evaluation:
    """
    Run the greedy policy for ``n_episodes`` episodes from the start distribution.

    Environments with batch dynamics (the thesis's MDPs) advance all episodes together in numpy;
    any other env is stepped one episode at a time through the Gymnasium API. To evaluate on the
    same env many times, keep a :class:`GreedyEvaluator`.

    :param act: maps observations ``(N, obs_dim)`` to clipped actions ``(N, action_dim)``
    :param env: the evaluation environment (not the training env)
    :param n_episodes: number of episodes
    :param gamma: discount factor of the reported discounted return
    :param rng: generator for the start states and the transition noise
    :return: the episodes' returns
    """
    return GreedyEvaluator(env)(act, n_episodes, gamma, rng)


def _evaluate_batch(
    act: Callable[[np.ndarray], np.ndarray],
    mdp: BatchDynamics,
    batch_step: Callable[[np.ndarray, np.ndarray, np.random.Generator], tuple[np.ndarray, np.ndarray, np.ndarray]],
    horizon: int,
    n_episodes: int,
    discounts: np.ndarray,
    rng: np.random.Generator,
) -> Evaluation:
    states = mdp.sample_initial_states(n_episodes, rng)
    # Rewards are stored per step and summed over the steps once at the end (row 0 stays zero).
    rewards_by_step = np.zeros((horizon + 1, n_episodes))
    observe = mdp.observe
    if not getattr(mdp, "can_terminate", True):
        for step in range(1, horizon + 1):
            states, rewards_by_step[step], _ = batch_step(states, act(observe(states)), rng)
        return _returns(rewards_by_step, discounts, np.full(n_episodes, horizon))
    alive = np.ones(n_episodes, dtype=bool)
    everyone_alive = True  # no masking until an episode terminates
    lengths = np.zeros(n_episodes, dtype=int)
    steps, steps_all_alive = 0, 0
    for _ in range(horizon):
        states, rewards, terminated = batch_step(states, act(observe(states)), rng)
        steps += 1
        if everyone_alive:
            rewards_by_step[steps] = rewards
            steps_all_alive += 1
        else:
            rewards_by_step[steps] = np.where(alive, rewards, 0.0)
            lengths += alive
        if np.count_nonzero(terminated):
            alive &= ~terminated
            everyone_alive = False
            if not alive.any():
                break
    lengths += steps_all_alive
    return _returns(rewards_by_step[: steps + 1], discounts[: steps + 1], lengths)


def _returns(rewards_by_step: np.ndarray, discounts: np.ndarray, lengths: np.ndarray) -> Evaluation:
    discounted = (rewards_by_step * discounts[:, None]).sum(axis=0)
    undiscounted = rewards_by_step.sum(axis=0)
    return Evaluation(discounted, undiscounted, lengths)


def _evaluate_sequential(
    act: Callable[[np.ndarray], np.ndarray],
    env: gym.Env,
    n_episodes: int,
    gamma: float,
    rng: np.random.Generator,
) -> Evaluation:
    discounted = np.zeros(n_episodes)
    undiscounted = np.zeros(n_episodes)
    lengths = np.zeros(n_episodes, dtype=int)
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=int(rng.integers(2**31)))
        done, discount = False, 1.0
        while not done:
            action = act(np.asarray(obs, dtype=np.float64).reshape(1, -1))[0]
            obs, reward, terminated, truncated, _ = env.step(action.astype(env.action_space.dtype))
            discounted[episode] += discount * float(reward)
            undiscounted[episode] += float(reward)
            lengths[episode] += 1
            discount *= gamma
            done = terminated or truncated
    return Evaluation(discounted, undiscounted, lengths)
