"""
The ``sb3-dpg`` command line: ``train``, ``sweep``, ``plot`` and ``reproduce``.

Example (the README's quickstart)::

    sb3-dpg train NDPG ToyMDP-v0 --seeds 5 --out results/quickstart
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sb3_dpg.experiments.results import FAILURES_DIR
from sb3_dpg.experiments.runner import THESIS_TRIALS, canonical_name, merge_params
from sb3_dpg.experiments.sweep import RunOutcome, SweepResult, grid_specs, run_sweep, set_dotted

LEARNING_CURVE_PNG = "learning_curve.png"
SUMMARY_CSV = "summary.csv"

# rl-zoo hyperparameter keys that are not constructor arguments.
_ZOO_TIMESTEPS, _ZOO_N_ENVS, _ZOO_ENV_KWARGS, _ZOO_POLICY = "n_timesteps", "n_envs", "env_kwargs", "policy"


def parse_value(text: str) -> Any:
    """
    :param text: a Python literal (``0.3``, ``"{'a': 2}"``, ``True``, ``None``) or a bare word
    :return: the literal's value, or the text itself (so ``step_rule=adaptive`` needs no quotes)
    """
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def parse_assignment(text: str) -> tuple[str, str]:
    """:return: ``(key, value text)`` of ``"key=value"``"""
    key, separator, value = text.partition("=")
    if not separator or not key.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    return key.strip(), value.strip()


def parse_grid_values(text: str) -> list[Any]:
    """
    :param text: comma-separated values, e.g. ``0,0.05,0.1`` or ``vanilla,natural`` or
        ``"{'a': 1},{'a': 2}"``
    :return: the values
    """
    value = parse_value(text)
    if isinstance(value, tuple):
        return list(value)
    if value is not text:
        return [value]
    return [parse_value(part.strip()) for part in text.split(",") if part.strip()]


def _params(assignments: Sequence[str] | None) -> dict[str, Any]:
    params: dict[str, Any] = {}
    for assignment in assignments or ():
        key, value = parse_assignment(assignment)
        set_dotted(params, key, parse_value(value))
    return params


def load_config(path: str | Path, env_id: str) -> dict[str, Any]:
    """
    Hyperparameters from a YAML file: an rl-zoo style file (``{env_id: {...}}``, the env's
    section is used) or a plain mapping of constructor arguments.

    :param path: the YAML file
    :param env_id: the env whose section to take
    :return: the mapping (``n_timesteps``, ``n_envs``, ``env_kwargs`` and ``policy`` included)
    """
    import yaml

    from sb3_dpg.experiments.zoo import parse_policy_kwargs

    with open(path, encoding="utf-8") as stream:
        data = yaml.safe_load(stream) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path} must hold a mapping, got {type(data).__name__}")
    section = data.get(env_id, data)
    if not isinstance(section, dict):
        raise ValueError(f"The {env_id!r} section of {path} must be a mapping")
    section = dict(section)
    if "policy_kwargs" in section:
        section["policy_kwargs"] = parse_policy_kwargs(section["policy_kwargs"])
    return section


def _slug(text: str) -> str:
    return re.sub(r"[^\w.=-]+", "_", text).strip("_")


def _run_settings(args: argparse.Namespace, parser: argparse.ArgumentParser) -> dict[str, Any]:
    config = load_config(args.config, args.env) if args.config else {}
    config_timesteps = config.pop(_ZOO_TIMESTEPS, None)
    timesteps = args.timesteps or config_timesteps
    n_envs = int(config.pop(_ZOO_N_ENVS, 1))
    env_kwargs = {**dict(config.pop(_ZOO_ENV_KWARGS, None) or {}), **_params(args.env_kwarg)}
    policy = config.pop(_ZOO_POLICY, "LinearPolicy")
    if policy != "LinearPolicy":
        config["policy"] = policy
    params = merge_params(config, _params(args.param))
    if timesteps is None and args.env not in THESIS_TRIALS:
        parser.error(f"--timesteps is required for {args.env} (thesis budgets exist for {', '.join(THESIS_TRIALS)})")
    return {
        "total_timesteps": None if timesteps is None else int(float(timesteps)),
        "params": params,
        "env_kwargs": env_kwargs,
        "n_envs": n_envs,
    }


def _algorithms(text: str, parser: argparse.ArgumentParser) -> list[str]:
    names = [text] if text.strip() in _all_names() else [part.strip() for part in text.split(",")]
    try:
        return [canonical_name(name) for name in names if name]
    except ValueError as error:
        parser.error(str(error))


def _all_names() -> list[str]:
    from sb3_dpg import ALGORITHMS
    from sb3_dpg.experiments.configurations import FIGURE_4_22

    return list(dict.fromkeys([*ALGORITHMS, *FIGURE_4_22]))


def _print_outcome(outcome: RunOutcome, done: int, total: int) -> None:
    spec = outcome.spec
    where = f"[{done}/{total}] {spec.config} seed={spec.seed} ({spec.run_id})"
    if outcome.status == "completed":
        final = outcome.final_return
        final_text = "no evaluations" if final is None else f"final return {final:.3f}"
        print(f"{where}: {final_text} in {outcome.duration:.1f} s", flush=True)
    else:
        last_line = (outcome.error or "").strip().splitlines()[-1:] or ["unknown error"]
        print(f"{where}: FAILED: {last_line[0]}", flush=True)


def _report(result: SweepResult, args: argparse.Namespace) -> int:
    if result.skipped:
        print(f"{len(result.skipped)} finished run(s) skipped (resumed); --force reruns them")
    if result.not_retried:
        print(f"{len(result.not_retried)} failed run(s) left alone; --retry-failed reruns them")
    if result.results_path.is_file():
        _plot_and_summarise(result.results_path, result.out_dir / LEARNING_CURVE_PNG, args)
    failures = result.failed + result.not_retried
    if failures:
        print(f"{len(failures)} run(s) failed; tracebacks in {result.out_dir / FAILURES_DIR}", file=sys.stderr)
        return 1
    return 0


def _plot_and_summarise(results_path: Path, png_path: Path, args: argparse.Namespace) -> None:
    from sb3_dpg.experiments.plotting import default_reference_levels, format_summary, plot_learning_curves, summary_table
    from sb3_dpg.experiments.results import load_results

    results = load_results(results_path)
    group_by = getattr(args, "group_by", None) or "config"
    references = {} if getattr(args, "no_reference", False) else default_reference_levels(results)
    references.update({key: float(value) for key, value in map(parse_assignment, getattr(args, "reference", None) or ())})
    plot_learning_curves(results, group_by=group_by, reference_levels=references, out_path=png_path)
    table = summary_table(results, group_by=group_by)
    table.to_csv(png_path.with_name(SUMMARY_CSV), index=False)
    print(f"Final greedy discounted return (mean and 95% bootstrap CI over seeds), from {results_path}:")
    print(format_summary(table))
    for label, value in references.items():
        print(f"  reference: {label} = {value:g}")
    print(f"Learning curve: {png_path}")


def _train(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    algorithms = _algorithms(args.algo, parser)
    settings = _run_settings(args, parser)
    out = Path(args.out or Path("results") / _slug(f"{'+'.join(algorithms)}-{args.env}"))
    try:
        specs = grid_specs(algorithms, args.env, seeds=args.seeds, **settings)
    except (ValueError, TypeError) as error:
        parser.error(str(error))
    print(f"Training {', '.join(algorithms)} on {args.env}: {args.seeds} seed(s) × {specs[0].total_timesteps} steps → {out}")
    result = run_sweep(
        specs,
        out,
        n_workers=args.workers,
        resume=not args.force,
        retry_failed=args.retry_failed,
        save_models=not args.no_save,
        save_monitor=not args.no_save,
        progress_bar=args.progress_bar,
        on_outcome=_print_outcome,
    )
    return _report(result, args)


def _sweep(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    algorithms = _algorithms(args.algo, parser)
    settings = _run_settings(args, parser)
    grid: dict[str, list[Any]] = {}
    for assignment in args.grid or ():
        key, values = parse_assignment(assignment)
        grid[key] = parse_grid_values(values)
    name = args.name or _slug("-".join([*algorithms, args.env, *grid]))
    out = Path(args.out or Path("results") / name)
    try:
        specs = grid_specs(algorithms, args.env, grid=grid, seeds=args.seeds, **settings)
    except (ValueError, TypeError) as error:
        parser.error(str(error))
    points = len(specs) // args.seeds
    print(f"Sweep {name}: {points} configuration(s) × {args.seeds} seed(s) = {len(specs)} run(s) → {out}")
    result = run_sweep(
        specs,
        out,
        n_workers=args.workers,
        backend=args.backend,
        scheduler=args.scheduler,
        resume=not args.force,
        retry_failed=args.retry_failed,
        save_models=args.save_models,
        save_monitor=args.monitor,
        progress_bar=args.progress_bar,
        on_outcome=_print_outcome,
    )
    return _report(result, args)


def _plot(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    source = Path(args.results)
    if not source.exists():
        parser.error(f"{source} does not exist")
    png = Path(args.out) if args.out else (source / LEARNING_CURVE_PNG if source.is_dir() else source.with_suffix(".png"))
    try:
        _plot_and_summarise(source, png, args)
    except (ValueError, FileNotFoundError) as error:
        parser.error(str(error))
    return 0


def _reproduce(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sb3_dpg.experiments import figures

    if args.figure != "all":
        try:
            figures.get_recipe(args.figure)
        except ValueError as error:
            parser.error(str(error))
    out = Path(args.out or Path("results") / _slug(f"figure-{args.figure}"))
    outcome = figures.reproduce(args.figure, out, seeds=args.seeds, workers=args.workers, quick=args.quick, force=args.force)
    return outcome if isinstance(outcome, int) else 0


def _add_run_arguments(parser: argparse.ArgumentParser, default_seeds: int) -> None:
    from sb3_dpg import ALGORITHMS

    labels = ", ".join(name for name in _all_names() if name not in ALGORITHMS)
    parser.add_argument(
        "algo",
        metavar="ALGO",
        help=f"an algorithm ({', '.join(ALGORITHMS)}) or a Figure 4-22 label ({labels}); comma-separated for several",
    )
    parser.add_argument("env", metavar="ENV", help="Gymnasium env id, e.g. ToyMDP-v0, GridWorldMDP-v0, CartPoleMDP-v0")
    parser.add_argument(
        "--seeds", type=int, default=default_seeds, metavar="N", help=f"seeds 0 … N-1 (default {default_seeds})"
    )
    budgets = ", ".join(f"{env} {trials} trials" for env, trials in THESIS_TRIALS.items())
    parser.add_argument(
        "--timesteps", type=float, metavar="T", help=f"environment steps per run; default the thesis budget ({budgets})"
    )
    parser.add_argument("--config", metavar="YML", help="hyperparameter YAML (rl-zoo style {ENV: {...}} or a plain mapping)")
    parser.add_argument(
        "--param",
        action="append",
        metavar="KEY=VALUE",
        help="constructor argument, a Python literal (repeatable): behaviour_std=0.3, step_rule_kwargs.b=50, "
        "step_rule_kwargs=\"{'a': 2, 'b': 50}\"",
    )
    parser.add_argument("--env-kwarg", action="append", metavar="KEY=VALUE", help="gym.make keyword argument (repeatable)")
    parser.add_argument("--out", metavar="DIR", help="results directory (default results/<name>)")
    parser.add_argument("--workers", type=int, metavar="K", help="parallel worker processes (default: all cores)")
    parser.add_argument("--progress-bar", action="store_true", help="show each run's progress bar")
    parser.add_argument("--force", action="store_true", help="rerun finished runs instead of resuming")
    parser.add_argument("--retry-failed", action="store_true", help="rerun only the runs that failed before")
    _add_reference_arguments(parser)


def _add_reference_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--reference", action="append", metavar="LABEL=VALUE", help="extra horizontal reference line (repeatable)"
    )
    parser.add_argument(
        "--no-reference",
        action="store_true",
        help="omit the env's default reference levels (Toy MDP: start, −3 blob, optimum)",
    )


def build_parser() -> argparse.ArgumentParser:
    """:return: the ``sb3-dpg`` argument parser"""
    parser = argparse.ArgumentParser(
        prog="sb3-dpg", description="Train, sweep and plot linear DPG/SPG (Islam 2015) on Gymnasium envs."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    train = commands.add_parser(
        "train",
        help="train seeds of one configuration; save models, Monitor files, runs CSV and learning curve",
        description="Train ALGO on ENV for each seed, save models (DIR/models), Monitor files (DIR/monitor), the "
        "learning curves (DIR/results.csv, DIR/learning_curve.png) and print the final greedy return with its CI.",
    )
    _add_run_arguments(train, default_seeds=5)
    train.add_argument("--no-save", action="store_true", help="do not save models and Monitor files")
    train.set_defaults(handler=_train, subparser=train)

    sweep = commands.add_parser(
        "sweep",
        help="grid sweep × seeds, parallel and resumable",
        description="Run every grid point × seed (resumable: finished runs are skipped; a failing run is recorded "
        "under DIR/failures and the others go on), then write DIR/results.csv, DIR/learning_curve.png and the summary.",
    )
    _add_run_arguments(sweep, default_seeds=5)
    sweep.add_argument(
        "--grid",
        action="append",
        metavar="KEY=V1,V2,...",
        help="values to sweep (repeatable; the product is run): behaviour_std=0,0.1,0.2 step_rule_kwargs.b=10,50,100",
    )
    sweep.add_argument("--name", help="sweep name (default from ALGO, ENV and the grid keys); DIR defaults to results/NAME")
    sweep.add_argument("--backend", choices=("local", "dask"), default="local", help="local process pool or dask.distributed")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="dask scheduler address (default: a local cluster)")
    sweep.add_argument("--save-models", action="store_true", help="save each model under DIR/models")
    sweep.add_argument("--monitor", action="store_true", help="write each run's Monitor CSV under DIR/monitor")
    sweep.set_defaults(handler=_sweep, subparser=sweep)

    plot = commands.add_parser(
        "plot",
        help="plot learning curves (mean ± 95%% bootstrap CI) and print the summary",
        description="Plot mean ± 95% bootstrap CI learning curves of a results directory or CSV and print the "
        "final-return summary (also written as summary.csv next to the PNG).",
    )
    plot.add_argument("results", metavar="RESULTS_DIR_OR_CSV", help="a results directory or a tidy CSV")
    plot.add_argument("--out", metavar="PNG", help="the PNG (default DIR/learning_curve.png or CSV with .png)")
    plot.add_argument(
        "--group-by", metavar="COLUMN", default="config", help="column whose values are the curves (default config)"
    )
    _add_reference_arguments(plot)
    plot.set_defaults(handler=_plot, subparser=plot)

    reproduce = commands.add_parser(
        "reproduce",
        help="reproduce a thesis figure (sb3_dpg.experiments.figures)",
        description="Reproduce a figure of the thesis with sb3_dpg.experiments.figures.reproduce.",
    )
    reproduce.add_argument("figure", metavar="FIGURE", help="the figure, e.g. 4-5 or 4-22")
    reproduce.add_argument("--out", metavar="DIR", help="output directory (default results/figure-FIGURE)")
    reproduce.add_argument("--seeds", type=int, metavar="N", help="seeds (default: the thesis's)")
    reproduce.add_argument("--workers", type=int, metavar="K", help="parallel worker processes (default: all cores)")
    reproduce.add_argument("--quick", action="store_true", help="a small budget, for a smoke test")
    reproduce.add_argument("--force", action="store_true", help="rerun finished runs instead of resuming")
    reproduce.set_defaults(handler=_reproduce, subparser=reproduce)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """
    Entry point of the ``sb3-dpg`` console script.

    :param argv: the arguments (default ``sys.argv[1:]``)
    :return: the exit status (0 success, 1 some runs failed, 2 usage error)
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    subparser = args.subparser
    if getattr(args, "seeds", None) is not None and args.seeds < 1:
        subparser.error("--seeds must be >= 1")
    if getattr(args, "workers", None) is not None and args.workers < 1:
        subparser.error("--workers must be >= 1")
    return int(args.handler(args, subparser))


if __name__ == "__main__":
    sys.exit(main())
