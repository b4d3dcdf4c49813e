"""Tests of the control benchmark (benchmarks/control.py) in its quick mode."""

from __future__ import annotations

import csv
import importlib.util
import itertools
import json
import math
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import scipy.stats
from stable_baselines3.common.noise import NormalActionNoise

# The benchmark's peers: sb3-contrib (ARS) and rl_zoo3 come with the bench extra.
pytest.importorskip("sb3_contrib")
pytest.importorskip("rl_zoo3")

REPOSITORY = Path(__file__).resolve().parent.parent


def _load_control() -> ModuleType:
    spec = importlib.util.spec_from_file_location("control_benchmark", REPOSITORY / "benchmarks" / "control.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


control = _load_control()

QUICK_ARGS = ["--quick", "--tasks", "LQR1D-v0,ToyMDPLargeReward-v0", "--algos", "NDPG,ARS", "--seeds", "2"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("control")
    return out, control.main([*QUICK_ARGS, "--out", str(out)])


def test_quick_run_writes_every_output(quick_run: tuple[Path, dict]) -> None:
    out, result = quick_run
    results = out / "control_results"
    for name in ("results.json", "runs.csv", "curves.csv", "summary.csv"):
        assert (results / name).is_file(), name
    assert (out / "BENCHMARKS.md").is_file()
    for task in ("LQR1D-v0", "ToyMDPLargeReward-v0"):
        assert (out / "figures" / f"control-{task}.png").stat().st_size > 10_000
    assert result["meta"]["runs_done"] == 8 and result["meta"]["runs_failed"] == 0
    assert len(list((results / "runs").rglob("*.json"))) == 8


def test_run_records_hold_returns_times_and_curves(quick_run: tuple[Path, dict]) -> None:
    out, _ = quick_run
    runs = json.loads((out / "control_results" / "results.json").read_text())["runs"]
    assert {(run["task"], run["algo"], run["seed"]) for run in runs} == {
        (task, algo, seed) for task in ("LQR1D-v0", "ToyMDPLargeReward-v0") for algo in ("NDPG", "ARS") for seed in (0, 1)
    }
    for run in runs:
        scaled = round(control.TASKS[run["task"]].budget * control.QUICK["budget_scale"])
        assert run["budget"] == max(control.MIN_BUDGET, scaled)
        assert run["timesteps"] >= run["budget"]
        assert len(run["final_returns"]) == control.QUICK["final_episodes"]
        assert run["final_return_mean"] == pytest.approx(np.mean(run["final_returns"]))
        assert run["wall_s"] > 0 and run["cpu_s"] > 0 and run["torch_threads"] == 1
        curve = run["curve"]
        assert curve[0]["timesteps"] == 0
        assert len(curve) == control.QUICK["curve_points"] + 1
        assert all(later["train_wall_s"] >= earlier["train_wall_s"] for earlier, later in itertools.pairwise(curve))
        assert run["family"] == ("peer" if run["algo"] == "ARS" else "sb3-dpg")
        assert run["packages_digest"] == control.packages_digest()


def test_rescaled_returns_are_in_base_units(quick_run: tuple[Path, dict]) -> None:
    out, _ = quick_run
    runs = json.loads((out / "control_results" / "results.json").read_text())["runs"]
    toy = [run for run in runs if run["task"] == "ToyMDPLargeReward-v0"]
    # A Toy MDP episode is 20 rewards of at most 1 + 3 × 0.4; ×100 they would be in the thousands.
    assert all(run["reward_factor"] == 100.0 for run in toy)
    assert all(0 < run["final_return_mean"] <= 20 * 2.2 for run in toy)


def test_lqr_gain_error_is_computed(quick_run: tuple[Path, dict]) -> None:
    out, _ = quick_run
    runs = json.loads((out / "control_results" / "results.json").read_text())["runs"]
    lqr = [run for run in runs if run["task"] == "LQR1D-v0"]
    assert len(lqr) == 4
    for run in lqr:
        assert math.isfinite(run["gain_error"]) and run["gain_error"] >= 0
        assert run["gain_kind"] == ("exact" if run["algo"] == "NDPG" else "fitted")
        assert run["optimal_gain"] == [[pytest.approx(0.6152512, rel=1e-6)]]
        expected = abs(run["gain"][0][0] - run["optimal_gain"][0][0]) / abs(run["optimal_gain"][0][0])
        assert run["gain_error"] == pytest.approx(expected)
    with (out / "control_results" / "summary.csv").open() as file:
        summary = {(row["task"], row["algo"]): row for row in csv.DictReader(file)}
    ndpg_errors = [run["gain_error"] for run in lqr if run["algo"] == "NDPG"]
    assert float(summary[("LQR1D-v0", "NDPG")]["gain_error_mean"]) == pytest.approx(sum(ndpg_errors) / len(ndpg_errors))
    assert summary[("ToyMDPLargeReward-v0", "ARS")]["gain_error_mean"] == ""
    assert summary[("LQR1D-v0", "ARS")]["seeds"] == "2"


def test_report_has_a_table_per_task(quick_run: tuple[Path, dict]) -> None:
    out, _ = quick_run
    text = (out / "BENCHMARKS.md").read_text()
    assert "## LQR1D-v0" in text and "## ToyMDPLargeReward-v0" in text
    assert "gain error" in text and "(exact)" in text and "(fitted)" in text
    assert "rl-zoo default (no entry for LQR1D-v0)" in text
    assert "figures/control-LQR1D-v0.png" in text
    assert f"Installed packages: 1 environment(s) (`{control.packages_digest()}`) over 8 runs." in text


def test_the_report_counts_the_environments_its_runs_come_from() -> None:
    records = [{"packages_digest": "aaa"}, {"packages_digest": "bbb"}, {"packages_digest": "aaa"}, {}]
    assert control.environments_sentence(records) == (
        "Installed packages: 2 environment(s) (`aaa`, `bbb`) over 3 runs; not recorded for 1 runs (made before runs "
        "recorded them)."
    )


def test_rerun_skips_finished_runs(quick_run: tuple[Path, dict]) -> None:
    out, _ = quick_run
    files = sorted((out / "control_results" / "runs").rglob("*.json"))
    before = [path.read_text() for path in files]
    result = control.main([*QUICK_ARGS, "--out", str(out)])
    assert result["meta"]["runs_skipped"] == 8 and result["meta"]["runs_done"] == 0
    assert [path.read_text() for path in files] == before


def test_quick_mode_does_not_write_into_the_repository() -> None:
    args = control.parse_arguments(["--quick", "--tasks", "LQR1D-v0"])
    assert REPOSITORY not in args.docs_dir.parents and REPOSITORY not in args.results_dir.parents
    full = control.parse_arguments([])
    assert full.docs_dir == REPOSITORY / "docs" and full.results_dir == REPOSITORY / "benchmarks" / "control_results"


def test_zoo_hyperparameters_and_their_source() -> None:
    entry, source = control.zoo_entry("TD3", "Pendulum-v1")
    assert source == "rl-zoo Pendulum-v1" and entry["learning_starts"] == 10000
    settings = control.peer_settings(entry, action_dim=1)
    assert isinstance(settings.model_kwargs["action_noise"], NormalActionNoise)
    assert settings.model_kwargs["policy_kwargs"] == {"net_arch": [400, 300]}
    assert "noise_std" not in settings.model_kwargs and "n_timesteps" not in settings.model_kwargs
    assert control.zoo_entry("SAC", "Swimmer-v5")[1] == "rl-zoo Swimmer-v4 (for Swimmer-v5)"
    assert control.zoo_entry("ARS", "LQR1D-v0")[1] == "rl-zoo default (no entry for LQR1D-v0)"
    ars = control.peer_settings(control.zoo_entry("ARS", "Pendulum-v1")[0], action_dim=1)
    assert ars.normalize_kwargs == {"norm_obs": True, "norm_reward": False} and ars.policy == "MlpPolicy"


def test_mean_and_student_t_interval() -> None:
    mean, half_width = control.mean_and_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    # t_{0.975, 4} = 2.7764; s = √2.5
    assert mean == 3.0 and half_width == pytest.approx(2.7764451 * np.sqrt(2.5) / np.sqrt(5), rel=1e-6)
    assert math.isnan(control.mean_and_ci([7.0])[1])


def test_task_and_algorithm_selection() -> None:
    tasks, groups = list(control.TASKS), control.task_groups()
    assert control.select("lqr,Pendulum-v1", tasks, groups, "task") == ["Pendulum-v1", "LQR1D-v0", "LQR2D-v0", "LQR4D-v0"]
    assert control.select("peers", control.ALGORITHM_NAMES, control.ALGORITHM_GROUPS, "algorithm") == ["SAC", "TD3", "ARS"]
    # Every algorithm: the 8 classes, NDPG with 3 fixed σ_β, SPG and NSPG on-policy, and the 3 peers.
    assert len(control.select("all", control.ALGORITHM_NAMES, control.ALGORITHM_GROUPS, "algorithm")) == 16
    assert control.select("spg-on-policy", control.ALGORITHM_NAMES, control.ALGORITHM_GROUPS, "algorithm") == [
        "SPG σ_π=0.5",
        "NSPG σ_π=0.5",
    ]
    assert control.select("fixed-std", control.ALGORITHM_NAMES, control.ALGORITHM_GROUPS, "algorithm") == list(
        control.FIXED_STD_VARIANTS
    )
    with pytest.raises(SystemExit, match="Unknown task"):
        control.select("Nope-v0", tasks, groups, "task")


@pytest.mark.skipif(not control.mujoco_available(), reason="MuJoCo is not installed (the mujoco extra)")
def test_quick_run_on_a_mujoco_task(tmp_path: Path) -> None:
    result = control.main(
        ["--quick", "--tasks", "InvertedPendulum-v5", "--algos", "NDPG,ARS", "--seeds", "1", "--out", str(tmp_path)]
    )
    assert result["meta"]["runs_done"] == 2 and result["meta"]["runs_failed"] == 0
    runs = json.loads((tmp_path / "control_results" / "results.json").read_text())["runs"]
    # InvertedPendulum pays +1 per step alive: every episode returns at least 1.
    assert all(run["final_return_mean"] >= 1 for run in runs)


def test_the_exploration_check_compares_the_default_with_the_best_fixed_std_seed_by_seed() -> None:
    fixed = list(control.FIXED_STD_VARIANTS)

    def runs(task: str, algo: str, values: list[float], key: str) -> list[dict]:
        return [{"task": task, "algo": algo, "seed": seed, key: value} for seed, value in enumerate(values)]

    toy = {"NDPG": [19.0, 19.2, 18.9], fixed[0]: [18.0, 18.1, 17.9], fixed[1]: [19.5, 19.6, 19.5], fixed[2]: [17.0] * 3}
    lqr = {"NDPG": [0.02, 0.01, 0.03], fixed[0]: [0.05] * 3, fixed[1]: [0.01, 0.02, 0.02], fixed[2]: [0.3] * 3}
    records = [record for algo, values in toy.items() for record in runs("ToyMDP-v0", algo, values, "final_return_mean")]
    records += [record for algo, values in lqr.items() for record in runs("LQR1D-v0", algo, values, "gain_error")]
    summary = [
        {"task": task, "algo": algo, f"{key}_mean": float(np.mean(values)), f"{key}_ci95": 0.1, "seeds": 3}
        for task, table, key in (("ToyMDP-v0", toy, "final_return"), ("LQR1D-v0", lqr, "gain_error"))
        for algo, values in table.items()
    ]
    lines = control.exploration_check(summary, records, ["ToyMDP-v0", "LQR1D-v0", "Pendulum-v1"])
    table = [line for line in lines if line.startswith("| ToyMDP") or line.startswith("| LQR1D")]
    # The best fixed σ: the highest return, and on an LQR the smallest gain error.
    assert f"| {fixed[1]} | -0.5 |" in table[0] and f"| {fixed[1]} | +0.00333 |" in table[1]
    # Paired by seed: 0.5 lower on every seed is far beyond noise; the LQR's differences change sign.
    differences = [-0.5, -0.4, -0.6]
    p_toy = scipy.stats.ttest_1samp(differences, 0.0, alternative="less").pvalue
    assert f"| {p_toy:.2g} | worse |" in table[0] and table[1].endswith("| within noise |")
    assert not any(line.startswith("| Pendulum") for line in lines)  # no runs, no row
    assert control.exploration_check(summary[:1], records, ["ToyMDP-v0"]) == []


def test_the_paired_p_value_is_scipys_and_handles_ties() -> None:
    differences = [-0.3, 0.1, -0.5, -0.2]
    expected = scipy.stats.ttest_1samp(differences, 0.0, alternative="less").pvalue
    assert control.paired_p_less(differences) == pytest.approx(expected, rel=1e-12)
    assert math.isnan(control.paired_p_less([0.0, 0.0, 0.0])) and math.isnan(control.paired_p_less([-1.0]))
    assert control.paired_p_less([-0.2, -0.2]) == 0.0 and control.paired_p_less([0.2, 0.2]) == 1.0


def test_the_code_digest_ignores_docstrings_and_comments_but_not_code() -> None:
    code = "def f(x):\n    return x + 1\n"
    documented = 'def f(x):\n    """Add one."""\n    # a comment\n    return x + 1\n'
    changed = "def f(x):\n    return x + 2\n"
    only_a_docstring = 'class A:\n    """A class with nothing else."""\n'
    strip = control._code_without_docstrings
    assert strip(code) == strip(documented) != strip(changed)
    assert strip(only_a_docstring) == strip("class A:\n    pass\n")


def test_the_held_out_study_plans_its_own_tasks_with_the_benchmarks_runs() -> None:
    sys.path.insert(0, str(REPOSITORY / "benchmarks"))
    spec = importlib.util.spec_from_file_location("held_out_benchmark", REPOSITORY / "benchmarks" / "held_out.py")
    assert spec is not None and spec.loader is not None
    held_out = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(held_out)
    specs = held_out.plan(seeds=2, budget=1000)
    assert len(specs) == 2 * len(held_out.TASKS) * (len(held_out.VARIANTS) + 1)
    # Held out: none of its tasks is one the benchmark (and so any default) was chosen on.
    assert not set(held_out.TASKS) & set(control.TASKS)
    import sb3_dpg

    for run in specs:
        if run.algo == "ARS":
            assert run.hyperparameters["policy"] == "LinearPolicy" and run.hyperparameter_source.startswith("rl-zoo")
        else:  # run_one builds the class named by the run's first word, with the variant's settings
            assert run.algo.split(" ")[0] in sb3_dpg.ALGORITHMS
            assert run.hyperparameters == {"policy_kwargs": control.LINEAR, **held_out.VARIANTS[run.algo]}


def test_the_spg_variants_sample_on_policy_from_a_fixed_sigma(tmp_path: Path) -> None:
    (default,) = control.plan(["ToyMDP-v0"], ["SPG"], 1, 0.05, 2, 2, 5)
    (variant,) = control.plan(["ToyMDP-v0"], ["SPG σ_π=0.5"], 1, 0.05, 2, 2, 5)
    assert "behaviour_std" not in default.hyperparameters
    assert variant.hyperparameters == {**default.hyperparameters, "policy_std": 0.5, "behaviour_std": None}
    assert variant.library_digest == default.library_digest and variant.digest != default.digest
    result = control.main(
        ["--quick", "--tasks", "ToyMDP-v0", "--algos", "SPG,SPG σ_π=0.5", "--seeds", "1", "--out", str(tmp_path)]
    )
    runs = json.loads((result["results_dir"] / "results.json").read_text())["runs"]
    default_run, variant_run = sorted(runs, key=lambda run: run["algo"] != "SPG")
    # The same seed and envs, another behaviour noise: other returns.
    assert default_run["final_returns"] != variant_run["final_returns"]
    report = (tmp_path / "BENCHMARKS.md").read_text()
    assert "| SPG σ_π=0.5 | 1 |" in report and "defaults, `policy_std=0.5, behaviour_std=None` (on-policy)" in report


def test_the_scale_check_sets_the_rescaled_returns_against_the_base_mdps_interval() -> None:
    def row(task: str, algo: str, mean: float, ci: float = 0.5, seeds: int = 3) -> dict:
        return {"task": task, "algo": algo, "final_return_mean": mean, "final_return_ci95": ci, "seeds": seeds}

    variant = next(iter(control.VARIANTS))
    summary = [
        row("ToyMDP-v0", "NDPG", 20.0),
        row("ToyMDPSmallReward-v0", "NDPG", 20.4),  # inside [19.5, 20.5]
        row("ToyMDPLargeReward-v0", "NDPG", 18.0),  # outside
        row("ToyMDPWideAction-v0", "NDPG", 19.5, seeds=2),  # on the edge counts as inside
        row("ToyMDP-v0", "SAC", 15.0),
        row("ToyMDP-v0", variant, 20.0),
        row("ToyMDPSmallReward-v0", variant, 20.0),
    ]
    tasks = ["ToyMDP-v0", "ToyMDPSmallReward-v0", "ToyMDPLargeReward-v0", "ToyMDPWideAction-v0", "GridWorldMDP-v0"]
    lines = control.scale_check(summary, tasks, ["NDPG", "SAC", variant])
    assert "| base MDP | algorithm | unscaled | rewards ×0.01 | rewards ×100 | action box ×10 | inside the CI |" in lines
    table = [line for line in lines if line.startswith("| ToyMDP-v0")]
    # SAC has no rescaled run and the variants are left out: one row.
    assert table == ["| ToyMDP-v0 | NDPG | 20 ± 0.5 | 20.4 | **18** | 19.5 (2 seeds) | 2 of 3 |"]
    assert control.scale_check(summary[:1], tasks, ["NDPG"]) == []  # no rescaled run, no section
    assert control.scale_check(summary, ["ToyMDP-v0", "LQR1D-v0"], ["NDPG"]) == []  # no rescaled task reported
