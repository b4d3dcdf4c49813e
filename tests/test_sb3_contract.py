"""The Stable-Baselines3 contract: construction, learn(), callbacks, logging, VecEnvs, predict, save/load, seeding."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from sb3_dpg import NDPG, SPG
from sb3_dpg.common.base_class import LinearPolicyGradient
from sb3_dpg.common.callbacks import GreedyEvalCallback

TOY = "ToyMDP-v0"
HORIZON = 20  # ToyMDP-v0 steps per episode: with the default n_episodes=1 a trial is 20 steps
TRAIN_KEYS = (
    "train/gradient_norm",
    "train/step_size",
    "train/critic_condition_number",
    "train/step_norm",
    "train/guard_events",
)


class StopAfter(BaseCallback):
    """Returns False from the ``max_calls``-th ``on_step``; records the hooks it saw."""

    def __init__(self, max_calls: int) -> None:
        super().__init__()
        self.max_calls = max_calls
        self.training_ended = False

    def _on_step(self) -> bool:
        return self.n_calls < self.max_calls

    def _on_training_end(self) -> None:
        self.training_ended = True


def read_progress(folder: Path) -> list[dict[str, str]]:
    with open(folder / "progress.csv", newline="") as file:
        return list(csv.DictReader(file))


def toy_observations(n: int = 16) -> np.ndarray:
    return np.linspace(-4.0, 4.0, n, dtype=np.float32)[:, None]


# --------------------------------------------------------------------------------------------
# Construction: every algorithm, every way of passing the env
# --------------------------------------------------------------------------------------------
def test_every_construction_form_learns(algorithm_class: type[LinearPolicyGradient]) -> None:
    policy_class = algorithm_class.policy_aliases["LinearPolicy"]
    models = [
        algorithm_class(gym.make(TOY), seed=0),
        algorithm_class("LinearPolicy", gym.make(TOY), seed=0),
        algorithm_class(TOY, seed=0),
        algorithm_class("LinearPolicy", TOY, seed=0),
        algorithm_class(policy_class, make_vec_env(TOY, n_envs=1, seed=0), seed=0),
    ]
    for model in models:
        assert type(model.policy) is policy_class
        evaluation = GreedyEvalCallback()
        model.learn(2 * HORIZON, callback=evaluation)
        assert model.num_timesteps == 2 * HORIZON and model.n_trials == 2
        assert np.all(np.isfinite(model.policy.theta)) and np.any(model.policy.theta != 0.0)
        assert len(evaluation.history) == 2
    # The same seed gives the same θ whichever way the env was passed.
    for model in models[1:]:
        np.testing.assert_array_equal(model.policy.theta, models[0].policy.theta)


# --------------------------------------------------------------------------------------------
# Callbacks
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("n_envs", "max_calls"), [(1, 7), (1, 25), (4, 3)])
def test_callback_returning_false_stops_training_immediately(n_envs: int, max_calls: int) -> None:
    model = NDPG(make_vec_env(TOY, n_envs=n_envs, seed=0), seed=0)
    callback = StopAfter(max_calls)
    model.learn(10 * HORIZON * n_envs, callback=callback)
    assert callback.n_calls == max_calls
    assert model.num_timesteps == max_calls * n_envs
    assert model.n_trials == max_calls * n_envs // (HORIZON * n_envs)  # no update from a cut trial
    assert callback.training_ended


def test_callback_list_with_eval_and_checkpoint_callbacks(tmp_path: Path) -> None:
    model = NDPG(TOY, seed=0)
    evaluation = EvalCallback(
        Monitor(gym.make(TOY)), eval_freq=2 * HORIZON, n_eval_episodes=2, log_path=str(tmp_path), verbose=0
    )
    checkpoint = CheckpointCallback(save_freq=50, save_path=str(tmp_path), name_prefix="toy")
    model.learn(5 * HORIZON, callback=CallbackList([evaluation, checkpoint]))
    assert model.num_timesteps == 5 * HORIZON
    assert evaluation.n_calls == checkpoint.n_calls == 5 * HORIZON
    assert math.isfinite(evaluation.last_mean_reward)
    log = np.load(tmp_path / "evaluations.npz")
    np.testing.assert_array_equal(log["timesteps"], [40, 80])
    assert log["results"].shape == (2, 2)
    assert sorted(path.name for path in tmp_path.glob("toy_*.zip")) == ["toy_100_steps.zip", "toy_50_steps.zip"]
    restored = NDPG.load(tmp_path / "toy_50_steps.zip")
    assert restored.num_timesteps == 50


# --------------------------------------------------------------------------------------------
# Logging, progress bar, TensorBoard
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("algorithm", [NDPG, SPG])
def test_logger_records_train_and_eval_keys(tmp_path: Path, algorithm: type[LinearPolicyGradient]) -> None:
    model = algorithm(TOY, seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    evaluation = GreedyEvalCallback()
    model.learn(3 * HORIZON, callback=evaluation, log_interval=1)
    rows = read_progress(tmp_path)
    assert len(rows) == 3
    for key in (*TRAIN_KEYS, "eval/discounted_return", "rollout/ep_rew_mean", "time/trials"):
        assert all(math.isfinite(float(row[key])) for row in rows), key
    assert [float(row["eval/discounted_return"]) for row in rows] == pytest.approx(
        [entry["discounted_return"] for entry in evaluation.history]
    )
    assert [int(row["time/trials"]) for row in rows] == [1, 2, 3]
    assert float(rows[0]["train/step_norm"]) > 0.0


def test_log_interval_sets_dump_frequency(tmp_path: Path) -> None:
    model = NDPG(TOY, seed=0, log_interval=2)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(6 * HORIZON)
    assert [int(row["time/trials"]) for row in read_progress(tmp_path)] == [2, 4, 6]


@pytest.mark.filterwarnings("ignore:rich is experimental")  # tqdm's note about its rich front end
def test_progress_bar(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("tqdm", reason="progress_bar=True needs tqdm")
    pytest.importorskip("rich", reason="progress_bar=True needs rich")
    from stable_baselines3.common.callbacks import ProgressBarCallback

    seen: list[int] = []
    on_step = ProgressBarCallback._on_step

    def spy(self: ProgressBarCallback) -> bool:
        seen.append(self.num_timesteps)
        return on_step(self)

    monkeypatch.setattr(ProgressBarCallback, "_on_step", spy)
    model = NDPG(TOY, seed=0)
    model.learn(2 * HORIZON, progress_bar=True)
    assert model.num_timesteps == 2 * HORIZON and seen == list(range(1, 2 * HORIZON + 1))  # SB3's bar, every step


def test_tensorboard_log_creates_run_folder(tmp_path: Path) -> None:
    pytest.importorskip("tensorboard", reason="tensorboard_log needs tensorboard")
    model = NDPG(TOY, seed=0, tensorboard_log=str(tmp_path))
    model.learn(2 * HORIZON, tb_log_name="toy_run")
    run = tmp_path / "toy_run_1"
    assert run.is_dir() and any(run.glob("events.out.tfevents.*"))
    # Continuing the counters continues the same run; a fresh learn() starts the next one.
    model.learn(HORIZON, tb_log_name="toy_run", reset_num_timesteps=False)
    assert sorted(path.name for path in tmp_path.iterdir()) == ["toy_run_1"]
    model.learn(HORIZON, tb_log_name="toy_run")
    assert sorted(path.name for path in tmp_path.iterdir()) == ["toy_run_1", "toy_run_2"]


# --------------------------------------------------------------------------------------------
# Counters
# --------------------------------------------------------------------------------------------
def test_reset_num_timesteps_false_continues_counters() -> None:
    model = NDPG(TOY, seed=0)
    evaluation = GreedyEvalCallback()
    model.learn(3 * HORIZON, callback=evaluation)
    assert (model.num_timesteps, model.n_trials, model.step_rule.t) == (60, 3, 3)
    model.learn(2 * HORIZON, callback=evaluation, reset_num_timesteps=False)
    assert (model.num_timesteps, model.n_trials, model.step_rule.t) == (100, 5, 5)
    assert [entry["timesteps"] for entry in evaluation.history] == [20, 40, 60, 80, 100]
    assert [entry["trial"] for entry in evaluation.history] == [1, 2, 3, 4, 5]
    model.learn(HORIZON)  # reset_num_timesteps=True: SB3 restarts the step counter
    assert model.num_timesteps == HORIZON


# --------------------------------------------------------------------------------------------
# Vectorised environments and Monitor statistics
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n_envs", [1, 4])
def test_make_vec_env_trains_and_fills_episode_statistics(n_envs: int) -> None:
    model = NDPG(make_vec_env(TOY, n_envs=n_envs, seed=0), seed=0)
    assert model.n_envs == n_envs
    model.learn(2 * HORIZON * n_envs)
    # With n_episodes=1 counted over all envs, a trial ends when the (synchronous) episodes do.
    assert model.n_trials == 2 and model.num_timesteps == 2 * HORIZON * n_envs
    assert len(model.ep_info_buffer) == 2 * n_envs
    assert all(info["l"] == HORIZON and math.isfinite(info["r"]) for info in model.ep_info_buffer)
    assert np.all(np.isfinite(model.policy.theta))


def test_dummy_vec_env_of_monitors() -> None:
    env = DummyVecEnv([lambda: Monitor(gym.make(TOY))] * 2)
    model = NDPG(env, n_steps=HORIZON, seed=0)
    evaluation = GreedyEvalCallback()
    model.learn(4 * HORIZON, callback=evaluation)
    assert model.n_trials == 2 and len(model.ep_info_buffer) == 4
    assert len(evaluation.history) == 2


def test_subproc_vec_env() -> None:
    # "fork" keeps the test fast: the children inherit the imported package and its env registry.
    env = make_vec_env(TOY, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv, vec_env_kwargs=dict(start_method="fork"))
    try:
        model = NDPG(env, seed=0)
        evaluation = GreedyEvalCallback()
        model.learn(2 * 2 * HORIZON, callback=evaluation)
        assert model.n_trials == 2 and len(model.ep_info_buffer) == 4
        assert np.isfinite(evaluation.history[-1]["discounted_return"])
    finally:
        env.close()


# --------------------------------------------------------------------------------------------
# predict
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ["ToyMDP-v0", "GridWorldMDP-v0", "CartPoleMDP-v0"])
@pytest.mark.parametrize("algorithm", [NDPG, SPG])
def test_predict_shapes_and_bounds(env_id: str, algorithm: type[LinearPolicyGradient]) -> None:
    env = gym.make(env_id)
    model = algorithm(env, seed=0)
    model.policy.theta[:] = np.random.default_rng(0).normal(scale=50.0, size=model.policy.theta.shape)
    space = env.action_space
    single = env.observation_space.sample()
    batch = np.stack([env.observation_space.sample() for _ in range(5)])
    for deterministic in (True, False):
        action, state = model.predict(single, deterministic=deterministic)
        assert state is None
        assert action.shape == space.shape and action.dtype == space.dtype
        assert space.contains(action)
        actions, _ = model.predict(batch, deterministic=deterministic)
        assert actions.shape == (5, *space.shape)
        assert all(space.contains(a) for a in actions)
    # Large θ saturates the mean: the actions sit on the box's faces, not beyond.
    actions, _ = model.predict(batch, deterministic=True)
    assert np.any(np.isclose(actions, space.low) | np.isclose(actions, space.high))
    deterministic_again, _ = model.predict(batch, deterministic=True)
    np.testing.assert_array_equal(actions, deterministic_again)


def test_predict_rejects_reset_tuple() -> None:
    env = gym.make(TOY)
    model = NDPG(env, seed=0)
    with pytest.raises(ValueError, match=re.escape("obs, info = env.reset()")):
        model.predict(env.reset(seed=0))


# --------------------------------------------------------------------------------------------
# save / load
# --------------------------------------------------------------------------------------------
def test_save_load_round_trip(tmp_path: Path, algorithm_class: type[LinearPolicyGradient]) -> None:
    policy_kwargs = dict(features_kwargs=dict(placement="random", n_centres=12))
    model = algorithm_class(TOY, seed=0, policy_kwargs=policy_kwargs)
    # Moved centres: the same seed would redraw the original ones, so only the saved buffers restore these.
    model.policy.feature_map.scaled_centres += 0.1
    model.learn(3 * HORIZON)
    model.save(tmp_path / "model.zip")
    loaded = algorithm_class.load(tmp_path / "model.zip")
    assert type(loaded) is algorithm_class and loaded.env is None
    np.testing.assert_array_equal(loaded.policy.theta, model.policy.theta)
    np.testing.assert_array_equal(loaded.policy.feature_map.centres, model.policy.feature_map.centres)
    for name in ("A", "b", "weights"):
        np.testing.assert_array_equal(getattr(loaded.policy.critic, name), getattr(model.policy.critic, name))
    observations = toy_observations()
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )
    assert (loaded.n_trials, loaded.num_timesteps, loaded.step_rule.t) == (3, 60, 3)


def test_load_without_env_then_set_env_continues_learning(tmp_path: Path) -> None:
    model = NDPG(TOY, seed=0)
    model.learn(3 * HORIZON)
    model.save(tmp_path / "model.zip")
    loaded = NDPG.load(tmp_path / "model.zip")
    with pytest.raises(ValueError, match="set_env"):
        loaded.learn(HORIZON)
    loaded.set_env(gym.make(TOY))
    theta_before = loaded.policy.theta.copy()
    loaded.learn(2 * HORIZON, reset_num_timesteps=False)
    assert (loaded.n_trials, loaded.num_timesteps, loaded.step_rule.t) == (5, 100, 5)
    assert not np.array_equal(loaded.policy.theta, theta_before)
    # θ learned after loading is what the next save holds (the buffers still share θ's memory).
    loaded.save(tmp_path / "again.zip")
    np.testing.assert_array_equal(NDPG.load(tmp_path / "again.zip").policy.theta, loaded.policy.theta)


def test_load_with_env(tmp_path: Path) -> None:
    model = NDPG(TOY, seed=0)
    model.learn(HORIZON)
    model.save(tmp_path / "model.zip")
    loaded = NDPG.load(tmp_path / "model.zip", env=gym.make(TOY))
    loaded.learn(HORIZON, reset_num_timesteps=False)
    assert loaded.n_trials == 2 and loaded.num_timesteps == 2 * HORIZON


# --------------------------------------------------------------------------------------------
# Seeding
# --------------------------------------------------------------------------------------------
def test_same_seed_same_theta_different_seed_different_theta(algorithm_class: type[LinearPolicyGradient]) -> None:
    def train(seed: int) -> np.ndarray:
        model = algorithm_class(TOY, seed=seed, policy_kwargs=dict(init_scale=0.1))
        model.learn(3 * HORIZON)
        return model.policy.theta

    first, second, other = train(3), train(3), train(4)
    np.testing.assert_array_equal(first, second)
    assert not np.allclose(first, other)


def test_set_random_seed_reproduces_training() -> None:
    def train(seed: int) -> tuple[np.ndarray, list[float]]:
        model = NDPG(TOY)
        model.set_random_seed(seed)
        evaluation = GreedyEvalCallback(seed=seed)
        model.learn(3 * HORIZON, callback=evaluation)
        return model.policy.theta, [entry["discounted_return"] for entry in evaluation.history]

    (theta, returns), (theta_again, returns_again), (theta_other, _) = train(5), train(5), train(6)
    np.testing.assert_array_equal(theta, theta_again)
    assert returns == returns_again
    assert not np.allclose(theta, theta_other)
    # set_random_seed(s) on an unseeded model is the same as constructing it with seed=s.
    seeded = NDPG(TOY, seed=5)
    seeded.learn(3 * HORIZON)
    np.testing.assert_array_equal(seeded.policy.theta, theta)


# --------------------------------------------------------------------------------------------
# SB3's evaluate_policy
# --------------------------------------------------------------------------------------------
def test_sb3_evaluate_policy_agrees_with_greedy_evaluation() -> None:
    model = NDPG(TOY, seed=0)
    evaluation = GreedyEvalCallback(n_eval_episodes=200, seed=0)
    model.learn(5 * HORIZON, callback=evaluation)
    env = Monitor(gym.make(TOY))
    env.reset(seed=1)
    rewards, lengths = evaluate_policy(model, env, n_eval_episodes=100, deterministic=True, return_episode_rewards=True)
    assert lengths == [HORIZON] * 100
    # SB3 steps episodes one by one; GreedyEvalCallback steps them as one batch, with other noise: the two
    # means of the same policy's returns agree within 4 standard errors of their difference.
    greedy = evaluation.history[-1]
    assert "mean_reward" in greedy
    standard_error = math.sqrt(np.var(rewards) / 100 + np.var(rewards) / 200)
    assert np.mean(rewards) == pytest.approx(greedy["mean_reward"], abs=4 * standard_error + 1e-9)
    # A Monitor-wrapped env without a VecEnv works too: 3 episodes of the same policy, within 4 standard errors
    # (the env seeded, as above: unseeded, the test drew new episodes on every run).
    single = Monitor(gym.make(TOY))
    single.reset(seed=2)
    mean_reward, std_reward = evaluate_policy(model, single, n_eval_episodes=3)
    assert std_reward > 0.0 and mean_reward == pytest.approx(np.mean(rewards), abs=4 * np.std(rewards) / math.sqrt(3))


def test_models_built_from_one_exploration_or_feature_map_do_not_share_state() -> None:
    from sb3_dpg.common.exploration import AnnealedExploration
    from sb3_dpg.common.features import RBFFeatures

    exploration, features = AnnealedExploration(), RBFFeatures(np.array([-4.0]), np.array([4.0]), n_centres=10)
    first, second = (NDPG(TOY, seed=0, behaviour_std=exploration, policy_kwargs={"features": features}) for _ in range(2))
    first.learn(5 * HORIZON)
    assert first.exploration.t == 5 and second.exploration.t == 0 and exploration.t == 0
    first.policy.feature_map.scaled_centres[:] += 1.0  # what loading a file into the first policy would do
    np.testing.assert_array_equal(second.policy.feature_map.scaled_centres, features.scaled_centres)
    # A map given as both the policy's and the baseline's features stays one map, copied once.
    shared = NDPG(TOY, seed=0, policy_kwargs={"features": features, "value_features": features})
    assert shared.policy.value_map is shared.policy.feature_map is not features


def test_load_state_dict_with_assign_is_refused_rather_than_leaving_theta_behind() -> None:
    model = NDPG(TOY, seed=0).learn(2 * HORIZON)
    state = {name: tensor + 1.0 for name, tensor in model.policy.state_dict().items()}
    theta = model.policy.theta.copy()
    with pytest.raises(ValueError, match=r"assign=True.*assign=False"):
        model.policy.load_state_dict(state, assign=True)
    np.testing.assert_array_equal(model.policy.theta, theta)
    model.policy.load_state_dict(state)
    np.testing.assert_array_equal(model.policy.theta, theta + 1.0)
