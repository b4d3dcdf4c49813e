"""The scale-free learning rule: trust-region step, bound projection, critic window and reward centring, exploration rules."""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure

import sb3_dpg  # noqa: F401  (registers the MDPs)
from sb3_dpg import ADPG, ANDPG, DPG, NDPG, SPG
from sb3_dpg.common.buffers import TrialBuffer
from sb3_dpg.common.exploration import (
    EXPLORATION_RULES,
    AnnealedExploration,
    ConstantExploration,
    Exploration,
    make_exploration,
    register_exploration,
)
from sb3_dpg.common.lstd import LSTDQCritic
from sb3_dpg.common.step_rules import ActionGeometry, DirectionEstimate, TrustRegionStep, make_step_rule
from sb3_dpg_envs.lqr import gain_of, optimal_gain, relative_gain_error
from sb3_dpg_envs.wrappers import scale_reward, widen_action_box

#: The control benchmark's LQR features: linear without a bias, a quadratic baseline without linear terms.
LQR_FEATURES = dict(
    features="linear",
    features_kwargs=dict(bias=False),
    value_features="quadratic",
    value_features_kwargs=dict(linear_terms=False),
)

# ------------------------------------------------------------------------------------------ scale


@pytest.mark.parametrize("factor", [0.01, 100.0])
def test_reward_scale_does_not_change_what_ndpg_learns(factor: float) -> None:
    # LSTD-Q is linear in the rewards and the trust-region step is normalised: θ is the same up to rounding.
    plain = NDPG("ToyMDP-v0", seed=0).learn(1000)
    scaled = NDPG(scale_reward(gym.make("ToyMDP-v0"), factor), seed=0).learn(1000)
    # Rounding differences, amplified over 50 trials (a step the Newton length or the radius sets can
    # change sides at rounding level, and with it the averaging's count).
    np.testing.assert_allclose(scaled.policy.theta, plain.policy.theta, rtol=2e-3, atol=1e-5)


def test_a_wider_action_box_does_not_change_what_ndpg_learns() -> None:
    plain = NDPG("ToyMDP-v0", seed=0).learn(1000)
    wide = NDPG(widen_action_box(gym.make("ToyMDP-v0"), 10.0), seed=0).learn(1000)
    np.testing.assert_allclose(wide.policy.theta, plain.policy.theta, rtol=2e-3, atol=1e-5)  # as above


def test_the_thesis_decay_rule_is_not_scale_free() -> None:
    # The contrast the trust region removes: a/(t+b) steps scale with the rewards.
    plain = NDPG("ToyMDP-v0", seed=0, **NDPG.thesis_settings).learn(400)
    scaled = NDPG(scale_reward(gym.make("ToyMDP-v0"), 100.0), seed=0, **NDPG.thesis_settings).learn(400)
    assert np.linalg.norm(scaled.policy.theta) > 10 * np.linalg.norm(plain.policy.theta)


# ------------------------------------------------------------------------------------------ the step


def _estimate(phi: np.ndarray, mean: np.ndarray, direction: np.ndarray, curvature: float | None = None) -> DirectionEstimate:
    """The natural direction ``w`` of a critic whose ``Q`` has curvature ``h`` along each action (Newton step ``w/|h|``)."""
    newton_step = direction / -curvature if curvature is not None and curvature < 0 else None
    return DirectionEstimate(direction, direction, ActionGeometry(phi, mean), newton_step)


def test_trust_region_step_moves_the_mean_action_by_the_radius() -> None:
    rng = np.random.default_rng(0)
    phi, direction = rng.random((50, 6)), rng.standard_normal(6) * 1e3  # any scale of d
    rule = TrustRegionStep(radius=0.1, newton=None, action_bound=None, warmup_trials=None)
    update = rule.step(np.zeros(6), lambda theta: _estimate(phi, np.zeros((50, 1)), direction))
    assert ActionGeometry(phi, np.zeros((50, 1))).rms_change(update.delta) == pytest.approx(0.1)
    np.testing.assert_allclose(update.delta / np.linalg.norm(update.delta), direction / np.linalg.norm(direction))


def test_newton_length_shrinks_the_step_where_the_critic_is_concave() -> None:
    rng = np.random.default_rng(1)
    phi, direction = rng.random((50, 4)), rng.standard_normal(4)
    geometry = ActionGeometry(phi, np.zeros((50, 1)))
    newton_change = geometry.rms_change(direction) / 1e3  # ‖∇_aQ‖/|h| with h = -1000: the maximiser is close
    rule = TrustRegionStep(radius=0.1, newton=0.5, action_bound=None, warmup_trials=None)
    update = rule.step(np.zeros(4), lambda theta: _estimate(phi, np.zeros((50, 1)), direction, curvature=-1e3))
    assert geometry.rms_change(update.delta) == pytest.approx(0.5 * newton_change)
    # A convex or missing curvature estimate leaves the radius.
    convex = TrustRegionStep(radius=0.1, newton=0.5, action_bound=None, warmup_trials=None)
    update = convex.step(np.zeros(4), lambda theta: _estimate(phi, np.zeros((50, 1)), direction, curvature=5.0))
    assert geometry.rms_change(update.delta) == pytest.approx(0.1)


def test_the_radius_warms_up_over_the_first_trials() -> None:
    rng = np.random.default_rng(0)
    phi, direction = rng.random((50, 6)), rng.standard_normal(6)
    geometry = ActionGeometry(phi, np.zeros((50, 1)))
    rule = TrustRegionStep(radius=0.1, newton=None, action_bound=None, warmup_trials=4, decay_trials=None)
    changes = [
        geometry.rms_change(rule.step(np.zeros(6), lambda theta: _estimate(phi, np.zeros((50, 1)), direction)).delta)
        for _ in range(6)
    ]
    np.testing.assert_allclose(changes, [0.025, 0.05, 0.075, 0.1, 0.1, 0.1])


def test_the_default_radius_warms_up_then_decays() -> None:
    rule = TrustRegionStep()
    radii = []
    for t in (1, 5, 10, 60):
        rule.t = t
        radii.append(rule.current_radius())
    expected = [0.01, 0.05 / np.sqrt(1 + 4 / 50), 0.1 / np.sqrt(1 + 9 / 50), 0.1 / np.sqrt(1 + 59 / 50)]
    np.testing.assert_allclose(radii, expected)


def test_averaging_makes_the_final_parameters_the_mean_of_the_iterates() -> None:
    # A critic whose maximiser is θ̂_t = 1 + noise: the Newton steps make θ an exponential average of the
    # last few θ̂ (weights η(1-η)^k), and the mean of those iterates since p₀T is close to the mean of the θ̂.
    rng = np.random.default_rng(4)
    phi = np.ones((20, 1))
    maximisers = 1.0 + rng.standard_normal(200)
    rule = TrustRegionStep(
        radius=10.0, newton=0.5, action_bound=None, warmup_trials=None, averaging_start=0.5, reversal_decay=None
    )
    rule.plan(200)
    rule.begin_average()
    theta = np.zeros(1)

    def estimate(theta: np.ndarray, target: float) -> DirectionEstimate:
        # Q = -½(a - target)²: ∇_aQ = target - μ, curvature -1, so the Newton step is η (target - θ).
        direction = np.array([target - theta[0]])
        return _estimate(phi, np.full((20, 1), theta[0]), direction, curvature=-1.0)

    iterates = []
    for target in maximisers:
        theta = theta + rule.step(theta, lambda theta, target=target: estimate(theta, target)).delta
        rule.observe_iterate(theta)
        iterates.append(theta[0])
    assert rule.averaged_iterates == 100
    assert rule.iterate_mean is not None and rule.iterate_mean[0] == pytest.approx(np.mean(iterates[100:]), rel=1e-12)
    # Within a quarter of the standard error of that mean (0.1): the first averaged iterates still weigh older θ̂.
    assert abs(rule.iterate_mean[0] - maximisers[100:].mean()) < 0.025
    # The last iterate is an exponential average of the last few θ̂, so it keeps their noise.
    recent = maximisers[::-1][:40]
    assert theta[0] == pytest.approx(np.sum(0.5 * 0.5 ** np.arange(40) * recent), abs=1e-9)
    assert abs(theta[0] - maximisers[100:].mean()) > 5 * abs(rule.iterate_mean[0] - maximisers[100:].mean())
    rule.begin_average()
    assert rule.iterate_mean is None and rule.averaged_iterates == 0


def test_without_averaging_no_iterate_is_kept() -> None:
    phi = np.ones((20, 1))
    rule = TrustRegionStep(radius=0.1, action_bound=None, warmup_trials=None, averaging_start=None)
    rule.plan(10)
    for _ in range(10):
        rule.step(np.zeros(1), lambda theta: _estimate(phi, np.zeros((20, 1)), np.array([1.0])))
        rule.observe_iterate(np.ones(1))
    assert rule.iterate_mean is None and "averaged_iterates" not in rule.diagnostics()


def test_learn_leaves_the_mean_of_the_averaged_iterates_in_the_policy() -> None:
    model = NDPG("ToyMDP-v0", seed=0)
    iterates: list[tuple[int, np.ndarray]] = []
    train = model.train

    def train_and_record() -> None:
        train()
        iterates.append((model.n_trials, model.policy.theta.copy()))

    model.train = train_and_record  # type: ignore[method-assign]
    model.learn(400)  # 20 trials of one Toy episode: the averaging phase is trials 11-20
    averaged = [theta for trial, theta in iterates if trial > 10]
    assert len(iterates) == 20 and model.step_rule.averaged_iterates == len(averaged) == 10
    np.testing.assert_allclose(model.policy.theta, np.mean(averaged, axis=0), rtol=1e-12, atol=1e-12)
    assert not np.allclose(model.policy.theta, iterates[-1][1])
    assert model.step_rule.diagnostics()["averaged_iterates"] == 10  # logged as train/averaged_iterates


def test_a_callback_that_stops_learn_keeps_the_iterate_it_judged() -> None:
    model = NDPG("ToyMDP-v0", seed=0)
    judged: list[np.ndarray] = []

    class StopInTheAveragingPhase(BaseCallback):
        def _on_step(self) -> bool:
            if self.model.n_trials == 15:
                judged.append(self.model.policy.theta.copy())
                return False
            return True

    model.learn(400, callback=StopInTheAveragingPhase())
    assert model.step_rule.averaged_iterates > 0
    np.testing.assert_array_equal(model.policy.theta, judged[0])


def test_the_thesis_step_rules_do_not_average() -> None:
    model = DPG("ToyMDP-v0", seed=0, **DPG.thesis_settings)
    model.learn(400)
    assert model.step_rule.iterate_mean is None and model.step_rule.averaged_iterates == 0


def _radius_limited_steps(rule: TrustRegionStep, directions: list[float]) -> list[float]:
    """:return: the radius of each step of ``rule`` along the given one-feature directions (the maximiser far away)"""
    phi, radii = np.ones((20, 1)), []
    for direction in directions:
        rule.step(np.zeros(1), lambda theta, d=direction: _estimate(phi, np.zeros((20, 1)), np.array([d])))
        radii.append(rule.last_radius)
    return radii


def test_kestens_rule_shrinks_the_radius_where_the_directions_reverse_in_the_averaging_phase() -> None:
    kwargs = dict(radius=0.1, newton=None, action_bound=None, warmup_trials=None, decay_trials=None, reversal_lag=2)
    # Directions that alternate in pairs, +,+,-,-,...: each opposes the one two trials back.
    noisy = TrustRegionStep(reversal_decay=5.0, averaging_start=0.5, **kwargs)
    noisy.plan(20)
    radii = _radius_limited_steps(noisy, [1.0, 1.0, -1.0, -1.0] * 5)
    # Trials 1-10 are before the averaging: no reversal counts, the radius stays.
    assert radii[:10] == [0.1] * 10 and noisy.reversals == 10
    np.testing.assert_allclose(radii[10:], [0.1 / (1 + k / 5.0) for k in range(1, 11)])
    # A direction that keeps its sign never reverses: the radius stays where the policy climbs.
    climbing = TrustRegionStep(reversal_decay=5.0, averaging_start=0.0, **kwargs)
    climbing.plan(20)
    assert _radius_limited_steps(climbing, [1.0, 2.0, 0.5, 3.0] * 5) == [0.1] * 20 and climbing.reversals == 0
    # reversal_decay=None is the rule without it.
    off = TrustRegionStep(reversal_decay=None, averaging_start=0.0, **kwargs)
    off.plan(20)
    assert _radius_limited_steps(off, [1.0, 1.0, -1.0, -1.0] * 5) == [0.1] * 20
    assert "direction_reversals" in noisy.diagnostics() and "direction_reversals" not in off.diagnostics()


def test_kestens_count_is_saved_with_the_rule_and_older_rules_load_without_it() -> None:
    rule = TrustRegionStep(newton=None, action_bound=None, warmup_trials=None, averaging_start=0.0, reversal_lag=1)
    rule.plan(10)
    _radius_limited_steps(rule, [1.0, -1.0, 1.0])
    copied = pickle.loads(pickle.dumps(rule))
    assert copied.reversals == rule.reversals == 2
    np.testing.assert_array_equal(copied.recent_directions[0], rule.recent_directions[0])
    # A rule pickled before the reversals existed has no such state: it loads without Kesten's rule.
    state = {
        k: v for k, v in rule.__dict__.items() if k not in ("reversal_decay", "reversal_lag", "reversals", "recent_directions")
    }
    legacy = TrustRegionStep.__new__(TrustRegionStep)
    legacy.__setstate__(state)
    assert legacy.reversal_decay is None and legacy.reversals == 0 and len(legacy.recent_directions) == 0
    assert legacy.current_radius() == pytest.approx(rule.radius / np.sqrt(1 + (rule.t - 1) / rule.decay_trials))


def test_a_rule_saved_before_the_mean_of_the_iterates_loads_and_averages() -> None:
    rule = TrustRegionStep(action_bound=None, warmup_trials=None)
    rule.plan(4)
    state = {k: v for k, v in rule.__dict__.items() if k not in ("iterate_mean", "averaged_iterates")}
    state["averaged_trials"] = 3  # the counter of the Newton fraction's 1/k decay it replaced
    legacy = TrustRegionStep.__new__(TrustRegionStep)
    legacy.__setstate__(state)
    assert legacy.iterate_mean is None and legacy.averaged_iterates == 0
    legacy.begin_average()
    legacy.t = 3  # in the averaging phase of 4 planned trials
    legacy.observe_iterate(np.ones(2))
    legacy.observe_iterate(3 * np.ones(2))
    np.testing.assert_array_equal(legacy.iterate_mean, 2 * np.ones(2))
    assert "iterate_mean" not in TrustRegionStep.__dict__ and TrustRegionStep.iterate_mean is None  # no shared state


def test_the_averaging_starts_early_once_the_exploration_holds_its_std() -> None:
    rule = TrustRegionStep()
    rule.plan(10)
    rule.t = 4  # past 0.3 of the run, before 0.5
    assert rule.current_averaging_start == 0.5 and not rule.in_averaging_phase()
    rule.observe_held_exploration()
    assert rule.held_since == 4 and rule.current_averaging_start == 0.3 and rule.in_averaging_phase()
    rule.t = 3  # the phase starts after the share, as it does at 0.5
    assert not rule.in_averaging_phase()
    # The earlier of the two shares; with either off the rule keeps averaging_start.
    for kwargs, start in (
        (dict(averaging_start=0.2), 0.2),
        (dict(early_averaging_start=None), 0.5),
        (dict(averaging_start=None), None),
    ):
        other = TrustRegionStep(**kwargs)
        other.observe_held_exploration()
        assert other.current_averaging_start == start
    # Saved before the early start existed: the rule loads with averaging_start alone.
    state = {k: v for k, v in rule.__dict__.items() if k not in ("early_averaging_start", "held_since")}
    legacy = TrustRegionStep.__new__(TrustRegionStep)
    legacy.__setstate__(state)
    assert legacy.early_averaging_start is None and legacy.held_since is None
    legacy.observe_held_exploration()
    assert legacy.current_averaging_start == 0.5
    copied = pickle.loads(pickle.dumps(rule))
    assert copied.held_since == 4 and copied.current_averaging_start == 0.3


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(warmup_trials=0), "warmup_trials"),
        (dict(averaging_start=1.0), "averaging_start"),
        (dict(early_averaging_start=1.0), "early_averaging_start"),
        (dict(early_averaging_start=True), "early_averaging_start"),
        (dict(reversal_decay=0.0), "reversal_decay"),
        (dict(reversal_lag=0), "reversal_lag"),
    ],
)
def test_bad_trust_region_schedules_are_rejected(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TrustRegionStep(**kwargs)


def test_a_mean_outside_the_box_is_pulled_back_instead_of_freezing() -> None:
    rng = np.random.default_rng(2)
    phi = rng.random((40, 5)) + 0.5
    mean = np.full((40, 1), 3.0)  # far outside [-1, 1]: every behaviour action would be clipped
    rule = TrustRegionStep(radius=0.1, newton=None)
    update = rule.step(np.zeros(5), lambda theta: _estimate(phi, mean, np.full(5, 1e-3)))
    new_mean = mean + ActionGeometry(phi, mean).action_change(update.delta)
    # Pulled from 3 to the edge, as far as five features can fit it on forty states.
    assert np.mean(np.abs(new_mean)) < 1.2 and np.max(np.abs(new_mean)) < 2.0 and rule.projected == 1


def test_no_step_along_a_direction_that_does_not_move_the_actions() -> None:
    phi = np.ones((10, 3))
    rule = TrustRegionStep()
    update = rule.step(np.zeros(3), lambda theta: _estimate(phi, np.zeros((10, 1)), np.zeros(3)))
    assert not update.delta.any() and rule.guard_events == 1


def test_ndpg_does_not_freeze_with_theta_thrown_out_of_the_box() -> None:
    model = NDPG("ToyMDP-v0", seed=0)
    model.policy.theta[:] = 20.0  # μ = 20·Σφ: far beyond the box everywhere
    model.learn(400)
    phi = model.policy.feature_map(np.linspace(-3.5, 3.5, 50)[:, None])
    assert np.median(np.abs(model.policy.mean_actions(phi))) < 2.0


# ------------------------------------------------------------------------------------------ the critic


def _system_with_a_constant(seed: int) -> tuple[np.ndarray, ...]:
    """A batch without terminal states whose last baseline feature is the constant 1."""
    rng = np.random.default_rng(seed)
    compatible, value = rng.standard_normal((60, 3)), np.concatenate([rng.random((60, 2)), np.ones((60, 1))], axis=1)
    next_value = np.concatenate([rng.random((60, 2)), np.ones((60, 1))], axis=1)
    return compatible, value, next_value, rng.standard_normal(60)


def test_reward_centring_leaves_the_compatible_weights_unchanged_without_a_ridge() -> None:
    compatible, value, next_value, rewards = _system_with_a_constant(3)
    rewards = rewards + 50
    plain = LSTDQCritic(3, 3, gamma=0.9, ridge=0.0).fit(compatible, value, next_value, rewards)
    centred = LSTDQCritic(3, 3, gamma=0.9, ridge=0.0, reward_centering=True).fit(compatible, value, next_value, rewards)
    np.testing.assert_allclose(centred.compatible_weights, plain.compatible_weights, rtol=1e-8, atol=1e-10)
    assert abs(centred.value_weights[-1]) < abs(plain.value_weights[-1]) / 10  # the constant r̄/(1-γ) is gone


def test_a_free_intercept_makes_the_fit_invariant_to_a_shift_of_the_rewards() -> None:
    # Ridge regression leaves its intercept unpenalised: then a shift c of every reward moves the constant's
    # weight alone, by c/(1-γ). Shrunk with the rest, the constant holds less than that, and w takes up the rest.
    compatible, value, next_value, rewards = _system_with_a_constant(6)
    fits = {}
    for intercept in (None, 5):
        for shift in (0.0, 50.0):
            critic = LSTDQCritic(3, 3, gamma=0.9, ridge=0.03, intercept=intercept)
            fits[intercept, shift] = critic.fit(compatible, value, next_value, rewards + shift)
    free, shifted = fits[5, 0.0], fits[5, 50.0]
    np.testing.assert_allclose(shifted.compatible_weights, free.compatible_weights, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(shifted.value_weights[:2], free.value_weights[:2], rtol=1e-8, atol=1e-10)
    assert shifted.value_weights[-1] - free.value_weights[-1] == pytest.approx(50.0 / (1.0 - 0.9), rel=1e-8)
    shrunk, shrunk_shifted = fits[None, 0.0], fits[None, 50.0]
    assert np.max(np.abs(shrunk_shifted.compatible_weights - shrunk.compatible_weights)) > 1e-3


def test_the_intercept_is_shrunk_while_undiscounted() -> None:
    # With γ = 1 and no terminal state TD does not determine the constant (its column of A is zero).
    compatible, value, next_value, rewards = _system_with_a_constant(7)
    free = LSTDQCritic(3, 3, gamma=1.0, ridge=0.03, intercept=5).fit(compatible, value, next_value, rewards)
    shrunk = LSTDQCritic(3, 3, gamma=1.0, ridge=0.03).fit(compatible, value, next_value, rewards)
    assert not free.fallback
    np.testing.assert_array_equal(free.compatible_weights, shrunk.compatible_weights)


def test_the_intercept_must_index_a_baseline_feature() -> None:
    with pytest.raises(ValueError, match="intercept must index a baseline feature"):
        LSTDQCritic(3, 3, gamma=0.9, intercept=2)


def test_the_shared_defaults_leave_the_baselines_constant_out_of_the_ridge() -> None:
    model = NDPG("ToyMDP-v0", seed=0)
    policy = model.policy
    action_features = policy.n_params + policy.n_curvature_features
    assert policy.critic.intercept == action_features + policy.value_map.constant_index
    observations = np.linspace(-3.0, 3.0, 7)[:, None]
    assert np.all(policy.value_map(observations)[:, policy.value_map.constant_index] == 1.0)
    # The thesis's critic, and the adaptive classes', shrink every weight; a baseline without a constant has none to free.
    assert NDPG("ToyMDP-v0", seed=0, **NDPG.thesis_settings).policy.critic.intercept is None
    assert ADPG("ToyMDP-v0", seed=0).policy.critic.intercept is None
    no_constant = dict(features="linear", value_features="quadratic", value_features_kwargs=dict(bias=False))
    assert NDPG("LQR1D-v0", seed=0, policy_kwargs=no_constant).policy.critic.intercept is None


def test_a_callable_baseline_that_names_its_constant_leaves_it_out_of_the_ridge() -> None:
    # The LQR of issue 10 as a user writes it: linear policy features, the baseline [s², 1] as a function.
    def squares_and_one(observations: np.ndarray) -> np.ndarray:
        return np.concatenate([observations**2, np.ones((len(observations), 1))], axis=1)

    def model(**value_features_kwargs: Any) -> NDPG:
        policy_kwargs = dict(
            features="linear",
            features_kwargs=dict(bias=False),
            value_features=squares_and_one,
            value_features_kwargs=dict(n_features=2, **value_features_kwargs),
        )
        return NDPG("LQR1D-v0", seed=0, policy_kwargs=policy_kwargs)

    named = model(constant_index=1).policy
    assert named.critic.intercept == named.n_params + named.n_curvature_features + 1
    assert model().policy.critic.intercept is None


def _held_at_the_optimum(seed: int, critic_ridge_intercept: bool) -> float:
    """:return: the largest |t| of the mean compatible weights of NDPG's fits on ``LQR4D-v0`` held at ``K*`` (true w = 0)"""

    class HeldAtTheOptimum(NDPG):
        def train(self) -> None:
            self.policy.theta[:] = target
            super().train()
            weights.append(self._pending_diagnostics[1].compatible_weights[: self.policy.n_params].copy())
            self.policy.theta[:] = target

    env = gym.make("LQR4D-v0")
    lqr_features = dict(features="linear", features_kwargs=dict(bias=False), value_features="quadratic")
    model = HeldAtTheOptimum(
        env,
        seed=seed,
        behaviour_std=0.4,
        critic_gamma_start=None,
        critic_ridge_intercept=critic_ridge_intercept,
        policy_kwargs={**lqr_features, "value_features_kwargs": dict(linear_terms=False)},
    )
    target = (-optimal_gain(env.unwrapped, model.gamma).gain / model.policy.action_half_width[:, None]).ravel()
    weights: list[np.ndarray] = []
    model.learn(210 * 50)
    disjoint = np.array(weights[10::10])  # fits on disjoint windows of 10 trials
    return float(np.max(np.abs(disjoint.mean(axis=0) / (disjoint.std(axis=0, ddof=1) / np.sqrt(len(disjoint))))))


def test_a_shrunk_constant_biases_the_compatible_weights_at_the_lqr_optimum() -> None:
    # On an LQR the critic's features represent Q exactly, so at the Riccati gain the true w is 0. With the
    # constant in the ridge, the mean w of 20 disjoint windows sits more than 4 standard errors off 0; free, it does not.
    assert _held_at_the_optimum(0, critic_ridge_intercept=False) < 3.0
    assert _held_at_the_optimum(0, critic_ridge_intercept=True) > 4.0


def _terminating_system(seed: int) -> tuple[np.ndarray, ...]:
    """A batch with a constant baseline feature whose every fifth transition ends in a terminal state."""
    compatible, value, next_value, rewards = _system_with_a_constant(seed)
    rewards = rewards + 50
    terminal = np.arange(60) % 5 == 4
    next_value[terminal] = 0.0
    return compatible, value, next_value, rewards, terminal


def test_reward_centring_with_terminal_states_only_shifts_the_values() -> None:
    # A terminal state is absorbing at reward 0, worth -r̄/(1-γ) in centred units: the centred fit is the
    # plain one shifted by that constant, so w is unchanged. Centring the rewards alone changes w.
    compatible, value, next_value, rewards, terminal = _terminating_system(4)
    plain = LSTDQCritic(3, 3, gamma=0.9, ridge=0.0).fit(compatible, value, next_value, rewards)
    critic = LSTDQCritic(3, 3, gamma=0.9, ridge=0.0, reward_centering=True)
    centred = critic.fit(compatible, value, next_value, rewards, terminal=terminal)
    np.testing.assert_allclose(centred.compatible_weights, plain.compatible_weights, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(centred.value_weights[:2], plain.value_weights[:2], rtol=1e-8, atol=1e-10)
    shift = critic.mean_reward / (1.0 - 0.9)
    assert centred.value_weights[-1] == pytest.approx(plain.value_weights[-1] - shift, rel=1e-8)
    rewards_only = LSTDQCritic(3, 3, gamma=0.9, ridge=0.0, reward_centering=True).fit(compatible, value, next_value, rewards)
    assert np.max(np.abs(rewards_only.compatible_weights - plain.compatible_weights)) > 0.1


def test_undiscounted_reward_centring_with_terminal_states_fits_the_raw_rewards() -> None:
    compatible, value, next_value, rewards, terminal = _terminating_system(5)
    plain = LSTDQCritic(3, 3, gamma=1.0, ridge=1e-3).fit(compatible, value, next_value, rewards)
    critic = LSTDQCritic(3, 3, gamma=1.0, ridge=1e-3, reward_centering=True)
    with pytest.warns(RuntimeWarning, match="gamma=1 and terminal states"):
        centred = critic.fit(compatible, value, next_value, rewards, terminal=terminal)
    np.testing.assert_allclose(centred.compatible_weights, plain.compatible_weights, rtol=1e-10)
    np.testing.assert_allclose(centred.value_weights, plain.value_weights, rtol=1e-10)


def test_the_trial_batch_marks_terminal_states_and_not_time_limit_cut_offs() -> None:
    buffer = TrialBuffer(lambda observations: np.asarray(observations, dtype=np.float64))
    buffer.reset(np.zeros((2, 1)), np.zeros((2, 1)))
    zeros = np.zeros((2, 1))
    for t in range(3):
        buffer.add(np.full((2, 1), t + 1.0), np.full((2, 1), t + 1.0), zeros, zeros, zeros, np.zeros(2))
        if t == 1:  # env 0 falls (a true terminal state), env 1 reaches its time limit
            infos = [{}, {"TimeLimit.truncated": True, "terminal_observation": np.full(1, 9.0)}]
            buffer.end_episodes(np.array([True, True]), infos)
    batch = buffer.batch(lambda observations, phi: np.concatenate([phi, np.ones((len(phi), 1))], axis=1))
    np.testing.assert_array_equal(batch.terminal, [False, False, True, False, False, False])
    np.testing.assert_array_equal(batch.terminal, ~batch.next_psi.any(axis=1))


def test_the_critic_window_refits_the_kept_trials_and_is_saved(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", seed=0, critic_window=3).learn(200)
    assert len(model._critic_batches) == 3
    model.save(tmp_path / "model")

    def continued(keep_window: bool) -> np.ndarray:
        loaded = NDPG.load(tmp_path / "model", env=gym.make("ToyMDP-v0"))
        assert len(loaded._critic_batches) == 3
        if not keep_window:
            loaded._critic_batches.clear()
        loaded.set_random_seed(1)
        return loaded.learn(100, reset_num_timesteps=False).policy.theta

    np.testing.assert_array_equal(continued(True), continued(True))
    assert not np.array_equal(continued(True), continued(False))  # the saved window is what the critic refits


def _read_before_each_train(model: NDPG, read) -> list:
    """:return: the list that ``read()`` is appended to before each of ``model``'s actor updates"""
    values = []
    train = model.train

    def recording_train() -> None:
        values.append(read())
        train()

    model.train = recording_train  # type: ignore[method-assign]
    return values


def test_the_critic_horizon_grows_from_its_start_to_gamma_and_is_logged(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", seed=0, gamma=0.99, critic_gamma_start=0.95, critic_gamma_fraction=0.5)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    discounts = []
    train = model.train

    def recording_train() -> None:
        discounts.append(model.critic_gamma)
        train()
        assert model.policy.critic.gamma == discounts[-1]  # the critic fitted with it

    model.train = recording_train  # type: ignore[method-assign]
    model.learn(40 * 20, log_interval=1)  # 40 trials: the horizon grows over the first 20
    horizons = 1.0 / (1.0 - np.array(discounts))
    np.testing.assert_allclose(horizons[:21], np.linspace(20.0, 100.0, 21))
    np.testing.assert_allclose(discounts[20:], 0.99)
    logged = np.genfromtxt(tmp_path / "progress.csv", delimiter=",", names=True)["traincritic_gamma"]
    np.testing.assert_allclose(logged, discounts)


def test_without_a_start_the_critic_discounts_with_gamma() -> None:
    model = NDPG("ToyMDP-v0", seed=0, critic_gamma_start=None).learn(100)
    assert model.critic_gamma == model.policy.critic.gamma == model.gamma
    # A start at or above gamma has nothing to anneal.
    assert NDPG("ToyMDP-v0", seed=0, gamma=0.9, critic_gamma_start=0.95).learn(40).policy.critic.gamma == 0.9
    # Undiscounted: γ₀ for the first fit, then the infinite horizon.
    undiscounted = NDPG("ToyMDP-v0", seed=0, gamma=1.0, critic_gamma_start=0.95)
    discounts = _read_before_each_train(undiscounted, lambda: undiscounted.critic_gamma)
    undiscounted.learn(200)
    assert discounts == [0.95] + [1.0] * 9


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [(dict(critic_gamma_start=1.0), "critic_gamma_start"), (dict(critic_gamma_fraction=0.0), "critic_gamma_fraction")],
)
def test_bad_critic_discount_schedules_are_rejected(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        NDPG("ToyMDP-v0", **kwargs)


def test_the_critic_discount_schedule_continues_after_loading(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", seed=0).learn(200)
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model", env=gym.make("ToyMDP-v0"))
    assert (loaded.critic_gamma_start, loaded.planned_trials, loaded.critic_gamma) == (0.95, 10, model.critic_gamma)
    assert loaded.step_rule.warmup_trials == 10 and loaded.step_rule.total_trials == 10


def _key_matrix_critic(growth: float, inactive_feature: bool = False) -> LSTDQCritic:
    """A critic fitted on a chain whose baseline features grow by ``growth`` a step: ψ(s') = growth · ψ(s)."""
    rng = np.random.default_rng(0)
    psi = rng.uniform(0.5, 1.5, (200, 3))
    if inactive_feature:
        psi[:, 2] = 0.0
    critic = LSTDQCritic(2, 3, gamma=0.99, ridge=1e-6, forgetting=0.0)
    critic.fit(rng.standard_normal((200, 2)), psi, growth * psi, -np.sum(psi**2, axis=1), None)
    return critic


def test_the_key_matrix_says_when_the_discounted_value_diverges() -> None:
    # γ · growth > 1: Σ γᵗ r_t grows without bound, and TD's fixed point at this γ is unstable.
    assert _key_matrix_critic(growth=1.05).value_diverges()
    assert not _key_matrix_critic(growth=0.9).value_diverges()
    # A feature that is never active gives a zero eigenvalue, which is not divergence.
    assert not _key_matrix_critic(growth=0.9, inactive_feature=True).value_diverges()


def _horizon_trace(**kwargs) -> tuple[NDPG, list[float], list[float]]:
    """:return: NDPG on LQR2D-v0 seed 2 after 15k steps, and its critic's discount and horizon factor per trial"""
    model = NDPG("LQR2D-v0", seed=2, policy_kwargs=LQR_FEATURES, **kwargs)
    readings = _read_before_each_train(model, lambda: (model.critic_gamma, model.critic_horizon_scale))
    model.learn(15_000)
    return model, [gamma for gamma, _ in readings], [scale for _, scale in readings]


def test_the_critics_horizon_is_halved_while_the_value_diverges_and_grows_back() -> None:
    # LQR2D-v0, seed 2: the first fit points the wrong way and the first steps make the closed loop unstable.
    from sb3_dpg_envs.lqr import gain_of, optimal_gain, relative_gain_error

    model, discounts, scales = _horizon_trace()
    # While the closed loop is unstable (the first ~20 trials), the horizon falls below the schedule's 20 steps...
    assert min(discounts) < 0.9 and 0 < sum(scale < 1.0 for scale in scales[:30]) == sum(scale < 1.0 for scale in scales)
    # ...and once the policy stabilises it follows the schedule again.
    assert scales[-1] == 1.0 and model.critic_gamma == 0.99
    error = relative_gain_error(gain_of(model), optimal_gain(gym.make("LQR2D-v0").unwrapped, 0.99).gain)
    assert error < 0.02  # without the guard the run stays near its start gain: 108 %


def test_without_the_horizon_schedule_there_is_no_guard() -> None:
    _, discounts, scales = _horizon_trace(critic_gamma_start=None)
    assert set(scales) == {1.0} and set(discounts) == {0.99}


def test_a_first_discount_at_or_above_gamma_has_no_effect_and_no_guard() -> None:
    _, discounts, scales = _horizon_trace(critic_gamma_start=0.995)
    assert set(scales) == {1.0} and set(discounts) == {0.99}


def test_the_horizon_factor_is_saved_with_the_model(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", seed=0).learn(100)
    model.critic_horizon_scale = 0.25
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model", env=gym.make("ToyMDP-v0"))
    assert loaded.critic_horizon_scale == 0.25 and loaded.critic_gamma == model.critic_gamma < model._scheduled_critic_gamma()


def test_a_window_with_forgetting_is_refused_with_the_way_out() -> None:
    with pytest.raises(ValueError, match=r"critic_window=1.*critic_forgetting=0"):
        NDPG("ToyMDP-v0", critic_window=5, critic_forgetting=0.9)
    with pytest.raises(ValueError, match="critic_window"):
        NDPG("ToyMDP-v0", critic_window=0)


class _LastFit(NDPG):
    """NDPG that keeps its last critic fit (in the policy's units) for the test to read."""

    def train(self) -> None:
        super().train()
        self.last_fit = self._pending_diagnostics[1]


@pytest.mark.parametrize("sigma", [0.6, 1.0])
def test_the_critic_on_executed_actions_is_unbiased_where_the_box_clips(sigma: float) -> None:
    # LQR1D at the gain K = 0.3: ∂Q/∂a at a = μ(s) is [2K - 2γP(1 - K)] s, P = (1 + K²)/(1 - γ(1 - K)²), and
    # Q of the executed action is exactly the critic's model (value, compatible and curvature features). With
    # σ = 0.6 and 1 half-widths, 12 % and 33 % of the draws leave the box [-5, 5]. Fitted at the executed
    # actions, the compatible weight is the true slope; fitted at the draws, it is 12-25 % too steep.
    gamma, gain, half_width = 0.99, 0.3, 5.0
    value = (1 + gain**2) / (1 - gamma * (1 - gain) ** 2)
    true_weight = half_width * (2 * gain - 2 * gamma * value * (1 - gain))  # per policy unit of the action
    ratios = {}
    for critic_actions in ("executed", "behaviour"):
        ratios[critic_actions] = []
        for seed in range(3):
            model = _LastFit(
                "LQR1D-v0",
                seed=seed,
                behaviour_std=sigma,
                n_episodes=40,
                critic_gamma_start=None,
                gamma=gamma,
                critic_actions=critic_actions,
                policy_kwargs=LQR_FEATURES,
            )
            model.policy.theta[:] = -gain / half_width
            model.learn(2000)  # one trial: one fit at θ
            ratios[critic_actions].append(model.last_fit.compatible_weights[0] / true_weight)
    np.testing.assert_allclose(ratios["executed"], 1.0, atol=0.03)
    assert min(ratios["behaviour"]) > 1.08


_GAINS = (0.1, 0.5, 0.2, 0.4, 0.3)


class _CyclingGains(NDPG):
    """NDPG whose θ is set after every update to the next gain of ``_GAINS``: the critic's window holds trials
    collected with five different policies; it keeps its last fit and the gain that fit was made at."""

    def train(self) -> None:
        super().train()
        self.last_fit = self._pending_diagnostics[1]
        self.last_gain = _GAINS[(self.n_trials - 1) % len(_GAINS)]
        self.policy.theta[:] = -_GAINS[self.n_trials % len(_GAINS)] / 5.0


def test_the_behaviour_noise_instruments_the_critic_against_the_windows_older_policies() -> None:
    # LQR1D with γ = 0: Q = -s² - a² is the reward, so ∂Q/∂u at the mean is 10K s per policy unit u = a/5.
    # The critic's window holds trials collected at five gains; its fit is at the last one. A linear
    # baseline misses the -s² of the state, and for an older trial a - μ_θ(s) = x + (μ_θk - μ_θ)(s) holds a
    # multiple of s: as its own instrument the compatible weight loses the slope. The noise x alone is
    # independent of s, and the weight is the slope again.
    ratios: dict[str, list[float]] = {}
    for instruments in ("features", "noise"):
        ratios[instruments] = []
        for seed in range(3):
            model = _CyclingGains(
                "LQR1D-v0",
                seed=seed,
                behaviour_std=0.3,
                n_episodes=10,
                gamma=0.0,
                critic_gamma_start=None,
                critic_instruments=instruments,
                policy_kwargs=dict(features="linear", features_kwargs=dict(bias=False), value_features="linear"),
            )
            model.policy.theta[:] = -_GAINS[0] / 5.0
            model.learn(5000)  # 10 trials, the last at K = 0.3
            assert model.last_gain == 0.3
            ratios[instruments].append(model.last_fit.compatible_weights[0] / (10 * model.last_gain))
    assert max(ratios["features"]) < 0.5
    assert min(ratios["noise"]) > 0.75 and abs(np.mean(ratios["noise"]) - 1.0) < 0.3


def test_the_trial_records_the_mean_of_the_policy_that_acted() -> None:
    class Recorded(NDPG):
        def train(self) -> None:
            batch = self._trial_buffer.batch(self.policy.value_features)
            self.recorded = (batch, self.policy.mean_actions(batch.phi))  # θ has not moved since it acted
            super().train()

    model = Recorded("ToyMDP-v0", seed=0, behaviour_std=0.3, behaviour_std_kwargs=dict(correlation=0.9)).learn(60)
    batch, mean = model.recorded
    np.testing.assert_allclose(batch.policy_mean, mean, rtol=1e-12, atol=1e-15)
    # Correlated noise: the behaviour's mean also holds the noise's memory ρx_{t-1}, which the policy's does not.
    assert np.abs(batch.behaviour_mean - batch.policy_mean)[1:].min() > 0


def test_on_one_trial_the_noise_is_the_offset_from_the_mean() -> None:
    # Without older trials the θ that collected is the θ of the fit: the same fit, up to rounding.
    kwargs = dict(seed=0, behaviour_std=0.3, critic_window=1, critic_gamma_start=None)
    plain = NDPG("ToyMDP-v0", critic_instruments="features", **kwargs).learn(400)
    instrumented = NDPG("ToyMDP-v0", critic_instruments="noise", **kwargs).learn(400)
    np.testing.assert_allclose(instrumented.policy.theta, plain.policy.theta, rtol=1e-9, atol=1e-12)


def test_dpg_fits_the_executed_actions_and_the_thesis_settings_the_draws() -> None:
    for model in (DPG("ToyMDP-v0"), NDPG("ToyMDP-v0")):
        assert (model.critic_actions, model.critic_instruments) == ("executed", "features")
    for cls in (DPG, NDPG, ADPG, ANDPG):
        assert (cls.thesis_settings["critic_actions"], cls.thesis_settings["critic_instruments"]) == ("behaviour", "features")
        model = cls("ToyMDP-v0", **cls.thesis_settings)
        assert (model.critic_actions, model.critic_instruments) == ("behaviour", "features")
    model = ANDPG("ToyMDP-v0")  # the thesis's critic, with which its step was tuned
    assert (model.critic_actions, model.critic_instruments) == ("behaviour", "features")
    assert SPG("ToyMDP-v0").critic_instruments == "features"


def test_critic_actions_and_instruments_are_checked_at_construction() -> None:
    with pytest.raises(ValueError, match="critic_actions must be one of"):
        NDPG("ToyMDP-v0", critic_actions="clipped")
    with pytest.raises(ValueError, match=r"score .* critic_actions='behaviour'"):
        SPG("ToyMDP-v0", critic_actions="executed")
    with pytest.raises(ValueError, match="critic_instruments must be one of"):
        NDPG("ToyMDP-v0", critic_instruments="innovations")
    with pytest.raises(ValueError, match=r"importance weights: use critic_instruments='features'"):
        SPG("ToyMDP-v0", critic_instruments="noise")


def test_the_critics_settings_are_saved_and_older_files_load_with_the_thesis_ones(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", seed=0, critic_instruments="noise").learn(100)
    model.save(tmp_path / "model.zip")
    loaded = NDPG.load(tmp_path / "model.zip")
    assert (loaded.critic_actions, loaded.critic_instruments) == ("executed", "noise")
    legacy = NDPG("ToyMDP-v0", seed=0, critic_actions="behaviour", critic_instruments="features")
    del legacy.critic_actions, legacy.critic_instruments  # a file written before the settings existed
    legacy.save(tmp_path / "legacy.zip")
    loaded = NDPG.load(tmp_path / "legacy.zip")
    assert (loaded.critic_actions, loaded.critic_instruments) == ("behaviour", "features")


# ------------------------------------------------------------------------------------------ exploration


def test_a_float_is_constant_exploration() -> None:
    by_float = DPG("ToyMDP-v0", seed=0, **{**DPG.thesis_settings, "behaviour_std": 0.3})
    by_name = DPG(
        "ToyMDP-v0",
        seed=0,
        **{**DPG.thesis_settings, "behaviour_std": "constant", "behaviour_std_kwargs": dict(std=0.3)},
    )
    np.testing.assert_array_equal(by_float.learn(400).policy.theta, by_name.learn(400).policy.theta)


def test_annealed_exploration_falls_linearly_over_the_first_half_and_is_logged(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", behaviour_std="anneal", seed=0, log_interval=1)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(20 * 20)
    assert isinstance(model.exploration, AnnealedExploration)
    assert model.exploration.std == pytest.approx(0.1)  # the end of the schedule
    import pandas as pd

    logged = pd.read_csv(tmp_path / "progress.csv")["train/behaviour_std"].to_numpy()
    # Over the first half of the planned trials (the default fraction), then constant.
    np.testing.assert_allclose(logged, 0.4 + (0.1 - 0.4) * np.minimum(np.arange(1, 21) / 10, 1.0))


def test_correlated_noise_has_the_stationary_std_and_the_lag_one_correlation() -> None:
    rule = ConstantExploration(0.3, correlation=0.9)
    from sb3_dpg.common.noise import BlockNormalNoise

    stream = rule.noise(BlockNormalNoise(0), (1, 1))
    draws = np.array([stream.step()[0][0, 0] for _ in range(40_000)])
    assert draws.std() == pytest.approx(0.3, rel=0.05)
    assert np.corrcoef(draws[:-1], draws[1:])[0, 1] == pytest.approx(0.9, abs=0.02)
    stream.end_episodes(np.array([True]))
    assert not rule.state.any()


def test_off_policy_spg_with_correlated_noise_learns_finite_theta() -> None:
    model = SPG("ToyMDP-v0", behaviour_std=0.5, behaviour_std_kwargs=dict(correlation=0.8), seed=0)
    assert np.isfinite(model.learn(400).policy.theta).all() and np.any(model.policy.theta)


def test_spgs_sigma_follows_the_exploration_and_its_own_white_noise_needs_no_weights(tmp_path) -> None:
    model = SPG("ToyMDP-v0", seed=0).learn(400)  # 20 of the planned 20 trials: the adaptive rule's noise is white by now
    assert model.policy_std is None and model.exploration.correlation == 0.0
    assert model.policy.std == model.exploration.std == model.behaviour_scale
    mean, actions = np.zeros((5, 1)), np.linspace(-0.3, 0.3, 5)[:, None]
    assert model.policy.importance_weights(actions, mean, mean, model.behaviour_scale) is None  # β = π: ρ ≡ 1
    model.save(tmp_path / "spg")
    assert SPG.load(tmp_path / "spg").policy.std == model.policy.std


def test_spg_weights_its_samples_only_where_asked(tmp_path) -> None:
    mean, actions, behaviour_mean = np.zeros((3, 1)), np.array([[-0.2], [0.0], [0.3]]), np.full((3, 1), 0.1)
    default = SPG("ToyMDP-v0", seed=0)
    assert not default.importance_weighting and not default.policy.importance_weighting
    assert default.policy.importance_weights(actions, mean, behaviour_mean, 0.2) is None  # unweighted, off-policy too
    weighted = SPG("ToyMDP-v0", importance_weighting=True, seed=0)
    rho = weighted.policy.importance_weights(actions, mean, behaviour_mean, weighted.policy.std)
    assert rho is not None and rho[0] > 1.0 > rho[2]  # π/β: β's mean is 0.1 above π's
    assert SPG.thesis_settings["importance_weighting"] and SPG("ToyMDP-v0", **SPG.thesis_settings).policy.importance_weighting
    weighted.save(tmp_path / "weighted")
    assert SPG.load(tmp_path / "weighted").policy.importance_weighting
    with pytest.raises(ValueError, match="importance_weighting must be True or False"):
        SPG("ToyMDP-v0", importance_weighting="yes")


def test_nspg_reaches_mountain_cars_flag_where_importance_weights_hold_it_back() -> None:
    # Seed 0, 50k steps, the default 5 x 5 RBF map: with the weights the policy settles at a = 0 before the
    # car has found the flag (the weights of the first trials' correlated noise and of the window's older
    # trials are heavy-tailed); unweighted, as DPG's critic is, it reaches the flag.
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    from sb3_dpg import NSPG

    returns = []
    for weighting in (False, True):
        model = NSPG("MountainCarContinuous-v0", importance_weighting=weighting, seed=0).learn(50_000)
        env = Monitor(gym.make("MountainCarContinuous-v0"))
        env.reset(seed=1)
        returns.append(evaluate_policy(model, env, n_eval_episodes=3)[0])
    assert returns[0] > 90.0 > 10.0 > returns[1]


def test_spg_sampling_from_pi_itself_needs_a_fixed_sigma() -> None:
    with pytest.raises(ValueError, match=r"policy_std=None.*behaviour_std=None.*policy_std=0\.5"):
        SPG("ToyMDP-v0", behaviour_std=None)
    thesis = SPG("ToyMDP-v0", **SPG.thesis_settings)
    assert thesis.exploration is None and thesis.behaviour_scale == thesis.policy.std == 0.5


def test_spg_following_the_exploration_finds_the_lqr_gain_that_a_fixed_wide_sigma_misses() -> None:
    optimum = optimal_gain(gym.make("LQR2D-v0").unwrapped, 0.99).gain
    errors = [
        relative_gain_error(gain_of(SPG("LQR2D-v0", policy_kwargs=LQR_FEATURES, seed=0, **kwargs).learn(15_000)), optimum)
        for kwargs in ({}, dict(policy_std=0.5, behaviour_std=None))
    ]
    assert errors[0] < 0.02 < errors[1]


def test_the_exploration_state_is_saved_with_the_model(tmp_path) -> None:
    model = NDPG("ToyMDP-v0", seed=0, behaviour_std_kwargs=dict(correlation=0.5)).learn(200)
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model")
    assert loaded.exploration.t == model.exploration.t == 10 and loaded.exploration.std == model.exploration.std
    assert loaded.exploration.correlation == 0.5


@pytest.mark.parametrize(
    ("behaviour_std", "kwargs", "match"),
    [
        ("wide", {}, r"Unknown behaviour_std 'wide'.*anneal"),
        ("anneal", {"fraction": 0.0}, "fraction"),
        ("anneal", {"final": -0.1}, "final"),
        (0.3, {"correlation": 1.0}, r"correlation.*\[0, 1\)"),
        (-0.2, {}, "behaviour_std"),
    ],
)
def test_bad_exploration_fails_at_construction(behaviour_std: object, kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        NDPG("ToyMDP-v0", behaviour_std=behaviour_std, behaviour_std_kwargs=kwargs)


def test_a_new_exploration_rule_is_one_class_and_one_registration() -> None:
    @register_exploration("halving_test")
    class Halving(Exploration):
        def __init__(self, initial: float = 0.4, correlation: float = 0.0) -> None:
            super().__init__(correlation)
            self.initial = initial

        @property
        def std(self) -> float:
            return self.initial / 2**self.t

    try:
        model = NDPG("ToyMDP-v0", behaviour_std="halving_test", seed=0).learn(60)
        assert model.exploration.std == pytest.approx(0.05)
        assert isinstance(make_exploration("halving_test"), Halving)
    finally:
        del EXPLORATION_RULES["halving_test"]


def test_make_step_rule_builds_the_trust_region_by_name() -> None:
    rule = make_step_rule("trust_region", radius=0.05, newton=None)
    assert isinstance(rule, TrustRegionStep) and rule.radius == 0.05 and not rule.uses_curvature


@pytest.mark.parametrize("sigma", [1.0, 0.01])
def test_the_critics_action_model_does_not_shrink_with_the_exploration_noise(sigma: float) -> None:
    # A bandit (γ = 0) with Q(s, a) = 2 + wᵀ(a - μ)φ(s) + ½h‖a - μ‖² exactly: least squares recovers w and h.
    # The action features are fitted in units of σ (and the rewards centred), so the ridge weighs the same at
    # σ = 0.01 as at 1.
    from sb3_dpg.dpg.policies import LinearDeterministicPolicy

    true_w, true_h = np.array([0.5, -1.0, 0.3]), -4.0
    _, fit = _bandit_fit(LinearDeterministicPolicy, true_w[None, :], np.array([[true_h]]), sigma, n_samples=400)
    np.testing.assert_allclose(fit.compatible_weights, true_w, rtol=1e-2)
    assert fit.curvature.shape == (1, 1) and fit.curvature[0, 0] == pytest.approx(true_h, rel=1e-2)


# ------------------------------------------------------------------ the critic's Hessian and its Newton step

#: ``∇_aQ = Wφ(s)`` and the Hessian ``H`` (anisotropic, with a cross term) of a one-step task with two actions.
TRUE_W = np.array([[0.5, -1.0, 0.3], [0.2, 0.4, -0.6]])
TRUE_H = np.array([[-4.0, 1.0], [1.0, -1.5]])


def _bandit_fit(
    policy_class: type,
    weights: np.ndarray,
    hessian: np.ndarray,
    sigma: float,
    n_samples: int = 600,
    observation_scale: np.ndarray | float = 1.0,
    **policy_kwargs,
):
    """
    :param observation_scale: the states are uniform in ``±observation_scale`` (per dimension)
    :return: the policy (linear features of a 2-D state, ``len(hessian)`` actions) and its critic's fit on a
        bandit with ``Q = 2 + oᵀWφ + ½oᵀHo``, ``o = a - μ`` (no next state; the critic's small ridge is all
        that separates the fit from the truth)
    """
    n_actions = len(hessian)
    policy = policy_class(
        gym.spaces.Box(-1.0, 1.0, (2,)),
        gym.spaces.Box(-1.0, 1.0, (n_actions,)),
        features="linear",
        gamma=0.0,
        critic_curvature=True,
        critic_forgetting=0.0,
        critic_reward_centering=True,
        **{"value_features": "policy", **policy_kwargs},  # Q's baseline is the constant 2
    )
    rng = np.random.default_rng(0)
    observations = observation_scale * rng.uniform(-1, 1, (n_samples, 2))
    phi = policy.feature_map(observations)
    mean = policy.mean_actions(phi)
    actions = mean + sigma * rng.standard_normal((n_samples, n_actions))
    offsets = actions - mean
    rewards = 2.0 + np.sum(offsets * (phi @ weights.T), axis=1) + 0.5 * np.einsum("ti,ij,tj->t", offsets, hessian, offsets)
    psi = policy.value_map(observations)
    fit, _ = policy.fit_critic_deferred(phi, psi, np.zeros_like(psi), rewards, actions, mean, sigma)
    return policy, fit


def _two_action_fit(policy_class: type, sigma: float = 0.3, **policy_kwargs):
    """:return: :func:`_bandit_fit` with two actions, ``TRUE_W`` and ``TRUE_H``"""
    return _bandit_fit(policy_class, TRUE_W, TRUE_H, sigma, **policy_kwargs)


@pytest.mark.parametrize("sigma", [0.5, 0.1])
def test_spgs_critic_is_regularised_as_dpgs_whatever_its_sigma(sigma: float) -> None:
    # The same bandit data, on-policy for a Gaussian π of σ_π = σ (ρ ≡ 1): the score (a - μ)/σ² ⊗ φ spans what
    # DPG's (a - μ) ⊗ φ spans, so both critics must give the same ∇_aQ and H, the ridge included. The second
    # state dimension is hardly excited, so its weight is the one the ridge holds: with the score's 1/σ² left
    # in the fit, SPG's ridge was 1/σ⁴ weaker, and on Cart Pole such weights grew until the policy broke.
    from sb3_dpg.dpg.policies import LinearDeterministicPolicy
    from sb3_dpg.spg.policies import LinearGaussianPolicy

    scale = np.array([1.0, 1e-3])
    deterministic, dpg_fit = _bandit_fit(LinearDeterministicPolicy, TRUE_W, TRUE_H, sigma, observation_scale=scale)
    gaussian, spg_fit = _bandit_fit(LinearGaussianPolicy, TRUE_W, TRUE_H, sigma, observation_scale=scale, std=sigma)
    dpg_w = deterministic.action_gradient_weights(dpg_fit.compatible_weights)
    assert np.all(np.abs(dpg_w[:, 1] - TRUE_W[:, 1]) > 0.1)  # the ridge does hold the hardly excited feature's weight
    np.testing.assert_allclose(gaussian.action_gradient_weights(spg_fit.compatible_weights), dpg_w, rtol=1e-8)
    np.testing.assert_allclose(spg_fit.curvature, dpg_fit.curvature, rtol=1e-8)


def test_the_critic_estimates_the_hessian_of_q_in_the_actions() -> None:
    from sb3_dpg.dpg.policies import LinearDeterministicPolicy

    policy, fit = _two_action_fit(LinearDeterministicPolicy)
    assert policy.n_curvature_features == 3 and policy.critic.n_compatible == policy.n_params + 3
    np.testing.assert_allclose(fit.curvature, TRUE_H, rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(fit.compatible_weights, TRUE_W.ravel(), rtol=1e-3, atol=1e-6)
    # The Newton step puts the mean action at the model's maximiser, -H⁻¹Wφ(s) away, at every state.
    np.testing.assert_allclose(policy.newton_step(fit), np.linalg.solve(-TRUE_H, TRUE_W).ravel(), rtol=1e-3, atol=1e-6)


def test_the_gaussian_policys_newton_step_reads_its_score_features_in_action_units() -> None:
    # SPG's compatible features are the score (a - μ)/σ² ⊗ φ: its weights are σ² W, and the step must undo that.
    from sb3_dpg.spg.policies import LinearGaussianPolicy

    policy, fit = _two_action_fit(LinearGaussianPolicy, sigma=0.3, std=0.3)
    np.testing.assert_allclose(fit.compatible_weights, 0.3**2 * TRUE_W.ravel(), rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(policy.newton_step(fit), np.linalg.solve(-TRUE_H, TRUE_W).ravel(), rtol=1e-3, atol=1e-6)


def test_no_newton_step_where_the_critic_is_not_concave() -> None:
    from sb3_dpg.common.lstd import CriticFit
    from sb3_dpg.dpg.policies import LinearDeterministicPolicy

    policy, fit = _two_action_fit(LinearDeterministicPolicy)
    saddle = CriticFit(fit.compatible_weights, fit.value_weights, 1.0, False, np.diag([-1.0, 0.5]))
    assert policy.newton_step(saddle) is None
    assert policy.newton_step(CriticFit(fit.compatible_weights, fit.value_weights, 1.0, False)) is None


def test_with_one_action_the_curvature_feature_is_half_the_squared_offset_bitwise() -> None:
    from sb3_dpg.dpg.policies import LinearDeterministicPolicy

    policy = LinearDeterministicPolicy(gym.spaces.Box(-1.0, 1.0, (2,)), gym.spaces.Box(-1.0, 1.0, (1,)), critic_curvature=True)
    offsets = np.random.default_rng(0).standard_normal((50, 1))
    np.testing.assert_array_equal(policy.curvature_features(offsets), 0.5 * np.sum(offsets * offsets, axis=1, keepdims=True))


def test_inside_the_trust_region_the_step_is_the_newton_step_itself() -> None:
    # With an anisotropic H the maximiser is not along w: the rule takes -ηH⁻¹W, not w scaled to its length.
    phi = np.ones((20, 1))
    weights = np.array([0.02, 0.01])
    newton_step = np.linalg.solve(-TRUE_H, weights.reshape(2, 1)).ravel()
    rule = TrustRegionStep(radius=0.1, newton=0.5, action_bound=None, warmup_trials=None)
    estimate = DirectionEstimate(weights, weights, ActionGeometry(phi, np.zeros((20, 2))), newton_step)
    update = rule.step(np.zeros(2), lambda theta: estimate)
    np.testing.assert_allclose(update.delta, 0.5 * newton_step)
    assert not np.allclose(update.delta / np.linalg.norm(update.delta), weights / np.linalg.norm(weights))


def test_a_model_saved_with_one_curvature_feature_for_two_actions_still_loads(tmp_path) -> None:
    # Files written before the Hessian had m(m+1)/2 features hold a critic with one, ½‖a - μ‖².
    model = NDPG("LQR2D-v0", policy_kwargs=dict(features="linear", features_kwargs=dict(bias=False)), seed=0)
    policy = model.policy
    policy.critic_curvature = "isotropic"
    critic = policy.critic
    policy.critic = policy._make_critic(
        critic.gamma, critic.ridge, critic.forgetting, critic.recursive, critic.reward_centering
    )
    policy._register_critic_buffers()
    model.learn(300)
    model.save(tmp_path / "isotropic")
    loaded = NDPG.load(tmp_path / "isotropic", env=gym.make("LQR2D-v0"))
    assert loaded.policy.critic_curvature == "isotropic" and loaded.policy.critic.n_compatible == policy.n_params + 1
    np.testing.assert_array_equal(loaded.policy.theta, model.policy.theta)
    np.testing.assert_array_equal(loaded.policy.critic.weights, model.policy.critic.weights)
    loaded.learn(300, reset_num_timesteps=False)
    assert np.isfinite(loaded.policy.theta).all() and not np.array_equal(loaded.policy.theta, model.policy.theta)


# ------------------------------------------------------------------------------------------ baseline


def test_linear_features_default_to_a_quadratic_baseline() -> None:
    from sb3_dpg.common.features import (
        QUADRATIC_BASELINE_DIMS,
        LinearFeatures,
        PolynomialFeatures,
        TransformedFeatures,
        make_feature_map,
    )
    from sb3_dpg.dpg.policies import LinearDeterministicPolicy

    box = gym.spaces.Box(-np.inf, np.inf, (3,))
    actions = gym.spaces.Box(-1.0, 1.0, (1,))
    quadratic = LinearDeterministicPolicy(box, actions, features="linear").value_map
    assert isinstance(quadratic, PolynomialFeatures) and quadratic.n_features == 6 + 3 + 1
    # "policy": the features themselves, which have their constant.
    policy = LinearDeterministicPolicy(box, actions, features="linear", value_features="policy")
    assert policy.value_map is policy.feature_map
    without_bias = LinearDeterministicPolicy(box, actions, features="linear", features_kwargs=dict(bias=False))
    assert without_bias.value_map.n_features == 10
    # Beyond QUADRATIC_BASELINE_DIMS the quadratic would be too large: [s, 1].
    wide = LinearFeatures(QUADRATIC_BASELINE_DIMS + 1)
    assert wide.default_baseline() is wide
    # On a fixed transform of the observation the baseline is the quadratic of the transformed one.
    normalised = make_feature_map("linear", box, normalize=True, obs_scale=2.0)
    baseline = normalised.default_baseline()
    assert isinstance(normalised, TransformedFeatures) and isinstance(baseline, TransformedFeatures)
    observations = np.random.default_rng(0).normal(size=(5, 3))
    np.testing.assert_allclose(baseline(observations), PolynomialFeatures(3)(normalised.transform(observations)))
    # Every other map keeps [φ, 1].
    rbf = LinearDeterministicPolicy(gym.spaces.Box(-1.0, 1.0, (2,)), actions)
    assert rbf.value_map.n_features == rbf.feature_map.n_features + 1
    with pytest.raises(ValueError, match="features_kwargs instead"):
        LinearDeterministicPolicy(
            box, actions, features="linear", value_features="policy", value_features_kwargs=dict(bias=False)
        )


def test_the_quadratic_baseline_finds_the_lqr_gain_that_the_linear_one_misses() -> None:
    # A linear baseline's gradient in s' is a constant, so the critic's slope is that of r + γvᵀs': it sees the
    # action's cost but not the quadratic cost of the state it leads to, and the learned gain is far off.
    from sb3_dpg_envs.lqr import gain_of, optimal_gain, relative_gain_error

    def gain_error(value_features: str | None, seed: int) -> float:
        features = dict(features="linear", features_kwargs=dict(bias=False), value_features=value_features)
        model = NDPG("LQR1D-v0", seed=seed, policy_kwargs=features).learn(3000)
        return relative_gain_error(gain_of(model), optimal_gain("LQR1D-v0", model.gamma).gain)

    assert max(gain_error(None, seed) for seed in range(3)) < 0.03
    assert min(gain_error("policy", seed) for seed in range(3)) > 0.1


def test_a_model_saved_with_the_linear_baseline_default_loads_with_it(tmp_path) -> None:
    # Before linear features had a quadratic default baseline, value_features=None meant [s, 1].
    model = NDPG("LQR1D-v0", seed=0, policy_kwargs=dict(features="linear", value_features="policy")).learn(300)
    model.policy_kwargs["value_features"] = None  # what such a file records
    model.save(tmp_path / "linear_baseline")
    loaded = NDPG.load(tmp_path / "linear_baseline", env=gym.make("LQR1D-v0"))
    assert loaded.policy.value_map is loaded.policy.feature_map
    assert loaded.policy._constructor_kwargs["value_features"] == "policy"
    np.testing.assert_array_equal(loaded.policy.theta, model.policy.theta)
    np.testing.assert_array_equal(loaded.policy.critic.weights, model.policy.critic.weights)
    loaded.learn(300, reset_num_timesteps=False)
    assert np.isfinite(loaded.policy.theta).all()
    # A file saved with the new default loads with it.
    fresh = NDPG("LQR1D-v0", seed=0, policy_kwargs=dict(features="linear")).learn(300)
    fresh.save(tmp_path / "quadratic_baseline")
    reloaded = NDPG.load(tmp_path / "quadratic_baseline")
    assert reloaded.policy.value_map.n_features == 3
    np.testing.assert_array_equal(reloaded.policy.critic.weights, fresh.policy.critic.weights)
