"""
Learning with the default hyperparameters on the Toy MDP with blobs (Islam 2015, §3.2.1, Fig. 4-1/4-2).

The greedy discounted return after 4000 steps (200 trials) must beat what the local optima give:
staying at the start (≈4.93) and walking to the -3 blob (≈6.88); on average it must also beat
walking to the +1 blob (≈12.14). The lead measured means ≈16 over 10 seeds (each seed ≥ 14.8).
"""

from __future__ import annotations

import numpy as np
import pytest

from sb3_dpg import DPG, NDPG
from sb3_dpg.common.base_class import LinearPolicyGradient
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg_envs import ToyMDP

SEEDS = (0, 1, 2)
TOTAL_TIMESTEPS = 4000
MEAN_THRESHOLD = 10.0


def scripted_return(target: float, gamma: float = 0.99) -> float:
    """Discounted return of walking from 0 to ``target`` at full speed and staying there, without noise."""
    env = ToyMDP(noise_std=0.0)
    state, discounted, discount = 0.0, 0.0, 1.0
    for _ in range(env.horizon):
        discounted += discount * float(env.reward(np.array([[state]]), np.zeros((1, 1)))[0])
        discount *= gamma
        state += float(np.clip(target - state, -1.0, 1.0))
    return discounted


def test_reference_returns() -> None:
    assert scripted_return(0.0) == pytest.approx(4.93, abs=0.01)
    assert scripted_return(-3.0) == pytest.approx(6.88, abs=0.01)
    assert scripted_return(1.0) == pytest.approx(12.14, abs=0.01)


@pytest.mark.parametrize("algorithm", [NDPG, DPG])
def test_default_hyperparameters_escape_local_optima(algorithm: type[LinearPolicyGradient]) -> None:
    finals = []
    for seed in SEEDS:
        model = algorithm("ToyMDP-v0", seed=seed)
        evaluation = GreedyEvalCallback()
        model.learn(TOTAL_TIMESTEPS, callback=evaluation)
        assert model.n_trials == TOTAL_TIMESTEPS // ToyMDP.horizon
        finals.append(evaluation.history[-1]["discounted_return"])
    finals = np.array(finals)
    assert np.all(finals > scripted_return(-3.0)), finals
    assert finals.mean() > MEAN_THRESHOLD, finals
    assert finals.mean() > scripted_return(1.0), finals
