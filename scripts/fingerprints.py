"""
Fingerprints of learning runs: SHA-256 of the final θ, of the critic's statistics A and of the
evaluation history, for configurations that exercise every path of the learning loop.

Speed work must not change what is learned. Record the fingerprints with one version of the code and
check them with another (same machine: other BLAS builds may round differently)::

    python scripts/fingerprints.py --write scripts/fingerprints.json   # e.g. on the commit before
    python scripts/fingerprints.py --check scripts/fingerprints.json   # after: prints any difference

A difference prints the relative difference of the final greedy returns too: another machine's rounding
moves them by about 1e-8 or less, a change of what is learned by far more.

``scripts/fingerprints.json`` was written by commit 31e0482 (before the hot-path work of issue 5); the case
"DPG linear features, quadratic baseline" was added when linear features got that default baseline. The
cases run each class on its ``thesis_settings`` (the settings of the thesis's reproduction, which the
figure recipes pin), so they still match after the class defaults became the shared ones.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.env_util import make_vec_env

import sb3_dpg  # noqa: F401  (registers the thesis MDPs)
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.dpg import ANDPG, DPG, NDPG
from sb3_dpg.spg import ANSPG, ASPG, NSPG, SPG


def thesis(algorithm: type, *args: Any, **kwargs: Any) -> Any:
    """:return: the model on its class's thesis settings (step rule, exploration, critic), as the figure recipes pin them"""
    return algorithm(*args, **{**algorithm.thesis_settings, **kwargs})


#: name -> (model factory, env steps[, GreedyEvalCallback keyword arguments])
CASES: dict[str, tuple[Any, ...]] = {
    "NDPG toy": (lambda: thesis(NDPG, "ToyMDP-v0", seed=0), 4000),
    "DPG toy": (lambda: thesis(DPG, "ToyMDP-v0", seed=1), 4000),
    "SPG toy": (lambda: thesis(SPG, "ToyMDP-v0", seed=2), 3000),
    "NSPG toy": (lambda: thesis(NSPG, "ToyMDP-v0", seed=3), 3000),
    "ANDPG toy": (lambda: thesis(ANDPG, "ToyMDP-v0", seed=4), 3000),
    "ASPG toy": (lambda: thesis(ASPG, "ToyMDP-v0", seed=5), 3000),
    "ANSPG toy": (lambda: thesis(ANSPG, "ToyMDP-v0", seed=5), 3000),
    "DPG nesterov": (lambda: thesis(DPG, "ToyMDP-v0", step_rule="nesterov", seed=6), 3000),
    "NDPG momentum": (lambda: thesis(NDPG, "ToyMDP-v0", step_rule="momentum", seed=7), 3000),
    "DPG grid world": (lambda: thesis(DPG, "GridWorldMDP-v0", seed=0), 2000),
    "NDPG cart pole": (lambda: thesis(NDPG, "CartPoleMDP-v0", seed=0), 2000),
    "NDPG 2 envs": (lambda: thesis(NDPG, make_vec_env("ToyMDP-v0", n_envs=2, seed=3), n_episodes=2, seed=0), 2000),
    "NDPG n_steps": (lambda: thesis(NDPG, "ToyMDP-v0", n_steps=15, seed=0), 2000),
    "NDPG 3 envs n_steps": (lambda: thesis(NDPG, make_vec_env("ToyMDP-v0", n_envs=3, seed=3), n_steps=7, seed=0), 2000),
    "SPG value features": (
        lambda: thesis(
            SPG, "ToyMDP-v0", seed=0, policy_kwargs=dict(value_features="rbf", value_features_kwargs=dict(n_centres=7))
        ),
        2000,
    ),
    # Recorded when [φ, 1] was every map's default baseline; linear features now default to a quadratic one.
    "DPG linear features": (
        lambda: thesis(DPG, "ToyMDP-v0", seed=0, policy_kwargs=dict(features="linear", value_features="policy")),
        2000,
    ),
    "DPG linear features, quadratic baseline": (
        lambda: thesis(DPG, "ToyMDP-v0", seed=0, policy_kwargs=dict(features="linear")),
        2000,
    ),
    "DPG pendulum": (lambda: thesis(DPG, "Pendulum-v1", seed=0), 2000, dict(eval_freq=5)),
    "NDPG recursive critic": (lambda: thesis(NDPG, "ToyMDP-v0", seed=0, critic_recursive=True), 2000),
    "SPG off-policy": (lambda: thesis(SPG, "ToyMDP-v0", seed=0, behaviour_std=0.3), 2000),
}


def digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array, dtype=np.float64).tobytes()).hexdigest()[:16]


def fingerprint(name: str) -> dict[str, Any]:
    make, steps, *evaluation = CASES[name]
    model = make()
    # The greedy evaluation every trial (here every 5 on Pendulum), seeded from the model's seed.
    callback = GreedyEvalCallback(**(evaluation[0] if evaluation else {}))
    model.learn(steps, callback=callback)
    returns = np.array([entry["discounted_return"] for entry in callback.history])
    return {
        "theta": digest(model.policy.theta),
        "critic_A": digest(model.policy.critic.A),
        "eval_history": digest(returns),
        "final_return": float(returns[-1]) if len(returns) else None,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", type=Path, help="record the fingerprints to this JSON file")
    mode.add_argument("--check", type=Path, help="compare with the fingerprints in this JSON file")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    prints = {name: fingerprint(name) for name in CASES}
    if args.write:
        args.write.write_text(json.dumps(prints, indent=2) + "\n")
        print(f"wrote {len(prints)} fingerprints to {args.write}")
        return 0
    expected = json.loads(args.check.read_text())
    differ = [name for name in CASES if prints[name] != expected.get(name)]
    for name in differ:
        print(f"DIFFERS {name}: {prints[name]} != {expected.get(name)}{_return_difference(prints[name], expected.get(name))}")
    print(f"{len(CASES) - len(differ)} of {len(CASES)} identical")
    return 1 if differ else 0


def _return_difference(found: dict[str, Any], recorded: dict[str, Any] | None) -> str:
    """
    :return: the relative difference of the final greedy returns, for telling a change of what is learned
        from the rounding of another machine or BLAS build (about 1e-8 or less after these runs)
    """
    if recorded is None or found["final_return"] is None or not recorded.get("final_return"):
        return ""
    difference = abs(found["final_return"] - recorded["final_return"]) / abs(recorded["final_return"])
    return f" (final return off by a relative {difference:.1e})"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
