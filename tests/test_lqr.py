"""Tests of the LQR family (sb3_dpg_envs.lqr) and the rescaled thesis MDPs (sb3_dpg_envs.wrappers)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from sb3_dpg import NDPG
from sb3_dpg_envs.lqr import (
    LQR,
    LQR_ENV_IDS,
    expected_cost,
    fitted_gain,
    gain_of,
    lqr_parameters,
    optimal_gain,
    relative_gain_error,
)
from sb3_dpg_envs.wrappers import SCALED_ENV_IDS, reward_factor_of, scale_reward, widen_action_box

DIMENSIONS = {"LQR1D-v0": (1, 1), "LQR2D-v0": (2, 2), "LQR4D-v0": (4, 2), "LQR-v0": (3, 2)}
LINEAR_NO_BIAS = dict(features="linear", features_kwargs=dict(bias=False))


def test_riccati_gain_is_the_minimum_of_a_brute_force_search() -> None:
    """The 1-D discounted cost of a = -k s, simulated through the env's own dynamics for 2001 gains at once."""
    gamma, steps = 0.9, 400
    lqr = LQR(A=1.1, B=0.5, Q=2.0, R=0.5, noise_std=0.0)
    gains = np.linspace(0.0, 4.0, 2001)
    states = np.ones((gains.size, 1))  # s₀ = 1 for every candidate: the cost is P(k) · s₀²
    costs, discount = np.zeros(gains.size), 1.0
    for _ in range(steps):
        states, rewards, _ = lqr.batch_step(states, -gains[:, None] * states, np.random.default_rng(0))
        costs -= discount * rewards
        discount *= gamma
    best = gains[np.argmin(costs)]
    solution = optimal_gain(lqr, gamma)
    assert abs(solution.gain.item() - best) <= gains[1] - gains[0]
    # The start covariance is 1, so the optimal cost is P itself, the minimum of the search.
    assert solution.discounted_cost == pytest.approx(costs.min(), rel=1e-6)
    assert solution.value_matrix.item() == pytest.approx(costs.min(), rel=1e-6)


def test_undiscounted_integrator_gain_is_the_golden_ratio() -> None:
    # s' = s + a, q = r = 1: P = φ = (1 + √5)/2 solves P = 1 + P - P²/(1 + P), and K = P/(1 + P) = 1/φ.
    golden = (1 + np.sqrt(5)) / 2
    solution = optimal_gain(LQR(A=1.0, B=1.0, noise_std=0.0), gamma=1.0)
    assert solution.gain.item() == pytest.approx(1 / golden)
    assert solution.value_matrix.item() == pytest.approx(golden)


@pytest.mark.parametrize("env_id", ["LQR2D-v0", "LQR4D-v0"])
def test_riccati_gain_beats_perturbed_gains(env_id: str) -> None:
    solution = optimal_gain(env_id, 0.99)
    assert expected_cost(env_id, solution.gain) == pytest.approx(solution.discounted_cost)
    rng = np.random.default_rng(0)
    for _ in range(20):
        perturbed = solution.gain + 0.05 * rng.standard_normal(solution.gain.shape)
        assert expected_cost(env_id, perturbed) > solution.discounted_cost


def test_expected_cost_matches_rollouts_of_the_env() -> None:
    lqr = gym.make("LQR4D-v0").unwrapped
    gain, horizon, episodes = optimal_gain(lqr).gain, 50, 4000
    rng = np.random.default_rng(1)
    states = lqr.sample_initial_states(episodes, rng)
    returns = np.zeros(episodes)
    for _ in range(horizon):
        states, rewards, _ = lqr.batch_step(states, -states @ gain.T, rng)
        returns += rewards
    exact = -expected_cost(lqr, gain, gamma=1.0, horizon=horizon)
    assert abs(returns.mean() - exact) < 4 * returns.std() / np.sqrt(episodes)
    assert expected_cost(lqr, np.zeros_like(gain), gamma=1.0, horizon=horizon) > -exact  # control helps


def test_unstable_closed_loop_has_infinite_cost() -> None:
    lqr = LQR(A=1.5, B=1.0)
    assert expected_cost(lqr, np.zeros((1, 1))) == np.inf


@pytest.mark.parametrize("env_id", LQR_ENV_IDS)
def test_spaces_and_registration(env_id: str) -> None:
    n, m = DIMENSIONS[env_id]
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == LQR.horizon == 50
    assert env.observation_space.shape == (n,) and np.all(np.isinf(env.observation_space.low))
    assert env.action_space.shape == (m,) and env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.high, np.full(m, 5.0, dtype=np.float32))
    np.testing.assert_array_equal(env.action_space.low, -env.action_space.high)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (n,) and obs.dtype == np.float32 and env.observation_space.contains(obs)
    steps = 0
    truncated = False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
        steps += 1
    assert steps == 50


@pytest.mark.parametrize("env_id", LQR_ENV_IDS)
def test_optimal_policy_stays_inside_the_action_box(env_id: str) -> None:
    lqr = gym.make(env_id).unwrapped
    gain = optimal_gain(lqr).gain
    rng = np.random.default_rng(0)
    states = lqr.sample_initial_states(10_000, rng)
    outside = 0
    for _ in range(50):
        actions = -states @ gain.T
        outside += np.count_nonzero(np.abs(actions) > lqr.action_bound)
        states, _, _ = lqr.batch_step(states, actions, rng)
    assert outside == 0


def test_seeding_reproduces_episodes() -> None:
    def episode(seed: int) -> np.ndarray:
        env = gym.make("LQR2D-v0")
        observations = [env.reset(seed=seed)[0]]
        for action in np.linspace(-1, 1, 10):
            observations.append(env.step(np.full(2, action, dtype=np.float32))[0])
        return np.array(observations)

    np.testing.assert_array_equal(episode(3), episode(3))
    assert not np.allclose(episode(3), episode(4))


def test_random_systems_are_seeded_by_matrix_seed() -> None:
    first, again, other = (gym.make("LQR-v0", matrix_seed=seed).unwrapped for seed in (0, 0, 1))
    np.testing.assert_array_equal(first.A, again.A)
    np.testing.assert_array_equal(first.B, again.B)
    assert not np.allclose(first.A, other.A)
    assert np.max(np.abs(np.linalg.eigvals(first.A))) == pytest.approx(0.95)
    sized = gym.make("LQR-v0", n=5, m=1).unwrapped
    assert (sized.A.shape, sized.B.shape) == ((5, 5), (5, 1))


def test_reward_is_the_negative_quadratic_cost() -> None:
    lqr = LQR(A=np.eye(2), B=np.eye(2), Q=np.diag([1.0, 2.0]), R=3 * np.eye(2), noise_std=0.0)
    states, actions = np.array([[1.0, -2.0], [0.0, 0.0]]), np.array([[0.5, 1.0], [0.0, 0.0]])
    _, rewards, _ = lqr.batch_step(states, actions, np.random.default_rng(0))
    np.testing.assert_allclose(rewards, [-(1 + 8 + 3 * (0.25 + 1)), 0.0])
    env = gym.make("LQR1D-v0")
    env.reset(seed=0)
    assert all(env.step(env.action_space.sample())[1] <= 0 for _ in range(20))


def test_actions_are_clipped_to_the_box() -> None:
    lqr = LQR(A=0.0, B=1.0, R=1.0, noise_std=0.0, action_bound=2.0)
    next_states, rewards, _ = lqr.batch_step(np.zeros((1, 1)), np.array([[10.0]]), np.random.default_rng(0))
    assert next_states.item() == 2.0 and rewards.item() == -4.0


def test_parameters_are_validated() -> None:
    with pytest.raises(ValueError, match="square"):
        LQR(A=np.ones((2, 3)), B=np.ones((2, 1)))
    with pytest.raises(ValueError, match="B must have shape"):
        LQR(A=np.eye(2), B=np.ones((3, 1)))
    with pytest.raises(ValueError, match="positive definite"):
        LQR(A=1.0, B=1.0, R=0.0)
    with pytest.raises(ValueError, match="symmetric"):
        LQR(A=np.eye(2), B=np.eye(2), Q=[[1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="both A and B"):
        LQR(B=1.0)
    with pytest.raises(TypeError, match="LQR"):
        lqr_parameters(gym.make("ToyMDP-v0"))


def test_uniform_start_covariance() -> None:
    lqr = LQR(A=np.eye(3), B=np.eye(3), start="uniform", start_scale=2.0)
    np.testing.assert_allclose(lqr.parameters.start_covariance, 4.0 / 3.0 * np.eye(3))
    states = lqr.sample_initial_states(1000, np.random.default_rng(0))
    assert np.all(np.abs(states) <= 2.0)


def test_gain_of_maps_the_normalised_policy_onto_the_box() -> None:
    model = NDPG("LQR4D-v0", seed=0, policy_kwargs=LINEAR_NO_BIAS)
    weights = np.random.default_rng(0).uniform(-0.1, 0.1, model.policy.theta.size)
    model.policy.theta[:] = weights  # in place: the policy's buffers share θ's memory
    gain = gain_of(model)
    np.testing.assert_allclose(gain, -5.0 * weights.reshape(2, 4))
    states = np.random.default_rng(1).standard_normal((50, 4)).astype(np.float32)
    actions, _ = model.predict(states, deterministic=True)
    np.testing.assert_allclose(actions, -states @ gain.T, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(fitted_gain(lambda s: model.predict(s, deterministic=True)[0], states), gain, atol=1e-5)


def test_gain_of_refuses_policies_that_are_not_linear_in_the_state() -> None:
    with pytest.raises(ValueError, match="bias-free linear"):
        gain_of(NDPG("LQR1D-v0", policy_kwargs=dict(features="linear")))
    with pytest.raises(ValueError, match="bias-free linear"):
        gain_of(NDPG("ToyMDP-v0"))
    with pytest.raises(ValueError, match="not 0"):
        gain_of(NDPG("GridWorldMDP-v0", policy_kwargs=dict(features="linear", features_kwargs=dict(bias=False))))


def test_relative_gain_error() -> None:
    optimum = np.array([[3.0, 4.0]])
    assert relative_gain_error(optimum, optimum) == 0.0
    assert relative_gain_error(np.zeros((1, 2)), optimum) == 1.0
    assert relative_gain_error(np.array([[3.0, 5.0]]), optimum) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="shapes"):
        relative_gain_error(np.zeros((2, 1)), optimum)
    with pytest.raises(ValueError, match=r"optimal gain is zero.*np\.linalg\.norm"):
        relative_gain_error(np.ones((1, 2)), np.zeros((1, 2)))


# --------------------------------------------------------------------------------------------
# Rescaled thesis MDPs
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", SCALED_ENV_IDS)
def test_rescaled_mdp_is_the_base_mdp_in_other_units(env_id: str) -> None:
    base_id = gym.spec(env_id).kwargs["base_id"]
    base, scaled = gym.make(base_id), gym.make(env_id)
    assert scaled.spec.max_episode_steps == base.spec.max_episode_steps
    factor = reward_factor_of(env_id)
    widening = gym.spec(env_id).kwargs.get("action_factor", 1.0)
    low, high = base.action_space.low.astype(np.float64), base.action_space.high.astype(np.float64)
    centre = (low + high) / 2
    np.testing.assert_allclose(scaled.action_space.high - centre, widening * (high - centre), rtol=1e-6)
    base.reset(seed=5)
    scaled.reset(seed=5)
    rng = np.random.default_rng(0)
    # 20 steps: the wide box's float32 actions map back to within an ulp of the base ones, and the
    # swing-up's dynamics would amplify that difference over its 100 steps.
    for _ in range(20):
        action = rng.uniform(low, high)
        base_obs, base_reward, *_ = base.step(action.astype(np.float32))
        wide_action = centre + widening * (action - centre)
        scaled_obs, scaled_reward, *_ = scaled.step(wide_action.astype(np.float32))
        np.testing.assert_allclose(scaled_obs, base_obs, rtol=1e-5, atol=1e-5)
        assert scaled_reward / factor == pytest.approx(base_reward, rel=1e-5, abs=1e-9)


def test_reward_factor_of_unscaled_env_is_one() -> None:
    assert reward_factor_of("ToyMDP-v0") == 1.0
    assert reward_factor_of("LQR1D-v0") == 1.0
    assert reward_factor_of("ToyMDPSmallReward-v0") == 0.01
    assert reward_factor_of("CartPoleMDPLargeReward-v0") == 100.0
    assert reward_factor_of("GridWorldMDPWideAction-v0") == 1.0


def test_reward_factor_of_an_env_registered_with_the_function_itself() -> None:
    from sb3_dpg_envs.wrappers import make_scaled_env

    env_id = "ToyMDPTinyRewardByCallable-v0"
    gym.register(env_id, entry_point=make_scaled_env, kwargs={"base_id": "ToyMDP-v0", "reward_factor": 0.001})
    try:
        assert reward_factor_of(env_id) == 0.001
    finally:
        del gym.registry[env_id]


def test_wrapper_helpers_validate_their_factor() -> None:
    env = gym.make("ToyMDP-v0")
    for helper in (scale_reward, widen_action_box):
        for factor in (0.0, -1.0, float("inf")):
            with pytest.raises(ValueError, match="positive finite"):
                helper(env, factor)
    with pytest.raises(ValueError, match="bounded Box"):
        widen_action_box(_unbounded_action_env(), 2.0)


def _unbounded_action_env() -> gym.Env:
    env = gym.make("ToyMDP-v0")
    env.action_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float32)
    return env
