"""
σ_β and the noise's correlation ρ over the trials, and the greedy return, for NDPG's default exploration
(``behaviour_std="adaptive"``) on the Toy MDP, on MountainCarContinuous-v0 and on Swimmer-v5: σ_β follows
the anneal from 0.4 to 0.1 over the first half of the run unless the critic still sees its maximum far
away, and the noise's correlation time starts at 5 % of the horizon and is annealed to white noise.

    python scripts/exploration_figure.py --seeds 3 --out docs/figures/exploration.png

Prints the final greedy return of every run and writes the figure (needs the ``plot`` extra).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import sb3_dpg  # noqa: F401  (registers the MDPs)
from sb3_dpg import NDPG
from sb3_dpg.common.callbacks import GreedyEvalCallback

#: env id -> (steps, constructor arguments beyond NDPG's defaults, GreedyEvalCallback arguments)
RUNS: dict[str, tuple[int, dict[str, Any], dict[str, Any]]] = {
    "ToyMDP-v0": (4_000, {}, dict(eval_freq=1, n_eval_episodes=10)),
    "MountainCarContinuous-v0": (
        50_000,
        dict(policy_kwargs=dict(features_kwargs=dict(n_centres=5))),
        dict(eval_freq=2, n_eval_episodes=3),
    ),
    "Swimmer-v5": (50_000, dict(policy_kwargs=dict(features="linear")), dict(eval_freq=5, n_eval_episodes=2)),
}


def run(env_id: str, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:return: the trials of the evaluations, σ_β and ρ before each of them, and the greedy discounted returns"""
    steps, kwargs, evaluation_kwargs = RUNS[env_id]
    model = NDPG(env_id, seed=seed, **kwargs)
    sigmas: list[float] = []
    correlations: list[float] = []
    exploration = model.exploration
    assert exploration is not None
    # σ_t and ρ_t of each trial, read before the rule advances when the trial ends.
    original_end = exploration.end_trial

    def end_trial() -> None:
        sigmas.append(exploration.std)
        correlations.append(exploration.correlation)
        original_end()

    exploration.end_trial = end_trial  # type: ignore[method-assign]
    evaluation = GreedyEvalCallback(**evaluation_kwargs)
    model.learn(steps, callback=evaluation)
    trials = np.array([entry["trial"] for entry in evaluation.history])
    returns = np.array([entry["discounted_return"] for entry in evaluation.history])
    return trials, np.asarray(sigmas)[trials - 1], np.asarray(correlations)[trials - 1], returns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", default="docs/figures/exploration.png")
    args = parser.parse_args()
    figure, axes = plt.subplots(2, len(RUNS), figsize=(5 * len(RUNS), 6), sharex="col")
    for column, env_id in enumerate(RUNS):
        correlation_axis = axes[0, column].twinx()
        for seed in range(args.seeds):
            start = time.perf_counter()
            trials, sigmas, correlations, returns = run(env_id, seed)
            print(
                f"{env_id} seed {seed}: final greedy discounted return {returns[-1]:.2f} ({time.perf_counter() - start:.0f} s)"
            )
            axes[0, column].plot(trials, sigmas, color="C0", alpha=0.7, label="σ_β" if seed == 0 else None)
            label = "ρ" if seed == 0 else None
            correlation_axis.plot(trials, correlations, color="C3", alpha=0.7, linestyle="--", label=label)
            axes[1, column].plot(trials, returns, alpha=0.7, label=f"seed {seed}")
        axes[0, column].set(title=f"NDPG defaults on {env_id}", ylabel="σ_β (half-widths of the box)")
        correlation_axis.set(ylabel="ρ (step-to-step correlation)", ylim=(0.0, 1.0))
        axes[0, column].legend(loc="upper right")
        correlation_axis.legend(loc="center right")
        axes[1, column].set(xlabel="trial", ylabel="greedy discounted return")
        axes[1, column].legend()
    figure.tight_layout()
    figure.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
