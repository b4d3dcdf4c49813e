"""
Step rules: how an update direction ``d`` becomes a parameter step ``Δθ`` (Islam 2015, §2.9-2.13, §4.8).

A rule combines a learning-rate *schedule* ``α_t`` (t counts trials from 1) with an update form
(plain ascent, Matsubara's adaptive normalisation, classical or Nesterov momentum). Every rule
works with either direction (vanilla ``d = g`` or natural ``d = w``): it receives a function that
estimates ``(g, d)`` at any parameter vector, so Nesterov can look ahead on the same batch.
"""

from __future__ import annotations

import copy
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


class DirectionEstimate:
    """
    What one critic fit says about the objective at a parameter vector.

    :param gradient: the policy-gradient estimate ``g``, or a function that computes it when first
        asked for: a natural step needs only ``w``, so ``g`` is formed only for the rules and the
        logger that read it
    :param direction: the update direction ``d`` (``g`` for vanilla, ``w`` for natural)
    """

    __slots__ = ("_gradient", "direction")

    def __init__(self, gradient: np.ndarray | Callable[[], np.ndarray], direction: np.ndarray) -> None:
        self._gradient = gradient
        self.direction = direction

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
    :param step_size: the scalar that multiplied the direction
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


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float, np.floating, np.integer)) and value > 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


STEP_RULES = ("constant", "decay", "modified", "adaptive_initial", "adaptive", "momentum", "nesterov")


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
    ========================  =====================================================  ==================

    For momentum and Nesterov, ``schedule`` names a schedule (default ``"decay"`` with ``a=1``,
    ``b=1000``: the thesis's ``1/(t+b)``) and the remaining keywords go to it, e.g.
    ``make_step_rule("nesterov", momentum=0.99, b=100)``. Every rule takes ``max_step_norm``
    (``"adaptive"`` caps at 0.5 unless given ``None``).

    :param step_rule: a name above, a :class:`StepRule` (deep-copied), a :class:`StepSchedule`
        (plain ascent with it) or a float (a constant step size)
    :param kwargs: the rule's keyword arguments
    :return: a fresh step rule
    """
    if isinstance(step_rule, StepRule):
        if kwargs:
            raise ValueError("step_rule_kwargs cannot be combined with a StepRule instance")
        return copy.deepcopy(step_rule)
    if step_rule == "adaptive":
        return AdaptiveStep(**kwargs)  # its own max_step_norm default (and an explicit None) apply
    kwargs = dict(kwargs)
    max_step_norm = kwargs.pop("max_step_norm", None)
    if isinstance(step_rule, StepSchedule) or (isinstance(step_rule, (int, float)) and not isinstance(step_rule, bool)):
        return GradientAscent(make_schedule(copy.deepcopy(step_rule), **kwargs), max_step_norm)
    if step_rule in ("momentum", "nesterov"):
        momentum = kwargs.pop("momentum", 0.99)
        schedule = kwargs.pop("schedule", "decay")
        if schedule == "decay":
            # 1/(t + 1000): the best shared setting of the Toy-MDP sweep (scripts/tune_step_rules.py).
            kwargs.setdefault("a", 1.0)
            kwargs.setdefault("b", 1000.0)
        rule_class = NesterovMomentum if step_rule == "nesterov" else ClassicalMomentum
        return rule_class(make_schedule(schedule, **kwargs), momentum=momentum, max_step_norm=max_step_norm)
    if step_rule in ("constant", "decay", "modified", "adaptive_initial"):
        return GradientAscent(make_schedule(step_rule, **kwargs), max_step_norm)
    raise ValueError(f"Unknown step_rule {step_rule!r}; choose one of {list(STEP_RULES)} or pass a StepRule instance")
