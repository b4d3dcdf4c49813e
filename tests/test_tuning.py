"""Tests of the Optuna search (sb3_dpg.experiments.tuning), including two workers on one shared study."""

from __future__ import annotations

import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from optuna.trial import TrialState  # noqa: E402

from sb3_dpg import ALGORITHMS, make_step_rule  # noqa: E402
from sb3_dpg.common.callbacks import GreedyEvalCallback  # noqa: E402
from sb3_dpg.common.exploration import EXPLORATION_RULES  # noqa: E402
from sb3_dpg.common.step_rules import STEP_RULE_SEARCH_SPACES, STEP_RULES, register_step_rule  # noqa: E402
from sb3_dpg.experiments import tuning, zoo  # noqa: E402
from sb3_dpg.experiments.cli import main  # noqa: E402

ZOO_ALGORITHMS = tuple(name.lower() for name in ALGORITHMS)
# A tiny Toy MDP budget: 5 trials of one 20-step episode, 2 evaluation episodes each.
#: The zoo entry's GreedyEvalCallback with 2 episodes per evaluation, as a raw rl-zoo ``callback`` override.
TWO_EPISODES = {"callback": zoo.greedy_eval_entry(eval_freq=1, n_eval_episodes=2)}
TWO_EPISODES_PARAM = "callback:[{sb3_dpg.common.callbacks.GreedyEvalCallback: {n_eval_episodes: 2}}]"
TINY = {"n_timesteps": 100, "hyperparams_overrides": TWO_EPISODES}


def ask(seed: int = 0) -> optuna.Trial:
    return optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=seed), direction="maximize").ask()


@pytest.mark.parametrize("algorithm", ZOO_ALGORITHMS)
def test_sampled_hyperparams_build_a_working_model(algorithm: str) -> None:
    trial = ask()
    kwargs = tuning.sample_hyperparams(trial, algorithm)
    assert kwargs == tuning.convert_params(trial.params)
    cls = ALGORITHMS[algorithm.upper()]
    default_rule = cls.default_step_rule
    assert type(cls("ToyMDP-v0").step_rule) is type(make_step_rule(default_rule))
    assert kwargs["step_rule"] == default_rule
    assert set(kwargs["step_rule_kwargs"]) == set(STEP_RULE_SEARCH_SPACES[default_rule])
    # Every class's exploration is sampled; the SPG family's σ_π stays the class's (SPG's follows it).
    assert kwargs["behaviour_std"] in EXPLORATION_RULES and "policy_std" not in kwargs and kwargs["n_steps"] is None
    model = zoo.load_config(algorithm, "ToyMDP-v0").make_model(seed=0, **kwargs)
    assert model.behaviour_scale > 0
    model.learn(40)
    assert model.n_trials == -(-40 // (20 * kwargs["n_episodes"]))  # trials of n_episodes 20-step episodes
    assert np.all(np.isfinite(model.policy.theta))


@pytest.mark.parametrize("step_rule", list(STEP_RULE_SEARCH_SPACES))
def test_every_step_rule_has_a_sampler(step_rule: str) -> None:
    trial = ask(seed=1)
    kwargs = tuning.sample_hyperparams(trial, "dpg", step_rule=step_rule)
    assert kwargs["step_rule"] == step_rule
    model = zoo.load_config("dpg", "ToyMDP-v0").make_model(seed=0, **kwargs)
    model.learn(20)
    assert np.all(np.isfinite(model.policy.theta))


def test_sampled_ranges_follow_the_thesis_grids() -> None:
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(200):
        params = tuning.sample_params(study.ask(), "dpg", step_rule="decay")
        assert 0.1 <= params["a"] <= 200 and 10 <= params["b"] <= 1000
        # The exploration rule and its keywords come from the registry; σ = 0 cannot learn, so it is not searched.
        rule = params["exploration"]
        assert rule in EXPLORATION_RULES
        time_scale = {f"{rule}.correlation", f"{rule}.correlation_time"}
        # The adaptive rule's distance gain and memory, the model-range rule's misfit tolerance: not standard deviations.
        not_stds = time_scale | {f"{rule}.scale", f"{rule}.memory", f"{rule}.tolerance"}
        stds = [value for key, value in params.items() if key.startswith(f"{rule}.") and key not in not_stds]
        assert stds and all(0.0 < value <= 1.0 for value in stds)
        assert 0.0 <= params.get(f"{rule}.correlation", 0.0) < 1.0 and params.get(f"{rule}.correlation_time", 1.0) > 0
        assert time_scale & set(params)
        kwargs = tuning.convert_params({"step_rule": "decay", **params})
        assert kwargs["behaviour_std"] == rule and set(kwargs["behaviour_std_kwargs"]) == set(
            EXPLORATION_RULES[rule].search_space
        )
    params = tuning.sample_params(ask(), "anspg")  # a study tunes one step rule: a fresh one
    assert 1 / 64 <= params["c"] <= 512 and "behaviour_std" not in params


def test_convert_params_rejects_foreign_parameters() -> None:
    with pytest.raises(ValueError, match="not sb3-dpg hyperparameters"):
        tuning.convert_params({"step_rule": "decay", "a": 1.0, "b": 10.0, "learning_rate": 0.1})
    with pytest.raises(ValueError, match="Unknown step_rule"):
        tuning.convert_params({"step_rule": "rmsprop"})


def test_score_is_the_mean_of_the_final_part_of_the_curve() -> None:
    model, (evaluation,) = zoo.train("ndpg", "ToyMDP-v0", n_timesteps=200, seed=0)
    assert isinstance(evaluation, GreedyEvalCallback)  # the zoo entry's callback
    returns = [entry["discounted_return"] for entry in evaluation.history]
    assert len(returns) == 10
    assert tuning.score(model, evaluation, final_fraction=0.2) == pytest.approx(np.mean(returns[-2:]))
    assert tuning.score(model, evaluation, final_fraction=1.0) == pytest.approx(np.mean(returns))
    unevaluated = zoo.load_config("ndpg", "ToyMDP-v0").make_model(seed=0)
    sparse = GreedyEvalCallback(eval_freq=5, n_eval_episodes=2)
    unevaluated.learn(40, callback=sparse)  # two trials: none evaluated yet
    assert tuning.score(unevaluated, sparse) == sparse.history[-1]["discounted_return"]
    assert [entry["trial"] for entry in sparse.history] == [2]


def test_run_study_is_reproducible_and_records_the_worker(tmp_path: Path) -> None:
    storage = f"sqlite:///{tmp_path / 'tuning.db'}"
    study = tuning.run_study("toy", storage, 3, "andpg", "ToyMDP-v0", sampler="random", pruner="none", seed=7, **TINY)
    trials = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(trials) == 3
    assert {trial.user_attrs["worker"] for trial in trials} == {tuning.default_worker_id()}
    assert study.user_attrs[tuning.STUDY_TARGET_ATTR] == {"algorithm": "andpg", "env_id": "ToyMDP-v0", "step_rule": "adaptive"}
    again = tuning.run_study("toy-again", None, 3, "andpg", "ToyMDP-v0", sampler="random", pruner="none", seed=7, **TINY)
    assert [trial.value for trial in again.trials] == [trial.value for trial in study.trials]
    assert [trial.params for trial in again.trials] == [trial.params for trial in study.trials]


def test_a_study_refuses_a_worker_with_other_targets(tmp_path: Path) -> None:
    storage = str(tmp_path / "journal.log")
    tuning.run_study("mixed", storage, 1, "dpg", "ToyMDP-v0", sampler="random", pruner="none", seed=0, **TINY)
    with pytest.raises(ValueError, match="another --study-name"):
        tuning.run_study("mixed", storage, 1, "dpg", "GridWorldMDP-v0", sampler="random", seed=1, **TINY)


def test_max_total_trials_counts_trials_of_all_workers(tmp_path: Path) -> None:
    storage = str(tmp_path / "journal.log")
    tuning.run_study("capped", storage, 2, "dpg", "ToyMDP-v0", sampler="random", pruner="none", seed=0, **TINY)
    study = tuning.run_study(
        "capped", storage, None, "dpg", "ToyMDP-v0", max_total_trials=3, sampler="random", pruner="none", seed=1, **TINY
    )
    assert len(study.trials) == 3
    study = tuning.run_study(
        "capped", storage, 5, "dpg", "ToyMDP-v0", max_total_trials=3, sampler="random", pruner="none", seed=2, **TINY
    )
    assert len(study.trials) == 3  # already full: the worker leaves at once


def test_the_pruner_stops_poor_trials_early() -> None:
    study = optuna.create_study(direction="maximize", pruner=optuna.pruners.ThresholdPruner(lower=1e9))
    trial = study.ask()
    with pytest.raises(optuna.TrialPruned):
        tuning.objective(trial, "dpg", "ToyMDP-v0", n_timesteps=200, seed=0, hyperparams_overrides=TWO_EPISODES)
    assert list(study.trials[0].intermediate_values) == [1]  # stopped at the first report, after learning trial 1


def test_the_tune_command_runs_and_reports_a_study(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    storage = tmp_path / "study.log"
    argv = ["--algo", "dpg", "--env", "ToyMDP-v0", "--study-name", "cli", "--storage", str(storage), "--n-trials", "2"]
    argv += ["-n", "100", "--sampler", "random", "--pruner", "none", "--seed", "3", "-params", TWO_EPISODES_PARAM]
    assert main(["tune", *argv]) == 0
    printed = capsys.readouterr().out
    study = optuna.load_study(study_name="cli", storage=tuning.make_storage(str(storage)))
    assert len(study.trials) == 2 and "Study 'cli': 2 complete trials of 2" in printed
    assert f"Best score {study.best_value:.4f}" in printed
    with pytest.raises(SystemExit) as error:  # the same study for another env is refused as a usage error
        main(["tune", *[("GridWorldMDP-v0" if arg == "ToyMDP-v0" else arg) for arg in argv]])
    assert error.value.code == 2 and "another --study-name" in capsys.readouterr().err


def test_a_trial_the_model_rejects_fails_alone_and_the_command_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["--algo", "dpg", "--env", "ToyMDP-v0", "--study-name", "bad", "--storage", str(tmp_path / "study.log")]
    argv += ["--n-trials", "2", "-n", "100", "--sampler", "random", "--pruner", "none", "--seed", "3"]
    # n_steps=-5 is a valid name, so the study starts; every trial's constructor then rejects the value.
    assert main(["tune", *argv, "-params", TWO_EPISODES_PARAM, "n_steps:-5"]) == 1
    captured = capsys.readouterr()
    assert "Study 'bad': 0 complete trials of 2; 2 failed" in captured.out
    study = optuna.load_study(study_name="bad", storage=tuning.make_storage(str(tmp_path / "study.log")))
    assert [trial.state for trial in study.trials] == [optuna.trial.TrialState.FAIL] * 2


def test_two_worker_processes_finish_one_shared_study(tmp_path: Path) -> None:
    storage = tmp_path / "shared" / "study.log"
    command = [
        sys.executable, "-m", "sb3_dpg.experiments.tuning", "--algo", "ndpg", "--env", "ToyMDP-v0",
        "--study-name", "shared-toy", "--storage", str(storage), "--n-trials", "3", "--n-timesteps", "100",
        "--sampler", "random", "--pruner", "none", "-params", TWO_EPISODES_PARAM,
    ]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    workers = [
        subprocess.Popen(
            [*command, "--seed", str(seed), "--worker-id", f"worker-{seed}"],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for seed in (1, 2)
    ]
    for worker in workers:
        stdout, stderr = worker.communicate(timeout=300)
        assert worker.returncode == 0, stdout + stderr
    study = optuna.load_study(study_name="shared-toy", storage=tuning.make_storage(str(storage)))
    complete = study.get_trials(states=(TrialState.COMPLETE,))
    assert len(complete) == len(study.trials) == 6
    assert sorted(trial.number for trial in complete) == list(range(6))
    assert Counter(trial.user_attrs["worker"] for trial in complete) == {"worker-1": 3, "worker-2": 3}
    assert all(np.isfinite(trial.value) for trial in complete)


def test_a_registered_step_rule_with_a_search_space_is_tunable() -> None:
    # One class and one registration: the tuner samples the new rule's keywords from its search space.
    from sb3_dpg.common.step_rules import GradientAscent, make_schedule

    @register_step_rule("halved_test", search_space={"initial": (0.01, 1.0, True), "halve": [True, False]})
    def halved(initial: float = 0.1, halve: bool = True, max_step_norm: float | None = None) -> GradientAscent:
        return GradientAscent(make_schedule("constant", learning_rate=initial / (2 if halve else 1)), max_step_norm)

    try:
        study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
        params = tuning.sample_params(study.ask(), "dpg", step_rule="halved_test")
        assert 0.01 <= params["initial"] <= 1.0 and params["halve"] in (True, False)
        kwargs = tuning.convert_params(params)
        assert kwargs["step_rule"] == "halved_test" and set(kwargs["step_rule_kwargs"]) == {"initial", "halve"}
        model = zoo.load_config("dpg", "ToyMDP-v0").make_model(seed=0, **kwargs)
        assert np.isfinite(model.learn(40).policy.theta).all()
    finally:
        del STEP_RULES["halved_test"], STEP_RULE_SEARCH_SPACES["halved_test"]
    with pytest.raises(ValueError, match="register_step_rule"):
        tuning.sample_params(optuna.create_study().ask(), "dpg", step_rule="no_such_rule")


def test_overrides_are_fixed_not_searched(monkeypatch: pytest.MonkeyPatch) -> None:
    built = {}
    make_model = zoo.ZooConfig.make_model

    def recording_make_model(self, seed=None, verbose=0, **overrides):
        model = make_model(self, seed, verbose, **overrides)
        built.update(critic_ridge=model.policy.critic.ridge, n_episodes=model.n_episodes)
        return model

    monkeypatch.setattr(zoo.ZooConfig, "make_model", recording_make_model)
    overrides = {**TWO_EPISODES, "critic_ridge": 0.5, "n_episodes": 2}
    tuning.objective(ask(), "ndpg", "ToyMDP-v0", n_timesteps=40, hyperparams_overrides=overrides)
    assert built == {"critic_ridge": 0.5, "n_episodes": 2}


def test_a_mistyped_target_leaves_the_study_usable(tmp_path: Path) -> None:
    storage = str(tmp_path / "journal.log")
    with pytest.raises(KeyError, match="GridWorldMDP-v9"):
        tuning.run_study("s", storage, 1, "dpg", "GridWorldMDP-v9", sampler="random", pruner="none", seed=0, **TINY)
    with pytest.raises(ValueError, match="No search space for step_rule 'trust_regoin'"):
        tuning.run_study("s", storage, 1, "dpg", "ToyMDP-v0", step_rule="trust_regoin", sampler="random", seed=0, **TINY)
    tuning.run_study("s", storage, 1, "dpg", "ToyMDP-v0", sampler="random", pruner="none", seed=0, **TINY)
