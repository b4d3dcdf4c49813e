"""Fixtures shared by the test modules of the core algorithms."""

from __future__ import annotations

import pytest

from sb3_dpg import ALGORITHMS
from sb3_dpg.common.base_class import LinearPolicyGradient

#: Every algorithm class, in a stable order: the deterministic family first, then the stochastic one.
ALGORITHM_NAMES = ("DPG", "NDPG", "ADPG", "ANDPG", "SPG", "NSPG", "ASPG", "ANSPG")


@pytest.fixture(params=ALGORITHM_NAMES)
def algorithm_class(request: pytest.FixtureRequest) -> type[LinearPolicyGradient]:
    """Each of the eight algorithms in turn."""
    return ALGORITHMS[request.param]
