"""Deterministic policy gradient algorithms (Silver et al. 2014; Islam 2015, §2.5.2, §2.10, §2.12.2)."""

from __future__ import annotations

from typing import Any, ClassVar

from stable_baselines3.common.policies import BasePolicy

from sb3_dpg.common.base_class import SHARED_DEFAULTS, THESIS_CRITIC, LinearPolicyGradient
from sb3_dpg.dpg.policies import LinearDeterministicPolicy

#: The thesis's critic, which fits the behaviour policy's draws as sampled, also where the box clips them,
#: with LSTD's own instruments.
_THESIS_CRITIC: dict[str, Any] = {**THESIS_CRITIC, "critic_actions": "behaviour", "critic_instruments": "features"}
#: The adaptive classes are the thesis's Matsubara step (its ``c`` is in units of the return): they keep
#: the thesis's exploration and critic, with which that step was tuned.
_ADAPTIVE_DEFAULTS: dict[str, Any] = {"behaviour_std": 0.4, **_THESIS_CRITIC}


class DPG(LinearPolicyGradient):
    """
    Off-policy deterministic actor-critic with an LSTD-Q critic on compatible features (COPDAC-LSTD):
    data from ``β = N(μ_θ(s), σ_β² I)``, gradient ``g = M̂_μ w`` (Silver et al. 2014; Islam 2015,
    eq. 2.14-2.15). No importance weights: the deterministic gradient integrates over states only.

    ``behaviour_std = 0`` collects with the deterministic policy itself: the compatible features
    vanish, so the critic sees no action-dependence and θ does not move (the thesis's σ = 0 case).

    The defaults are the ones shared by every task (:data:`~sb3_dpg.common.base_class.SHARED_DEFAULTS`):
    the trust-region step in action space (warmed up over 10 trials, its radius decaying, its Newton
    steps averaged over the second half of the run), exploration annealed from σ = 0.4 to 0.1 over the
    first half but kept as wide as half the distance the critic sees to its maximum, and wider while
    a lack-of-fit check finds the critic's quadratic model of ``Q`` adequate over the noise
    (``"model_range"``), and a critic refitted on the last 10 trials with centred rewards, whose discount grows from 0.95
    to ``gamma`` over the first 30 %, and which fits ``Q`` at the actions the env executed (clipped to
    the box). ``thesis_settings`` holds the settings of the thesis's reproduction (decay ``a/(t+b)``,
    σ = 0.4, forgetting 0.9, the draws as sampled, LSTD's own instruments), which its figure recipes pin.

    :param policy: ``"LinearPolicy"`` (:class:`LinearDeterministicPolicy`), or the env
    :param env: the environment or its id
    :param step_rule: the step rule (default ``"trust_region"``)
    :param step_rule_kwargs: its keyword arguments
    :param direction: ``"vanilla"`` (``d = g``) or ``"natural"`` (``d = w``)
    :param behaviour_std: the exploration: a float ``σ_β``, a rule name (default ``"model_range"``) or an
        :class:`~sb3_dpg.common.exploration.Exploration`
    :param behaviour_std_kwargs: the exploration rule's keyword arguments
    :param critic_window: trials of data the critic refits for the current θ
    :param critic_forgetting: forgetting factor of the carried critic statistics (with a window of 1)
    :param critic_reward_centering: fit the critic to centred rewards
    :param critic_ridge_intercept: let the ridge shrink the baseline's constant too (the thesis's critic);
        by default its weight is left unshrunk (see the critic page of the docs)
    :param critic_gamma_start: the critic's first discount, from which its horizon grows to ``gamma``'s
        over the first 30 % of the run (``None``: ``gamma`` throughout)
    :param critic_actions: ``"executed"`` (default): the critic fits the actions the env received,
        clipped to the box; ``"behaviour"``: the draws as sampled (the thesis's)
    :param critic_instruments: ``"features"`` (default): the critic's action features are their own
        instruments (LSTD's, the thesis's); ``"noise"``: the same features of the behaviour noise
        ``a_t - μ_θk(s_t)``, with the θ that collected each kept trial (see the critic page of the docs)
    :param kwargs: see :class:`~sb3_dpg.common.base_class.LinearPolicyGradient`
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"LinearPolicy": LinearDeterministicPolicy}
    gradient_estimator: ClassVar[str] = "deterministic"
    default_step_rule: ClassVar[str] = SHARED_DEFAULTS["step_rule"]
    default_decay: ClassVar[dict[str, float]] = {"a": 5.0, "b": 50.0}
    thesis_settings: ClassVar[dict[str, Any]] = {"step_rule": "decay", "behaviour_std": 0.4, **_THESIS_CRITIC}

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        step_rule: Any = default_step_rule,
        step_rule_kwargs: dict[str, Any] | None = None,
        direction: str = "vanilla",
        behaviour_std: Any = SHARED_DEFAULTS["behaviour_std"],
        behaviour_std_kwargs: dict[str, Any] | None = None,
        critic_window: int = SHARED_DEFAULTS["critic_window"],
        critic_forgetting: float = SHARED_DEFAULTS["critic_forgetting"],
        critic_reward_centering: bool = SHARED_DEFAULTS["critic_reward_centering"],
        critic_ridge_intercept: bool = SHARED_DEFAULTS["critic_ridge_intercept"],
        critic_gamma_start: float | None = SHARED_DEFAULTS["critic_gamma_start"],
        critic_actions: str = "executed",
        critic_instruments: str = "features",
        **kwargs: Any,
    ) -> None:
        if behaviour_std is None:
            raise ValueError("DPG needs a behaviour_std (σ_β >= 0): its target policy is deterministic")
        super().__init__(
            policy,
            env,
            step_rule=step_rule,
            step_rule_kwargs=step_rule_kwargs,
            direction=direction,
            behaviour_std=behaviour_std,
            behaviour_std_kwargs=behaviour_std_kwargs,
            critic_window=critic_window,
            critic_forgetting=critic_forgetting,
            critic_reward_centering=critic_reward_centering,
            critic_ridge_intercept=critic_ridge_intercept,
            critic_gamma_start=critic_gamma_start,
            critic_actions=critic_actions,
            critic_instruments=critic_instruments,
            **kwargs,
        )


class NDPG(DPG):
    """
    Natural DPG: the update direction is the critic's compatible weights ``w = M̂_μ⁻¹ g``
    (Silver et al. 2014, §4.4; Islam 2015, eq. 2.31-2.33). See :class:`DPG` for the parameters.
    """

    default_decay: ClassVar[dict[str, float]] = {"a": 0.5, "b": 20.0}

    def __init__(self, policy: Any = "LinearPolicy", env: Any = None, direction: str = "natural", **kwargs: Any) -> None:
        super().__init__(policy, env, direction=direction, **kwargs)


class ADPG(DPG):
    """
    DPG with Matsubara's adaptive step ``Δθ = (c/√t) g / (gᵀg)`` (Islam 2015, eq. 2.23-2.24).
    See :class:`DPG` for the parameters; ``step_rule_kwargs=dict(c=...)`` sets ``c``.
    """

    default_step_rule: ClassVar[str] = "adaptive"
    thesis_settings: ClassVar[dict[str, Any]] = {"step_rule": "adaptive", **_ADAPTIVE_DEFAULTS}

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        step_rule: Any = default_step_rule,
        behaviour_std: Any = 0.4,
        critic_window: int = 1,
        critic_forgetting: float = 0.9,
        critic_reward_centering: bool = False,
        critic_ridge_intercept: bool = True,
        critic_gamma_start: float | None = None,
        critic_actions: str = "behaviour",
        **kwargs: Any,
    ) -> None:
        super().__init__(
            policy,
            env,
            step_rule=step_rule,
            behaviour_std=behaviour_std,
            critic_window=critic_window,
            critic_forgetting=critic_forgetting,
            critic_reward_centering=critic_reward_centering,
            critic_ridge_intercept=critic_ridge_intercept,
            critic_gamma_start=critic_gamma_start,
            critic_actions=critic_actions,
            **kwargs,
        )


class ANDPG(ADPG):
    """
    Adaptive natural DPG: ``Δθ = (c/√t) w / (gᵀw)`` (Islam 2015, eq. 2.25-2.26): :class:`ADPG`'s step
    rule in the natural direction. See :class:`DPG` for the parameters.
    """

    def __init__(self, policy: Any = "LinearPolicy", env: Any = None, direction: str = "natural", **kwargs: Any) -> None:
        super().__init__(policy, env, direction=direction, **kwargs)
