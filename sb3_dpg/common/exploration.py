"""
Exploration: the behaviour policy's noise, ``a_t = μ_θ(s_t) + x_t``, as a piece of its own.

A rule says two things about the noise ``x_t`` that the behaviour policy adds to the target policy's
mean (in the policy's normalised action units, half-widths of the action box): its standard deviation
``σ_t`` in each trial, and its correlation ``ρ`` from one step to the next,

    ``x_t = ρ x_{t-1} + √(1 - ρ²) σ_t z_t``,  ``z_t ~ N(0, I)``,

a discretised Ornstein-Uhlenbeck process with stationary standard deviation ``σ_t`` (Uhlenbeck &
Ornstein 1930; the exploration of DDPG, Lillicrap et al. 2016). ``ρ = 0`` is the thesis's white
Gaussian noise (Islam 2015, §2.8). Correlated noise moves the state further from where the target
policy would take it than white noise of the same size, which is what tasks with a distant reward
(MountainCar) need. The deterministic policy gradient needs no behaviour density, so any ``ρ`` is
valid; the stochastic one weights samples by ``π/β`` with ``β``'s conditional density, a Gaussian
of mean ``μ + ρ x_{t-1}`` and standard deviation ``√(1 - ρ²) σ_t``.

``ρ`` can be given, or set from the task's time scale: with ``correlation_time = c`` the noise's
correlation time is the fraction ``c`` of the episode horizon ``H``, ``ρ = exp(-1 / (c H))``. White
noise's effect on the state averages out as a task's control step gets finer (``H`` larger for the
same task), noise with a correlation time fixed in episode time does not; this is the argument of
Eberhard et al. (2023, "Pink noise is all you need", ICLR) that the noise's temporal correlation must
match the task's, here with the OU process's single time constant tied to the horizon. ``c = 0.05``
gives ``ρ ≈ 0.37`` on a 20-step episode and ``ρ ≈ 0.98`` on a 1,000-step one.

Correlation has a price: the gradient's estimate from a trial of ``T`` steps of noise with correlation
``ρ`` has about ``T (1 - ρ) / (1 + ρ)`` independent samples, a hundredth of ``T`` at ``ρ = 0.98``. So the
anneal, :class:`AnnealedExploration` (and :class:`AdaptiveExploration`, the default, which keeps its
schedule), anneals the correlation time with ``σ``: correlated noise
to find a distant reward early, white noise, with the most information per step, as the policy settles.

Rules are registered by name in :data:`EXPLORATION_RULES` (``behaviour_std="anneal"``); a float is
:class:`ConstantExploration`. Their state (trial counter, the noise ``x``) is saved with the model.
"""

from __future__ import annotations

import collections
import copy
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from sb3_dpg.common.model_check import QuadraticModelCheck, quadratic_misfit
from sb3_dpg.common.noise import BlockNormalNoise
from sb3_dpg.common.step_rules import DirectionEstimate, _check_positive

EXPLORATION_RULES: dict[str, type[Exploration]] = {}


def register_exploration(name: str) -> Callable[[type[Exploration]], type[Exploration]]:
    """
    Register an exploration rule under ``name`` (the string users and rl-zoo files pass as ``behaviour_std``).

    :param name: the rule's name
    :return: a class decorator
    """

    def register(rule: type[Exploration]) -> type[Exploration]:
        if name in EXPLORATION_RULES:
            raise ValueError(f"An exploration rule named {name!r} is already registered")
        EXPLORATION_RULES[name] = rule
        rule.name = name
        return rule

    return register


class Exploration(ABC):
    """
    Base class: the behaviour noise's ``σ_t`` (per trial) and correlation ``ρ``.

    :param correlation: ``ρ ∈ [0, 1)``, the noise's correlation from one step to the next (default 0)
    :param correlation_time: instead of ``ρ``, the noise's correlation time as a fraction ``c > 0`` of
        the episode horizon ``H``: ``ρ = exp(-1 / (c H))``, set when ``learn()`` plans the run (white
        noise if the env has no time limit and trials have no fixed length)
    """

    name: ClassVar[str] = ""
    #: Whether the rule reads the critic's curvature estimate in :meth:`observe` (the policy's critic then has the feature).
    uses_curvature: ClassVar[bool] = False
    #: Whether the rule reads checks of the critic's quadratic model (:meth:`observe_model_check`), one
    #: every ``critic_window`` trials, on data no earlier check saw.
    uses_model_check: ClassVar[bool] = False
    #: Optuna search space of the rule's keyword arguments: name -> (low, high, log scale).
    search_space: ClassVar[dict[str, tuple[float, float, bool]]] = {"correlation": (0.0, 0.99, False)}

    def __init__(self, correlation: float | None = None, correlation_time: float | None = None) -> None:
        if correlation is not None and not (isinstance(correlation, (int, float, np.floating)) and 0.0 <= correlation < 1.0):
            raise ValueError(f"correlation (ρ of the behaviour noise) must be in [0, 1), got {correlation!r}")
        if correlation_time is not None:
            if not (isinstance(correlation_time, (int, float, np.floating)) and 0.0 < correlation_time < math.inf):
                raise ValueError(
                    f"correlation_time (a fraction of the episode horizon) must be a number > 0, got {correlation_time!r}"
                )
            if correlation is not None:
                raise ValueError("Pass either correlation (ρ) or correlation_time (ρ from the horizon), not both")
        self.correlation = float(correlation or 0.0)
        self.correlation_time = None if correlation_time is None else float(correlation_time)
        self.t = 0
        self.total_trials: int | None = None
        self.horizon: int | None = None
        self.state: np.ndarray | None = None  # x_{t-1}, one row per env

    @property
    @abstractmethod
    def std(self) -> float:
        """:return: ``σ_t``, the noise's standard deviation in the coming trial"""

    @property
    def current_correlation_time(self) -> float | None:
        """:return: the correlation time (a fraction of the horizon) in the coming trial; ``None`` if ``ρ`` is given"""
        return self.correlation_time

    def __setstate__(self, state: dict[str, Any]) -> None:
        # Files saved before correlation_time existed had a fixed ρ; before horizon, no annealed correlation.
        self.__dict__.update({"correlation_time": None, "horizon": None, **state})

    def plan(self, total_trials: int, horizon: int | None = None) -> None:
        """
        :param total_trials: the planned number of trials ``T`` (for rules tied to progress)
        :param horizon: the episode horizon ``H`` in env steps (the time limit, else a trial's
            ``n_steps``), or ``None`` if there is none: sets ``ρ`` when ``correlation_time`` is given
        """
        self.total_trials = max(int(total_trials), 1)
        self.horizon = horizon
        self._set_correlation()

    def observe(self, estimate: DirectionEstimate) -> None:
        """
        Read what the trial's update estimated (called after the step, before :meth:`end_trial`);
        rules on a schedule ignore it.

        :param estimate: the critic's estimate the step rule stepped from
        """

    def observe_model_check(self, check: QuadraticModelCheck | None) -> None:
        """
        Read a lack-of-fit check of the critic's quadratic model (for rules with ``uses_model_check``).

        :param check: the check, or ``None`` where its fit was singular
        """

    @property
    def holds_std(self) -> bool:
        """
        :return: whether the rule, on its own evidence, holds ``σ`` fixed at its widest (the model-range
            width at its cap): the objective the policy climbs, smoothed by the noise, then stops moving,
            and the trust region may start averaging its iterates early (``early_averaging_start``)
        """
        return False

    def end_trial(self) -> None:
        """Advance to the next trial."""
        self.t += 1
        self._set_correlation()

    def _set_correlation(self) -> None:
        """``ρ = exp(-1 / (c H))`` for the coming trial, when the rule sets ``ρ`` from a correlation time ``c``."""
        if self.correlation_time is None:
            return
        time = self.current_correlation_time
        self.correlation = math.exp(-1.0 / (time * self.horizon)) if time and self.horizon else 0.0

    @property
    def conditional_std(self) -> float:
        """:return: the standard deviation of ``x_t`` given ``x_{t-1}``: ``√(1 - ρ²) σ_t``"""
        return math.sqrt(1.0 - self.correlation**2) * self.std

    def noise(self, source: BlockNormalNoise, shape: tuple[int, int]) -> NoiseStream:
        """
        :param source: the model's standard normal values
        :param shape: ``(n_envs, action_dim)``
        :return: the trial's noise, step by step
        """
        return NoiseStream(self, source, shape)

    def diagnostics(self) -> dict[str, float]:
        """:return: values for the logger"""
        return {"behaviour_std": self.std, "behaviour_correlation": self.correlation}


class NoiseStream:
    """
    One trial's behaviour noise ``x_t``; ``offsets`` is ``ρ x_{t-1}``, the part of the behaviour mean
    that the noise already fixed before the step (zero for white noise).

    :param rule: the exploration rule
    :param source: standard normal values
    :param shape: ``(n_envs, action_dim)``
    """

    def __init__(self, rule: Exploration, source: BlockNormalNoise, shape: tuple[int, int]) -> None:
        self.rule = rule
        self.correlation = rule.correlation
        self._innovations = source.rows(shape, rule.conditional_std)
        if self.correlation and (rule.state is None or rule.state.shape != shape):
            rule.state = np.zeros(shape)

    def step(self) -> tuple[np.ndarray, np.ndarray | None]:
        """:return: ``x_t`` and ``ρ x_{t-1}`` (``None`` for white noise)"""
        innovation = next(self._innovations)
        if not self.correlation:
            return innovation, None
        state = self.rule.state
        assert state is not None
        offset = self.correlation * state
        noise = offset + innovation
        self.rule.state = noise
        return noise, offset

    def end_episodes(self, dones: np.ndarray) -> None:
        """Restart the noise of envs whose episode ended (as SB3 resets its action noise)."""
        if self.correlation and self.rule.state is not None:
            self.rule.state[np.asarray(dones, dtype=bool)] = 0.0


@register_exploration("constant")
class ConstantExploration(Exploration):
    """
    A fixed ``σ``: the thesis's behaviour policy ``β = N(μ_θ(s), σ² I)`` (Islam 2015, §2.8) when ``ρ = 0``.

    :param std: ``σ >= 0`` (0 collects with the target policy itself)
    :param correlation: ``ρ``
    :param correlation_time: ``ρ`` from the horizon instead (see :class:`Exploration`)
    """

    search_space: ClassVar[dict[str, tuple[float, float, bool]]] = {
        "std": (0.05, 1.0, True),
        **Exploration.search_space,
    }

    def __init__(self, std: float = 0.4, correlation: float | None = None, correlation_time: float | None = None) -> None:
        super().__init__(correlation, correlation_time)
        _check_std("std", std)
        self._std = float(std)

    @property
    def std(self) -> float:
        return self._std


@register_exploration("anneal")
class AnnealedExploration(Exploration):
    """
    ``σ_t`` falls linearly from ``initial`` to ``final`` over the first ``fraction`` of the planned trials,
    then stays: wide exploration while the policy is far from a solution, less bias from the smoothing
    of the action-value by the noise as it settles (the exploration schedule of DQN, Mnih et al. 2015,
    on a Gaussian's width). The planned trials come from ``learn()``.

    With ``anneal_correlation`` the correlation time falls on the same schedule, from
    ``correlation_time`` to zero (white noise): ``c_t = c (1 - p_t)`` where ``p_t`` is the schedule's
    progress, so the noise reaches a distant reward early (MountainCar) and gives the gradient estimate
    the most independent samples per trial late (see the module's docstring).

    :param initial: ``σ_1``
    :param final: ``σ`` at the end of the schedule
    :param fraction: the share of the planned trials over which ``σ`` falls, in (0, 1]; by default the
        first half, so that over the second the objective the critic estimates stops moving and the
        trust region can average its steps (:class:`~sb3_dpg.common.step_rules.TrustRegionStep`'s
        ``averaging_start``)
    :param correlation: ``ρ`` (if given, instead of ``correlation_time``)
    :param correlation_time: the noise's correlation time as a fraction of the episode horizon (see
        :class:`Exploration`); by default 0.05, so that tasks with long episodes of fine control steps
        (MountainCar) get correlated noise and short ones (the thesis's MDPs) nearly white noise
    :param anneal_correlation: anneal the correlation time to zero with ``σ`` (default); ``False`` keeps
        it. A ``correlation`` given as ``ρ`` is never annealed
    """

    search_space: ClassVar[dict[str, tuple[float, float, bool]]] = {
        "initial": (0.1, 1.0, True),
        "final": (0.01, 0.4, True),
        "fraction": (0.1, 1.0, False),
        "correlation_time": (0.005, 0.5, True),
    }

    def __init__(
        self,
        initial: float = 0.4,
        final: float = 0.1,
        fraction: float = 0.5,
        correlation: float | None = None,
        correlation_time: float | None = 0.05,
        anneal_correlation: bool = True,
    ) -> None:
        # A ρ given explicitly replaces the default correlation time.
        super().__init__(correlation, correlation_time if correlation is None else None)
        if not isinstance(anneal_correlation, (bool, np.bool_)):
            raise ValueError(f"anneal_correlation must be True or False, got {anneal_correlation!r}")
        self.anneal_correlation = bool(anneal_correlation)
        _check_std("initial", initial)
        _check_std("final", final)
        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
        self.initial = float(initial)
        self.final = float(final)
        self.fraction = float(fraction)

    def __setstate__(self, state: dict[str, Any]) -> None:
        # Files saved before anneal_correlation existed kept their correlation time.
        super().__setstate__({"anneal_correlation": False, **state})

    @property
    def progress(self) -> float:
        """:return: ``p_t ∈ [0, 1]``, how far the schedule has gone (0 before ``learn()`` plans it)"""
        if self.total_trials is None:
            return 0.0
        return min(self.t / (self.fraction * self.total_trials), 1.0)

    @property
    def std(self) -> float:
        return self.initial + (self.final - self.initial) * self.progress

    @property
    def current_correlation_time(self) -> float | None:
        if self.correlation_time is None or not self.anneal_correlation:
            return self.correlation_time
        return self.correlation_time * (1.0 - self.progress)


@register_exploration("adaptive")
class AdaptiveExploration(AnnealedExploration):
    """
    ``σ_t`` as wide as the distance the critic sees to its maximum, and never narrower than the anneal
    of :class:`AnnealedExploration` (whose schedule, correlation included, it keeps).

    After each trial the critic's quadratic model of ``Q`` along the actions -- the compatible weights,
    so ``∇_aQ(s) = Wφ(s)``, and the Hessian ``H`` of its curvature features (see
    :class:`~sb3_dpg.common.step_rules.TrustRegionStep`'s ``newton``) -- puts the greedy action at
    ``μ(s) + Δ(s)``, ``Δ(s) = -H⁻¹∇_aQ(s)``, where ``H`` is negative definite. Within the action box the
    mean action is then

        ``d = √(mean_s ‖clip(μ(s) + Δ(s)) - clip(μ(s))‖²)``

    away from it (half-widths of the box; a state whose mean is at the edge with the maximum beyond has
    no distance left). ``d̄_t`` is the running geometric mean of ``d`` over about ``memory`` trials, with
    ``d`` clipped to ``[initial/20, initial]/scale`` (a fit that is not concave counts as the upper
    end), and

        ``σ_t = max(σ_anneal(t), min(scale · d̄_t, initial))``.

    That the best search width is proportional to the distance from the optimum is the progress-rate
    result of evolution strategies on a quadratic (Rechenberg 1973; Beyer 2001, ch. 3), which the step
    size control of CMA-ES tracks (Hansen & Ostermeier 2001). Here the critic measures the distance.
    Where the schedule's ``σ`` is already as wide as the critic's distance calls for (the Toy MDP, the
    LQRs), nothing changes. Where the critic still sees the maximum far away when the anneal ends (a
    swimming gait that is still improving), ``σ`` stays wide, and the critic keeps the larger samples of
    the action's effect that narrow noise would drown.

    The rule reads the critic's Hessian, so the policy's critic gets the curvature features whatever
    the step rule.

    :param initial: ``σ_1``, and the widest ``σ``
    :param final: the anneal's ``σ`` at the end of its schedule, the narrowest
    :param fraction: the share of the planned trials over which the anneal falls
    :param scale: ``σ`` per unit of the distance ``d̄`` (``scale = 0.5``: explore half the way to the
        critic's maximum)
    :param memory: trials over which ``d̄`` averages (its running mean's weight is ``1/memory``)
    :param correlation: ``ρ`` (if given, instead of ``correlation_time``)
    :param correlation_time: the noise's correlation time as a fraction of the episode horizon (default
        5 %, as the anneal's), annealed to zero on the anneal's schedule with ``anneal_correlation``
    :param anneal_correlation: see :class:`AnnealedExploration`
    """

    uses_curvature: ClassVar[bool] = True
    search_space: ClassVar[dict[str, tuple[float, float, bool]]] = {
        **AnnealedExploration.search_space,
        "scale": (0.1, 2.0, True),
        "memory": (1.0, 20.0, True),
    }

    def __init__(
        self,
        initial: float = 0.4,
        final: float = 0.1,
        fraction: float = 0.5,
        scale: float = 0.5,
        memory: float = 5.0,
        correlation: float | None = None,
        correlation_time: float | None = 0.05,
        anneal_correlation: bool = True,
    ) -> None:
        super().__init__(initial, final, fraction, correlation, correlation_time, anneal_correlation)
        _check_positive("scale", scale)
        if not (isinstance(memory, (int, float, np.floating, np.integer)) and math.isfinite(memory) and memory >= 1):
            raise ValueError(f"memory must be a finite number >= 1 (1: the last trial's distance alone), got {memory!r}")
        if self.initial <= 0.0:
            raise ValueError(f"initial must be > 0 for the adaptive rule (it is the widest σ), got {initial!r}")
        self.scale = float(scale)
        self.memory = float(memory)
        self.log_distance = math.log(self.initial / self.scale)

    @property
    def distance(self) -> float:
        """:return: ``d̄_t``, the running geometric mean of the distance to the critic's maximum"""
        return math.exp(self.log_distance)

    @property
    def std(self) -> float:
        return max(super().std, min(self.scale * self.distance, self.initial))

    def observe(self, estimate: DirectionEstimate) -> None:
        lowest, highest = self.initial / (20.0 * self.scale), self.initial / self.scale
        distance = highest
        newton_step, geometry = estimate.newton_step, estimate.geometry
        if newton_step is not None and geometry is not None:
            start = np.clip(geometry.mean, -1.0, 1.0)
            target = np.clip(geometry.mean + geometry.action_change(newton_step), -1.0, 1.0)
            distance = geometry.rms(target - start)
            if not math.isfinite(distance):
                return  # a diverged fit says nothing about the distance
        self.log_distance += (math.log(min(max(distance, lowest), highest)) - self.log_distance) / self.memory

    def diagnostics(self) -> dict[str, float]:
        return {**super().diagnostics(), "exploration_distance": self.distance}


@register_exploration("model_range")
class ModelRangeExploration(AdaptiveExploration):
    """
    The adaptive rule's ``σ_t`` (:class:`AdaptiveExploration`), widened while the critic's quadratic model of
    ``Q`` along the actions holds over the noise.

    A wider noise gives the critic larger samples of the actions' effect, and so a gradient estimate of
    less variance (the error of the critic's maximiser falls about as ``1/σ`` on an LQR); its cost is the
    bias of fitting a quadratic model to a ``Q`` that is not quadratic over the noise's width (the Toy MDP's
    narrow reward peaks) or has no maximum there (the Grid World's steps, an action at its bound). So every
    ``critic_window`` trials, on the critic's data (which no earlier check saw), the policy fits the model
    once more with higher terms added (:meth:`~sb3_dpg.common.policies.LinearPolicy.check_quadratic_model`,
    a RESET-style lack-of-fit check: see :mod:`sb3_dpg.common.model_check`). Over the last ``checks`` of
    them (from half as many on), :func:`~sb3_dpg.common.model_check.quadratic_misfit` bounds the higher
    terms' spread from above and the quadratic term's from below. Where their ratio is below
    ``tolerance`` -- evidence that the model holds, not a lack of evidence that it fails -- a width
    ``σ_w`` grows by ``widen``, else it shrinks by ``narrow``, within ``[final, initial]``, and

        ``σ_t = max(σ_adaptive(t), σ_w)``.

    The idea is a trust region's: its radius grows while the model predicts well and shrinks when it does
    not (Nocedal & Wright 2006, ch. 4), here for the region the noise samples. The check runs from the
    start, so a width earned during the anneal carries on after it. On the LQRs it passes and σ stays at
    ``initial``; on the control benchmark's other tasks (the thesis's MDPs, MountainCar, Pendulum,
    InvertedPendulum, Swimmer) it hardly ever does, and NDPG's returns are the adaptive rule's: a width at its
    floor leaves the adaptive rule's σ as it is (``scripts/check_learning_rule.py --parts 16``; the exploration
    page of the docs). A width at its cap holds ``σ`` at ``initial`` (:attr:`holds_std`), and the trust region
    then averages its iterates from earlier in the run (its ``early_averaging_start``).

    :param initial: ``σ_1``, and the widest ``σ``
    :param final: the anneal's ``σ`` at the end of its schedule, the narrowest, and the first ``σ_w``; it must be
        positive, as ``σ_w`` grows from it by factors
    :param fraction: see :class:`AnnealedExploration`
    :param scale: see :class:`AdaptiveExploration`
    :param memory: see :class:`AdaptiveExploration`
    :param tolerance: the largest ratio of the higher terms' spread to the quadratic term's at which ``σ_w`` grows
    :param checks: the number of recent checks the test pools (it decides from half as many on)
    :param widen: ``σ_w``'s factor after a check that passes
    :param narrow: ``σ_w``'s divisor after a check that fails
    :param correlation: ``ρ`` (if given, instead of ``correlation_time``)
    :param correlation_time: see :class:`AdaptiveExploration`
    :param anneal_correlation: see :class:`AnnealedExploration`
    """

    uses_model_check: ClassVar[bool] = True
    search_space: ClassVar[dict[str, tuple[float, float, bool]]] = {
        **AdaptiveExploration.search_space,
        "tolerance": (0.02, 2.0, True),
    }

    def __init__(
        self,
        initial: float = 0.4,
        final: float = 0.1,
        fraction: float = 0.5,
        scale: float = 0.5,
        memory: float = 5.0,
        tolerance: float = 0.2,
        checks: int = 10,
        widen: float = 1.5,
        narrow: float = 2.0,
        correlation: float | None = None,
        correlation_time: float | None = 0.05,
        anneal_correlation: bool = True,
    ) -> None:
        super().__init__(initial, final, fraction, scale, memory, correlation, correlation_time, anneal_correlation)
        if self.final == 0.0:
            raise ValueError(
                "model_range needs final > 0: its width starts at final and grows by factors, so from 0 it never "
                "would. Pass a final > 0, or behaviour_std='adaptive' for an anneal to 0"
            )
        _check_positive("tolerance", tolerance)
        if not (isinstance(checks, (int, np.integer)) and not isinstance(checks, bool) and checks >= 2):
            raise ValueError(f"checks must be an integer >= 2 (the test needs the spread of its checks), got {checks!r}")
        for name, factor in (("widen", widen), ("narrow", narrow)):
            if not (isinstance(factor, (int, float, np.floating, np.integer)) and 1.0 <= factor < math.inf):
                raise ValueError(f"{name} must be a finite factor >= 1, got {factor!r}")
        self.tolerance = float(tolerance)
        self.checks = int(checks)
        self.widen = float(widen)
        self.narrow = float(narrow)
        self.width = self.final
        self.misfit = math.inf
        self.recent_checks: collections.deque[QuadraticModelCheck] = collections.deque(maxlen=self.checks)

    @property
    def std(self) -> float:
        # At its floor the width leaves the adaptive rule's σ as it is: the anneal ends a rounding below
        # ``final``, and the rule must be the adaptive one, bit for bit, where no check ever passes.
        return super().std if self.width <= self.final else max(super().std, self.width)

    @property
    def holds_std(self) -> bool:
        # σ = max(σ_adaptive, σ_w) and σ_adaptive <= initial, so a width at its cap fixes σ at initial.
        return self.width >= self.initial

    def observe_model_check(self, check: QuadraticModelCheck | None) -> None:
        if check is not None:
            self.recent_checks.append(check)
        if len(self.recent_checks) < max(2, math.ceil(self.checks / 2)):
            return
        self.misfit = quadratic_misfit(self.recent_checks) if check is not None else math.inf
        if self.misfit < self.tolerance:
            self.width = min(self.width * self.widen, self.initial)
        else:
            self.width = max(self.width / self.narrow, self.final)

    def diagnostics(self) -> dict[str, float]:
        return {**super().diagnostics(), "exploration_model_width": self.width, "exploration_model_misfit": self.misfit}


def _check_std(name: str, value: float) -> None:
    if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} (a standard deviation of the behaviour noise) must be a finite number >= 0, got {value!r}")


def make_exploration(behaviour_std: float | str | Exploration, **kwargs: Any) -> Exploration:
    """
    Build an exploration rule from what a user or an rl-zoo file passes as ``behaviour_std``.

    :param behaviour_std: a float (``ConstantExploration(std=...)``), a name of :data:`EXPLORATION_RULES`,
        or an :class:`Exploration` (deep-copied: a rule keeps its trial counter and its noise's state,
        which two models must not share)
    :param kwargs: the rule's keyword arguments (``behaviour_std_kwargs``)
    :return: the rule
    """
    if isinstance(behaviour_std, Exploration):
        if kwargs:
            raise ValueError("behaviour_std_kwargs cannot be combined with an Exploration instance")
        return copy.deepcopy(behaviour_std)
    if isinstance(behaviour_std, (int, float, np.floating, np.integer)) and not isinstance(behaviour_std, bool):
        return ConstantExploration(float(behaviour_std), **kwargs)
    if isinstance(behaviour_std, str) and behaviour_std in EXPLORATION_RULES:
        return EXPLORATION_RULES[behaviour_std](**kwargs)
    raise ValueError(
        f"Unknown behaviour_std {behaviour_std!r}: pass a float σ >= 0, one of {sorted(EXPLORATION_RULES)} "
        "(with behaviour_std_kwargs), or an Exploration instance"
    )
