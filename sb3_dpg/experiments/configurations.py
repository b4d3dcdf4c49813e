"""
Named algorithm configurations of the thesis's comparisons (Islam 2015, Figure 4-22).

Each entry maps a curve label to ``(algorithm name, constructor keyword arguments)``; build it with
:func:`make_model`. The fourteen curves are {vanilla, natural, adaptive vanilla, adaptive natural,
classical momentum, Nesterov} × {SPG, DPG}, plus vanilla and natural DPG without exploration.
"""

from __future__ import annotations

from typing import Any

from sb3_dpg import ALGORITHMS
from sb3_dpg.common.base_class import LinearPolicyGradient

# Momentum settings tuned on ToyMDP-v0 (scripts/tune_step_rules.py momentum: 16 seeds × 200 trials,
# μ ∈ {0.9, 0.99, 0.995, 0.999} × a ∈ {0.1, 1} × b ∈ {10, 100, 1000}, α_t = a/(t + b)). All four pick
# α₁ ≈ 1e-3 with μ ≥ 0.99; the runners-up are within the seed noise (± 0.5-0.7 on the final return).
# The adaptive rules keep their default c = 0.05 (max_step_norm 0.5): best or tied-best for all four
# in the c sweep over {1/64, 0.05, 1/16, 1/4, 1, 4}.
_DPG_MOMENTUM = {"momentum": 0.99, "a": 1.0, "b": 1000.0}
_DPG_NESTEROV = {"momentum": 0.99, "a": 0.1, "b": 100.0}
_SPG_MOMENTUM = {"momentum": 0.995, "a": 1.0, "b": 1000.0}
_SPG_NESTEROV = {"momentum": 0.99, "a": 0.1, "b": 100.0}

_FIGURE_4_22_CURVES: dict[str, tuple[str, dict[str, Any]]] = {
    "SPG": ("SPG", {}),
    "NSPG": ("NSPG", {}),
    "ASPG": ("ASPG", {}),
    "ANSPG": ("ANSPG", {}),
    "SPG momentum": ("SPG", {"step_rule": "momentum", "step_rule_kwargs": dict(_SPG_MOMENTUM)}),
    "SPG Nesterov": ("SPG", {"step_rule": "nesterov", "step_rule_kwargs": dict(_SPG_NESTEROV)}),
    "DPG": ("DPG", {}),
    "NDPG": ("NDPG", {}),
    "ADPG": ("ADPG", {}),
    "ANDPG": ("ANDPG", {}),
    "DPG momentum": ("DPG", {"step_rule": "momentum", "step_rule_kwargs": dict(_DPG_MOMENTUM)}),
    "DPG Nesterov": ("DPG", {"step_rule": "nesterov", "step_rule_kwargs": dict(_DPG_NESTEROV)}),
    "DPG σ=0": ("DPG", {"behaviour_std": 0.0}),
    "NDPG σ=0": ("NDPG", {"behaviour_std": 0.0}),
}

#: The fourteen curves, each on the thesis's settings of its class (``thesis_settings``: step rule,
#: exploration and critic as the thesis's reproduction ran them) with the curve's own on top.
FIGURE_4_22: dict[str, tuple[str, dict[str, Any]]] = {
    label: (algorithm, {**ALGORITHMS[algorithm].thesis_settings, **kwargs})
    for label, (algorithm, kwargs) in _FIGURE_4_22_CURVES.items()
}


def make_model(label: str, env: Any, **overrides: Any) -> LinearPolicyGradient:
    """
    :param label: a key of :data:`FIGURE_4_22`
    :param env: the environment or its id
    :param overrides: constructor arguments that replace the configuration's (e.g. ``seed``)
    :return: the model, ready to ``learn``
    """
    if label not in FIGURE_4_22:
        raise ValueError(f"Unknown configuration {label!r}; choose one of {list(FIGURE_4_22)}")
    algorithm, kwargs = FIGURE_4_22[label]
    return ALGORITHMS[algorithm](env, **{**kwargs, **overrides})
