"""Tests of the experiment tooling: runs, sweeps (resume, failures, parallelism) and plots."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from sb3_dpg import NDPG
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.experiments.configurations import FIGURE_4_22
from sb3_dpg.experiments.plotting import (
    TOY_MDP_REFERENCE_LEVELS,
    bootstrap_ci,
    learning_curve_table,
    plot_learning_curves,
    summary_table,
)
from sb3_dpg.experiments.results import flatten_params, load_results
from sb3_dpg.experiments.runner import RunSpec, default_total_timesteps, merge_params, resolve_algorithm, run
from sb3_dpg.experiments.sweep import (
    COMBINED_CSV,
    ProgressPrinter,
    expand_grid,
    failed_run_ids,
    failure_file,
    grid_specs,
    retry_failed,
    run_file,
    run_sweep,
    set_dotted,
)

# 5 trials of 20 steps on the Toy MDP, 2 greedy episodes per evaluation: a run takes ~0.05 s.
TINY = dict(total_timesteps=100, params={"n_eval_episodes": 2})
FLAKY_MARKER = "SB3_DPG_TEST_FLAKY_MARKER"


def make_flaky_env(**kwargs):
    """The Toy MDP, except that construction fails while the marker file exists."""
    if Path(os.environ[FLAKY_MARKER]).exists():
        raise OSError("simulated transient failure")
    return gym.make("ToyMDP-v0", **kwargs)


if "FlakyToyMDP-v0" not in gym.registry:
    gym.register("FlakyToyMDP-v0", entry_point=make_flaky_env)


def tiny_spec(**overrides) -> RunSpec:
    fields = dict(algorithm="NDPG", env_id="ToyMDP-v0", seed=0, **TINY)
    return RunSpec(**{**fields, **overrides})


# ---------------------------------------------------------------------- runner


def test_run_id_is_a_stable_hash_of_the_content():
    spec = tiny_spec(params={"n_eval_episodes": 2, "step_rule_kwargs": {"radius": 0.2, "decay_trials": 50}})
    same = tiny_spec(params={"step_rule_kwargs": {"decay_trials": 50, "radius": 0.2}, "n_eval_episodes": 2}, label="a label")
    assert spec.run_id == same.run_id  # key order and the label do not matter
    assert spec.run_id != tiny_spec(seed=1).run_id
    assert spec.run_id != tiny_spec(algorithm="DPG").run_id
    assert RunSpec.from_dict(spec.to_dict()) == spec
    assert (
        tiny_spec(env_kwargs={"blob_weights": (0.3, 0.2, 0.2)}).run_id
        == tiny_spec(env_kwargs={"blob_weights": [0.3, 0.2, 0.2]}).run_id
    )
    assert len(spec.run_id) == 12 and int(spec.run_id, 16) >= 0


def test_run_spec_rejects_bad_input():
    with pytest.raises(ValueError, match="Unknown algorithm"):
        tiny_spec(algorithm="PPO")
    with pytest.raises(ValueError, match="seed"):
        tiny_spec(params={"seed": 3})
    with pytest.raises(ValueError, match="total_timesteps"):
        tiny_spec(total_timesteps=0)
    # An argument the algorithm does not take fails here, not in every run; SPG's policy_std is not DPG's.
    with pytest.raises(ValueError, match=r"\['policy_std'\] is not an argument of DPG"):
        tiny_spec(algorithm="DPG", params={"policy_std": 0.3})
    # So does a policy argument the linear policy does not take.
    with pytest.raises(ValueError, match=r"The params of DPG: policy_kwargs \['net_arch'\] is not an argument"):
        tiny_spec(algorithm="DPG", params={"policy_kwargs": {"net_arch": [64]}})
    assert tiny_spec(algorithm="SPG", params={"policy_std": 0.3, "n_eval_episodes": 2}).params["policy_std"] == 0.3
    # The evaluation's settings are accepted there, so a mistyped one is pointed to them too.
    with pytest.raises(ValueError, match=r"did you mean: 'n_eval_episode' -> 'n_eval_episodes'"):
        tiny_spec(params={"n_eval_episode": 2})
    # So does a step-rule keyword the rule does not take; a Figure 4-22 label's own rule counts.
    with pytest.raises(ValueError, match=r"do not fit step_rule='trust_region'.*'a'"):
        tiny_spec(algorithm="DPG", params={"step_rule_kwargs": {"a": 2.0}})
    assert tiny_spec(algorithm="DPG momentum", params={"step_rule_kwargs": {"b": 10.0}}).params["step_rule_kwargs"]


def test_resolve_algorithm_accepts_classes_and_figure_labels():
    assert resolve_algorithm("NDPG") == ("NDPG", {})
    assert resolve_algorithm("ndpg") == ("NDPG", {})
    assert resolve_algorithm("DPG σ=0") == ("DPG", FIGURE_4_22["DPG σ=0"][1])
    assert resolve_algorithm("DPG σ=0")[1]["behaviour_std"] == 0.0
    algorithm, kwargs = resolve_algorithm("DPG momentum")
    merged = merge_params(kwargs, {"step_rule_kwargs": {"b": 10.0}})
    assert algorithm == "DPG" and merged["step_rule"] == "momentum"
    # The deep merge replaces b and keeps the configuration's other step-rule settings.
    assert merged["step_rule_kwargs"] == {**kwargs["step_rule_kwargs"], "b": 10.0}
    assert "momentum" in merged["step_rule_kwargs"]


def test_thesis_budgets():
    assert default_total_timesteps("ToyMDP-v0") == 200 * 20
    assert default_total_timesteps("GridWorldMDP-v0") == 500 * 50
    assert default_total_timesteps("CartPoleMDP-v0") == 1800 * 100
    assert default_total_timesteps("ToyMDP-v0", {"n_episodes": 2}) == 200 * 40
    assert default_total_timesteps("ToyMDP-v0", {"n_steps": 10}) == 200 * 10
    assert default_total_timesteps("Pendulum-v1") is None
    # Parallel envs: a trial is ⌈n_episodes / n_envs⌉ rounds of n_envs episodes.
    assert default_total_timesteps("ToyMDP-v0", {}, n_envs=4) == 200 * 80
    assert default_total_timesteps("ToyMDP-v0", {"n_episodes": 6}, n_envs=4) == 200 * 160
    assert default_total_timesteps("ToyMDP-v0", {"n_steps": 10}, n_envs=3) == 200 * 30


def test_a_run_on_several_envs_makes_the_thesis_trials():
    spec = grid_specs("NDPG", "ToyMDP-v0", seeds=1, n_envs=4, params={"n_eval_episodes": 2})[0]
    result = run(spec)
    assert [row["trial"] for row in result.rows] == list(range(1, 201))
    assert result.rows[-1]["timesteps"] == spec.total_timesteps == 200 * 80


def test_run_matches_the_model_and_saves_model_and_monitor(tmp_path):
    spec = tiny_spec(params={"n_eval_episodes": 2, "behaviour_std": 0.3})
    result = run(spec, out_dir=tmp_path, save_model=True, save_monitor=True)

    # n_eval_episodes is the run's GreedyEvalCallback's, not a constructor argument.
    evaluation = GreedyEvalCallback(n_eval_episodes=2)
    direct = NDPG("ToyMDP-v0", seed=0, behaviour_std=0.3).learn(100, callback=evaluation)
    assert [row["discounted_return"] for row in result.rows] == [e["discounted_return"] for e in evaluation.history]
    assert [row["trial"] for row in result.rows] == [1, 2, 3, 4, 5]
    first = result.rows[0]
    assert first["run_id"] == spec.run_id and first["config"] == spec.config
    assert (first["algorithm"], first["env"], first["seed"], first["behaviour_std"]) == ("NDPG", "ToyMDP-v0", 0, 0.3)
    assert list(first) == result.fieldnames

    assert result.model_path == tmp_path / "models" / f"{spec.run_id}.zip"
    loaded = NDPG.load(result.model_path)
    np.testing.assert_array_equal(loaded.policy.theta, direct.policy.theta)
    monitor = pd.read_csv(result.monitor_path, skiprows=1)
    assert len(monitor) == 5 and (monitor["l"] == 20).all()


def test_run_of_a_figure_label_applies_its_configuration():
    result = run(tiny_spec(algorithm="NDPG σ=0"))
    evaluation = GreedyEvalCallback(n_eval_episodes=2)
    NDPG("ToyMDP-v0", seed=0, **FIGURE_4_22["NDPG σ=0"][1]).learn(100, callback=evaluation)
    assert result.final_return == evaluation.history[-1]["discounted_return"]


# ---------------------------------------------------------------------- grids


def test_expand_grid_is_the_product_with_dotted_keys():
    points = expand_grid({"behaviour_std": [0.1, 0.2], "step_rule_kwargs.b": [10, 50]})
    assert points == [
        {"behaviour_std": 0.1, "step_rule_kwargs": {"b": 10}},
        {"behaviour_std": 0.1, "step_rule_kwargs": {"b": 50}},
        {"behaviour_std": 0.2, "step_rule_kwargs": {"b": 10}},
        {"behaviour_std": 0.2, "step_rule_kwargs": {"b": 50}},
    ]
    assert expand_grid({}) == [{}]
    with pytest.raises(ValueError, match="non-empty sequence"):
        expand_grid({"behaviour_std": []})
    assert flatten_params(points[0]) == {"behaviour_std": 0.1, "step_rule_kwargs.b": 10}


def test_grid_points_do_not_share_a_dict_value():
    grid = {"step_rule_kwargs": [{"a": 1}], "step_rule_kwargs.b": [10, 50]}
    assert expand_grid(grid) == [{"step_rule_kwargs": {"a": 1, "b": 10}}, {"step_rule_kwargs": {"a": 1, "b": 50}}]
    assert grid["step_rule_kwargs"] == [{"a": 1}]  # the caller's grid is left as it was
    params = {}
    set_dotted(params, "step_rule_kwargs.b", 50)
    set_dotted(params, "step_rule_kwargs", {"a": 2})
    assert params == {"step_rule_kwargs": {"b": 50, "a": 2}}


def test_grid_specs_label_what_varies():
    params = {"step_rule": "decay", "step_rule_kwargs": {"a": 2}}
    specs = grid_specs("DPG", "ToyMDP-v0", {"step_rule_kwargs.b": [10, 50]}, seeds=3, params=params)
    assert len(specs) == 6 and [spec.seed for spec in specs] == [0, 1, 2, 0, 1, 2]
    assert specs[0].params == {"step_rule": "decay", "step_rule_kwargs": {"a": 2, "b": 10}}
    assert specs[0].config == "step_rule_kwargs.b=10"
    assert specs[0].total_timesteps == 4000  # the thesis budget
    several = grid_specs(["DPG", "NDPG"], "ToyMDP-v0", seeds=1, total_timesteps=100)
    assert [spec.config for spec in several] == ["DPG", "NDPG"]
    with pytest.raises(ValueError, match="total_timesteps is required"):
        grid_specs("DPG", "Pendulum-v1")
    with pytest.raises(ValueError, match="Unknown env id 'GridWorld-v0'; did you mean 'GridWorldMDP-v0'"):
        grid_specs("DPG", "GridWorld-v0")


# ---------------------------------------------------------------------- sweeps


def test_sweep_writes_tidy_csvs_and_resumes_only_missing_runs(tmp_path):
    specs = grid_specs("NDPG", "ToyMDP-v0", {"behaviour_std": [0.2, 0.4]}, seeds=2, **TINY)
    first = run_sweep(specs, tmp_path, n_workers=1)
    ids = [spec.run_id for spec in specs]
    assert sorted(first.completed) == sorted(ids) and not first.skipped and not first.failed
    combined = load_results(tmp_path)
    assert sorted(combined["run_id"].unique()) == sorted(ids)
    assert len(combined) == 4 * 5 and set(combined["behaviour_std"]) == {0.2, 0.4}

    # An interrupted sweep: one run's output is missing. Only that run executes again.
    run_file(tmp_path, ids[2]).unlink()
    second = run_sweep(specs, tmp_path, n_workers=1)
    assert second.executed == [ids[2]] and sorted(second.skipped) == sorted(ids[:2] + ids[3:])
    pd.testing.assert_frame_equal(
        load_results(tmp_path).sort_values(["run_id", "trial"]).reset_index(drop=True),
        combined.sort_values(["run_id", "trial"]).reset_index(drop=True),
    )
    assert run_sweep(specs, tmp_path, n_workers=1).executed == []
    assert sorted(run_sweep(specs, tmp_path, n_workers=1, resume=False).executed) == sorted(ids)


def test_the_table_of_a_sweep_holds_its_own_runs_only(tmp_path):
    # Two settings into one folder: their labels are the same (only a grid's values name a curve).
    def specs(sigma: float, seeds: int) -> list[RunSpec]:
        params = {**TINY["params"], "behaviour_std": sigma}
        return grid_specs("NDPG", "ToyMDP-v0", seeds=seeds, total_timesteps=100, params=params)

    run_sweep(specs(0.1, 2), tmp_path, n_workers=1)
    second = specs(0.4, 3)
    run_sweep(second, tmp_path, n_workers=1)
    assert sorted(load_results(tmp_path)["run_id"].unique()) == sorted(spec.run_id for spec in second)


def test_a_sweep_whose_runs_all_fail_leaves_no_table_of_earlier_ones(tmp_path, monkeypatch):
    marker = tmp_path / "fail-now"
    monkeypatch.setenv(FLAKY_MARKER, str(marker))
    specs = [tiny_spec(env_id="FlakyToyMDP-v0")]
    run_sweep(specs, tmp_path / "out", n_workers=1)
    assert (tmp_path / "out" / COMBINED_CSV).is_file()
    marker.touch()
    result = run_sweep(specs, tmp_path / "out", n_workers=1, resume=False)
    assert result.failed == [specs[0].run_id] and not (tmp_path / "out" / COMBINED_CSV).exists()


def test_a_failing_run_is_recorded_and_does_not_stop_the_others(tmp_path, capsys):
    specs = grid_specs("DPG", "ToyMDP-v0", {"behaviour_std": [0.3, -1.0]}, seeds=2, **TINY)
    bad = [spec.run_id for spec in specs if spec.params["behaviour_std"] < 0]
    result = run_sweep(specs, tmp_path, n_workers=1, on_outcome=ProgressPrinter())
    assert sorted(result.failed) == sorted(bad) and len(result.completed) == 2
    # One line per run: the final return of a finished one, the last line of a failed one's traceback.
    lines = capsys.readouterr().out.splitlines()
    for index, (line, outcome) in enumerate(zip(lines, result.outcomes, strict=True), 1):
        assert line.startswith(f"[{index}/4] behaviour_std={outcome.spec.params['behaviour_std']} seed=")
        if outcome.result is None:
            assert "FAILED: ValueError: behaviour_std" in line
        else:
            assert f"final return {outcome.result.final_return:.3f} in " in line
    assert failed_run_ids(tmp_path) == sorted(bad)
    traceback_text = failure_file(tmp_path, bad[0]).read_text()
    assert "Traceback (most recent call last)" in traceback_text and "behaviour_std" in traceback_text
    assert set(load_results(tmp_path)["behaviour_std"]) == {0.3}

    # A plain rerun leaves failures alone; retry_failed reruns exactly them.
    rerun = run_sweep(specs, tmp_path, n_workers=1)
    assert rerun.executed == [] and sorted(rerun.not_retried) == sorted(bad)
    retried = retry_failed(tmp_path, n_workers=1)
    assert sorted(retried.executed) == sorted(bad) and sorted(retried.failed) == sorted(bad)


def test_retry_failed_recovers_a_transient_failure(tmp_path, monkeypatch):
    marker = tmp_path / "fail-now"
    marker.touch()
    monkeypatch.setenv(FLAKY_MARKER, str(marker))
    specs = [tiny_spec(env_id="FlakyToyMDP-v0"), *grid_specs("NDPG", "ToyMDP-v0", seeds=1, **TINY)]
    flaky = specs[0].run_id
    first = run_sweep(specs, tmp_path / "out", n_workers=1)
    assert first.failed == [flaky] and len(first.completed) == 1
    assert "simulated transient failure" in failure_file(tmp_path / "out", flaky).read_text()

    marker.unlink()
    retried = run_sweep(specs, tmp_path / "out", n_workers=1, retry_failed=True)
    assert retried.completed == [flaky] and retried.skipped == [specs[1].run_id]
    assert failed_run_ids(tmp_path / "out") == [] and run_file(tmp_path / "out", flaky).is_file()
    assert load_results(tmp_path / "out")["run_id"].nunique() == 2


def test_retry_failed_names_the_runs_it_leaves_unstarted(tmp_path):
    done, never_run = grid_specs("DPG", "ToyMDP-v0", seeds=2, **TINY)
    run_sweep([done], tmp_path, n_workers=1)
    retried = run_sweep([done, never_run], tmp_path, n_workers=1, retry_failed=True)
    assert retried.executed == [] and retried.skipped == [done.run_id]
    assert retried.not_started == [never_run.run_id] and not run_file(tmp_path, never_run.run_id).exists()


def _sorted_results(path: Path) -> pd.DataFrame:
    return load_results(path).sort_values(["run_id", "trial"]).reset_index(drop=True)


def test_parallel_workers_give_the_same_numbers(tmp_path):
    specs = grid_specs(["DPG", "NDPG"], "ToyMDP-v0", seeds=2, **TINY)
    serial = run_sweep(specs, tmp_path / "serial", n_workers=1)
    parallel = run_sweep(specs, tmp_path / "parallel", n_workers=2)
    assert sorted(parallel.completed) == sorted(serial.completed)
    pd.testing.assert_frame_equal(_sorted_results(tmp_path / "serial"), _sorted_results(tmp_path / "parallel"))


@pytest.mark.skipif(importlib.util.find_spec("distributed") is None, reason="needs dask[distributed]")
def test_dask_backend_matches_the_local_backend(tmp_path):
    from dask.distributed import Client, LocalCluster

    specs = grid_specs("NDPG", "ToyMDP-v0", {"behaviour_std": [0.3, -1.0]}, seeds=1, **TINY)
    run_sweep(specs, tmp_path / "local", n_workers=1)
    # Threads keep the test fast; pickling the tasks for processes is covered by the local pool test.
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0") as cluster:
        with Client(cluster) as client:
            result = run_sweep(specs, tmp_path / "dask", backend="dask", scheduler=client)
    assert len(result.completed) == 1 and len(result.failed) == 1
    pd.testing.assert_frame_equal(_sorted_results(tmp_path / "local"), _sorted_results(tmp_path / "dask"))
    assert failed_run_ids(tmp_path / "dask") == failed_run_ids(tmp_path / "local")


def test_unknown_backend_is_rejected(tmp_path):
    with pytest.raises(ValueError, match="backend"):
        run_sweep([tiny_spec()], tmp_path, backend="ray")


# ---------------------------------------------------------------------- plots and summaries


def synthetic_results() -> pd.DataFrame:
    # Two configurations, three seeds, four trials; config B is A + 10.
    rows = []
    for config, offset in (("A", 0.0), ("B", 10.0)):
        for seed in range(3):
            for trial in range(1, 5):
                value = offset + trial + seed  # seed spread 0, 1, 2 around the trial
                rows.append(
                    dict(
                        run_id=f"{config}{seed}",
                        config=config,
                        env="ToyMDP-v0",
                        seed=seed,
                        trial=trial,
                        discounted_return=value,
                        behaviour_std=0.1 if config == "A" else 0.2,
                    )
                )
    return pd.DataFrame(rows)


def test_bootstrap_ci():
    low, high = bootstrap_ci(np.array([1.0, 2.0, 3.0, 4.0]))
    assert 1.0 <= low < 2.5 < high <= 4.0
    assert bootstrap_ci(np.array([1.0, 2.0, 3.0, 4.0])) == (low, high)  # seeded: reproducible
    assert bootstrap_ci(np.array([5.0])) == (5.0, 5.0)
    assert bootstrap_ci(np.full(4, 2.5)) == (2.5, 2.5)
    with pytest.raises(ValueError):
        bootstrap_ci(np.array([]))


def test_learning_curve_table_and_summary():
    results = synthetic_results()
    table = learning_curve_table(results)
    assert list(table["group"].unique()) == ["A", "B"] and len(table) == 8
    a = table[table["group"] == "A"]
    np.testing.assert_allclose(a["mean"], [2.0, 3.0, 4.0, 5.0])
    assert (a["ci_low"] < a["mean"]).all() and (a["mean"] < a["ci_high"]).all() and (a["n_seeds"] == 3).all()

    summary = summary_table(results)
    assert list(summary["group"]) == ["A", "B"]
    np.testing.assert_allclose(summary["mean"], [5.0, 15.0])
    np.testing.assert_allclose(summary["std"], [1.0, 1.0])
    assert list(summary["final_trial"]) == [4, 4] and list(summary["n_seeds"]) == [3, 3]
    by_sigma = summary_table(results, group_by="behaviour_std")
    assert list(by_sigma["group"]) == ["behaviour_std=0.1", "behaviour_std=0.2"]


def test_plot_draws_one_curve_per_group_and_the_reference_lines(tmp_path):
    out = tmp_path / "curves" / "plot.png"
    figure = plot_learning_curves(synthetic_results(), reference_levels=TOY_MDP_REFERENCE_LEVELS, out_path=out)
    axes = figure.axes[0]
    labels = [line.get_label() for line in axes.get_lines()]
    assert labels[:2] == ["A", "B"]
    assert labels[2:] == [f"{label} ({value:g})" for label, value in TOY_MDP_REFERENCE_LEVELS.items()]
    np.testing.assert_allclose(axes.get_lines()[1].get_ydata(), [12.0, 13.0, 14.0, 15.0])
    assert [line.get_ydata()[0] for line in axes.get_lines()[2:]] == list(TOY_MDP_REFERENCE_LEVELS.values())
    assert len(axes.collections) == 2  # the confidence bands
    assert out.read_bytes().startswith(b"\x89PNG") and out.stat().st_size > 10_000
    with pytest.raises(ValueError, match="No column"):
        plot_learning_curves(synthetic_results(), group_by="nonexistent")
