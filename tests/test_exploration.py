"""The behaviour noise's correlation set from the task's time scale (``correlation_time``) and annealed with σ."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback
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


class RecordCorrelation(BaseCallback):
    """Records the behaviour noise's ρ of every trial as it starts."""

    def __init__(self) -> None:
        super().__init__()
        self.correlations: list[float] = []

    def _on_rollout_start(self) -> None:
        self.correlations.append(self.model.exploration.correlation)

    def _on_step(self) -> bool:
        return True


def annealed_rho(trial: int, trials: int, horizon: int, correlation_time: float = 0.05, fraction: float = 0.5) -> float:
    """:return: ρ of trial ``trial`` (from 0) of ``trials`` under the default anneal (over the first half)"""
    progress = min(trial / (fraction * trials), 1.0)
    return 0.0 if progress == 1.0 else math.exp(-1.0 / (correlation_time * (1.0 - progress) * horizon))


def test_ndpg_defaults_take_the_horizon_of_the_env() -> None:
    # The default rule ("adaptive") anneals the anneal's correlation time, 5 % of the horizon.
    record = RecordCorrelation()
    NDPG("ToyMDP-v0", seed=0).learn(40, callback=record)  # a 20-step time limit, 2 trials
    assert record.correlations == pytest.approx([math.exp(-1.0), annealed_rho(1, 2, 20)], rel=1e-12)
    record = RecordCorrelation()
    DPG("MountainCarContinuous-v0", seed=0, policy_kwargs=dict(features_kwargs=dict(n_centres=3))).learn(10, callback=record)
    assert record.correlations == pytest.approx([math.exp(-20 / 999)], rel=1e-12)


def test_the_correlation_time_anneals_with_sigma_to_white_noise() -> None:
    record = RecordCorrelation()
    model = NDPG("ToyMDP-v0", behaviour_std="anneal", seed=0).learn(400, callback=record)  # 20 trials
    assert record.correlations == pytest.approx([annealed_rho(k, 20, 20) for k in range(20)], rel=1e-12)
    # Falling over the first half, white noise over the second.
    assert np.all(np.diff(record.correlations[:11]) < 0) and not any(record.correlations[10:])
    assert model.exploration.progress == 1.0 and model.exploration.correlation == 0.0


def test_without_annealing_the_correlation_time_stays() -> None:
    record = RecordCorrelation()
    NDPG("ToyMDP-v0", seed=0, behaviour_std="anneal", behaviour_std_kwargs=dict(anneal_correlation=False)).learn(
        200, callback=record
    )
    np.testing.assert_allclose(record.correlations, math.exp(-1.0), rtol=1e-12)
    with pytest.raises(ValueError, match="anneal_correlation"):
        AnnealedExploration(anneal_correlation="yes")  # type: ignore[arg-type]


def test_without_a_time_limit_the_trial_length_is_the_horizon() -> None:
    env = gym.make("ToyMDP-v0").unwrapped  # no TimeLimit, no spec horizon
    env.spec = None
    record = RecordCorrelation()
    NDPG(env, n_steps=10, behaviour_std="anneal", seed=0).learn(30, callback=record)
    assert record.correlations == pytest.approx([annealed_rho(k, 3, 10) for k in range(3)], rel=1e-12)


def test_the_correlation_is_logged_and_saved(tmp_path) -> None:
    # A correlation time other than the default, so that a loaded rule rebuilt from defaults would show.
    model = NDPG("ToyMDP-v0", behaviour_std="anneal", behaviour_std_kwargs={"correlation_time": 0.2}, seed=0, log_interval=1)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    record = RecordCorrelation()
    model.learn(100, callback=record)
    import pandas as pd

    logged = pd.read_csv(tmp_path / "progress.csv")["train/behaviour_correlation"].to_numpy()
    # Each row holds the ρ that the exploration rule has set for the trial after the update.
    np.testing.assert_allclose(logged, [*record.correlations[1:], 0.0], rtol=1e-12)
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model")
    assert loaded.exploration.correlation == model.exploration.correlation
    assert loaded.exploration.correlation_time == 0.2 and loaded.exploration.anneal_correlation
    assert loaded.exploration.t == model.exploration.t == 5 and loaded.exploration.total_trials == 5


def test_an_annealed_rule_pickled_before_anneal_correlation_existed_keeps_its_correlation_time() -> None:
    rule = AnnealedExploration()
    del rule.anneal_correlation, rule.horizon  # what an older file holds
    restored = pickle.loads(pickle.dumps(rule))
    restored.plan(10, 20)
    restored.end_trial()
    assert not restored.anneal_correlation and restored.correlation == pytest.approx(math.exp(-1.0), rel=1e-12)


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
