"""The pieces the learning loop is made fast with do exactly what the straightforward code did."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback

from sb3_dpg.common.buffers import TrialBuffer
from sb3_dpg.common.evaluation import GreedyEvaluator, _evaluate_sequential
from sb3_dpg.common.noise import BlockNormalNoise
from sb3_dpg.common.step_rules import DirectionEstimate
from sb3_dpg.dpg import NDPG
from sb3_dpg_envs.base import BatchMDP


# --------------------------------------------------------------------------------------------
# Behaviour noise drawn in blocks
# --------------------------------------------------------------------------------------------
def test_block_noise_is_the_per_step_stream() -> None:
    """Values, in order, are what one standard_normal call per step gives, whatever the blocks, scales and shapes."""
    noise = BlockNormalNoise(np.random.SeedSequence(3), block_size=7)
    reference = np.random.default_rng(np.random.SeedSequence(3))
    plan = [((1, 1), 0.4, 5), ((2, 3), 1.5, 4), ((1, 1), 0.0, 3), ((3, 1), 0.2, 9)]
    for shape, scale, steps in plan:
        rows = noise.rows(shape, scale)
        for _ in range(steps):
            np.testing.assert_array_equal(next(rows), scale * reference.standard_normal(shape))


def test_block_noise_continues_after_pickling() -> None:
    noise = BlockNormalNoise(np.random.SeedSequence(0), block_size=16)
    rows = noise.rows((1, 2), 1.0)
    for _ in range(3):
        next(rows)  # stop mid-block, as a trial does; the model is saved between trials
    copy = pickle.loads(pickle.dumps(noise))
    original_rows, copied_rows = noise.rows((1, 2), 1.0), copy.rows((1, 2), 1.0)
    for _ in range(20):  # across the refill
        np.testing.assert_array_equal(next(original_rows), next(copied_rows))


def test_block_noise_rejects_a_bad_block_size() -> None:
    with pytest.raises(ValueError, match="block_size"):
        BlockNormalNoise(0, block_size=0)


# --------------------------------------------------------------------------------------------
# The trial buffer derives ψ(s_{t+1}) once per trial
# --------------------------------------------------------------------------------------------
def doubled(observations: np.ndarray) -> np.ndarray:
    return np.concatenate([observations, 2 * observations], axis=1).astype(np.float64)


def with_bias(observations: np.ndarray, phi: np.ndarray) -> np.ndarray:
    return np.concatenate([phi, np.ones((len(phi), 1))], axis=1)


def test_trial_buffer_bootstraps_as_the_episodes_ended() -> None:
    """Two envs, three steps: env 0 is cut off by its time limit at step 1, env 1 terminates at step 2."""
    buffer = TrialBuffer(doubled)
    start = np.array([[0.0], [10.0]], dtype=np.float32)
    buffer.reset(start, doubled(start))
    next_obs = [np.array([[1.0], [11.0]]), np.array([[100.0], [12.0]]), np.array([[101.0], [200.0]])]
    infos = [
        [{}, {}],
        [{"TimeLimit.truncated": True, "terminal_observation": np.array([2.0])}, {}],
        [{}, {"TimeLimit.truncated": False, "terminal_observation": np.array([13.0])}],
    ]
    dones = [np.array([False, False]), np.array([True, False]), np.array([False, True])]
    for t in range(3):
        obs = next_obs[t].astype(np.float32)
        buffer.add(
            obs,
            doubled(obs),
            np.full((2, 1), -t),
            np.full((2, 1), t),
            np.full((2, 1), t + 0.5),
            np.array([t, -t], dtype=np.float32),
        )
        if dones[t].any():
            buffer.end_episodes(dones[t], infos[t])
    batch = buffer.batch(with_bias)
    assert len(batch) == len(buffer) == 6
    states = np.array([0.0, 10.0, 1.0, 11.0, 100.0, 12.0])  # row t·n_envs + i
    successors = [1.0, 11.0, 2.0, 12.0, 101.0, None]  # env 0's cut-off uses its terminal observation
    np.testing.assert_array_equal(batch.phi, doubled(states[:, None]))
    np.testing.assert_array_equal(batch.psi, with_bias(None, doubled(states[:, None])))
    for row, successor in enumerate(successors):
        expected = np.zeros(3) if successor is None else with_bias(None, doubled(np.array([[successor]])))[0]
        np.testing.assert_array_equal(batch.next_psi[row], expected, err_msg=f"row {row}")
    np.testing.assert_array_equal(batch.rewards, [0, 0, 1, -1, 2, -2])
    assert batch.rewards.dtype == np.float64
    np.testing.assert_array_equal(batch.policy_mean[:, 0], [0, 0, -1, -1, -2, -2])
    np.testing.assert_array_equal(batch.behaviour_mean[:, 0], [0, 0, 1, 1, 2, 2])
    np.testing.assert_array_equal(batch.actions[:, 0], [0.5, 0.5, 1.5, 1.5, 2.5, 2.5])
    assert 2.0 in batch.observations  # terminal observations are checked for finiteness too


def test_a_nonfinite_terminal_observation_stops_the_update() -> None:
    class BadEnd(gym.Wrapper):
        def step(self, action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            return (np.full_like(obs, np.inf) if truncated else obs), reward, terminated, truncated, info

    model = NDPG(BadEnd(gym.make("ToyMDP-v0")), seed=0)
    theta = model.policy.theta.copy()
    with pytest.raises(RuntimeError, match="non-finite observation"):
        model.learn(20)
    np.testing.assert_array_equal(model.policy.theta, theta)


# --------------------------------------------------------------------------------------------
# Work that is skipped when nothing reads it
# --------------------------------------------------------------------------------------------
def test_a_lazy_gradient_is_computed_once_and_only_when_read() -> None:
    calls = []

    def gradient() -> np.ndarray:
        calls.append(1)
        return np.ones(2)

    estimate = DirectionEstimate(gradient, np.zeros(2))
    assert calls == []
    np.testing.assert_array_equal(estimate.gradient, np.ones(2))
    np.testing.assert_array_equal(estimate.gradient, np.ones(2))
    assert calls == [1]


def test_train_diagnostics_are_the_last_trials(tmp_path) -> None:
    """Written at dump time, the train/ values are still those of the update just made."""
    from stable_baselines3.common.logger import configure

    model = NDPG("ToyMDP-v0", seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    norms = []
    train = model.train

    def spy() -> None:
        train()
        norms.append(float(np.linalg.norm(model.policy.theta)))

    model.train = spy
    model.learn(60, log_interval=1)
    rows = (tmp_path / "progress.csv").read_text().splitlines()
    header = rows[0].split(",")
    logged = [float(row.split(",")[header.index("train/theta_norm")]) for row in rows[1:]]
    assert logged == pytest.approx(norms, rel=1e-12)


def test_a_stopping_callback_leaves_the_model_where_the_env_is() -> None:
    class StopAt(BaseCallback):
        def _on_step(self) -> bool:
            return self.n_calls < 7

    model = NDPG("ToyMDP-v0", seed=0)
    model.learn(100, callback=StopAt())
    env_state = model.env.envs[0].unwrapped.state
    np.testing.assert_array_equal(model._last_obs[0], env_state.astype(np.float32))
    model.learn(40, reset_num_timesteps=False)  # and carries on from there
    assert model.n_trials >= 2


# --------------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ["ToyMDP-v0", "GridWorldMDP-v0", "CartPoleMDP-v0"])
def test_unchecked_batch_step_is_batch_step_for_actions_in_the_box(env_id: str) -> None:
    mdp = gym.make(env_id).unwrapped
    assert isinstance(mdp, BatchMDP)
    states = mdp.sample_initial_states(6, np.random.default_rng(0))
    low, high = mdp.action_space.low.astype(np.float64), mdp.action_space.high.astype(np.float64)
    actions = np.random.default_rng(1).uniform(low, high, size=(6, mdp.act_dim))
    checked = mdp.batch_step(states, actions, np.random.default_rng(2))
    unchecked = mdp.batch_step_unchecked(states, actions, np.random.default_rng(2))
    for left, right in zip(checked, unchecked, strict=True):
        np.testing.assert_array_equal(left, right)


def test_the_evaluator_matches_stepping_the_episodes_one_by_one() -> None:
    """Batched and Gymnasium-stepped greedy returns agree on a deterministic Toy MDP."""
    env = gym.make("ToyMDP-v0", noise_std=0.0, start_std=0.0)
    model = NDPG(env, seed=0)
    model.learn(200)
    act = model.policy.greedy_actions()
    batched = GreedyEvaluator(env)(act, 3, 0.99, np.random.default_rng(0))
    sequential = _evaluate_sequential(act, env, 3, 0.99, np.random.default_rng(0))
    np.testing.assert_allclose(batched.discounted_returns, sequential.discounted_returns, rtol=1e-6)
    np.testing.assert_array_equal(batched.lengths, sequential.lengths)
    observations = np.array([[0.5], [-2.0]], dtype=np.float32)
    np.testing.assert_array_equal(act(observations), model.policy.act(observations))


def test_features_of_the_last_observation_follow_an_env_reset() -> None:
    """learn(reset_num_timesteps=True) resets the env: the first action must use the new observation's φ."""
    model = NDPG("ToyMDP-v0", seed=0)
    model.learn(20)
    model.learn(20, reset_num_timesteps=True)
    start_observations, start_phi = model._trial_buffer.start
    np.testing.assert_array_equal(start_phi, model.policy.feature_map(start_observations))
