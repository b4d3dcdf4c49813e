"""LSTD-Q on compatible features (Islam 2015, §2.6.2, eq. 2.16-2.20; Lagoudakis & Parr 2003)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack


@dataclass(frozen=True)
class CriticFit:
    """
    The result of one LSTD-Q solve.

    :param compatible_weights: ``w``, the weights of the compatible features (the advantage part)
    :param value_weights: ``v``, the weights of the baseline features ``ψ(s)``
    :param condition_number: 1-norm condition number estimate of the regularised system
    :param fallback: whether the solve fell back to least squares
    :param curvature: ``H``, the critic's estimate of the Hessian of ``Q`` in the actions, ``(m, m)``,
        when the policy's critic has the curvature features (negative definite where ``Q`` is concave)
    """

    compatible_weights: np.ndarray
    value_weights: np.ndarray
    condition_number: float
    fallback: bool
    curvature: np.ndarray | None = None


class LSTDQCritic:
    """
    ``Q(s, a) = f_c(s, a)ᵀ w + ψ(s)ᵀ v`` fitted by least-squares temporal differences.

    With joint features ``f = [f_c ; ψ(s)]`` and next-state features ``f' = [0 ; ψ(s')]`` (the
    compatible part vanishes under the target policy at ``s'``), it solves
    ``(Σ ρ f (f - γ f')ᵀ + λ I) [w; v] = Σ ρ f r``.

    Statistics of earlier batches can be kept with a forgetting factor ``κ``: the system of a
    trial is ``κ A_prev + A_batch``. ``κ = 0`` (default) fits each batch on its own.

    :param n_compatible: number of compatible features (policy parameters)
    :param n_value: number of baseline features
    :param gamma: discount factor
    :param ridge: ``λ >= 0``, the ridge term that keeps the system invertible (0: none)
    :param forgetting: ``κ ∈ [0, 1]``, weight of the previous trials' statistics
    :param recursive: update the inverse sample by sample (Sherman-Morrison) instead of one solve;
        then ``λ`` only enters the initial inverse ``I / λ``
    :param rcond_threshold: systems whose reciprocal condition number falls below this are solved
        by least squares instead (and reported)
    :param reward_centering: fit the critic to ``r - r̄``, with ``r̄`` the mean reward of the statistics
        kept (weighted as they are). The centred values differ by the constant ``r̄/(1-γ)``, which the
        compatible weights do not see, but the ridge no longer has to hold a constant of that size:
        with γ near 1 its column of ``A`` is only ``T(1-γ)``, so shrinking it leaked into the other
        baseline weights and biased ``w`` (Naik, Wan, Tomar & Sutton 2024, "Reward Centering").
        A true terminal state is absorbing with reward 0, so in centred units it earns ``-r̄`` for
        ever: its value is ``-r̄/(1-γ)``, not the ``0`` of its features, and a transition into it is
        fitted to ``r - r̄/(1-γ)``. Only so are the centred values the shifted ones; centring the
        reward alone would penalise every step survived by ``r̄``. With ``γ = 1`` a batch with terminal
        states is fitted uncentred
    :param intercept: the index, among the joint features ``[f_c; ψ]``, of a constant feature whose weight
        the ridge leaves unshrunk, as ridge regression leaves its intercept (Hastie, Tibshirani & Friedman
        2009, *The Elements of Statistical Learning*, §3.4.1). The constant's column of ``A`` is only
        ``T(1-γ)``, so the ridge's pull on it is strong, and its error leaks into the other weights, ``w``
        among them. Unshrunk, a constant shift of the rewards moves that weight alone, by the shift over
        ``1-γ``. It is shrunk with the rest while ``γ = 1``, where TD does not determine it (its column
        of ``A`` is zero but for terminal states), and in the recursive solve, whose ``I / λ`` starts
        every weight. ``None`` (default): the ridge shrinks every weight, as the thesis's critic does
    """

    def __init__(
        self,
        n_compatible: int,
        n_value: int,
        gamma: float,
        ridge: float = 1e-3,
        forgetting: float = 0.0,
        recursive: bool = False,
        rcond_threshold: float = 1e-12,
        reward_centering: bool = False,
        intercept: int | None = None,
    ) -> None:
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {gamma}")
        if not ridge >= 0.0:
            raise ValueError(f"ridge must be >= 0, got {ridge}")
        if recursive and reward_centering:
            raise ValueError("reward_centering needs the batch solve: pass critic_recursive=False")
        if recursive and ridge <= 0.0:
            raise ValueError("ridge must be > 0 with recursive=True: the initial inverse is I / ridge")
        if not 0.0 <= forgetting <= 1.0:
            raise ValueError(f"forgetting must be in [0, 1], got {forgetting}")
        self.n_compatible = n_compatible
        self.n_value = n_value
        self.gamma = gamma
        self.ridge = ridge
        self.forgetting = forgetting
        self.recursive = recursive
        self.rcond_threshold = rcond_threshold
        size = n_compatible + n_value
        if intercept is not None and not n_compatible <= intercept < size:
            raise ValueError(f"intercept must index a baseline feature, in [{n_compatible}, {size}), got {intercept!r}")
        self.intercept = intercept
        # The arrays below are shared with the policy's torch buffers: update them in place.
        self.A = np.zeros((size, size))
        self.b = np.zeros(size)
        self.A_inv = np.eye(size) / ridge if recursive else np.zeros((0, 0))
        self._ridge_matrix = ridge * np.eye(size)  # λI
        # λI without the intercept's entry (the same matrix where there is no intercept).
        self._ridge_free_intercept = self._ridge_matrix
        if intercept is not None:
            self._ridge_free_intercept = self._ridge_matrix.copy()
            self._ridge_free_intercept[intercept, intercept] = 0.0
        self.weights = np.zeros(size)
        self.reward_centering = reward_centering
        # Σρc f and [Σρ, Σρr] of the statistics kept, c = 1 or 1/(1-γ) into a terminal state:
        # b - r̄ Σρc f is b of the centred rewards.
        self.feature_sum = np.zeros(size if reward_centering else 0)
        self.reward_sums = np.zeros(2 if reward_centering else 0)
        self.n_fallbacks = 0
        self._warned_undiscounted_ends = False
        self._carry: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._carry_sums: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def compatible_weights(self) -> np.ndarray:
        """:return: ``w``, a view into the solution"""
        return self.weights[: self.n_compatible]

    @property
    def value_weights(self) -> np.ndarray:
        """:return: ``v``, a view into the solution"""
        return self.weights[self.n_compatible :]

    def arrays(self) -> dict[str, np.ndarray]:
        """:return: the statistics and weights to save with the model"""
        arrays = {"A": self.A, "b": self.b, "A_inv": self.A_inv, "weights": self.weights}
        if self.reward_centering:
            arrays.update(feature_sum=self.feature_sum, reward_sums=self.reward_sums)
        return arrays

    def value_diverges(self, tolerance: float = 0.05) -> bool:
        """
        Whether the last fit's statistics say that the evaluated policy's discounted value diverges.

        TD(0)'s expected update of the baseline weights is ``v ← v + α(b - Kv)``, with the key matrix
        ``K = Σ ρψ(ψ - γψ')ᵀ``. Its fixed point, the value LSTD solves for, is stable only if every
        eigenvalue of ``K`` has a positive real part (Tsitsiklis & Van Roy 1997; Sutton, Mahmood & White
        2016, "An emphatic approach to the problem of off-policy TD learning"). Where the costs grow
        faster than the discount shrinks them (an LQR whose closed loop has spectral radius ``ρ`` with
        ``γρ² > 1``), ``K`` has an eigenvalue with a negative real part, and the fit carries no
        information.

        :param tolerance: eigenvalues count below ``-tolerance`` times the largest diagonal entry of ``K``
            (features that are never active give zero eigenvalues, which do not)
        :return: whether ``K`` has such an eigenvalue
        """
        key = self.A[self.n_compatible :, self.n_compatible :]
        scale = float(np.max(np.abs(np.diag(key)))) if key.size else 0.0
        if not (scale > 0.0 and np.isfinite(key).all()):
            return False
        # Re λ >= the least eigenvalue of the symmetric part: where the shifted part is positive definite
        # (one Cholesky factorisation), no eigenvalue can be below the tolerance, and none is computed.
        shifted = 0.5 * (key + key.T)
        shifted.ravel()[:: len(key) + 1] += tolerance * scale
        try:
            np.linalg.cholesky(shifted)
            return False
        except np.linalg.LinAlgError:
            return bool(np.linalg.eigvals(key).real.min() < -tolerance * scale)

    @property
    def mean_reward(self) -> float:
        """:return: ``r̄``, the mean reward the critic centres by (0 without centring)"""
        if not self.reward_centering or self.reward_sums[0] <= 0:
            return 0.0
        return float(self.reward_sums[1] / self.reward_sums[0])

    def start_batch(self) -> None:
        """
        Freeze the statistics kept from earlier trials. Fits until the next call start from them,
        so a batch can be refitted (Nesterov's look-ahead) without being counted twice.
        """
        if self.forgetting == 0.0:
            self._carry = None
            self._carry_sums = None
        else:
            kappa = self.forgetting
            inv = self.A_inv / kappa if self.recursive else self.A_inv
            self._carry = (kappa * self.A, kappa * self.b, inv)
            self._carry_sums = (kappa * self.feature_sum, kappa * self.reward_sums)

    def fit(
        self,
        compatible: np.ndarray,
        value: np.ndarray,
        next_value: np.ndarray,
        rewards: np.ndarray,
        sample_weights: np.ndarray | None = None,
        instruments: np.ndarray | None = None,
        terminal: np.ndarray | None = None,
    ) -> CriticFit:
        """
        Fit the critic on one batch of transitions.

        LSTD is an instrumental-variable regression whose instruments are the features themselves
        (Bradtke & Barto 1996): ``A = Σ ρ z (f - γ f')ᵀ``, ``b = Σ ρ z r`` with ``z = f``. Other instruments
        for the compatible block keep the solution consistent wherever they are uncorrelated with the
        part of ``Q`` the features miss, and correlated with the features.

        :param compatible: compatible features ``f_c(s_t, a_t)``, ``(T, n_compatible)``
        :param value: baseline features ``ψ(s_t)``, ``(T, n_value)``
        :param next_value: ``ψ(s_{t+1})``, zero rows where ``s_{t+1}`` is terminal, ``(T, n_value)``
        :param rewards: ``r_t``, ``(T,)``
        :param sample_weights: importance weights ``ρ_t`` (``None`` for all ones)
        :param instruments: the instruments of the compatible block, ``(T, n_compatible)`` (``None``:
            the compatible features themselves)
        :param terminal: ``(T,)`` booleans, the transitions into a true terminal state (where
            ``next_value`` is zero), for the reward centring (``None``: there are none)
        :return: the fitted weights and the solve's diagnostics
        """
        features = np.concatenate([compatible, value], axis=1)
        instrumented = features if instruments is None else np.concatenate([instruments, value], axis=1)
        weighted = instrumented if sample_weights is None else instrumented * sample_weights[:, None]
        if self.recursive:
            return self._fit_recursive(features, weighted, next_value, rewards)
        # The statistics are formed in place in the saved arrays, which keep them without the ridge.
        A = np.matmul(weighted.T, features, out=self.A)
        A[:, self.n_compatible :] -= self.gamma * (weighted.T @ next_value)
        b = np.matmul(weighted.T, rewards, out=self.b)
        if self._carry is not None:
            A += self._carry[0]
            b += self._carry[1]
        if self.reward_centering:
            b = b - self._centre(weighted, sample_weights, rewards, terminal)
        if self.ridge:
            A = A + (self._ridge_free_intercept if self.gamma < 1.0 else self._ridge_matrix)
        solution, rcond, fallback = self._solve(A, b)
        return self._finish(solution, 1.0 / rcond if rcond > 0 else np.inf, fallback)

    def _centre(
        self, weighted: np.ndarray, sample_weights: np.ndarray | None, rewards: np.ndarray, terminal: np.ndarray | None
    ) -> np.ndarray:
        """Update the kept sums with the batch and return ``r̄ Σρc f``, what centring takes off ``b``."""
        np.sum(weighted, axis=0, out=self.feature_sum)
        ends = terminal is not None and bool(np.any(terminal))
        if ends and self.gamma < 1.0:
            # The absorbing state's -r̄/(1-γ): r̄ + γ r̄/(1-γ) = r̄/(1-γ) off the target of a transition into it.
            self.feature_sum += self.gamma / (1.0 - self.gamma) * weighted[terminal].sum(axis=0)
        weight = float(len(rewards)) if sample_weights is None else float(np.sum(sample_weights))
        weighted_rewards = float(np.sum(rewards)) if sample_weights is None else float(sample_weights @ rewards)
        self.reward_sums[...] = (weight, weighted_rewards)
        if self._carry_sums is not None:
            self.feature_sum += self._carry_sums[0]
            self.reward_sums += self._carry_sums[1]
        if ends and self.gamma >= 1.0:
            # Undiscounted, the absorbing state's centred value is infinite: this batch is fitted uncentred.
            if not self._warned_undiscounted_ends:
                self._warned_undiscounted_ends = True
                warnings.warn(
                    "Reward centring with gamma=1 and terminal states has no finite centred value; those "
                    "batches are fitted to the raw rewards. Pass critic_reward_centering=False to silence this.",
                    RuntimeWarning,
                    stacklevel=5,
                )
            return np.zeros_like(self.feature_sum)
        return self.mean_reward * self.feature_sum

    def _solve(self, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float, bool]:
        # LU solve with LAPACK's O(k²) condition estimate from the same factors: a full SVD per trial
        # would cost more than the fit. The solution of a near-singular system is discarded below.
        lu, _, solution, info = lapack.dgesv(A, b)
        rcond = 0.0
        if info == 0:
            rcond, _ = lapack.dgecon(lu, lapack.dlange("1", A))
            if rcond >= self.rcond_threshold and np.isfinite(solution).all():
                return solution, rcond, False
        return self._least_squares(A, b), rcond, True

    def _least_squares(self, A: np.ndarray, b: np.ndarray) -> np.ndarray:
        self.n_fallbacks += 1
        if self.n_fallbacks == 1:
            warnings.warn(
                "The LSTD-Q system is singular or ill-conditioned (e.g. no exploration noise, identical "
                "states, or features that are never active); solving it by least squares instead. "
                "Raise `ridge` or the exploration noise if this persists. Further fallbacks are counted "
                "in the logger under train/critic_fallbacks.",
                RuntimeWarning,
                stacklevel=4,
            )
        return np.linalg.lstsq(A, b, rcond=None)[0]

    def _fit_recursive(
        self, features: np.ndarray, weighted: np.ndarray, next_value: np.ndarray, rewards: np.ndarray
    ) -> CriticFit:
        size = features.shape[1]
        if self._carry is None:
            A_inv, A, b = np.eye(size) / self.ridge, np.zeros((size, size)), np.zeros(size)
        else:
            A, b, A_inv = (array.copy() for array in self._carry)
        targets = features.copy()
        targets[:, self.n_compatible :] -= self.gamma * next_value
        for u, v in zip(weighted, targets, strict=True):
            # Sherman-Morrison: (A + u vᵀ)⁻¹ = A⁻¹ - A⁻¹u vᵀA⁻¹ / (1 + vᵀA⁻¹u)
            Au = A_inv @ u
            vA = v @ A_inv
            denominator = 1.0 + vA @ u
            if abs(denominator) > 1e-12:
                A_inv -= np.outer(Au, vA) / denominator
        A += weighted.T @ targets
        b += weighted.T @ rewards
        self.A[...] = A
        self.b[...] = b
        self.A_inv[...] = A_inv
        solution = A_inv @ b
        fallback = not np.all(np.isfinite(solution))
        if fallback:
            solution = self._least_squares(A + self._ridge_matrix, b)
        return self._finish(solution, float(np.abs(A_inv).sum(axis=0).max() * np.abs(A).sum(axis=0).max()), fallback)

    def _finish(self, solution: np.ndarray, condition_number: float, fallback: bool) -> CriticFit:
        self.weights[...] = solution
        # Views of the fresh solution, not of self.weights: a later fit (Nesterov's look-ahead) overwrites those.
        return CriticFit(
            compatible_weights=solution[: self.n_compatible],
            value_weights=solution[self.n_compatible :],
            condition_number=float(condition_number),
            fallback=bool(fallback),
        )
