"""GreedyEvalCallback: the greedy evaluation (Islam 2015, §3.4) as a Stable-Baselines3 callback."""

from __future__ import annotations

import csv
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    StopTrainingOnMaxEpisodes,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger, configure
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

import sb3_dpg_envs  # noqa: F401  (registers ToyMDP-v0)
from sb3_dpg import NDPG
from sb3_dpg.common.callbacks import GreedyEvalCallback, evaluate_greedy_return
from sb3_dpg_envs.toy import ToyMDP

TOY = "ToyMDP-v0"
SEED = 3
EVAL_KEYS = ("eval/discounted_return", "eval/discounted_return_std", "eval/mean_reward")


def model_eval_stream(seed: int) -> np.random.SeedSequence:
    """:return: the seed a GreedyEvalCallback takes from a model seeded with ``seed`` (the second child)"""
    return np.random.SeedSequence(seed).spawn(2)[1]


def bits(history: list[dict[str, float]]) -> list[tuple[Any, ...]]:
    """:return: each record with its floats as their bit patterns, so that equality is bitwise"""
    return [
        tuple((key, np.float64(value).view(np.int64) if isinstance(value, float) else value) for key, value in entry.items())
        for entry in history
    ]


def toy_model(n_envs: int = 1, **kwargs: Any) -> NDPG:
    env = TOY if n_envs == 1 else make_vec_env(TOY, n_envs=n_envs, seed=0)
    return NDPG(env, seed=SEED, n_episodes=n_envs, **{**NDPG.thesis_settings, **kwargs})


class ThetaRecorder(BaseCallback):
    """Keeps ``(n_trials, θ)`` whenever a rollout starts and when training ends: the θs a GreedyEvalCallback sees."""

    def __init__(self) -> None:
        super().__init__()
        self.thetas: list[tuple[int, np.ndarray]] = []

    def _on_rollout_start(self) -> None:
        self.thetas.append((self.model.n_trials, self.model.policy.theta.copy()))

    def _on_training_end(self) -> None:
        self.thetas.append((self.model.n_trials, self.model.policy.theta.copy()))

    def _on_step(self) -> bool:
        return True


def evaluations_of(model: NDPG, thetas: list[tuple[int, np.ndarray]], eval_freq: int) -> list[dict[str, float]]:
    """:return: the greedy evaluations of the given θs, from the model's evaluation stream, as a callback records them"""
    rng = np.random.default_rng(model_eval_stream(SEED))
    history, done = [], {0}
    for trial, theta in thetas:
        if trial % eval_freq or trial in done:
            continue
        done.add(trial)
        model.policy.theta[...] = theta
        history.append(
            {"trial": trial, "timesteps": trial * 20 * model.n_envs, **evaluate_greedy_return(model, n_episodes=10, seed=rng)}
        )
    return history


@pytest.mark.parametrize("n_envs", [1, 3])
@pytest.mark.parametrize("eval_freq", [1, 3])
def test_history_evaluates_the_theta_of_each_completed_trial(n_envs: int, eval_freq: int) -> None:
    unevaluated = toy_model(n_envs).learn(20 * 20 * n_envs)
    model = toy_model(n_envs)
    callback, recorder = GreedyEvalCallback(eval_freq=eval_freq), ThetaRecorder()
    model.learn(20 * 20 * n_envs, callback=[callback, recorder])
    assert callback._evaluator is not None and callback._evaluator.batched is not None  # the batched path
    assert [entry["trial"] for entry in callback.history] == list(range(eval_freq, 21, eval_freq))
    np.testing.assert_array_equal(model.policy.theta, unevaluated.policy.theta)  # the callback does not touch learning
    assert bits(callback.history) == bits(evaluations_of(model, recorder.thetas, eval_freq))


def test_default_seed_is_the_models_evaluation_stream_and_an_int_seed_is_its_own() -> None:
    histories = []
    for seed in (None, model_eval_stream(SEED), 7):
        callback = GreedyEvalCallback(seed=seed)
        toy_model().learn(100, callback=callback)
        histories.append(bits(callback.history))
    assert histories[0] == histories[1]
    assert histories[2] != histories[1]


def test_pendulum_uses_the_unbatched_path() -> None:
    model = NDPG("Pendulum-v1", seed=SEED)
    callback, recorder = GreedyEvalCallback(n_eval_episodes=2), ThetaRecorder()
    model.learn(400, callback=[callback, recorder])
    assert callback._evaluator is not None and callback._evaluator.batched is None
    assert [entry["trial"] for entry in callback.history] == [1, 2]
    rng = np.random.default_rng(model_eval_stream(SEED))
    for entry, (trial, theta) in zip(callback.history, recorder.thetas[1:], strict=True):
        model.policy.theta[...] = theta
        assert trial == entry["trial"]
        assert entry["discounted_return"] == evaluate_greedy_return(model, n_episodes=2, seed=rng)["discounted_return"]


def test_the_constructor_names_the_callback_for_the_removed_evaluation_arguments() -> None:
    for name, value in (("eval_freq", 1), ("n_eval_episodes", 10), ("eval_env", TOY)):
        with pytest.raises(TypeError, match=f"'{name}'.*GreedyEvalCallback"):
            NDPG(TOY, **{name: value})
    with pytest.raises(TypeError, match="unexpected keyword arguments \\['n_eval_steps'\\]"):
        NDPG(TOY, n_eval_steps=3)
    with pytest.raises(TypeError, match="\\['critic_ridg'\\] \\(did you mean: 'critic_ridg' -> 'critic_ridge'\\?\\)"):
        NDPG(TOY, critic_ridg=0.1)


class RecordingWriter(KVWriter):
    """Keeps every dump's key-value pairs."""

    def __init__(self) -> None:
        self.dumps: list[dict[str, Any]] = []

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, Any], step: int = 0) -> None:
        self.dumps.append(dict(key_values))


@pytest.mark.parametrize("log_interval", [1, 2, 3])
def test_each_logger_row_holds_the_evaluation_of_the_theta_its_update_produced(log_interval: int) -> None:
    writer = RecordingWriter()
    model = toy_model(log_interval=log_interval)
    model.set_logger(Logger(folder=None, output_formats=[writer]))
    callback = GreedyEvalCallback()
    model.learn(10 * 20, callback=callback)
    assert [entry["trial"] for entry in callback.history] == list(range(1, 11))
    # The rows of trials log_interval, 2 log_interval, ...: the last (trial 10 when due) is written when training ends.
    dumped = list(range(log_interval, 11, log_interval))
    assert [dump["time/trials"] for dump in writer.dumps] == dumped
    for dump, trial in zip(writer.dumps, dumped, strict=True):
        entry = callback.history[trial - 1]
        assert dump["train/n_updates"] == trial and dump["time/total_timesteps"] == entry["timesteps"]
        for key in ("discounted_return", "discounted_return_std", "mean_reward"):
            assert dump[f"eval/{key}"] == entry[key]
    if 10 % log_interval:  # the final θ's evaluation stays in the logger when no dump was due, as its update's values do
        assert model.logger.name_to_value["eval/discounted_return"] == callback.history[-1]["discounted_return"]
        assert model.logger.name_to_value["train/n_updates"] == 10


def test_progress_csv_rows_pair_each_update_with_its_evaluation(tmp_path: Any) -> None:
    model = toy_model(log_interval=1)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    callback = GreedyEvalCallback()
    model.learn(5 * 20, callback=callback)
    rows = list(csv.DictReader(open(tmp_path / "progress.csv")))
    assert [int(row["time/trials"]) for row in rows] == [1, 2, 3, 4, 5]
    assert [float(row["eval/discounted_return"]) for row in rows] == [entry["discounted_return"] for entry in callback.history]


def test_without_the_callback_the_rows_are_the_same_but_for_the_eval_keys() -> None:
    dumps = []
    for callbacks in ([GreedyEvalCallback()], []):
        writer = RecordingWriter()
        model = toy_model(log_interval=2)
        model.set_logger(Logger(folder=None, output_formats=[writer]))
        model.learn(6 * 20, callback=callbacks)
        dumps.append(
            [
                {key: value for key, value in dump.items() if not key.startswith(("eval/", "time/fps", "time/time"))}
                for dump in writer.dumps
            ]
        )
    assert dumps[0] == dumps[1] and len(dumps[0]) == 3


def test_stopping_by_another_callback_keeps_the_history_and_the_rows_of_the_completed_trials() -> None:
    writer = RecordingWriter()
    model = toy_model(log_interval=1)
    model.set_logger(Logger(folder=None, output_formats=[writer]))
    callback = GreedyEvalCallback()
    model.learn(20 * 20, callback=CallbackList([callback, StopTrainingOnMaxEpisodes(max_episodes=5)]))
    # Training stops in the fifth trial's last step, before its update: four trials were completed.
    assert model.n_trials == 4 and [entry["trial"] for entry in callback.history] == [1, 2, 3, 4]
    assert [dump["eval/discounted_return"] for dump in writer.dumps] == [
        entry["discounted_return"] for entry in callback.history
    ]


def test_a_callback_on_new_best_stops_training_after_the_evaluation() -> None:
    stop = StopTrainingOnRewardThreshold(reward_threshold=-np.inf)  # any return is enough
    callback = GreedyEvalCallback(callback_on_new_best=stop)
    model = toy_model().learn(20 * 20, callback=callback)
    # Trial 1's θ is evaluated as trial 2 starts; its first step then ends training.
    assert model.n_trials == 1 and len(callback.history) == 1
    assert callback.best_mean_reward == callback.last_mean_reward == callback.history[0]["discounted_return"]


def test_learning_again_continues_the_curve() -> None:
    whole = GreedyEvalCallback()
    toy_model().learn(10 * 20, callback=whole)
    model = toy_model()
    callback = GreedyEvalCallback()
    model.learn(5 * 20, callback=callback)
    model.learn(5 * 20, callback=callback, reset_num_timesteps=False)
    assert [entry["trial"] for entry in callback.history] == list(range(1, 11))
    assert bits(callback.history[:5]) == bits(whole.history[:5])


def test_an_evaluation_called_after_learn_is_not_repeated_when_learning_goes_on() -> None:
    model = toy_model()
    callback = GreedyEvalCallback()
    model.learn(2 * 20, callback=callback)
    model.learn(2 * 20, reset_num_timesteps=False)  # trials 3 and 4 without the callback
    callback.evaluate()  # trial 4's θ
    model.learn(1 * 20, callback=callback, reset_num_timesteps=False)
    assert [entry["trial"] for entry in callback.history] == [1, 2, 4, 5]


def test_evaluate_greedy_return_is_one_evaluation_of_the_current_policy() -> None:
    callback = GreedyEvalCallback()
    toy_model().learn(20, callback=callback)
    model = toy_model().learn(20)
    stats = evaluate_greedy_return(model, n_episodes=10, seed=model_eval_stream(SEED))
    assert bits([stats]) == bits([{key: callback.history[0][key] for key in stats}])
    on_given_env = evaluate_greedy_return(model, gym.make(TOY), n_episodes=10, seed=model_eval_stream(SEED))
    assert bits([on_given_env]) == bits([stats])


def unregistered_toy() -> gym.Env:
    """:return: the Toy MDP with its time limit and without a spec"""
    return gym.wrappers.TimeLimit(ToyMDP(), max_episode_steps=20)


def test_rejects_bad_arguments_and_envs_it_cannot_copy() -> None:
    with pytest.raises(ValueError, match="eval_freq"):
        GreedyEvalCallback(eval_freq=0)
    with pytest.raises(ValueError, match="n_eval_episodes"):
        GreedyEvalCallback(n_eval_episodes=0)
    with pytest.raises(TypeError, match="eval_env"):
        GreedyEvalCallback(eval_env=DummyVecEnv([lambda: gym.make(TOY)]))
    # A DummyVecEnv without a spec is deep-copied; only other env types without a spec need eval_env.
    env = DummyVecEnv([unregistered_toy])
    callback = GreedyEvalCallback()
    NDPG(env, seed=SEED).learn(40, callback=callback)
    assert len(callback.history) == 2 and callback.eval_env is not env.envs[0]
    wrapped = VecMonitor(DummyVecEnv([unregistered_toy]))
    with pytest.raises(ValueError, match="Pass eval_env"):
        NDPG(wrapped, seed=SEED).learn(40, callback=GreedyEvalCallback())
