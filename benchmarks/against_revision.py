"""
The ratios of section (b) of ``bench.py`` for this checkout and for an older commit, measured on the same
machine in alternating processes.

    python benchmarks/against_revision.py f00963aa              # 4 rounds of 5 repeats (about 4 minutes)
    python benchmarks/against_revision.py f00963aa --rounds 2   # quicker
    python benchmarks/against_revision.py f00963aa --n-episodes 10   # 200-step trials: mostly per-step costs

The ratio of ``learn()`` to the floor moves with the machine (benchmarks/README.md), so a change of the
loop is judged against the code before it on one machine, not against a number from another session.
The older commit is checked out in a temporary ``git worktree``; each round runs one process of it and one
of this checkout, each timing the floor (``Monitor`` + ``DummyVecEnv`` with random actions) and
``learn(20000)`` of DPG and NDPG on ``ToyMDP-v0`` with and without an evaluation of 10 episodes every
trial, interleaved, best of the repeats. Both run the thesis's settings (an older commit's defaults,
with its ``eval_freq`` arguments where evaluation lived in the algorithm); the final θ's hash shows
that they learn the same thing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Runs in a fresh interpreter, on the sb3_dpg found first on its path; prints one JSON line. Its floor is
#: bench.py's ``time_floor`` written out: bench.py imports the current package's modules, which an older
#: commit may not have.
MEASURE = r"""
import hashlib, json, sys, time
import gymnasium as gym
import numpy as np
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv
import sb3_dpg, sb3_dpg_envs  # noqa: F401
from sb3_dpg.dpg import DPG, NDPG

n_steps, repeats, n_episodes = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
evaluation_in_algorithm = not hasattr(DPG, "thesis_settings")


def floor():
    env = DummyVecEnv([lambda: Monitor(gym.make("ToyMDP-v0"))])
    env.seed(0)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(n_steps, 1, 1)).astype(np.float32)
    env.reset()
    start = time.perf_counter()
    for action in actions:
        env.step(action)
    return time.perf_counter() - start


def learn(cls, evaluate):
    if evaluation_in_algorithm:
        model = cls("ToyMDP-v0", seed=0, n_episodes=n_episodes, eval_freq=1 if evaluate else 0, n_eval_episodes=10)
        callback = None
    else:
        from sb3_dpg.common.callbacks import GreedyEvalCallback

        model = cls("ToyMDP-v0", seed=0, n_episodes=n_episodes, **cls.thesis_settings)
        callback = GreedyEvalCallback(eval_freq=1, n_eval_episodes=10) if evaluate else None
    start = time.perf_counter()
    model.learn(n_steps) if callback is None else model.learn(n_steps, callback=callback)
    return time.perf_counter() - start, model.policy.theta


learn(DPG, True)  # imports and first-call caches
samples = {"floor": []}
for _ in range(repeats):
    samples["floor"].append(floor())
    for name, cls in (("DPG", DPG), ("NDPG", NDPG)):
        for evaluate in (False, True):
            samples.setdefault(f"{name} eval={'every trial' if evaluate else 'off'}", []).append(learn(cls, evaluate)[0])
best_floor = min(samples["floor"])
theta = learn(DPG, False)[1]
print(json.dumps({
    "package": sb3_dpg.__file__,
    "floor_us_per_step": 1e6 * best_floor / n_steps,
    "ratios": {key: min(values) / best_floor for key, values in samples.items() if key != "floor"},
    "dpg_theta_sha256": hashlib.sha256(np.ascontiguousarray(theta, dtype=np.float64).tobytes()).hexdigest()[:16],
}))
"""


def run(path: str | None, n_steps: int, repeats: int, n_episodes: int, cwd: str) -> dict:
    """:return: one measuring process's record, on the package at ``path`` (``None``: this checkout's install)"""
    env = dict(os.environ)
    if path is None:
        env.pop("PYTHONPATH", None)
    else:
        env["PYTHONPATH"] = path
    command = [sys.executable, "-c", MEASURE, str(n_steps), str(repeats), str(n_episodes)]
    out = subprocess.run(command, env=env, cwd=cwd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"the measuring process failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("revision", help="the older commit (anything `git worktree add` takes)")
    parser.add_argument("--rounds", type=int, default=4, help="alternations of the two versions (default 4)")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved repeats per process (default 5)")
    parser.add_argument("--steps", type=int, default=20000, help="env steps per learn() (default 20000)")
    parser.add_argument(
        "--n-episodes",
        type=int,
        default=1,
        help="episodes per trial (default 1, the thesis's); more spread the per-trial costs over more steps",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        worktree, packages = Path(scratch, "worktree"), Path(scratch, "packages")
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(worktree), args.revision], check=True)
        try:
            packages.mkdir()
            (packages / "sb3_dpg").symlink_to(worktree / "sb3_dpg")
            (packages / "sb3_dpg_envs").symlink_to(worktree / "envs")
            records: dict[str, list[dict]] = {args.revision: [], "this checkout": []}
            for round_ in range(1, args.rounds + 1):
                for label, path in ((args.revision, str(packages)), ("this checkout", None)):
                    record = run(path, args.steps, args.repeats, args.n_episodes, cwd=scratch)
                    records[label].append(record)
                    ratios = ", ".join(f"{key} {value:.3f}x" for key, value in record["ratios"].items())
                    print(f"round {round_} {label}: floor {record['floor_us_per_step']:.1f} us/step; {ratios}", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(worktree)], check=False)
    print(f"\nmedian over {args.rounds} rounds (best of {args.repeats} repeats in each), x the floor:")
    keys = list(records["this checkout"][0]["ratios"])
    print("| version | " + " | ".join(keys) + " | DPG θ |")
    print("|---|" + "---:|" * len(keys) + "---|")
    for label, runs in records.items():
        medians = [statistics.median(record["ratios"][key] for record in runs) for key in keys]
        hashes = sorted({record["dpg_theta_sha256"] for record in runs})
        print(f"| {label} | " + " | ".join(f"{value:.2f}" for value in medians) + f" | {', '.join(hashes)} |")


if __name__ == "__main__":
    main()
