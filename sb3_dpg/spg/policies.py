"""The linear Gaussian policy of SPG (Degris et al. 2012; Islam 2015, §2.5.1, eq. 3.1)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from sb3_dpg.common.policies import LinearPolicy


class LinearGaussianPolicy(LinearPolicy):
    """
    ``π_θ(a|s) = N(Θᵀφ(s), σ² I)`` (Islam 2015, eq. 3.1); ``σ`` is not a learned parameter (SPG sets it
    each trial where it follows the exploration, ``policy_std=None``). Its compatible
    features are the score ``∇_θ log π_θ(a|s) = ((a - μ_θ(s)) / σ²) ⊗ φ(s)``; the gradient is
    ``g = F̂ w`` with the Fisher estimate ``F̂ = (1/T) Σ ρ ψ_π ψ_πᵀ`` (``ρ ≡ 1`` unweighted), whose
    natural direction is ``w`` (eq. 2.27-2.30).

    :param observation_space: a flat Box
    :param action_space: a flat, bounded Box
    :param lr_schedule: unused (SB3 signature)
    :param std: ``σ``, the policy's standard deviation, > 0
    :param max_importance_weight: ``ρ_max``, the clip on importance weights
    :param importance_weighting: weight the critic's samples (and those of the Fisher estimate) by ``ρ``;
        ``False`` fits them as they come, as DPG's critic does
    :param kwargs: see :class:`~sb3_dpg.common.policies.LinearPolicy`
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        std: float = 0.5,
        max_importance_weight: float = 10.0,
        importance_weighting: bool = True,
        **kwargs: Any,
    ) -> None:
        if not (np.isfinite(std) and std > 0):
            raise ValueError(f"The Gaussian policy's std (policy_std) must be > 0, got {std}")
        if not max_importance_weight > 0:
            raise ValueError(f"max_importance_weight must be > 0, got {max_importance_weight}")
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)
        self.std = float(std)
        self.max_importance_weight = float(max_importance_weight)
        self.importance_weighting = bool(importance_weighting)
        self._constructor_kwargs.update(
            std=std, max_importance_weight=max_importance_weight, importance_weighting=self.importance_weighting
        )

    def sample_target(self, mean: np.ndarray, rng: Any) -> np.ndarray:
        return mean + self.std * rng.standard_normal(mean.shape)

    @property
    def compatible_scale(self) -> float:
        return 1.0 / self.std**2

    def compatible_features(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        score = (actions - mean) / self.std**2
        return (score[:, :, None] * phi[:, None, :]).reshape(len(phi), self.n_params)

    def action_gradient_weights(self, compatible_weights: np.ndarray) -> np.ndarray:
        # Q = wᵀ((a - μ)/σ² ⊗ φ) + ..., so ∇_a Q = Wφ/σ².
        return compatible_weights.reshape(self.action_dim, self.n_features) / self.std**2

    def gradient(
        self, phi: np.ndarray, compatible: np.ndarray, w: np.ndarray, sample_weights: np.ndarray | None
    ) -> np.ndarray:
        projection = compatible @ w
        if sample_weights is not None:
            projection = projection * sample_weights
        return compatible.T @ projection / len(phi)

    def importance_weights(
        self, actions: np.ndarray, mean: np.ndarray, behaviour_mean: np.ndarray, behaviour_std: float | np.ndarray
    ) -> np.ndarray | None:
        if not self.importance_weighting:
            return None
        if np.ndim(behaviour_std) == 0 and behaviour_std == self.std and np.array_equal(mean, behaviour_mean):
            return None  # on-policy: ρ ≡ 1
        # One σ_β per row where the data come from behaviour policies of several trials.
        std = behaviour_std if np.ndim(behaviour_std) == 0 else np.asarray(behaviour_std)[:, None]
        log_target = -0.5 * np.sum(((actions - mean) / self.std) ** 2, axis=1) - self.action_dim * np.log(self.std)
        log_behaviour = -0.5 * np.sum(((actions - behaviour_mean) / std) ** 2, axis=1) - self.action_dim * np.log(
            np.ravel(std) if np.ndim(std) else std
        )
        return np.minimum(np.exp(np.minimum(log_target - log_behaviour, 50.0)), self.max_importance_weight)
