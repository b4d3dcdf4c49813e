"""The batch of transitions one learning trial collects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrialBatch:
    """
    Transitions of one trial, with the features computed while acting (never recomputed).

    :param phi: policy features ``φ(s_t)``, ``(T, n)``
    :param psi: baseline features ``ψ(s_t)``, ``(T, n_ψ)``
    :param next_psi: ``ψ(s_{t+1})``, zero rows where ``s_{t+1}`` is a true terminal state
    :param actions: behaviour actions before clipping, ``(T, m)``
    :param behaviour_mean: the behaviour policy's mean at collection time, ``(T, m)``
    :param rewards: ``(T,)``
    """

    phi: np.ndarray
    psi: np.ndarray
    next_psi: np.ndarray
    actions: np.ndarray
    behaviour_mean: np.ndarray
    rewards: np.ndarray

    def __len__(self) -> int:
        return len(self.rewards)


class TrialBuffer:
    """
    Growable, preallocated storage for one trial's transitions.

    :param n_features: width of ``φ``
    :param n_value: width of ``ψ``
    :param action_dim: action dimension
    :param capacity: initial number of rows (doubled when full)
    """

    def __init__(self, n_features: int, n_value: int, action_dim: int, capacity: int = 256) -> None:
        self._widths = {
            "phi": n_features,
            "psi": n_value,
            "next_psi": n_value,
            "actions": action_dim,
            "behaviour_mean": action_dim,
        }
        self._allocate(max(int(capacity), 1))
        self.size = 0

    def _allocate(self, capacity: int) -> None:
        old = getattr(self, "_arrays", None)
        self._arrays = {name: np.empty((capacity, width)) for name, width in self._widths.items()}
        self._arrays["rewards"] = np.empty(capacity)
        if old is not None:
            for name, array in old.items():
                self._arrays[name][: self.size] = array[: self.size]
        self.capacity = capacity

    def reset(self) -> None:
        """Empty the buffer (storage is kept)."""
        self.size = 0

    def add(
        self,
        phi: np.ndarray,
        psi: np.ndarray,
        next_psi: np.ndarray,
        actions: np.ndarray,
        behaviour_mean: np.ndarray,
        rewards: np.ndarray,
    ) -> None:
        """Append one vectorised step: every argument has one row per environment."""
        start, stop = self.size, self.size + len(rewards)
        if stop > self.capacity:
            self._allocate(max(2 * self.capacity, stop))
        arrays = self._arrays
        arrays["phi"][start:stop] = phi
        arrays["psi"][start:stop] = psi
        arrays["next_psi"][start:stop] = next_psi
        arrays["actions"][start:stop] = actions
        arrays["behaviour_mean"][start:stop] = behaviour_mean
        arrays["rewards"][start:stop] = rewards
        self.size = stop

    def batch(self) -> TrialBatch:
        """:return: views of the stored rows"""
        return TrialBatch(**{name: array[: self.size] for name, array in self._arrays.items()})
