"""``behaviour_std="model_range"``: σ widened while a lack-of-fit check finds the critic's quadratic model adequate."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.logger import configure

import sb3_dpg  # noqa: F401  (registers the MDPs)
from sb3_dpg import NDPG, NSPG
from sb3_dpg.common.exploration import EXPLORATION_RULES, AdaptiveExploration, ModelRangeExploration, make_exploration
from sb3_dpg.common.model_check import QuadraticModelCheck, hermite_features, quadratic_misfit
from sb3_dpg.common.step_rules import ActionGeometry, DirectionEstimate

#: Linear features without bias and a quadratic baseline: the LQR's value shapes.
LQR_POLICY = dict(
    features="linear",
    features_kwargs=dict(bias=False),
    value_features="quadratic",
    value_features_kwargs=dict(linear_terms=False),
)


def check(curvature: float, quartic: float = 0.0, cubic: float = 0.0) -> QuadraticModelCheck:
    return QuadraticModelCheck(np.array([curvature]), np.array([quartic]), np.array([cubic]))


def noisy_checks(curvature: float, quartic: float, n: int = 10, spread: float = 0.01) -> list[QuadraticModelCheck]:
    rng = np.random.default_rng(0)
    return [check(curvature + spread * rng.standard_normal(), quartic + spread * rng.standard_normal()) for _ in range(n)]


def test_the_hermite_terms_are_orthogonal_to_the_quadratic_model_under_gaussian_noise() -> None:
    rng = np.random.default_rng(0)
    z = rng.standard_normal((200_000, 2))
    phi = rng.uniform(0.5, 1.5, size=(200_000, 3))
    added = hermite_features(z, phi)
    assert added.shape == (200_000, 2 + 2 * 3)
    # The model's terms along each action: 1, z_d, z_d² (the compatible and curvature features, times φ).
    model = np.concatenate([phi, (z[:, :, None] * phi[:, None, :]).reshape(len(z), -1), z * z], axis=1)
    correlations = np.corrcoef(np.concatenate([added, model], axis=1), rowvar=False)[: added.shape[1], added.shape[1] :]
    assert np.max(np.abs(correlations)) < 0.02
    # Their spreads are those the misfit ratio uses: √24 for He₄, √6 for He₃.
    assert np.std(added[:, 0]) == pytest.approx(math.sqrt(24), rel=0.03)
    assert np.std(hermite_features(z, np.ones((len(z), 1)))[:, 2]) == pytest.approx(math.sqrt(6), rel=0.03)


def test_the_misfit_is_small_for_a_quadratic_and_infinite_without_a_sure_maximum() -> None:
    assert quadratic_misfit(noisy_checks(-2.0, 0.0)) < 0.05
    # He₄'s weight 0.1 spreads √24 · 0.1 ≈ 0.49 against ½hz²'s 2/√2 ≈ 1.41: a ratio about 0.35.
    assert quadratic_misfit(noisy_checks(-2.0, 0.1)) == pytest.approx(math.sqrt(24) * 0.1 / math.sqrt(2), rel=0.1)
    assert quadratic_misfit(noisy_checks(0.5, 0.0)) == math.inf  # convex: no maximum
    assert quadratic_misfit(noisy_checks(-0.01, 0.0, spread=0.05)) == math.inf  # concave, but not in every check
    # Checks at different widths of the noise pool: each is taken relative to its own curvature.
    assert quadratic_misfit([check(-100.0, 0.5), check(-1.0, 0.005), check(-10.0, 0.05)]) == pytest.approx(
        math.sqrt(24) * 0.005 * math.sqrt(2), rel=1e-9
    )
    with pytest.raises(ValueError, match="at least 2"):
        quadratic_misfit([check(-1.0)])


def test_the_misfit_is_an_upper_bound_that_widens_with_the_checks_spread() -> None:
    tight = quadratic_misfit(noisy_checks(-2.0, 0.0, spread=0.001))
    assert tight < quadratic_misfit(noisy_checks(-2.0, 0.0, spread=0.1))


def one_step_batch(rewards_of, n: int = 2_000, sigma: float = 0.3, seed: int = 0) -> tuple[NDPG, dict]:
    """A contextual bandit: every transition ends its episode, so the critic is a regression of r on its features."""
    model = NDPG("LQR1D-v0", seed=seed, behaviour_std="model_range", policy_kwargs=LQR_POLICY)
    rng = np.random.default_rng(seed)
    observations = rng.uniform(-1.0, 1.0, size=(n, 1))
    phi, psi = model.policy.features(observations)
    mean = model.policy.mean_actions(phi)
    actions = mean + sigma * rng.standard_normal((n, 1))
    batch = dict(
        phi=phi,
        psi=psi,
        next_psi=np.zeros_like(psi),
        rewards=rewards_of(observations, actions - mean) + 0.01 * rng.standard_normal(n),
        actions=actions,
        behaviour_mean=mean,
        behaviour_std=sigma,
        terminal=np.ones(n, dtype=bool),
    )
    return model, batch


@pytest.mark.parametrize("seed", [0, 1])
def test_the_check_finds_a_quadratic_q_adequate_and_a_peaked_one_not(seed: int) -> None:
    quadratic, batch = one_step_batch(lambda s, o: -((o - 0.2 * s) ** 2).ravel(), seed=seed)
    found = quadratic.policy.check_quadratic_model(**batch)
    assert found is not None and found.curvature[0] < 0
    assert abs(found.quartic[0]) < 0.01 * abs(found.curvature[0]) and found.cubic[0] < 0.01 * abs(found.curvature[0])
    # A peak narrower than the noise: exp(-|o|/0.1) is far from quadratic over offsets of 0.3.
    peaked, batch = one_step_batch(lambda s, o: np.exp(-np.abs(o).ravel() / 0.1), seed=seed)
    found = peaked.policy.check_quadratic_model(**batch)
    assert found is not None and abs(found.quartic[0]) * math.sqrt(24) > 0.2 * abs(found.curvature[0]) / math.sqrt(2)


def test_the_check_leaves_the_policys_critic_as_it_was() -> None:
    model, batch = one_step_batch(lambda s, o: -(o**2).ravel())
    critic = model.policy.critic
    before = (critic.A.copy(), critic.b.copy(), critic.weights.copy(), critic.gamma)
    model.policy.check_quadratic_model(**batch)
    assert all(np.array_equal(a, b) for a, b in zip(before[:3], (critic.A, critic.b, critic.weights), strict=True))
    assert critic.gamma == before[3]


def test_a_check_without_curvature_features_is_refused() -> None:
    model = NDPG("LQR1D-v0", seed=0, behaviour_std="anneal", step_rule="decay", policy_kwargs=LQR_POLICY)
    _, batch = one_step_batch(lambda s, o: -(o**2).ravel())
    with pytest.raises(ValueError, match="curvature"):
        model.policy.check_quadratic_model(**batch)


def planned(rule: ModelRangeExploration, trials: int = 100) -> ModelRangeExploration:
    rule.plan(trials, 20)
    return rule


def settled(rule: ModelRangeExploration) -> ModelRangeExploration:
    """The rule past its anneal, with a critic that puts the maximum where the mean is: the adaptive σ is the final one."""
    phi, mean = np.ones((2, 1)), np.zeros((2, 1))
    for _ in range(100):
        rule.observe(DirectionEstimate(np.ones(1), np.ones(1), ActionGeometry(phi, mean), np.zeros(1)))
        rule.end_trial()
    assert rule.std == pytest.approx(rule.final) and rule.final == 0.1  # the anneal ends a rounding below final
    return rule


def test_the_rule_is_registered_and_is_the_adaptive_rule_until_a_check_passes() -> None:
    assert EXPLORATION_RULES["model_range"] is ModelRangeExploration
    rule, adaptive = planned(make_exploration("model_range", tolerance=0.5)), planned(AdaptiveExploration())
    assert isinstance(rule, AdaptiveExploration) and rule.tolerance == 0.5 and rule.uses_model_check
    assert not adaptive.uses_model_check and "tolerance" in ModelRangeExploration.search_space
    for _ in range(100):
        assert rule.std == adaptive.std
        rule.end_trial()
        adaptive.end_trial()


def test_the_width_grows_on_passing_checks_to_the_widest_and_falls_on_failing_ones() -> None:
    rule = settled(planned(ModelRangeExploration(checks=4, widen=2.0, narrow=4.0)))
    rule.observe_model_check(check(-2.0))
    assert rule.width == 0.1 and not rule.holds_std  # one check: the test decides from half of `checks` on
    rule.observe_model_check(check(-2.1))
    assert rule.width == pytest.approx(0.2) and rule.std == pytest.approx(0.2) and rule.misfit < 0.2
    for _ in range(3):
        rule.observe_model_check(check(-2.0))
    assert rule.width == rule.initial == 0.4 and rule.holds_std  # capped at the widest σ, where σ stays
    for _ in range(2):
        rule.observe_model_check(check(-2.0, quartic=0.5))  # the model misses a large quartic term
    assert rule.width == 0.1 and rule.std == pytest.approx(0.1)  # 0.4 / 4, then floored at final
    rule.observe_model_check(None)  # a singular check counts as failing
    assert rule.misfit == math.inf and rule.width == 0.1 and not rule.holds_std
    assert not AdaptiveExploration().holds_std


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tolerance": 0.0}, "tolerance"),
        ({"checks": 1}, "checks"),
        ({"checks": 2.5}, "checks"),
        ({"widen": 0.5}, "widen"),
        ({"narrow": math.inf}, "narrow"),
        ({"final": 0.0}, "final > 0"),
    ],
)
def test_bad_settings_fail_at_construction(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ModelRangeExploration(**kwargs)


def test_on_an_lqr_the_width_grows_and_the_gain_ends_closer_than_with_the_adaptive_rule(tmp_path) -> None:
    from sb3_dpg_envs.lqr import gain_of, optimal_gain, relative_gain_error

    optimum = optimal_gain("LQR2D-v0", 0.99).gain
    errors = {}
    for rule in ("adaptive", "model_range"):
        model = NDPG("LQR2D-v0", seed=0, behaviour_std=rule, policy_kwargs=LQR_POLICY, log_interval=10)
        model.set_logger(configure(str(tmp_path / rule), ["csv"]))
        model.learn(6_000)
        errors[rule] = relative_gain_error(gain_of(model), optimum)
    exploration = model.exploration
    assert exploration.width == exploration.initial and exploration.misfit < exploration.tolerance
    assert errors["model_range"] < errors["adaptive"]
    import pandas as pd

    logged = pd.read_csv(tmp_path / "model_range" / "progress.csv")
    assert {"train/exploration_model_width", "train/exploration_model_misfit"} <= set(logged.columns)
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model", env=gym.make("LQR2D-v0"))
    assert loaded.exploration.width == exploration.width and len(loaded.exploration.recent_checks) == exploration.checks
    assert loaded.exploration.std == exploration.std and loaded.step_rule.held_since == model.step_rule.held_since


def test_once_the_width_holds_sigma_at_its_widest_the_iterates_are_averaged_from_early_in_the_run() -> None:
    model = NDPG("LQR1D-v0", seed=0, policy_kwargs=LQR_POLICY).learn(15_000)
    rule, trials = model.step_rule, model.n_trials
    # The width reaches its cap before the middle of the run, and the averaging starts at the later of that
    # trial and 0.3 of the run, instead of at 0.5.
    assert rule.held_since is not None and rule.held_since < 0.5 * trials
    assert rule.averaged_iterates == trials - max(math.floor(0.3 * trials), rule.held_since) > trials // 2
    adaptive = NDPG("LQR1D-v0", seed=0, policy_kwargs=LQR_POLICY, behaviour_std="adaptive").learn(15_000)
    assert adaptive.step_rule.held_since is None and adaptive.step_rule.averaged_iterates == trials // 2


@pytest.mark.parametrize("algorithm", [NDPG, NSPG])
def test_on_the_toy_mdp_the_narrow_peaks_keep_the_width_at_its_narrowest(algorithm: type) -> None:
    model = algorithm("ToyMDP-v0", seed=0, behaviour_std="model_range").learn(2_000)
    assert model.exploration.width == model.exploration.final
    assert model.exploration.misfit > model.exploration.tolerance
    # No check passed, so the run is the adaptive rule's, bit for bit, past the anneal's end (trial 50 of 100) too.
    adaptive = algorithm("ToyMDP-v0", seed=0, behaviour_std="adaptive").learn(2_000)
    assert model.exploration.progress == 1.0 and model.exploration.std == adaptive.exploration.std
    np.testing.assert_array_equal(model.policy.theta, adaptive.policy.theta)


def test_the_deterministic_classes_default_to_it_and_the_stochastic_ones_keep_the_adaptive_rule() -> None:
    from sb3_dpg import DPG, SPG
    from sb3_dpg.common.base_class import SHARED_DEFAULTS
    from sb3_dpg.spg.spg import DEFAULT_EXPLORATION

    assert SHARED_DEFAULTS["behaviour_std"] == "model_range" and DEFAULT_EXPLORATION == "adaptive"
    for algorithm in (DPG, NDPG):
        assert type(algorithm("ToyMDP-v0", seed=0).exploration) is ModelRangeExploration
    for algorithm in (SPG, NSPG):
        assert type(algorithm("ToyMDP-v0", seed=0).exploration) is AdaptiveExploration
