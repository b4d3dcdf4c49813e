"""Stochastic policy gradient algorithms (Degris et al. 2012; Islam 2015, §2.5.1, §2.7, §2.12.1)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from stable_baselines3.common.policies import BasePolicy

from sb3_dpg.common.base_class import SHARED_DEFAULTS, THESIS_CRITIC, LinearPolicyGradient
from sb3_dpg.spg.policies import LinearGaussianPolicy

#: SPG's and NSPG's default exploration: the adaptive rule, not the deterministic classes' ``"model_range"``,
#: which widens σ while the critic's quadratic model of ``Q`` holds. σ_π follows the exploration's σ, so a wider
#: σ changes what SPG maximises, the return of a wider Gaussian policy, whose best mean in a clipped action box
#: is not the deterministic optimum: NSPG on ``LQR1D-v0`` (15k steps, seeds 0-2) with a fixed σ = 0.4 ends 12-14 %
#: off the Riccati gain, where NDPG ends 0.02-0.18 % off and NSPG with the box ten times wider (the same noise
#: in the env's units, hardly clipped) 0.04-0.25 % (``docs/site/algorithms/spg.md``).
DEFAULT_EXPLORATION = "adaptive"


class SPG(LinearPolicyGradient):
    """
    Stochastic actor-critic for ``π_θ = N(μ_θ(s), σ_π² I)`` with an LSTD-Q critic on the score
    features (Islam 2015, eq. 2.6-2.11). The data come from a behaviour policy ``β``; with
    ``importance_weighting`` they are weighted by the clipped importance ratio ``ρ = π/β`` (Degris, White
    & Sutton 2012). The gradient is ``g = F̂ w``.

    By default ``β`` is the adaptive exploration (``behaviour_std="adaptive"``: σ annealed from 0.4 to 0.1,
    correlated early, kept as wide as the critic's distance to its maximum asks), and ``π``'s own ``σ_π``
    follows it (``policy_std=None``): each trial, ``σ_π = σ_t``. The deterministic classes' default,
    ``"model_range"``, also widens σ while the critic's quadratic model holds; here that would widen ``π``
    itself and so change the objective (:data:`DEFAULT_EXPLORATION`). Where the
    noise is white, ``β = π``. The samples are not weighted by default (``importance_weighting=False``),
    as DPG's are not: the first trials' correlated noise and the critic window's older trials then enter
    the fit as they come. A fixed ``σ_π`` (``policy_std=0.5``) with ``behaviour_std=None`` samples from
    ``π`` itself, as the thesis does (``thesis_settings``).

    :param policy: ``"LinearPolicy"`` (:class:`LinearGaussianPolicy`), or the env
    :param env: the environment or its id
    :param step_rule: the step rule (default ``"trust_region"``)
    :param step_rule_kwargs: its keyword arguments
    :param direction: ``"vanilla"`` (``d = g``) or ``"natural"`` (``d = w``)
    :param policy_std: ``σ_π``, the target policy's standard deviation: a number, fixed, or ``None``
        (default) for the exploration's ``σ_t`` of each trial
    :param behaviour_std: the behaviour policy's exploration: a rule's name (default ``"adaptive"``, see
        :mod:`sb3_dpg.common.exploration`), a fixed ``σ_β > 0``, or ``None`` for on-policy sampling from ``π``
    :param max_importance_weight: ``ρ_max``
    :param importance_weighting: weight the critic's samples by ``ρ`` (the thesis's off-policy actor-critic,
        ``thesis_settings``, where on-policy sampling makes every ``ρ`` 1). Off by default, as DPG's critic
        has no weights: the trust-region step gives the critic a quadratic model of ``Q`` along the actions,
        whose slope at ``μ`` is the gradient whatever the actions' distribution around it, while the weights
        of the window's older trials (another θ and σ) and of the first trials' correlated noise (whose
        conditional σ is ``√(1 - ρ²)`` of π's, so ``π/β`` has infinite variance once that is below ``1/√2``)
        are heavy-tailed. MountainCarContinuous-v0 (50k steps, 10 seeds): NSPG reaches the flag on every seed
        without them (94.6 ± 0.2), on 6 with them (56.7 ± 30.2); ``docs/site/algorithms/spg.md``. Unweighted
        data from a ``β`` wider than ``π`` give ``F̂`` the behaviour's scale, which the trust region does not
        read; with a step rule that reads ``g``'s length (``"decay"``, ``"adaptive"``) and a fixed
        ``behaviour_std`` other than ``σ_π``, set it ``True``
    :param critic_window: trials of data the critic refits for the current θ (with ``importance_weighting``,
        weighted against the behaviour policy each was collected with)
    :param critic_forgetting: forgetting factor of the carried critic statistics (with a window of 1)
    :param critic_reward_centering: fit the critic to centred rewards
    :param critic_ridge_intercept: let the ridge shrink the baseline's constant too (the thesis's critic);
        by default its weight is left unshrunk (see the critic page of the docs)
    :param critic_gamma_start: the critic's first discount, from which its horizon grows to ``gamma``'s
        over the first 30 % of the run (``None``: ``gamma`` throughout)
    :param kwargs: see :class:`~sb3_dpg.common.base_class.LinearPolicyGradient`

    The step rule, exploration and critic defaults are shared by every task (the trust-region step, the
    adaptive exploration, a 10-trial critic window, centred rewards); ``thesis_settings`` holds the
    thesis's (decay, on-policy sampling, forgetting 0.9).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"LinearPolicy": LinearGaussianPolicy}
    gradient_estimator: ClassVar[str] = "stochastic"
    default_step_rule: ClassVar[str] = SHARED_DEFAULTS["step_rule"]
    default_decay: ClassVar[dict[str, float]] = {"a": 5.0, "b": 50.0}
    thesis_settings: ClassVar[dict[str, Any]] = {
        "step_rule": "decay",
        "policy_std": 0.5,
        "behaviour_std": None,
        "importance_weighting": True,
        **THESIS_CRITIC,
    }

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        step_rule: Any = default_step_rule,
        step_rule_kwargs: dict[str, Any] | None = None,
        direction: str = "vanilla",
        policy_std: float | None = None,
        behaviour_std: Any = DEFAULT_EXPLORATION,
        max_importance_weight: float = 10.0,
        importance_weighting: bool = False,
        critic_window: int = SHARED_DEFAULTS["critic_window"],
        critic_forgetting: float = SHARED_DEFAULTS["critic_forgetting"],
        critic_reward_centering: bool = SHARED_DEFAULTS["critic_reward_centering"],
        critic_ridge_intercept: bool = SHARED_DEFAULTS["critic_ridge_intercept"],
        critic_gamma_start: float | None = SHARED_DEFAULTS["critic_gamma_start"],
        **kwargs: Any,
    ) -> None:
        if policy_std is None and behaviour_std is None:
            raise ValueError(
                "policy_std=None makes σ_π follow the exploration's σ, and behaviour_std=None samples from π: "
                "give one of them (e.g. policy_std=0.5 to sample on-policy, or behaviour_std='adaptive')"
            )
        if policy_std is not None and not (isinstance(policy_std, (int, float)) and policy_std > 0):
            raise ValueError(f"policy_std (σ_π) must be > 0 or None, got {policy_std!r}")
        numeric = isinstance(behaviour_std, (int, float)) and not isinstance(behaviour_std, bool)
        if numeric and not behaviour_std > 0:
            raise ValueError(
                f"SPG's behaviour_std must be > 0 (importance weights need a behaviour density), got {behaviour_std!r}; "
                "use behaviour_std=None with a policy_std to sample on-policy from π"
            )
        if not (isinstance(max_importance_weight, (int, float)) and max_importance_weight > 0):
            raise ValueError(f"max_importance_weight must be > 0, got {max_importance_weight!r}")
        if not isinstance(importance_weighting, (bool, np.bool_)):
            raise ValueError(f"importance_weighting must be True or False, got {importance_weighting!r}")
        self.policy_std = None if policy_std is None else float(policy_std)
        self.max_importance_weight = float(max_importance_weight)
        self.importance_weighting = bool(importance_weighting)
        super().__init__(
            policy,
            env,
            step_rule=step_rule,
            step_rule_kwargs=step_rule_kwargs,
            direction=direction,
            behaviour_std=behaviour_std,
            critic_window=critic_window,
            critic_forgetting=critic_forgetting,
            critic_reward_centering=critic_reward_centering,
            critic_ridge_intercept=critic_ridge_intercept,
            critic_gamma_start=critic_gamma_start,
            **kwargs,
        )

    @property
    def behaviour_scale(self) -> float:
        return self.policy_std if self.exploration is None else super().behaviour_scale

    @property
    def target_std(self) -> float:
        """:return: ``σ_π`` of the coming trial: ``policy_std``, or the exploration's ``σ_t`` where that is ``None``"""
        if self.policy_std is not None:
            return self.policy_std
        assert self.exploration is not None
        return self.exploration.std

    def train(self) -> None:
        # The exploration moves on to the next trial's σ inside the update: π takes the σ the trial
        # was collected with for the update, and the coming trial's after it (what a saved model rebuilds).
        self.policy.std = self.target_std
        super().train()
        self.policy.std = self.target_std

    def _policy_kwargs(self) -> dict[str, Any]:
        return {
            **super()._policy_kwargs(),
            "std": self.target_std,
            "max_importance_weight": self.max_importance_weight,
            "importance_weighting": self.importance_weighting,
        }


class NSPG(SPG):
    """
    Natural SPG: the update direction is ``w = F̂⁻¹ g`` (Peters & Schaal 2008; Islam 2015,
    eq. 2.27-2.30). See :class:`SPG` for the parameters.
    """

    default_decay: ClassVar[dict[str, float]] = {"a": 0.5, "b": 20.0}

    def __init__(self, policy: Any = "LinearPolicy", env: Any = None, direction: str = "natural", **kwargs: Any) -> None:
        super().__init__(policy, env, direction=direction, **kwargs)


class ASPG(SPG):
    """
    SPG with Matsubara's adaptive step ``(c/√t) g/(gᵀg)``, and the thesis's on-policy sampling and
    critic. See :class:`SPG` for the parameters.
    """

    default_step_rule: ClassVar[str] = "adaptive"
    thesis_settings: ClassVar[dict[str, Any]] = {
        "step_rule": "adaptive",
        "policy_std": 0.5,
        "behaviour_std": None,
        "importance_weighting": True,
        **THESIS_CRITIC,
    }

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        step_rule: Any = default_step_rule,
        policy_std: float | None = 0.5,
        behaviour_std: Any = None,
        importance_weighting: bool = True,
        critic_window: int = 1,
        critic_forgetting: float = 0.9,
        critic_reward_centering: bool = False,
        critic_ridge_intercept: bool = True,
        critic_gamma_start: float | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            policy,
            env,
            step_rule=step_rule,
            policy_std=policy_std,
            behaviour_std=behaviour_std,
            importance_weighting=importance_weighting,
            critic_window=critic_window,
            critic_forgetting=critic_forgetting,
            critic_reward_centering=critic_reward_centering,
            critic_ridge_intercept=critic_ridge_intercept,
            critic_gamma_start=critic_gamma_start,
            **kwargs,
        )


class ANSPG(ASPG):
    """
    Adaptive natural SPG: ``(c/√t) w/(gᵀw)``: :class:`ASPG`'s step rule in the natural direction.
    See :class:`SPG` for the parameters.
    """

    def __init__(self, policy: Any = "LinearPolicy", env: Any = None, direction: str = "natural", **kwargs: Any) -> None:
        super().__init__(policy, env, direction=direction, **kwargs)
