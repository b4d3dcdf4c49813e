"""Tests of the rl_zoo3 integration (sb3_dpg.experiments.rl_zoo3_plugin) with the shipped zoo configs."""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import numpy as np
import optuna
import pytest
import yaml

pytest.importorskip("rl_zoo3")

from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
from rl_zoo3.utils import ALGOS

from sb3_dpg import ALGORITHMS, NDPG
from sb3_dpg.common.step_rules import STEP_RULE_SEARCH_SPACES
from sb3_dpg.experiments import rl_zoo3_plugin, zoo
from sb3_dpg.experiments.tuning import convert_params

ZOO_ALGORITHMS = tuple(name.lower() for name in ALGORITHMS)
PLUGIN = [sys.executable, "-m", "sb3_dpg.experiments.rl_zoo3_plugin"]
# ``sb3-dpg zoo`` is the same entry point behind the package's one command line.
SB3_DPG_ZOO = [sys.executable, "-m", "sb3_dpg.experiments.cli", "zoo"]


@pytest.fixture(autouse=True)
def registered() -> None:
    rl_zoo3_plugin.register_algorithms()


@dataclasses.dataclass
class PluginRun:
    """A plugin process with the files its output goes to (files, not pipes, so that a chatty process
    never blocks while another one is awaited)."""

    process: subprocess.Popen[str]
    stdout: IO[str]
    stderr: IO[str]


def start_plugin(*arguments: str, cwd: Path, command: Sequence[str] = tuple(PLUGIN)) -> PluginRun:
    """Start the plugin's entry point (or ``command``) in a fresh interpreter, as a user would."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    stdout, stderr = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
    process = subprocess.Popen([*command, *arguments], cwd=cwd, env=env, stdout=stdout, stderr=stderr, text=True)
    return PluginRun(process, stdout, stderr)


def finish(run: PluginRun) -> str:
    """:return: the standard output of a plugin process that must succeed"""
    run.process.wait(timeout=300)
    output = []
    for stream in (run.stdout, run.stderr):
        stream.seek(0)
        output.append(stream.read())
        stream.close()
    assert run.process.returncode == 0, output[0][-3000:] + output[1][-3000:]
    return output[0]


def test_register_algorithms_fills_rl_zoo_tables() -> None:
    rl_zoo3_plugin.register_algorithms()  # a second registration is harmless
    for name, cls in ALGORITHMS.items():
        assert ALGOS[name.lower()] is cls
        assert callable(HYPERPARAMS_SAMPLER[name.lower()])
        assert HYPERPARAMS_CONVERTER[name.lower()] is convert_params
    assert ALGOS["ppo"].__name__ == "PPO"  # rl-zoo's own entries are kept


def rl_zoo_hyperparams(algorithm: str, env_id: str, tmp_path: Path) -> tuple[dict, ExperimentManager]:
    """Read and preprocess an entry exactly as rl-zoo's ExperimentManager does before building a model."""
    with rl_zoo3_plugin.shipped_conf_file(algorithm) as path:
        manager = ExperimentManager(argparse.Namespace(), algorithm, env_id, str(tmp_path), config=str(path), verbose=0)
        hyperparams, _ = manager.read_hyperparameters()
        processed, *_ = manager._preprocess_hyperparams(hyperparams)
    return processed, manager


@pytest.mark.parametrize("env_id", zoo.available_env_ids("dpg"))
@pytest.mark.parametrize("algorithm", ZOO_ALGORITHMS)
def test_rl_zoo_preprocessing_gives_the_zoo_kwargs(
    algorithm: str, env_id: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    hyperparams, manager = rl_zoo_hyperparams(algorithm, env_id, tmp_path)
    config = zoo.load_config(algorithm, env_id)
    assert hyperparams == config.model_kwargs
    assert manager.n_timesteps == config.n_timesteps and manager.n_envs == config.n_envs
    # rl-zoo's model construction: ALGOS[algo](env=..., tensorboard_log=..., seed=..., verbose=..., device=..., **hyperparams)
    model = ALGOS[algorithm](
        env=config.make_env(seed=0), tensorboard_log=None, seed=0, verbose=0, device="auto", **hyperparams
    )
    assert type(model).__name__ == algorithm.upper()


@pytest.mark.parametrize("algorithm", ZOO_ALGORITHMS)
def test_rl_zoo_sampler_output_is_what_the_converter_rebuilds(algorithm: str) -> None:
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0), direction="maximize")
    trial = study.ask()
    sampled = HYPERPARAMS_SAMPLER[algorithm](trial, 1, 1, {})
    assert sampled == HYPERPARAMS_CONVERTER[algorithm](trial.params)
    model = zoo.load_config(algorithm, "ToyMDP-v0").make_model(seed=0, **sampled)
    model.learn(1)
    assert np.all(np.isfinite(model.policy.theta))


def test_main_passes_the_shipped_conf_file_unless_given(monkeypatch: pytest.MonkeyPatch) -> None:
    import rl_zoo3.train

    seen: list[list[str]] = []

    def fake_train() -> None:
        argv = list(sys.argv)
        seen.append(argv)
        conf = argv[argv.index("--conf-file") + 1] if "--conf-file" in argv else argv[argv.index("-conf") + 1]
        assert os.path.isfile(conf)

    monkeypatch.setattr(rl_zoo3.train, "train", fake_train)
    rl_zoo3_plugin.main(["train", "--algo", "andpg", "--env", "ToyMDP-v0"])
    assert seen[-1][-2:] == ["--conf-file", str(zoo.config_file("andpg"))]
    rl_zoo3_plugin.main(["train", "--algo", "andpg", "--env", "ToyMDP-v0", "-conf", __file__])
    assert seen[-1][1:] == ["--algo", "andpg", "--env", "ToyMDP-v0", "-conf", __file__]


def test_an_unknown_script_is_named_with_the_choices(capsys: pytest.CaptureFixture[str]) -> None:
    from sb3_dpg.experiments.cli import main as cli_main

    with pytest.raises(SystemExit, match="Unknown rl_zoo3 script 'tran': choose one of train, enjoy"):
        rl_zoo3_plugin.main(["tran", "--algo", "ndpg"])
    with pytest.raises(SystemExit) as error:
        cli_main(["zoo", "tran", "--algo", "ndpg"])
    assert error.value.code == 2 and "invalid choice: 'tran'" in capsys.readouterr().err


@pytest.fixture(scope="module")
def zoo_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """
    A short rl-zoo training run of NDPG on the Toy MDP (10 trials, through ``sb3-dpg zoo``) and a
    2-trial ``-optimize`` run in a journal file (through the plugin module), started together to use
    both cores.
    """
    train_folder = tmp_path_factory.mktemp("zoo_train")
    optimize_folder = tmp_path_factory.mktemp("zoo_optimize")
    storage = optimize_folder / "optuna" / "ndpg_toy.log"
    train = start_plugin(
        "train", "--algo", "ndpg", "--env", "ToyMDP-v0", "--n-timesteps", "200", "-f", str(train_folder),
        "--seed", "0", "--eval-freq", "100", "--eval-episodes", "2", "--verbose", "0",
        cwd=train_folder, command=SB3_DPG_ZOO,
    )  # fmt: skip
    optimize = start_plugin(
        "train", "--algo", "ndpg", "--env", "ToyMDP-v0", "--n-timesteps", "100", "-f", str(optimize_folder),
        "-optimize", "--n-trials", "2", "--sampler", "random", "--pruner", "none", "--no-optim-plots",
        "--storage", str(storage), "--study-name", "ndpg-toy", "--seed", "0", "--verbose", "0",
        "--eval-episodes", "2",
        cwd=optimize_folder,
    )  # fmt: skip
    finish(train)
    finish(optimize)
    return {"train": train_folder, "optimize": optimize_folder, "storage": storage}


def test_rl_zoo_train_saves_model_config_and_evaluations(zoo_runs: dict[str, Path]) -> None:
    run_dir = zoo_runs["train"] / "ndpg" / "ToyMDP-v0_1"
    assert (run_dir / "ToyMDP-v0.zip").is_file()
    assert (run_dir / "best_model.zip").is_file()
    evaluations = np.load(run_dir / "evaluations.npz")
    assert list(evaluations["timesteps"]) == [100, 200]
    with open(run_dir / "ToyMDP-v0" / "config.yml") as file:
        saved = dict(yaml.load(file, Loader=yaml.UnsafeLoader))
    assert saved == zoo.load_hyperparams("ndpg", "ToyMDP-v0")

    model = NDPG.load(run_dir / "ToyMDP-v0.zip")
    assert model.num_timesteps == 200 and model.n_trials == 10
    assert np.linalg.norm(model.policy.theta) > 0
    # The file's callback entry (the greedy evaluation every trial) is rl-zoo's: saved with the run's config.
    assert saved["callback"] == [{"sb3_dpg.common.callbacks.GreedyEvalCallback": {"eval_freq": 1, "n_eval_episodes": 10}}]


def test_rl_zoo_enjoy_loads_the_trained_agent(zoo_runs: dict[str, Path]) -> None:
    enjoy = start_plugin(
        "enjoy", "--algo", "ndpg", "--env", "ToyMDP-v0", "-f", str(zoo_runs["train"]), "--no-render", "-n", "40",
        "--deterministic",
        cwd=zoo_runs["train"],
    )  # fmt: skip
    stdout = finish(enjoy)
    assert "Loading latest experiment, id=1" in stdout
    assert "2 Episodes" in stdout and "Mean reward:" in stdout


def test_rl_zoo_optimize_shares_a_journal_study(zoo_runs: dict[str, Path]) -> None:
    storage, folder = zoo_runs["storage"], zoo_runs["optimize"]
    journal = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(storage)))
    study = optuna.load_study(study_name="ndpg-toy", storage=journal)
    complete = study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    assert len(complete) == 2
    assert all(np.isfinite(trial.value) for trial in complete)
    assert list((folder / "ndpg").glob("report_ToyMDP-v0_2-trials-100-random-none_*.csv"))

    # rl-zoo's --trial-id path rebuilds the constructor arguments with our converter.
    manager = ExperimentManager(argparse.Namespace(), "ndpg", "ToyMDP-v0", str(folder), verbose=0)
    loaded = manager.load_trial(str(storage), "ndpg-toy", trial_id=1)
    assert loaded == convert_params(study.trials[1].params)
    step_rule = NDPG.default_step_rule  # the rule the study tunes
    assert loaded["step_rule"] == step_rule and set(loaded["step_rule_kwargs"]) == set(STEP_RULE_SEARCH_SPACES[step_rule])
