"""Rescaled versions of an MDP: the same decision problem in other units of reward or action.

A learner whose updates are invariant to the units of the reward or of the action box behaves the
same on each version; one with a hand-set step size (the decay rule ``a/(t + b)`` of Islam 2015,
§2.9, tuned on the Toy MDP's rewards of order 1) or a fixed exploration scale does not. The
helpers are thin names for gymnasium's own wrappers, :class:`~gymnasium.wrappers.TransformReward`
and :class:`~gymnasium.wrappers.RescaleAction`.

Importing :mod:`sb3_dpg_envs` registers, for each thesis MDP ``<Name>`` in ``ToyMDP``,
``GridWorldMDP`` and ``CartPoleMDP`` (with the base MDP's time limit):

============================ =============================================== ==================
id                           what changes                                    factor
============================ =============================================== ==================
``<Name>SmallReward-v0``     every reward multiplied by 0.01                  ``reward_factor``
``<Name>LargeReward-v0``     every reward multiplied by 100                   ``reward_factor``
``<Name>WideAction-v0``      action box 10 times as wide about its centre,   ``action_factor``
                             mapped back affinely onto the original box
============================ =============================================== ==================

The ids name the change in words rather than carrying the factor (``ToyMDP-Reward0.01-v0``
would parse, but a dot in an id is easy to mistype and awkward in file names); the factors are in
:data:`SCALED_VARIANTS` and in each registration's kwargs, ``gym.spec(id).kwargs``, which is
where :func:`reward_factor_of` reads them to undo a reward scale.
"""

from __future__ import annotations

import functools
import operator
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import load_env_creator
from gymnasium.wrappers import RescaleAction, TransformReward

__all__ = [
    "SCALED_ENV_IDS",
    "SCALED_VARIANTS",
    "make_scaled_env",
    "reward_factor_of",
    "scale_reward",
    "widen_action_box",
]


def scale_reward(env: gym.Env, factor: float) -> TransformReward:
    """
    Multiply every reward by ``factor``: returns, values and policy gradients scale by it, the
    optimal policy does not change (for ``factor > 0``).

    :param env: the environment
    :param factor: a positive, finite factor
    :return: the wrapped environment
    """
    factor = _check_factor("factor", factor)
    # functools.partial rather than a lambda: the wrapped env stays picklable (subprocess VecEnvs).
    return TransformReward(env, functools.partial(operator.mul, factor))


def widen_action_box(env: gym.Env, factor: float) -> RescaleAction:
    """
    Expose an action box ``factor`` times as wide about the same centre, ``c ± factor·h`` for the
    original ``c ± h``, and map it back affinely onto the original box: the action ``a`` of the
    wide box is the action ``c + (a - c)/factor`` of the original. The MDP is the same, in other
    units of action.

    :param env: an environment with a bounded ``Box`` action space
    :param factor: a positive, finite factor (> 1 widens)
    :return: the wrapped environment
    """
    factor = _check_factor("factor", factor)
    box = env.action_space
    if not isinstance(box, spaces.Box) or not (np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))):
        raise ValueError(f"widen_action_box needs a bounded Box action space, got {box}")
    low, high = box.low.astype(np.float64), box.high.astype(np.float64)
    centre, half_width = (high + low) / 2, (high - low) / 2
    return RescaleAction(
        env, (centre - factor * half_width).astype(box.dtype), (centre + factor * half_width).astype(box.dtype)
    )


def _check_factor(name: str, factor: float) -> float:
    factor = float(factor)
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"{name} must be a positive finite number, got {factor!r}")
    return factor


def make_scaled_env(base_id: str, reward_factor: float = 1.0, action_factor: float = 1.0, **kwargs: Any) -> gym.Env:
    """
    Build a registered MDP without its time limit and apply :func:`scale_reward` and
    :func:`widen_action_box`; the entry point of the ``SmallReward``/``LargeReward``/``WideAction``
    registrations, which add the base MDP's time limit outside.

    :param base_id: the registered id of the MDP
    :param reward_factor: factor of every reward (1 leaves them)
    :param action_factor: widening of the action box (1 leaves it)
    :param kwargs: keyword arguments of the base MDP, over its registration's
    :return: the wrapped environment
    """
    spec = gym.spec(base_id)
    env = load_env_creator(spec.entry_point)(**{**spec.kwargs, **kwargs})
    if reward_factor != 1.0:
        env = scale_reward(env, reward_factor)
    if action_factor != 1.0:
        env = widen_action_box(env, action_factor)
    return env


def reward_factor_of(env_id: str) -> float:
    """
    :param env_id: a registered id
    :return: the factor its rewards are multiplied by (1 unless it is registered through
        :func:`make_scaled_env`); divide a return by it to undo the scale
    """
    spec = gym.spec(env_id)
    # Registered with the entry point as a string or as the function itself.
    entry_point = load_env_creator(spec.entry_point) if isinstance(spec.entry_point, str) else spec.entry_point
    if entry_point is not make_scaled_env:
        return 1.0
    return float(spec.kwargs.get("reward_factor", 1.0))


#: Variant suffix -> keyword arguments of :func:`make_scaled_env`.
SCALED_VARIANTS: dict[str, dict[str, float]] = {
    "SmallReward": {"reward_factor": 0.01},
    "LargeReward": {"reward_factor": 100.0},
    "WideAction": {"action_factor": 10.0},
}

#: Name and id of each thesis MDP that gets the variants.
_BASES: tuple[tuple[str, str], ...] = (
    ("ToyMDP", "ToyMDP-v0"),
    ("GridWorldMDP", "GridWorldMDP-v0"),
    ("CartPoleMDP", "CartPoleMDP-v0"),
)

#: ``(id, base id, kwargs of make_scaled_env)`` of the registered variants.
REGISTRATIONS: tuple[tuple[str, str, dict[str, Any]], ...] = tuple(
    (f"{name}{suffix}-v0", base_id, {"base_id": base_id, **factors})
    for name, base_id in _BASES
    for suffix, factors in SCALED_VARIANTS.items()
)

#: Registered ids of the rescaled thesis MDPs.
SCALED_ENV_IDS: tuple[str, ...] = tuple(env_id for env_id, _, _ in REGISTRATIONS)
