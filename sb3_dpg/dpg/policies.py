"""The deterministic linear policy of DPG (Silver et al. 2014; Islam 2015, §2.5.2)."""

from __future__ import annotations

import numpy as np

from sb3_dpg.common.policies import LinearPolicy


class LinearDeterministicPolicy(LinearPolicy):
    """
    ``μ_θ(s) = Θᵀφ(s)`` with the COPDAC compatible features
    ``φ_c(s, a) = ∇_θμ_θ(s) (a - μ_θ(s)) = (a - μ_θ(s)) ⊗ φ(s)`` (Islam 2015, eq. 2.14-2.15).
    The gradient is ``g = M̂_μ w`` with ``M̂_μ = (1/T) Σ ∇_θμ ∇_θμᵀ = I_m ⊗ (1/T) Σ φφᵀ``, whose
    natural direction ``M̂_μ⁻¹ g`` is ``w`` itself (eq. 2.31-2.33).

    See :class:`~sb3_dpg.common.policies.LinearPolicy` for the parameters.
    """

    def compatible_features(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        return ((actions - mean)[:, :, None] * phi[:, None, :]).reshape(len(phi), self.n_params)

    def gradient(
        self, phi: np.ndarray, compatible: np.ndarray, w: np.ndarray, sample_weights: np.ndarray | None
    ) -> np.ndarray:
        # I_m ⊗ S acting on vec(W): each action's block is multiplied by S = ΦᵀΦ / T.
        return (w.reshape(self.action_dim, self.n_features) @ (phi.T @ phi) / len(phi)).ravel()
