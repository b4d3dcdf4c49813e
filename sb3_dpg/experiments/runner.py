"""
One experiment run: an algorithm (or a Figure 4-22 configuration), an env, keyword arguments, a
seed and a budget, turned into the greedy learning curve as tidy rows.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import importlib
import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_dpg import ALGORITHMS, __version__
from sb3_dpg.common.base_class import LinearPolicyGradient, check_argument_names, check_policy_argument_names
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.common.planning import PROTOCOLS
from sb3_dpg.common.step_rules import make_step_rule
from sb3_dpg.experiments.configurations import FIGURE_4_22
from sb3_dpg.experiments.results import MODELS_DIR, MONITOR_DIR, flatten_params

#: Columns every row starts with; a parameter of the same name gets a ``param.`` prefix.
RUN_COLUMNS = ("run_id", "config", "algorithm", "env", "seed", "total_timesteps")
#: Columns of one greedy evaluation (an entry of ``GreedyEvalCallback.history``).
EVAL_COLUMNS = ("trial", "timesteps", "discounted_return", "discounted_return_std", "mean_reward")
#: Run parameters that configure the run's :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`
#: rather than the model (the learning curve, every trial by default).
EVAL_PARAMS = ("eval_freq", "n_eval_episodes")

# Constructor arguments a RunSpec sets itself.
_RESERVED_PARAMS = ("env", "seed")


def resolve_algorithm(name: str) -> tuple[str, dict[str, Any]]:
    """
    :param name: a key of ``sb3_dpg.ALGORITHMS`` or a label of ``FIGURE_4_22`` (case-insensitive)
    :return: the algorithm's ``ALGORITHMS`` key and the configuration's keyword arguments
    """
    if name in ALGORITHMS:
        return name, {}
    if name in FIGURE_4_22:
        algorithm, kwargs = FIGURE_4_22[name]
        return algorithm, copy.deepcopy(kwargs)
    folded = {key.casefold(): key for key in (*ALGORITHMS, *FIGURE_4_22)}
    if name.casefold() in folded:
        return resolve_algorithm(folded[name.casefold()])
    raise ValueError(
        f"Unknown algorithm {name!r}: choose one of {sorted(ALGORITHMS)} or a Figure 4-22 label {list(FIGURE_4_22)}"
    )


def canonical_name(name: str) -> str:
    """:return: ``name`` spelt as in ``ALGORITHMS`` or ``FIGURE_4_22`` (see :func:`resolve_algorithm`)"""
    resolve_algorithm(name)
    if name in ALGORITHMS or name in FIGURE_4_22:
        return name
    return {key.casefold(): key for key in (*ALGORITHMS, *FIGURE_4_22)}[name.casefold()]


def merge_params(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """
    Merge keyword arguments, recursing into dicts so that overriding ``step_rule_kwargs.b`` keeps
    the configuration's ``step_rule_kwargs.momentum``.

    :param base: e.g. a Figure 4-22 configuration's keyword arguments
    :param overrides: the values that win
    :return: a new dict
    """
    merged = copy.deepcopy(dict(base))
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge_params(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return repr(value)


def canonical_json(value: Any) -> str:
    """:return: a JSON text that is the same for equal content (sorted keys, tuples as lists)"""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, default=_json_default)


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """
    What one run is. Its :attr:`run_id` is a hash of the content, so the same run has the same id
    in every sweep and session (which is what makes sweeps resumable).

    :param algorithm: a key of ``sb3_dpg.ALGORITHMS`` or a ``FIGURE_4_22`` label
    :param env_id: a registered Gymnasium id (``"module:Env-v0"`` works too)
    :param seed: the model's seed
    :param total_timesteps: environment steps of ``learn``
    :param params: constructor keyword arguments (merged into a Figure 4-22 configuration's), and
        the evaluation's :data:`EVAL_PARAMS`
    :param env_kwargs: keyword arguments of ``gym.make``
    :param n_envs: training environments (a ``DummyVecEnv``)
    :param label: the configuration's name in tables and plots; presentation only, not part of
        the id. Default: the algorithm followed by the parameters.
    """

    algorithm: str
    env_id: str
    seed: int
    total_timesteps: int
    params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    env_kwargs: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    n_envs: int = 1
    label: str | None = None

    def __post_init__(self) -> None:
        algorithm, resolved = resolve_algorithm(self.algorithm)
        reserved = [key for key in _RESERVED_PARAMS if key in self.params]
        if reserved:
            raise ValueError(f"params may not set {reserved}: a RunSpec sets the env and the seed itself")
        cls = ALGORITHMS[algorithm]
        check_argument_names(cls, self.params, f"The params of {self.algorithm}", also=EVAL_PARAMS)
        check_policy_argument_names(cls, self.params.get("policy_kwargs"), f"The params of {self.algorithm}")
        settings = merge_params(resolved, self.params)
        if settings.get("step_rule_kwargs"):
            # The rule is built here once, so that a keyword it does not take fails now, not in every run.
            rule = settings.get("step_rule", cls.default_step_rule)
            try:
                make_step_rule(rule, **settings["step_rule_kwargs"])
            except TypeError as error:
                raise ValueError(f"The step_rule_kwargs of {self.algorithm} do not fit step_rule={rule!r}: {error}") from None
        if not (isinstance(self.total_timesteps, (int, np.integer)) and self.total_timesteps >= 1):
            raise ValueError(f"total_timesteps must be an integer >= 1, got {self.total_timesteps!r}")
        if not (isinstance(self.n_envs, (int, np.integer)) and self.n_envs >= 1):
            raise ValueError(f"n_envs must be an integer >= 1, got {self.n_envs!r}")

    def content(self) -> dict[str, Any]:
        """
        :return: everything that determines the run's result (what :attr:`run_id` hashes): a Figure 4-22
            label's resolved settings and the package version count too, so a resumed sweep never
            reuses runs made with other settings or other class defaults
        """
        return {
            "algorithm": self.algorithm,
            "resolved": resolve_algorithm(self.algorithm)[1],
            "version": __version__,
            "env_id": self.env_id,
            "seed": int(self.seed),
            "total_timesteps": int(self.total_timesteps),
            "params": dict(self.params),
            "env_kwargs": dict(self.env_kwargs),
            "n_envs": int(self.n_envs),
        }

    @property
    def run_id(self) -> str:
        """:return: 12 hex digits of the SHA-256 of :meth:`content`"""
        return hashlib.sha256(canonical_json(self.content()).encode("utf-8")).hexdigest()[:12]

    @property
    def config(self) -> str:
        """:return: the configuration's name (the seed aside): ``label`` or the algorithm and params"""
        if self.label is not None:
            return self.label
        settings = ", ".join(f"{key}={value}" for key, value in flatten_params(self.params).items())
        return f"{self.algorithm} {settings}" if settings else self.algorithm

    def to_dict(self) -> dict[str, Any]:
        """:return: a JSON-serialisable dict; :meth:`from_dict` rebuilds the spec"""
        return {**json.loads(canonical_json(self.content())), "label": self.label}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunSpec:
        """
        :param data: the output of :meth:`to_dict`
        :return: the spec
        """
        derived = ("resolved", "version")  # recorded for the reader, recomputed by content()
        return cls(**{key: value for key, value in data.items() if key not in derived})

    def row_prefix(self) -> dict[str, Any]:
        """:return: the columns that identify this run in each of its rows"""
        prefix: dict[str, Any] = {
            "run_id": self.run_id,
            "config": self.config,
            "algorithm": self.algorithm,
            "env": self.env_id,
            "seed": int(self.seed),
            "total_timesteps": int(self.total_timesteps),
        }
        taken = set(RUN_COLUMNS) | set(EVAL_COLUMNS)
        for key, value in flatten_params(self.params).items():
            prefix[f"param.{key}" if key in taken else key] = value
        return prefix


@dataclasses.dataclass
class RunResult:
    """
    The outcome of :func:`run`.

    :param spec: the run
    :param rows: one tidy row per greedy evaluation
    :param duration: wall-clock seconds of construction and training
    :param model_path: the saved SB3 zip, if any
    :param monitor_path: the Monitor CSV (the first env's, with several), if any
    """

    spec: RunSpec
    rows: list[dict[str, Any]]
    duration: float
    model_path: Path | None = None
    monitor_path: Path | None = None

    @property
    def fieldnames(self) -> list[str]:
        """:return: the CSV columns of ``rows``"""
        return [*self.spec.row_prefix(), *EVAL_COLUMNS]

    @property
    def final_return(self) -> float | None:
        """:return: the last greedy discounted return, or ``None`` without evaluations"""
        return self.rows[-1]["discounted_return"] if self.rows else None


def default_total_timesteps(env_id: str, params: Mapping[str, Any] | None = None, n_envs: int = 1) -> int | None:
    """
    The thesis's budget on its MDPs: the trials of :data:`~sb3_dpg.common.planning.PROTOCOLS`
    (Islam 2015, §3.4), each of one episode, or of ``n_episodes`` episodes or ``n_steps`` steps per env.

    :param env_id: the env id
    :param params: the constructor arguments (``n_episodes``/``n_steps`` change the trial length)
    :param n_envs: training environments
    :return: the environment steps, or ``None`` for an env the thesis does not use
    """
    protocol = PROTOCOLS.get(env_id)
    if protocol is None:
        return None
    params = params or {}
    return protocol.timesteps(n_envs, params.get("n_episodes"), params.get("n_steps"))


def check_env_id(env_id: str) -> None:
    """
    Fail early, naming the registered ids that look alike, on an env id Gymnasium does not know.

    :param env_id: a registered id, or ``"module:Env-v0"`` (the module is imported first, as
        ``gym.make`` does, to register it)
    """
    module, _, name = env_id.rpartition(":")
    try:
        if module:
            importlib.import_module(module)
        gym.spec(name)
    except (gym.error.Error, ImportError) as error:
        registered = {key.casefold(): key for key in gym.registry}
        close = [registered[key] for key in difflib.get_close_matches(name.casefold(), registered, n=3, cutoff=0.6)]
        hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
        raise ValueError(f"Unknown env id {env_id!r}{hint} ({error})") from None


def make_run_env(spec: RunSpec, monitor_path: str | Path | None = None) -> DummyVecEnv:
    """
    :param spec: the run
    :param monitor_path: Monitor file prefix (``<prefix>.monitor.csv``; ``-<rank>`` is added with
        several envs), or ``None`` for an in-memory Monitor
    :return: the training environments
    """

    def factory(rank: int) -> Any:
        def make() -> gym.Env:
            env = gym.make(spec.env_id, **spec.env_kwargs)
            filename = None
            if monitor_path is not None:
                filename = str(monitor_path) if spec.n_envs == 1 else f"{monitor_path}-{rank}"
            return Monitor(env, filename=filename)

        return make

    return DummyVecEnv([factory(rank) for rank in range(spec.n_envs)])


def split_params(params: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """
    :param params: a run's parameters
    :return: the model's keyword arguments and the evaluation callback's (:data:`EVAL_PARAMS`)
    """
    model = {key: value for key, value in params.items() if key not in EVAL_PARAMS}
    return model, {key: value for key, value in params.items() if key in EVAL_PARAMS}


def make_run_model(spec: RunSpec, env: Any) -> LinearPolicyGradient:
    """
    :param spec: the run
    :param env: its environment
    :return: the model, seeded, ready to ``learn``
    """
    algorithm, kwargs = resolve_algorithm(spec.algorithm)
    model_params, _ = split_params(spec.params)
    return ALGORITHMS[algorithm](env=env, seed=int(spec.seed), **merge_params(kwargs, model_params))


def make_run_evaluation(spec: RunSpec) -> GreedyEvalCallback:
    """
    :param spec: the run
    :return: the callback that records its learning curve: the greedy policy's discounted return,
        every trial unless the run's ``eval_freq`` says otherwise, seeded from the model's seed
    """
    return GreedyEvalCallback(**split_params(spec.params)[1])


def run(
    spec: RunSpec,
    out_dir: str | Path | None = None,
    save_model: bool = False,
    save_monitor: bool = False,
    progress_bar: bool = False,
    verbose: int = 0,
) -> RunResult:
    """
    Train one model and return its learning curve. Exceptions propagate (a sweep records them).

    :param spec: the run
    :param out_dir: where ``models/<run_id>.zip`` and ``monitor/<run_id>.monitor.csv`` go;
        required by ``save_model`` and ``save_monitor``
    :param save_model: save the trained model (SB3 zip)
    :param save_monitor: write the training episodes' Monitor CSV
    :param progress_bar: show ``learn``'s progress bar
    :param verbose: the model's verbosity
    :return: the rows and the paths written
    """
    if (save_model or save_monitor) and out_dir is None:
        raise ValueError("save_model and save_monitor need an out_dir")
    out_dir = None if out_dir is None else Path(out_dir)
    monitor_path = None
    if save_monitor:
        assert out_dir is not None
        (out_dir / MONITOR_DIR).mkdir(parents=True, exist_ok=True)
        monitor_path = out_dir / MONITOR_DIR / spec.run_id
    start = time.perf_counter()
    env = make_run_env(spec, monitor_path)
    try:
        model = make_run_model(spec, env)
        if verbose:
            model.verbose = verbose
        evaluation = make_run_evaluation(spec)
        model.learn(total_timesteps=int(spec.total_timesteps), callback=evaluation, progress_bar=progress_bar)
        model_path = None
        if save_model:
            assert out_dir is not None
            model_path = out_dir / MODELS_DIR / f"{spec.run_id}.zip"
            model_path.parent.mkdir(parents=True, exist_ok=True)
            model.save(model_path)
    finally:
        env.close()
    prefix = spec.row_prefix()
    rows = [{**prefix, **{column: entry.get(column) for column in EVAL_COLUMNS}} for entry in evaluation.history]
    if monitor_path is not None:
        suffix = "" if spec.n_envs == 1 else "-0"
        monitor_path = monitor_path.with_name(f"{monitor_path.name}{suffix}.monitor.csv")
    return RunResult(spec, rows, time.perf_counter() - start, model_path, monitor_path)
