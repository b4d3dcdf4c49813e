"""
Tidy result tables: one CSV row per greedy evaluation of one run.

Runs and sweeps write these files with the standard library only; :func:`load_results` reads a
results directory or CSV into a pandas ``DataFrame`` (the ``plot`` extra) for plotting.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import os
import uuid
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    import pandas as pd

#: File names inside a results directory (``results/<name>/``).
RUNS_DIR = "runs"
FAILURES_DIR = "failures"
MODELS_DIR = "models"
MONITOR_DIR = "monitor"
COMBINED_CSV = "results.csv"
MANIFEST = "sweep.json"
#: The final-return summary written beside a plot (``sb3-dpg train``, ``sweep``, ``plot``, ``reproduce``).
SUMMARY_CSV = "summary.csv"


def flatten_params(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """
    Flatten nested keyword arguments into dotted column names.

    :param params: e.g. ``{"step_rule_kwargs": {"a": 2, "b": 50}}``
    :param prefix: prefix of the keys (used in the recursion)
    :return: e.g. ``{"step_rule_kwargs.a": 2, "step_rule_kwargs.b": 50}``; sequences and other
        values are kept as they are (the CSV writer stores their ``str``)
    """
    flat: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            flat.update(flatten_params(value, prefix=f"{name}."))
        else:
            flat[name] = value
    return flat


def write_rows(path: str | os.PathLike[str], rows: Sequence[Mapping[str, Any]], fieldnames: Sequence[str]) -> Path:
    """
    Write rows to a CSV file atomically: a reader (or a resumed sweep) never sees half a file.

    :param path: destination
    :param rows: the rows; missing keys are written empty
    :param fieldnames: the columns, in order
    :return: the path written
    """
    with _atomic_open(path, newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(fieldnames), restval="", extrasaction="raise")
        writer.writeheader()
        writer.writerows(rows)
    return Path(path)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """
    Write a text file atomically.

    :param path: destination
    :param text: its content
    :return: the path written
    """
    with _atomic_open(path) as stream:
        stream.write(text)
    return Path(path)


@contextlib.contextmanager
def _atomic_open(path: str | os.PathLike[str], newline: str | None = None) -> Iterator[TextIO]:
    # Write beside the target, then rename: the rename is atomic on POSIX and Windows.
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(temporary, "x", newline=newline, encoding="utf-8") as stream:
            yield stream
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def combine_csv_files(paths: Iterable[str | os.PathLike[str]], out_path: str | os.PathLike[str]) -> Path:
    """
    Concatenate tidy CSV files into one, with the union of their columns (first-seen order).

    :param paths: the files, in the order their rows should appear
    :param out_path: the combined file
    :return: ``out_path``
    """
    fieldnames: dict[str, None] = {}
    rows: list[dict[str, str]] = []
    for path in paths:
        with open(path, newline="", encoding="utf-8") as stream:
            reader = csv.DictReader(stream)
            fieldnames.update(dict.fromkeys(reader.fieldnames or ()))
            rows.extend(reader)
    return write_rows(out_path, rows, list(fieldnames))


def load_results(path: str | os.PathLike[str]) -> pd.DataFrame:
    """
    Read a tidy results table.

    :param path: a CSV file, or a results directory (its ``results.csv``, or else every
        ``runs/*.csv`` in it)
    :return: the rows as a ``DataFrame``
    """
    import pandas as pd

    # A hex run id such as "123e45678901" would otherwise be read as a number (or inf, merging runs).
    read = functools.partial(pd.read_csv, dtype={"run_id": str}, low_memory=False)
    path = Path(path)
    if path.is_dir():
        combined = path / COMBINED_CSV
        if combined.is_file():
            return read(combined)
        run_files = sorted((path / RUNS_DIR).glob("*.csv"))
        if not run_files:
            raise FileNotFoundError(f"{path} holds neither {COMBINED_CSV} nor {RUNS_DIR}/*.csv: is it a results directory?")
        return pd.concat([read(file) for file in run_files], ignore_index=True)
    if not path.is_file():
        raise FileNotFoundError(f"No results at {path}")
    return read(path)
