"""Smoke tests of the sb3-dpg command line on tiny budgets."""

from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sb3_dpg.experiments.cli import build_parser, main, numeric_parameters, parse_grid_values, parse_value
from sb3_dpg.experiments.configurations import FIGURE_4_22
from sb3_dpg.experiments.plotting import bootstrap_ci
from sb3_dpg.experiments.results import load_results
from sb3_dpg.experiments.sweep import failed_run_ids

TINY = ["--timesteps", "100", "--param", "n_eval_episodes=2", "--workers", "1"]


def test_value_parsing():
    assert parse_value("0.3") == 0.3
    assert parse_value("{'a': 2, 'b': 50}") == {"a": 2, "b": 50}
    assert parse_value("adaptive") == "adaptive"
    assert parse_value("None") is None
    assert parse_grid_values("0,0.05,0.1") == [0, 0.05, 0.1]
    assert parse_grid_values("0.3") == [0.3]
    assert parse_grid_values("vanilla,natural") == ["vanilla", "natural"]
    assert parse_grid_values("{'a': 1},{'a': 2}") == [{"a": 1}, {"a": 2}]
    assert parse_grid_values("0.1,None", "step_rule_kwargs.max_step_norm") == [0.1, None]
    assert parse_grid_values("sqrt,linear", "step_rule_kwargs.form") == ["sqrt", "linear"]


@pytest.mark.parametrize(
    ("key", "text"),
    [
        ("behaviour_std", "0.1,abc"),  # a word among numbers
        ("behaviour_std", "abc"),  # a word where the default is a number
        ("step_rule_kwargs.b", "10,5O"),  # a mistyped number
        ("n_episodes", "1,2x"),
        ("direction", "0..1"),
        (None, "1,natural"),
    ],
)
def test_grid_values_that_are_not_numbers_are_rejected(key, text):
    with pytest.raises(argparse.ArgumentTypeError, match=r"not a number|neither a number"):
        parse_grid_values(text, key)


def test_behaviour_std_takes_numbers_and_the_exploration_rules_names():
    assert parse_grid_values("constant", "behaviour_std") == ["constant"]
    assert parse_grid_values("0.1,adaptive", "behaviour_std") == [0.1, "adaptive"]
    with pytest.raises(argparse.ArgumentTypeError, match=r"'wide' is not a number or one of \['adaptive'"):
        parse_grid_values("wide", "behaviour_std")


def test_numeric_parameters_come_from_the_constructors():
    names = numeric_parameters()
    assert {"behaviour_std", "critic_ridge", "gamma", "step_rule_kwargs.a", "step_rule_kwargs.c"} <= names
    assert {"step_rule_kwargs.momentum", "step_rule_kwargs.max_step_norm"} <= names
    assert not {"direction", "step_rule", "n_episodes", "step_rule_kwargs.form"} & names


def test_train_writes_models_monitors_curves_and_prints_the_summary(tmp_path, capsys):
    out = tmp_path / "train"
    argv = [
        "train",
        "NDPG",
        "ToyMDP-v0",
        "--seeds",
        "2",
        *TINY,
        "--param",
        "step_rule='decay'",
        "--param",
        "step_rule_kwargs.b=30",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    printed = capsys.readouterr().out

    results = load_results(out)
    assert results["seed"].tolist() == [0] * 5 + [1] * 5 and (results["step_rule_kwargs.b"] == 30).all()
    finals = results[results["trial"] == 5]["discounted_return"].to_numpy()
    low, high = bootstrap_ci(finals)
    assert f"{finals.mean():.3f}" in printed and f"[{low:.3f}, {high:.3f}]" in printed
    assert "optimum = 20.2" in printed  # the Toy MDP's reference levels
    assert len(list((out / "models").glob("*.zip"))) == 2
    assert len(list((out / "monitor").glob("*.monitor.csv"))) == 2
    png = out / "learning_curve.png"
    assert png.read_bytes().startswith(b"\x89PNG") and png.stat().st_size > 10_000
    summary = pd.read_csv(out / "summary.csv")
    np.testing.assert_allclose(summary["mean"], [finals.mean()])

    # Training again resumes: nothing reruns.
    assert main(argv) == 0
    assert "2 finished run(s) skipped" in capsys.readouterr().out


def test_readme_quickstart(tmp_path, capsys):
    out = tmp_path / "results" / "quickstart"
    assert main(["train", "NDPG", "ToyMDP-v0", "--seeds", "5", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert (out / "learning_curve.png").is_file()
    results = load_results(out)
    assert results["trial"].max() == 200 and results["run_id"].nunique() == 5
    finals = results[results["trial"] == 200]["discounted_return"]
    assert f"NDPG           5      200    {finals.mean():.3f}" in printed


def test_sweep_with_a_failing_point_then_retry_and_plot(tmp_path, capsys):
    out = tmp_path / "sweep"
    argv = [
        "sweep",
        "DPG",
        "ToyMDP-v0",
        "--grid",
        "behaviour_std=0.3,-1",
        "--grid",
        "step_rule_kwargs.b=10,50",
        "--param",
        "step_rule='decay'",
    ]
    argv += ["--seeds", "1", *TINY, "--out", str(out)]
    assert main(argv) == 1  # some runs failed
    captured = capsys.readouterr()
    assert "4 run(s) → " in captured.out and "FAILED: ValueError" in captured.out
    assert "2 run(s) failed" in captured.err
    assert len(failed_run_ids(out)) == 2
    results = load_results(out)
    assert set(results["config"]) == {"behaviour_std=0.3, step_rule_kwargs.b=10", "behaviour_std=0.3, step_rule_kwargs.b=50"}

    assert main([*argv, "--retry-failed"]) == 1
    printed = capsys.readouterr().out
    assert printed.count("FAILED") == 2 and "2 finished run(s) skipped" in printed
    # A grid point added since: --retry-failed does not start it, and says so.
    grown = [*argv[:4], "behaviour_std=0.3,0.4,-1", *argv[5:]]
    assert main([*grown, "--retry-failed"]) == 1
    assert "2 run(s) never started, left alone by --retry-failed" in capsys.readouterr().out

    png = tmp_path / "by_b.png"
    assert main(["plot", str(out), "--out", str(png), "--group-by", "step_rule_kwargs.b", "--no-reference"]) == 0
    printed = capsys.readouterr().out
    assert "step_rule_kwargs.b=10" in printed and "step_rule_kwargs.b=50" in printed and "reference" not in printed
    assert png.stat().st_size > 10_000


def test_plot_of_a_csv_file(tmp_path, capsys):
    out = tmp_path / "train"
    assert main(["train", "DPG,NDPG", "ToyMDP-v0", "--seeds", "1", *TINY, "--no-save", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["plot", str(out / "results.csv"), "--reference", "goal=20"]) == 0
    printed = capsys.readouterr().out
    assert "goal = 20" in printed and (out / "results.png").is_file()
    assert not (out / "models").exists()


def test_usage_errors(tmp_path, capsys):
    with pytest.raises(SystemExit) as error:
        main(["train", "PPO", "ToyMDP-v0"])
    assert error.value.code == 2 and "Unknown algorithm" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["train", "DPG", "Pendulum-v1", "--out", str(tmp_path)])
    assert "--timesteps is required" in capsys.readouterr().err
    with pytest.raises(SystemExit) as error:
        main(["train", "DPG", "ToyMDP-v1", "--out", str(tmp_path)])
    printed = capsys.readouterr().err
    assert error.value.code == 2 and "Unknown env id 'ToyMDP-v1'; did you mean 'ToyMDP-v0'" in printed
    assert "--timesteps is required" not in printed
    with pytest.raises(SystemExit) as error:
        main(["sweep", "DPG", "ToyMDP-v0", "--grid", "behaviour_std=0.1,O.2", "--out", str(tmp_path)])
    assert error.value.code == 2 and "'O.2' is not a number or one of ['adaptive'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["train", "DPG", "ToyMDP-v0", "--param", "behaviour_std=high", "--out", str(tmp_path)])
    assert "'high' is not a number" in capsys.readouterr().err
    with pytest.raises(SystemExit) as error:
        main(["sweep", "DPG", "ToyMDP-v0", "--grid", "critic_ridg=0.1,0.2", "--out", str(tmp_path)])
    printed = capsys.readouterr().err
    assert error.value.code == 2 and "['critic_ridg'] is not an argument of DPG" in printed
    assert "'critic_ridg' -> 'critic_ridge'" in printed
    with pytest.raises(SystemExit) as error:
        main(["train", "SPG", "ToyMDP-v0", "--param", "behaviour_sd=0.2", "--out", str(tmp_path)])
    assert error.value.code == 2 and "'behaviour_sd' -> 'behaviour_std'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as error:
        main(["train", "NDPG", "ToyMDP-v0", "--param", "policy_kwargs={'feature': 'rbf'}", "--out", str(tmp_path)])
    assert error.value.code == 2 and "'feature' -> 'features'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # every error came before a run
    with pytest.raises(SystemExit) as error:
        main(["train", "DPG", "ToyMDP-v0", "--timesteps", "0", "--out", str(tmp_path)])
    assert error.value.code == 2 and "--timesteps must be at least 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as error:
        main(["train", "DPG", "ToyMDP-v0", "--reference", "optimum=high", "--out", str(tmp_path)])
    assert error.value.code == 2 and "--reference 'optimum=high' must be a number" in capsys.readouterr().err
    with pytest.raises(SystemExit) as error:
        main(["reproduce", "4-22", "--as-published", "--quick", "--out", str(tmp_path)])
    assert error.value.code == 2 and "do not apply to --as-published" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # these errors came before a run, too
    with pytest.raises(SystemExit) as error:
        main(["plot", str(tmp_path / "missing")])
    assert error.value.code == 2 and "missing" in capsys.readouterr().err
    with pytest.raises(SystemExit) as error:
        main(["sweep", "DPG", "ToyMDP-v0", "--seeds", "0"])
    assert error.value.code == 2 and "--seeds" in capsys.readouterr().err


def test_config_file(tmp_path):
    config = tmp_path / "hyperparams.yml"
    evaluation = "  callback:\n    - sb3_dpg.common.callbacks.GreedyEvalCallback: {n_eval_episodes: 2}\n"
    config.write_text(f"ToyMDP-v0:\n  n_timesteps: 60\n  policy: LinearPolicy\n  behaviour_std: 0.2\n{evaluation}")
    out = tmp_path / "out"
    assert (
        main(["train", "DPG", "ToyMDP-v0", "--seeds", "1", "--config", str(config), "--workers", "1", "--out", str(out)]) == 0
    )
    results = load_results(out)
    assert results["trial"].max() == 3 and (results["behaviour_std"] == 0.2).all()
    assert (results["n_eval_episodes"] == 2).all()  # the file's GreedyEvalCallback setting, a run parameter


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("Pendulm-v1:\n  n_timesteps: 1000\n", "the keys ['Pendulm-v1'] look like env ids"),
        ("Pendulum-v1:\n  n_timesteps: 1000\n  critic_windw: 3\n", "['critic_windw'] is not an argument of NDPG"),
        (
            'Pendulum-v1:\n  n_timesteps: 1000\n  policy_kwargs: "dict(net_arch=[64, 64])"\n',
            "policy_kwargs ['net_arch'] is not an argument of LinearDeterministicPolicy",
        ),
    ],
    ids=["keyed-by-a-mistyped-env", "a-mistyped-argument", "a-network-argument"],
)
def test_a_config_file_with_a_mistyped_key_is_a_usage_error(tmp_path, capsys, text, message):
    config = tmp_path / "hyperparams.yml"
    config.write_text(text)
    with pytest.raises(SystemExit) as error:
        main(["train", "NDPG", "Pendulum-v1", "--config", str(config), "--out", str(tmp_path / "out")])
    printed = capsys.readouterr().err
    assert error.value.code == 2 and message in printed and "--timesteps is required" not in printed
    assert not (tmp_path / "out").exists()


def test_a_config_file_that_is_not_yaml_is_a_usage_error(tmp_path, capsys):
    config = tmp_path / "hyperparams.yml"
    config.write_text("ToyMDP-v0:\n  behaviour_std: [0.2\n")
    with pytest.raises(SystemExit) as error:
        main(["train", "DPG", "ToyMDP-v0", "--config", str(config), "--out", str(tmp_path / "out")])
    assert error.value.code == 2 and f"--config {config}" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_reproduce_passes_its_options_and_rejects_unknown_figures(tmp_path, monkeypatch, capsys):
    from sb3_dpg.experiments import figures

    calls = []
    failed = {"4-5": 0, "4-22": 2, "all": 0}

    def fake_reproduce(figure, out_dir, **options):
        calls.append((figure, out_dir, options))
        return {"figure": figure, "failed": failed[figure]}

    monkeypatch.setattr(figures, "reproduce", fake_reproduce)
    assert main(["reproduce", "4-5", "--out", str(tmp_path), "--seeds", "3", "--quick", "--force"]) == 0
    assert calls == [("4-5", tmp_path, {"seeds": 3, "workers": None, "quick": True, "force": True})]
    assert main(["reproduce", "4-22", "--out", str(tmp_path)]) == 1  # runs failed: a non-zero exit
    # Figure ids are normalised as the recipes' lookup does it.
    assert main(["reproduce", "Fig-4-5", "--out", str(tmp_path)]) == 0 and calls[-1][0] == "4-5"
    assert main(["reproduce", "ALL", "--out", str(tmp_path)]) == 0 and calls[-1][0] == "all"

    with pytest.raises(SystemExit) as error:
        main(["reproduce", "9-99"])
    assert error.value.code == 2 and "Unknown figure '9-99'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["reproduce"])
    assert "FIGURE to reproduce is required" in capsys.readouterr().err
    assert len(calls) == 4


def test_reproduce_exits_with_one_when_runs_fail(tmp_path, monkeypatch, capsys):
    # A recipe whose runs all raise: reproduce reports them and the command fails.
    from sb3_dpg.experiments import figures

    recipe = figures.get_recipe("4-2")
    broken = figures.FigureRecipe(
        "4-2", recipe.title, recipe.env_id, (figures.Curve("DPG", "DPG", {"behaviour_std": -1.0}),), 1, 2, 20, thesis="x"
    )
    monkeypatch.setattr(figures, "get_recipe", lambda figure: broken)
    assert main(["reproduce", "4-2", "--out", str(tmp_path / "fig"), "--workers", "1", "--quick"]) == 1
    captured = capsys.readouterr()
    assert "FAILED: ValueError" in captured.out and "every run failed" in captured.err


@pytest.mark.parametrize("command", ["train", "sweep", "plot", "reproduce", "tune", "zoo"])
def test_help(command, capsys):
    with pytest.raises(SystemExit) as error:
        build_parser().parse_args([command, "--help"])
    assert error.value.code == 0 and f"sb3-dpg {command}" in capsys.readouterr().out


def test_zoo_passes_the_rest_of_the_command_line_to_rl_zoo3(monkeypatch):
    rl_zoo3_plugin = pytest.importorskip("sb3_dpg.experiments.rl_zoo3_plugin")
    calls = []
    monkeypatch.setattr(rl_zoo3_plugin, "main", calls.append)
    argv = ["train", "--algo", "andpg", "--env", "GridWorldMDP-v0", "-f", "logs", "-params", "behaviour_std:0.2"]
    assert main(["zoo", *argv]) == 0
    assert calls == [argv]


def test_train_reads_a_shipped_zoo_file_with_a_policy_kwargs_string(tmp_path):
    # rl-zoo files write policy_kwargs as a Python expression string; --config must evaluate it.
    config = resources.files("sb3_dpg.zoo_configs") / "ndpg.yml"
    out = tmp_path / "zoo"
    argv = ["train", "NDPG", "GridWorldMDP-v0", "--config", str(config), "--seeds", "1", "--timesteps", "100"]
    code = main([*argv, "--out", str(out), "--no-save", "--workers", "1"])
    assert code == 0
    # The entry's string "dict(features='rbf', features_kwargs=dict(n_centres=5), init_scale=0.0)", evaluated.
    results = load_results(out)
    assert (results["policy_kwargs.features"] == "rbf").all()
    assert (results["policy_kwargs.features_kwargs.n_centres"] == 5).all()


def test_reproduce_as_published_runs_the_authors_procedure(tmp_path: Path) -> None:
    out = tmp_path / "as-published"
    assert main(["reproduce", "4-22", "--as-published", "--seeds", "1", "--workers", "1", "--out", str(out)]) == 0
    assert (out / "summary.csv").is_file() and (out / "results.csv").is_file()
    results = pd.read_csv(out / "results.csv")
    # The author's procedure records the estimate before learning as trial 0; one curve per Figure 4-22 label.
    assert (results.groupby("label")["trial"].min() == 0).all() and set(results["label"]) == set(FIGURE_4_22)


def test_reproduce_as_published_rejects_a_figure_without_a_recipe(capsys) -> None:
    with pytest.raises(SystemExit) as error:
        main(["reproduce", "4-1", "--as-published"])
    assert error.value.code == 2 and "no as-published recipe for figure '4-1'" in capsys.readouterr().err
