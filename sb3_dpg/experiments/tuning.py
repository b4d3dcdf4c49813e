"""
Hyperparameter search with Optuna for any sb3-dpg algorithm, with several workers on one study.

The samplers here are the ones :mod:`sb3_dpg.experiments.rl_zoo3_plugin` registers in rl_zoo3's
``HYPERPARAMS_SAMPLER``, so ``-optimize`` through rl-zoo and :func:`run_study` search the same space:
the step rule's parameters (``a``, ``b`` of ``a/(t+b)``, Matsubara's ``c``, momentum, ...), the
exploration (the behaviour's rule and its keywords, for every class; SPG's ``σ_π`` follows it), the
critic's ridge ``λ``, window and forgetting ``κ``, and the episodes per trial. The discount ``γ`` is not
searched: it defines the objective, the greedy policy's discounted return (Islam 2015, §3.4).

A study lives in shared storage, so any number of worker processes can work on it at once: a
``.log`` path is an Optuna journal file (``JournalStorage(JournalFileBackend(path))``, safe for
processes on one machine or a shared file system); an ``sqlite:///...`` (or any SQLAlchemy) URL
is an RDB storage. Start each worker with the same ``--study-name`` and ``--storage`` and its
own ``--seed`` (``python -m sb3_dpg.experiments.tuning`` takes the same arguments)::

    sb3-dpg tune --algo andpg --env GridWorldMDP-v0 \\
        --study-name andpg-grid --storage logs/optuna.log --max-total-trials 40 --seed 1 &
    sb3-dpg tune --algo andpg --env GridWorldMDP-v0 \\
        --study-name andpg-grid --storage logs/optuna.log --max-total-trials 40 --seed 2 &
"""

from __future__ import annotations

import math
import os
import socket
import sys
from collections.abc import Callable, Sequence
from typing import Any

import optuna
from optuna.pruners import BasePruner, MedianPruner, NopPruner, SuccessiveHalvingPruner
from optuna.samplers import BaseSampler, RandomSampler, TPESampler
from optuna.storages import BaseStorage, JournalStorage, RDBStorage
from optuna.storages.journal import JournalFileBackend
from optuna.study import MaxTrialsCallback
from optuna.trial import TrialState
from stable_baselines3.common.callbacks import BaseCallback

from sb3_dpg.common.base_class import LinearPolicyGradient, NonFiniteDataError
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.common.exploration import EXPLORATION_RULES
from sb3_dpg.common.step_rules import STEP_RULE_SEARCH_SPACES
from sb3_dpg.experiments.zoo import algorithm_class, load_config, zoo_name

#: Trial parameters that are constructor arguments as they are.
MODEL_PARAMS = (
    "behaviour_std",
    "behaviour_std_kwargs",
    "policy_std",
    "critic_ridge",
    "critic_window",
    "critic_forgetting",
    "n_episodes",
)

#: The study's user attribute naming what it tunes: algorithm, env id and step rule.
STUDY_TARGET_ATTR = "sb3_dpg_target"

#: Errors that fail one trial (Optuna records it as failed, with the traceback in its warning) and let
#: the study go on: a sampled configuration the constructor rejects, or data that turned non-finite.
TRIAL_ERRORS: tuple[type[Exception], ...] = (ValueError, NonFiniteDataError)

#: States counted against ``max_total_trials``: running ones too, so workers do not overshoot (as in rl-zoo).
COUNTED_STATES = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING)


# --------------------------------------------------------------------------------------------
# Search space
# --------------------------------------------------------------------------------------------


def check_step_rule(step_rule: str) -> None:
    """
    :param step_rule: a step rule to tune
    :raises ValueError: if it has no registered search space, naming those that do
    """
    if step_rule not in STEP_RULE_SEARCH_SPACES:
        raise ValueError(
            f"No search space for step_rule {step_rule!r}; choose one of {sorted(STEP_RULE_SEARCH_SPACES)} "
            "or register the rule with register_step_rule(name, search_space=...)"
        )


def sample_step_rule_params(trial: optuna.Trial, step_rule: str) -> dict[str, Any]:
    """
    Sample a step rule's keyword arguments from its registered search space
    (:data:`~sb3_dpg.common.step_rules.STEP_RULE_SEARCH_SPACES`).

    :param trial: the Optuna trial
    :param step_rule: a registered step rule with a search space
    :return: flat trial parameters (``step_rule`` included, as a one-choice categorical, so
        ``trial.params`` holds everything :func:`convert_params` needs)
    """
    check_step_rule(step_rule)
    params: dict[str, Any] = {"step_rule": trial.suggest_categorical("step_rule", [step_rule])}
    for name, space in STEP_RULE_SEARCH_SPACES[step_rule].items():
        if isinstance(space, list):
            params[name] = trial.suggest_categorical(name, space)
        else:
            low, high, log = space
            params[name] = trial.suggest_float(name, low, high, log=log)
    return params


def sample_params(trial: optuna.Trial, algorithm: str, step_rule: str | None = None) -> dict[str, Any]:
    """
    Sample flat trial parameters for an algorithm (rl-zoo's ``sample_*`` before conversion).

    :param trial: the Optuna trial
    :param algorithm: an algorithm name in any case
    :param step_rule: the step rule to tune (default: the algorithm's own, ``"decay"`` or ``"adaptive"``)
    :return: flat parameters; :func:`convert_params` turns them into constructor arguments
    """
    cls = algorithm_class(algorithm)
    if step_rule is None:
        step_rule = cls.default_step_rule
    params = sample_step_rule_params(trial, step_rule)
    # The exploration rule and its keywords, from the registry and each rule's search space (its σ ranges
    # start above 0: σ = 0 leaves DPG's compatible features at zero, so nothing is learned). The SPG
    # family's σ_π is left at the class's default: SPG's and NSPG's follows the exploration's σ.
    rule = trial.suggest_categorical("exploration", sorted(EXPLORATION_RULES))
    params["exploration"] = rule
    for name, (low, high, log) in EXPLORATION_RULES[rule].search_space.items():
        params[f"{rule}.{name}"] = trial.suggest_float(f"{rule}.{name}", low, high, log=log)
    params["critic_ridge"] = trial.suggest_float("critic_ridge", 1e-4, 1.0, log=True)
    # Refitting the last trials' data and carrying their statistics with forgetting exclude each other.
    params["critic_window"] = trial.suggest_categorical("critic_window", [1, 10])
    if params["critic_window"] > 1:
        params["critic_forgetting"] = 0.0
    if "critic_forgetting" not in params:
        params["critic_forgetting"] = trial.suggest_float("critic_forgetting", 0.0, 0.99)
    params["n_episodes"] = trial.suggest_categorical("n_episodes", [1, 2, 4])
    return params


def convert_params(params: dict[str, Any]) -> dict[str, Any]:
    """
    Turn flat trial parameters (``trial.params`` or :func:`sample_params`) into constructor
    arguments; rl-zoo's ``HYPERPARAMS_CONVERTER`` for the sb3-dpg algorithms.

    :param params: flat parameters with a ``step_rule`` entry
    :return: keyword arguments of the algorithm (``step_rule``, ``step_rule_kwargs``, ``behaviour_std``, ...)
    """
    params = dict(params)
    step_rule = params.pop("step_rule")
    if step_rule not in STEP_RULE_SEARCH_SPACES:
        raise ValueError(f"Unknown step_rule {step_rule!r} in the trial parameters")
    step_rule_kwargs = {name: params.pop(name) for name in STEP_RULE_SEARCH_SPACES[step_rule] if name in params}
    exploration = params.pop("exploration", None)
    if exploration is not None:
        prefix = f"{exploration}."
        params["behaviour_std"] = exploration
        params["behaviour_std_kwargs"] = {
            key[len(prefix) :]: params.pop(key) for key in [key for key in params if key.startswith(prefix)]
        }
    unknown = sorted(set(params) - set(MODEL_PARAMS))
    if unknown:
        raise ValueError(f"Trial parameters {unknown} are not sb3-dpg hyperparameters")
    kwargs: dict[str, Any] = {"step_rule": step_rule, "step_rule_kwargs": step_rule_kwargs, **params}
    if "n_episodes" in kwargs:
        kwargs["n_steps"] = None  # the two trial lengths exclude each other
    if kwargs.get("critic_window", 1) > 1:
        kwargs["critic_forgetting"] = 0.0  # not a trial parameter then (see sample_params)
    return kwargs


def sample_hyperparams(trial: optuna.Trial, algorithm: str, step_rule: str | None = None) -> dict[str, Any]:
    """
    :param trial: the Optuna trial
    :param algorithm: an algorithm name in any case
    :param step_rule: the step rule to tune (default: the algorithm's own)
    :return: sampled constructor arguments
    """
    return convert_params(sample_params(trial, algorithm, step_rule))


def make_rl_zoo3_sampler(algorithm: str) -> Callable[[optuna.Trial, int, int, dict], dict[str, Any]]:
    """
    :param algorithm: an algorithm name in any case
    :return: a sampler with rl-zoo's signature ``(trial, n_actions, n_envs, additional_args)``
    """
    name = zoo_name(algorithm)

    def sample(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
        return sample_hyperparams(trial, name)

    sample.__name__ = f"sample_{name}_params"
    sample.__doc__ = f"Sampler of {name.upper()}'s hyperparameters for rl_zoo3 (see sb3_dpg.experiments.tuning)."
    return sample


# --------------------------------------------------------------------------------------------
# Objective
# --------------------------------------------------------------------------------------------


class TrialReportCallback(BaseCallback):
    """
    Report each greedy evaluation of a :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback` to the
    Optuna trial, at the trial index as the step, and stop training once the pruner says so.

    :param trial: the Optuna trial
    :param evaluation: the callback whose ``history`` is reported (attach it to ``learn`` before this one)
    """

    def __init__(self, trial: optuna.Trial, evaluation: GreedyEvalCallback) -> None:
        super().__init__(verbose=0)
        self.trial = trial
        self.evaluation = evaluation
        self.is_pruned = False
        self._n_reported = 0

    def _on_rollout_start(self) -> None:
        # The previous trial's evaluation (if any) has been appended by now.
        history = self.evaluation.history
        while self._n_reported < len(history) and not self.is_pruned:
            entry = history[self._n_reported]
            self._n_reported += 1
            self.trial.report(entry["discounted_return"], step=int(entry["trial"]))
            self.is_pruned = self.trial.should_prune()

    def _on_step(self) -> bool:
        return not self.is_pruned


def score(model: LinearPolicyGradient, evaluation: GreedyEvalCallback, final_fraction: float = 0.2) -> float:
    """
    The tuning objective: the mean discounted greedy return over the last ``final_fraction`` of
    the learning curve (at least its final point), which rewards reaching a good policy and
    staying there. The final policy is evaluated first if its last trial was not.

    :param model: a trained model
    :param evaluation: the callback it was trained with
    :param final_fraction: the fraction of evaluations at the end of training that count, in (0, 1]
    :return: the score
    """
    if not 0 < final_fraction <= 1:
        raise ValueError(f"final_fraction must be in (0, 1], got {final_fraction}")
    history = evaluation.history
    if not history or history[-1]["trial"] != model.n_trials:
        evaluation.evaluate()
    n_last = max(math.ceil(final_fraction * len(history)), 1)
    return float(sum(entry["discounted_return"] for entry in history[-n_last:]) / n_last)


def objective(
    trial: optuna.Trial,
    algorithm: str,
    env_id: str,
    n_timesteps: int | None = None,
    step_rule: str | None = None,
    seed: int | None = None,
    hyperparams_overrides: dict[str, Any] | None = None,
    final_fraction: float = 0.2,
) -> float:
    """
    Train one sampled configuration from the shipped rl-zoo entry of ``(algorithm, env_id)`` and score it.

    :param trial: the Optuna trial
    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the algorithm's zoo file
    :param n_timesteps: budget per trial (default: the entry's ``n_timesteps``)
    :param step_rule: the step rule to tune (default: the algorithm's own)
    :param seed: the model of trial ``k`` is seeded with ``seed + k`` (``None``: unseeded)
    :param hyperparams_overrides: raw rl-zoo hyperparameters that replace the entry's (e.g.
        ``{"callback": zoo.greedy_eval_entry(eval_freq=5)}``) and are not searched
    :param final_fraction: see :func:`score`
    :return: the score of the trained model
    """
    config = load_config(algorithm, env_id, **(hyperparams_overrides or {}))
    # What the overrides fix is not searched: a sampled value would replace the fixed one.
    fixed = set(hyperparams_overrides or ())
    sampled = {name: value for name, value in sample_hyperparams(trial, algorithm, step_rule).items() if name not in fixed}
    model_seed = None if seed is None else seed + trial.number
    model = config.make_model(seed=model_seed, **sampled)
    callbacks = config.make_callbacks()
    evaluations = [callback for callback in callbacks if isinstance(callback, GreedyEvalCallback)]
    if not evaluations:  # the objective is the learning curve: evaluate every trial
        evaluations = [GreedyEvalCallback()]
        callbacks.append(evaluations[0])
    report = TrialReportCallback(trial, evaluations[0])
    try:
        model.learn(config.budget(n_timesteps), callback=[*callbacks, report])
    finally:
        assert model.env is not None
        model.env.close()
    if report.is_pruned:
        raise optuna.TrialPruned()
    return score(model, evaluations[0], final_fraction)


# --------------------------------------------------------------------------------------------
# Studies in shared storage
# --------------------------------------------------------------------------------------------


def make_storage(storage: str | BaseStorage | None) -> str | BaseStorage | None:
    """
    :param storage: a path ending in ``.log`` (an Optuna journal file, created with its folder if
        missing), a database URL (``sqlite:///tuning.db``), a storage instance, or ``None`` (in memory)
    :return: what ``optuna.create_study`` takes
    """
    if storage is None or isinstance(storage, BaseStorage):
        return storage
    if storage.endswith(".log"):
        folder = os.path.dirname(os.path.abspath(storage))
        os.makedirs(folder, exist_ok=True)
        return JournalStorage(JournalFileBackend(storage))
    if storage.startswith("sqlite"):
        # Several processes writing one SQLite file wait for its lock instead of failing at once.
        return RDBStorage(storage, engine_kwargs={"connect_args": {"timeout": 60}})
    return storage


def make_sampler(sampler: str, seed: int | None = None, n_startup_trials: int = 5) -> BaseSampler:
    """
    :param sampler: ``"tpe"`` or ``"random"``
    :param seed: the sampler's seed (give every worker its own)
    :param n_startup_trials: random trials before TPE starts modelling
    :return: the Optuna sampler
    """
    if sampler == "tpe":
        return TPESampler(n_startup_trials=n_startup_trials, seed=seed, multivariate=True)
    if sampler == "random":
        return RandomSampler(seed=seed)
    raise ValueError(f"Unknown sampler {sampler!r}; choose 'tpe' or 'random'")


def make_pruner(pruner: str, n_startup_trials: int = 5, n_warmup_steps: int = 0) -> BasePruner:
    """
    :param pruner: ``"median"``, ``"halving"`` or ``"none"``
    :param n_startup_trials: trials completed before the median pruner acts
    :param n_warmup_steps: learning trials of a run before it can be pruned
    :return: the Optuna pruner
    """
    if pruner == "median":
        return MedianPruner(n_startup_trials=n_startup_trials, n_warmup_steps=n_warmup_steps)
    if pruner == "halving":
        return SuccessiveHalvingPruner(min_resource=max(n_warmup_steps, 1), reduction_factor=4)
    if pruner == "none":
        return NopPruner()
    raise ValueError(f"Unknown pruner {pruner!r}; choose 'median', 'halving' or 'none'")


def default_worker_id() -> str:
    """:return: ``host:pid``, recorded on every trial as the ``worker`` user attribute"""
    return f"{socket.gethostname()}:{os.getpid()}"


def run_study(
    study_name: str,
    storage: str | BaseStorage | None,
    n_trials: int | None,
    algorithm: str,
    env_id: str,
    n_timesteps: int | None = None,
    step_rule: str | None = None,
    max_total_trials: int | None = None,
    sampler: str = "tpe",
    pruner: str = "median",
    n_startup_trials: int = 5,
    seed: int | None = None,
    hyperparams_overrides: dict[str, Any] | None = None,
    final_fraction: float = 0.2,
    worker_id: str | None = None,
) -> optuna.Study:
    """
    Create or join the study ``study_name`` in ``storage`` and run trials in this process. Several
    processes calling this with the same name and storage share one study.

    :param study_name: the study's name
    :param storage: see :func:`make_storage`
    :param n_trials: trials this worker runs (``None``: until ``max_total_trials`` is reached)
    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the algorithm's zoo file
    :param n_timesteps: budget per trial (default: the zoo entry's)
    :param step_rule: the step rule to tune (default: the algorithm's own)
    :param max_total_trials: stop once the study holds this many complete, pruned or running
        trials, counted over all workers
    :param sampler: ``"tpe"`` or ``"random"``
    :param pruner: ``"median"``, ``"halving"`` or ``"none"``
    :param n_startup_trials: random trials before TPE, and complete trials before the median pruner acts
    :param seed: seed of the sampler and (as ``seed + trial number``) of the models; give each worker its own
    :param hyperparams_overrides: fixed raw rl-zoo hyperparameters replacing the entry's
    :param final_fraction: see :func:`score`
    :param worker_id: recorded on each trial as the ``worker`` user attribute (default ``host:pid``)
    :return: the study
    """
    if n_trials is None and max_total_trials is None:
        raise ValueError("Give n_trials (for this worker) or max_total_trials (for the whole study), or both")
    algorithm = zoo_name(algorithm)
    step_rule = algorithm_class(algorithm).default_step_rule if step_rule is None else step_rule
    worker_id = default_worker_id() if worker_id is None else worker_id
    # A mistyped env, zoo key or step rule fails here, before the study records its target.
    load_config(algorithm, env_id, **(hyperparams_overrides or {}))
    check_step_rule(step_rule)
    study = optuna.create_study(
        study_name=study_name,
        storage=make_storage(storage),
        sampler=make_sampler(sampler, seed, n_startup_trials),
        pruner=make_pruner(pruner, n_startup_trials),
        direction="maximize",
        load_if_exists=True,
    )
    _check_study_target(study, algorithm, env_id, step_rule)

    def worker_objective(trial: optuna.Trial) -> float:
        trial.set_user_attr("worker", worker_id)
        return objective(trial, algorithm, env_id, n_timesteps, step_rule, seed, hyperparams_overrides, final_fraction)

    callbacks = []
    if max_total_trials is not None:
        if len(study.get_trials(deepcopy=False, states=COUNTED_STATES)) >= max_total_trials:
            return study
        callbacks.append(MaxTrialsCallback(max_total_trials, states=COUNTED_STATES))
    # A sampled configuration the model rejects, or one that diverges, fails its trial, not the study.
    study.optimize(worker_objective, n_trials=n_trials, callbacks=callbacks, gc_after_trial=True, catch=TRIAL_ERRORS)
    return study


def _check_study_target(study: optuna.Study, algorithm: str, env_id: str, step_rule: str) -> None:
    # A worker started with other arguments would mix incomparable trials into the study. The target
    # is one attribute, written in one go, so a worker joining meanwhile never sees half of it.
    target = {"algorithm": algorithm, "env_id": env_id, "step_rule": step_rule}
    recorded = study.user_attrs.get(STUDY_TARGET_ATTR)
    if recorded is None:
        study.set_user_attr(STUDY_TARGET_ATTR, target)
    elif recorded != target:
        raise ValueError(f"The study {study.study_name!r} tunes {recorded}, not {target}: use another --study-name")


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """
    ``python -m sb3_dpg.experiments.tuning ARGUMENTS`` is ``sb3-dpg tune ARGUMENTS``
    (:mod:`sb3_dpg.experiments.cli`); run it in several shells with the same ``--study-name`` and
    ``--storage`` to tune with several workers.

    :param argv: the arguments (default ``sys.argv[1:]``)
    :return: the exit status
    """
    from sb3_dpg.experiments.cli import main as cli_main

    return cli_main(["tune", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
