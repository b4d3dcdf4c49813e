"""
Tuning study of the step rules on the Toy MDP (Islam 2015, §4.5, Fig. 4-7 and 4-12 to 4-14, 4-22).

Not a test: it runs hundreds of short trainings and prints markdown tables. Three studies, each a
grid sweep of :mod:`sb3_dpg.experiments.sweep` (parallel, resumable: an interrupted study picks up
where it stopped) summarised with :mod:`sb3_dpg.experiments.plotting`'s statistics:

- ``momentum``: μ × a × b of classical momentum and Nesterov (``α_t = a/(t + b)``) for DPG and SPG;
- ``adaptive``: the scale ``c`` of Matsubara's ``ε_t = c/√t`` (and the cap ``max_step_norm``) for
  ADPG, ANDPG, ASPG and ANSPG;
- ``figure``: the fourteen configurations of :data:`~sb3_dpg.experiments.configurations.FIGURE_4_22`.

The score of a setting is its final greedy discounted return, averaged over seeds, with its 95%
bootstrap interval; ties (several settings saturate at the same clipped policy) are broken by the
mean return over all evaluations, i.e. the area under the learning curve. Tuning seeds (default
1000, 1001, ...) are kept apart from the seeds of the figures (0, 1, ...) so that the figures do not
reward the selection.

Usage::

    python scripts/tune_step_rules.py momentum --seeds 16 --workers 2
    python scripts/tune_step_rules.py adaptive --seeds 16 --workers 2
    python scripts/tune_step_rules.py adaptive --algorithms ANDPG ANSPG --scales 0.05 --caps 0.1 0.5 2
    python scripts/tune_step_rules.py figure --seeds 25 --workers 2

Each study's runs go to ``--out`` (default ``results/tune-step-rules/<study>``); the same grid can
be run, without the tables, as ``sb3-dpg sweep DPG,SPG ToyMDP-v0 --grid step_rule=momentum,nesterov
--grid step_rule_kwargs.momentum=0.9,0.99,0.995,0.999 ...``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sb3_dpg.experiments.configurations import FIGURE_4_22
from sb3_dpg.experiments.plotting import curve_summary_table
from sb3_dpg.experiments.results import load_results
from sb3_dpg.experiments.runner import RunSpec
from sb3_dpg.experiments.sweep import ProgressPrinter, grid_specs, report_failures, run_file, run_sweep

MOMENTUM_GRID = {
    "step_rule": ["momentum", "nesterov"],
    "step_rule_kwargs.momentum": [0.9, 0.99, 0.995, 0.999],
    "step_rule_kwargs.a": [0.1, 1.0],
    "step_rule_kwargs.b": [10.0, 100.0, 1000.0],
}
ADAPTIVE_SCALES = (1 / 64, 0.05, 1 / 16, 1 / 4, 1.0, 4.0)
ADAPTIVE_ALGORITHMS = ("ADPG", "ANDPG", "ASPG", "ANSPG")


def study_specs(args: argparse.Namespace) -> list[RunSpec]:
    """
    :param args: the command line
    :return: the runs of the study: algorithms × grid × seeds
    """
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    common = {"seeds": seeds, "total_timesteps": args.timesteps}
    if args.study == "momentum":
        return grid_specs(["DPG", "SPG"], args.env, MOMENTUM_GRID, **common)
    if args.study == "adaptive":
        grid = {"step_rule_kwargs.c": list(args.scales), "step_rule_kwargs.max_step_norm": list(args.caps)}
        return grid_specs(list(args.algorithms), args.env, grid, **common)
    return grid_specs(list(FIGURE_4_22), args.env, **common)


def summarise_study(specs: Sequence[RunSpec], out_dir: Path) -> list[dict[str, Any]]:
    """
    :param specs: the study's runs
    :param out_dir: where they ran
    :return: one row per setting, in grid order: ``algorithm``, ``params``, ``seeds``, ``final``
        (mean), ``ci_low``, ``ci_high``, ``auc`` (mean over the curve)
    """
    import pandas as pd

    frames = [load_results(run_file(out_dir, spec.run_id)).assign(config=spec.config) for spec in specs]
    table = curve_summary_table(pd.concat(frames, ignore_index=True))
    spec_of = {spec.config: spec for spec in specs}  # the seeds of a setting share its params
    return [
        {
            "setting": row.group,
            "algorithm": spec_of[row.group].algorithm,
            "params": dict(spec_of[row.group].params),
            "seeds": int(row.n_seeds),
            "final": float(row.mean),
            "ci_low": float(row.ci_low),
            "ci_high": float(row.ci_high),
            "auc": float(row.auc_mean),
        }
        for row in table.itertuples()
    ]


def _score(row: Mapping[str, Any]) -> tuple[float, float]:
    return round(row["final"], 3), row["auc"]


def _interval(row: Mapping[str, Any]) -> str:
    return f"{row['final']:.3f} [{row['ci_low']:.3f}, {row['ci_high']:.3f}]"


def print_tables(study: str, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """
    Print the study's markdown tables and the best setting of each group.

    :param study: ``"momentum"``, ``"adaptive"`` or ``"figure"``
    :param rows: the output of :func:`summarise_study`
    :return: the best setting per group (algorithm, and step rule for momentum)
    """
    if study == "figure":
        print("| configuration | final return (95% CI) | mean over curve |\n|---|---|---|")
        for row in rows:
            print(f"| {row['setting']} | {_interval(row)} | {row['auc']:.3f} |")
        return {}
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for row in rows:
        name = f"{row['algorithm']} {row['params']['step_rule']}" if study == "momentum" else row["algorithm"]
        groups.setdefault(name, []).append(row)
    best = {}
    for name, members in groups.items():
        print(f"### {name}\n")
        print("| step rule settings | final return (95% CI) | mean over curve |\n|---|---|---|")
        for row in members:
            settings = ", ".join(f"{key}={value:g}" for key, value in row["params"]["step_rule_kwargs"].items())
            print(f"| {settings} | {_interval(row)} | {row['auc']:.3f} |")
        winner = max(members, key=_score)
        best[name] = {**winner["params"]["step_rule_kwargs"], "final": round(winner["final"], 3)}
        print(f"\nbest: {best[name]}\n")
    return best


def main(argv: Sequence[str] | None = None) -> int:
    """
    :param argv: command-line arguments (default ``sys.argv[1:]``)
    :return: the exit status: 1 if runs failed
    """
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study", choices=("momentum", "adaptive", "figure"))
    parser.add_argument("--env", default="ToyMDP-v0")
    parser.add_argument("--timesteps", type=int, default=None, help="steps per run (default: the thesis budget, Toy 4000)")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per setting (default 16; 25 for figure)")
    parser.add_argument("--first-seed", type=int, default=None, help="default 1000 for tuning, 0 for figure")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=None, help="results directory (default results/tune-step-rules/STUDY)")
    parser.add_argument("--output", default=None, help="write the table and the best settings to this JSON file")
    parser.add_argument("--algorithms", nargs="+", default=list(ADAPTIVE_ALGORITHMS), help="adaptive study only")
    parser.add_argument("--scales", nargs="+", type=float, default=list(ADAPTIVE_SCALES), help="adaptive study: c")
    parser.add_argument("--caps", nargs="+", type=float, default=[0.5], help="adaptive study: max_step_norm")
    args = parser.parse_args(argv)
    if args.seeds is None:
        args.seeds = 25 if args.study == "figure" else 16
    if args.first_seed is None:
        args.first_seed = 0 if args.study == "figure" else 1000
    out_dir = Path(args.out or Path("results") / "tune-step-rules" / args.study)
    specs = study_specs(args)
    print(f"{args.study}: {len(specs)} runs on {args.env} → {out_dir}", flush=True)
    sweep = run_sweep(specs, out_dir, n_workers=args.workers, on_outcome=ProgressPrinter(every_run=False))
    if report_failures(sweep):
        return 1
    rows = summarise_study(specs, out_dir)
    best = print_tables(args.study, rows)
    if args.output is not None:
        Path(args.output).write_text(json.dumps({"best": best, "table": rows}, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
