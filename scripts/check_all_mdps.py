"""
Train DPG, NDPG, SPG and NSPG (defaults) on the three thesis MDPs with every warning turned into an
error, and report the greedy discounted return and whether θ stayed finite.

    python scripts/check_all_mdps.py [--trials N]

The budget is the thesis's trial count per MDP (Toy 200, Grid World 500, Cart Pole 1800) unless
``--trials`` caps it.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import sb3_dpg
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.common.planning import PROTOCOLS

ENVS = ("ToyMDP-v0", "GridWorldMDP-v0", "CartPoleMDP-v0")
ALGORITHMS = ("DPG", "NDPG", "SPG", "NSPG")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=None, help="cap on trials per run")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    warnings.simplefilter("error")
    print(f"{'env':<16} {'algorithm':<6} {'trials':>6} {'first':>8} {'best':>8} {'final':>8}  finite  seconds")
    for env_id in ENVS:
        centres = PROTOCOLS[env_id].n_centres
        horizon = sb3_dpg.ALGORITHMS["DPG"](env_id, _init_setup_model=False).env.get_attr("spec")[0].max_episode_steps
        trials = PROTOCOLS[env_id].trials if args.trials is None else min(args.trials, PROTOCOLS[env_id].trials)
        for name in ALGORITHMS:
            start = time.perf_counter()
            model = sb3_dpg.ALGORITHMS[name](
                env_id, seed=args.seed, policy_kwargs=dict(features_kwargs=dict(n_centres=centres))
            )
            evaluation = GreedyEvalCallback()
            model.learn(trials * horizon, callback=evaluation)
            returns = [entry["discounted_return"] for entry in evaluation.history]
            finite = bool(np.isfinite(model.policy.theta).all() and np.isfinite(returns).all())
            print(
                f"{env_id:<16} {name:<6} {model.n_trials:>6} {returns[0]:>8.2f} {max(returns):>8.2f} {returns[-1]:>8.2f}"
                f"  {finite!s:<6}  {time.perf_counter() - start:.1f}"
            )


if __name__ == "__main__":
    main()
