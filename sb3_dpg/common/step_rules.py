"""
Step rules: how an update direction ``d`` becomes a parameter step ``Δθ`` (Islam 2015, §2.9-2.13, §4.8).

A rule combines a learning-rate *schedule* ``α_t`` (t counts trials from 1) with an update form
(plain ascent, Matsubara's adaptive normalisation, classical or Nesterov momentum). Every rule
works with either direction (vanilla ``d = g`` or natural ``d = w``): it receives a function that
estimates ``(g, d)`` at any parameter vector, so Nesterov can look ahead on the same batch.
"""

from __future__ import annotations

import collections
import copy
import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


class ActionGeometry:
    """
    How a parameter step moves the mean action on one trial's states.

    The policies here are linear in their features, ``μ_θ(s) = Θᵀφ(s)``, so a step ``Δθ = vec(ΔΘ)``
    changes the mean action at ``s_t`` by ``ΔΘᵀφ(s_t)``, and the mean squared change over the trial is
    ``Δθᵀ M̂ Δθ`` with ``M̂ = I_m ⊗ ΦᵀΦ/T`` -- the deterministic policy's metric ``M̂_μ`` (Islam 2015,
    eq. 2.31), which is ``σ²`` times the Fisher matrix of a Gaussian policy with fixed ``σ``. Actions are
    in the policy's normalised units (the action box is ``[-1, 1]^m``).

    :param phi: policy features of the trial's states ``Φ``, ``(T, n)``
    :param mean: the mean actions ``μ_θ(s_t)`` at the parameters the step starts from, ``(T, m)``
    """

    __slots__ = ("mean", "phi")

    def __init__(self, phi: np.ndarray, mean: np.ndarray) -> None:
        self.phi = phi
        self.mean = mean

    def action_change(self, delta: np.ndarray) -> np.ndarray:
        """
        :param delta: a parameter step ``Δθ``
        :return: ``ΔΘᵀφ(s_t)`` for every state of the trial, ``(T, m)``
        """
        return self.phi @ delta.reshape(self.mean.shape[1], self.phi.shape[1]).T

    @staticmethod
    def rms(change: np.ndarray) -> float:
        """:return: the root-mean-square over the trial's states of a change of the mean action ``(T, m)``"""
        return math.sqrt(float(np.mean(np.sum(change * change, axis=1))))

    def rms_change(self, delta: np.ndarray) -> float:
        """:return: ``√(Δθᵀ M̂ Δθ)``, the root-mean-square change of the mean action"""
        return self.rms(self.action_change(delta))

    def fit_change(self, change: np.ndarray, ridge: float = 1e-3) -> np.ndarray:
        """
        The parameter step whose action change fits ``change`` best in least squares.

        :param change: the wanted change of the mean action at every state, ``(T, m)``
        :param ridge: Tikhonov term relative to the mean diagonal of ``ΦᵀΦ`` (features that are never
            active get no step)
        :return: ``Δθ``
        """
        gram = self.phi.T @ self.phi
        gram.ravel()[:: gram.shape[0] + 1] += ridge * max(float(np.trace(gram)) / len(gram), 1e-300)
        return np.linalg.solve(gram, self.phi.T @ change).T.ravel()


class DirectionEstimate:
    """
    What one critic fit says about the objective at a parameter vector.

    :param gradient: the policy-gradient estimate ``g``, or a function that computes it when first
        asked for: a natural step needs only ``w``, so ``g`` is formed only for the rules and the
        logger that read it
    :param direction: the update direction ``d`` (``g`` for vanilla, ``w`` for natural)
    :param geometry: how parameter steps move the mean action on the trial's states (read by the
        trust-region rule); ``None`` where the caller has no batch
    :param newton_step: the step of θ to the maximiser of the critic's quadratic model of ``Q`` along
        the actions (see :meth:`~sb3_dpg.common.policies.LinearPolicy.newton_step`), or ``None``
        where the critic has no curvature estimate or its model is not concave
    """

    __slots__ = ("_gradient", "direction", "geometry", "newton_step")

    def __init__(
        self,
        gradient: np.ndarray | Callable[[], np.ndarray],
        direction: np.ndarray,
        geometry: ActionGeometry | None = None,
        newton_step: np.ndarray | None = None,
    ) -> None:
        self._gradient = gradient
        self.direction = direction
        self.geometry = geometry
        self.newton_step = newton_step

    @property
    def gradient(self) -> np.ndarray:
        """:return: ``g``"""
        if callable(self._gradient):
            self._gradient = self._gradient()
        return self._gradient

    def __repr__(self) -> str:
        return f"DirectionEstimate(gradient={self.gradient!r}, direction={self.direction!r})"


EstimateFn = Callable[[np.ndarray], DirectionEstimate]


@dataclass(frozen=True)
class StepUpdate:
    """
    One step of a rule.

    :param delta: ``Δθ``
    :param step_size: the scalar that multiplied the direction (for a Newton step, which need not lie
        along it, the ratio of the two's RMS changes of the mean action)
    :param estimate: the estimate the step was taken from
    :param guarded: whether the guard limited this step
    """

    delta: np.ndarray
    step_size: float
    estimate: DirectionEstimate
    guarded: bool = False


# --------------------------------------------------------------------------------------------
# Schedules α_t
# --------------------------------------------------------------------------------------------


class StepSchedule(ABC):
    """A learning-rate schedule ``α_t``; ``t`` counts trials from 1."""

    def plan(self, total_trials: int) -> None:
        """
        Tell the schedule how many trials are planned (used by schedules that need ``T``).

        :param total_trials: planned number of trials ``T``
        """

    @abstractmethod
    def __call__(self, t: int, estimate: DirectionEstimate) -> float:
        """
        :param t: trial index, from 1
        :param estimate: the current estimate (adaptive-initial reads its first gradient)
        :return: ``α_t``
        """


class ConstantSchedule(StepSchedule):
    """
    ``α_t = learning_rate``.

    :param learning_rate: the step size, > 0
    """

    def __init__(self, learning_rate: float = 0.1) -> None:
        _check_positive("learning_rate", learning_rate)
        self.learning_rate = float(learning_rate)

    def __call__(self, t: int, estimate: DirectionEstimate) -> float:
        return self.learning_rate


class DecaySchedule(StepSchedule):
    """
    ``α_t = a / (t + b)`` (Islam 2015, §2.9; the thesis's grid searches ``a`` and ``b``).

    :param a: numerator, > 0
    :param b: offset, >= 0
    """

    def __init__(self, a: float = 1.0, b: float = 10.0) -> None:
        _check_positive("a", a)
        if not b >= 0:
            raise ValueError(f"b must be >= 0, got {b}")
        self.a = float(a)
        self.b = float(b)

    def __call__(self, t: int, estimate: DirectionEstimate) -> float:
        return self.a / (t + self.b)


class ModifiedSchedule(StepSchedule):
    """
    ``α_t = A / (1 + 10 t / T)`` (Islam 2015, §4.8).

    :param initial: ``A``, > 0
    :param horizon: ``T``, the planned number of trials; ``None`` takes it from ``learn()``
    """

    def __init__(self, initial: float = 1.0, horizon: int | None = None) -> None:
        _check_positive("initial", initial)
        if horizon is not None:
            _check_positive("horizon", horizon)
        self.initial = float(initial)
        self.horizon = horizon

    def plan(self, total_trials: int) -> None:
        if self.horizon is None:
            self.horizon = max(int(total_trials), 1)

    def _scale(self, t: int) -> float:
        horizon = self.horizon if self.horizon is not None else 1
        return 1.0 / (1.0 + 10.0 * t / horizon)

    def __call__(self, t: int, estimate: DirectionEstimate) -> float:
        return self.initial * self._scale(t)


class AdaptiveInitialSchedule(ModifiedSchedule):
    """
    The modified schedule with ``A = 1 / (g₁ᵀ g₁)`` read from the first trial's gradient
    (Islam 2015, §4.8).

    :param horizon: ``T``; ``None`` takes it from ``learn()``
    :param min_denominator: floor on ``g₁ᵀ g₁`` so a zero first gradient cannot give ``A = ∞``
    """

    def __init__(self, horizon: int | None = None, min_denominator: float = 1e-12) -> None:
        super().__init__(initial=1.0, horizon=horizon)
        _check_positive("min_denominator", min_denominator)
        self.min_denominator = float(min_denominator)
        self.initial_set = False

    def __call__(self, t: int, estimate: DirectionEstimate) -> float:
        if not self.initial_set:
            g = estimate.gradient
            self.initial = 1.0 / max(float(g @ g), self.min_denominator)
            self.initial_set = True
        return self.initial * self._scale(t)


class InverseSqrtSchedule(StepSchedule):
    """
    ``ε_t = c / √t``, Matsubara's decaying factor (Islam 2015, eq. 2.23).

    :param c: scale, > 0 (the thesis sweeps 1/64 ... 512)
    """

    def __init__(self, c: float = 1.0) -> None:
        _check_positive("c", c)
        self.c = float(c)

    def __call__(self, t: int, estimate: DirectionEstimate) -> float:
        return self.c / math.sqrt(t)


SCHEDULES: dict[str, type[StepSchedule]] = {
    "constant": ConstantSchedule,
    "decay": DecaySchedule,
    "modified": ModifiedSchedule,
    "adaptive_initial": AdaptiveInitialSchedule,
    "inverse_sqrt": InverseSqrtSchedule,
}


def make_schedule(schedule: str | float | StepSchedule, **kwargs: Any) -> StepSchedule:
    """
    :param schedule: a name of :data:`SCHEDULES`, a constant float, or a schedule instance
    :param kwargs: the schedule's constructor arguments
    :return: the schedule
    """
    if isinstance(schedule, StepSchedule):
        return schedule
    if isinstance(schedule, (int, float)) and not isinstance(schedule, bool):
        return ConstantSchedule(float(schedule))
    if schedule not in SCHEDULES:
        raise ValueError(f"Unknown schedule {schedule!r}; choose one of {sorted(SCHEDULES)} or pass a StepSchedule")
    return SCHEDULES[schedule](**kwargs)


# --------------------------------------------------------------------------------------------
# Rules Δθ
# --------------------------------------------------------------------------------------------


class StepRule(ABC):
    """
    Base class of the step rules. ``step`` advances the trial counter, asks the subclass for a
    step, and guards it: a non-finite step is dropped and a step longer than ``max_step_norm``
    is scaled back to that length; both are counted in ``guard_events``.

    :param max_step_norm: cap on ``‖Δθ‖`` (``None`` for no cap)
    """

    #: Whether the rule reads the critic's curvature estimate (the policy's critic then has the feature).
    uses_curvature: bool = False
    #: The mean of the iterates of the averaging phase (see :meth:`observe_iterate`), ``None`` before it.
    #: Class-level defaults, so that rules saved before the averaging load without them.
    iterate_mean: np.ndarray | None = None
    averaged_iterates: int = 0

    def __init__(self, max_step_norm: float | None = None) -> None:
        if max_step_norm is not None:
            _check_positive("max_step_norm", max_step_norm)
        self.max_step_norm = max_step_norm
        self.t = 0
        self.guard_events = 0

    def plan(self, total_trials: int) -> None:
        """
        Tell the rule how many trials are planned.

        :param total_trials: planned number of trials ``T``
        """

    def step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        """
        Compute the next step.

        :param theta: current parameters (not modified)
        :param estimate_at: fits the critic at a parameter vector and returns ``(g, d)`` there
        :return: the step and its diagnostics
        """
        self.t += 1
        update = self._step(theta, estimate_at)
        delta, guarded = update.delta, update.guarded
        if not np.isfinite(delta).all():
            delta, guarded = np.zeros_like(delta), True
        elif self.max_step_norm is not None:
            norm = float(np.linalg.norm(delta))
            if norm > self.max_step_norm:
                delta, guarded = delta * (self.max_step_norm / norm), True
        if guarded:
            self.guard_events += 1
            self._on_guard(delta)
        return StepUpdate(delta=delta, step_size=update.step_size, estimate=update.estimate, guarded=guarded)

    def _on_guard(self, delta: np.ndarray) -> None:
        """Hook for rules with state that must follow a limited step (momentum's velocity)."""

    def in_averaging_phase(self) -> bool:
        """:return: whether the current trial's iterate enters :attr:`iterate_mean` (never, unless a rule says so)"""
        return False

    def observe_held_exploration(self) -> None:
        """
        Hear that the exploration holds ``σ`` fixed (see
        :attr:`~sb3_dpg.common.exploration.Exploration.holds_std`); most rules ignore it.
        """

    def begin_average(self) -> None:
        """Forget the iterates averaged so far: ``learn()`` calls it as it starts."""
        self.iterate_mean, self.averaged_iterates = None, 0

    def observe_iterate(self, theta: np.ndarray) -> None:
        """
        Add θ, after the trial's step, to the running mean of the iterates if the trial is in the
        averaging phase: ``θ̄_k = θ̄_{k-1} + (θ_k - θ̄_{k-1}) / k`` (Polyak & Juditsky 1992).

        :param theta: the parameters after the step (not kept)
        """
        if not self.in_averaging_phase():
            return
        self.averaged_iterates += 1
        if self.iterate_mean is None:
            self.iterate_mean = theta.copy()
        else:
            self.iterate_mean += (theta - self.iterate_mean) / self.averaged_iterates

    @abstractmethod
    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        """Compute an unguarded step."""

    def diagnostics(self) -> dict[str, float]:
        """:return: extra values for the logger"""
        return {}


class GradientAscent(StepRule):
    """
    ``Δθ = α_t d`` with any schedule (Islam 2015, §2.9).

    :param schedule: the learning-rate schedule
    :param max_step_norm: cap on ``‖Δθ‖``
    """

    def __init__(self, schedule: StepSchedule, max_step_norm: float | None = None) -> None:
        super().__init__(max_step_norm)
        self.schedule = schedule

    def plan(self, total_trials: int) -> None:
        self.schedule.plan(total_trials)

    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        estimate = estimate_at(theta)
        alpha = self.schedule(self.t, estimate)
        return StepUpdate(alpha * estimate.direction, alpha, estimate)


class AdaptiveStep(StepRule):
    """
    Matsubara et al. (2010) adaptive step (Islam 2015, §2.10, eq. 2.23-2.26):
    ``Δθ = ε_t d / (gᵀd)`` with ``ε_t = c/√t`` -- ``g/(gᵀg)`` for vanilla, ``w/(gᵀw)`` for natural.
    ``form="sqrt"`` uses eq. 2.22's ``Δθ = ε_t d / (2√(gᵀd))`` instead.

    As ``g → 0`` the linear form grows without bound (thesis §4.8): the denominator is floored at
    ``min_denominator`` and the step capped at ``max_step_norm``; either event is counted.

    :param c: the scale of ``ε_t = c/√t``
    :param form: ``"linear"`` (eq. 2.24/2.26, default) or ``"sqrt"`` (eq. 2.22)
    :param min_denominator: floor on ``gᵀd``
    :param max_step_norm: cap on ``‖Δθ‖``
    :param schedule: replaces ``c/√t`` by another schedule for ``ε_t``
    """

    def __init__(
        self,
        c: float = 0.05,
        form: str = "linear",
        min_denominator: float = 1e-8,
        max_step_norm: float | None = 0.5,
        schedule: StepSchedule | None = None,
    ) -> None:
        super().__init__(max_step_norm)
        if form not in ("linear", "sqrt"):
            raise ValueError(f"form must be 'linear' or 'sqrt', got {form!r}")
        _check_positive("min_denominator", min_denominator)
        self.schedule = InverseSqrtSchedule(c) if schedule is None else schedule
        self.form = form
        self.min_denominator = float(min_denominator)

    def plan(self, total_trials: int) -> None:
        self.schedule.plan(total_trials)

    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        estimate = estimate_at(theta)
        epsilon = self.schedule(self.t, estimate)
        metric = float(estimate.gradient @ estimate.direction)
        if not metric > 0.0:
            # gᵀd = wᵀMw >= 0 in exact arithmetic: a non-positive value means d carries no ascent, so no step.
            return StepUpdate(np.zeros_like(estimate.direction), 0.0, estimate, True)
        guarded = metric < self.min_denominator
        metric = max(metric, self.min_denominator)
        scale = 1.0 / metric if self.form == "linear" else 0.5 / math.sqrt(metric)
        return StepUpdate(epsilon * scale * estimate.direction, epsilon * scale, estimate, guarded)


class ClassicalMomentum(StepRule):
    """
    ``v ← μ v + α_t d(θ)``, ``θ ← θ + v`` (Islam 2015, §2.13.1, eq. 2.34-2.35; Sutskever et al. 2013).

    :param schedule: the learning-rate schedule (the thesis uses ``1/(t + b)``)
    :param momentum: ``μ ∈ [0, 1)``
    :param max_step_norm: cap on ``‖Δθ‖`` (the velocity is limited with it)
    """

    lookahead = False

    def __init__(self, schedule: StepSchedule, momentum: float = 0.99, max_step_norm: float | None = None) -> None:
        super().__init__(max_step_norm)
        if not 0.0 <= momentum < 1.0:
            raise ValueError(f"momentum must be in [0, 1), got {momentum}")
        self.schedule = schedule
        self.momentum = float(momentum)
        self.velocity: np.ndarray | None = None

    def plan(self, total_trials: int) -> None:
        self.schedule.plan(total_trials)

    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        velocity = np.zeros_like(theta) if self.velocity is None else self.velocity
        point = theta + self.momentum * velocity if self.lookahead else theta
        estimate = estimate_at(point)
        alpha = self.schedule(self.t, estimate)
        self.velocity = self.momentum * velocity + alpha * estimate.direction
        return StepUpdate(self.velocity.copy(), alpha, estimate)

    def _on_guard(self, delta: np.ndarray) -> None:
        self.velocity = delta.copy()

    def diagnostics(self) -> dict[str, float]:
        return {"velocity_norm": 0.0 if self.velocity is None else float(np.linalg.norm(self.velocity))}


class NesterovMomentum(ClassicalMomentum):
    """
    ``v ← μ v + α_t d(θ + μ v)``, ``θ ← θ + v`` (Islam 2015, §2.13.2, eq. 2.36-2.37).
    The look-ahead direction is re-estimated on the same batch: the critic is refitted with the
    compatible features of the look-ahead policy.

    :param schedule: the learning-rate schedule
    :param momentum: ``μ ∈ [0, 1)``
    :param max_step_norm: cap on ``‖Δθ‖``
    """

    lookahead = True


class TrustRegionStep(StepRule):
    """
    A step measured in action space: the mean action moves by a root-mean-square ``ε_t`` over the
    trial's states, whatever the scale of the rewards, the features or the action box (the default
    step rule of :class:`~sb3_dpg.DPG`, :class:`~sb3_dpg.NDPG`, :class:`~sb3_dpg.SPG` and :class:`~sb3_dpg.NSPG`).

    ``Δθ = ε_t d / √(dᵀ M̂ d)``, where ``√(dᵀ M̂ d)`` is the RMS change of ``μ_θ`` per unit step along
    ``d`` (see :class:`ActionGeometry`). This is the normalisation of the natural policy gradient
    (Kakade 2002; Peters & Schaal 2008) and of TRPO's step (Schulman et al. 2015) with the trust region
    measured in actions: for the natural DPG direction ``dᵀM̂d = gᵀw``, and for a Gaussian policy of
    fixed ``σ_π`` the mean KL divergence of the step is ``ε_t² / (2σ_π²)``.

    Where the critic's quadratic model of ``Q`` along the actions is concave (its Hessian ``H`` negative
    definite), its maximiser is the Newton step ``ΔΘ = -H⁻¹W`` away (see
    :meth:`~sb3_dpg.common.policies.LinearPolicy.newton_step`). Where a fraction ``η`` of it (``newton``)
    moves the mean action by less than the radius, the rule takes that step, as a trust-region Newton
    method does (Nocedal & Wright 2006, ch. 4); otherwise it moves along ``d`` by the radius. The steps
    so shrink as the policy nears a maximum, and the iterates settle without a schedule to tune. Inside
    the region the step is the same for the vanilla and the natural direction: the Newton step of
    ``E[Q]`` in θ is ``-(H ⊗ ΦᵀΦ/T)⁻¹ (I ⊗ ΦᵀΦ/T) vec(W)``. The radius also decays,
    ``ε_t = radius / √(1 + (t-1)/decay_trials)``.

    In the averaging phase (``averaging_start``) the rule averages the iterates, and the steps that
    the radius limits shrink. The policy ``learn()`` returns is ``θ̄``, the mean of θ after each trial of
    the phase (Ruppert 1988; Polyak & Juditsky 1992): the iterates keep moving by their steps, and their
    mean takes the trial-to-trial noise of the critic's estimates out of the final θ. The steps shrink
    by Kesten's rule (Kesten 1958; Delyon & Juditsky 1993 in several dimensions): the radius is divided
    by ``1 + r/reversal_decay``, where ``r`` counts the trials whose direction reversed the one of
    ``reversal_lag`` trials before. A reversal means a negative inner product of the two directions'
    action changes over the trial's states. With the critic's default window of 10 trials, the two
    directions are fitted on disjoint data. While the policy climbs, they agree and the radius stays.
    Where the critic's noise dominates them they reverse often, and the radius then falls like ``1/t``,
    whose squares sum (Robbins & Monro 1951), so the iterates stop wandering.

    With ``action_bound`` (default 1, the edge of the action box), the wanted change is projected:
    the new mean is ``clip(μ + Δμ, -bound, bound)`` at every state of the trial: the step is the
    unprojected one plus the least-squares fit of the clipped part, ``clip(μ + Δμ) - (μ + Δμ)``. A
    mean outside the box -- where every behaviour action is clipped, the reward no longer depends on
    the noise and the critic's compatible weights vanish -- is pulled back to the edge instead of
    freezing there.

    :param radius: ``ε_1``, the RMS change of the mean action in the first trial, in half-widths of
        the action box
    :param decay_trials: trials over which the radius falls by ``√2`` (default 50). Where the critic's
        curvature is rarely concave, the Newton step seldom applies, and at a constant radius the
        policy keeps moving by ``ε`` a trial along the critic's noisy directions, and some runs wander off
        (NDPG on Pendulum-v1 with 13 × 13 angle RBF features, 100k steps, 6 seeds, the mean return of
        200 episodes: -232 ± 98 with the decay alone, one seed at -471, -189 ± 34 at a constant radius,
        one seed at -271; -156 ± 4 with Kesten's rule too; ``docs/site/step_rules.md``). The radii still
        sum to infinity (``Σ ε_t = ∞``, Robbins & Monro 1951), so the policy can travel any distance.
        ``None``: no time decay
    :param reversal_decay: in the averaging phase, the reversals of the direction after which Kesten's rule
        has halved the radius (default 10), so that a policy the critic's noise moves back and forth stops
        wandering (see ``docs/site/step_rules.md`` for Pendulum-v1 with and without it). ``None`` disables it
    :param reversal_lag: the trials between the two directions that a reversal compares (default 10, the
        critic's default window)
    :param action_bound: the box edge of the projection (``None`` disables it)
    :param newton: a fraction ``η`` of the Newton step, taken where it moves the mean action by less than
        the radius: the critic estimates the Hessian ``H = ∂²Q/∂a²`` (features ``½(a - μ)ᵀH(a - μ)``), and
        where ``H`` is negative definite the maximiser of its quadratic model lies ``-H⁻¹∇_aQ(s)`` away at
        every state. The step then shrinks with the gradient, so the iterates settle without a fast
        radius decay. With an anisotropic ``H`` the step also turns away from ``d``, toward the
        maximiser. ``None`` disables it.
    :param min_change: a direction that moves the mean action by less than this per unit step carries
        no information: no step is taken (counted as a guard event)
    :param warmup_trials: the radius grows linearly over the first this many trials, from
        ``radius / warmup_trials``: the first critic fits rest on one trial's data, and a wrong-signed
        first step can carry the policy where the critic is worse still (a warm-up of the step, as
        for large-batch SGD, Goyal et al. 2017). ``None`` starts at the full radius
    :param averaging_start: from this share ``p₀`` of the planned trials on (``learn()`` plans them),
        the iterates are averaged, and ``learn()``, once it has run its budget, leaves their mean ``θ̄``
        in the policy (a callback that stops training keeps the θ it judged). The mean of the iterates
        is stochastic approximation's efficient estimate (Ruppert 1988; Polyak & Juditsky 1992). On
        Pendulum-v1, where the radius sets the steps and one iterate's greedy return swings by hundreds
        from trial to trial, it is what makes a 20k-step run reliable; on the LQRs, where the Newton
        steps make θ an exponential average of the critic's maximisers, θ̄ is the mean of those
        (``docs/site/step_rules.md``). The default, 0.5, is where the default exploration's anneal
        (``"adaptive"``, ``"anneal"``) stops: while σ falls, the maximiser of the σ-smoothed objective
        moves, and the average would lag behind it (a run whose exploration holds ``σ`` fixed averages earlier:
        ``early_averaging_start``). Kesten's rule also waits for this phase. ``None``: neither
    :param early_averaging_start: the earlier share (default 0.3) from which the iterates are averaged in a run
        whose exploration has held ``σ`` fixed at its widest
        (:attr:`~sb3_dpg.common.exploration.Exploration.holds_std`: the model-range rule once the critic's
        quadratic model has held over the noise long enough for its width to reach its cap). With ``σ`` fixed the
        smoothed objective does not move, so the reason to wait for the anneal's end is gone, and the longer
        average has the smaller variance: on the four LQRs at 15k steps, the largest gain error over 40 seeds
        falls from 2.08 % to 1.71 % for NDPG and to 1.72 % for DPG (``docs/site/step_rules.md``; a setting chosen on
        the LQRs). The phase then starts at this share, or at once where the run is past it, and lasts to the
        end of the run. ``None`` keeps ``averaging_start``
    :param max_step_norm: cap on ``‖Δθ‖``
    """

    def __init__(
        self,
        radius: float = 0.1,
        decay_trials: float | None = 50.0,
        action_bound: float | None = 1.0,
        newton: float | None = 0.5,
        min_change: float = 1e-12,
        warmup_trials: int | None = 10,
        averaging_start: float | None = 0.5,
        reversal_decay: float | None = 10.0,
        reversal_lag: int = 10,
        early_averaging_start: float | None = 0.3,
        max_step_norm: float | None = None,
    ) -> None:
        super().__init__(max_step_norm)
        _check_positive("radius", radius)
        if decay_trials is not None:
            _check_positive("decay_trials", decay_trials)
        if action_bound is not None:
            _check_positive("action_bound", action_bound)
        _check_positive("min_change", min_change)
        self.radius = float(radius)
        self.decay_trials = None if decay_trials is None else float(decay_trials)
        self.action_bound = None if action_bound is None else float(action_bound)
        if newton is not None:
            _check_positive("newton", newton)
        self.newton = None if newton is None else float(newton)
        self.min_change = float(min_change)
        if warmup_trials is not None and not (isinstance(warmup_trials, (int, np.integer)) and warmup_trials >= 1):
            raise ValueError(f"warmup_trials must be an integer >= 1 or None, got {warmup_trials!r}")
        self.warmup_trials = None if warmup_trials is None else int(warmup_trials)
        for name, share in (("averaging_start", averaging_start), ("early_averaging_start", early_averaging_start)):
            if share is not None and not (
                isinstance(share, (int, float, np.floating, np.integer)) and not isinstance(share, bool) and 0.0 <= share < 1.0
            ):
                raise ValueError(f"{name} must be a share of the planned trials in [0, 1) or None, got {share!r}")
        self.averaging_start = None if averaging_start is None else float(averaging_start)
        self.early_averaging_start = None if early_averaging_start is None else float(early_averaging_start)
        #: The trial after which the exploration first held σ fixed, ``None`` before (see ``early_averaging_start``).
        self.held_since: int | None = None
        if reversal_decay is not None:
            _check_positive("reversal_decay", reversal_decay)
        if not (isinstance(reversal_lag, (int, np.integer)) and reversal_lag >= 1):
            raise ValueError(
                f"reversal_lag must be an integer >= 1 (trials between two compared directions), got {reversal_lag!r}"
            )
        self.reversal_decay = None if reversal_decay is None else float(reversal_decay)
        self.reversal_lag = int(reversal_lag)
        self.reversals = 0
        #: The directions of the last ``reversal_lag`` trials, oldest first.
        self.recent_directions: collections.deque[np.ndarray] = collections.deque(maxlen=self.reversal_lag)
        self.total_trials: int | None = None
        self.last_radius = self.radius
        self.last_change = 0.0
        self.projected = 0

    @property
    def uses_curvature(self) -> bool:  # type: ignore[override]
        """:return: whether the critic must estimate the Hessian along the actions (for the Newton step)"""
        return self.newton is not None

    def __setstate__(self, state: dict[str, Any]) -> None:
        # Files saved before the warm-up, the averaging and Kesten's rule existed took none of them.
        legacy = {
            "warmup_trials": None,
            "averaging_start": None,
            "total_trials": None,
            "reversal_decay": None,
            "reversal_lag": 10,
            "reversals": 0,
            "early_averaging_start": None,
            "held_since": None,
        }
        self.__dict__.update({**legacy, **state})
        if "recent_directions" not in self.__dict__:
            self.recent_directions = collections.deque(maxlen=self.reversal_lag)

    def plan(self, total_trials: int) -> None:
        self.total_trials = int(total_trials)

    def current_radius(self) -> float:
        """:return: ``ε_t`` for the current trial"""
        radius = self.radius
        if self.warmup_trials is not None:
            radius *= min(1.0, self.t / self.warmup_trials)
        if self.decay_trials is not None:
            radius /= math.sqrt(1.0 + (self.t - 1) / self.decay_trials)
        if self.reversal_decay is not None:
            radius /= 1.0 + self.reversals / self.reversal_decay
        return radius

    def _count_reversal(self, direction: np.ndarray, change: np.ndarray, geometry: ActionGeometry) -> None:
        """Kesten's rule: in the averaging phase, count a direction that opposes the one ``reversal_lag`` trials back."""
        if self.reversal_decay is None:
            return
        recent = self.recent_directions
        if len(recent) == self.reversal_lag and self.in_averaging_phase():
            if float(np.sum(change * geometry.action_change(recent[0]))) < 0.0:
                self.reversals += 1
        recent.append(direction.copy())

    def observe_held_exploration(self) -> None:
        if self.held_since is None:
            self.held_since = self.t

    @property
    def current_averaging_start(self) -> float | None:
        """:return: the share of the planned trials the averaging phase starts from (see ``early_averaging_start``)"""
        if self.averaging_start is None or self.held_since is None or self.early_averaging_start is None:
            return self.averaging_start
        return min(self.averaging_start, self.early_averaging_start)

    def in_averaging_phase(self) -> bool:
        """:return: whether the current trial is in the averaging phase (see ``averaging_start``)"""
        start = self.current_averaging_start
        if start is None or self.total_trials is None:
            return False
        return self.t > start * self.total_trials

    def _step(self, theta: np.ndarray, estimate_at: EstimateFn) -> StepUpdate:
        estimate = estimate_at(theta)
        geometry = estimate.geometry
        if geometry is None:
            raise ValueError("The trust-region step needs the trial's features: the estimate carries no ActionGeometry")
        direction = estimate.direction
        change = geometry.action_change(direction)
        rms = geometry.rms(change)
        if not (math.isfinite(rms) and rms > self.min_change):
            self.last_radius = self.current_radius()
            return StepUpdate(np.zeros_like(direction), 0.0, estimate, True)
        self._count_reversal(direction, change, geometry)
        self.last_radius = length = self.current_radius()
        if self.newton is not None and estimate.newton_step is not None:
            newton_delta = self.newton * estimate.newton_step
            newton_change = geometry.action_change(newton_delta)
            newton_length = geometry.rms(newton_change)
            if newton_length < length:
                # Inside the trust region: the (damped) Newton step itself, as in a trust-region Newton method.
                self.last_change = newton_length
                return self._projected(StepUpdate(newton_delta, newton_length / rms, estimate), geometry, newton_change)
        self.last_change = length
        scale = length / rms
        return self._projected(StepUpdate(scale * direction, scale, estimate), geometry, scale * change)

    def _projected(self, update: StepUpdate, geometry: ActionGeometry, change: np.ndarray) -> StepUpdate:
        """:return: ``update`` with the part of its action change ``change`` that leaves the box fitted back"""
        if self.action_bound is None:
            return update
        target = geometry.mean + change
        clipped = np.clip(target, -self.action_bound, self.action_bound)
        if np.array_equal(clipped, target):
            return update
        self.projected += 1
        return dataclasses.replace(update, delta=update.delta + geometry.fit_change(clipped - target))

    def diagnostics(self) -> dict[str, float]:
        return {
            "trust_radius": self.last_radius,
            "action_change": self.last_change,
            "projected_steps": float(self.projected),
            **({} if self.reversal_decay is None else {"direction_reversals": float(self.reversals)}),
            **({} if self.averaging_start is None else {"averaged_iterates": float(self.averaged_iterates)}),
        }


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float, np.floating, np.integer)) and value > 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


#: Step rules by the name users and rl-zoo files type: a name -> a callable taking the rule's keyword
#: arguments (a :class:`StepRule` subclass, or a factory). Register a new rule with :func:`register_step_rule`.
STEP_RULES: dict[str, Callable[..., StepRule]] = {}

#: A tunable keyword argument's range: ``(low, high, log_scale)`` for a float, or a list of choices.
SearchRange = tuple[float, float, bool] | list[Any]

#: The Optuna search space of each registered rule's keyword arguments (``sb3-dpg tune`` samples from
#: it); a rule registered without one cannot be tuned.
STEP_RULE_SEARCH_SPACES: dict[str, dict[str, SearchRange]] = {}


def register_step_rule(
    name: str, search_space: dict[str, SearchRange] | None = None
) -> Callable[[Callable[..., StepRule]], Callable[..., StepRule]]:
    """
    Register a step rule (a :class:`StepRule` subclass or a factory) under ``name``, so that
    ``step_rule=name`` with ``step_rule_kwargs`` builds it, from Python, rl-zoo YAML and the tuner.

    :param name: the rule's name
    :param search_space: the rule's keyword arguments that ``sb3-dpg tune`` samples, each with its
        range (``(low, high, log_scale)``) or its choices (a list); default: the rule's class
        attribute ``search_space``, if any
    :return: a decorator that registers and returns its argument
    """

    def register(rule: Callable[..., StepRule]) -> Callable[..., StepRule]:
        if name in STEP_RULES:
            raise ValueError(f"A step rule named {name!r} is already registered")
        STEP_RULES[name] = rule
        space = search_space if search_space is not None else getattr(rule, "search_space", None)
        if space is not None:
            STEP_RULE_SEARCH_SPACES[name] = dict(space)
        return rule

    return register


def _plain_ascent(schedule: str) -> Callable[..., StepRule]:
    """:return: a factory of ``Δθ = α_t d`` with the named schedule (its keywords and ``max_step_norm``)"""

    def make(max_step_norm: float | None = None, **kwargs: Any) -> StepRule:
        return GradientAscent(make_schedule(schedule, **kwargs), max_step_norm)

    make.__doc__ = f"``Δθ = α_t d`` with the {schedule!r} schedule (:data:`SCHEDULES`)."
    return make


def _momentum(rule_class: type[ClassicalMomentum]) -> Callable[..., StepRule]:
    """:return: a factory of a momentum rule: ``momentum``, ``schedule`` and the schedule's keywords"""

    def make(momentum: float = 0.99, schedule: str = "decay", max_step_norm: float | None = None, **kwargs: Any) -> StepRule:
        if schedule == "decay":
            # 1/(t + 1000): the best shared setting of the Toy-MDP sweep (scripts/tune_step_rules.py).
            kwargs.setdefault("a", 1.0)
            kwargs.setdefault("b", 1000.0)
        return rule_class(make_schedule(schedule, **kwargs), momentum=momentum, max_step_norm=max_step_norm)

    make.__doc__ = f"{rule_class.__name__} with a named schedule (default the thesis's ``1/(t + b)``)."
    return make


# The search spaces follow the thesis's grids (a, b of the decay; c of the adaptive rule) and, for the
# trust region, its radius in half-widths of the action box.
_MOMENTUM_SPACE: dict[str, SearchRange] = {"momentum": [0.9, 0.99, 0.995, 0.999], "b": (10.0, 1000.0, True)}
for _name, _space in (
    ("constant", {"learning_rate": (1e-4, 1.0, True)}),
    ("decay", {"a": (0.1, 200.0, True), "b": (10.0, 1000.0, True)}),
    ("modified", {"initial": (1e-3, 10.0, True)}),
    ("adaptive_initial", {}),
):
    register_step_rule(_name, _space)(_plain_ascent(_name))
register_step_rule("adaptive", {"c": (1 / 64, 512.0, True), "max_step_norm": (0.05, 5.0, True)})(AdaptiveStep)
register_step_rule("momentum", _MOMENTUM_SPACE)(_momentum(ClassicalMomentum))
register_step_rule("nesterov", _MOMENTUM_SPACE)(_momentum(NesterovMomentum))
register_step_rule(
    "trust_region", {"radius": (0.01, 1.0, True), "decay_trials": (1.0, 1000.0, True), "reversal_decay": (1.0, 100.0, True)}
)(TrustRegionStep)


def make_step_rule(step_rule: str | StepRule | StepSchedule | float = "decay", **kwargs: Any) -> StepRule:
    """
    Build a step rule from the name a user or an rl-zoo file would type.

    ========================  =====================================================  ==================
    name                      update                                                 keyword arguments
    ========================  =====================================================  ==================
    ``"constant"``            ``Δθ = α d``                                           ``learning_rate``
    ``"decay"``               ``Δθ = a/(t+b) d``                                     ``a``, ``b``
    ``"modified"``            ``Δθ = A/(1+10t/T) d``                                 ``initial``, ``horizon``
    ``"adaptive_initial"``    modified with ``A = 1/(g₁ᵀg₁)``                        ``horizon``
    ``"adaptive"``            ``Δθ = (c/√t) d/(gᵀd)``                                ``c``, ``form``
    ``"momentum"``            ``v ← μv + α_t d(θ)``                                  ``momentum``, ``schedule``
    ``"nesterov"``            ``v ← μv + α_t d(θ+μv)``                               ``momentum``, ``schedule``
    ``"trust_region"``        ``Δθ = ε d/√(dᵀM̂d)``, Newton-limited, box-projected    ``radius``, ``newton``
    ========================  =====================================================  ==================

    For momentum and Nesterov, ``schedule`` names a schedule (default ``"decay"`` with ``a=1``,
    ``b=1000``: the thesis's ``1/(t+b)``) and the remaining keywords go to it, e.g.
    ``make_step_rule("nesterov", momentum=0.99, b=100)``. Every rule takes ``max_step_norm``
    (``"adaptive"`` caps at 0.5 unless given ``None``). Rules registered with
    :func:`register_step_rule` are built by name in the same way.

    :param step_rule: a name of :data:`STEP_RULES`, a :class:`StepRule` (deep-copied), a
        :class:`StepSchedule` (plain ascent with it) or a float (a constant step size)
    :param kwargs: the rule's keyword arguments
    :return: a fresh step rule
    """
    if isinstance(step_rule, StepRule):
        if kwargs:
            raise ValueError("step_rule_kwargs cannot be combined with a StepRule instance")
        return copy.deepcopy(step_rule)
    if isinstance(step_rule, StepSchedule) or (isinstance(step_rule, (int, float)) and not isinstance(step_rule, bool)):
        kwargs = dict(kwargs)
        max_step_norm = kwargs.pop("max_step_norm", None)
        return GradientAscent(make_schedule(copy.deepcopy(step_rule), **kwargs), max_step_norm)
    if isinstance(step_rule, str) and step_rule in STEP_RULES:
        return STEP_RULES[step_rule](**kwargs)
    raise ValueError(f"Unknown step_rule {step_rule!r}; choose one of {sorted(STEP_RULES)} or pass a StepRule instance")
