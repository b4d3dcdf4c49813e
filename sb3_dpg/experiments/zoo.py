"""
The rl-zoo hyperparameter files shipped with sb3-dpg and the models they describe.

``zoo_configs/<algo>.yml`` (installed as the package data ``sb3_dpg.zoo_configs``) holds one
entry per environment in RL Baselines3 Zoo's format: ``n_timesteps``, ``policy``, an optional
``n_envs`` / ``env_kwargs``, and the algorithm's constructor arguments, with ``policy_kwargs`` as
the Python expression string rl-zoo evaluates (``"dict(features_kwargs=dict(n_centres=20))"``).
The files are read with :mod:`importlib.resources`, so they are found in an installed wheel as
well as in a source checkout. The same files drive ``rl_zoo3`` (see
:mod:`sb3_dpg.experiments.rl_zoo3_plugin`); this module needs no rl_zoo3 and turns an entry into
constructor arguments exactly as rl-zoo's ``ExperimentManager`` does for these keys::

    config = load_config("andpg", "GridWorldMDP-v0")
    model = config.make_model(seed=0)
    model.learn(config.n_timesteps)
"""

from __future__ import annotations

import copy
import dataclasses
from importlib import resources
from typing import TYPE_CHECKING, Any

import yaml
from stable_baselines3.common.env_util import make_vec_env

from sb3_dpg import ALGORITHMS
from sb3_dpg.common.base_class import LinearPolicyGradient

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

#: The package whose data files are the rl-zoo configurations.
ZOO_CONFIG_PACKAGE = "sb3_dpg.zoo_configs"

#: rl-zoo keys that set up the experiment rather than the algorithm's constructor.
EXPERIMENT_KEYS = ("n_timesteps", "n_envs", "env_kwargs")

#: rl-zoo keys this module does not reproduce (wrappers, normalisation, callbacks): use rl_zoo3 for those.
UNSUPPORTED_KEYS = ("normalize", "frame_stack", "env_wrapper", "vec_env_wrapper", "callback", "monitor_kwargs")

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


def load_hyperparams(algorithm: str, env_id: str) -> dict[str, Any]:
    """
    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the file (rl-zoo's ``"default"`` entry is used otherwise, if any)
    :return: a copy of the raw rl-zoo entry, as written in the YAML file
    """
    entries = load_zoo_file(algorithm)
    if env_id in entries:
        return copy.deepcopy(entries[env_id])
    if "default" in entries:
        return copy.deepcopy(entries["default"])
    raise KeyError(f"No hyperparameters for {zoo_name(algorithm)} on {env_id!r}; the file covers {list(entries)}")


@dataclasses.dataclass
class ZooConfig:
    """
    An rl-zoo entry split into the experiment's settings and the algorithm's constructor arguments.

    :param algorithm: the rl-zoo algorithm name (lower case)
    :param env_id: the Gymnasium id
    :param n_timesteps: the training budget in environment steps
    :param n_envs: number of parallel environments
    :param env_kwargs: keyword arguments of ``gym.make``
    :param model_kwargs: the constructor's keyword arguments (``policy`` included), evaluated as rl-zoo does
    """

    algorithm: str
    env_id: str
    n_timesteps: int
    n_envs: int = 1
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    model_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)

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
        :param overrides: constructor arguments that replace the file's (e.g. ``eval_freq=0``)
        :return: the model on a fresh training env, ready to ``learn(self.n_timesteps)``
        """
        kwargs = {**self.model_kwargs, **overrides}
        return self.algorithm_class(env=self.make_env(seed), seed=seed, verbose=verbose, **kwargs)


def parse_policy_kwargs(value: Any) -> Any:
    """
    :param value: ``policy_kwargs`` from a zoo file: rl-zoo writes it as a Python expression string
    :return: the evaluated mapping (as rl-zoo evaluates it: only ``dict`` and the like in scope), or ``value``
    """
    return eval(value, dict(_POLICY_KWARGS_NAMES)) if isinstance(value, str) else value


def hyperparams_to_config(algorithm: str, env_id: str, hyperparams: dict[str, Any]) -> ZooConfig:
    """
    Turn raw rl-zoo hyperparameters into a :class:`ZooConfig`, as rl-zoo's ``ExperimentManager``
    preprocesses them: the experiment keys are taken out and a ``policy_kwargs`` string is evaluated.

    :param algorithm: an algorithm name in any case
    :param env_id: the Gymnasium id
    :param hyperparams: one entry of a zoo file (not modified)
    :return: the configuration
    """
    hyperparams = copy.deepcopy(hyperparams)
    unsupported = sorted(set(hyperparams) & set(UNSUPPORTED_KEYS))
    if unsupported:
        raise ValueError(
            f"The keys {unsupported} need rl-zoo's ExperimentManager: train through "
            "`python -m sb3_dpg.experiments.rl_zoo3_plugin train ...` instead"
        )
    if "n_timesteps" not in hyperparams:
        raise ValueError(f"The entry for {zoo_name(algorithm)} on {env_id} has no n_timesteps")
    n_timesteps = int(hyperparams.pop("n_timesteps"))
    n_envs = int(hyperparams.pop("n_envs", 1))
    env_kwargs = hyperparams.pop("env_kwargs", None) or {}
    if "policy_kwargs" in hyperparams:
        hyperparams["policy_kwargs"] = parse_policy_kwargs(hyperparams["policy_kwargs"])
    return ZooConfig(zoo_name(algorithm), env_id, n_timesteps, n_envs, env_kwargs, hyperparams)


def load_config(algorithm: str, env_id: str, **hyperparams_overrides: Any) -> ZooConfig:
    """
    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the algorithm's file
    :param hyperparams_overrides: raw rl-zoo hyperparameters that replace the file's, like rl-zoo's
        ``-params`` (e.g. ``n_timesteps=1000``)
    :return: the configuration
    """
    hyperparams = load_hyperparams(algorithm, env_id)
    hyperparams.update(hyperparams_overrides)
    return hyperparams_to_config(algorithm, env_id, hyperparams)


def train(
    algorithm: str,
    env_id: str,
    n_timesteps: int | None = None,
    seed: int | None = None,
    verbose: int = 0,
    **overrides: Any,
) -> LinearPolicyGradient:
    """
    Build the model of a shipped configuration and train it.

    :param algorithm: an algorithm name in any case
    :param env_id: a Gymnasium id with an entry in the algorithm's file
    :param n_timesteps: the budget (default: the file's ``n_timesteps``)
    :param seed: seed of the model and its environments
    :param verbose: the model's verbosity
    :param overrides: constructor arguments that replace the file's
    :return: the trained model
    """
    config = load_config(algorithm, env_id)
    model = config.make_model(seed=seed, verbose=verbose, **overrides)
    return model.learn(config.n_timesteps if n_timesteps is None else n_timesteps)
