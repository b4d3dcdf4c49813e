"""GreedyEvalCallback: the greedy evaluation (Islam 2015, §3.4) as a Stable-Baselines3 callback."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import CallbackList, StopTrainingOnMaxEpisodes, StopTrainingOnRewardThreshold
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

import sb3_dpg_envs  # noqa: F401  (registers ToyMDP-v0)
from sb3_dpg import NDPG
from sb3_dpg.common.callbacks import GreedyEvalCallback, evaluate_greedy_return
from sb3_dpg_envs.toy import ToyMDP

TOY = "ToyMDP-v0"
SEED = 3
EVAL_KEYS = ("eval/discounted_return", "eval/discounted_return_std", "eval/mean_reward")


def model_eval_stream(seed: int) -> np.random.SeedSequence:
    """:return: the seed of a model's own evaluation generator (``LinearPolicyGradient.set_random_seed``)"""
    return np.random.SeedSequence(seed).spawn(2)[1]


def bits(history: list[dict[str, float]]) -> list[tuple[Any, ...]]:
    """:return: each record with its floats as their bit patterns, so that equality is bitwise"""
    return [
        tuple((key, np.float64(value).view(np.int64) if isinstance(value, float) else value) for key, value in entry.items())
        for entry in history
    ]


def toy_model(eval_freq: int, n_envs: int = 1, **kwargs: Any) -> NDPG:
    env = TOY if n_envs == 1 else make_vec_env(TOY, n_envs=n_envs, seed=0)
    return NDPG(env, seed=SEED, eval_freq=eval_freq, n_episodes=n_envs, **{**NDPG.thesis_settings, **kwargs})


@pytest.mark.parametrize("n_envs", [1, 3])
@pytest.mark.parametrize("eval_freq", [1, 3])
def test_history_is_bitwise_the_built_in_evaluation(n_envs: int, eval_freq: int) -> None:
    built_in = toy_model(eval_freq, n_envs).learn(20 * 20 * n_envs)
    model = toy_model(0, n_envs)
    callback = GreedyEvalCallback(eval_freq=eval_freq, seed=model_eval_stream(SEED))
    model.learn(20 * 20 * n_envs, callback=callback)
    assert callback._evaluator is not None and callback._evaluator.batched is not None  # the batched path
    assert [entry["trial"] for entry in callback.history] == list(range(eval_freq, 21, eval_freq))
    assert bits(callback.history) == bits(built_in.eval_history)
    assert model.eval_history == []
    np.testing.assert_array_equal(model.policy.theta, built_in.policy.theta)  # the callback does not touch learning


def test_default_seed_is_the_models_evaluation_stream_and_an_int_seed_is_its_own() -> None:
    histories = []
    for seed in (None, model_eval_stream(SEED), 7):
        callback = GreedyEvalCallback(seed=seed)
        toy_model(0).learn(100, callback=callback)
        histories.append(bits(callback.history))
    assert histories[0] == histories[1]
    assert histories[2] != histories[1]


def test_pendulum_uses_the_unbatched_path_and_matches_the_built_in_evaluation() -> None:
    built_in = NDPG("Pendulum-v1", seed=SEED, eval_freq=1, n_eval_episodes=2).learn(400)
    model = NDPG("Pendulum-v1", seed=SEED, eval_freq=0)
    callback = GreedyEvalCallback(n_eval_episodes=2)
    model.learn(400, callback=callback)
    assert callback._evaluator is not None and callback._evaluator.batched is None
    assert len(callback.history) == 2
    assert bits(callback.history) == bits(built_in.eval_history)


class RecordingWriter(KVWriter):
    """Keeps every dump's key-value pairs."""

    def __init__(self) -> None:
        self.dumps: list[dict[str, Any]] = []

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, Any], step: int = 0) -> None:
        self.dumps.append(dict(key_values))


def test_logs_the_eval_keys_with_the_values_of_the_history() -> None:
    writer = RecordingWriter()
    model = toy_model(0, log_interval=2)
    model.set_logger(Logger(folder=None, output_formats=[writer]))
    callback = GreedyEvalCallback()
    model.learn(10 * 20, callback=callback)
    assert [entry["trial"] for entry in callback.history] == list(range(1, 11))
    # θ of trial k is evaluated when trial k + 1 starts, after the dump closing trial k: the dump closing
    # trial 2j (log_interval=2) carries the evaluation of trial 2j - 1.
    assert len(writer.dumps) == 5 and all(key in dump for dump in writer.dumps for key in EVAL_KEYS)
    for dump, entry in zip(writer.dumps, callback.history[0::2], strict=True):
        assert dump["eval/discounted_return"] == entry["discounted_return"]
        assert dump["eval/discounted_return_std"] == entry["discounted_return_std"]
        assert dump["eval/mean_reward"] == entry["mean_reward"]
    # The final θ, evaluated when training ends, is in the logger for the next dump.
    assert model.logger.name_to_value["eval/discounted_return"] == callback.history[-1]["discounted_return"]


def test_stopping_by_another_callback_keeps_the_history_of_the_completed_trials() -> None:
    built_in = toy_model(1)
    built_in.learn(20 * 20, callback=StopTrainingOnMaxEpisodes(max_episodes=5))
    model = toy_model(0)
    callback = GreedyEvalCallback()
    model.learn(20 * 20, callback=CallbackList([callback, StopTrainingOnMaxEpisodes(max_episodes=5)]))
    # Training stops in the fifth trial's last step, before its update: four trials were completed.
    assert model.n_trials == 4 and [entry["trial"] for entry in callback.history] == [1, 2, 3, 4]
    assert bits(callback.history) == bits(built_in.eval_history)


def test_a_callback_on_new_best_stops_training_after_the_evaluation() -> None:
    stop = StopTrainingOnRewardThreshold(reward_threshold=-np.inf)  # any return is enough
    callback = GreedyEvalCallback(callback_on_new_best=stop)
    model = toy_model(0).learn(20 * 20, callback=callback)
    # Trial 1's θ is evaluated as trial 2 starts; its first step then ends training.
    assert model.n_trials == 1 and len(callback.history) == 1
    assert callback.best_mean_reward == callback.last_mean_reward == callback.history[0]["discounted_return"]


def test_learning_again_continues_the_curve() -> None:
    built_in = toy_model(1)
    built_in.learn(5 * 20)
    built_in.learn(5 * 20, reset_num_timesteps=False)
    model = toy_model(0)
    callback = GreedyEvalCallback()
    model.learn(5 * 20, callback=callback)
    model.learn(5 * 20, callback=callback, reset_num_timesteps=False)
    assert [entry["trial"] for entry in callback.history] == list(range(1, 11))
    assert bits(callback.history) == bits(built_in.eval_history)


def test_an_evaluation_called_after_learn_is_not_repeated_when_learning_goes_on() -> None:
    model = toy_model(0)
    callback = GreedyEvalCallback()
    model.learn(2 * 20, callback=callback)
    model.learn(2 * 20, reset_num_timesteps=False)  # trials 3 and 4 without the callback
    callback.evaluate()  # trial 4's θ
    model.learn(1 * 20, callback=callback, reset_num_timesteps=False)
    assert [entry["trial"] for entry in callback.history] == [1, 2, 4, 5]


def test_evaluate_greedy_return_is_one_evaluation_of_the_current_policy() -> None:
    built_in = toy_model(1).learn(20)
    model = toy_model(0).learn(20)
    stats = evaluate_greedy_return(model, n_episodes=10, seed=model_eval_stream(SEED))
    assert bits([stats]) == bits([{key: built_in.eval_history[0][key] for key in stats}])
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
    NDPG(env, seed=SEED, eval_freq=0).learn(40, callback=callback)
    assert len(callback.history) == 2 and callback.eval_env is not env.envs[0]
    wrapped = VecMonitor(DummyVecEnv([unregistered_toy]))
    with pytest.raises(ValueError, match="Pass eval_env"):
        NDPG(wrapped, seed=SEED, eval_freq=0).learn(40, callback=GreedyEvalCallback())
