"""
Tuning study of the step rules on the Toy MDP (Islam 2015, §4.5, Fig. 4-7 and 4-12 to 4-14, 4-22).

Not a test: it runs hundreds of short trainings and prints markdown tables. Three studies:

- ``momentum``: μ × a × b of classical momentum and Nesterov (``α_t = a/(t + b)``) for DPG and SPG;
- ``adaptive``: the scale ``c`` of Matsubara's ``ε_t = c/√t`` (and the cap ``max_step_norm``) for
  ADPG, ANDPG, ASPG and ANSPG;
- ``figure``: the fourteen configurations of :data:`~sb3_dpg.experiments.configurations.FIGURE_4_22`.

The score of a run is the final greedy discounted return, ``model.eval_history[-1]["discounted_return"]``;
ties (several settings saturate at the same clipped policy) are broken by the mean return over all
evaluations, i.e. the area under the learning curve. Tuning seeds (default 1000, 1001, ...) are kept
apart from the seeds of the figure table (0, 1, ...) so that the table does not reward the selection.

Usage::

    python scripts/tune_step_rules.py momentum --seeds 16 --workers 2
    python scripts/tune_step_rules.py adaptive --seeds 16 --workers 2
    python scripts/tune_step_rules.py adaptive --algorithms ANDPG ANSPG --scales 0.05 --caps 0.1 0.5 2
    python scripts/tune_step_rules.py figure --seeds 25 --workers 2
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

MOMENTA = (0.9, 0.99, 0.995, 0.999)
NUMERATORS = (0.1, 1.0)
OFFSETS = (10.0, 100.0, 1000.0)
ADAPTIVE_SCALES = (1 / 64, 0.05, 1 / 16, 1 / 4, 1.0, 4.0)
ADAPTIVE_ALGORITHMS = ("ADPG", "ANDPG", "ASPG", "ANSPG")


@dataclass(frozen=True)
class Job:
    """
    One training run.

    :param key: the row of the table the run belongs to
    :param algorithm: a name of :data:`sb3_dpg.ALGORITHMS`, or ``None`` to build ``label`` of FIGURE_4_22
    :param kwargs: constructor arguments
    :param seed: the run's seed
    :param env_id: environment id
    :param total_timesteps: training budget in environment steps
    """

    key: tuple[Any, ...]
    algorithm: str | None
    kwargs: dict[str, Any]
    seed: int
    env_id: str
    total_timesteps: int


def run_job(job: Job) -> tuple[tuple[Any, ...], int, float, float, int]:
    """
    :param job: the run
    :return: its key, seed, final greedy return, mean return over the curve and guard events
    """
    # Imported here so that worker processes register the envs themselves.
    from sb3_dpg import ALGORITHMS
    from sb3_dpg.experiments.configurations import make_model

    if job.algorithm is None:
        model = make_model(job.key[0], job.env_id, seed=job.seed, **job.kwargs)
    else:
        model = ALGORITHMS[job.algorithm](job.env_id, seed=job.seed, **job.kwargs)
    model.learn(job.total_timesteps)
    returns = np.array([entry["discounted_return"] for entry in model.eval_history])
    return job.key, job.seed, float(returns[-1]), float(returns.mean()), int(model.step_rule.guard_events)


def run_all(jobs: Sequence[Job], workers: int) -> dict[tuple[Any, ...], dict[str, np.ndarray]]:
    """
    :param jobs: the runs
    :param workers: worker processes (1 runs in this process)
    :return: per key, the arrays ``final``, ``auc`` and ``guard`` ordered by seed
    """
    started = time.time()
    if workers > 1:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            results = pool.map(run_job, jobs, chunksize=4)
    else:
        results = [run_job(job) for job in jobs]
    print(f"{len(jobs)} runs in {time.time() - started:.0f} s\n")
    grouped: dict[tuple[Any, ...], list[tuple[int, float, float, int]]] = {}
    for key, seed, final, auc, guard in results:
        grouped.setdefault(key, []).append((seed, final, auc, guard))
    table = {}
    for key, rows in grouped.items():
        rows.sort()
        table[key] = {
            "final": np.array([row[1] for row in rows]),
            "auc": np.array([row[2] for row in rows]),
            "guard": np.array([row[3] for row in rows]),
        }
    return table


def confidence_interval(values: np.ndarray, level: float = 0.95) -> float:
    """
    :param values: per-seed scores
    :param level: coverage of the Student-t interval
    :return: the half-width of the interval around the mean
    """
    if len(values) < 2:
        return float("nan")
    return float(stats.t.ppf(0.5 + level / 2, len(values) - 1) * values.std(ddof=1) / np.sqrt(len(values)))


def summary(values: np.ndarray) -> str:
    """:return: ``mean ± CI`` of per-seed scores"""
    return f"{values.mean():.3f} ± {confidence_interval(values):.3f}"


def momentum_study(args: argparse.Namespace) -> dict[str, Any]:
    """Sweep μ × a × b for classical momentum and Nesterov, DPG and SPG."""
    jobs = [
        Job(
            (algorithm, rule, momentum, a, b),
            algorithm,
            {"step_rule": rule, "step_rule_kwargs": {"momentum": momentum, "a": a, "b": b}},
            seed,
            args.env,
            args.timesteps,
        )
        for algorithm, rule, momentum, a, b in itertools.product(
            ("DPG", "SPG"), ("momentum", "nesterov"), MOMENTA, NUMERATORS, OFFSETS
        )
        for seed in range(args.first_seed, args.first_seed + args.seeds)
    ]
    table = run_all(jobs, args.workers)
    best = {}
    for algorithm, rule in itertools.product(("DPG", "SPG"), ("momentum", "nesterov")):
        print(f"### {algorithm} {rule}\n")
        print("| μ | a | b | final return (95% CI) | mean over curve |")
        print("|---|---|---|---|---|")
        rows = [(key, value) for key, value in table.items() if key[:2] == (algorithm, rule)]
        for key, value in rows:
            print(f"| {key[2]} | {key[3]:g} | {key[4]:g} | {summary(value['final'])} | {value['auc'].mean():.3f} |")
        key, value = max(rows, key=lambda row: (round(row[1]["final"].mean(), 3), row[1]["auc"].mean()))
        best[f"{algorithm} {rule}"] = {
            "momentum": key[2],
            "a": key[3],
            "b": key[4],
            "final": round(float(value["final"].mean()), 3),
        }
        print(f"\nbest: μ={key[2]}, a={key[3]:g}, b={key[4]:g}: {summary(value['final'])}\n")
    return {"best": best, "table": {" ".join(map(str, key)): value["final"].tolist() for key, value in table.items()}}


def adaptive_study(args: argparse.Namespace) -> dict[str, Any]:
    """Sweep the scale c (and optionally the cap ``max_step_norm``) of the adaptive step."""
    jobs = [
        Job(
            (algorithm, c, cap),
            algorithm,
            {"step_rule_kwargs": {"c": c, "max_step_norm": cap}},
            seed,
            args.env,
            args.timesteps,
        )
        for algorithm, c, cap in itertools.product(args.algorithms, args.scales, args.caps)
        for seed in range(args.first_seed, args.first_seed + args.seeds)
    ]
    table = run_all(jobs, args.workers)
    print("| algorithm | c | max_step_norm | final return (95% CI) | mean over curve | guarded steps per run |")
    print("|---|---|---|---|---|---|")
    for (algorithm, c, cap), value in table.items():
        print(
            f"| {algorithm} | {c:.4g} | {cap:g} | {summary(value['final'])} | {value['auc'].mean():.3f} "
            f"| {value['guard'].mean():.1f} |"
        )
    best = {}
    for algorithm in args.algorithms:
        rows = [(key, value) for key, value in table.items() if key[0] == algorithm]
        key, value = max(rows, key=lambda row: (round(row[1]["final"].mean(), 3), row[1]["auc"].mean()))
        best[algorithm] = {"c": key[1], "max_step_norm": key[2], "final": round(float(value["final"].mean()), 3)}
    print(f"\nbest: {best}\n")
    return {"best": best, "table": {" ".join(map(str, key)): value["final"].tolist() for key, value in table.items()}}


def figure_study(args: argparse.Namespace) -> dict[str, Any]:
    """Train the fourteen configurations of Figure 4-22."""
    from sb3_dpg.experiments.configurations import FIGURE_4_22

    jobs = [
        Job((label,), None, {}, seed, args.env, args.timesteps)
        for label in FIGURE_4_22
        for seed in range(args.first_seed, args.first_seed + args.seeds)
    ]
    table = run_all(jobs, args.workers)
    print(f"{args.env}, {args.seeds} seeds × {args.timesteps} steps; final greedy discounted return\n")
    print("| configuration | mean | 95% CI (t) | 95% CI (bootstrap) | mean over curve |")
    print("|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    for label in FIGURE_4_22:
        final = table[(label,)]["final"]
        resamples = rng.choice(final, size=(10_000, len(final))).mean(axis=1)
        low, high = np.quantile(resamples, [0.025, 0.975])
        print(
            f"| {label} | {final.mean():.3f} | ± {confidence_interval(final):.3f} | [{low:.3f}, {high:.3f}] "
            f"| {table[(label,)]['auc'].mean():.3f} |"
        )
    return {label: table[(label,)]["final"].tolist() for label in FIGURE_4_22}


def main(argv: Sequence[str] | None = None) -> None:
    """
    :param argv: command-line arguments (default ``sys.argv[1:]``)
    """
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study", choices=("momentum", "adaptive", "figure"))
    parser.add_argument("--env", default="ToyMDP-v0")
    parser.add_argument("--timesteps", type=int, default=4000, help="steps per run (4000 = 200 Toy trials)")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per setting (default 16; 25 for figure)")
    parser.add_argument("--first-seed", type=int, default=None, help="default 1000 for tuning, 0 for figure")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--output", default=None, help="write the per-seed scores to this JSON file")
    parser.add_argument("--algorithms", nargs="+", default=list(ADAPTIVE_ALGORITHMS), help="adaptive study only")
    parser.add_argument("--scales", nargs="+", type=float, default=list(ADAPTIVE_SCALES), help="adaptive study: c")
    parser.add_argument("--caps", nargs="+", type=float, default=[0.5], help="adaptive study: max_step_norm")
    args = parser.parse_args(argv)
    if args.seeds is None:
        args.seeds = 25 if args.study == "figure" else 16
    if args.first_seed is None:
        args.first_seed = 0 if args.study == "figure" else 1000
    study = {"momentum": momentum_study, "adaptive": adaptive_study, "figure": figure_study}[args.study]
    result = study(args)
    if args.output is not None:
        with open(args.output, "w") as file:
            json.dump(result, file, indent=1, default=float)


if __name__ == "__main__":
    main()
