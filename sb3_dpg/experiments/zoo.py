"""
The rl-zoo hyperparameter files shipped with sb3-dpg and the models they describe.

``zoo_configs/<algo>.yml`` (installed as the package data ``sb3_dpg.zoo_configs``) holds one
entry per environment in RL Baselines3 Zoo's format: ``n_timesteps``, ``policy``, an optional
``n_envs`` / ``env_kwargs``, the algorithm's constructor arguments, with ``policy_kwargs`` as
the Python expression string rl-zoo evaluates (``"dict(features_kwargs=dict(n_centres=20))"``), and
rl-zoo's ``callback`` entry: the greedy evaluation, a
:class:`~sb3_dpg.common.callbacks.GreedyEvalCallback` with its ``eval_freq`` and ``n_eval_episodes``.
The files are read with ``importlib.resources``, so they are found in an installed wheel as
well as in a source checkout. The same files drive ``rl_zoo3`` (``sb3-dpg zoo train ...``, see
:mod:`sb3_dpg.experiments.rl_zoo3_plugin`); this module needs no rl_zoo3 and turns an entry into
constructor arguments exactly as rl-zoo's ``ExperimentManager`` does for these keys.

:func:`load_config` is the one loader of hyperparameter files: the shipped ones, and any YAML file a
user passes (``sb3-dpg train ... --config my.yml``), in rl-zoo's layout or as a plain mapping of
constructor arguments::

    config = load_config("andpg", "GridWorldMDP-v0")
    model = config.make_model(seed=0)
    callbacks = config.make_callbacks()  # the greedy evaluation: callbacks[0].history is the learning curve
    model.learn(config.n_timesteps, callback=callbacks)
"""

from __future__ import annotations

import copy
import dataclasses
import importlib
import os
import re
from importlib import resources
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from sb3_dpg import ALGORITHMS
from sb3_dpg.common.base_class import LinearPolicyGradient, check_argument_names, check_policy_argument_names

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

#: The package whose data files are the rl-zoo configurations.
ZOO_CONFIG_PACKAGE = "sb3_dpg.zoo_configs"

#: rl-zoo keys that set up the experiment rather than the algorithm's constructor.
EXPERIMENT_KEYS = ("n_timesteps", "n_envs", "env_kwargs", "callback")

#: rl-zoo keys this module does not reproduce (wrappers, normalisation): use rl_zoo3 for those.
UNSUPPORTED_KEYS = ("normalize", "frame_stack", "env_wrapper", "vec_env_wrapper", "monitor_kwargs")

#: The class path of the greedy evaluation in a ``callback`` entry.
GREEDY_EVAL_CALLBACK = "sb3_dpg.common.callbacks.GreedyEvalCallback"

# Names a policy_kwargs string may use. rl-zoo calls eval() with its module globals; the linear
# policies need nothing beyond literals and dict/list/tuple, so nothing else is exposed.
_POLICY_KWARGS_NAMES: dict[str, Any] = {"__builtins__": {}, "dict": dict, "list": list, "tuple": tuple}


def zoo_name(algorithm: str) -> str:
    """
    :param algorithm: an algorithm name in any case (``"ANDPG"``, ``"andpg"``)
    :return: the rl-zoo spelling: lower case, as in ``--algo andpg`` and ``andpg.yml``
    """
    name = algorithm.lower()
    if name.upper() not in ALGORITHMS:
        raise ValueError(f"Unknown algorithm {algorithm!r}; choose one of {[key.lower() for key in ALGORITHMS]}")
    return name


def algorithm_class(algorithm: str) -> type[LinearPolicyGradient]:
    """
    :param algorithm: an algorithm name in any case
    :return: its class from ``sb3_dpg.ALGORITHMS``
    """
    return ALGORITHMS[zoo_name(algorithm).upper()]


def config_file(algorithm: str) -> Traversable:
    """
    :param algorithm: an algorithm name in any case
    :return: the shipped ``<algo>.yml`` as an importlib resource (``resources.as_file`` gives a path)
    """
    resource = resources.files(ZOO_CONFIG_PACKAGE) / f"{zoo_name(algorithm)}.yml"
    if not resource.is_file():
        raise FileNotFoundError(f"No rl-zoo configuration {resource.name} in the package {ZOO_CONFIG_PACKAGE}")
    return resource


def load_zoo_file(algorithm: str) -> dict[str, dict[str, Any]]:
    """
    :param algorithm: an algorithm name in any case
    :return: the whole file: env id -> raw rl-zoo hyperparameters
    """
    return yaml.safe_load(config_file(algorithm).read_text(encoding="utf-8"))


def available_env_ids(algorithm: str) -> list[str]:
    """
    :param algorithm: an algorithm name in any case
    :return: the env ids with an entry in the algorithm's file, in file order
    """
    return list(load_zoo_file(algorithm))


def _is_zoo_layout(data: dict[Any, Any]) -> bool:
    # rl-zoo files are keyed by env id (or "default"); a plain mapping by constructor arguments.
    return any(key == "default" or key in gym.registry for key in data)


def read_hyperparams(path: str | os.PathLike[str], env_id: str) -> dict[str, Any]:
    """
    The raw hyperparameters of ``env_id`` in a YAML file of the user's.

    :param path: an rl-zoo style file (``{env_id: {...}}``, with rl-zoo's ``"default"`` entry as the
        fallback) or a plain mapping of constructor arguments (used for any env)
    :param env_id: the env whose entry to take
    :return: a copy of the entry, as written in the file
    """
    with open(path, encoding="utf-8") as stream:
        data = yaml.safe_load(stream) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path} must hold a mapping, got {type(data).__name__}")
    if _is_zoo_layout(data):
        return _entry(data, env_id, str(path))
    # Keyed by env ids of which none is registered: not a plain mapping, but a file without this env's entry.
    looks_keyed_by_env = [key for key in data if isinstance(key, str) and re.search(r"-v\d+$", key)]
    if looks_keyed_by_env:
        raise ValueError(
            f"{path}: the keys {looks_keyed_by_env} look like env ids, which no registered env has: a file keyed by "
            f"env ids needs an entry for {env_id!r} (or a 'default' one)"
        )
    return copy.deepcopy(data)


def _entry(entries: dict[str, Any], env_id: str, where: str) -> dict[str, Any]:
    entry = entries.get(env_id, entries.get("default"))
    if entry is None:
        raise KeyError(f"No hyperparameters for {env_id!r} in {where}; the file covers {list(entries)}")
    if not isinstance(entry, dict):
        raise ValueError(f"The {env_id!r} entry of {where} must be a mapping, got {type(entry).__name__}")
    return copy.deepcopy(entry)


def load_hyperparams(algorithm: str, env_id: str) -> dict[str, Any]:
    """
    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the file (rl-zoo's ``"default"`` entry is used otherwise, if any)
    :return: a copy of the raw rl-zoo entry, as written in the YAML file
    """
    return _entry(load_zoo_file(algorithm), env_id, f"the shipped {config_file(algorithm).name} of {zoo_name(algorithm)}")


@dataclasses.dataclass
class ZooConfig:
    """
    An rl-zoo entry split into the experiment's settings and the algorithm's constructor arguments.

    :param algorithm: the rl-zoo algorithm name (lower case)
    :param env_id: the Gymnasium id
    :param n_timesteps: the training budget in environment steps (``None`` when the file gives none)
    :param n_envs: number of parallel environments
    :param env_kwargs: keyword arguments of ``gym.make``
    :param model_kwargs: the constructor's keyword arguments (``policy`` included), evaluated as rl-zoo does
    :param callbacks: the ``callback`` entry as ``(class path, kwargs)`` pairs (:func:`parse_callbacks`)
    """

    algorithm: str
    env_id: str
    n_timesteps: int | None
    n_envs: int = 1
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    model_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    callbacks: list[tuple[str, dict[str, Any]]] = dataclasses.field(default_factory=list)

    def budget(self, n_timesteps: int | None = None) -> int:
        """
        :param n_timesteps: a budget that replaces the file's
        :return: ``n_timesteps``, or else the file's
        """
        budget = self.n_timesteps if n_timesteps is None else n_timesteps
        if budget is None:
            raise ValueError(f"The entry for {self.algorithm} on {self.env_id} has no n_timesteps: pass n_timesteps")
        return int(budget)

    @property
    def algorithm_class(self) -> type[LinearPolicyGradient]:
        """:return: the class the entry configures"""
        return algorithm_class(self.algorithm)

    def make_env(self, seed: int | None = None) -> Any:
        """
        :param seed: seed of the environments
        :return: the training VecEnv (``n_envs`` copies, each in a Monitor, as rl-zoo builds it)
        """
        return make_vec_env(self.env_id, n_envs=self.n_envs, seed=seed, env_kwargs=self.env_kwargs)

    def make_model(self, seed: int | None = None, verbose: int = 0, **overrides: Any) -> LinearPolicyGradient:
        """
        :param seed: seed of the model and its environments
        :param verbose: the model's verbosity
        :param overrides: constructor arguments that replace the file's (e.g. ``behaviour_std=0.2``)
        :return: the model on a fresh training env, ready to ``learn(self.n_timesteps, callback=self.make_callbacks())``
        """
        kwargs = {**self.model_kwargs, **overrides}
        return self.algorithm_class(env=self.make_env(seed), seed=seed, verbose=verbose, **kwargs)

    def make_callbacks(self) -> list[BaseCallback]:
        """:return: fresh instances of the entry's callbacks, in file order (as rl-zoo builds them)"""
        callbacks = []
        for name, kwargs in self.callbacks:
            module, _, class_name = name.rpartition(".")
            callbacks.append(getattr(importlib.import_module(module), class_name)(**kwargs))
        return callbacks

    def greedy_eval_kwargs(self) -> dict[str, Any] | None:
        """:return: the keyword arguments of the entry's GreedyEvalCallback, or ``None`` if it has none"""
        for name, kwargs in self.callbacks:
            if name == GREEDY_EVAL_CALLBACK:
                return dict(kwargs)
        return None


def parse_callbacks(value: Any) -> list[tuple[str, dict[str, Any]]]:
    """
    :param value: an rl-zoo ``callback`` entry: ``None``, a class path, ``{class path: kwargs}``, or a
        list of those (rl_zoo3's ``get_callback_list`` syntax)
    :return: ``(class path, kwargs)`` per callback
    """
    if value is None:
        return []
    parsed = []
    for item in value if isinstance(value, list) else [value]:
        if isinstance(item, str):
            parsed.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            ((name, kwargs),) = item.items()
            parsed.append((str(name), dict(kwargs or {})))
        else:
            raise ValueError(f"A callback entry is a class path or {{class path: kwargs}} (as in rl-zoo), got {item!r}")
    return parsed


def greedy_eval_entry(**kwargs: Any) -> list[dict[str, dict[str, Any]]]:
    """
    :param kwargs: the keyword arguments of :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`
    :return: the rl-zoo ``callback`` entry of that callback alone, e.g. for ``load_config(..., callback=...)``
    """
    return [{GREEDY_EVAL_CALLBACK: kwargs}]


def parse_policy_kwargs(value: Any) -> Any:
    """
    :param value: ``policy_kwargs`` from a zoo file: rl-zoo writes it as a Python expression string
    :return: the evaluated mapping (as rl-zoo evaluates it: only ``dict`` and the like in scope), or ``value``
    """
    return eval(value, dict(_POLICY_KWARGS_NAMES)) if isinstance(value, str) else value


def hyperparams_to_config(algorithm: str, env_id: str, hyperparams: dict[str, Any]) -> ZooConfig:
    """
    Turn raw rl-zoo hyperparameters into a :class:`ZooConfig`, as rl-zoo's ``ExperimentManager``
    preprocesses them: the experiment keys (and the ``callback`` entry) are taken out and a
    ``policy_kwargs`` string is evaluated.

    :param algorithm: an algorithm name in any case
    :param env_id: the Gymnasium id
    :param hyperparams: one entry of a zoo file (not modified)
    :return: the configuration
    """
    hyperparams = copy.deepcopy(hyperparams)
    unsupported = sorted(set(hyperparams) & set(UNSUPPORTED_KEYS))
    if unsupported:
        raise ValueError(
            f"The keys {unsupported} need rl-zoo's ExperimentManager: train through `sb3-dpg zoo train ...` instead"
        )
    n_timesteps = hyperparams.pop("n_timesteps", None)
    n_envs = int(hyperparams.pop("n_envs", 1))
    env_kwargs = hyperparams.pop("env_kwargs", None) or {}
    callbacks = parse_callbacks(hyperparams.pop("callback", None))
    cls, where = algorithm_class(algorithm), f"The hyperparameters for {env_id}"
    check_argument_names(cls, hyperparams, where)
    if "policy_kwargs" in hyperparams:
        hyperparams["policy_kwargs"] = parse_policy_kwargs(hyperparams["policy_kwargs"])
        check_policy_argument_names(cls, hyperparams["policy_kwargs"], where)
    budget = None if n_timesteps is None else int(float(n_timesteps))
    return ZooConfig(zoo_name(algorithm), env_id, budget, n_envs, env_kwargs, hyperparams, callbacks)


def load_config(
    algorithm: str, env_id: str, path: str | os.PathLike[str] | None = None, **hyperparams_overrides: Any
) -> ZooConfig:
    """
    The one loader of hyperparameter files.

    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the file
    :param path: a YAML file of the user's (see :func:`read_hyperparams`); default the algorithm's
        shipped ``zoo_configs/<algo>.yml``
    :param hyperparams_overrides: raw rl-zoo hyperparameters that replace the file's, like rl-zoo's
        ``-params`` (e.g. ``n_timesteps=1000``, or ``callback=greedy_eval_entry(n_eval_episodes=2)``)
    :return: the configuration
    """
    hyperparams = load_hyperparams(algorithm, env_id) if path is None else read_hyperparams(path, env_id)
    hyperparams.update(hyperparams_overrides)
    return hyperparams_to_config(algorithm, env_id, hyperparams)


def train(
    algorithm: str,
    env_id: str,
    n_timesteps: int | None = None,
    seed: int | None = None,
    verbose: int = 0,
    path: str | os.PathLike[str] | None = None,
    **overrides: Any,
) -> tuple[LinearPolicyGradient, list[BaseCallback]]:
    """
    Build the model of a configuration file and train it with the file's callbacks.

    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the file
    :param n_timesteps: the budget (default: the file's ``n_timesteps``)
    :param seed: seed of the model and its environments
    :param verbose: the model's verbosity
    :param path: the hyperparameter file (default the shipped one, see :func:`load_config`)
    :param overrides: constructor arguments that replace the file's
    :return: the trained model and the callbacks it was trained with (the greedy evaluation's
        ``history`` is the learning curve)
    """
    config = load_config(algorithm, env_id, path)
    budget = config.budget(n_timesteps)
    model = config.make_model(seed=seed, verbose=verbose, **overrides)
    callbacks = config.make_callbacks()
    return model.learn(budget, callback=callbacks), callbacks
