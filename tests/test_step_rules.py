"""Step rules: schedules, adaptive steps, momentum, the guard (Islam 2015, §2.9-2.13, §4.8)."""

from __future__ import annotations

import copy
import csv
from collections.abc import Callable, Sequence

import numpy as np
import pytest
from stable_baselines3.common.logger import configure

from sb3_dpg import DPG, SPG, LinearDeterministicPolicy, LinearGaussianPolicy
from sb3_dpg.common.base_class import LinearPolicyGradient
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.common.features import CallableFeatures, RBFFeatures
from sb3_dpg.common.policies import LinearPolicy
from sb3_dpg.common.step_rules import (
    ClassicalMomentum,
    ConstantSchedule,
    DirectionEstimate,
    GradientAscent,
    NesterovMomentum,
    StepRule,
    make_step_rule,
)
from sb3_dpg_envs import ToyMDP

# A fixed gradient g and natural direction w with gᵀg = 5 and gᵀw = 3.
G = np.array([1.0, -2.0])
W = np.array([2.0, -0.5])
DIRECTIONS = {"vanilla": G, "natural": W}


class FixedEstimate:
    """
    An ``estimate_at`` that returns fixed ``(g, d)`` and records where it was called.

    :param gradient: ``g``
    :param direction: ``d`` (default ``g``)
    """

    def __init__(self, gradient: Sequence[float], direction: Sequence[float] | None = None) -> None:
        gradient = np.asarray(gradient, dtype=np.float64)
        direction = gradient if direction is None else np.asarray(direction, dtype=np.float64)
        self.estimate = DirectionEstimate(gradient, direction)
        self.points: list[np.ndarray] = []

    def __call__(self, theta: np.ndarray) -> DirectionEstimate:
        self.points.append(theta.copy())
        return self.estimate


class LinearEstimate:
    """
    ``g(θ) = d(θ) = target - θ`` (the gradient of ``-½‖θ - target‖²``), recording where it was called.

    :param target: the maximiser
    """

    def __init__(self, target: Sequence[float]) -> None:
        self.target = np.asarray(target, dtype=np.float64)
        self.points: list[np.ndarray] = []

    def __call__(self, theta: np.ndarray) -> DirectionEstimate:
        self.points.append(theta.copy())
        gradient = self.target - theta
        return DirectionEstimate(gradient, gradient)


def run(rule: StepRule, estimate_at: Callable[[np.ndarray], DirectionEstimate], n_steps: int, theta0=None) -> list:
    """:return: the θ after each of ``n_steps`` steps from ``theta0`` (default zeros)"""
    theta = np.zeros(2) if theta0 is None else np.asarray(theta0, dtype=np.float64)
    thetas = []
    for _ in range(n_steps):
        theta = theta + rule.step(theta, estimate_at).delta
        thetas.append(theta)
    return thetas


# --------------------------------------------------------------------------------------------
# Each rule against hand-computed updates
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("direction", ["vanilla", "natural"])
def test_decay_is_a_over_t_plus_b(direction: str) -> None:
    d = DIRECTIONS[direction]
    rule = make_step_rule("decay", a=2.0, b=3.0)
    estimate = FixedEstimate(G, d)
    theta = np.array([0.3, 0.4])
    for t in range(1, 5):
        update = rule.step(theta, estimate)
        assert update.step_size == pytest.approx(2.0 / (t + 3.0))
        np.testing.assert_allclose(update.delta, 2.0 / (t + 3.0) * d)
        np.testing.assert_array_equal(theta, [0.3, 0.4])  # the rule does not move θ itself
    assert rule.t == 4
    np.testing.assert_allclose(make_step_rule("decay", a=2.0, b=3.0).step(theta, estimate).delta, 0.5 * d)


def test_modified_schedule_uses_the_planned_horizon() -> None:
    rule = make_step_rule("modified", initial=0.5)
    rule.plan(20)
    sizes = [rule.step(np.zeros(2), FixedEstimate(G)).step_size for _ in range(4)]
    np.testing.assert_allclose(sizes, [0.5 / (1 + 10 * t / 20) for t in range(1, 5)])
    assert sizes[0] == pytest.approx(1 / 3)
    # An explicit horizon wins over the plan.
    fixed = make_step_rule("modified", initial=0.5, horizon=10)
    fixed.plan(1000)
    assert fixed.step(np.zeros(2), FixedEstimate(G)).step_size == pytest.approx(0.25)


@pytest.mark.parametrize("direction", ["vanilla", "natural"])
def test_adaptive_initial_reads_a_from_the_first_gradient_only(direction: str) -> None:
    rule = make_step_rule("adaptive_initial")
    rule.plan(10)
    first = FixedEstimate(G, DIRECTIONS[direction])
    later = FixedEstimate(10 * G, 10 * DIRECTIONS[direction])  # a larger gradient must not change A
    update = rule.step(np.zeros(2), first)
    assert update.step_size == pytest.approx((1 / 5) / (1 + 10 * 1 / 10))  # A = 1/(g₁ᵀg₁) = 1/5
    np.testing.assert_allclose(update.delta, 0.1 * DIRECTIONS[direction])
    for t in range(2, 5):
        update = rule.step(np.zeros(2), later)
        assert update.step_size == pytest.approx(0.2 / (1 + t))
    assert rule.schedule.initial == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("direction", "form", "expected_scale"),
    [
        ("vanilla", "linear", 1 / 5),  # g/(gᵀg)
        ("natural", "linear", 1 / 3),  # w/(gᵀw)
        ("vanilla", "sqrt", 1 / (2 * np.sqrt(5))),  # g/(2√(gᵀg))
        ("natural", "sqrt", 1 / (2 * np.sqrt(3))),  # w/(2√(gᵀw))
    ],
)
def test_adaptive_step_matches_matsubara(direction: str, form: str, expected_scale: float) -> None:
    d = DIRECTIONS[direction]
    rule = make_step_rule("adaptive", c=0.3, form=form, max_step_norm=10.0)
    for t in range(1, 6):
        update = rule.step(np.zeros(2), FixedEstimate(G, d))
        epsilon = 0.3 / np.sqrt(t)
        assert update.step_size == pytest.approx(epsilon * expected_scale)
        np.testing.assert_allclose(update.delta, epsilon * expected_scale * d)
        assert not update.guarded
    assert rule.guard_events == 0
    if (direction, form) == ("vanilla", "linear"):
        np.testing.assert_allclose(make_step_rule("adaptive", c=0.3).step(np.zeros(2), FixedEstimate(G)).delta, [0.06, -0.12])


@pytest.mark.parametrize("direction", ["vanilla", "natural"])
def test_classical_momentum_accumulates_velocity_at_theta(direction: str) -> None:
    d = DIRECTIONS[direction]
    rule = make_step_rule("momentum", momentum=0.5, b=1.0)  # α_t = 1/(t + 1)
    assert isinstance(rule, ClassicalMomentum) and not isinstance(rule, NesterovMomentum)
    estimate = FixedEstimate(G, d)
    thetas = run(rule, estimate, 3)
    v1 = 0.5 * d
    v2 = 0.5 * v1 + d / 3
    v3 = 0.5 * v2 + d / 4
    np.testing.assert_allclose(rule.velocity, v3)
    np.testing.assert_allclose(thetas, [v1, v1 + v2, v1 + v2 + v3])
    # Classical momentum evaluates the direction at θ itself.
    np.testing.assert_allclose(estimate.points, [np.zeros(2), thetas[0], thetas[1]])


def test_nesterov_looks_ahead_to_theta_plus_mu_v() -> None:
    # 1-D objective -½(θ - 1)²: d(θ) = 1 - θ; μ = 0.5, α_t = 1/(t + 1), θ₀ = 0.
    nesterov = make_step_rule("nesterov", momentum=0.5, b=1.0)
    estimate = LinearEstimate([1.0])
    thetas = run(nesterov, estimate, 3, theta0=[0.0])
    # t=1: look at 0, d=1, v=½; t=2: look at ½+¼=¾, d=¼, v=¼+1/12=⅓; t=3: look at 5/6+1/6=1, d=0, v=1/6.
    np.testing.assert_allclose(np.concatenate(estimate.points), [0.0, 0.75, 1.0])
    np.testing.assert_allclose(np.concatenate(thetas), [0.5, 5 / 6, 1.0])
    np.testing.assert_allclose(nesterov.velocity, [1 / 6])
    # Classical momentum on the same objective looks at θ and overshoots.
    classical = make_step_rule("momentum", momentum=0.5, b=1.0)
    classical_estimate = LinearEstimate([1.0])
    classical_thetas = run(classical, classical_estimate, 3, theta0=[0.0])
    np.testing.assert_allclose(np.concatenate(classical_estimate.points), [0.0, 0.5, 11 / 12])
    assert classical_thetas[-1][0] > 1.1


@pytest.mark.parametrize("direction", ["vanilla", "natural"])
def test_nesterov_lookahead_point_with_a_fixed_direction(direction: str) -> None:
    d = DIRECTIONS[direction]
    rule = make_step_rule("nesterov", momentum=0.9, a=2.0, b=10.0)
    estimate = FixedEstimate(G, d)
    theta, velocity = np.array([0.1, -0.1]), np.zeros(2)
    for t in range(1, 5):
        update = rule.step(theta, estimate)
        np.testing.assert_allclose(estimate.points[-1], theta + 0.9 * velocity)
        velocity = 0.9 * velocity + 2.0 / (t + 10.0) * d
        np.testing.assert_allclose(update.delta, velocity)
        theta = theta + update.delta


# --------------------------------------------------------------------------------------------
# The guard
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("form", ["linear", "sqrt"])
@pytest.mark.parametrize("direction", ["vanilla", "natural"])
def test_adaptive_guard_as_the_gradient_vanishes(direction: str, form: str) -> None:
    rule = make_step_rule("adaptive", c=0.05, form=form)  # default cap max_step_norm = 0.5
    theta = np.zeros(2)
    guarded = []
    for scale in (1e-1, 1e-3, 1e-6, 1e-12, 1e-200, 0.0):
        update = rule.step(theta, FixedEstimate(scale * G, scale * DIRECTIONS[direction]))
        theta = theta + update.delta
        assert np.all(np.isfinite(theta))
        assert np.linalg.norm(update.delta) <= 0.5 * (1 + 1e-12)
        guarded.append(update.guarded)
    assert rule.guard_events == sum(guarded) >= 3
    if form == "linear":
        # g = 0.1·G is fine; from 1e-3 on the linear step c/(√t‖g‖) passes the cap or gᵀd the floor.
        assert guarded == [False, True, True, True, True, True]


def test_adaptive_guard_on_a_non_positive_metric() -> None:
    rule = make_step_rule("adaptive", c=0.05)
    update = rule.step(np.zeros(2), FixedEstimate(G, -W))  # gᵀw = -3: a critic that points downhill
    assert update.guarded and rule.guard_events == 1
    assert np.all(np.isfinite(update.delta)) and np.linalg.norm(update.delta) <= 0.5 * (1 + 1e-12)


def test_adaptive_initial_guard_on_a_zero_first_gradient() -> None:
    rule = make_step_rule("adaptive_initial", max_step_norm=1.0)
    rule.plan(10)
    update = rule.step(np.zeros(2), FixedEstimate(np.zeros(2), W))
    assert np.isfinite(rule.schedule.initial)
    assert update.guarded and np.linalg.norm(update.delta) == pytest.approx(1.0)


def test_oversized_step_is_scaled_to_max_step_norm() -> None:
    rule = GradientAscent(ConstantSchedule(10.0), max_step_norm=1.0)
    update = rule.step(np.zeros(2), FixedEstimate([3.0, 4.0]))
    np.testing.assert_allclose(update.delta, [0.6, 0.8])
    assert update.guarded and update.step_size == 10.0 and rule.guard_events == 1
    small = rule.step(np.zeros(2), FixedEstimate([0.03, 0.04]))
    np.testing.assert_allclose(small.delta, [0.3, 0.4])
    assert not small.guarded and rule.guard_events == 1


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_step_is_dropped_and_counted(bad: float) -> None:
    rule = make_step_rule("decay", a=1.0, b=1.0)
    update = rule.step(np.ones(2), FixedEstimate([bad, 1.0]))
    np.testing.assert_array_equal(update.delta, np.zeros(2))
    assert update.guarded and rule.guard_events == 1
    np.testing.assert_allclose(rule.step(np.ones(2), FixedEstimate(G)).delta, G / 3)  # later steps go on
    assert rule.guard_events == 1


@pytest.mark.parametrize("rule_class", [ClassicalMomentum, NesterovMomentum])
def test_velocity_follows_a_guarded_momentum_step(rule_class: type[ClassicalMomentum]) -> None:
    rule = rule_class(ConstantSchedule(1.0), momentum=0.9, max_step_norm=1.0)
    theta = np.zeros(2)
    for _ in range(3):  # v = 0.9·[0.6, 0.8] + [3, 4] is cut back to length 1 every time
        update = rule.step(theta, FixedEstimate([3.0, 4.0]))
        np.testing.assert_allclose(update.delta, [0.6, 0.8])
        np.testing.assert_array_equal(rule.velocity, update.delta)
        theta = theta + update.delta
    assert rule.guard_events == 3
    update = rule.step(theta, FixedEstimate([np.nan, 0.0]))
    np.testing.assert_array_equal(rule.velocity, np.zeros(2))  # a dropped step leaves no momentum
    assert update.guarded and rule.guard_events == 4
    np.testing.assert_allclose(rule.step(theta, FixedEstimate([0.3, 0.4])).delta, [0.3, 0.4])


# --------------------------------------------------------------------------------------------
# Convergence on a concave quadratic with exact gradients
# --------------------------------------------------------------------------------------------
H = np.array([[2.0, 0.5], [0.5, 1.0]])  # eigenvalues ≈ 2.21, 0.79
THETA_STAR = np.array([1.0, -2.0])

# name: (rule, kwargs, steps, tolerance on ‖θ - θ*‖ over the last tenth of the run), from θ₀ = 0.
QUADRATIC_CASES = {
    "decay": ("decay", dict(a=5.0, b=5.0), 200, 1e-4),
    "modified": ("modified", dict(initial=0.5), 200, 1e-4),
    "adaptive_initial": ("adaptive_initial", {}, 200, 1e-3),
    # The linear form's step c/(√t‖g‖) grows as g → 0 (thesis §4.8): it only settles because the
    # tight cap turns it into normalised ascent near θ*, so the tolerance is the cap.
    "adaptive_linear": ("adaptive", dict(c=0.05, max_step_norm=0.01), 2000, 0.01),
    "adaptive_sqrt": ("adaptive", dict(c=0.5, form="sqrt"), 2000, 0.01),
    "momentum": ("momentum", dict(momentum=0.9, a=1.0, b=10.0), 200, 1e-3),
    "nesterov": ("nesterov", dict(momentum=0.9, a=1.0, b=10.0), 200, 1e-3),
}


def quadratic_estimate(direction: str) -> Callable[[np.ndarray], DirectionEstimate]:
    """Exact ``g = -H(θ - θ*)`` of ``J = -½(θ-θ*)ᵀH(θ-θ*)``; the natural direction is ``H⁻¹g``."""

    def estimate_at(theta: np.ndarray) -> DirectionEstimate:
        gradient = -H @ (theta - THETA_STAR)
        return DirectionEstimate(gradient, np.linalg.solve(H, gradient) if direction == "natural" else gradient)

    return estimate_at


@pytest.mark.parametrize("direction", ["vanilla", "natural"])
@pytest.mark.parametrize("case", list(QUADRATIC_CASES))
def test_every_rule_converges_on_a_concave_quadratic(case: str, direction: str) -> None:
    name, kwargs, n_steps, tolerance = QUADRATIC_CASES[case]
    rule = make_step_rule(name, **kwargs)
    rule.plan(n_steps)
    errors = np.linalg.norm(np.array(run(rule, quadratic_estimate(direction), n_steps)) - THETA_STAR, axis=1)
    assert np.all(np.isfinite(errors))
    assert errors[-n_steps // 10 :].max() < tolerance
    assert errors[-1] < 1e-2 * np.linalg.norm(THETA_STAR)


def test_linear_adaptive_step_does_not_settle_without_a_tight_cap() -> None:
    # Thesis §4.8: as g → 0 the linear step c/(√t‖g‖) blows up, so θ keeps jumping away from θ*;
    # the guard keeps it finite and bounded by max_step_norm.
    rule = make_step_rule("adaptive", c=0.05)  # max_step_norm = 0.5
    errors = np.linalg.norm(np.array(run(rule, quadratic_estimate("vanilla"), 2000)) - THETA_STAR, axis=1)
    assert np.all(np.isfinite(errors)) and errors.min() < 1e-2
    assert errors[1000:].max() > 0.1
    assert rule.guard_events > 0


# --------------------------------------------------------------------------------------------
# Natural direction: invariant to the feature scale
# --------------------------------------------------------------------------------------------
def _scaled_rbf(rbf: RBFFeatures, scale: float) -> CallableFeatures:
    return CallableFeatures(lambda observations: scale * rbf(observations), rbf.n_features)


@pytest.mark.parametrize("policy_class", [LinearDeterministicPolicy, LinearGaussianPolicy])
def test_natural_step_is_invariant_to_feature_scale(policy_class: type[LinearPolicy]) -> None:
    env = ToyMDP()
    rbf = RBFFeatures(env.observation_space.low, env.observation_space.high, n_centres=20)
    # No ridge: λI is not scale-invariant, while LSTD-Q itself is (features D·f give weights D⁻¹·x).
    common = dict(critic_ridge=0.0, critic_forgetting=0.0)
    base = policy_class(env.observation_space, env.action_space, features=rbf, **common)
    scaled = policy_class(env.observation_space, env.action_space, features=_scaled_rbf(rbf, 2.0), **common)
    rng = np.random.default_rng(0)
    theta = rng.uniform(-0.5, 0.5, base.n_params)
    scaled_theta = theta / 2  # the same μ_θ(s) with features 2φ

    # One batch: states over the whole box, Gaussian exploration around μ_θ.
    states = rng.uniform(-4.0, 4.0, size=(400, 1))
    phi = base.features(states)[0]
    mean = base.mean_actions(phi, theta)
    actions = mean + 0.4 * rng.standard_normal(mean.shape)
    next_states, rewards, _ = env.batch_step(states, base.to_env_actions(actions), rng)
    test_states = np.linspace(-4.0, 4.0, 41)[:, None]

    def mean_change(policy: LinearPolicy, theta: np.ndarray, direction: str) -> np.ndarray:
        phi, psi = policy.features(states)
        next_psi = policy.features(next_states)[1]
        np.testing.assert_array_equal(policy.mean_actions(phi, theta), mean)

        def estimate_at(at: np.ndarray) -> DirectionEstimate:
            fit, gradient = policy.fit_critic(phi, psi, next_psi, rewards, actions, mean, 0.4, theta=at)
            assert not fit.fallback
            return DirectionEstimate(gradient, fit.compatible_weights if direction == "natural" else gradient)

        delta = make_step_rule("decay", a=1.0, b=10.0).step(theta, estimate_at).delta
        test_phi = policy.features(test_states)[0]
        return policy.mean_actions(test_phi, theta + delta) - policy.mean_actions(test_phi, theta)

    natural, natural_scaled = mean_change(base, theta, "natural"), mean_change(scaled, scaled_theta, "natural")
    assert np.abs(natural).max() > 1e-3
    np.testing.assert_allclose(natural_scaled, natural, rtol=1e-6, atol=1e-9)
    vanilla, vanilla_scaled = mean_change(base, theta, "vanilla"), mean_change(scaled, scaled_theta, "vanilla")
    assert not np.allclose(vanilla_scaled, vanilla, rtol=0.1)
    np.testing.assert_allclose(vanilla_scaled, 4 * vanilla, rtol=1e-6, atol=1e-9)  # g scales by 2, φ by 2


# --------------------------------------------------------------------------------------------
# Inside the algorithms
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("rule", ["momentum", "nesterov"])
def test_algorithm_refits_the_critic_at_the_lookahead_point(rule: str) -> None:
    model = DPG("ToyMDP-v0", step_rule=rule, step_rule_kwargs=dict(momentum=0.9, b=20.0), seed=0)
    fit_critic = model.policy.fit_critic_deferred
    points: list[tuple[np.ndarray, np.ndarray]] = []

    def spy(*args, theta=None, **kwargs):
        velocity = model.step_rule.velocity
        expected = model.policy.theta + (0.9 * velocity if rule == "nesterov" and velocity is not None else 0.0)
        points.append((theta.copy(), expected))
        return fit_critic(*args, theta=theta, **kwargs)

    model.policy.fit_critic_deferred = spy
    model.learn(100)
    assert len(points) == 5  # one critic fit per trial
    for theta, expected in points:
        np.testing.assert_allclose(theta, expected)
    if rule == "nesterov":
        assert not np.allclose(points[-1][0], model.policy.theta - model.step_rule.velocity)


def test_logger_records_step_rule_diagnostics(tmp_path) -> None:
    model = DPG("ToyMDP-v0", step_rule="momentum", step_rule_kwargs=dict(momentum=0.9, b=20.0), seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(100, log_interval=1)
    with open(tmp_path / "progress.csv") as file:
        rows = list(csv.DictReader(file))
    assert len(rows) == 5
    for t, row in enumerate(rows, start=1):
        assert float(row["train/step_size"]) == pytest.approx(1.0 / (t + 20.0))
        assert float(row["train/velocity_norm"]) == pytest.approx(float(row["train/step_norm"]))  # Δθ = v
        assert float(row["train/guard_events"]) == 0
    assert float(rows[-1]["train/velocity_norm"]) == pytest.approx(np.linalg.norm(model.step_rule.velocity))


def test_logger_counts_guard_events() -> None:
    model = DPG("ToyMDP-v0", step_rule="adaptive", step_rule_kwargs=dict(c=1.0, max_step_norm=1e-3), seed=0)
    model.learn(100, log_interval=1000)  # no dump: the last trial's values stay in name_to_value
    values = model.logger.name_to_value
    assert values["train/guard_events"] == model.step_rule.guard_events == 5
    assert values["train/step_norm"] == pytest.approx(1e-3)
    assert values["train/step_size"] > 0
    assert "train/velocity_norm" not in values  # only momentum rules have a velocity


RULES = {
    "constant": ("constant", {"learning_rate": 0.1}),
    "decay": ("decay", {}),
    "modified": ("modified", {}),
    "adaptive_initial": ("adaptive_initial", {}),
    "adaptive": ("adaptive", {}),
    "adaptive_sqrt": ("adaptive", {"form": "sqrt"}),
    "momentum": ("momentum", {"momentum": 0.9}),
    "nesterov": ("nesterov", {"momentum": 0.9}),
}


@pytest.mark.parametrize("algorithm", [DPG, SPG])
@pytest.mark.parametrize("direction", ["vanilla", "natural"])
@pytest.mark.parametrize("rule", list(RULES))
def test_every_rule_direction_and_estimator_trains(rule: str, direction: str, algorithm: type) -> None:
    name, kwargs = RULES[rule]
    model = algorithm("ToyMDP-v0", step_rule=name, step_rule_kwargs=kwargs, direction=direction, seed=1)
    evaluation = GreedyEvalCallback(n_eval_episodes=2)
    model.learn(100, callback=evaluation)  # 5 trials
    assert model.n_trials == model.step_rule.t == 5
    assert np.all(np.isfinite(model.policy.theta)) and np.any(model.policy.theta != 0)
    assert len(evaluation.history) == 5 and all(np.isfinite(entry["discounted_return"]) for entry in evaluation.history)
    assert model.logger.name_to_value["train/step_norm"] > 0


# --------------------------------------------------------------------------------------------
# Save / load keeps the rule's state
# --------------------------------------------------------------------------------------------
def _forget_state(rule: StepRule) -> None:
    """Reset what a rule remembers across trials, as a load that dropped it would."""
    if isinstance(rule, ClassicalMomentum):
        rule.velocity = None
    else:
        rule.schedule.initial_set = False


@pytest.mark.parametrize("algorithm", [DPG, SPG])
@pytest.mark.parametrize(
    ("rule", "kwargs"),
    [
        ("momentum", dict(momentum=0.9, b=20.0)),
        ("nesterov", dict(momentum=0.9, b=20.0)),
        ("adaptive_initial", {}),
    ],
)
def test_step_rule_state_survives_save_and_load(tmp_path, algorithm: type, rule: str, kwargs: dict) -> None:
    model = algorithm("ToyMDP-v0", step_rule=rule, step_rule_kwargs=kwargs, seed=3)
    model.learn(100)
    env_copies = [copy.deepcopy(model.get_env()) for _ in range(2)]
    path = tmp_path / "model.zip"
    model.save(path)
    model.learn(100, reset_num_timesteps=False)

    loaded: LinearPolicyGradient = algorithm.load(path, env=env_copies[0], force_reset=False)
    assert loaded.step_rule.t == 5
    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.step_rule.t == model.step_rule.t == 10
    np.testing.assert_array_equal(loaded.policy.theta, model.policy.theta)

    # The comparison is sensitive to that state: forgetting it changes the trajectory.
    forgetful: LinearPolicyGradient = algorithm.load(path, env=env_copies[1], force_reset=False)
    _forget_state(forgetful.step_rule)
    forgetful.learn(100, reset_num_timesteps=False)
    assert not np.array_equal(forgetful.policy.theta, model.policy.theta)
