"""
Parameter sweeps: a grid × seeds of :class:`~sb3_dpg.experiments.runner.RunSpec`, run in local
worker processes (or on a Dask cluster), resumable, with failures recorded rather than fatal.

Layout of a results directory ``results/<name>/``::

    sweep.json            every spec ever run here, by run_id (what retry_failed reruns)
    runs/<run_id>.csv     one tidy CSV per finished run (its presence means "done")
    failures/<run_id>.txt the traceback of a run that raised
    results.csv           all finished runs, concatenated
    models/, monitor/     optional SB3 zips and Monitor CSVs
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from sb3_dpg.experiments.results import (
    COMBINED_CSV,
    FAILURES_DIR,
    MANIFEST,
    RUNS_DIR,
    combine_csv_files,
    write_rows,
    write_text,
)
from sb3_dpg.experiments.runner import (
    RunResult,
    RunSpec,
    canonical_name,
    check_env_id,
    default_total_timesteps,
    merge_params,
    run,
)

BACKENDS = ("local", "dask")


def set_dotted(params: dict[str, Any], key: str, value: Any) -> None:
    """
    Set ``params["a"]["b"] = value`` for the key ``"a.b"`` (creating the inner dicts).

    :param params: the keyword arguments, changed in place
    :param key: a plain or dotted name
    :param value: the value
    """
    *parents, leaf = key.split(".")
    target = params
    for parent in parents:
        target = target.setdefault(parent, {})
        if not isinstance(target, dict):
            raise ValueError(f"Cannot set {key!r}: {parent!r} is already set to a non-dict value")
    if isinstance(value, dict) and isinstance(target.get(leaf), dict):
        target[leaf] = {**target[leaf], **value}  # keeps the entries set before by dotted keys
    else:
        target[leaf] = value


def expand_grid(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """
    The Cartesian product of a parameter grid, first key outermost.

    :param grid: parameter name (dotted for nested keyword arguments, e.g. ``"step_rule_kwargs.b"``)
        → the values to try
    :return: one nested keyword-argument dict per grid point (``[{}]`` for an empty grid)
    """
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) == 0:
            raise ValueError(f"The grid values of {key!r} must be a non-empty sequence, got {values!r}")
    points = []
    for combination in itertools.product(*grid.values()):
        point: dict[str, Any] = {}
        for key, value in zip(grid, combination, strict=True):
            # A copy: a dict value would otherwise be shared by every point, and a dotted key's write
            # into one point would change them all (and the caller's grid).
            set_dotted(point, key, copy.deepcopy(value))
        points.append(point)
    return points


def _grid_label(algorithm: str, point: Mapping[str, Any], grid: Mapping[str, Sequence[Any]], several_algorithms: bool) -> str:
    # Only what varies names a curve: the algorithm (if several) and the grid's values.
    settings = []
    for key in grid:
        value: Any = point
        for part in key.split("."):
            value = value[part]
        settings.append(f"{key}={value}")
    parts = [algorithm] if several_algorithms or not settings else []
    return " ".join([*parts, ", ".join(settings)]).strip()


def grid_specs(
    algorithms: str | Sequence[str],
    env_id: str,
    grid: Mapping[str, Sequence[Any]] | None = None,
    seeds: int | Sequence[int] = 5,
    total_timesteps: int | None = None,
    params: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    n_envs: int = 1,
) -> list[RunSpec]:
    """
    Every (algorithm, grid point, seed) as a :class:`~sb3_dpg.experiments.runner.RunSpec`, seeds innermost.

    :param algorithms: one or more ``ALGORITHMS`` keys or Figure 4-22 labels
    :param env_id: the env id
    :param grid: parameter name → values (see :func:`expand_grid`)
    :param seeds: a number ``n`` (seeds ``0 … n-1``) or the seeds themselves
    :param total_timesteps: environment steps per run; default the thesis budget of the env
    :param params: fixed keyword arguments shared by every run (a grid value wins)
    :param env_kwargs: keyword arguments of ``gym.make``
    :param n_envs: training environments per run
    :return: the specs; each is labelled with what varies (e.g. ``"behaviour_std=0.3"``)
    """
    names = [algorithms] if isinstance(algorithms, str) else list(algorithms)
    names = [canonical_name(name) for name in names]
    seed_list = list(range(seeds)) if isinstance(seeds, int) else [int(seed) for seed in seeds]
    if not names or not seed_list:
        raise ValueError("A sweep needs at least one algorithm and one seed")
    check_env_id(env_id)
    grid = dict(grid or {})
    specs = []
    for name in names:
        for point in expand_grid(grid):
            run_params = merge_params(params or {}, point)
            budget = total_timesteps or default_total_timesteps(env_id, run_params, n_envs)
            if budget is None:
                raise ValueError(f"total_timesteps is required for {env_id!r} (the thesis gives no budget for it)")
            label = _grid_label(name, point, grid, len(names) > 1)
            for seed in seed_list:
                specs.append(RunSpec(name, env_id, seed, budget, run_params, dict(env_kwargs or {}), n_envs, label))
    return specs


@dataclasses.dataclass(frozen=True)
class RunTask:
    """
    One unit of work for a worker process.

    :param spec: the run
    :param out_dir: the results directory (models and Monitor files are written by the worker)
    :param save_model: save the SB3 zip
    :param save_monitor: write the Monitor CSV
    :param progress_bar: show the progress bar
    """

    spec: RunSpec
    out_dir: str
    save_model: bool = False
    save_monitor: bool = False
    progress_bar: bool = False


@dataclasses.dataclass
class RunOutcome:
    """
    What a worker sends back: the result of a finished run, or the traceback of a failed one.

    :param spec: the run
    :param result: its rows and paths; ``None`` when it failed
    :param duration: wall-clock seconds of the attempt
    :param error: the traceback of a failure
    """

    spec: RunSpec
    result: RunResult | None
    duration: float
    error: str | None = None

    @property
    def status(self) -> str:
        """:return: ``"completed"`` or ``"failed"``"""
        return "failed" if self.result is None else "completed"

    def describe(self) -> str:
        """:return: one line: the run, and its final greedy return or the last line of its traceback"""
        spec = self.spec
        where = f"{spec.config} seed={spec.seed} ({spec.run_id})"
        if self.result is None:
            last_line = (self.error or "").strip().splitlines()[-1:] or ["unknown error"]
            return f"{where}: FAILED: {last_line[0]}"
        final = self.result.final_return
        final_text = "no evaluations" if final is None else f"final return {final:.3f}"
        return f"{where}: {final_text} in {self.duration:.1f} s"


def execute(task: RunTask) -> RunOutcome:
    """
    Run one task and catch whatever it raises (the sweep records it and goes on).

    :param task: the task
    :return: its outcome
    """
    start = time.perf_counter()
    try:
        result = run(
            task.spec,
            out_dir=task.out_dir,
            save_model=task.save_model,
            save_monitor=task.save_monitor,
            progress_bar=task.progress_bar,
        )
    except Exception:
        return RunOutcome(task.spec, None, time.perf_counter() - start, traceback.format_exc())
    return RunOutcome(task.spec, result, time.perf_counter() - start)


class ProgressPrinter:
    """
    The ``on_outcome`` callback of :func:`run_sweep` that the command line uses: a failed run is
    printed at once with the last line of its traceback, a finished one with its final return, or
    (``every_run=False``, for long figures) only a count about every tenth of the runs.

    :param every_run: print a line for every finished run
    """

    def __init__(self, every_run: bool = True) -> None:
        self.every_run = every_run
        self.start = time.perf_counter()

    def __call__(self, outcome: RunOutcome, done: int, total: int) -> None:
        if self.every_run or outcome.result is None:
            print(f"[{done}/{total}] {outcome.describe()}", flush=True)
        if not self.every_run and (done == total or done % max(total // 10, 1) == 0):
            print(f"[{done}/{total}] runs done, {time.perf_counter() - self.start:.0f} s", flush=True)


def report_failures(result: SweepResult) -> int:
    """
    :param result: what :func:`run_sweep` did
    :return: the number of runs that failed in this call or before (printed to stderr with where
        their tracebacks are)
    """
    failures = len(result.failed) + len(result.not_retried)
    if failures:
        print(f"{failures} run(s) failed; tracebacks in {result.out_dir / FAILURES_DIR}", file=sys.stderr, flush=True)
    return failures


@dataclasses.dataclass
class SweepResult:
    """
    What :func:`run_sweep` did.

    :param out_dir: the results directory
    :param completed: run ids that finished in this call
    :param skipped: run ids already finished before (resumed)
    :param failed: run ids that raised in this call (tracebacks under ``failures/``)
    :param not_retried: run ids that had failed before and were left alone (``retry_failed`` reruns them)
    :param not_started: run ids that ``retry_failed`` left alone because they had neither finished nor
        failed (a call without ``retry_failed`` runs them)
    :param outcomes: the outcomes of this call, in completion order
    """

    out_dir: Path
    completed: list[str] = dataclasses.field(default_factory=list)
    skipped: list[str] = dataclasses.field(default_factory=list)
    failed: list[str] = dataclasses.field(default_factory=list)
    not_retried: list[str] = dataclasses.field(default_factory=list)
    not_started: list[str] = dataclasses.field(default_factory=list)
    outcomes: list[RunOutcome] = dataclasses.field(default_factory=list)

    @property
    def results_path(self) -> Path:
        """:return: the combined CSV"""
        return self.out_dir / COMBINED_CSV

    @property
    def executed(self) -> list[str]:
        """:return: run ids executed in this call (finished or failed)"""
        return [outcome.spec.run_id for outcome in self.outcomes]


def run_file(out_dir: str | Path, run_id: str) -> Path:
    """:return: the tidy CSV of a finished run"""
    return Path(out_dir) / RUNS_DIR / f"{run_id}.csv"


def failure_file(out_dir: str | Path, run_id: str) -> Path:
    """:return: the traceback file of a failed run"""
    return Path(out_dir) / FAILURES_DIR / f"{run_id}.txt"


def load_manifest(out_dir: str | Path) -> dict[str, RunSpec]:
    """
    :param out_dir: a results directory
    :return: run id → spec of every run a sweep has planned there
    """
    path = Path(out_dir) / MANIFEST
    if not path.is_file():
        return {}
    data = json.loads(path.read_text(encoding="utf-8"))
    return {run_id: RunSpec.from_dict(spec) for run_id, spec in data["runs"].items()}


def _update_manifest(out_dir: Path, specs: Sequence[RunSpec]) -> dict[str, RunSpec]:
    manifest = load_manifest(out_dir)
    for spec in specs:
        manifest[spec.run_id] = spec
    text = json.dumps({"runs": {run_id: spec.to_dict() for run_id, spec in manifest.items()}}, indent=1, ensure_ascii=False)
    write_text(out_dir / MANIFEST, text + "\n")
    return manifest


def _local_outcomes(tasks: Sequence[RunTask], n_workers: int) -> Iterator[RunOutcome]:
    if n_workers == 1 or len(tasks) == 1:
        # In-process: no start-up cost, and a debugger sees the run.
        for task in tasks:
            yield execute(task)
        return
    pool = ProcessPoolExecutor(max_workers=min(n_workers, len(tasks)))
    try:
        futures = {pool.submit(execute, task): task for task in tasks}
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception:  # the worker process itself died (e.g. out of memory)
                yield RunOutcome(futures[future].spec, None, 0.0, traceback.format_exc())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask_outcomes(tasks: Sequence[RunTask], n_workers: int, scheduler: Any) -> Iterator[RunOutcome]:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_as_completed
    except ImportError as error:
        raise ImportError('backend="dask" needs dask.distributed: pip install "dask[distributed]"') from error
    cluster = None
    if isinstance(scheduler, Client):
        client, own_client = scheduler, False
    elif scheduler is not None:
        client, own_client = Client(scheduler), True
    else:
        # Processes, not threads: each run holds the GIL in numpy-light Python code.
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0")
        client, own_client = Client(cluster), True
    try:
        futures = client.map(execute, list(tasks), pure=False)
        by_key = {future.key: task for future, task in zip(futures, tasks, strict=True)}
        for future in dask_as_completed(futures):
            try:
                yield future.result()
            except Exception:  # the worker was lost
                yield RunOutcome(by_key[future.key].spec, None, 0.0, traceback.format_exc())
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(
    specs: Sequence[RunSpec],
    out_dir: str | Path,
    n_workers: int | None = None,
    backend: str = "local",
    scheduler: Any = None,
    resume: bool = True,
    retry_failed: bool = False,
    save_models: bool = False,
    save_monitor: bool = False,
    progress_bar: bool = False,
    on_outcome: Callable[[RunOutcome, int, int], None] | None = None,
) -> SweepResult:
    """
    Run the specs that are not finished yet and collect every finished run into ``results.csv``.

    A run that raises is written to ``failures/<run_id>.txt`` and the others go on. A later call
    with the same specs skips finished runs (``resume``) and failed ones, unless ``retry_failed``,
    which reruns only the failed ones.

    :param specs: the runs (duplicates by run id are run once)
    :param out_dir: the results directory
    :param n_workers: parallel worker processes; default ``os.cpu_count()``; 1 runs in this process
    :param backend: ``"local"`` (a process pool) or ``"dask"`` (``dask.distributed``; the
        results directory must be on a file system the workers share when they save models)
    :param scheduler: for ``"dask"``: a scheduler address or a ``Client``; default a ``LocalCluster``
        of ``n_workers`` processes
    :param resume: skip runs whose CSV exists; ``False`` reruns everything
    :param retry_failed: run only the specs that failed before (those never run are listed in
        :attr:`SweepResult.not_started`)
    :param save_models: save each model under ``models/``
    :param save_monitor: write each run's Monitor CSV under ``monitor/``
    :param progress_bar: show each run's progress bar
    :param on_outcome: called as ``on_outcome(outcome, done, total)`` after each run of this call
    :return: what ran, what was skipped, what failed
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    n_workers = n_workers or os.cpu_count() or 1
    if n_workers < 1:
        raise ValueError(f"n_workers must be >= 1, got {n_workers}")
    out_dir = Path(out_dir)
    unique = list({spec.run_id: spec for spec in specs}.values())
    _update_manifest(out_dir, unique)
    result = SweepResult(out_dir)
    pending = []
    for spec in unique:
        finished = run_file(out_dir, spec.run_id).is_file()
        failed = failure_file(out_dir, spec.run_id).is_file()
        if retry_failed:
            if failed:
                pending.append(spec)
            elif finished:
                result.skipped.append(spec.run_id)
            else:
                result.not_started.append(spec.run_id)
        elif resume and finished:
            result.skipped.append(spec.run_id)
        elif resume and failed:
            result.not_retried.append(spec.run_id)
        else:
            pending.append(spec)
    tasks = [RunTask(spec, str(out_dir), save_models, save_monitor, progress_bar) for spec in pending]
    if tasks:
        outcomes = _local_outcomes(tasks, n_workers) if backend == "local" else _dask_outcomes(tasks, n_workers, scheduler)
        for outcome in outcomes:
            _record(out_dir, outcome)
            result.outcomes.append(outcome)
            (result.failed if outcome.result is None else result.completed).append(outcome.spec.run_id)
            if on_outcome is not None:
                on_outcome(outcome, len(result.outcomes), len(tasks))
    # The table holds this call's runs only: the folder's manifest may also list runs of other
    # settings, which share labels with these (a label names only what the grid varies).
    finished_files = [run_file(out_dir, spec.run_id) for spec in unique]
    finished_files = [path for path in finished_files if path.is_file()]
    if finished_files:
        combine_csv_files(finished_files, out_dir / COMBINED_CSV)
    else:
        (out_dir / COMBINED_CSV).unlink(missing_ok=True)  # no run finished: no table of earlier ones
    return result


def _record(out_dir: Path, outcome: RunOutcome) -> None:
    run_id = outcome.spec.run_id
    if outcome.result is not None:
        write_rows(run_file(out_dir, run_id), outcome.result.rows, outcome.result.fieldnames)
        failure_file(out_dir, run_id).unlink(missing_ok=True)
    else:
        spec_text = json.dumps(outcome.spec.to_dict(), indent=1, ensure_ascii=False)
        write_text(failure_file(out_dir, run_id), f"{spec_text}\n\n{outcome.error}")
        run_file(out_dir, run_id).unlink(missing_ok=True)


def retry_failed(out_dir: str | Path, **kwargs: Any) -> SweepResult:
    """
    Rerun only the runs of a results directory that failed, with the specs it recorded.

    :param out_dir: the results directory
    :param kwargs: further arguments of :func:`run_sweep` (``n_workers``, ``backend``, ...)
    :return: what ran
    """
    manifest = load_manifest(out_dir)
    failed = [spec for run_id, spec in manifest.items() if failure_file(out_dir, run_id).is_file()]
    return run_sweep(failed, out_dir, retry_failed=True, **kwargs)


def failed_run_ids(out_dir: str | Path) -> list[str]:
    """:return: the run ids of a results directory that have a failure record"""
    return sorted(path.stem for path in (Path(out_dir) / FAILURES_DIR).glob("*.txt"))
