"""``behaviour_std="adaptive"``: σ as wide as the distance the critic sees to its maximum, never below the anneal."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.logger import configure

import sb3_dpg  # noqa: F401  (registers the MDPs)
from sb3_dpg import DPG, NDPG
from sb3_dpg.common.exploration import EXPLORATION_RULES, AdaptiveExploration, AnnealedExploration, make_exploration
from sb3_dpg.common.step_rules import ActionGeometry, DirectionEstimate


def estimate(mean: np.ndarray, gradient: np.ndarray, curvature: float | None) -> DirectionEstimate:
    """
    A critic's estimate on states with one feature each (``φ = 1``): ``∇_aQ(s) = w`` at every state and
    ``Q`` of curvature ``h`` along each action, so its maximiser is ``w/|h|`` away where ``h < 0``.
    """
    phi = np.ones((len(mean), 1))
    weights = np.asarray(gradient, dtype=float).reshape(-1)
    newton_step = weights / -curvature if curvature is not None and curvature < 0 else None
    return DirectionEstimate(weights, weights, ActionGeometry(phi, np.asarray(mean, dtype=float)), newton_step)


def planned(rule: AdaptiveExploration, trials: int = 100) -> AdaptiveExploration:
    rule.plan(trials, 20)
    return rule


def test_the_rule_is_registered_and_built_by_name() -> None:
    assert EXPLORATION_RULES["adaptive"] is AdaptiveExploration
    rule = make_exploration("adaptive", scale=0.25)
    assert isinstance(rule, AdaptiveExploration) and isinstance(rule, AnnealedExploration) and rule.scale == 0.25
    assert {"scale", "memory", "initial", "final"} <= set(AdaptiveExploration.search_space)


def test_sigma_follows_half_the_distance_to_the_critics_maximum() -> None:
    rule = planned(AdaptiveExploration(memory=1.0))
    # Q's maximum lies ∇_aQ/|h| = 0.3/1.5 = 0.2 from the mean, inside the box: σ = 0.5 * 0.2, at least the anneal's.
    rule.observe(estimate(np.zeros((4, 1)), [0.3], -1.5))
    assert rule.distance == pytest.approx(0.2, rel=1e-12)
    for _ in range(60):  # past the anneal's 50 trials: the anneal is at its final 0.1
        rule.end_trial()
    rule.observe(estimate(np.zeros((4, 1)), [0.6], -1.0))  # 0.6 away
    assert rule.std == pytest.approx(0.3, rel=1e-12)


def test_a_maximum_beyond_the_box_counts_only_the_way_inside_it() -> None:
    rule = planned(AdaptiveExploration(memory=1.0))
    # Half the states sit at the edge with the maximum beyond it: no way left there; the others 0.5 from the edge.
    mean = np.array([[1.0], [1.0], [0.5], [0.5]])
    rule.observe(estimate(mean, [2.0], -1.0))
    assert rule.distance == pytest.approx(math.sqrt(0.5 * 0.5**2), rel=1e-12)


@pytest.mark.parametrize("curvature", [0.5, None])
def test_without_a_concave_maximum_sigma_stays_at_its_widest(curvature: float | None) -> None:
    rule = planned(AdaptiveExploration(memory=1.0))
    for _ in range(80):
        rule.end_trial()
    rule.observe(estimate(np.zeros((3, 1)), [0.1], curvature))
    assert rule.std == rule.initial == 0.4


def test_the_distance_is_a_running_geometric_mean() -> None:
    rule = planned(AdaptiveExploration(memory=4.0))
    start = rule.log_distance
    rule.observe(estimate(np.zeros((2, 1)), [0.1], -1.0))
    assert rule.log_distance == pytest.approx(start + (math.log(0.1) - start) / 4, rel=1e-12)


def test_sigma_never_falls_below_the_anneal() -> None:
    rule, anneal = planned(AdaptiveExploration(memory=1.0)), planned(AnnealedExploration())
    for _ in range(100):
        rule.observe(estimate(np.zeros((2, 1)), [1e-9], -1.0))  # the critic puts the maximum where μ is
        assert rule.std == pytest.approx(anneal.std, rel=1e-12)
        assert rule.correlation == anneal.correlation  # the anneal's correlation schedule, too
        rule.end_trial()
        anneal.end_trial()
    assert rule.std == pytest.approx(0.1)


def test_a_non_finite_fit_leaves_the_distance() -> None:
    rule = planned(AdaptiveExploration())
    before = rule.log_distance
    rule.observe(estimate(np.zeros((2, 1)), [np.nan], -1.0))
    assert rule.log_distance == before


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"scale": 0.0}, "scale"),
        ({"memory": 0.5}, "memory"),
        ({"memory": math.inf}, "memory"),
        ({"initial": 0.0}, "initial"),
        ({"scale": "x"}, "scale"),
    ],
)
def test_bad_settings_fail_at_construction(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        AdaptiveExploration(**kwargs)


def test_the_critic_gets_the_curvature_feature_whatever_the_step_rule() -> None:
    model = DPG("ToyMDP-v0", step_rule="decay", behaviour_std="adaptive", seed=0)
    assert model.policy.critic_curvature
    assert not DPG("ToyMDP-v0", step_rule="decay", behaviour_std="anneal", seed=0).policy.critic_curvature


def test_in_learning_sigma_is_logged_saved_and_continued(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", behaviour_std="adaptive", seed=0, log_interval=1)
    model.set_logger(configure(str(tmp_path / "log"), ["csv"]))
    model.learn(400)
    import pandas as pd

    logged = pd.read_csv(tmp_path / "log" / "progress.csv")
    assert {"train/behaviour_std", "train/exploration_distance"} <= set(logged.columns)
    assert logged["train/behaviour_std"].iloc[-1] == pytest.approx(model.exploration.std, rel=1e-12)
    # The critic saw its maximum close after a few trials: the distance fell from its start.
    assert model.exploration.distance < 0.4 / 0.5
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model", env=gym.make("ToyMDP-v0"))
    assert loaded.exploration.log_distance == model.exploration.log_distance
    assert loaded.exploration.std == model.exploration.std and loaded.exploration.t == model.exploration.t
    loaded.learn(100, reset_num_timesteps=False)
    assert (
        loaded.exploration.t == model.exploration.t + 5 and loaded.exploration.log_distance != model.exploration.log_distance
    )
