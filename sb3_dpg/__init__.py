"""
sb3-dpg: linear deterministic (DPG) and stochastic (SPG) off-policy policy gradients with an
LSTD-Q critic on compatible features, in vanilla, natural, adaptive-step and momentum forms,
for Stable-Baselines3 (Islam 2015, "Improving Convergence of Deterministic Policy Gradient
Algorithms in Reinforcement Learning").

Importing the package also registers the thesis's MDPs with Gymnasium.
"""

import sb3_dpg_envs  # noqa: F401  (registers ToyMDP-v0, GridWorldMDP-v0, CartPoleMDP-v0)
from sb3_dpg.common.features import CallableFeatures, FeatureMap, LinearFeatures, RBFFeatures
from sb3_dpg.common.step_rules import (
    AdaptiveInitialSchedule,
    AdaptiveStep,
    ClassicalMomentum,
    ConstantSchedule,
    DecaySchedule,
    GradientAscent,
    InverseSqrtSchedule,
    ModifiedSchedule,
    NesterovMomentum,
    StepRule,
    StepSchedule,
    make_step_rule,
)
from sb3_dpg.dpg import ADPG, ANDPG, DPG, NDPG, LinearDeterministicPolicy
from sb3_dpg.spg import ANSPG, ASPG, NSPG, SPG, LinearGaussianPolicy
from sb3_dpg.version import __version__

ALGORITHMS = {cls.__name__: cls for cls in (DPG, NDPG, ADPG, ANDPG, SPG, NSPG, ASPG, ANSPG)}

__all__ = [
    "ADPG",
    "ALGORITHMS",
    "ANDPG",
    "ANSPG",
    "ASPG",
    "DPG",
    "NDPG",
    "NSPG",
    "SPG",
    "AdaptiveInitialSchedule",
    "AdaptiveStep",
    "CallableFeatures",
    "ClassicalMomentum",
    "ConstantSchedule",
    "DecaySchedule",
    "FeatureMap",
    "GradientAscent",
    "InverseSqrtSchedule",
    "LinearDeterministicPolicy",
    "LinearFeatures",
    "LinearGaussianPolicy",
    "ModifiedSchedule",
    "NesterovMomentum",
    "RBFFeatures",
    "StepRule",
    "StepSchedule",
    "__version__",
    "make_step_rule",
]
