"""The thesis's procedure as its author's MATLAB code ran it (sb3_dpg.experiments.as_published, sb3_dpg_envs.as_published)."""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.common.step_rules import DirectionEstimate, EstimateFn, StepRule, StepUpdate
from sb3_dpg.experiments import configurations
from sb3_dpg.experiments.as_published import (
    CART_POLE,
    CART_POLE_4_24,
    GRID_WORLD,
    GRID_WORLD_4_23,
    SWITCHES,
    TOY,
    TOY_4_22,
    AsPublishedDPG,
    AsPublishedEvalCallback,
    AsPublishedSPG,
    AuthorAdaptiveStep,
    BlockUniformNoise,
    KernelFeatures,
    NesterovCheckMomentum,
    Procedure,
    Run,
    author_step_rule,
    build_model,
    make_model,
    next_row_td,
    reference_levels,
)
from sb3_dpg_envs.as_published import CartPoleMDPAsPublished, GridWorldMDPAsPublished, ToyMDPAsPublished

RNG = np.random.default_rng


# ------------------------------------------------------------------------------------ environments


def test_toy_resets_only_above_four_and_before_the_noise() -> None:
    mdp = ToyMDPAsPublished(noise_std=0.0)
    states = np.array([[3.5], [-3.5], [0.2], [3.0]])
    actions = np.array([[1.0], [-1.0], [5.0], [0.5]])  # 4.5 > 4 resets; -4.5 does not; 5 is clipped to 1
    next_states, _, _ = mdp.batch_step(states, actions, RNG(0))
    np.testing.assert_allclose(next_states.ravel(), [0.0, -4.5, 1.2, 3.5])
    noisy = ToyMDPAsPublished()  # noise 0.02, added after the reset (Toy.m: detTransit, then + noise*randn)
    after_reset, _, _ = noisy.batch_step(np.array([[3.5]]), np.array([[1.0]]), RNG(1))
    assert after_reset[0, 0] == pytest.approx(0.02 * RNG(1).standard_normal())


def test_toy_rewards_and_start_as_in_toy_m() -> None:
    mdp = ToyMDPAsPublished()
    at_zero = math.exp(-3) + 0.3 * math.exp(-1) + 0.2 * math.exp(-2) + 0.2 * math.exp(-3)
    at_three = 1.0 + 0.3 * math.exp(-2) + 0.2 * math.exp(-1) + 0.2 * math.exp(-6)
    np.testing.assert_allclose(mdp.reward(np.array([[0.0], [3.0]]), np.zeros((2, 1))), [at_zero, at_three])
    no_blobs = gym.make("ToyMDPNoBlobsAsPublished-v0").unwrapped
    assert no_blobs.reward(np.array([[0.0]]), np.zeros((1, 1)))[0] == pytest.approx(math.exp(-3))
    starts = mdp.sample_initial_states(1000, RNG(2))
    np.testing.assert_array_equal(starts, 0.1 * RNG(2).standard_normal((1000, 1)))  # 0.1*randn(1), not clipped


def test_reference_levels_of_the_code_s_toy_mdp() -> None:
    levels = reference_levels(TOY)
    # With the code's blob weights, never moving and sitting on the -3 blob are worth the same.
    assert (levels["start (θ = 0)"], levels["−3 blob"], levels["optimum"]) == (3.59, 3.58, 18.36)
    assert reference_levels("ToyMDPNoBlobsAsPublished-v0")["optimum"] == 15.78


@pytest.mark.parametrize(
    ("action", "move"),
    [
        (0.0, (0, 1)),
        (1.0, (0, 1)),
        (1.5, (0, -1)),
        (2.0, (0, -1)),
        (2.5, (1, 0)),
        (3.5, (-1, 0)),
        (4.5, (0, 0)),
        (-0.5, (0, 0)),
        (7.0, (0, 0)),
    ],
)
def test_grid_world_moves_of_the_code(action: float, move: tuple[int, int]) -> None:
    mdp = GridWorldMDPAsPublished(noise_std=0.0)
    next_states, _, _ = mdp.batch_step(np.array([[2.0, 2.0]]), np.array([[action]]), RNG(0))
    np.testing.assert_allclose(next_states[0], np.array([2.0, 2.0]) + move)


def test_grid_world_box_reset_start_and_reward() -> None:
    mdp = GridWorldMDPAsPublished(noise_std=0.0)
    next_states, _, _ = mdp.batch_step(np.array([[3.5, 0.3], [0.5, 3.6]]), np.array([[2.5], [0.5]]), RNG(0))
    np.testing.assert_array_equal(next_states, np.zeros((2, 2)))  # leaving [0, 4]² resets to (0, 0)
    starts = mdp.sample_initial_states(5, RNG(3))
    np.testing.assert_array_equal(starts[:, 0], starts[:, 1])  # [0.1 0.1]*randn(1): one draw
    rewards = mdp.reward(np.array([[3.0, 3.0], [1.0, 1.0]]), np.zeros((2, 1)))
    np.testing.assert_allclose(rewards, [1 + 0.4 * math.exp(-4), math.exp(-4) + 0.4])


def test_cart_pole_of_the_code() -> None:
    mdp = CartPoleMDPAsPublished(force_noise=0.0)
    np.testing.assert_allclose(mdp.sample_initial_states(2, RNG(0)), [[-math.pi, 0.0]] * 2)
    theta, speed, force = 0.3, 1.0, 60.0  # clipped to 50
    alpha = 1 / 10
    acceleration = (
        9.8 * math.sin(theta) - alpha * 2 * 0.5 * speed**2 * math.sin(2 * theta) - alpha * math.cos(theta) * 50
    ) / (4 * 0.5 / 3 - alpha * 2 * 0.5 * math.cos(theta) ** 2)
    next_states, rewards, _ = mdp.batch_step(np.array([[theta, speed]]), np.array([[force]]), RNG(0))
    np.testing.assert_allclose(next_states[0], [theta + 0.1 * speed, speed + 0.1 * acceleration])
    assert rewards[0] == pytest.approx(0.5 * (1 + math.cos(theta)))
    fast, _, _ = mdp.batch_step(np.array([[0.0, 30.0]]), np.array([[0.0]]), RNG(0))
    assert fast[0, 1] == pytest.approx(30.0)  # no speed limit
    noisy = CartPoleMDPAsPublished()
    forces = noisy.forces(np.full((1000, 1), 100.0), RNG(4))
    assert forces.min() >= 40.0 and forces.max() <= 60.0 and forces.std() > 5.0  # clip to 50, then U[-10, 10]


# ------------------------------------------------------------------------------ pieces of the code


def test_uniform_noise_is_one_sided() -> None:
    rows = BlockUniformNoise(0).rows((1, 1), 0.4)
    values = np.array([next(rows)[0, 0] for _ in range(4000)])
    assert values.min() >= 0.0 and values.max() < 0.4
    assert values.mean() == pytest.approx(0.2, abs=0.01)


def test_the_behaviour_actions_of_a_trial_carry_the_uniform_noise() -> None:
    model = AsPublishedDPG("ToyMDP-v0", procedure=Procedure(noise="uniform"), behaviour_std=0.3, seed=0)
    model.learn(20)
    batch = model._trial_buffer.batch(model.policy.value_features)
    offsets = batch.actions - batch.behaviour_mean
    assert offsets.min() >= 0.0 and offsets.max() < 0.3
    # Noise there is, spread over [0, 0.3): the mean of 20 draws is 0.15 within 3 standard errors.
    assert offsets.max() > 0.2 and offsets.mean() == pytest.approx(0.15, abs=0.06)


def test_width_zero_features_vanish() -> None:
    features = KernelFeatures(np.array([[-1.0], [2.0]]), 0.0)
    np.testing.assert_array_equal(features(np.array([[0.5], [2.1]])), np.zeros((2, 2)))
    wrapped = KernelFeatures(np.array([[math.pi - 0.1, 0.0]]), [1.0, 2.0], {0: 2 * math.pi})
    # Cart Pole's distance: the angle the short way round, the speed halved (CartPole.m).
    assert wrapped(np.array([[-math.pi + 0.1, 2.0]]))[0, 0] == pytest.approx(math.exp(-(0.2**2 + 2.0**2 / 4) / 2))


def test_next_row_td_as_td_m() -> None:
    features = np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]])
    rewards = np.array([1.0, 0.0, 2.0])
    successor = np.array([[0.5, 1.0], [0.0, 2.0], [1.0, 1.0]])  # the next row; the last is ones
    A = features.T @ (features - 0.98 * successor) + 1e-5 * np.eye(2)
    np.testing.assert_allclose(next_row_td(features, rewards), np.linalg.solve(A, features.T @ rewards))


def test_author_adaptive_step_follows_the_sign_of_gtd() -> None:
    rule = AuthorAdaptiveStep(c=2.0)
    g, w = np.array([1.0, 0.0]), np.array([-1.0, 1.0])  # gᵀw = -1: the step goes against w
    update = rule.step(np.zeros(2), lambda theta: DirectionEstimate(g, w))
    np.testing.assert_allclose(update.delta, 2.0 / math.sqrt(2) * w / -1.0)  # p = t + 1 = 2


def test_nesterov_check_counts_the_velocity_twice() -> None:
    rule = NesterovCheckMomentum(author_step_rule("decay", 1.0, 0.0).schedule, momentum=0.5)
    first = rule.step(np.zeros(1), lambda theta: DirectionEstimate(np.ones(1), np.ones(1)))
    second = rule.step(first.delta, lambda theta: DirectionEstimate(np.ones(1), np.ones(1)))
    v1 = 1 / 2  # α = 1/(p + b) with p = 2
    np.testing.assert_allclose(first.delta, [v1])
    np.testing.assert_allclose(second.delta, [0.5 * v1 + (0.5 * v1 + 1 / 3)])


class _Push(StepRule):
    """A fixed step, whatever the estimate."""

    def __init__(self, delta: np.ndarray) -> None:
        super().__init__()
        self.delta = delta

    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        return StepUpdate(self.delta.copy(), 1.0, estimate_at(theta))


def test_rejection_keeps_theta_when_the_estimate_falls() -> None:
    procedure = Procedure().switched("rejection", "evaluation")
    n = 20
    # θ = -5 on every feature drives the Toy chain left, away from every reward: its estimate is lower.
    model = AsPublishedDPG("ToyMDP-v0", procedure=procedure, step_rule=_Push(np.full(n, -5.0)), seed=0)
    evaluation = AsPublishedEvalCallback()
    model.learn(20 * 3, callback=evaluation)
    np.testing.assert_array_equal(model.policy.theta, np.zeros(n))
    assert model.n_rejected == 3
    # The plotted points are the kept estimates of θ = 0 (the start level), not of the rejected θ.
    assert [entry["trial"] for entry in evaluation.history] == [0, 1, 2, 3]
    assert all(4.3 < entry["discounted_return"] < 5.6 for entry in evaluation.history)
    kept = AsPublishedDPG("ToyMDP-v0", procedure=procedure, step_rule=_Push(np.full(n, 0.05)), seed=0).learn(20)
    assert kept.n_rejected == 0 and np.all(kept.policy.theta == 0.05)


def test_sigma_zero_stays_flat_as_published() -> None:
    model = make_model("DPG σ=0", TOY, seed=0)
    theta0 = model.policy.theta.copy()
    assert np.any(theta0)  # θ₀ ~ U[-0.1, 0.1]
    evaluation = AsPublishedEvalCallback()
    model.learn(20 * 20, callback=evaluation)
    np.testing.assert_array_equal(model.policy.theta, theta0)  # width σ = 0: φ ≡ 0, so g = 0
    returns = [entry["discounted_return"] for entry in evaluation.history]
    assert len(returns) == 21 and max(returns) - min(returns) < 0.5
    assert np.mean(returns) == pytest.approx(3.59, abs=0.2)  # the start level, which is the -3 blob's


def test_the_author_estimator_learns_with_exploration() -> None:
    evaluation = AsPublishedEvalCallback()
    make_model("DPG", TOY, seed=1).learn(20 * 30, callback=evaluation)
    returns = [entry["discounted_return"] for entry in evaluation.history]
    assert returns[-1] > returns[0] + 3.0
    assert all(later >= earlier - 1.0 for earlier, later in itertools.pairwise(returns))  # nearly monotone


@pytest.mark.parametrize("label", ["DPG", "NDPG", "DPG momentum"])
def test_the_corrected_procedure_is_the_project_s_algorithm(label: str) -> None:
    ours, ours_evaluation = build_model(Run(label, label, "corrected", "ToyMDP-v0", 3, 10)), AsPublishedEvalCallback()
    ours.learn(20 * 10, callback=ours_evaluation)
    features = {"features_kwargs": {"n_centres": 20}}
    reference, evaluation = configurations.make_model(label, "ToyMDP-v0", seed=3, policy_kwargs=features), GreedyEvalCallback()
    reference.learn(20 * 10, callback=evaluation)
    np.testing.assert_array_equal(ours.policy.theta, reference.policy.theta)
    assert ours_evaluation.history == evaluation.history and len(evaluation.history) == 10


def test_procedure_switches() -> None:
    published = Procedure.published()
    assert Procedure().switched(*SWITCHES) == published
    assert published.reverted(*SWITCHES) == Procedure()
    assert Procedure().switched("noise") == Procedure(noise="uniform")
    with pytest.raises(ValueError, match="Unknown switches"):
        Procedure().switched("colour")


@pytest.mark.parametrize("label", list(configurations.FIGURE_4_22))
def test_make_model_builds_every_figure_4_22_label(label: str) -> None:
    config = TOY_4_22[label]
    model = make_model(label, config.env_id, seed=0)
    assert isinstance(model, AsPublishedSPG if config.family == "SPG" else AsPublishedDPG)
    assert model.direction == config.direction
    assert model.behaviour_scale == config.sigma
    assert model.procedure.rejection == (label != "DPG Nesterov")
    assert model.policy.feature_map.n_features == 25
    model.learn(20)


def test_make_model_on_grid_world_and_cart_pole() -> None:
    for label in GRID_WORLD_4_23:
        assert make_model(label, GRID_WORLD, seed=0).policy.feature_map.n_features == 25
    for label in CART_POLE_4_24:
        assert make_model(label, CART_POLE, seed=0).policy.feature_map.n_features == 100
    assert make_model("DPG", GRID_WORLD, seed=0).collect_greedy
    assert make_model("ANDPG", CART_POLE, seed=0).next_row_ridge == 1e-4
    with pytest.raises(ValueError, match="No as-published configuration"):
        make_model("SPG", GRID_WORLD)


def test_adaptive_vanilla_dpg_ran_on_the_toy_mdp_without_blobs() -> None:
    assert TOY_4_22["ADPG"].env_id == "ToyMDPNoBlobsAsPublished-v0"
    assert TOY_4_22["ANDPG"].env_id == TOY


def test_runs_build_the_columns() -> None:
    published = build_model(Run("x", "ADPG", "published", "ToyMDPNoBlobsAsPublished-v0", 0, 1))
    assert published.procedure == Procedure.published()
    switched = build_model(Run("x", "ADPG", "corrected+noise,constants", "ToyMDP-v0", 0, 1))
    assert switched.procedure == Procedure(noise="uniform")
    assert isinstance(switched.step_rule, AuthorAdaptiveStep) and switched.behaviour_scale == 0.4
    swept = build_model(Run("x", "NDPG", "published", TOY, 0, 1, sigma=0.15))
    assert swept.behaviour_scale == 0.15 and np.all(swept.policy.feature_map.widths == 0.15)  # the width follows σ
    assert Run("a", "DPG", "published", TOY, 0, 1).run_id == Run("b", "DPG", "published", TOY, 0, 1).run_id


def test_save_and_load_keep_the_procedure(tmp_path) -> None:
    evaluation = AsPublishedEvalCallback()
    model = make_model("ANDPG", TOY, seed=0).learn(20 * 2, callback=evaluation)
    assert [entry["trial"] for entry in evaluation.history] == [0, 1, 2]  # the estimate before learning, two trials
    model.save(tmp_path / "andpg")
    loaded = AsPublishedDPG.load(tmp_path / "andpg", env=gym.make(TOY))
    np.testing.assert_array_equal(loaded.policy.theta, model.policy.theta)
    assert loaded.procedure == Procedure.published() and loaded.policy.critic_kind == "next_row"
    evaluation = AsPublishedEvalCallback()
    loaded.learn(20, callback=evaluation, reset_num_timesteps=False)
    assert [entry["trial"] for entry in evaluation.history] == [3]  # trial 0 was reported before the save
    # A procedure other than the constructor's default is restored from the file, not rebuilt.
    uniform = AsPublishedDPG(TOY, procedure=Procedure(noise="uniform"), seed=0).learn(20)
    uniform.save(tmp_path / "uniform")
    restored = AsPublishedDPG.load(tmp_path / "uniform", env=gym.make(TOY))
    assert restored.procedure == Procedure(noise="uniform") != AsPublishedDPG(TOY).procedure


def test_claim_verdicts_follow_the_intervals() -> None:
    import pandas as pd

    from sb3_dpg.experiments.as_published import CLAIMS, evaluate_claim

    # σ = 0 sitting on the code's -3 blob level (3.58) and DPG far above it: the thesis's reading holds.
    values = pd.DataFrame(
        {
            "label": ["DPG σ=0"] * 3 + ["DPG"] * 3,
            "column": ["published"] * 6,
            "env": [TOY] * 6,
            "early": [3.6, 3.6, 3.6, 10.0, 11.0, 12.0],
            "late": [3.60, 3.59, 3.61, 12.0, 13.0, 14.0],
        }
    )
    at_blob, gain = evaluate_claim(CLAIMS["1"], values, "published")
    assert at_blob["verdict"] == "holds" and at_blob["value"] == pytest.approx(0.02)
    assert gain["verdict"] == "holds" and gain["ci_low"] > 0
    on_the_text_s_mdp = values.assign(env="ToyMDP-v0", late=[4.96] * 3 + [16.0] * 3)
    assert evaluate_claim(CLAIMS["1"], on_the_text_s_mdp, "published")[0]["verdict"] == "fails"  # 4.96 vs 6.88


# ------------------------------------------------------------------------------------------ the pages

DOCS = Path(__file__).resolve().parents[1] / "docs"
#: The figures docs/RESULTS.md shows beside their as-published reruns (the issue's list).
AS_PUBLISHED_IN_RESULTS = ("4-5", "4-11", "4-19", "4-20", "4-21", "4-22", "4-23", "4-24", "4-25")


def _github_anchor(heading: str) -> str:
    # GitHub's heading ids: lower case, punctuation dropped (letters of any script, digits, "_", "-" kept),
    # each space a hyphen.
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    return {_github_anchor(line.lstrip("#")) for line in page.read_text(encoding="utf-8").splitlines() if line.startswith("#")}


def _section(text: str, figure: str) -> str:
    start = re.search(rf"(?m)^### Figure {re.escape(figure)} — .*$", text)
    assert start is not None, f"RESULTS.md has no section for Figure {figure}"
    following = re.search(r"(?m)^#{1,3} ", text[start.end() :])
    return text[start.end() : start.end() + following.start()] if following else text[start.end() :]


def test_github_anchor_of_a_heading() -> None:
    assert _github_anchor(" σ = 0 as published (claim 1)") == "σ--0-as-published-claim-1"
    assert _github_anchor("Figures 4-19, 4-20 — the Toy comparisons") == "figures-4-19-4-20--the-toy-comparisons"


def test_results_page_shows_each_figure_as_published() -> None:
    text = (DOCS / "RESULTS.md").read_text(encoding="utf-8")
    for figure in AS_PUBLISHED_IN_RESULTS:
        section = _section(text, figure)
        image = f"figures/as-published-{figure}.png"
        assert image in section and (DOCS / image).is_file(), figure
        # after the recipe's prose, so that `sb3-dpg reproduce --write-docs` leaves it alone
        assert section.index("**As published**") > section.index("**Thesis:**"), figure


def test_results_claims_table_has_a_why_column() -> None:
    text = (DOCS / "RESULTS.md").read_text(encoding="utf-8")
    table = text[text.index("## The six claims of the thesis's chapter 4") :].split("\n\n")[1].splitlines()
    assert table[0].startswith("| # | claim | verdict | evidence | why")
    rows = [line for line in table[2:] if line.startswith("| ")]
    assert [row.split("|")[1].strip() for row in rows] == ["1", "2", "3", "4", "5", "6"]
    assert all(row.count(" | ") == table[0].count(" | ") and row.split("|")[5].strip() for row in rows)


@pytest.mark.parametrize("page", ["RESULTS.md", "AS_PUBLISHED.md"])
def test_links_to_the_as_published_page_resolve(page: str) -> None:
    anchors = {"AS_PUBLISHED.md": _anchors(DOCS / "AS_PUBLISHED.md"), "RESULTS.md": _anchors(DOCS / "RESULTS.md")}
    text = (DOCS / page).read_text(encoding="utf-8")
    links = re.findall(r"\]\((AS_PUBLISHED\.md|RESULTS\.md)?#([^)]+)\)", text)
    assert links, page
    for target, anchor in links:
        assert anchor in anchors[target or page], f"{page}: {target or page}#{anchor} has no heading"
    for image in re.findall(r"\]\((figures/[^)]+\.png)\)", text):
        assert (DOCS / image).is_file(), f"{page}: {image} is missing"


def test_the_next_row_critic_keeps_its_own_instruments() -> None:
    # The author's next-row regression has no instruments but its own features.
    assert AsPublishedDPG("ToyMDP-v0").critic_instruments == "features"
    assert AsPublishedDPG("ToyMDP-v0", procedure=Procedure(), critic_instruments="noise").critic_instruments == "noise"
    with pytest.raises(ValueError, match="next-row critic takes no instruments: use critic_instruments='features'"):
        AsPublishedDPG("ToyMDP-v0", procedure=Procedure(critic="next_row"), critic_instruments="noise")
