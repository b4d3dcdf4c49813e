"""Tests of the thesis MDPs in sb3_dpg_envs (Islam 2015, §3.2)."""

from __future__ import annotations

import copy
import importlib
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import sb3_dpg_envs
from sb3_dpg_envs import THESIS_ENV_IDS, BatchMDP, CartPoleMDP, GridWorldMDP, ToyMDP
from sb3_dpg_envs.cart_pole import wrap_angle

HORIZONS = {"ToyMDP-v0": 20, "ToyMDPNoBlobs-v0": 20, "GridWorldMDP-v0": 50, "CartPoleMDP-v0": 100}
ASYMMETRIC_ACTIONS = {"GridWorldMDP-v0", "CartPoleMDP-v0"}
FAST = settings(max_examples=25, deadline=None, derandomize=True)


def make_unwrapped(env_id: str, **kwargs) -> BatchMDP:
    env = gym.make(env_id, **kwargs).unwrapped
    assert isinstance(env, BatchMDP)
    return env


def toy_reward_at_zero(weights=(0.4, 0.4, 0.4)) -> float:
    return np.exp(-3.0) + sum(w * np.exp(-abs(c)) for w, c in zip(weights, (1.0, 2.0, -3.0), strict=True))


# --------------------------------------------------------------------------------------------
# Registration and the Gymnasium / SB3 contracts
# --------------------------------------------------------------------------------------------
def test_registration() -> None:
    assert set(THESIS_ENV_IDS) == set(HORIZONS)
    for env_id, horizon in HORIZONS.items():
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == horizon
        assert spec.entry_point.startswith("sb3_dpg_envs.")
        assert gym.make(env_id).unwrapped.horizon == horizon
    assert set(sb3_dpg_envs.__all__) >= {
        "BatchMDP",
        "ToyMDP",
        "GridWorldMDP",
        "CartPoleMDP",
        "THESIS_ENV_IDS",
    }


def test_reimport_does_not_reregister() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        importlib.reload(sb3_dpg_envs)
    assert all(env_id in gym.registry for env_id in THESIS_ENV_IDS)


def test_make_with_module_prefix_in_fresh_interpreter() -> None:
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'sb3_dpg_envs' not in sys.modules\n"
        "env = gym.make('sb3_dpg_envs:ToyMDP-v0')\n"
        "obs, _ = env.reset(seed=0)\n"
        "env.step(env.action_space.sample())\n"
        "print(type(env.unwrapped).__name__, env.spec.max_episode_steps)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.split() == ["ToyMDP", "20"]


@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
def test_env_checkers(env_id: str) -> None:
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped)
        sb3_check_env(env)
    messages = [str(w.message) for w in caught]
    if env_id in ASYMMETRIC_ACTIONS:
        # The thesis's action boxes ([0, 5], [-50, 50]) are not [-1, 1]; both checkers say so.
        assert messages, "expected the non-normalised action box warning"
        assert all("symmetric and normalized" in m for m in messages), messages
    else:
        assert messages == []


@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
def test_spaces_are_finite_float32(env_id: str) -> None:
    env = gym.make(env_id)
    for space in (env.observation_space, env.action_space):
        assert isinstance(space, gym.spaces.Box)
        assert space.dtype == np.float32
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))


@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
def test_step_before_reset_raises(env_id: str) -> None:
    env = make_unwrapped(env_id)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(env.action_space.sample())


@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
def test_time_limit_truncates_at_horizon(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    horizon = HORIZONS[env_id]
    for t in range(1, horizon + 1):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert terminated is False
        assert truncated is (t == horizon)


@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
def test_observation_is_float32_copy_of_state(env_id: str) -> None:
    env = make_unwrapped(env_id)
    obs, info = env.reset(seed=1)
    assert info == {}
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
    np.testing.assert_array_equal(obs, env.state.astype(np.float32))
    obs[...] = 123.0  # must not write through to the environment's state
    assert not np.any(env.state == 123.0)
    obs, reward, *_ = env.step(env.action_space.sample())
    assert isinstance(reward, float)
    np.testing.assert_array_equal(obs, env.observe(env.state[None])[0])


# --------------------------------------------------------------------------------------------
# Single-env stepping == batch stepping
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
def test_step_agrees_with_batch_step(env_id: str) -> None:
    env = make_unwrapped(env_id)
    env.reset(seed=7)
    # float32 actions, as an agent would send them; step casts them to float64 like batch_step does
    actions = np.random.default_rng(0).uniform(-60.0, 60.0, size=(15, env.act_dim)).astype(np.float32)
    for action in actions:
        state = env.state
        rng = copy.deepcopy(env.np_random)
        expected, expected_reward, expected_term = env.batch_step(state[None], action[None], rng)
        obs, reward, terminated, truncated, _ = env.step(action)
        np.testing.assert_array_equal(env.state, expected[0])
        np.testing.assert_array_equal(obs, expected[0].astype(np.float32))
        assert reward == expected_reward[0]
        assert terminated is False and not expected_term[0]
        assert truncated is False


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("ToyMDP-v0", {"noise_std": 0.0}),
        ("ToyMDPNoBlobs-v0", {"noise_std": 0.0}),
        ("GridWorldMDP-v0", {"noise_std": 0.0}),
        ("CartPoleMDP-v0", {}),
    ],
)
def test_batch_matches_rows(env_id: str, kwargs: dict) -> None:
    env = make_unwrapped(env_id, **kwargs)
    gen = np.random.default_rng(42)
    low, high = env.observation_space.low, env.observation_space.high
    states = gen.uniform(low, high, size=(64, env.obs_dim)).astype(np.float64)
    states[:, :] = np.clip(states, low, np.nextafter(high, -np.inf))  # stay inside [-π, π) for theta
    a_low, a_high = env.action_space.low.astype(float), env.action_space.high.astype(float)
    span = a_high - a_low
    actions = gen.uniform(a_low - span, a_high + span, size=(64, env.act_dim))
    states_before = states.copy()
    next_states, rewards, terminated = env.batch_step(states, actions, gen)
    np.testing.assert_array_equal(states, states_before)  # inputs are not modified
    assert next_states.shape == (64, env.obs_dim) and rewards.shape == (64,) and terminated.shape == (64,)
    assert terminated.dtype == np.bool_ and not terminated.any()
    for i in range(64):
        row_next, row_reward, row_term = env.batch_step(states[i : i + 1], actions[i : i + 1], gen)
        np.testing.assert_allclose(row_next[0], next_states[i], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(row_reward[0], rewards[i], rtol=1e-12, atol=1e-12)
        assert row_term[0] == terminated[i]


def test_sample_initial_states_shapes_and_seeding() -> None:
    for env in (ToyMDP(), GridWorldMDP(), CartPoleMDP()):
        a = env.sample_initial_states(32, np.random.default_rng(5))
        b = env.sample_initial_states(32, np.random.default_rng(5))
        assert a.shape == (32, env.obs_dim) and a.dtype == np.float64
        np.testing.assert_array_equal(a, b)
        assert all(env.observation_space.contains(o) for o in env.observe(a))


# --------------------------------------------------------------------------------------------
# Toy MDP (§3.2.1)
# --------------------------------------------------------------------------------------------
def test_toy_reward_hand_computed() -> None:
    env = ToyMDP()
    s = np.array([[0.0], [3.0], [-3.0], [1.0]])
    expected = [
        toy_reward_at_zero(),
        1.0 + 0.4 * (np.exp(-2.0) + np.exp(-1.0) + np.exp(-6.0)),
        np.exp(-6.0) + 0.4 * (np.exp(-4.0) + np.exp(-5.0) + 1.0),
        np.exp(-2.0) + 0.4 * (1.0 + np.exp(-1.0) + np.exp(-4.0)),
    ]
    np.testing.assert_allclose(env.reward(s, np.zeros((4, 1))), expected, rtol=1e-14)
    assert toy_reward_at_zero() == pytest.approx(0.27098778547823155)

    no_blobs = make_unwrapped("ToyMDPNoBlobs-v0")
    np.testing.assert_allclose(no_blobs.reward(s, np.zeros((4, 1))), np.exp(-np.abs(s[:, 0] - 3.0)))

    code_weights = ToyMDP(blob_weights=(0.3, 0.2, 0.2))
    assert code_weights.reward(np.zeros((1, 1)), np.zeros((1, 1)))[0] == pytest.approx(toy_reward_at_zero((0.3, 0.2, 0.2)))


def test_toy_discounted_return_of_staying_at_zero() -> None:
    env = gym.make("ToyMDP-v0", noise_std=0.0, start_std=0.0)
    obs, _ = env.reset(seed=0)
    assert obs[0] == 0.0
    ret, discount, truncated = 0.0, 1.0, False
    while not truncated:
        obs, reward, _, truncated, _ = env.step(np.zeros(1, dtype=np.float32))
        ret += discount * reward
        discount *= 0.99
    assert obs[0] == 0.0
    assert ret == pytest.approx(toy_reward_at_zero() * (1 - 0.99**20) / 0.01, rel=1e-12)
    assert ret == pytest.approx(4.93, abs=0.01)


def test_toy_transitions() -> None:
    env = ToyMDP(noise_std=0.0)
    states = np.array([[0.5], [0.5], [0.5], [3.5], [-3.5], [3.5], [-3.9]])
    actions = np.array([[0.3], [5.0], [-np.inf], [1.0], [-1.0], [0.5], [-0.1]])
    next_states, rewards, terminated = env.batch_step(states, actions, np.random.default_rng(0))
    np.testing.assert_allclose(next_states[:, 0], [0.8, 1.5, -0.5, 0.0, 0.0, 4.0, -4.0], atol=1e-15)
    np.testing.assert_allclose(rewards, env.reward(states, actions))  # reward of the state acted in
    assert not terminated.any()  # leaving the chain resets; it does not terminate


def test_toy_noise_and_start_distribution() -> None:
    env = ToyMDP()
    gen = np.random.default_rng(0)
    starts = env.sample_initial_states(20000, gen)
    assert abs(starts.mean()) < 0.005 and starts.std() == pytest.approx(0.1, rel=0.03)
    next_states, _, _ = env.batch_step(np.zeros((20000, 1)), np.full((20000, 1), 0.5), gen)
    assert next_states.mean() == pytest.approx(0.5, abs=0.001)
    assert next_states.std() == pytest.approx(0.02, rel=0.03)


# --------------------------------------------------------------------------------------------
# Grid World MDP (§3.2.2)
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("action", "move"),
    [
        (0.0, (0, 0)),
        (0.99, (0, 0)),
        (-3.0, (0, 0)),  # clipped to 0: still
        (1.0, (-1, 0)),
        (1.5, (-1, 0)),
        (2.0, (1, 0)),
        (2.7, (1, 0)),
        (3.0, (0, 1)),
        (3.99, (0, 1)),
        (4.0, (0, -1)),
        (4.5, (0, -1)),
        (5.0, (0, -1)),  # a = 5 counts as 4: down
        (17.0, (0, -1)),  # clipped to 5
    ],
)
def test_grid_world_moves(action: float, move: tuple[int, int]) -> None:
    env = GridWorldMDP(noise_std=0.0)
    state = np.array([[0.5, -0.5]])
    next_states, _, _ = env.batch_step(state, np.array([[action]]), np.random.default_rng(0))
    np.testing.assert_array_equal(next_states[0], state[0] + move)


def test_grid_world_leaving_box_resets_to_origin() -> None:
    env = GridWorldMDP(noise_std=0.0)
    states = np.array([[3.5, 0.2], [-3.5, 1.0], [2.0, 3.5], [0.0, -3.5], [3.0, -1.0]])
    actions = np.array([[2.0], [1.0], [3.0], [4.0], [2.0]])  # right, left, up, down, right (to 4.0)
    next_states, _, terminated = env.batch_step(states, actions, np.random.default_rng(0))
    np.testing.assert_array_equal(next_states, [[0, 0], [0, 0], [0, 0], [0, 0], [4.0, -1.0]])
    assert not terminated.any()


def test_grid_world_reward_and_start() -> None:
    env = GridWorldMDP()
    s = np.array([[3.0, 3.0], [1.0, 1.0], [0.0, 0.0], [-4.0, 4.0]])

    def expected(x, y):
        return np.exp(-np.hypot(x - 3, y - 3) / 2) + 0.5 * np.exp(-np.hypot(x - 1, y - 1) / 2)

    np.testing.assert_allclose(env.reward(s, np.zeros((4, 1))), [expected(*p) for p in s], rtol=1e-14)
    assert env.reward(s[:1], np.zeros((1, 1)))[0] == pytest.approx(1.0 + 0.5 * np.exp(-np.sqrt(2.0)))
    starts = env.sample_initial_states(20000, np.random.default_rng(0))
    np.testing.assert_allclose(starts.mean(axis=0), 0.0, atol=0.005)
    np.testing.assert_allclose(starts.std(axis=0), 0.1, rtol=0.03)


# --------------------------------------------------------------------------------------------
# Cart Pole MDP (§3.2.3)
# --------------------------------------------------------------------------------------------
def test_cart_pole_start_and_reward() -> None:
    env = CartPoleMDP()
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(env.state, [-np.pi, 0.0])
    assert env.observation_space.contains(obs)
    _, reward, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert reward == 0.0  # hanging down
    upright = env.reward(np.array([[0.0, 3.0]]), np.zeros((1, 1)))
    sideways = env.reward(np.array([[np.pi / 2, 0.0]]), np.zeros((1, 1)))
    assert upright[0] == 1.0
    assert sideways[0] == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("theta", "theta_dot", "u"),
    [(0.3, -1.2, 20.0), (-2.0, 4.0, -50.0), (1.0, 0.5, 80.0), (-np.pi, 0.0, 0.0)],
)
def test_cart_pole_euler_step(theta: float, theta_dot: float, u: float) -> None:
    m, big_m, length, g, dt = 2.0, 8.0, 0.5, 9.8, 0.1
    alpha = 1.0 / (m + big_m)
    force = np.clip(u, -50.0, 50.0)
    theta_ddot = (
        g * np.sin(theta) - alpha * m * length * theta_dot**2 * np.sin(2 * theta) / 2 - alpha * np.cos(theta) * force
    ) / (4 * length / 3 - alpha * m * length * np.cos(theta) ** 2)
    new_theta = (theta + dt * theta_dot + np.pi) % (2 * np.pi) - np.pi
    new_theta_dot = np.clip(theta_dot + dt * theta_ddot, -10.0, 10.0)

    env = CartPoleMDP()
    next_states, rewards, _ = env.batch_step(np.array([[theta, theta_dot]]), np.array([[u]]), None)
    np.testing.assert_allclose(next_states[0], [new_theta, new_theta_dot], rtol=1e-12, atol=1e-12)
    assert rewards[0] == pytest.approx(0.5 * (1 + np.cos(theta)))


def test_cart_pole_wraps_and_clips() -> None:
    env = CartPoleMDP()
    states = np.array([[3.1, 1.0], [-3.1, -1.0], [0.0, 9.99], [np.pi - 1e-12, 0.0]])
    next_states, _, _ = env.batch_step(states, np.array([[0.0], [0.0], [-50.0], [0.0]]), None)
    np.testing.assert_allclose(next_states[0, 0], 3.2 - 2 * np.pi)
    np.testing.assert_allclose(next_states[1, 0], 2 * np.pi - 3.2)
    assert next_states[2, 1] == 10.0  # the speed limit binds
    assert np.all(next_states[:, 0] >= -np.pi) and np.all(next_states[:, 0] < np.pi)
    assert all(env.observation_space.contains(o) for o in env.observe(next_states))
    # A float64 angle just below π rounds up to float32(π): still inside the float32 box.
    assert env.observation_space.contains(env.observe(states[3:])[0])


def test_wrap_angle_range() -> None:
    edge = np.array(
        [
            np.pi,
            -np.pi,
            3 * np.pi,
            -3 * np.pi,
            np.nextafter(-np.pi, -4.0),
            np.nextafter(np.pi, 4.0),
            1e-300,
            -1e-300,
        ]
    )
    values = np.concatenate([edge, -np.pi + np.linspace(-1e-15, 1e-15, 101), np.linspace(-50.0, 50.0, 1001)])
    wrapped = wrap_angle(values)
    assert np.all(wrapped >= -np.pi) and np.all(wrapped < np.pi)
    np.testing.assert_allclose(np.cos(wrapped), np.cos(values), atol=1e-12)
    assert wrap_angle(np.array([np.pi]))[0] == -np.pi


# --------------------------------------------------------------------------------------------
# Properties: observations never leave the declared box
# --------------------------------------------------------------------------------------------
finite_actions = st.floats(allow_nan=False, allow_infinity=False, width=32)


@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
@FAST
@given(seed=st.integers(0, 2**32 - 1), actions=st.lists(finite_actions, min_size=1, max_size=120))
def test_observations_stay_in_space(env_id: str, seed: int, actions: list[float]) -> None:
    env = make_unwrapped(env_id)
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(np.array([a], dtype=np.float32))
        assert env.observation_space.contains(obs), (obs, env.state)
        assert np.isfinite(reward) and not terminated and not truncated


@pytest.mark.parametrize("env_id", THESIS_ENV_IDS)
@FAST
@given(
    data=st.data(),
    actions=st.lists(st.floats(allow_nan=False, allow_infinity=True), min_size=1, max_size=16),
)
def test_batch_step_from_any_state_stays_in_space(env_id: str, data: st.DataObject, actions: list[float]) -> None:
    env = make_unwrapped(env_id)
    low = env.observation_space.low.astype(np.float64)
    high = env.observation_space.high.astype(np.float64)
    if isinstance(env, CartPoleMDP):
        low[0], high[0] = -np.pi, np.nextafter(np.pi, 0.0)
    else:
        low, high = -np.full(env.obs_dim, env.bound), np.full(env.obs_dim, env.bound)
    states = np.array(
        [[data.draw(st.floats(low[d], high[d]), label=f"s{d}") for d in range(env.obs_dim)] for _ in range(len(actions))]
    )
    next_states, rewards, terminated = env.batch_step(states, np.array(actions)[:, None], np.random.default_rng(0))
    assert all(env.observation_space.contains(o) for o in env.observe(next_states))
    assert np.all(next_states >= low) and np.all(next_states <= high)
    assert np.all(np.isfinite(rewards)) and not terminated.any()


# --------------------------------------------------------------------------------------------
# Parameter validation
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("cls", "kwargs", "name"),
    [
        (ToyMDP, {"noise_std": -0.1}, "noise_std"),
        (ToyMDP, {"start_std": -1.0}, "start_std"),
        (ToyMDP, {"bound": 0.0}, "bound"),
        (ToyMDP, {"bound": -4.0}, "bound"),
        (ToyMDP, {"blob_weights": (0.4, 0.4)}, "blob_weights"),
        (ToyMDP, {"blob_centres": ()}, "blob_weights"),
        (ToyMDP, {"goal": float("nan")}, "goal"),
        (ToyMDP, {"blob_centres": (1.0, float("inf"), 0.0)}, "blob_centres"),
        (GridWorldMDP, {"noise_std": -0.02}, "noise_std"),
        (GridWorldMDP, {"start_std": -0.1}, "start_std"),
        (GridWorldMDP, {"bound": 0.0}, "bound"),
        (GridWorldMDP, {"goal": (3.0, 3.0, 3.0)}, "goal"),
        (GridWorldMDP, {"distractor": (1.0,)}, "distractor"),
        (GridWorldMDP, {"distractor_weight": float("nan")}, "distractor_weight"),
        (CartPoleMDP, {"pole_mass": 0.0}, "pole_mass"),
        (CartPoleMDP, {"cart_mass": -8.0}, "cart_mass"),
        (CartPoleMDP, {"pole_length": 0.0}, "pole_length"),
        (CartPoleMDP, {"gravity": float("inf")}, "gravity"),
        (CartPoleMDP, {"dt": 0.0}, "dt"),
        (CartPoleMDP, {"max_force": -1.0}, "max_force"),
        (CartPoleMDP, {"max_speed": 0.0}, "max_speed"),
    ],
)
def test_invalid_parameters(cls: type[BatchMDP], kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        cls(**kwargs)


def test_batch_step_rejects_bad_state_shape() -> None:
    env = GridWorldMDP()
    with pytest.raises(ValueError, match="shape"):
        env.batch_step(np.zeros((3, 1)), np.zeros((3, 1)), np.random.default_rng(0))
