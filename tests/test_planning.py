"""Trials from a step budget and the thesis's protocols (sb3_dpg.common.planning; Islam 2015, §3.4, §4.8)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger

from sb3_dpg import DPG, NDPG
from sb3_dpg.common.planning import PROTOCOLS, plan_trials, trial_timesteps


@pytest.mark.parametrize(
    ("n_envs", "n_episodes", "n_steps", "horizon", "per_trial"),
    [
        (1, None, None, 20, 20),  # one episode
        (1, 3, None, 20, 60),
        (4, 1, None, 20, 80),  # 4 envs in lock-step: one episode each, 4 end at once
        (4, 4, None, 20, 80),
        (4, 6, None, 20, 160),  # 6 episodes need two rounds of 4
        (2, None, 7, 20, 14),  # n_steps counts steps of every env
        (3, None, 7, None, 21),
        (1, 2, None, None, None),  # episodes of an env without a time limit: not fixed
    ],
)
def test_trial_timesteps(n_envs, n_episodes, n_steps, horizon, per_trial):
    assert trial_timesteps(n_envs, n_episodes, n_steps, horizon) == per_trial


def test_plan_trials_rounds_up_and_plans_at_least_one():
    assert plan_trials(4000, horizon=20) == 200
    assert plan_trials(4001, horizon=20) == 201  # the last trial overshoots, as SB3's rollouts do
    assert plan_trials(800, n_envs=4, horizon=20) == 10
    assert plan_trials(1, n_envs=4, n_episodes=6, horizon=20) == 1
    assert plan_trials(10_000, n_episodes=2) == 1  # no horizon: one trial is planned
    with pytest.raises(ValueError, match="not both"):
        plan_trials(100, n_episodes=1, n_steps=5, horizon=20)
    with pytest.raises(ValueError, match="n_envs"):
        plan_trials(100, n_envs=0, horizon=20)


@pytest.mark.parametrize(
    ("kwargs", "n_envs"),
    [({}, 1), ({}, 4), ({"n_episodes": 6}, 4), ({"n_episodes": 3}, 2), ({"n_steps": 7}, 3), ({"n_steps": 30}, 1)],
)
def test_the_plan_is_the_number_of_trials_learn_makes(kwargs, n_envs):
    env = make_vec_env("ToyMDP-v0", n_envs=n_envs, seed=0)
    model = NDPG(env, seed=0, **kwargs)
    model.learn(600)
    assert model.n_trials == model.planned_trials == plan_trials(600, n_envs, horizon=20, **kwargs)


class EndsAfterFiveSteps(gym.Wrapper):
    """The Toy MDP (time limit 20) with every episode ended after 5 steps, as a fallen pole ends one."""

    def reset(self, **kwargs):
        self.steps = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        return observation, reward, terminated or self.steps >= 5, truncated, info


def test_trials_shorter_than_the_time_limit_are_planned_again():
    # The first plan assumes 20-step episodes: 30 trials in 600 steps. They last 5, so 120 are made, and
    # the trust region's and the exploration's T follow: their schedules stay at their fraction of the steps.
    env = make_vec_env(lambda: EndsAfterFiveSteps(gym.make("ToyMDP-v0")), n_envs=1, seed=0)
    model = NDPG(env, seed=0)
    assert model._planned_trials(600) == 30
    model.learn(600)
    assert model.n_trials == model.planned_trials == model.step_rule.total_trials == model.exploration.total_trials == 120


class StepSizes(KVWriter):
    """Keeps the ``train/step_size`` of every logger dump."""

    def __init__(self) -> None:
        self.values: list[float] = []

    def write(self, key_values, key_excluded, step=0) -> None:
        if "train/step_size" in key_values:
            self.values.append(key_values["train/step_size"])


def test_modified_step_on_four_envs_ends_at_a_eleventh():
    # α_t = A/(1 + 10t/T): the last trial t = T takes A/11 only if T counts trials over all envs.
    initial = 0.5
    env = make_vec_env("ToyMDP-v0", n_envs=4, seed=0)
    model = DPG(env, step_rule="modified", step_rule_kwargs={"initial": initial}, seed=0, log_interval=1)
    step_sizes = StepSizes()
    model.set_logger(Logger(folder=None, output_formats=[step_sizes]))
    model.learn(800)  # 10 trials of 4 parallel 20-step episodes
    schedule = model.step_rule.schedule
    assert model.n_trials == model.step_rule.t == schedule.horizon == 10
    assert schedule(model.step_rule.t, None) == pytest.approx(initial / 11)
    np.testing.assert_allclose(step_sizes.values, [initial / (1 + t) for t in range(1, 11)])


@pytest.mark.parametrize("env_id", list(PROTOCOLS))
def test_protocol_horizons_are_the_registered_time_limits(env_id):
    protocol = PROTOCOLS[env_id]
    assert protocol.horizon == gym.spec(env_id).max_episode_steps
    assert protocol.timesteps() == protocol.trials * protocol.horizon
    assert plan_trials(protocol.timesteps(n_envs=2), n_envs=2, horizon=protocol.horizon) == protocol.trials


def test_protocol_budgets_follow_the_trial_length():
    toy = PROTOCOLS["ToyMDP-v0"]
    assert (toy.trials, toy.seeds, toy.n_centres) == (200, 25, 20)
    assert toy.timesteps(n_episodes=2) == 200 * 40
    assert toy.timesteps(n_steps=10) == 200 * 10
    assert toy.timesteps(n_envs=4) == 200 * 80
    assert toy.timesteps(trials=5) == 100
    assert np.array_equal([PROTOCOLS[key].trials for key in ("GridWorldMDP-v0", "CartPoleMDP-v0")], [500, 1800])
