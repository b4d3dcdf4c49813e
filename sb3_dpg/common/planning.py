"""
Learning trials and environment steps: how many trials a step budget buys, and the thesis's
protocol for each of its MDPs (Islam 2015, §3.4).

One learning trial collects ``n_episodes`` episodes counted over all ``n_envs`` environments (or
``n_steps`` steps of every environment), then makes one actor update (see
:meth:`~sb3_dpg.common.base_class.LinearPolicyGradient.collect_trial`). The environments of a
``VecEnv`` step in lock-step, so with episodes of ``horizon`` steps, ``n_envs`` episodes end at
once and a trial lasts ``⌈n_episodes / n_envs⌉ · horizon`` vector steps, that is
``⌈n_episodes / n_envs⌉ · horizon · n_envs`` environment steps (SB3's ``num_timesteps``).

Example::

    from sb3_dpg.common.planning import PROTOCOLS, plan_trials

    plan_trials(800, n_envs=4, horizon=20)  # 10: each trial is one 20-step episode on each of 4 envs
    PROTOCOLS["GridWorldMDP-v0"].timesteps()  # 25_000: the thesis's 500 trials of one 50-step episode
"""

from __future__ import annotations

import dataclasses
import math
import numbers

from sb3_dpg_envs import CartPoleMDP, GridWorldMDP, ToyMDP


def _is_integer(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_trial_length(n_envs: int, n_episodes: int | None, n_steps: int | None) -> int:
    """
    :raises ValueError: naming the argument, for a trial length that is not one
    :return: the episodes per trial (1 when neither ``n_episodes`` nor ``n_steps`` is given)
    """
    if not (_is_integer(n_envs) and n_envs >= 1):
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    if n_episodes is not None and n_steps is not None:
        raise ValueError("Pass either n_episodes or n_steps (the trial length), not both")
    for name, value in (("n_episodes", n_episodes), ("n_steps", n_steps)):
        if value is not None and not (_is_integer(value) and value >= 1):
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return 1 if n_episodes is None else int(n_episodes)


def trial_timesteps(
    n_envs: int = 1,
    n_episodes: int | None = None,
    n_steps: int | None = None,
    horizon: int | None = None,
) -> int | None:
    """
    Environment steps of one learning trial (the module docstring says why).

    :param n_envs: environments stepped together
    :param n_episodes: episodes per trial, counted over all environments (default 1)
    :param n_steps: steps of every environment per trial, instead of ``n_episodes``
    :param horizon: the episode length (the env's time limit); only needed with ``n_episodes``
    :return: the trial's environment steps, or ``None`` when it is not fixed (episodes of an env
        without a time limit)
    """
    episodes = check_trial_length(n_envs, n_episodes, n_steps)
    if n_steps is not None:
        return int(n_steps) * int(n_envs)
    if horizon is None:
        return None
    return math.ceil(episodes / n_envs) * int(horizon) * int(n_envs)


def plan_trials(
    total_timesteps: int,
    n_envs: int = 1,
    n_episodes: int | None = None,
    n_steps: int | None = None,
    horizon: int | None = None,
) -> int:
    """
    The learning trials ``learn(total_timesteps)`` makes: the ``T`` of the step rules that need the
    planned number of trials (the modified step ``A/(1 + 10t/T)``, Islam 2015, §4.8). The last trial
    may overshoot the budget, as SB3's rollouts do, so the count is rounded up.

    :param total_timesteps: the step budget (SB3's ``num_timesteps``, counted over all environments)
    :param n_envs: environments stepped together
    :param n_episodes: episodes per trial, counted over all environments (default 1)
    :param n_steps: steps of every environment per trial, instead of ``n_episodes``
    :param horizon: the episode length; ``None`` (no time limit) plans a single trial
    :return: the number of trials, at least 1
    """
    per_trial = trial_timesteps(n_envs, n_episodes, n_steps, horizon)
    if per_trial is None:
        return 1
    return max(math.ceil(total_timesteps / per_trial), 1)


@dataclasses.dataclass(frozen=True)
class Protocol:
    """
    The thesis's experimental protocol on one MDP (Islam 2015, §3.4).

    :param trials: learning trials per run
    :param horizon: steps per episode (the registered time limit)
    :param seeds: independent runs averaged per curve (the thesis's "experiments")
    :param n_centres: RBF centres per observation dimension of the policy features (Toy 20;
        Grid World 5 × 5 = 25; Cart Pole 10 × 10 = 100; §3.1)
    """

    trials: int
    horizon: int
    seeds: int
    n_centres: int

    def timesteps(
        self, n_envs: int = 1, n_episodes: int | None = None, n_steps: int | None = None, trials: int | None = None
    ) -> int:
        """
        :param n_envs: environments stepped together
        :param n_episodes: episodes per trial (default 1)
        :param n_steps: steps of every environment per trial, instead of ``n_episodes``
        :param trials: learning trials (default the protocol's ``trials``)
        :return: the step budget of ``trials`` trials of that length
        """
        per_trial = trial_timesteps(n_envs, n_episodes, n_steps, self.horizon)
        assert per_trial is not None  # a protocol always has a horizon
        return (self.trials if trials is None else int(trials)) * per_trial


#: The protocol of each thesis MDP, by registered env id (§3.4): Toy MDP 25 seeds × 200 trials,
#: Grid World 5 × 500, Cart Pole 3 × 1800; the horizons are the envs' own time limits.
PROTOCOLS: dict[str, Protocol] = {
    "ToyMDP-v0": Protocol(trials=200, horizon=ToyMDP.horizon, seeds=25, n_centres=20),
    "ToyMDPNoBlobs-v0": Protocol(trials=200, horizon=ToyMDP.horizon, seeds=25, n_centres=20),
    "GridWorldMDP-v0": Protocol(trials=500, horizon=GridWorldMDP.horizon, seeds=5, n_centres=5),
    "CartPoleMDP-v0": Protocol(trials=1800, horizon=CartPoleMDP.horizon, seeds=3, n_centres=10),
}
