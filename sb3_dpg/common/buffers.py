"""The transitions of one learning trial, collected step by step and assembled once."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class TrialBatch:
    """
    Transitions of one trial, rows ordered by step, then env (row ``t·n_envs + i``).

    :param observations: every observation the trial saw: ``s_0 … s_T`` of each env, then the
        terminal observations of episodes cut off by a time limit
    :param phi: policy features ``φ(s_t)``, ``(T, n)``, as computed while acting
    :param psi: baseline features ``ψ(s_t)``, ``(T, n_ψ)``
    :param next_psi: ``ψ(s_{t+1})``, zero rows where ``s_{t+1}`` is a true terminal state
    :param terminal: ``(T,)`` booleans: ``s_{t+1}`` is a true terminal state (not a time-limit cut-off)
    :param actions: behaviour actions before clipping, ``(T, m)``
    :param policy_mean: the policy's mean ``μ_θ(s_t)`` at collection time, with the θ that acted, ``(T, m)``
    :param behaviour_mean: the behaviour policy's mean at collection time: ``μ_θ(s_t)``, plus the
        correlated noise's memory where the noise is correlated, ``(T, m)``
    :param rewards: ``(T,)``
    """

    observations: np.ndarray
    phi: np.ndarray
    psi: np.ndarray
    next_psi: np.ndarray
    terminal: np.ndarray
    actions: np.ndarray
    policy_mean: np.ndarray
    behaviour_mean: np.ndarray
    rewards: np.ndarray

    def __len__(self) -> int:
        return len(self.rewards)


#: ``value_features(observations, phi) -> psi``: the baseline features of observations whose
#: policy features are known (see :meth:`~sb3_dpg.common.policies.LinearPolicy.value_features`).
ValueFeatures = Callable[[np.ndarray, np.ndarray], np.ndarray]


class TrialBuffer:
    """
    One trial's steps, kept as a list of the per-step arrays and stacked once per trial.

    What is derived from the steps -- ``ψ(s_t)``, ``ψ(s_{t+1})`` -- is computed once for the whole
    trial: ``ψ(s_{t+1})`` is the next step's ``ψ(s_t)``, except where an episode ended. The arrays
    recorded must not be modified afterwards (a VecEnv returns fresh ones).

    :param feature_map: the policy features ``φ``, for the terminal observations of cut-off episodes
    """

    def __init__(self, feature_map: Callable[[np.ndarray], np.ndarray]) -> None:
        self.feature_map = feature_map
        self.reset(np.zeros((0, 0)), np.zeros((0, 0)))

    def reset(self, observations: np.ndarray, phi: np.ndarray) -> None:
        """
        Start a trial from the current observations and their policy features.

        :param observations: ``s_0``, one row per env
        :param phi: ``φ(s_0)``
        """
        self.n_envs = len(observations)
        self.start = (observations, phi)
        #: One ``(s_{t+1}, φ(s_{t+1}), policy mean, behaviour mean, action, reward)`` per vectorised step,
        #: each with a row per env.
        self.steps: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        # Rows of finished episodes: true terminal states, and time-limit cut-offs with their terminal observations.
        self.terminal_rows: list[int] = []
        self.cut_off_rows: list[int] = []
        self.cut_off_observations: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self.steps) * self.n_envs

    def add(
        self,
        new_observations: np.ndarray,
        new_phi: np.ndarray,
        policy_mean: np.ndarray,
        behaviour_mean: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
    ) -> None:
        """
        Append one vectorised step, one row per env.

        :param new_observations: ``s_{t+1}``
        :param new_phi: ``φ(s_{t+1})``
        :param policy_mean: the policy's mean ``μ_θ(s_t)``
        :param behaviour_mean: the behaviour policy's mean at ``s_t``
        :param actions: the behaviour actions at ``s_t``, before clipping
        :param rewards: ``r_t``
        """
        self.steps.append((new_observations, new_phi, policy_mean, behaviour_mean, actions, rewards))

    def end_episodes(self, dones: np.ndarray, infos: list[dict[str, Any]]) -> None:
        """
        Record the episodes that the last added step finished.

        A finished env has already been reset, so its row of the next observations belongs to the
        next episode: a time-limit cut-off bootstraps from the terminal observation instead, and
        a true terminal state from nothing (``ψ(s_{t+1}) = 0``).

        :param dones: the step's done flags
        :param infos: the step's infos (``TimeLimit.truncated``, ``terminal_observation``)
        """
        first_row = (len(self.steps) - 1) * self.n_envs
        for index in np.flatnonzero(dones):
            info = infos[index]
            if info.get("TimeLimit.truncated", False) and "terminal_observation" in info:
                self.cut_off_rows.append(first_row + int(index))
                self.cut_off_observations.append(np.asarray(info["terminal_observation"]).reshape(1, -1))
            else:
                self.terminal_rows.append(first_row + int(index))

    def batch(self, value_features: ValueFeatures) -> TrialBatch:
        """
        :param value_features: ``ψ`` of observations given their ``φ``
        :return: the trial's transitions
        """
        n_rows, n_envs = len(self), self.n_envs
        new_observations, new_phi, policy_mean, behaviour_mean, actions, rewards = zip(*self.steps, strict=True)
        observations = [self.start[0], *new_observations]
        phi = [self.start[1], *new_phi]
        if self.cut_off_observations:
            # Terminal observations ride along as extra rows: one feature call for all of them.
            cut_off = self.cut_off_observations
            terminals = cut_off[0] if len(cut_off) == 1 else np.concatenate(cut_off)
            observations.append(terminals)
            phi.append(self.feature_map(terminals))
        all_observations = np.concatenate(observations)
        all_phi = np.concatenate(phi)
        psi = value_features(all_observations, all_phi)
        next_psi = psi[n_envs : n_rows + n_envs]
        terminal = np.zeros(n_rows, dtype=bool)
        terminal[self.terminal_rows] = True
        if self.terminal_rows or self.cut_off_rows:
            next_psi = next_psi.copy()  # its rows at episode ends are also the next episodes' ψ(s_0)
            if self.terminal_rows:
                next_psi[self.terminal_rows] = 0.0
            if self.cut_off_rows:
                next_psi[self.cut_off_rows] = psi[n_rows + n_envs :]
        return TrialBatch(
            observations=all_observations,
            phi=all_phi[:n_rows],
            psi=psi[:n_rows],
            next_psi=next_psi,
            terminal=terminal,
            actions=np.concatenate(actions),
            policy_mean=np.concatenate(policy_mean),
            behaviour_mean=np.concatenate(behaviour_mean),
            rewards=np.concatenate(rewards, dtype=np.float64),
        )
