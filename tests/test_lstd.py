"""The LSTD-Q critic (Islam 2015, §2.6.2, eq. 2.16-2.20)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from sb3_dpg.common.lstd import LSTDQCritic

GAMMA = 0.9


def random_problem(
    rng: np.random.Generator, n_samples: int = 400, n_compatible: int = 3, n_value: int = 4
) -> tuple[np.ndarray, ...]:
    """A well-conditioned random batch: compatible features, ψ(s), ψ(s'), rewards, importance weights."""
    compatible = rng.normal(size=(n_samples, n_compatible))
    value = rng.normal(size=(n_samples, n_value))
    next_value = rng.normal(size=(n_samples, n_value))
    rewards = rng.normal(size=n_samples)
    weights = rng.uniform(0.2, 2.0, size=n_samples)
    return compatible, value, next_value, rewards, weights


def normal_equations(compatible, value, next_value, rewards, weights, gamma, ridge):
    """``Σ ρ f (f - γ f')ᵀ + λ I`` and ``Σ ρ f r``, written out sample by sample."""
    size = compatible.shape[1] + value.shape[1]
    A, b = ridge * np.eye(size), np.zeros(size)
    for c, v, nv, r, rho in zip(compatible, value, next_value, rewards, weights, strict=True):
        f = np.concatenate([c, v])
        f_next = np.concatenate([np.zeros_like(c), nv])
        A += rho * np.outer(f, f - gamma * f_next)
        b += rho * f * r
    return A, b


# --------------------------------------------------------------------------------------------
# Closed-form solutions on a 3-state chain
# --------------------------------------------------------------------------------------------
CHAIN_REWARDS = np.array([1.0, 2.0, 3.0])


def chain_batch(terminal_last: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Deterministic chain 0 → 1 → 2 → (0, or a terminal state), one transition from each state,
    with one-hot (tabular) value features.
    """
    value = np.eye(3)
    next_value = np.roll(np.eye(3), 1, axis=1)  # ψ(s') is the one-hot of the next state
    if terminal_last:
        next_value[2] = 0.0
    return value, next_value, CHAIN_REWARDS.copy()


@pytest.mark.parametrize("terminal_last", [False, True])
def test_tabular_chain_gives_true_values(terminal_last: bool) -> None:
    value, next_value, rewards = chain_batch(terminal_last)
    # The Bellman equations V = r + γ P V, with P the chain's transition matrix.
    transitions = np.roll(np.eye(3), 1, axis=1)
    if terminal_last:
        transitions[2] = 0.0
    true_values = np.linalg.solve(np.eye(3) - GAMMA * transitions, CHAIN_REWARDS)
    if terminal_last:
        # By hand: V2 = r2, V1 = r1 + γ V2, V0 = r0 + γ V1.
        np.testing.assert_allclose(true_values, [1 + 0.9 * (2 + 0.9 * 3), 2 + 0.9 * 3, 3])
    critic = LSTDQCritic(n_compatible=0, n_value=3, gamma=GAMMA, ridge=1e-10, forgetting=0.0)
    fit = critic.fit(np.zeros((3, 0)), value, next_value, rewards)
    np.testing.assert_allclose(fit.value_weights, true_values, rtol=1e-8)
    assert fit.compatible_weights.shape == (0,)
    assert not fit.fallback and critic.n_fallbacks == 0


def test_terminal_and_bootstrapped_rows_differ_only_through_the_bootstrap() -> None:
    value, next_value, rewards = chain_batch(terminal_last=False)
    cyclic = LSTDQCritic(0, 3, gamma=GAMMA, ridge=1e-10, forgetting=0.0)
    cyclic.fit(np.zeros((3, 0)), value, next_value, rewards)
    value, next_value, rewards = chain_batch(terminal_last=True)
    terminal = LSTDQCritic(0, 3, gamma=GAMMA, ridge=1e-10, forgetting=0.0)
    terminal.fit(np.zeros((3, 0)), value, next_value, rewards)
    # The terminal row contributes f fᵀ only; the bootstrapped row also -γ f ψ(s')ᵀ.
    np.testing.assert_allclose(terminal.A[2], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(cyclic.A[2], [-GAMMA, 0.0, 1.0])
    np.testing.assert_allclose(terminal.A[:2], cyclic.A[:2])
    assert terminal.value_weights[2] == pytest.approx(3.0)
    assert cyclic.value_weights[2] > 3.0 + GAMMA * 1.0  # bootstraps from V0 > r0


def test_zero_compatible_features_give_zero_advantage_weights() -> None:
    value, next_value, rewards = chain_batch(terminal_last=True)
    critic = LSTDQCritic(n_compatible=2, n_value=3, gamma=GAMMA, ridge=1e-8, forgetting=0.0)
    fit = critic.fit(np.zeros((3, 2)), value, next_value, rewards)
    np.testing.assert_allclose(fit.compatible_weights, 0.0, atol=1e-12)
    np.testing.assert_allclose(fit.value_weights, [1 + 0.9 * (2 + 0.9 * 3), 2 + 0.9 * 3, 3], rtol=1e-6)
    assert not fit.fallback


# --------------------------------------------------------------------------------------------
# Weighted normal equations, batch vs recursive
# --------------------------------------------------------------------------------------------
def test_importance_weighted_batch_solves_weighted_normal_equations() -> None:
    compatible, value, next_value, rewards, weights = random_problem(np.random.default_rng(0))
    ridge = 0.05
    critic = LSTDQCritic(3, 4, gamma=GAMMA, ridge=ridge, forgetting=0.0)
    fit = critic.fit(compatible, value, next_value, rewards, sample_weights=weights)
    A, b = normal_equations(compatible, value, next_value, rewards, weights, GAMMA, ridge)
    solution = np.linalg.solve(A, b)
    np.testing.assert_allclose(np.concatenate([fit.compatible_weights, fit.value_weights]), solution, rtol=1e-9)
    np.testing.assert_allclose(critic.weights, solution, rtol=1e-9)
    # The statistics are stored without the ridge term.
    np.testing.assert_allclose(critic.A, A - ridge * np.eye(7), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(critic.b, b, rtol=1e-10)
    assert np.isfinite(fit.condition_number) and fit.condition_number >= 1.0
    # Unit weights are the unweighted fit.
    ones = LSTDQCritic(3, 4, gamma=GAMMA, ridge=ridge).fit(compatible, value, next_value, rewards, np.ones(400))
    plain = LSTDQCritic(3, 4, gamma=GAMMA, ridge=ridge).fit(compatible, value, next_value, rewards)
    np.testing.assert_allclose(ones.value_weights, plain.value_weights, rtol=1e-12)
    assert not np.allclose(plain.value_weights, fit.value_weights, rtol=1e-3)


@pytest.mark.parametrize("use_weights", [False, True])
def test_recursive_and_batch_solutions_agree(use_weights: bool) -> None:
    compatible, value, next_value, rewards, weights = random_problem(np.random.default_rng(1))
    weights = weights if use_weights else None
    batch = LSTDQCritic(3, 4, gamma=GAMMA, ridge=0.1, forgetting=0.0)
    recursive = LSTDQCritic(3, 4, gamma=GAMMA, ridge=0.1, forgetting=0.0, recursive=True)
    batch_fit = batch.fit(compatible, value, next_value, rewards, weights)
    recursive_fit = recursive.fit(compatible, value, next_value, rewards, weights)
    np.testing.assert_allclose(recursive_fit.compatible_weights, batch_fit.compatible_weights, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(recursive_fit.value_weights, batch_fit.value_weights, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(recursive.A, batch.A, rtol=1e-12, atol=1e-12)
    # The recursive inverse really is the inverse of the regularised system.
    np.testing.assert_allclose(recursive.A_inv @ (recursive.A + 0.1 * np.eye(7)), np.eye(7), atol=1e-8)
    assert not recursive_fit.fallback


# --------------------------------------------------------------------------------------------
# Forgetting across trials
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("recursive", [False, True])
def test_forgetting_accumulates_previous_statistics_once(recursive: bool) -> None:
    kappa, ridge = 0.5, 0.1
    rng = np.random.default_rng(2)
    first, second = random_problem(rng)[:4], random_problem(rng)[:4]
    critic = LSTDQCritic(3, 4, gamma=GAMMA, ridge=ridge, forgetting=kappa, recursive=recursive)
    critic.start_batch()
    critic.fit(*first)
    A_first, b_first = critic.A.copy(), critic.b.copy()
    A_second, b_second = normal_equations(*second, np.ones(400), GAMMA, 0.0)

    critic.start_batch()
    fit = critic.fit(*second)
    np.testing.assert_allclose(critic.A, kappa * A_first + A_second, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(critic.b, kappa * b_first + b_second, rtol=1e-10, atol=1e-10)
    if not recursive:
        expected = np.linalg.solve(kappa * A_first + A_second + ridge * np.eye(7), kappa * b_first + b_second)
        np.testing.assert_allclose(critic.weights, expected, rtol=1e-9)

    # Refitting within the same batch (Nesterov's look-ahead) starts from the frozen statistics again.
    refit = critic.fit(*second)
    np.testing.assert_allclose(critic.A, kappa * A_first + A_second, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(refit.value_weights, fit.value_weights, rtol=1e-10)


def test_no_forgetting_fits_each_batch_alone() -> None:
    rng = np.random.default_rng(3)
    first, second = random_problem(rng)[:4], random_problem(rng)[:4]
    critic = LSTDQCritic(3, 4, gamma=GAMMA, ridge=0.1, forgetting=0.0)
    critic.start_batch()
    critic.fit(*first)
    critic.start_batch()
    fit = critic.fit(*second)
    alone = LSTDQCritic(3, 4, gamma=GAMMA, ridge=0.1, forgetting=0.0).fit(*second)
    np.testing.assert_allclose(fit.value_weights, alone.value_weights, rtol=1e-12)


# --------------------------------------------------------------------------------------------
# Singular systems
# --------------------------------------------------------------------------------------------
def test_singular_system_falls_back_to_least_squares_and_warns_once() -> None:
    # Without exploration the compatible features vanish: with ridge 0 their block of A is zero.
    value, next_value, rewards = chain_batch(terminal_last=True)
    critic = LSTDQCritic(n_compatible=2, n_value=3, gamma=GAMMA, ridge=0.0, forgetting=0.0)
    with pytest.warns(RuntimeWarning, match="least squares"):
        fit = critic.fit(np.zeros((3, 2)), value, next_value, rewards)
    assert fit.fallback and critic.n_fallbacks == 1
    assert np.all(np.isfinite(critic.weights))
    # The minimum-norm least-squares solution: zero advantage weights, the true values.
    np.testing.assert_allclose(fit.compatible_weights, 0.0, atol=1e-10)
    np.testing.assert_allclose(fit.value_weights, [1 + 0.9 * (2 + 0.9 * 3), 2 + 0.9 * 3, 3], rtol=1e-8)

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a second fallback is counted, not warned about
        second = critic.fit(np.zeros((3, 2)), value, next_value, rewards)
    assert second.fallback and critic.n_fallbacks == 2
    assert np.all(np.isfinite(second.value_weights))


def test_all_zero_batch_gives_finite_weights() -> None:
    critic = LSTDQCritic(n_compatible=2, n_value=2, gamma=GAMMA, ridge=0.0, forgetting=0.0)
    with pytest.warns(RuntimeWarning):
        fit = critic.fit(np.zeros((5, 2)), np.zeros((5, 2)), np.zeros((5, 2)), np.ones(5))
    assert fit.fallback
    np.testing.assert_array_equal(critic.weights, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gamma": 1.5}, "gamma"),
        ({"ridge": -1.0}, "ridge"),
        ({"forgetting": 1.5}, "forgetting"),
        ({"ridge": 0.0, "recursive": True}, "recursive"),
    ],
)
def test_invalid_arguments(kwargs: dict, match: str) -> None:
    arguments = {"gamma": GAMMA, **kwargs}
    with pytest.raises(ValueError, match=match):
        LSTDQCritic(2, 2, **arguments)
