"""The thesis-figure recipes and ``reproduce`` (on a smoke-test budget)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sb3_dpg.common.planning import PROTOCOLS
from sb3_dpg.experiments import configurations
from sb3_dpg.experiments.cli import main
from sb3_dpg.experiments.figures import (
    QUICK_SEEDS,
    QUICK_TRIALS,
    FigureRecipe,
    figure_ids,
    figure_recipes,
    get_recipe,
    reproduce,
    update_results_markdown,
    write_results_docs,
)
from sb3_dpg.experiments.plotting import curve_summary_table
from sb3_dpg.experiments.results import load_results
from sb3_dpg.experiments.runner import make_run_env, make_run_model

RESULTS_MD = Path(__file__).resolve().parents[1] / "docs" / "RESULTS.md"

# The averaged figures of the thesis's chapter 4 (Islam 2015; 4-4, a single unaveraged run, is not among them).
THESIS_FIGURES = {f"4-{n}" for n in (1, 2, 3, *range(5, 26))} - {"4-4"}


def test_every_thesis_figure_has_a_recipe_and_the_cart_pole_one_runs_last():
    ids = figure_ids()
    assert set(ids) == THESIS_FIGURES and len(ids) == len(THESIS_FIGURES)
    assert ids[-1] == "4-24"


@pytest.mark.parametrize("figure", sorted(THESIS_FIGURES))
def test_recipe_builds_valid_specs_whose_models_construct(figure):
    recipe = get_recipe(figure)
    protocol = PROTOCOLS[recipe.env_id]
    assert recipe.seeds == protocol.seeds and recipe.n_centres == protocol.n_centres
    specs = recipe.specs()
    assert len(specs) == len(recipe.curves) * recipe.seeds
    assert len({spec.run_id for spec in specs}) == len(specs)  # no two curves are the same runs
    for curve in recipe.curves:
        spec = next(spec for spec in specs if spec.config == curve.label)
        env = make_run_env(spec)
        try:
            model = make_run_model(spec, env)
            expected_features = protocol.n_centres ** env.observation_space.shape[0]
            assert model.policy.n_features == expected_features
            assert model._planned_trials(spec.total_timesteps) == recipe.trials
        finally:
            env.close()


def test_figure_4_22_follows_the_configurations_table(monkeypatch):
    recipe = get_recipe("4-22")
    assert [curve.label for curve in recipe.curves] == list(configurations.FIGURE_4_22)
    # The table is read when the recipe is built, and its settings enter the run ids.
    before = {spec.config: spec.run_id for spec in recipe.specs(seeds=1)}
    table = dict(configurations.FIGURE_4_22)
    table["DPG momentum"] = ("DPG", {"step_rule": "momentum", "step_rule_kwargs": {"momentum": 0.5, "b": 7.0}})
    monkeypatch.setattr(configurations, "FIGURE_4_22", table)
    after = {spec.config: spec.run_id for spec in get_recipe("4-22").specs(seeds=1)}
    assert after["DPG momentum"] != before["DPG momentum"] and after["DPG"] == before["DPG"]
    spec = next(spec for spec in get_recipe("4-22").specs(seeds=1) if spec.config == "DPG momentum")
    assert spec.algorithm == "DPG" and spec.params["step_rule_kwargs"]["momentum"] == 0.5


def test_two_experiments_of_one_configuration_use_disjoint_seeds():
    specs = get_recipe("4-9").specs()
    seeds = {label: {spec.seed for spec in specs if spec.config == label} for label in ("NDPG 1", "NDPG 2")}
    assert seeds["NDPG 1"].isdisjoint(seeds["NDPG 2"]) and len(seeds["NDPG 1"]) == 25


def test_quick_reproduce_writes_the_figure_and_the_summary(tmp_path, capsys):
    out = tmp_path / "fig-4-19"
    outcome = reproduce("4-19", out, workers=1, quick=True)
    printed = capsys.readouterr().out
    assert outcome["png"] == out / "figure.png" and outcome["png"].read_bytes().startswith(b"\x89PNG")
    results = pd.read_csv(outcome["results"])
    assert results["run_id"].nunique() == 3 * QUICK_SEEDS and results["trial"].max() == QUICK_TRIALS
    summary = pd.read_csv(outcome["summary"])
    assert summary["group"].tolist() == ["ADPG", "ANDPG", "DPG (tuned decay)"]
    finals = results[(results["trial"] == QUICK_TRIALS) & (results["config"] == "ANDPG")]["discounted_return"]
    np.testing.assert_allclose(summary.loc[1, "mean"], finals.mean())
    assert f"{finals.mean():.3f}" in printed and "wall time" in printed
    assert outcome["completed"] == 3 * QUICK_SEEDS and outcome["wall_time"] > 0

    # Resumable: a second call reruns nothing.
    again = reproduce("4-19", out, workers=1, quick=True)
    assert again["resumed"] == 3 * QUICK_SEEDS and again["completed"] == 0


def test_cli_reproduce_and_runs_shared_between_figures(tmp_path):
    # 4-2's DPG curve is 4-19's "DPG (tuned decay)": the second figure copies those runs and relabels them.
    figures = tmp_path / "figures"
    assert main(["reproduce", "4-2", "--out", str(figures / "fig-4-2"), "--workers", "1", "--quick"]) == 0
    assert (figures / "fig-4-2" / "figure.png").is_file() and (figures / "fig-4-2" / "summary.csv").is_file()
    outcome = reproduce("4-19", figures / "fig-4-19", workers=1, quick=True)
    assert outcome["copied"] == QUICK_SEEDS and outcome["completed"] == 2 * QUICK_SEEDS
    results = pd.read_csv(outcome["results"])
    assert set(results["config"]) == {"ADPG", "ANDPG", "DPG (tuned decay)"}
    copied = pd.read_csv(figures / "fig-4-2" / "results.csv")
    mine = results[results["config"] == "DPG (tuned decay)"]
    np.testing.assert_array_equal(mine["discounted_return"].to_numpy(), copied["discounted_return"].to_numpy())


@pytest.mark.parametrize("figure", ["4-4", "4-99", "22", "", "cartpole"])
def test_unknown_figures_are_rejected_with_the_known_ids(tmp_path, figure):
    with pytest.raises(ValueError, match=r"Unknown figure .*4-22.* or 'all'"):
        reproduce(figure, tmp_path)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("spelling", ["4.22", "fig-4-22", "Figure 4-22", " 4-22 "])
def test_figure_ids_may_be_spelt_loosely(spelling):
    assert get_recipe(spelling).figure == "4-22"


def test_recipes_reject_duplicate_labels():
    recipe = get_recipe("4-1")
    with pytest.raises(ValueError, match="unique"):
        FigureRecipe("x", "t", recipe.env_id, recipe.curves * 2, 1, 1, 20)


def test_hex_run_ids_that_look_like_numbers_stay_distinct(tmp_path):
    # "123e45678901" parses as a float (inf): two such runs used to merge into one in the summary.
    rows = [
        {"run_id": run_id, "config": "DPG", "env": "ToyMDP-v0", "seed": seed, "trial": trial, "discounted_return": value}
        for seed, (run_id, value) in enumerate([("123e45678901", 1.0), ("456e78901234", 3.0)])
        for trial in (1, 2)
    ]
    for row in rows:
        pd.DataFrame([row]).to_csv(tmp_path / f"{row['run_id']}-{row['trial']}.csv", index=False)
    frames = [load_results(path) for path in sorted(tmp_path.glob("*.csv"))]
    table = curve_summary_table(pd.concat(frames, ignore_index=True))
    assert table.loc[0, "n_seeds"] == 2 and table.loc[0, "mean"] == 2.0


# ---------------------------------------------------------------------- the results page


def test_the_results_page_has_the_recipes_prose():
    # docs/RESULTS.md's titles, Thesis and Recipe note paragraphs come from the recipes.
    assert write_results_docs(RESULTS_MD, check=True), "run: sb3-dpg reproduce --write-docs docs/RESULTS.md"


def test_write_docs_rewrites_only_the_recipe_prose(tmp_path, capsys):
    page = tmp_path / "RESULTS.md"
    recipes = figure_recipes()
    original = update_results_markdown(RESULTS_MD.read_text(encoding="utf-8"))
    # A stale note, a note the recipe no longer has, a missing note and a changed title.
    stale = original.replace(f"**Recipe note:** {recipes['4-7'].note}", "**Recipe note:** an old note.")
    stale = stale.replace(f"**Recipe note:** {recipes['4-9'].note}\n\n", "")
    stale = stale.replace(f"**Thesis:** {recipes['4-1'].thesis}", f"**Thesis:** {recipes['4-1'].thesis}\n\n**Recipe note:** x")
    stale = stale.replace(f"— {recipes['4-22'].title}", "— an old title")
    assert stale.count("\n") == original.count("\n") and stale != original
    page.write_text(stale, encoding="utf-8")

    assert main(["reproduce", "--check-docs", str(page)]) == 1
    assert page.read_text(encoding="utf-8") == stale
    assert main(["reproduce", "--write-docs", str(page)]) == 0
    assert page.read_text(encoding="utf-8") == original
    assert main(["reproduce", "--check-docs", str(page)]) == 0
    assert "up to date" in capsys.readouterr().out


def test_a_page_without_a_figure_section_is_refused(tmp_path):
    text = RESULTS_MD.read_text(encoding="utf-8")
    start = text.index("### Figure 4-8 ")
    with pytest.raises(ValueError, match=r"no section .* for 4-8"):
        update_results_markdown(text[:start] + text[text.index("### Figure 4-9 ") :])
