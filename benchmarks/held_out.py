"""
The shared defaults on tasks outside the control benchmark: NDPG, SPG and NSPG on MuJoCo tasks that are
in neither the control benchmark nor any issue, against sb3-contrib's ARS with rl-zoo's settings.

    python benchmarks/held_out.py [--seeds 5] [--workers 2] [--budget 50000]

No learning-rule default of sb3-dpg was chosen on these tasks. One feature default was: the quadratic
baseline of linear features (``LinearFeatures.default_baseline``) was chosen on Reacher,
InvertedDoublePendulum, HalfCheetah and Hopper (this study's first four tasks, where NDPG with the linear
baseline ended below its untrained policy on HalfCheetah and Hopper) and on Walker2d and Pusher, which
it then added; so for the baseline these tasks are no longer held out, and the ``NDPG linear baseline``
rows show what the choice changed. The critic's value of a terminal state under reward centring was a
fix of a derivation, not a choice among settings, but it was measured on this study's three tasks that
terminate (InvertedDoublePendulum, Hopper, Walker2d; with InvertedPendulum and MountainCar) before it was
committed. SPG's and NSPG's σ_π following the exploration was compared on these six tasks with the
on-policy fixed σ_π it replaced before it became their default (the ``… σ_π=0.5`` rows). The SPG
family's two later critic fixes (its score fitted in DPG's units; its samples unweighted) and the trust
region's mean of the iterates were chosen on the control benchmark's tasks and committed before this
study measured them. The feature map
is the one the benchmark gives Swimmer: linear features of the raw observation, with their default
baseline.

Each run is one of ``control.py``'s: the same evaluation (20 deterministic episodes on separately seeded
envs at the end, the untrained policy and the half-way one on 5 episodes), the same timing and the
same result files, under ``benchmarks/held_out_results/``; a run whose file exists is not rerun.

- ``NDPG``: the class's defaults.
- ``NDPG linear baseline``: the defaults with the linear baseline ``[s, 1]`` (``value_features="policy"``),
  the default before the quadratic one.
- ``NDPG instruments=noise``: the critic's action features instrumented by the behaviour noise
  (``critic_instruments="noise"``, an option).
- ``NDPG σ=0.4``: the defaults but a fixed white behaviour σ of 0.4 half-widths (the best fixed σ on
  Swimmer-v5 with the linear baseline).
- ``SPG``, ``NSPG``: the classes' defaults (DPG's exploration, σ_π following its σ).
- ``SPG σ_π=0.5``, ``NSPG σ_π=0.5``: on-policy from a fixed σ_π = 0.5 (``behaviour_std=None``), their
  default before.
- ``ARS``: rl-zoo's entry for the env (or for another version of it), else rl-zoo's ``default``,
  as in ``control.py``. SAC and TD3 are left out: at these budgets one run costs them minutes per task.

It prints a table and writes it to ``benchmarks/held_out_results/SUMMARY.md``. About 25 minutes on 2
cores at the default 5 seeds and 50k steps (the committed run: 21.8 minutes for its 240 sb3-dpg runs, ARS's
30 runs stored from before); needs the ``bench`` extra.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import stable_baselines3

sys.path.insert(0, str(Path(__file__).resolve().parent))
import control  # the benchmark's runs, evaluation and peers' settings

#: The tasks: in no issue and not in ``control.TASKS``; no learning-rule setting of sb3-dpg was chosen on them
#: (the baseline of linear features was: see the module's docstring).
TASKS = ("Reacher-v5", "InvertedDoublePendulum-v5", "HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Pusher-v5")
#: sb3-dpg's variants: the run's name (its class, then a label) and its settings beyond the features.
VARIANTS: dict[str, dict[str, Any]] = {
    "NDPG": {},
    "NDPG linear baseline": {"policy_kwargs": control.LINEAR_BASELINE},
    "NDPG instruments=noise": {"critic_instruments": "noise"},
    "NDPG σ=0.4": {"behaviour_std": 0.4},
    "SPG": {},
    "SPG σ_π=0.5": control.SPG_ON_POLICY,
    "NSPG": {},
    "NSPG σ_π=0.5": control.SPG_ON_POLICY,
}
RESULTS = Path(__file__).resolve().parent / "held_out_results"


def plan(seeds: int, budget: int) -> list[control.RunSpec]:
    """:return: every run, seed by seed"""
    sb3_dpg_digest = control.sb3_dpg_source_digest()
    peer_digest = f"stable-baselines3 {stable_baselines3.__version__}"
    specs = []
    for seed in range(seeds):
        for env_id in TASKS:
            runs = [
                (name, {"policy_kwargs": control.LINEAR, **settings}, "sb3-dpg defaults, linear features", sb3_dpg_digest)
                for name, settings in VARIANTS.items()
            ]
            runs.append(("ARS", *control.zoo_entry("ars", env_id), peer_digest))
            for algo, hyperparameters, source, digest in runs:
                specs.append(
                    control.RunSpec(
                        task=env_id,
                        algo=algo,
                        seed=seed,
                        budget=budget,
                        eval_every=budget // 2,  # the untrained policy, half-way and the end
                        curve_episodes=5,
                        final_episodes=control.FINAL_EPISODES,
                        hyperparameters=hyperparameters,
                        hyperparameter_source=source,
                        library_digest=digest,
                    )
                )
    return specs


def table(records: list[dict[str, Any]]) -> str:
    """:return: a markdown table: per task and algorithm, the untrained and the final return, and the times"""
    lines = [
        "| task | algorithm | seeds | untrained return | final return (95 % CI) | min over seeds | steps | wall s | CPU s |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in control.summarise(records):
        group = [record for record in records if (record["task"], record["algo"]) == (row["task"], row["algo"])]
        untrained = np.mean([record["curve"][0]["return_mean"] for record in group])
        worst = min(record["final_return_mean"] for record in group)
        steps = np.mean([record["timesteps"] for record in group])
        lines.append(
            f"| {row['task']} | {row['algo']} | {row['seeds']} | {untrained:.1f} | "
            f"{row['final_return_mean']:.1f} ± {row['final_return_ci95']:.1f} | {worst:.1f} | {steps:,.0f} | "
            f"{row['wall_s_mean']:.1f} | {row['cpu_s_mean']:.1f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--budget", type=int, default=50_000, help="env steps of every run")
    parser.add_argument("--report-only", action="store_true", help="run nothing; write the table of the stored runs")
    args = parser.parse_args()
    start = time.perf_counter()
    specs = plan(args.seeds, args.budget)
    if args.report_only:
        records, failed = control.stored_records(specs, RESULTS)[0], 0
    else:
        records, _, failed = control.execute(specs, RESULTS, args.workers)
    text = table(records)
    machine = control.machine()
    ars = [record for record in records if record["algo"] == "ARS"]
    ars_sources = sorted({f"{record['task']}: {record['hyperparameter_source']}" for record in ars})
    header = (
        f"Generated by `python benchmarks/held_out.py --seeds {args.seeds} --budget {args.budget}"
        f"{' --report-only' if args.report_only else ''}` on "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} ({machine['cpu']}, {machine['cores']} cores); "
        f"{len(records)} runs, {failed} failed, {(time.perf_counter() - start) / 60:.1f} min for this invocation. "
        f"Each run: {args.budget} env steps; returns are undiscounted, of the deterministic policy, "
        f"{control.FINAL_EPISODES} episodes; the untrained return is the learning curve's first point "
        "(5 episodes); steps: the env steps each run took, mean over seeds (ARS updates in whole rounds of "
        "2 · n_delta episodes and can take more than the budget). ARS's settings: " + "; ".join(ars_sources) + ". "
        "Not fully held out: the quadratic baseline of linear features, NDPG's default, was chosen on these six "
        "tasks, the terminal-state value of the critic was measured on the three that terminate before it was "
        "committed, and SPG's and NSPG's σ_π following the exploration was compared on them with the fixed σ_π "
        "it replaced before it became their default (`benchmarks/held_out.py`'s docstring); no other setting was "
        "chosen on them (the SPG family's critic in DPG's units and its unweighted samples, and the trust region's "
        "mean of the iterates, were committed before this study measured them)."
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "SUMMARY.md").write_text(f"# sb3-dpg on tasks outside the control benchmark\n\n{header}\n\n{text}\n")
    print(text)
    if failed:
        sys.exit(1)


if __name__ == "__main__":
    main()
