"""
The ``sb3-dpg`` command line: ``train``, ``sweep``, ``plot`` and ``reproduce`` run and show
experiments, ``tune`` runs an Optuna study in shared storage (the ``tune`` extra) and ``zoo`` runs
RL Baselines3 Zoo's scripts with the sb3-dpg algorithms registered (the ``zoo`` extra).

Example (the README's quickstart)::

    sb3-dpg train NDPG ToyMDP-v0 --seeds 5 --out results/quickstart

``python -m sb3_dpg.experiments.tuning ...`` is ``sb3-dpg tune ...``, and
``python -m sb3_dpg.experiments.rl_zoo3_plugin ...`` (or ``sb3-dpg-zoo ...``) is ``sb3-dpg zoo ...``.
"""

from __future__ import annotations

import argparse
import ast
import functools
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sb3_dpg.common.planning import PROTOCOLS
from sb3_dpg.experiments.results import SUMMARY_CSV
from sb3_dpg.experiments.runner import EVAL_PARAMS, canonical_name, check_env_id, merge_params, resolve_algorithm
from sb3_dpg.experiments.sweep import ProgressPrinter, SweepResult, grid_specs, report_failures, run_sweep, set_dotted

LEARNING_CURVE_PNG = "learning_curve.png"

# A bare (unquoted) value that is not a Python literal must be a word, such as adaptive or natural.
_WORD = re.compile(r"[A-Za-z_][\w.-]*")

#: The rl_zoo3 scripts ``sb3-dpg zoo`` runs (``rl_zoo3.cli``'s).
ZOO_SCRIPTS = ("train", "enjoy", "plot_train", "all_plots", "plot_from_file")


def parse_value(text: str) -> Any:
    """
    :param text: a Python literal (``0.3``, ``"{'a': 2}"``, ``True``, ``None``) or a bare word
    :return: the literal's value, or the word itself (so ``step_rule=adaptive`` needs no quotes)
    :raises argparse.ArgumentTypeError: for anything else, e.g. the mistyped number ``0..1``
        (quote it, ``"'0..1'"``, to pass the text)
    """
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        if _WORD.fullmatch(text.strip()):
            return text.strip()
        raise argparse.ArgumentTypeError(f"{text!r} is neither a number, a Python literal nor a word") from None


def parse_assignment(text: str) -> tuple[str, str]:
    """:return: ``(key, value text)`` of ``"key=value"``"""
    key, separator, value = text.partition("=")
    if not separator or not key.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    return key.strip(), value.strip()


def parse_reference(text: str) -> tuple[str, float]:
    """:return: ``(label, level)`` of ``"label=value"``, the value a number"""
    label, value = parse_assignment(text)
    try:
        return label, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"the level of --reference {text!r} must be a number") from None


def parse_grid_values(text: str, key: str | None = None) -> list[Any]:
    """
    :param text: comma-separated values, e.g. ``0,0.05,0.1`` or ``vanilla,natural`` or
        ``"{'a': 1},{'a': 2}"``
    :param key: the parameter the values are for: a parameter whose default is a number (see
        :func:`numeric_parameters`) takes only numbers (and ``None``), and the words of :func:`named_values`
    :return: the values
    :raises argparse.ArgumentTypeError: when a value is not a number where one is expected, or the
        values mix numbers and words
    """
    try:
        value = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        values = [parse_value(part.strip()) for part in text.split(",") if part.strip()]
    else:
        values = list(value) if isinstance(value, tuple) else [value]
    if not values:
        raise argparse.ArgumentTypeError(f"no values in {text!r}")
    numbers = [_is_number(value) for value in values]
    named = named_values(key)
    words = [value for value in values if isinstance(value, str) and value not in named]
    expects_number = key is not None and key in numeric_parameters()
    if words and (expects_number or any(numbers)):
        what = key or "a grid of numbers"
        names = f" or one of {sorted(named)}" if named else ""
        raise argparse.ArgumentTypeError(f"{words[0]!r} is not a number{names}, as {what} needs (values {text!r})")
    return values


def named_values(key: str | None) -> frozenset[str]:
    """:return: the words a numeric parameter also takes: the exploration rules' names for ``behaviour_std``"""
    if key == "behaviour_std":
        from sb3_dpg.common.exploration import EXPLORATION_RULES

        return frozenset(EXPLORATION_RULES)
    return frozenset()


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@functools.cache
def numeric_parameters() -> frozenset[str]:
    """
    :return: the constructor arguments of the algorithms, and (as ``step_rule_kwargs.<name>``) of
        the step rules and schedules, whose default is a number: a word given for one of them is a
        typing error, reported when the command line is parsed rather than when the runs fail
    """
    from sb3_dpg import ALGORITHMS
    from sb3_dpg.common import step_rules
    from sb3_dpg.common.base_class import LinearPolicyGradient, init_parameters

    def numeric(klass: type, top: type | None = None) -> set[str]:
        return {parameter.name for parameter in init_parameters(klass, top) if _is_number(parameter.default)}

    names = set().union(*(numeric(cls, LinearPolicyGradient) for cls in ALGORITHMS.values()))
    rule_classes = [
        value
        for value in vars(step_rules).values()
        if isinstance(value, type) and issubclass(value, (step_rules.StepRule, step_rules.StepSchedule))
    ]
    names |= {f"step_rule_kwargs.{name}" for klass in rule_classes for name in numeric(klass)}
    return frozenset(names)


def _params(assignments: Sequence[str] | None, parser: argparse.ArgumentParser) -> dict[str, Any]:
    params: dict[str, Any] = {}
    for assignment in assignments or ():
        try:
            key, text = parse_assignment(assignment)
            values = parse_grid_values(text, key) if key in numeric_parameters() else [parse_value(text)]
            if len(values) != 1:
                raise argparse.ArgumentTypeError(f"{key} takes one value, got {text!r} (sweep it with --grid)")
            set_dotted(params, key, values[0])
        except (argparse.ArgumentTypeError, ValueError) as error:
            parser.error(f"{assignment!r}: {error}")
    return params


def _slug(text: str) -> str:
    return re.sub(r"[^\w.=-]+", "_", text).strip("_")


def _run_settings(args: argparse.Namespace, parser: argparse.ArgumentParser, algorithms: Sequence[str]) -> dict[str, Any]:
    import yaml

    from sb3_dpg.experiments import zoo

    try:
        check_env_id(args.env)
    except ValueError as error:
        parser.error(str(error))
    model_kwargs: dict[str, Any] = {}
    env_kwargs: dict[str, Any] = {}
    n_envs, file_timesteps = 1, None
    if args.config:
        try:
            config = zoo.load_config(resolve_algorithm(algorithms[0])[0], args.env, path=args.config)
        except (OSError, KeyError, ValueError, SyntaxError, NameError, yaml.YAMLError) as error:
            # SyntaxError, NameError: a policy_kwargs string that does not evaluate; YAMLError: the file itself.
            parser.error(f"--config {args.config}: {error.args[0] if error.args else error}")
        model_kwargs, env_kwargs = dict(config.model_kwargs), dict(config.env_kwargs)
        n_envs, file_timesteps = config.n_envs, config.n_timesteps
        # A run records its curve with a GreedyEvalCallback: it takes that callback's settings from the file.
        evaluation = config.greedy_eval_kwargs() or {}
        others = [name for name, _ in config.callbacks if name != zoo.GREEDY_EVAL_CALLBACK]
        unknown = sorted(set(evaluation) - set(EVAL_PARAMS))
        if others or unknown:
            parser.error(
                f"--config {args.config}: a run's callback is the greedy evaluation, with {list(EVAL_PARAMS)} from the "
                f"file's GreedyEvalCallback; the file has the callbacks {others} and the settings {unknown}"
            )
        model_kwargs.update(evaluation)
        if model_kwargs.get("policy") == "LinearPolicy":
            del model_kwargs["policy"]  # the default: left out, so the run ids are those of a run without --config
    env_kwargs.update(_params(args.env_kwarg, parser))
    params = merge_params(model_kwargs, _params(args.param, parser))
    timesteps = args.timesteps if args.timesteps is not None else file_timesteps
    if timesteps is not None and not float(timesteps) >= 1:
        parser.error(f"--timesteps must be at least 1, got {timesteps!r}")
    if timesteps is None and args.env not in PROTOCOLS:
        parser.error(f"--timesteps is required for {args.env} (the thesis gives budgets for {', '.join(PROTOCOLS)})")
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


def _report(result: SweepResult, args: argparse.Namespace) -> int:
    if result.skipped:
        print(f"{len(result.skipped)} finished run(s) skipped (resumed); --force reruns them")
    if result.not_retried:
        print(f"{len(result.not_retried)} failed run(s) left alone; --retry-failed reruns them")
    if result.not_started:
        print(f"{len(result.not_started)} run(s) never started, left alone by --retry-failed; run without it to start them")
    if result.results_path.is_file():
        _plot_and_summarise(result.results_path, result.out_dir / LEARNING_CURVE_PNG, args)
    return 1 if report_failures(result) else 0


def _plot_and_summarise(results_path: Path, png_path: Path, args: argparse.Namespace) -> None:
    from sb3_dpg.experiments.plotting import default_reference_levels, format_summary, plot_learning_curves, summary_table
    from sb3_dpg.experiments.results import load_results

    results = load_results(results_path)
    group_by = getattr(args, "group_by", None) or "config"
    references = {} if getattr(args, "no_reference", False) else default_reference_levels(results)
    references.update(dict(getattr(args, "reference", None) or ()))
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
    settings = _run_settings(args, parser, algorithms)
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
        on_outcome=ProgressPrinter(),
    )
    return _report(result, args)


def _sweep(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    algorithms = _algorithms(args.algo, parser)
    grid: dict[str, list[Any]] = {}
    for assignment in args.grid or ():
        try:
            key, values = parse_assignment(assignment)
            grid[key] = parse_grid_values(values, key)
        except argparse.ArgumentTypeError as error:
            parser.error(f"--grid {assignment!r}: {error}")
    settings = _run_settings(args, parser, algorithms)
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
        on_outcome=ProgressPrinter(),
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

    docs = args.write_docs or args.check_docs
    if docs:
        if args.figure is not None:
            parser.error("--write-docs and --check-docs run no figure: give no FIGURE")
        try:
            up_to_date = figures.write_results_docs(docs, check=bool(args.check_docs))
        except (OSError, ValueError) as error:
            parser.error(str(error))
        if up_to_date:
            print(f"{docs}: the recipe prose is up to date")
            return 0
        if args.check_docs:
            print(f"{docs}: the recipe prose differs from sb3_dpg/experiments/figures.py; run --write-docs {docs}")
            return 1
        print(f"{docs}: recipe prose rewritten from sb3_dpg/experiments/figures.py")
        return 0
    if args.figure is None:
        parser.error("the FIGURE to reproduce is required (e.g. 4-22, or all)")
    args.figure = figures.normalise_figure_id(args.figure)
    if args.as_published:
        from sb3_dpg.experiments import as_published

        if args.figure != "all" and args.figure not in as_published.AS_PUBLISHED_FIGURES:
            parser.error(
                f"no as-published recipe for figure {args.figure!r}; choose one of {list(as_published.AS_PUBLISHED_FIGURES)}"
            )
        if args.quick or args.force:
            parser.error(
                "--quick and --force do not apply to --as-published: its runs keep the thesis's budgets and resume; "
                "pass another --out (or delete the folder) to rerun them"
            )
        out = Path(args.out or Path("results") / _slug(f"as-published-{args.figure}"))
        as_published.reproduce_as_published(args.figure, out, seeds=args.seeds, workers=args.workers)
        return 0
    if args.figure != "all":
        try:
            figures.get_recipe(args.figure)
        except ValueError as error:
            parser.error(str(error))
    out = Path(args.out or Path("results") / _slug(f"figure-{args.figure}"))
    outcome = figures.reproduce(args.figure, out, seeds=args.seeds, workers=args.workers, quick=args.quick, force=args.force)
    return 1 if figures.failed_runs(outcome) else 0


def _tune(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        from optuna.trial import TrialState

        from sb3_dpg.experiments import tuning
    except ImportError as error:
        parser.error(f'sb3-dpg tune needs Optuna, the "tune" extra: pip install "sb3-dpg[tune]" ({error})')
    import yaml

    overrides = {}
    for item in args.hyperparams:
        key, separator, value = item.partition(":")
        if not separator:
            parser.error(f"-params: expected KEY:VALUE, got {item!r}")
        overrides[key] = yaml.safe_load(value)  # rl-zoo's syntax: 5, 0.3, null, "{a: 1}"
    try:
        study = tuning.run_study(
            study_name=args.study_name,
            storage=args.storage,
            n_trials=args.n_trials,
            algorithm=args.algo,
            env_id=args.env,
            n_timesteps=args.n_timesteps,
            step_rule=args.step_rule,
            max_total_trials=args.max_total_trials,
            sampler=args.sampler,
            pruner=args.pruner,
            n_startup_trials=args.n_startup_trials,
            seed=args.seed,
            hyperparams_overrides=overrides,
            final_fraction=args.final_fraction,
            worker_id=args.worker_id,
        )
    except (KeyError, ValueError) as error:
        parser.error(str(error.args[0] if error.args else error))
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    failed = study.get_trials(deepcopy=False, states=(TrialState.FAIL,))
    failures = f"; {len(failed)} failed (Optuna's warnings above give the errors)" if failed else ""
    print(f"Study {study.study_name!r}: {len(complete)} complete trials of {len(study.trials)}{failures}")
    if complete:
        print(f"Best score {study.best_value:.4f} with {tuning.convert_params(study.best_params)}")
    return 1 if failed and not complete else 0


def _zoo(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        from sb3_dpg.experiments import rl_zoo3_plugin
    except ImportError as error:
        parser.error(f'sb3-dpg zoo needs rl_zoo3, the "zoo" extra: pip install "sb3-dpg[zoo]" ({error})')
    rl_zoo3_plugin.main([args.script, *args.arguments])
    return 0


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
    budgets = ", ".join(f"{env} {protocol.trials} trials" for env, protocol in PROTOCOLS.items())
    parser.add_argument(
        "--timesteps", type=float, metavar="T", help=f"environment steps per run; default the thesis budget ({budgets})"
    )
    parser.add_argument(
        "--config",
        metavar="YML",
        help="hyperparameter YAML (rl-zoo style {ENV: {...}} or a plain mapping), read by sb3_dpg.experiments.zoo.load_config",
    )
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
        "--reference",
        action="append",
        type=parse_reference,
        metavar="LABEL=VALUE",
        help="extra horizontal reference line (repeatable)",
    )
    parser.add_argument(
        "--no-reference",
        action="store_true",
        help="omit the env's default reference levels (Toy MDP: start, −3 blob, optimum)",
    )


def _add_tune_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--algo", required=True, help="dpg, ndpg, adpg, andpg, spg, nspg, aspg or anspg")
    parser.add_argument("--env", required=True, help="an env id with an entry in the algorithm's zoo file")
    parser.add_argument("--study-name", required=True)
    parser.add_argument("--storage", required=True, help="journal file (*.log) or database URL (sqlite:///tuning.db)")
    parser.add_argument("--n-trials", type=int, default=None, help="trials run by this worker")
    parser.add_argument("--max-total-trials", type=int, default=None, help="trials of the whole study, over all workers")
    parser.add_argument("-n", "--n-timesteps", type=int, default=None, help="budget per trial (default: the zoo entry's)")
    parser.add_argument("--step-rule", default=None, help="step rule to tune (default: the algorithm's own)")
    parser.add_argument("--sampler", default="tpe", choices=["tpe", "random"])
    parser.add_argument("--pruner", default="median", choices=["median", "halving", "none"])
    parser.add_argument("--n-startup-trials", type=int, default=5)
    parser.add_argument("--seed", type=int, default=None, help="seed of this worker (give each worker its own)")
    parser.add_argument("--final-fraction", type=float, default=0.2, help="fraction of the learning curve scored")
    parser.add_argument("--worker-id", default=None, help="recorded on each trial (default host:pid)")
    parser.add_argument(
        "-params", "--hyperparams", nargs="+", default=[], metavar="KEY:VALUE", help="fixed zoo hyperparameters"
    )


def build_parser() -> argparse.ArgumentParser:
    """:return: the ``sb3-dpg`` argument parser"""
    parser = argparse.ArgumentParser(
        prog="sb3-dpg", description="Train, sweep, plot and tune linear DPG/SPG (Islam 2015) on Gymnasium envs."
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
        help="reproduce a thesis figure (sb3_dpg.experiments.figures), or write the recipes into the results page",
        description="Reproduce a figure of the thesis with sb3_dpg.experiments.figures.reproduce; exits with 1 when "
        "runs failed. --write-docs rewrites the recipe prose of a results page (docs/RESULTS.md) and runs nothing.",
    )
    reproduce.add_argument("figure", metavar="FIGURE", nargs="?", help="the figure, e.g. 4-5 or 4-22, or all")
    reproduce.add_argument("--out", metavar="DIR", help="output directory (default results/figure-FIGURE)")
    reproduce.add_argument("--seeds", type=int, metavar="N", help="seeds (default: the thesis's)")
    reproduce.add_argument("--workers", type=int, metavar="K", help="parallel worker processes (default: all cores)")
    reproduce.add_argument("--quick", action="store_true", help="a small budget, for a smoke test")
    reproduce.add_argument("--force", action="store_true", help="rerun finished runs instead of resuming")
    reproduce.add_argument(
        "--as-published",
        action="store_true",
        help="run the figure as the thesis author's code ran it (sb3_dpg.experiments.as_published; docs/AS_PUBLISHED.md)",
    )
    documentation = reproduce.add_mutually_exclusive_group()
    documentation.add_argument(
        "--write-docs", metavar="MD", help="rewrite the titles, Thesis and Recipe note paragraphs of MD from the recipes"
    )
    documentation.add_argument("--check-docs", metavar="MD", help="exit with 1 if --write-docs would change MD")
    reproduce.set_defaults(handler=_reproduce, subparser=reproduce)

    tune = commands.add_parser(
        "tune",
        help="tune an algorithm with Optuna; several workers share one study (the tune extra)",
        description="Create or join the Optuna study STUDY_NAME in STORAGE and run trials of ALGO on ENV "
        "(sb3_dpg.experiments.tuning.run_study). Start several with the same --study-name and --storage, each "
        "with its own --seed, to tune with several workers.",
    )
    _add_tune_arguments(tune)
    tune.set_defaults(handler=_tune, subparser=tune)

    zoo = commands.add_parser(
        "zoo",
        help="run an rl_zoo3 script (train, enjoy, ...) with the sb3-dpg algorithms (the zoo extra)",
        description="Register the sb3-dpg algorithms in rl_zoo3 and run its SCRIPT with the ARGUMENTS unchanged, "
        "e.g. sb3-dpg zoo train --algo andpg --env GridWorldMDP-v0 -f logs (sb3_dpg.experiments.rl_zoo3_plugin).",
    )
    zoo.add_argument("script", metavar="SCRIPT", choices=ZOO_SCRIPTS, help=f"an rl_zoo3 script: {', '.join(ZOO_SCRIPTS)}")
    zoo.add_argument("arguments", metavar="ARGUMENTS", nargs=argparse.REMAINDER, help="rl_zoo3's own arguments")
    zoo.set_defaults(handler=_zoo, subparser=zoo)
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
