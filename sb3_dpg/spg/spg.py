"""Stochastic policy gradient algorithms (Degris et al. 2012; Islam 2015, §2.5.1, §2.7, §2.12.1)."""

from __future__ import annotations

from typing import Any, ClassVar

from stable_baselines3.common.policies import BasePolicy

from sb3_dpg.common.base_class import SHARED_DEFAULTS, THESIS_CRITIC, LinearPolicyGradient
from sb3_dpg.spg.policies import LinearGaussianPolicy


class SPG(LinearPolicyGradient):
    """
    Stochastic actor-critic for ``π_θ = N(μ_θ(s), σ_π² I)`` with an LSTD-Q critic on the score
    features (Islam 2015, eq. 2.6-2.11). Off-policy from ``β = N(μ_θ(s), σ_β² I)`` with clipped
    importance weights ``ρ = π/β`` (Degris, White & Sutton 2012); ``behaviour_std=None`` samples
    from ``π`` itself (on-policy, ``ρ ≡ 1``). The gradient is ``g = F̂ w``.

    :param policy: ``"LinearPolicy"`` (:class:`LinearGaussianPolicy`), or the env
    :param env: the environment or its id
    :param step_rule: the step rule (default ``"trust_region"``)
    :param step_rule_kwargs: its keyword arguments
    :param direction: ``"vanilla"`` (``d = g``) or ``"natural"`` (``d = w``)
    :param policy_std: ``σ_π``, the target policy's fixed standard deviation
    :param behaviour_std: ``σ_β > 0``, or ``None`` for on-policy sampling from ``π``
    :param max_importance_weight: ``ρ_max``
    :param critic_window: trials of data the critic refits for the current θ (importance-weighted
        against the behaviour policy each was collected with)
    :param critic_forgetting: forgetting factor of the carried critic statistics (with a window of 1)
    :param critic_reward_centering: fit the critic to centred rewards
    :param critic_gamma_start: the critic's first discount, from which its horizon grows to ``gamma``'s
        over the first 30 % of the run (``None``: ``gamma`` throughout)
    :param kwargs: see :class:`~sb3_dpg.common.base_class.LinearPolicyGradient`

    The step rule and critic defaults are shared by every task (the trust-region step, a 10-trial
    critic window, centred rewards); ``thesis_settings`` holds the thesis's (decay, forgetting 0.9).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"LinearPolicy": LinearGaussianPolicy}
    gradient_estimator: ClassVar[str] = "stochastic"
    default_step_rule: ClassVar[str] = SHARED_DEFAULTS["step_rule"]
    default_decay: ClassVar[dict[str, float]] = {"a": 5.0, "b": 50.0}
    thesis_settings: ClassVar[dict[str, Any]] = {"step_rule": "decay", **THESIS_CRITIC}

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        step_rule: Any = default_step_rule,
        step_rule_kwargs: dict[str, Any] | None = None,
        direction: str = "vanilla",
        policy_std: float = 0.5,
        behaviour_std: Any = None,
        max_importance_weight: float = 10.0,
        critic_window: int = SHARED_DEFAULTS["critic_window"],
        critic_forgetting: float = SHARED_DEFAULTS["critic_forgetting"],
        critic_reward_centering: bool = SHARED_DEFAULTS["critic_reward_centering"],
        critic_gamma_start: float | None = SHARED_DEFAULTS["critic_gamma_start"],
        **kwargs: Any,
    ) -> None:
        if not (isinstance(policy_std, (int, float)) and policy_std > 0):
            raise ValueError(f"policy_std (σ_π) must be > 0, got {policy_std!r}")
        numeric = isinstance(behaviour_std, (int, float)) and not isinstance(behaviour_std, bool)
        if numeric and not behaviour_std > 0:
            raise ValueError(
                f"SPG's behaviour_std must be > 0 (importance weights need a behaviour density), got {behaviour_std!r}; "
                "use behaviour_std=None to sample on-policy from π"
            )
        if not (isinstance(max_importance_weight, (int, float)) and max_importance_weight > 0):
            raise ValueError(f"max_importance_weight must be > 0, got {max_importance_weight!r}")
        self.policy_std = float(policy_std)
        self.max_importance_weight = float(max_importance_weight)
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
            critic_gamma_start=critic_gamma_start,
            **kwargs,
        )

    @property
    def behaviour_scale(self) -> float:
        return self.policy_std if self.exploration is None else super().behaviour_scale

    def _policy_kwargs(self) -> dict[str, Any]:
        return {
            **super()._policy_kwargs(),
            "std": self.policy_std,
            "max_importance_weight": self.max_importance_weight,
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
    """SPG with Matsubara's adaptive step ``(c/√t) g/(gᵀg)``. See :class:`SPG` for the parameters."""

    default_step_rule: ClassVar[str] = "adaptive"
    thesis_settings: ClassVar[dict[str, Any]] = {"step_rule": "adaptive", **THESIS_CRITIC}

    def __init__(
        self,
        policy: Any = "LinearPolicy",
        env: Any = None,
        step_rule: Any = default_step_rule,
        critic_window: int = 1,
        critic_forgetting: float = 0.9,
        critic_reward_centering: bool = False,
        critic_gamma_start: float | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            policy,
            env,
            step_rule=step_rule,
            critic_window=critic_window,
            critic_forgetting=critic_forgetting,
            critic_reward_centering=critic_reward_centering,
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
