"""The behaviour noise's correlation set from the task's time scale (``correlation_time``)."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.logger import configure

import sb3_dpg  # noqa: F401  (registers the MDPs)
from sb3_dpg import DPG, NDPG
from sb3_dpg.common.exploration import AnnealedExploration, ConstantExploration, make_exploration


@pytest.mark.parametrize(("horizon", "expected"), [(20, math.exp(-1.0)), (999, math.exp(-20 / 999)), (None, 0.0)])
def test_correlation_time_sets_rho_from_the_horizon(horizon: int | None, expected: float) -> None:
    rule = AnnealedExploration()
    assert rule.correlation_time == 0.05 and rule.correlation == 0.0  # nothing is known before the plan
    rule.plan(100, horizon)
    assert rule.correlation == pytest.approx(expected, rel=1e-12)


def test_an_explicit_correlation_replaces_the_default_correlation_time() -> None:
    rule = AnnealedExploration(correlation=0.0)
    rule.plan(100, 999)
    assert rule.correlation == 0.0 and rule.correlation_time is None
    rule = AnnealedExploration(correlation=0.9)
    rule.plan(100, 20)
    assert rule.correlation == 0.9


def test_a_float_behaviour_std_stays_white_noise() -> None:
    rule = make_exploration(0.4)
    rule.plan(100, 999)
    assert isinstance(rule, ConstantExploration) and rule.correlation == 0.0


def test_ndpg_defaults_take_the_horizon_of_the_env() -> None:
    toy = NDPG("ToyMDP-v0", seed=0).learn(40)  # a 20-step time limit
    assert toy.exploration.correlation == pytest.approx(math.exp(-1.0))
    car = DPG("MountainCarContinuous-v0", seed=0, policy_kwargs=dict(features_kwargs=dict(n_centres=3))).learn(10)
    assert car.exploration.correlation == pytest.approx(math.exp(-20 / 999))


def test_without_a_time_limit_the_trial_length_is_the_horizon() -> None:
    env = gym.make("ToyMDP-v0").unwrapped  # no TimeLimit, no spec horizon
    env.spec = None
    model = NDPG(env, n_steps=10, seed=0).learn(30)
    assert model.exploration.correlation == pytest.approx(math.exp(-1 / (0.05 * 10)))


def test_the_correlation_is_logged_and_saved(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", seed=0, log_interval=1)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(100)
    import pandas as pd

    logged = pd.read_csv(tmp_path / "progress.csv")["train/behaviour_correlation"].to_numpy()
    np.testing.assert_allclose(logged, math.exp(-1.0))
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model")
    assert loaded.exploration.correlation == model.exploration.correlation
    assert loaded.exploration.correlation_time == 0.05


def test_a_rule_pickled_before_correlation_time_existed_keeps_its_rho() -> None:
    rule = ConstantExploration(0.3, correlation=0.5)
    del rule.correlation_time  # what an older file holds
    restored = pickle.loads(pickle.dumps(rule))
    restored.plan(10, 999)
    assert restored.correlation_time is None and restored.correlation == 0.5


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"correlation_time": 0.0}, "correlation_time"),
        ({"correlation_time": "long"}, "correlation_time"),
        ({"correlation": 0.5, "correlation_time": 0.1}, "either correlation"),
    ],
)
def test_bad_correlation_settings_fail_at_construction(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        NDPG("ToyMDP-v0", behaviour_std="constant", behaviour_std_kwargs=kwargs)
