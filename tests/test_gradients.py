"""
The DPG and SPG gradient estimators against the true gradient (Islam 2015, §2.5, eq. 2.6-2.15).

The problem is a one-step quadratic bandit: ``s ~ U[-1, 1]``, ``a ∈ [-1, 1]``,
``r = -(a - k s)²``, and the episode terminates after one step (so γ plays no role). With linear
policy features ``φ(s) = [s, 1]`` and ``μ_θ(s) = θᵀφ(s)``,

- the deterministic objective ``J(θ) = E_s[r(s, μ_θ(s))]`` has gradient
  ``∇J = E[∇_θμ ∇_a Q] = -2 E[(μ_θ(s) - k s) φ(s)] = -2 E[φφᵀ] (θ - θ*)`` with ``θ* = [k, 0]``;
- the stochastic objective ``E_s E_{a~π}[r] = J(θ) - σ_π²`` has the same gradient;
- the natural gradients are ``M⁻¹∇J = -2 (θ - θ*)`` (DPG) and ``F⁻¹∇J = -2 σ_π² (θ - θ*)`` (SPG).

The baseline features ``ψ(s) = [1, s, s²]`` represent the state value exactly, so the critic's
only error is sampling noise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_dpg import DPG, NDPG, NSPG, SPG, LinearDeterministicPolicy, LinearGaussianPolicy
from sb3_dpg.common.base_class import LinearPolicyGradient
from sb3_dpg.common.lstd import CriticFit
from sb3_dpg.common.policies import LinearPolicy

SLOPE = 0.5  # k: the optimal action is k s, so θ* = [k, 0]
OPTIMUM = np.array([SLOPE, 0.0])
STATE_MOMENTS = np.diag([1.0 / 3.0, 1.0])  # E[φφᵀ] for s ~ U[-1, 1], φ = [s, 1]
THETAS = [(0.0, 0.0), (0.3, -0.2), (-0.4, 0.3), (0.45, 0.05)]
POLICY_STD = 0.1


class QuadraticBandit(gym.Env[np.ndarray, np.ndarray]):
    """``s ~ U[-1, 1]``, ``r = -(a - k s)²``, one step per episode."""

    observation_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._state = self.np_random.uniform(-1.0, 1.0, size=1).astype(np.float32)
        return self._state.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.clip(action, -1.0, 1.0)
        reward = -float((action[0] - SLOPE * self._state[0]) ** 2)
        return self._state.copy(), reward, True, False, {}


def quadratic_value_features(observations: np.ndarray) -> np.ndarray:
    return np.concatenate([np.ones_like(observations), observations, observations**2], axis=1)


POLICY_KWARGS = dict(
    features="linear",
    value_features=quadratic_value_features,
    value_features_kwargs=dict(n_features=3),
)
# A negligible ridge and no memory of earlier trials: the fit is the plain LSTD-Q solution.
CRITIC_KWARGS = dict(critic_ridge=1e-6, critic_forgetting=0.0)


def expected_gradient(theta: np.ndarray) -> np.ndarray:
    return -2.0 * STATE_MOMENTS @ (theta - OPTIMUM)


def sample_gradient(theta: np.ndarray, observations: np.ndarray) -> np.ndarray:
    """``∇J`` with the expectation over states replaced by the mean over the sampled states."""
    phi = np.concatenate([observations, np.ones_like(observations)], axis=1)
    return -2.0 * ((phi @ theta - SLOPE * observations[:, 0])[:, None] * phi).mean(axis=0)


def make_policy(policy_class: type[LinearPolicy], **kwargs: Any) -> LinearPolicy:
    return policy_class(
        QuadraticBandit.observation_space,
        QuadraticBandit.action_space,
        **POLICY_KWARGS,
        critic_ridge=CRITIC_KWARGS["critic_ridge"],
        critic_forgetting=CRITIC_KWARGS["critic_forgetting"],
        **kwargs,
    )


@dataclass(frozen=True)
class BanditBatch:
    """One batch of bandit transitions, drawn from ``β = N(μ_θ(s) + offset, σ_β²)``."""

    observations: np.ndarray
    phi: np.ndarray
    psi: np.ndarray
    actions: np.ndarray
    behaviour_mean: np.ndarray
    behaviour_std: float
    rewards: np.ndarray


def draw_bandit_batch(
    policy: LinearPolicy,
    theta: np.ndarray,
    behaviour_std: float,
    behaviour_offset: float = 0.0,
    n_samples: int = 20_000,
    seed: int = 0,
) -> BanditBatch:
    """Set the policy's θ and draw a batch from its (possibly shifted) Gaussian behaviour policy."""
    rng = np.random.default_rng(seed)
    policy.theta[:] = theta
    observations = rng.uniform(-1.0, 1.0, size=(n_samples, 1))
    phi, psi = policy.features(observations)
    behaviour_mean = policy.mean_actions(phi) + behaviour_offset
    actions = behaviour_mean + behaviour_std * rng.standard_normal(behaviour_mean.shape)
    rewards = -((actions[:, 0] - SLOPE * observations[:, 0]) ** 2)
    return BanditBatch(observations, phi, psi, actions, behaviour_mean, behaviour_std, rewards)


def fit(policy: LinearPolicy, batch: BanditBatch) -> tuple[CriticFit, np.ndarray]:
    """Fit the critic on the batch (every next state is terminal) and return the gradient estimate."""
    return policy.fit_critic(
        batch.phi,
        batch.psi,
        np.zeros_like(batch.psi),
        batch.rewards,
        batch.actions,
        batch.behaviour_mean,
        batch.behaviour_std,
    )


def assert_close_to(estimate: np.ndarray, truth: np.ndarray, rtol: float, atol: float) -> None:
    """``‖estimate - truth‖ ≤ rtol ‖truth‖ + atol``."""
    error = float(np.linalg.norm(estimate - truth))
    assert error <= rtol * float(np.linalg.norm(truth)) + atol, (estimate, truth, error)


# --------------------------------------------------------------------------------------------
# The estimators on a fixed batch (20000 samples): ‖g - ∇J‖ ≤ 5% ‖∇J‖ + 0.01
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("theta", THETAS)
def test_dpg_gradient_matches_true_gradient(theta: tuple[float, float]) -> None:
    theta = np.array(theta)
    policy = make_policy(LinearDeterministicPolicy)
    batch = draw_bandit_batch(policy, theta, behaviour_std=0.1)
    critic_fit, gradient = fit(policy, batch)
    assert_close_to(gradient, sample_gradient(theta, batch.observations), rtol=0.05, atol=0.01)
    assert_close_to(gradient, expected_gradient(theta), rtol=0.05, atol=0.02)
    # The critic's compatible weights are the natural gradient, w = M̂⁻¹ g ≈ -2 (θ - θ*).
    metric = batch.phi.T @ batch.phi / len(batch.phi)
    np.testing.assert_allclose(critic_fit.compatible_weights, np.linalg.solve(metric, gradient), rtol=1e-10, atol=1e-12)
    assert_close_to(critic_fit.compatible_weights, -2.0 * (theta - OPTIMUM), rtol=0.05, atol=0.02)


@pytest.mark.parametrize("theta", THETAS)
@pytest.mark.parametrize(
    ("behaviour_std", "behaviour_offset"),
    [(POLICY_STD, 0.0), (0.2, 0.0), (0.2, 0.1)],
    ids=["on-policy", "off-policy-wider", "off-policy-shifted"],
)
def test_spg_gradient_matches_true_gradient(theta: tuple[float, float], behaviour_std: float, behaviour_offset: float) -> None:
    theta = np.array(theta)
    policy = make_policy(LinearGaussianPolicy, std=POLICY_STD)
    batch = draw_bandit_batch(policy, theta, behaviour_std, behaviour_offset)
    critic_fit, gradient = fit(policy, batch)
    assert_close_to(gradient, sample_gradient(theta, batch.observations), rtol=0.05, atol=0.01)
    # w = F̂⁻¹ g with the importance-weighted Fisher estimate F̂ = (1/T) Σ ρ ψ_π ψ_πᵀ,
    # and F⁻¹∇J = -2 σ² (θ - θ*).
    mean = policy.mean_actions(batch.phi)
    score = policy.compatible_features(batch.phi, batch.actions, mean)
    weights = policy.importance_weights(batch.actions, mean, batch.behaviour_mean, behaviour_std)
    assert (weights is None) == (behaviour_offset == 0.0 and behaviour_std == POLICY_STD)
    weights = np.ones(len(score)) if weights is None else weights
    fisher = (score * weights[:, None]).T @ score / len(score)
    np.testing.assert_allclose(fisher @ critic_fit.compatible_weights, gradient, rtol=1e-10, atol=1e-12)
    assert_close_to(critic_fit.compatible_weights, -2.0 * POLICY_STD**2 * (theta - OPTIMUM), rtol=0.1, atol=2e-4)


def test_spg_off_policy_needs_its_importance_weights() -> None:
    # The same batch without the correction is far off: the tolerance above tells the two apart.
    theta = np.array(THETAS[1])
    policy = make_policy(LinearGaussianPolicy, std=POLICY_STD)
    batch = draw_bandit_batch(policy, theta, behaviour_std=0.2, behaviour_offset=0.1)
    score = policy.compatible_features(batch.phi, batch.actions, policy.mean_actions(batch.phi))
    uncorrected_fit = policy.critic.fit(score, batch.psi, np.zeros_like(batch.psi), batch.rewards, None)
    uncorrected = policy.gradient(batch.phi, score, uncorrected_fit.compatible_weights, None)
    truth = sample_gradient(theta, batch.observations)
    assert np.linalg.norm(uncorrected - truth) > 5 * (0.05 * np.linalg.norm(truth) + 0.01)


def test_deterministic_data_gives_no_gradient_and_no_nan() -> None:
    # σ_β = 0: the compatible features vanish, so the critic has nothing to say about actions.
    policy = make_policy(LinearDeterministicPolicy)
    batch = draw_bandit_batch(policy, np.array([0.3, -0.2]), behaviour_std=0.0, n_samples=500)
    critic_fit, gradient = fit(policy, batch)
    assert np.all(np.isfinite(critic_fit.value_weights))
    np.testing.assert_allclose(gradient, 0.0, atol=1e-12)


# --------------------------------------------------------------------------------------------
# Through the algorithms: one trial of 5000 steps with a constant step α, so g = Δθ / α
# --------------------------------------------------------------------------------------------
STEP_SIZE = 1e-3
N_ENVS, STEPS_PER_ENV = 8, 625


def one_trial_direction(algorithm_class: type[LinearPolicyGradient], theta: np.ndarray, **kwargs: Any) -> np.ndarray:
    env = DummyVecEnv([QuadraticBandit] * N_ENVS)
    model = algorithm_class(
        "LinearPolicy",
        env,
        step_rule=STEP_SIZE,
        n_steps=STEPS_PER_ENV,
        policy_kwargs=POLICY_KWARGS,
        seed=0,
        **CRITIC_KWARGS,
        **kwargs,
    )
    model.policy.theta[:] = theta
    model.learn(N_ENVS * STEPS_PER_ENV)
    assert model.n_trials == 1
    return (model.policy.theta - theta) / STEP_SIZE


# Means inside [-0.1, 0.3]: even the widest behaviour noise (0.2) is almost never clipped.
E2E_THETAS = [(0.0, 0.0), (0.2, 0.1)]


@pytest.mark.parametrize("theta", E2E_THETAS)
def test_dpg_trial_moves_along_true_gradient(theta: tuple[float, float]) -> None:
    theta = np.array(theta)
    direction = one_trial_direction(DPG, theta, behaviour_std=0.1)
    assert_close_to(direction, expected_gradient(theta), rtol=0.1, atol=0.03)


@pytest.mark.parametrize("theta", E2E_THETAS)
def test_ndpg_trial_moves_along_natural_gradient(theta: tuple[float, float]) -> None:
    theta = np.array(theta)
    direction = one_trial_direction(NDPG, theta, behaviour_std=0.1)
    assert_close_to(direction, -2.0 * (theta - OPTIMUM), rtol=0.1, atol=0.03)


@pytest.mark.parametrize("behaviour_std", [None, 0.2], ids=["on-policy", "off-policy"])
@pytest.mark.parametrize("theta", E2E_THETAS)
def test_spg_trial_moves_along_true_gradient(theta: tuple[float, float], behaviour_std: float | None) -> None:
    theta = np.array(theta)
    # Off-policy, g = F̂w needs π's Fisher, so the samples are weighted (Degris et al. 2012's estimator).
    direction = one_trial_direction(
        SPG, theta, policy_std=POLICY_STD, behaviour_std=behaviour_std, importance_weighting=behaviour_std is not None
    )
    assert_close_to(direction, expected_gradient(theta), rtol=0.1, atol=0.03)


def test_nspg_trial_moves_along_natural_gradient() -> None:
    theta = np.array(E2E_THETAS[1])
    direction = one_trial_direction(NSPG, theta, policy_std=POLICY_STD, behaviour_std=0.2)
    assert_close_to(direction, -2.0 * POLICY_STD**2 * (theta - OPTIMUM), rtol=0.1, atol=5e-4)
