"""Tests of the shipped rl-zoo configurations (zoo_configs/*.yml) and sb3_dpg.experiments.zoo."""

from __future__ import annotations

import inspect
import shutil
import subprocess
import sys
import zipfile
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from sb3_dpg import ALGORITHMS
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.experiments import zoo

ZOO_ALGORITHMS = tuple(name.lower() for name in ALGORITHMS)
ENV_IDS = (
    "ToyMDP-v0",
    "ToyMDPNoBlobs-v0",
    "GridWorldMDP-v0",
    "CartPoleMDP-v0",
    "Pendulum-v1",
    "MountainCarContinuous-v0",
)
ENTRIES = [(algorithm, env_id) for algorithm in ZOO_ALGORITHMS for env_id in ENV_IDS]

# Constructor arguments that the experiment (rl-zoo or zoo.py) supplies, not the file.
SUPPLIED_BY_RUNNER = {"self", "env", "tensorboard_log", "verbose", "seed", "device", "_init_setup_model", "kwargs"}

# Thesis §3.4 protocols: (trials × episodes × horizon) steps and RBF centres per dimension.
THESIS_PROTOCOLS = {
    "ToyMDP-v0": (200 * 20, 20),
    "ToyMDPNoBlobs-v0": (200 * 20, 20),
    "GridWorldMDP-v0": (500 * 50, 5),
    "CartPoleMDP-v0": (1800 * 100, 10),
}

REPO_ROOT = Path(__file__).resolve().parents[1]


def constructor_arguments(cls: type) -> set[str]:
    """:return: every keyword the class's constructor chain accepts, minus what the runner supplies"""
    names: set[str] = set()
    for klass in cls.__mro__:
        if "__init__" in vars(klass) and klass.__module__.startswith("sb3_dpg"):
            names |= set(inspect.signature(klass.__init__).parameters)
    return names - SUPPLIED_BY_RUNNER


def test_config_files_are_package_resources() -> None:
    package = resources.files(zoo.ZOO_CONFIG_PACKAGE)
    shipped = {entry.name for entry in package.iterdir() if entry.name.endswith(".yml")}
    assert shipped == {f"{algorithm}.yml" for algorithm in ZOO_ALGORITHMS}
    for algorithm in ZOO_ALGORITHMS:
        assert zoo.config_file(algorithm).is_file()
        assert zoo.config_file(algorithm.upper()).name == f"{algorithm}.yml"


@pytest.mark.parametrize("algorithm", ZOO_ALGORITHMS)
def test_every_file_covers_the_benchmark_envs(algorithm: str) -> None:
    assert zoo.available_env_ids(algorithm) == list(ENV_IDS)


@pytest.mark.parametrize(("algorithm", "env_id"), ENTRIES)
def test_entry_spells_out_every_constructor_argument(algorithm: str, env_id: str) -> None:
    hyperparams = zoo.load_hyperparams(algorithm, env_id)
    cls = ALGORITHMS[algorithm.upper()]
    assert hyperparams["policy"] == "LinearPolicy"
    assert isinstance(hyperparams["n_timesteps"], int) and hyperparams["n_timesteps"] > 0
    model_keys = set(hyperparams) - set(zoo.EXPERIMENT_KEYS)
    assert model_keys == constructor_arguments(cls)
    assert isinstance(hyperparams["step_rule_kwargs"], dict), "rl-zoo evaluates only policy_kwargs strings"


@pytest.mark.parametrize("env_id", THESIS_PROTOCOLS)
@pytest.mark.parametrize("algorithm", ZOO_ALGORITHMS)
def test_thesis_envs_use_the_thesis_protocol(algorithm: str, env_id: str) -> None:
    config = zoo.load_config(algorithm, env_id)
    n_timesteps, n_centres = THESIS_PROTOCOLS[env_id]
    assert config.n_timesteps == n_timesteps
    assert config.model_kwargs["n_episodes"] == 1
    assert config.model_kwargs["policy_kwargs"]["features_kwargs"]["n_centres"] == n_centres


def _state(value: object) -> object:
    # The configuration of a step rule as plain data, for comparing two rules.
    if hasattr(value, "__dict__"):
        return {type(value).__name__: {key: _state(item) for key, item in vars(value).items()}}
    return value


def constructor_defaults(cls: type) -> dict[str, object]:
    """:return: the default of every constructor argument, from the class that declares it last"""
    defaults: dict[str, object] = {}
    for klass in cls.__mro__:
        if "__init__" in vars(klass) and klass.__module__.startswith("sb3_dpg"):
            for name, parameter in inspect.signature(klass.__init__).parameters.items():
                if parameter.default is not inspect.Parameter.empty:
                    defaults.setdefault(name, parameter.default)
    return defaults


@pytest.mark.parametrize("algorithm", ZOO_ALGORITHMS)
def test_toy_entry_is_the_algorithms_defaults(algorithm: str) -> None:
    cls = ALGORITHMS[algorithm.upper()]
    config = zoo.load_config(algorithm, "ToyMDP-v0")
    defaults = constructor_defaults(cls)
    # Arguments whose default None stands for a value (n_episodes=None is one episode, step_rule_kwargs=None
    # the rule's own defaults) are compared on the models built.
    resolved_by_model = ("n_episodes", "policy_kwargs", "step_rule_kwargs")
    for name, value in config.model_kwargs.items():
        if name not in resolved_by_model:
            assert value == defaults[name], name
    from_file = config.make_model(seed=0)
    with_defaults = cls(config.make_env(seed=0), seed=0)
    assert from_file.n_episodes == with_defaults.n_episodes == 1
    assert _state(from_file.step_rule) == _state(with_defaults.step_rule)
    assert from_file.policy.n_features == with_defaults.policy.n_features == 20
    assert config.model_kwargs["policy_kwargs"] == {"features": "rbf", "features_kwargs": {"n_centres": 20}, "init_scale": 0.0}


@pytest.mark.parametrize(("algorithm", "env_id"), ENTRIES)
def test_entry_builds_and_runs_one_trial(algorithm: str, env_id: str) -> None:
    config = zoo.load_config(algorithm, env_id)
    model = config.make_model(seed=0)
    assert type(model) is ALGORITHMS[algorithm.upper()]
    assert model.direction == config.model_kwargs["direction"]
    settings = config.greedy_eval_kwargs()
    assert settings is not None and [name for name, _ in config.callbacks] == [zoo.GREEDY_EVAL_CALLBACK]
    evaluation = GreedyEvalCallback(**{**settings, "n_eval_episodes": 1})
    model.learn(1, callback=evaluation)  # one step of budget is one whole trial
    assert model.n_trials == 1
    assert np.all(np.isfinite(model.policy.theta))
    assert np.linalg.norm(model.policy.theta) > 0
    assert len(evaluation.history) == (1 if settings["eval_freq"] == 1 else 0)


def test_load_config_applies_rl_zoo_overrides() -> None:
    every_fifth = zoo.greedy_eval_entry(eval_freq=5, n_eval_episodes=3)
    config = zoo.load_config("ndpg", "GridWorldMDP-v0", n_timesteps=100, behaviour_std=0.2, callback=every_fifth)
    assert config.n_timesteps == 100
    assert config.model_kwargs["behaviour_std"] == 0.2
    assert config.greedy_eval_kwargs() == {"eval_freq": 5, "n_eval_episodes": 3}
    (evaluation,) = config.make_callbacks()
    assert isinstance(evaluation, GreedyEvalCallback) and (evaluation.eval_freq, evaluation.n_eval_episodes) == (5, 3)
    model = config.make_model(seed=1, critic_ridge=0.1)
    assert model.behaviour_std == 0.2 and model.critic_ridge == 0.1
    with pytest.raises(TypeError, match="GreedyEvalCallback"):  # the evaluation is no constructor argument any more
        config.make_model(seed=1, eval_freq=0)


def test_the_callback_entry_is_what_rl_zoo3_builds() -> None:
    utils = pytest.importorskip("rl_zoo3.utils")
    for algorithm in ZOO_ALGORITHMS:
        for env_id in ENV_IDS:
            hyperparams = zoo.load_hyperparams(algorithm, env_id)
            (built,) = utils.get_callback_list(hyperparams)
            (ours,) = zoo.load_config(algorithm, env_id).make_callbacks()
            assert type(built) is type(ours) is GreedyEvalCallback
            assert (built.eval_freq, built.n_eval_episodes) == (ours.eval_freq, ours.n_eval_episodes)
    with pytest.raises(ValueError, match="class path"):
        zoo.parse_callbacks([{"a.B": {}, "c.D": {}}])


def test_train_runs_the_configured_model() -> None:
    model, (evaluation,) = zoo.train("andpg", "ToyMDP-v0", n_timesteps=60, seed=3)
    assert model.n_trials == 3 and len(evaluation.history) == 3
    again, _ = zoo.train("andpg", "ToyMDP-v0", n_timesteps=60, seed=3)
    np.testing.assert_array_equal(model.policy.theta, again.policy.theta)


def test_hyperparams_to_config_matches_rl_zoo_preprocessing() -> None:
    config = zoo.hyperparams_to_config(
        "DPG",
        "ToyMDP-v0",
        {"n_timesteps": 1e3, "n_envs": 2, "env_kwargs": {"max_episode_steps": 10}, "policy_kwargs": "dict(init_scale=0.1)"},
    )
    assert config.algorithm == "dpg" and config.n_timesteps == 1000 and config.n_envs == 2
    assert config.env_kwargs == {"max_episode_steps": 10}
    assert config.model_kwargs == {"policy_kwargs": {"init_scale": 0.1}}
    model = config.make_model(seed=0)
    assert model.n_envs == 2 and model.env.get_attr("spec")[0].max_episode_steps == 10


def test_bad_entries_fail_with_the_reason() -> None:
    with pytest.raises(ValueError, match="ExperimentManager"):
        zoo.hyperparams_to_config("dpg", "ToyMDP-v0", {"n_timesteps": 10, "normalize": True})
    without_budget = zoo.hyperparams_to_config("dpg", "ToyMDP-v0", {"policy": "LinearPolicy"})
    assert without_budget.n_timesteps is None and without_budget.budget(40) == 40
    with pytest.raises(ValueError, match="no n_timesteps"):
        without_budget.budget()
    with pytest.raises(NameError):  # policy_kwargs strings see no builtins
        zoo.hyperparams_to_config("dpg", "ToyMDP-v0", {"n_timesteps": 10, "policy_kwargs": "__import__('os')"})
    with pytest.raises(ValueError, match="Unknown algorithm"):
        zoo.load_config("ddpg", "ToyMDP-v0")
    with pytest.raises(KeyError, match="covers"):
        zoo.load_config("dpg", "CartPole-v1")


def test_load_config_reads_a_users_file_in_either_layout(tmp_path: Path) -> None:
    zoo_layout = tmp_path / "zoo.yml"
    zoo_layout.write_text(
        "ToyMDP-v0:\n  n_timesteps: 60\n  behaviour_std: 0.2\n  policy_kwargs: 'dict(init_scale=0.1)'\n"
        "default:\n  n_timesteps: 1e3\n  n_envs: 2\n"
    )
    config = zoo.load_config("dpg", "ToyMDP-v0", path=zoo_layout)
    assert (config.n_timesteps, config.model_kwargs) == (60, {"behaviour_std": 0.2, "policy_kwargs": {"init_scale": 0.1}})
    fallback = zoo.load_config("dpg", "GridWorldMDP-v0", path=zoo_layout)
    assert (fallback.n_timesteps, fallback.n_envs, fallback.model_kwargs) == (1000, 2, {})

    plain = tmp_path / "plain.yml"
    plain.write_text("behaviour_std: 0.3\nstep_rule: decay\nstep_rule_kwargs: {a: 2, b: 50}\n")
    config = zoo.load_config("ndpg", "CartPoleMDP-v0", path=plain, n_timesteps=100)
    assert config.n_timesteps == 100 and config.model_kwargs["step_rule_kwargs"] == {"a": 2, "b": 50}
    model, callbacks = zoo.train("ndpg", "ToyMDP-v0", path=plain, n_timesteps=40, seed=0)
    assert model.n_trials == 2 and model.behaviour_std == 0.3 and callbacks == []  # the file has no callback entry

    only_toy = tmp_path / "toy.yml"
    only_toy.write_text("ToyMDP-v0:\n  n_timesteps: 60\n")
    with pytest.raises(KeyError, match="covers \\['ToyMDP-v0'\\]"):
        zoo.load_config("dpg", "GridWorldMDP-v0", path=only_toy)
    not_a_mapping = tmp_path / "list.yml"
    not_a_mapping.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match="must hold a mapping"):
        zoo.load_config("dpg", "ToyMDP-v0", path=not_a_mapping)


def test_configs_ship_in_the_wheel_and_load_from_it(tmp_path: Path) -> None:
    pytest.importorskip("setuptools", reason="building the wheel without isolation needs setuptools installed")
    # Build a wheel from a copy of the sources and import sb3_dpg from the unpacked wheel alone:
    # the YAML files must come along as package data and be found through importlib.resources.
    source = tmp_path / "source"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "build")
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO_ROOT / name, source / name)
    for name in ("sb3_dpg", "envs", "zoo_configs"):
        shutil.copytree(REPO_ROOT / name, source / name, ignore=ignore)
    wheels = tmp_path / "wheels"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-q",
            "-w",
            str(wheels),
            str(source),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("sb3_dpg-*.whl")
    installed = tmp_path / "installed"
    with zipfile.ZipFile(wheel) as archive:
        assert {f"sb3_dpg/zoo_configs/{algorithm}.yml" for algorithm in ZOO_ALGORITHMS} <= set(archive.namelist())
        archive.extractall(installed)
    script = (
        "import sb3_dpg.experiments.zoo as zoo, sys; "
        f"assert zoo.__file__.startswith({str(installed)!r}), zoo.__file__; "
        "config = zoo.load_config('anspg', 'GridWorldMDP-v0'); "
        "print(config.n_timesteps, str(zoo.config_file('anspg')).startswith(sys.argv[1]))"
    )
    result = subprocess.run(
        [sys.executable, "-c", script, str(installed)],
        cwd=tmp_path,
        env={"PYTHONPATH": str(installed), "PATH": "/usr/bin:/bin"},
        check=True,
        capture_output=True,
        text=True,
    )
    assert result.stdout.split() == ["25000", "True"]
