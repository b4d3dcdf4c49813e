"""The learning loop shared by every estimator, direction and step rule (Islam 2015, §2.5, §3.4)."""

from __future__ import annotations

import collections
import dataclasses
import difflib
import inspect
import io
import math
import pathlib
import sys
import time
import warnings
import zipfile
import zlib
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar, TypeVar

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.save_util import load_from_zip_file, open_path
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback
from stable_baselines3.common.utils import safe_mean
from threadpoolctl import threadpool_limits

from sb3_dpg.common.buffers import TrialBatch, TrialBuffer
from sb3_dpg.common.exploration import Exploration, make_exploration
from sb3_dpg.common.features import check_observation_space
from sb3_dpg.common.lstd import CriticFit
from sb3_dpg.common.noise import BlockNormalNoise
from sb3_dpg.common.planning import check_trial_length, plan_trials
from sb3_dpg.common.policies import LinearPolicy, check_action_space
from sb3_dpg.common.step_rules import (
    ActionGeometry,
    DirectionEstimate,
    StepRule,
    StepUpdate,
    make_step_rule,
)

SelfLinearPolicyGradient = TypeVar("SelfLinearPolicyGradient", bound="LinearPolicyGradient")

DIRECTIONS = ("vanilla", "natural")
#: What the critic's action features are built from (see ``critic_actions``).
CRITIC_ACTIONS = ("behaviour", "executed")
#: The instruments of the critic's action block (see ``critic_instruments``).
CRITIC_INSTRUMENTS = ("features", "noise")

#: The learning-rule defaults of DPG, NDPG (and, for the step and the critic, SPG, NSPG), the same for
#: every task: a step measured in action space, exploration annealed over the run but kept as wide as
#: the distance the critic sees to its maximum, and wider while the critic's quadratic model of ``Q``
#: holds over the noise (:class:`~sb3_dpg.common.exploration.ModelRangeExploration`; SPG and NSPG keep
#: the adaptive rule without the widening, ``sb3_dpg.spg.spg.DEFAULT_EXPLORATION``), and a critic
#: refitted for the current θ on the last 10 trials with centred rewards and its constant
#: left out of the ridge, whose horizon grows from 20 steps (γ = 0.95) to the task's over the first 30 %
#: of the run. The run has two phases: over its first half
#: σ anneals, and over its second the trust region averages its Newton steps (:class:`TrustRegionStep`).
#: Only the feature maps differ per task.
SHARED_DEFAULTS: dict[str, Any] = {
    "step_rule": "trust_region",
    "behaviour_std": "model_range",
    "critic_window": 10,
    "critic_forgetting": 0.0,
    "critic_reward_centering": True,
    "critic_ridge_intercept": False,
    "critic_gamma_start": 0.95,
}

#: The critic of the thesis's reproduction (Islam 2015, ch. 4): this trial's batch, earlier trials'
#: statistics carried with forgetting 0.9, raw rewards.
THESIS_CRITIC: dict[str, Any] = {
    "critic_window": 1,
    "critic_forgetting": 0.9,
    "critic_reward_centering": False,
    "critic_ridge_intercept": True,
    "critic_gamma_start": None,
}


#: Constructor arguments removed in favour of :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`
#: (as SB3 1.7.0 removed ``eval_env``, ``eval_freq`` and ``n_eval_episodes`` for ``EvalCallback``).
REMOVED_EVALUATION_ARGUMENTS = ("eval_env", "eval_freq", "n_eval_episodes")

#: Attributes of model files saved while the evaluation was part of the algorithm; dropped on load.
_LEGACY_EVALUATION_ATTRIBUTES = (*REMOVED_EVALUATION_ARGUMENTS, "eval_history", "_eval_rng", "_warned_no_eval")


def _reject_unknown_arguments(cls: type, kwargs: dict[str, Any]) -> None:
    """
    Fail on constructor arguments the class does not take, naming the callback that replaced the
    evaluation arguments when one of those is among them.

    :param cls: the algorithm class
    :param kwargs: the arguments no parameter took
    """
    if not kwargs:
        return
    removed = [name for name in kwargs if name in REMOVED_EVALUATION_ARGUMENTS]
    if removed:
        raise TypeError(
            f"{cls.__name__}() got {', '.join(map(repr, removed))}: the greedy evaluation is a callback now, "
            "as SB3's EvalCallback replaced these arguments in 1.7.0. Pass "
            "callback=GreedyEvalCallback(eval_freq=..., n_eval_episodes=..., eval_env=...) "
            "(from sb3_dpg.common.callbacks) to learn(), and read its history."
        )
    accepted = cls.constructor_arguments()
    raise TypeError(f"{cls.__name__}() got unexpected keyword arguments {sorted(kwargs)}{_close_matches(kwargs, accepted)}")


def init_parameters(klass: type, top: type | None = None) -> list[inspect.Parameter]:
    """
    The keyword parameters of a constructor and of those it passes its ``**kwargs`` on to.

    :param klass: the class
    :param top: the last class of the MRO to read (default: the whole MRO)
    :return: the own keyword parameters (not ``self``) of every class that defines ``__init__``, nearest
        class first: a name appears once for each class that declares it
    """
    mro = klass.__mro__ if top is None else klass.__mro__[: klass.__mro__.index(top) + 1]
    keyword = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return [
        parameter
        for cls in mro
        if "__init__" in vars(cls)
        for parameter in list(inspect.signature(cls.__init__).parameters.values())[1:]
        if parameter.kind in keyword
    ]


def _close_matches(names: Iterable[str], accepted: Iterable[str]) -> str:
    """:return: `` (did you mean: 'x' -> 'y'?)`` for the names with a close accepted one, else ``""``"""
    accepted = sorted(accepted)
    closest = {name: difflib.get_close_matches(str(name), accepted, n=1) for name in names}
    hints = [f"{name!r} -> {close[0]!r}" for name, close in closest.items() if close]
    return f" (did you mean: {', '.join(hints)}?)" if hints else ""


def check_argument_names(cls: type[LinearPolicyGradient], names: Iterable[str], where: str, also: Iterable[str] = ()) -> None:
    """
    Fail on names that are not keyword arguments of ``cls``'s constructor: for configuration files,
    command lines and run specs, which would otherwise fail only when each run builds its model.

    :param cls: the algorithm class
    :param names: the argument names given
    :param where: what gave them, for the message (e.g. the file's path)
    :param also: further names that are accepted there (e.g. the evaluation's settings)
    :raises ValueError: naming the unknown names and the closest accepted ones
    """
    accepted = cls.constructor_arguments() | set(also)
    unknown = sorted(str(name) for name in names if name not in accepted)
    if unknown:
        raise ValueError(
            f"{where}: {unknown} {'is not an argument' if len(unknown) == 1 else 'are not arguments'} of "
            f"{cls.__name__}{_close_matches(unknown, accepted)}; see help({cls.__name__}) for its arguments"
        )


#: SB3 policy arguments for networks, which a linear policy does not have.
_NETWORK_ARGUMENTS = frozenset(
    {"net_arch", "activation_fn", "features_extractor_class", "features_extractor_kwargs", "optimizer_class", "n_critics"}
)


def _unknown_policy_arguments(policy_class: type[BasePolicy], names: Iterable[str]) -> str | None:
    """
    :param policy_class: the policy an algorithm builds
    :param names: the keys of the user's ``policy_kwargs``
    :return: the message naming those the policy does not take, and the ones it does, or ``None`` if it takes all
    """
    if not (isinstance(policy_class, type) and issubclass(policy_class, LinearPolicy)):
        return None  # a policy of another kind checks its own arguments
    accepted = {parameter.name for parameter in init_parameters(policy_class, top=LinearPolicy)}
    accepted -= {"observation_space", "action_space", "lr_schedule"}
    unknown = sorted(str(name) for name in names if name not in accepted)
    if not unknown:
        return None
    network = (
        " sb3-dpg's policies are linear in a feature map, with no network: choose the map with features=... "
        "(e.g. features='rbf', features_kwargs=dict(n_centres=...)), and the critic's baseline with value_features=..."
        if _NETWORK_ARGUMENTS & set(unknown)
        else ""
    )
    return (
        f"policy_kwargs {unknown} {'is not an argument' if len(unknown) == 1 else 'are not arguments'} of "
        f"{policy_class.__name__}{_close_matches(unknown, accepted)}; it takes {sorted(policy_class.user_arguments)} "
        f"(the algorithm sets the rest from its own arguments).{network}"
    )


def check_policy_argument_names(cls: type[LinearPolicyGradient], policy_kwargs: Any, where: str) -> None:
    """
    Fail on ``policy_kwargs`` keys that ``cls``'s policy does not take: for configuration files, command lines
    and run specs, as :func:`check_argument_names` does for the algorithm's own arguments.

    :param cls: the algorithm class
    :param policy_kwargs: the ``policy_kwargs`` given (anything but a mapping is left to the constructor)
    :param where: what gave them, for the message
    :raises ValueError: naming the unknown keys, the closest accepted ones and the arguments the policy takes
    """
    if isinstance(policy_kwargs, Mapping):
        message = _unknown_policy_arguments(cls.policy_aliases.get("LinearPolicy"), policy_kwargs)
        if message:
            raise ValueError(f"{where}: {message}")


class NonFiniteDataError(RuntimeError):
    """The environment returned a non-finite observation or reward."""


def check_model_file(path: str | pathlib.Path | io.BufferedIOBase) -> None:
    """
    Fail with a clear error on a file that is not a saved model, before SB3 tries to unpickle it
    (SB3 reports a truncated file as a failed ``assert``, and random bytes without the way out).

    :param path: the file (``.zip`` may be omitted, as in SB3) or an open binary stream
    """
    file = open_path(path, "r", verbose=0, suffix="zip")
    name = getattr(file, "name", path)
    position = file.tell() if file is path else None
    try:
        with zipfile.ZipFile(file) as archive:
            missing = {"data", "policy.pth"} - set(archive.namelist())
            # testzip() reads every member and checks its CRC: a damaged archive fails here, not mid-unpickle.
            damaged = None if missing else archive.testzip()
            reason = f"it lacks {sorted(missing)}" if missing else f"its member {damaged!r} is damaged" if damaged else ""
    except (zipfile.BadZipFile, EOFError, zlib.error) as error:
        reason = f"it is not a readable zip archive ({error})"
    finally:
        if position is None:
            file.close()
        else:
            file.seek(position)
    if reason:
        raise ValueError(
            f"{name} is not a valid sb3-dpg (Stable-Baselines3) model file: {reason}. "
            "Load a file written by model.save(); it may be truncated or damaged."
        )


def _saved_data(path: str | pathlib.Path | io.BufferedIOBase, custom_objects: dict[str, Any] | None) -> dict[str, Any]:
    """:return: the ``data`` of a model file (its attributes), leaving a stream where it was"""
    position = path.tell() if isinstance(path, io.BufferedIOBase) else None
    data, _, _ = load_from_zip_file(path, device="cpu", load_data=True, custom_objects=custom_objects, print_system_info=False)
    if position is not None:
        path.seek(position)  # type: ignore[union-attr]
    return data or {}


def _policy_family(policy: Any) -> type | None:
    """
    :return: the policy class right below :class:`LinearPolicy` that ``policy`` derives from -- one per
        gradient estimator (the deterministic and the Gaussian policy) -- or ``None`` for a policy that is
        not an sb3-dpg one
    """
    if not (isinstance(policy, type) and issubclass(policy, LinearPolicy)):
        return None
    return next((klass for klass in policy.__mro__ if LinearPolicy in klass.__bases__), LinearPolicy)


def _check_saved_policy(cls: type[LinearPolicyGradient], saved: Any, where: Any) -> None:
    """
    Fail with a clear error when a model file holds a policy that ``cls`` cannot run: one of the other
    gradient estimator, or another library's (SB3 would fail constructing it, on an argument it lacks).

    :param cls: the class ``load`` was called on
    :param saved: the file's ``policy_class``
    :param where: the file, for the message
    """
    expected = cls.policy_aliases.get("LinearPolicy")
    if not isinstance(saved, type) or expected is None:
        return  # a class that did not unpickle is SB3's to report
    family = _policy_family(saved)
    if family is _policy_family(expected):
        return
    if family is None:
        hint = "it was saved by another algorithm: load it with that algorithm's class (e.g. stable_baselines3.TD3.load)"
    else:
        from sb3_dpg import ALGORITHMS  # the public classes; the package imports this module first

        owners = [name for name, klass in ALGORITHMS.items() if _policy_family(klass.policy_aliases["LinearPolicy"]) is family]
        hint = f"load it with the class of its gradient estimator ({', '.join(owners)}), e.g. {owners[0]}.load"
    raise ValueError(
        f"{where} holds a model whose policy is {saved.__module__}.{saved.__qualname__}, and {cls.__name__} runs "
        f"{expected.__name__}: {hint}"
    )


def _legacy_attributes(data: dict[str, Any]) -> dict[str, Any]:
    """
    :param data: a model file's attributes
    :return: the values a model file written before the critic window, reward centring and exploration
        rules existed implies for them (SB3 would otherwise keep the constructor's current defaults)
    """
    legacy: dict[str, Any] = {}
    if "critic_window" not in data:
        legacy.update(critic_window=1, critic_reward_centering=False)
    if "critic_ridge_intercept" not in data:
        legacy.update(critic_ridge_intercept=True)  # saved while the ridge shrank every weight
    if "critic_gamma_start" not in data:
        legacy.update(critic_gamma_start=None, critic_gamma_fraction=0.3, planned_trials=None)
    if "critic_actions" not in data:
        legacy.update(critic_actions="behaviour")
    if "critic_instruments" not in data:
        legacy.update(critic_instruments="features")
    if "max_importance_weight" in data and "importance_weighting" not in data:
        legacy.update(importance_weighting=True)  # an SPG saved while every sample was weighted
    if "exploration" not in data:
        behaviour_std = data.get("behaviour_std")
        exploration = None if behaviour_std is None else make_exploration(behaviour_std)
        legacy.update(exploration=exploration, behaviour_std_kwargs=None)
    return legacy


class LinearPolicyGradient(BaseAlgorithm):
    """
    Linear off-policy actor-critic with an LSTD-Q critic on compatible features
    (Islam 2015; Silver et al. 2014; Degris, White & Sutton 2012).

    One *learning trial* is one actor update: collect ``n_episodes`` episodes (or ``n_steps``
    steps per env) with the behaviour policy, fit the critic by LSTD-Q, form the direction
    (vanilla ``d = g`` or natural ``d = w``) and move θ by the step rule. Subclasses choose the
    policy (the gradient estimator) and defaults.

    The greedy evaluation of ``μ_θ`` (the thesis's learning curves) is a callback, as in SB3:
    ``model.learn(n, callback=GreedyEvalCallback())`` (:mod:`~sb3_dpg.common.callbacks`). The logger
    dumps the statistics of trial ``k`` when trial ``k + 1`` starts, after the callbacks'
    ``on_rollout_start`` (where the callback evaluates the θ of trial ``k``), or when training ends: each
    row holds the ``train/`` values of an update and the ``eval/`` values of the θ it produced.

    The first positional argument may be the environment: ``NDPG(env)`` is
    ``NDPG("LinearPolicy", env)``.

    :param policy: ``"LinearPolicy"`` or a :class:`LinearPolicy` subclass (or the env, see above)
    :param env: the environment or its registered id
    :param step_rule: a name of :func:`~sb3_dpg.common.step_rules.make_step_rule`
        (``"decay"``, ``"adaptive"``, ``"momentum"``, ``"nesterov"``, ...), a ``StepRule`` or a float
    :param step_rule_kwargs: keyword arguments of the step rule (for ``"decay"``, missing ``a``/``b``
        come from the class's ``default_decay``)
    :param direction: ``"vanilla"`` (``d = g``) or ``"natural"`` (``d = w``)
    :param n_episodes: episodes per trial (counted over all envs); default 1
    :param n_steps: steps per env per trial, instead of ``n_episodes``
    :param gamma: discount factor
    :param behaviour_std: the behaviour noise (:mod:`~sb3_dpg.common.exploration`): a float ``σ_β``,
        the standard deviation of white Gaussian noise, or the name of an exploration rule
        (``"constant"``, ``"anneal"``, ``"adaptive"``, ``"model_range"``, ...) or an
        :class:`~sb3_dpg.common.exploration.Exploration`; in the policy's normalised action units (half-widths
        of the action box)
    :param behaviour_std_kwargs: keyword arguments of the exploration rule named by ``behaviour_std``
        (``initial``, ``final``, ``fraction``, ...; not with a float or an instance)
    :param critic_ridge: ridge term ``λ`` of LSTD-Q
    :param critic_forgetting: forgetting factor ``κ`` for critic statistics kept across trials
    :param critic_recursive: Sherman-Morrison critic updates instead of one solve per trial
    :param critic_window: fit the critic on the transitions of the last this many trials, with the
        compatible features recomputed for the current θ (LSTD-Q is off-policy: the samples of older
        behaviour policies evaluate the current target policy, as in LSPI; Lagoudakis & Parr 2003).
        1 (default) fits the trial's own batch, with ``critic_forgetting`` carrying the statistics of
        earlier trials as they were; a window > 1 needs ``critic_forgetting=0``
    :param critic_reward_centering: fit the critic to rewards minus their running mean, a true
        terminal state worth the centred ``-r̄/(1-γ)`` (:class:`~sb3_dpg.common.lstd.LSTDQCritic`)
    :param critic_ridge_intercept: let the ridge ``λ`` shrink the weight of the baseline's constant
        feature too (default, the thesis's critic). ``False`` leaves it unshrunk, as ridge regression
        leaves its intercept, while ``γ < 1``: the constant's column of ``A`` is only ``T(1-γ)``, and
        the error of a shrunk constant leaks into ``w``. On ``LQR4D-v0`` held at the Riccati gain, a
        shrunk constant biases the critic's maximiser by about 2 % (``docs/site/critic.md``). Only a
        constant feature the baseline map names (``constant_index``) is left out
    :param critic_gamma_start: the discount ``γ₀`` of the critic's first fit; its horizon ``1/(1 - γ_t)``
        then grows linearly to ``1/(1 - gamma)`` over the first ``critic_gamma_fraction`` of the trials
        ``learn()`` plans, and stays there. A short horizon is what a few trials of data can estimate:
        with ``gamma`` near 1 and little data the compatible weights can point the wrong way (on a
        marginally stable LQR, with one 50-step episode, about as often as the right way), so the first
        steps follow the gradient of a nearer-sighted objective, which points the same way wherever
        the policy is still poor (an increasing discount; François-Lavet, Fonteneau & Ernst 2015).
        With the schedule, the horizon also has a guard. After a fit whose TD key matrix has an
        eigenvalue with a negative real part (:meth:`~sb3_dpg.common.lstd.LSTDQCritic.value_diverges`:
        the policy's discounted value diverges, as for an unstable closed loop with unbounded costs),
        the horizon is halved for the next fit. After a fit without one, it doubles back, up to the
        schedule's horizon. The factor is saved with the model and logged as
        ``train/critic_horizon_scale``.
        ``None`` (default) fits with ``gamma`` throughout, without the guard; a ``γ₀ >= gamma`` has no effect,
        and with ``gamma = 1`` the guard is off (a scale cannot shorten an infinite horizon)
    :param critic_gamma_fraction: the share of the planned trials, in (0, 1], over which the critic's
        horizon grows
    :param critic_actions: the actions the critic's action features are built from: ``"behaviour"``
        (default), the behaviour policy's draws as sampled, or ``"executed"``, the actions the env
        received, clipped to the policy's box ``[-1, 1]^m`` (what SB3's TD3 stores in its replay buffer).
        ``Q`` is a function of the executed action, flat beyond the box: a draw outside it is a sample
        of ``Q`` at the edge, and a quadratic model fitted at the draws bends to that kink, so its slope
        is biased wherever the box clips (too steep on an LQR; the critic page of the docs). A
        stochastic gradient needs the draw itself, the argument of its score function
    :param critic_instruments: the instruments of LSTD-Q's action block (LSTD is an instrumental-variable
        regression whose instruments are its own features; Bradtke & Barto 1996): ``"features"``
        (default), the action features themselves, built from ``a_t - μ_θ(s_t)`` at the θ being
        estimated, or ``"noise"``, the same features of the behaviour noise ``a_t - μ_θk(s_t)``, with the
        ``θ_k`` that collected the transition. For the window's older trials ``a_t - μ_θ(s_t)`` also
        holds ``μ_θk(s_t) - μ_θ(s_t)``, a function of the state, so the part of ``Q`` that the baseline
        features miss leaks into ``w``; the noise was drawn apart from the state, and as the instrument
        it leaves that part out while the regressors stay the features at ``θ`` (a deterministic
        gradient only: a stochastic one corrects its off-policy data by importance weights)
    :param on_nonfinite: ``"raise"`` (default) or ``"skip"`` a trial whose data is not finite
    :param log_interval: default number of trials between logger dumps in ``learn``
    :param stats_window_size: window of the ``rollout/`` episode statistics
    :param tensorboard_log: TensorBoard log folder
    :param policy_kwargs: keyword arguments of the policy (features, ``init_scale``, ...)
    :param verbose: 0 silent, 1 logger output, 2 debug
    :param seed: seed of the behaviour noise and the initial θ (and, by default, of a
        :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`'s evaluations)
    :param device: only ``"cpu"`` (and ``"auto"``, which means CPU): the hot path is numpy
    :param _init_setup_model: build the policy at construction (SB3 signature)
    :param kwargs: none are taken: the evaluation arguments of older versions raise a ``TypeError``
        naming :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {}
    #: The gradient estimator: ``"deterministic"`` (DPG, a behaviour policy is needed) or
    #: ``"stochastic"`` (SPG, whose Gaussian policy has its own ``policy_std``).
    gradient_estimator: ClassVar[str] = ""
    #: The step rule the constructor defaults to (and a tuning study of the class tunes).
    default_step_rule: ClassVar[str] = "decay"
    #: ``a`` and ``b`` of the ``"decay"`` rule when not given (tuned per class on the Toy MDP).
    default_decay: ClassVar[dict[str, float]] = {"a": 1.0, "b": 10.0}
    #: Constructor arguments of the thesis's reproduction, which its figure recipes pin.
    thesis_settings: ClassVar[dict[str, Any]] = {}
    policy: LinearPolicy

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: GymEnv | str | None = None,
        step_rule: str | StepRule | float = default_step_rule,
        step_rule_kwargs: dict[str, Any] | None = None,
        direction: str = "vanilla",
        n_episodes: int | None = None,
        n_steps: int | None = None,
        gamma: float = 0.99,
        behaviour_std: float | str | Exploration | None = 0.3,
        behaviour_std_kwargs: dict[str, Any] | None = None,
        critic_ridge: float = 0.03,
        critic_forgetting: float = 0.9,
        critic_recursive: bool = False,
        critic_window: int = 1,
        critic_reward_centering: bool = False,
        critic_ridge_intercept: bool = True,
        critic_gamma_start: float | None = None,
        critic_gamma_fraction: float = 0.3,
        critic_actions: str = "behaviour",
        critic_instruments: str = "features",
        on_nonfinite: str = "raise",
        log_interval: int = 10,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: str = "cpu",
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        _reject_unknown_arguments(type(self), kwargs)
        if env is None and not self._is_policy(policy):
            policy, env = "LinearPolicy", policy
        if str(device) not in ("cpu", "auto"):
            raise ValueError(f"sb3-dpg runs on the CPU (its hot path is numpy); got device={device!r}")
        self._check_hyperparameters(
            direction,
            n_episodes,
            n_steps,
            gamma,
            behaviour_std,
            on_nonfinite,
            log_interval,
            critic_ridge,
            critic_forgetting,
        )
        if isinstance(getattr(env, "observation_space", None), spaces.Space):
            # Before SB3 wraps the env: it transposes image observations, and the error should show the user's space.
            self._check_spaces(env.observation_space, env.action_space)  # type: ignore[union-attr]
        super().__init__(
            policy=policy,
            env=env,
            learning_rate=0.0,  # unused: the step rule sets the step size
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device="cpu",
            support_multi_env=True,
            seed=seed,
        )
        if self.env is not None:
            self._check_spaces(self.observation_space, self.action_space)
        if isinstance(step_rule, str) and step_rule == "decay":
            step_rule_kwargs = {**self.default_decay, **(step_rule_kwargs or {})}
        self.step_rule = make_step_rule(step_rule, **(step_rule_kwargs or {}))
        self.step_rule_kwargs = step_rule_kwargs
        self.direction = direction
        self.n_episodes = 1 if n_episodes is None and n_steps is None else n_episodes
        self.n_steps = n_steps
        self.gamma = float(gamma)
        self.behaviour_std = behaviour_std
        self.behaviour_std_kwargs = behaviour_std_kwargs
        self.exploration = None if behaviour_std is None else make_exploration(behaviour_std, **(behaviour_std_kwargs or {}))
        self.critic_ridge = critic_ridge
        self.critic_forgetting = critic_forgetting
        self.critic_recursive = critic_recursive
        if not (isinstance(critic_window, (int, np.integer)) and critic_window >= 1):
            raise ValueError(f"critic_window must be an integer >= 1 (trials of data the critic fits), got {critic_window!r}")
        if critic_window > 1 and critic_forgetting > 0:
            raise ValueError(
                f"critic_window={critic_window} refits the last trials' data for the current θ, and critic_forgetting="
                f"{critic_forgetting} would count that data twice: pass critic_window=1 to carry the statistics with "
                "forgetting (the thesis's critic), or critic_forgetting=0 to keep the window"
            )
        self.critic_window = int(critic_window)
        self.critic_reward_centering = bool(critic_reward_centering)
        self.critic_ridge_intercept = bool(critic_ridge_intercept)
        if critic_gamma_start is not None and not (
            isinstance(critic_gamma_start, (int, float, np.floating)) and 0.0 <= critic_gamma_start < 1.0
        ):
            raise ValueError(
                f"critic_gamma_start (the critic's first discount γ₀) must be in [0, 1) or None, got {critic_gamma_start!r}"
            )
        if not (isinstance(critic_gamma_fraction, (int, float, np.floating)) and 0.0 < critic_gamma_fraction <= 1.0):
            raise ValueError(
                f"critic_gamma_fraction must be a share of the planned trials in (0, 1], got {critic_gamma_fraction!r}"
            )
        self.critic_gamma_start = None if critic_gamma_start is None else float(critic_gamma_start)
        self.critic_gamma_fraction = float(critic_gamma_fraction)
        if critic_actions not in CRITIC_ACTIONS:
            raise ValueError(f"critic_actions must be one of {CRITIC_ACTIONS}, got {critic_actions!r}")
        if critic_actions == "executed" and self.gradient_estimator == "stochastic":
            raise ValueError(
                f"{type(self).__name__}'s compatible features are the score ∇log π(a|s) of the sampled action, which "
                "clipping would break: use critic_actions='behaviour' (critic_actions='executed' is for DPG)"
            )
        self.critic_actions = critic_actions
        if critic_instruments not in CRITIC_INSTRUMENTS:
            raise ValueError(f"critic_instruments must be one of {CRITIC_INSTRUMENTS}, got {critic_instruments!r}")
        if critic_instruments == "noise" and self.gradient_estimator == "stochastic":
            raise ValueError(
                f"{type(self).__name__}'s compatible features are the score of the sampled action, and its "
                "off-policy data are corrected by importance weights: use critic_instruments='features' "
                "(critic_instruments='noise' is for DPG)"
            )
        self.critic_instruments = critic_instruments
        self.critic_horizon_scale = 1.0
        self.planned_trials: int | None = None
        self.on_nonfinite = on_nonfinite
        self.log_interval = log_interval
        self.n_trials = 0
        #: Trials dropped for non-finite data (``on_nonfinite="skip"``).
        self.skipped_trials = 0
        self._behaviour_noise: BlockNormalNoise | None = None
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ construction

    @classmethod
    def constructor_arguments(cls) -> frozenset[str]:
        """
        :return: the keyword arguments the constructor takes: its own and those it passes on to the
            classes above it, up to this one (which rejects any other)
        """
        return frozenset(parameter.name for parameter in init_parameters(cls, top=LinearPolicyGradient))

    def _get_policy_from_name(self, policy_name: str) -> type[BasePolicy]:
        if policy_name not in self.policy_aliases:
            name = type(self).__name__
            raise ValueError(
                f"Policy {policy_name!r} unknown: {name} takes 'LinearPolicy' (the default: {name}(env) may leave it "
                "out) or a LinearPolicy subclass. Its policy is linear in a feature map, not a network: choose the "
                "map with policy_kwargs=dict(features=...)"
            )
        return super()._get_policy_from_name(policy_name)

    @classmethod
    def _is_policy(cls, policy: Any) -> bool:
        if isinstance(policy, str):
            return policy in cls.policy_aliases
        return isinstance(policy, type) and issubclass(policy, BasePolicy)

    @staticmethod
    def _check_hyperparameters(
        direction: str,
        n_episodes: int | None,
        n_steps: int | None,
        gamma: float,
        behaviour_std: float | str | Exploration | None,
        on_nonfinite: str,
        log_interval: int,
        critic_ridge: float,
        critic_forgetting: float,
    ) -> None:
        if direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")
        check_trial_length(1, n_episodes, n_steps)  # the env, and so n_envs, may come later
        if not (isinstance(gamma, (int, float, np.floating)) and 0.0 <= gamma <= 1.0):
            raise ValueError(f"gamma must be in [0, 1], got {gamma!r}")
        numeric = isinstance(behaviour_std, (int, float, np.floating, np.integer)) and not isinstance(behaviour_std, bool)
        if numeric and not (np.isfinite(behaviour_std) and behaviour_std >= 0):
            raise ValueError(f"behaviour_std (σ of the behaviour noise) must be >= 0, got {behaviour_std!r}")
        if on_nonfinite not in ("raise", "skip"):
            raise ValueError(f"on_nonfinite must be 'raise' or 'skip', got {on_nonfinite!r}")
        if not (isinstance(log_interval, (int, np.integer)) and log_interval >= 1):
            raise ValueError(f"log_interval must be an integer >= 1, got {log_interval!r}")
        # The critic checks these too, but under its own names (ridge, forgetting) and only once the policy is built.
        if not (np.isfinite(critic_ridge) and critic_ridge >= 0):
            raise ValueError(f"critic_ridge (the LSTD-Q ridge λ) must be >= 0, got {critic_ridge!r}")
        if not 0.0 <= critic_forgetting <= 1.0:
            raise ValueError(f"critic_forgetting (κ) must be in [0, 1], got {critic_forgetting!r}")

    @staticmethod
    def _check_spaces(observation_space: spaces.Space, action_space: spaces.Space) -> None:
        check_action_space(action_space)
        check_observation_space(observation_space)

    def _policy_kwargs(self) -> dict[str, Any]:
        """:return: the keyword arguments the algorithm passes to its policy"""
        return dict(
            gamma=self.gamma,
            critic_ridge=self.critic_ridge,
            critic_forgetting=self.critic_forgetting,
            critic_recursive=self.critic_recursive,
            critic_curvature=self.step_rule.uses_curvature
            or (self.exploration is not None and self.exploration.uses_curvature),
            critic_reward_centering=self.critic_reward_centering,
            critic_ridge_intercept=self.critic_ridge_intercept,
            seed=self.seed,
        )

    def _setup_model(self) -> None:
        self._check_spaces(self.observation_space, self.action_space)
        for name in _LEGACY_EVALUATION_ATTRIBUTES:  # a file saved while the evaluation was built in
            self.__dict__.pop(name, None)
        # Files saved before the noise was drawn in blocks hold the generator itself (tests/fixtures/ndpg_toy_v1.zip).
        legacy_generator = self.__dict__.pop("_rng", None)
        if legacy_generator is not None and self._behaviour_noise is None:
            self._behaviour_noise = BlockNormalNoise(legacy_generator)
        if self._behaviour_noise is None:  # a loaded model keeps its generators' state
            self.set_random_seed(self.seed)
        unknown = _unknown_policy_arguments(self.policy_class, self.policy_kwargs)
        if unknown:
            raise TypeError(f"{type(self).__name__}(): {unknown}")
        self.policy = self.policy_class(  # type: ignore[assignment]
            self.observation_space, self.action_space, None, **{**self._policy_kwargs(), **self.policy_kwargs}
        )
        self._trial_buffer = TrialBuffer(self.policy.feature_map)
        self._pending_diagnostics: tuple[StepUpdate, CriticFit, int] | None = None
        # The critic's window of recent trials is saved with the model, so a loaded model refits the same data.
        kept = self.__dict__.get("_critic_batches", ())
        self._critic_batches: collections.deque[tuple[TrialBatch, float]] = collections.deque(kept, maxlen=self.critic_window)
        self._dump_due = False

    def set_random_seed(self, seed: int | None = None) -> None:
        """
        Seed Python, numpy, torch, the env, and the behaviour noise, so that the same seed gives
        bitwise the same θ. The noise is the first child of ``SeedSequence(seed)``; the second seeds a
        :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback`'s evaluations by default.

        :param seed: the seed (``None`` draws fresh entropy for the behaviour noise)
        """
        super().set_random_seed(seed)
        self._behaviour_noise = BlockNormalNoise(np.random.SeedSequence(seed).spawn(2)[0])

    def _excluded_save_params(self) -> list[str]:
        transient = ["_trial_buffer", "_pending_diagnostics", "_dump_due"]
        return [*super()._excluded_save_params(), *transient]

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfLinearPolicyGradient],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        **kwargs: Any,
    ) -> SelfLinearPolicyGradient:
        """
        SB3's ``load``, after checking that ``path`` is a model file at all (see :func:`check_model_file`)
        and that its policy is one this class runs (a DPG file loads with any class of the deterministic
        estimator, an SPG file with any of the stochastic one).

        :param path: the file written by ``save`` (``.zip`` may be omitted) or an open binary stream
        :param env: the environment to run on (``None`` for prediction only; ``set_env`` adds one later)
        :param kwargs: the other arguments of SB3's ``load`` (``device``, ``custom_objects``, ...)
        :return: the loaded model
        """
        check_model_file(path)
        data = _saved_data(path, kwargs.get("custom_objects"))
        _check_saved_policy(cls, data.get("policy_class"), getattr(path, "name", path))
        return super().load(path, env=env, **{**_legacy_attributes(data), **kwargs})

    @property
    def behaviour_scale(self) -> float:
        """
        :return: the standard deviation of the behaviour policy in the coming trial, given the noise's
            past (``√(1 - ρ²) σ_t`` for correlated noise)
        """
        assert self.exploration is not None
        return self.exploration.conditional_std

    @property
    def steps_per_trial(self) -> int | None:
        """:return: environment steps per trial when fixed (``n_steps`` mode), else ``None``"""
        return None if self.n_steps is None else self.n_steps * self.n_envs

    # ------------------------------------------------------------------ learning

    def learn(
        self: SelfLinearPolicyGradient,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int | None = None,
        tb_log_name: str = "run",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfLinearPolicyGradient:
        """
        Train for ``total_timesteps`` environment steps (the last trial may overshoot, as in SB3).

        :param total_timesteps: environment steps
        :param callback: SB3 callback(s), e.g. :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback` for the
            learning curve; ``on_step() -> False`` stops training
        :param log_interval: trials between logger dumps (default: the constructor's)
        :param tb_log_name: TensorBoard run name
        :param reset_num_timesteps: start the step counter afresh (SB3's meaning). The trial counter, the step
            rule's ``t`` and the exploration's schedule carry on either way: a second ``learn`` continues the
            run, and plans its trials on top of those done
        :param progress_bar: show a tqdm/rich progress bar
        :return: the trained model. With a step rule that averages its iterates (the trust region's
            ``averaging_start``, on by default), a ``learn`` that runs its budget leaves the mean of its
            averaging phase's iterates in the policy; evaluations during ``learn`` see the iterates
        """
        if self.env is None:
            raise ValueError("This model has no environment: pass one with model.set_env(env) before learn()")
        log_interval = self.log_interval if log_interval is None else log_interval
        total_timesteps, callback = self._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        self._plan(self.n_trials + self._planned_trials(total_timesteps - self.num_timesteps))
        self.step_rule.begin_average()
        callback.on_training_start(locals(), globals())
        trials_at_start, timesteps_at_start = self.n_trials, self.num_timesteps
        self._dump_due = False
        # The critic's systems are small: a second BLAS thread only adds hand-off cost, which under
        # load made one 201-unknown fit 300x slower (benchmarks/RESULTS.md, section d).
        with threadpool_limits(limits=1, user_api="blas"):
            stopped = False
            while self.num_timesteps < total_timesteps:
                # The row of the last trial is dumped when this one starts (see the class docstring).
                if not self.collect_trial(callback):
                    stopped = True
                    break
                self._update_current_progress_remaining(self.num_timesteps, total_timesteps)
                trials_before = self.n_trials
                self.train()
                self._replan_trials(total_timesteps, trials_at_start, timesteps_at_start)
                # A skipped trial (on_nonfinite="skip") adds no update, and so no logger row.
                updated = self.n_trials > trials_before
                self._dump_due = updated and (self.n_trials - trials_at_start) % log_interval == 0
        if not stopped and self.step_rule.iterate_mean is not None:
            # The run's result is the mean of its averaging phase's iterates (Polyak & Juditsky 1992);
            # the last update's train/ values are those of its iterate.
            self._record_train_diagnostics()
            self.policy.theta[...] = self.step_rule.iterate_mean
        callback.on_training_end()  # a GreedyEvalCallback evaluates the final θ here
        if self._dump_due:
            self.dump_logs()
        self._record_train_diagnostics()  # the last update's values stay in the logger, as SB3's would
        return self

    def _replan_trials(self, total_timesteps: int, trials_at_start: int, timesteps_at_start: int) -> None:
        """
        Plan ``T`` again from the length the trials of this ``learn`` have had so far.

        The plan at the start assumes that every episode runs to the time limit. Where episodes end
        sooner (a pole falls, a goal is reached) the step budget holds more trials, and what is tied to
        ``T`` -- the trust region's averaging phase, the exploration's anneal, the critic's horizon --
        would be over within the first few percent of the budget. Planned again, each stays at its
        fraction of the env steps, as SB3's progress does (``_current_progress_remaining``). With trials
        of a fixed length the plan does not change; the thesis's decay ``A/(1 + 10t/T)`` keeps its
        first ``T``.
        """
        trials = self.n_trials - trials_at_start
        if trials == 0:  # the first trial was skipped (on_nonfinite="skip")
            return
        per_trial = (self.num_timesteps - timesteps_at_start) / trials
        planned = self.n_trials + math.ceil(max(total_timesteps - self.num_timesteps, 0) / per_trial)
        if planned != self.planned_trials:
            self._plan(planned)

    def _plan(self, planned_trials: int) -> None:
        """Set ``T``, the planned number of trials, and tell the step rule and the exploration."""
        self.planned_trials = planned_trials
        self.step_rule.plan(planned_trials)
        if self.exploration is not None:
            self.exploration.plan(planned_trials, self._episode_horizon() or self.n_steps)

    def _planned_trials(self, timesteps: int) -> int:
        return plan_trials(timesteps, self.n_envs, self.n_episodes, self.n_steps, self._episode_horizon())

    def _episode_horizon(self) -> int | None:
        assert self.env is not None
        spec = self.env.get_attr("spec", [0])[0]
        return None if spec is None else spec.max_episode_steps

    def collect_trial(self, callback: BaseCallback) -> bool:
        """
        Collect one trial's transitions with the behaviour policy into the trial buffer.

        After the callbacks' ``on_rollout_start`` the logger dumps the statistics of the last trial,
        if its dump is due (``log_interval``): a GreedyEvalCallback has evaluated that trial's θ by then.

        :param callback: called after every vectorised step
        :return: ``False`` if the callback stopped training
        """
        assert self.env is not None and self._last_obs is not None and self._behaviour_noise is not None
        env, policy, buffer = self.env, self.policy, self._trial_buffer
        callback.on_rollout_start()
        if self._dump_due:
            self.dump_logs()
        phi = policy.feature_map(self._last_obs)
        buffer.reset(self._last_obs, phi)  # type: ignore[arg-type]
        shape = (env.num_envs, policy.action_dim)
        sigma = self.behaviour_scale
        correlated = self.exploration is not None and self.exploration.correlation > 0 and sigma > 0
        if correlated:
            assert self.exploration is not None
            stream = self.exploration.noise(self._behaviour_noise, shape)
        noise = self._behaviour_noise.rows(shape, sigma) if sigma > 0 and not correlated else None
        max_steps = self.n_steps if self.n_steps is not None else sys.maxsize
        max_episodes = self.n_episodes if self.n_steps is None else sys.maxsize
        episodes = steps = 0
        new_obs, dones = self._last_obs, self._last_episode_starts
        while steps < max_steps and episodes < max_episodes:
            mean = policy.mean_actions(phi)
            if correlated:
                # β's mean given the noise so far is μ + ρx_{t-1}: what the stochastic gradient's weights need.
                noise_now, offset = stream.step()
                actions, behaviour_mean = mean + noise_now, mean + offset
            else:
                actions, behaviour_mean = (mean if noise is None else mean + next(noise)), mean
            new_obs, rewards, dones, infos = env.step(policy.to_env_actions(actions))
            self.num_timesteps += env.num_envs
            steps += 1
            callback.update_locals(locals())
            if not callback.on_step():
                # The env has moved on: the next trial starts from where it is.
                self._last_obs, self._last_episode_starts = new_obs, dones
                return False
            phi = policy.feature_map(new_obs)
            buffer.add(new_obs, phi, mean, behaviour_mean, actions, rewards)
            finished = np.count_nonzero(dones)
            if finished:
                # Monitor reports episodes (and is_success) only in the infos of finished ones.
                self._update_info_buffer(infos, dones)
                buffer.end_episodes(dones, infos)
                if correlated:
                    stream.end_episodes(dones)
                episodes += finished
                self._episode_num += finished
        self._last_obs, self._last_episode_starts = new_obs, dones  # type: ignore[assignment]
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def _check_finite(self, batch: TrialBatch) -> bool:
        # A finite sum has finite terms, so one reduction per array clears the usual case; only a
        # non-finite sum (which may also be an overflow) is examined element by element.
        # The observations are checked themselves: RBF features of an infinite one are finite (zero).
        total = batch.observations.sum() + batch.phi.sum() + batch.next_psi.sum() + batch.rewards.sum()
        if math.isfinite(total):
            return True
        bad_observation = not (
            np.isfinite(batch.observations).all() and np.isfinite(batch.phi).all() and np.isfinite(batch.next_psi).all()
        )
        bad_reward = not np.isfinite(batch.rewards).all()
        if not (bad_observation or bad_reward):
            return True
        # A non-finite observation makes the actions, and so the next rewards, non-finite too: name the cause first.
        what = " and ".join(name for name, bad in (("observation", bad_observation), ("reward", bad_reward)) if bad)
        message = (
            f"The environment returned a non-finite {what} during trial {self.n_trials + 1}; θ was not updated. "
            "Check the env (or a wrapper) for NaN/inf, or pass on_nonfinite='skip' to drop such trials."
        )
        if self.on_nonfinite == "raise":
            raise NonFiniteDataError(message)
        warnings.warn(message, RuntimeWarning, stacklevel=3)
        self.skipped_trials += 1
        self.logger.record("train/skipped_trials", self.skipped_trials)
        return False

    def train(self) -> None:
        """
        One actor update from the trial buffer: critic fit, direction, step rule.

        The ``train/`` diagnostics of the update are written to the logger when it dumps (and at
        the end of ``learn``): SB3's ``record`` keeps only the last value before a dump, so
        computing them for every trial would be thrown away but for one in ``log_interval``.
        """
        batch = self._trial_buffer.batch(self.policy.value_features)
        if not self._check_finite(batch):
            return
        if self.critic_actions == "executed":
            batch = dataclasses.replace(batch, actions=np.clip(batch.actions, -1.0, 1.0))
        policy = self.policy
        policy.critic.gamma = self.critic_gamma
        policy.critic.start_batch()
        fits = []
        natural = self.direction == "natural"
        batch, behaviour_std = self._critic_data(batch, self.behaviour_scale)
        # What the critic fits, for the step rule's estimates and the exploration's model check alike.
        critic_data = dict(
            phi=batch.phi,
            psi=batch.psi,
            next_psi=batch.next_psi,
            rewards=batch.rewards,
            actions=batch.actions,
            behaviour_mean=batch.behaviour_mean,
            behaviour_std=behaviour_std,
            instrument_mean=batch.policy_mean if self.critic_instruments == "noise" else None,
            terminal=batch.terminal,
        )

        def estimate_at(theta: np.ndarray) -> DirectionEstimate:
            fit, gradient = policy.fit_critic_deferred(**critic_data, theta=theta)
            fits.append(fit)
            geometry = ActionGeometry(batch.phi, policy.mean_actions(batch.phi, theta))
            newton_step = policy.newton_step(fit)
            if natural:
                return DirectionEstimate(gradient, fit.compatible_weights, geometry, newton_step)
            vanilla = gradient()
            return DirectionEstimate(vanilla, vanilla, geometry, newton_step)

        theta = policy.theta  # updated in place: the policy's parameter array
        acting_theta = theta.copy()
        update = self.step_rule.step(acting_theta, estimate_at)
        theta += update.delta
        self.step_rule.observe_iterate(theta)
        if self.exploration is not None:
            self.exploration.observe(update.estimate)
            if self.exploration.uses_model_check and (self.n_trials + 1) % self.critic_window == 0:
                # Once per critic window, so that each check has data of its own.
                self.exploration.observe_model_check(policy.check_quadratic_model(**critic_data, theta=acting_theta))
            self.exploration.end_trial()
            if self.exploration.holds_std:
                self.step_rule.observe_held_exploration()
        if self.critic_gamma_start is not None and self.critic_gamma_start < self.gamma < 1.0:
            self._guard_critic_horizon()
        self.n_trials += 1
        self._n_updates += 1
        self._pending_diagnostics = (update, fits[-1], len(batch))

    def _guard_critic_horizon(self) -> None:
        """
        Halve the critic's horizon while its last fit says the policy's discounted value diverges, and
        let it grow back, doubling a trial, once it does not (see ``critic_gamma_start``).
        """
        if self.policy.critic.value_diverges():
            self.critic_horizon_scale = max(self.critic_horizon_scale / 2.0, 2.0**-10)
        elif self.critic_horizon_scale < 1.0:
            self.critic_horizon_scale = min(self.critic_horizon_scale * 2.0, 1.0)

    def _scheduled_critic_gamma(self) -> float:
        """:return: the discount the horizon's schedule sets for the critic's next fit"""
        start = self.critic_gamma_start
        if start is None or start >= self.gamma or self.planned_trials is None:
            return self.gamma
        progress = min(self.n_trials / (self.critic_gamma_fraction * self.planned_trials), 1.0)
        if progress == 0.0:
            return start
        if progress == 1.0 or self.gamma == 1.0:  # γ = 1: the horizon is infinite as soon as it grows
            return self.gamma
        # The horizon 1/(1 - γ) grows linearly from 1/(1 - γ₀) to 1/(1 - gamma).
        start_horizon, end_horizon = 1.0 / (1.0 - start), 1.0 / (1.0 - self.gamma)
        return 1.0 - 1.0 / (start_horizon + (end_horizon - start_horizon) * progress)

    @property
    def critic_gamma(self) -> float:
        """:return: ``γ_t``, the discount of the critic's next fit (see ``critic_gamma_start``)"""
        scheduled = self._scheduled_critic_gamma()
        if self.critic_horizon_scale == 1.0:
            return scheduled
        # The horizon 1/(1 - γ) shortened by the guard, to no less than one step (γ = 0).
        horizon = max(self.critic_horizon_scale / (1.0 - scheduled), 1.0) if scheduled < 1.0 else math.inf
        return 1.0 - 1.0 / horizon

    def _critic_data(self, batch: TrialBatch, behaviour_std: float) -> tuple[TrialBatch, float | np.ndarray]:
        """
        :return: the transitions the critic fits -- this trial's, or those of the last ``critic_window``
            trials -- and the behaviour policy's standard deviation for each (a float if one for all)
        """
        if self.critic_window == 1:
            return batch, behaviour_std
        self._critic_batches.append((batch, behaviour_std))
        batches = [kept for kept, _ in self._critic_batches]
        stds = np.concatenate([np.full(len(kept), std) for kept, std in self._critic_batches])
        window = TrialBatch(
            **{
                field.name: np.concatenate([getattr(kept, field.name) for kept in batches])
                for field in dataclasses.fields(TrialBatch)
            }
        )
        return window, (behaviour_std if np.all(stds == behaviour_std) else stds)

    def _record_train_diagnostics(self) -> None:
        """Write the last update's ``train/`` values to the logger (once per update)."""
        if self._pending_diagnostics is None:
            return
        update, fit, batch_size = self._pending_diagnostics
        self._pending_diagnostics = None
        record = self.logger.record
        record("train/n_updates", self._n_updates, exclude="tensorboard")
        record("train/gradient_norm", float(np.linalg.norm(update.estimate.gradient)))
        record("train/direction_norm", float(np.linalg.norm(update.estimate.direction)))
        record("train/step_size", update.step_size)
        record("train/step_norm", float(np.linalg.norm(update.delta)))
        record("train/theta_norm", float(np.linalg.norm(self.policy.theta)))
        record("train/critic_condition_number", fit.condition_number)
        record("train/critic_fallbacks", self.policy.critic.n_fallbacks)
        record("train/guard_events", self.step_rule.guard_events)
        record("train/batch_size", batch_size)
        record("train/critic_gamma", self.policy.critic.gamma)
        if self.critic_gamma_start is not None:
            record("train/critic_horizon_scale", self.critic_horizon_scale)
        for key, value in self.step_rule.diagnostics().items():
            record(f"train/{key}", value)
        if self.exploration is not None:
            for key, value in self.exploration.diagnostics().items():
                record(f"train/{key}", value)

    # ------------------------------------------------------------------ logging

    def dump_logs(self) -> None:
        """Write the ``train/``, ``time/`` and ``rollout/`` statistics and dump the logger."""
        assert self.ep_info_buffer is not None
        self._dump_due = False
        self._record_train_diagnostics()
        time_elapsed = max((time.time_ns() - self.start_time) / 1e9, sys.float_info.epsilon)
        fps = int((self.num_timesteps - self._num_timesteps_at_start) / time_elapsed)
        self.logger.record("time/trials", self.n_trials, exclude="tensorboard")
        self.logger.record("time/episodes", self._episode_num, exclude="tensorboard")
        if len(self.ep_info_buffer) > 0:
            self.logger.record("rollout/ep_rew_mean", safe_mean([info["r"] for info in self.ep_info_buffer]))
            self.logger.record("rollout/ep_len_mean", safe_mean([info["l"] for info in self.ep_info_buffer]))
        self.logger.record("time/fps", fps)
        self.logger.record("time/time_elapsed", int(time_elapsed), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(step=self.num_timesteps)
