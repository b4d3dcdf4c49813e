"""
The statistics of the experiments and their plots: learning curves and summary tables across
seeds, the mean and a 95% percentile-bootstrap confidence interval per configuration (the summary
tables need pandas and the plots matplotlib: the ``plot`` extra).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

#: Discounted greedy returns (γ = 0.99, H = 20) of reference policies on the Toy MDP with the
#: thesis's blob weights 0.4: staying at the start, sitting on the −3 blob, and the optimum.
TOY_MDP_REFERENCE_LEVELS: dict[str, float] = {"start (θ = 0)": 4.93, "−3 blob": 6.9, "optimum": 20.2}

#: Reference levels drawn by default for an env: label → return.
REFERENCE_LEVELS: dict[str, dict[str, float]] = {
    "ToyMDP-v0": TOY_MDP_REFERENCE_LEVELS,
    "CartPoleMDP-v0": {"thesis optimum": 52.0},
}

_REFERENCE_STYLES = ("--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)))

#: The value a learning curve plots, and its x-axis.
RETURN_COLUMN = "discounted_return"
TRIAL_COLUMN = "trial"

#: The early part of a learning curve (a fraction of the trials) whose mean return measures speed.
EARLY_FRACTION = 0.25
#: The late part (a fraction of the trials) whose mean return is the level a curve settles at.
LATE_FRACTION = 0.1


def bootstrap_ci(
    values: np.ndarray,
    confidence: float = 0.95,
    n_resamples: int = 1000,
    rng: np.random.Generator | None = None,
) -> tuple[float, float]:
    """
    Percentile bootstrap confidence interval of the mean.

    :param values: one value per seed
    :param confidence: the interval's coverage
    :param n_resamples: bootstrap resamples
    :param rng: the resampling generator; default seeded (0) so tables are reproducible
    :return: ``(low, high)``; both equal the value for a single seed
    """
    values = np.asarray(values, dtype=float).reshape(-1)
    if values.size == 0:
        raise ValueError("bootstrap_ci needs at least one value")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if values.size == 1:
        return float(values[0]), float(values[0])
    rng = np.random.default_rng(0) if rng is None else rng
    means = values[rng.integers(0, values.size, size=(n_resamples, values.size))].mean(axis=1)
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(means, [tail, 100.0 - tail])
    return float(low), float(high)


def _group_labels(frame: pd.DataFrame, group_by: str) -> pd.Series:
    if group_by not in frame.columns:
        raise ValueError(f"No column {group_by!r} to group by; the columns are {list(frame.columns)}")
    column = frame[group_by]
    if group_by == "config":
        return column.astype(str)
    return group_by + "=" + column.astype(str)


def learning_curve_table(
    results: pd.DataFrame,
    group_by: str = "config",
    x: str = TRIAL_COLUMN,
    y: str = RETURN_COLUMN,
    confidence: float = 0.95,
    n_resamples: int = 1000,
) -> pd.DataFrame:
    """
    :param results: tidy rows (one per run and evaluation)
    :param group_by: the column whose values are the curves (``"config"``, ``"behaviour_std"``, ...)
    :param x: the x column
    :param y: the y column
    :param confidence: coverage of the bootstrap interval
    :param n_resamples: bootstrap resamples
    :return: one row per (group, x): ``group, x, mean, ci_low, ci_high, n_seeds``; groups in order
        of first appearance
    """
    import pandas as pd

    frame = results.assign(_group=_group_labels(results, group_by))
    records = []
    rng = np.random.default_rng(0)
    for group, rows in frame.groupby("_group", sort=False):
        for x_value, points in rows.groupby(x, sort=True):
            values = points[y].to_numpy(dtype=float)
            low, high = bootstrap_ci(values, confidence, n_resamples, rng)
            records.append(
                {
                    "group": group,
                    x: x_value,
                    "mean": float(values.mean()),
                    "ci_low": low,
                    "ci_high": high,
                    "n_seeds": len(values),
                }
            )
    return pd.DataFrame.from_records(records, columns=["group", x, "mean", "ci_low", "ci_high", "n_seeds"])


def default_reference_levels(results: pd.DataFrame) -> dict[str, float]:
    """:return: the :data:`REFERENCE_LEVELS` of the results' env, if they hold a single known env"""
    envs = results["env"].unique() if "env" in results.columns else []
    return dict(REFERENCE_LEVELS.get(str(envs[0]), {})) if len(envs) == 1 else {}


def plot_learning_curves(
    results: pd.DataFrame,
    group_by: str = "config",
    x: str = TRIAL_COLUMN,
    y: str = RETURN_COLUMN,
    reference_levels: Mapping[str, float] | None = None,
    confidence: float = 0.95,
    n_resamples: int = 1000,
    title: str | None = None,
    out_path: str | os.PathLike[str] | None = None,
) -> Figure:
    """
    One curve per group: the mean over seeds and its bootstrap confidence band.

    :param results: tidy rows (see :func:`~sb3_dpg.experiments.results.load_results`)
    :param group_by: the column whose values are the curves
    :param x: the x column (learning trials)
    :param y: the y column (greedy discounted return)
    :param reference_levels: label → value, drawn as dashed horizontal lines (e.g.
        :data:`TOY_MDP_REFERENCE_LEVELS`)
    :param confidence: coverage of the band
    :param n_resamples: bootstrap resamples
    :param title: the title; default the env and the number of seeds
    :param out_path: write a PNG there (parent directories are created)
    :return: the figure (a plain ``matplotlib.figure.Figure``: no pyplot state, works headless)
    """
    from matplotlib.figure import Figure

    table = learning_curve_table(results, group_by, x, y, confidence, n_resamples)
    groups = list(dict.fromkeys(table["group"]))
    figure = Figure(figsize=(7.0, 4.5), dpi=120, layout="constrained")
    axes = figure.add_subplot()
    colormap = _colormap(len(groups))
    for index, group in enumerate(groups):
        curve = table[table["group"] == group]
        color = colormap(index)
        axes.plot(curve[x], curve["mean"], color=color, linewidth=1.6, label=str(group))
        axes.fill_between(curve[x], curve["ci_low"], curve["ci_high"], color=color, alpha=0.2, linewidth=0)
    for index, (label, value) in enumerate((reference_levels or {}).items()):
        style = _REFERENCE_STYLES[index % len(_REFERENCE_STYLES)]
        axes.axhline(value, color="0.3", linestyle=style, linewidth=1.1, label=f"{label} ({value:g})")
    axes.set_xlabel("learning trial" if x == TRIAL_COLUMN else x)
    axes.set_ylabel("greedy discounted return" if y == RETURN_COLUMN else y)
    axes.set_title(title if title is not None else _default_title(results, confidence))
    axes.grid(alpha=0.3)
    if len(groups) + len(reference_levels or {}) > 6:
        # Long sweeps: a legend inside would hide the curves.
        figure.set_figwidth(9.5)
        axes.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))
    else:
        axes.legend(fontsize="small", loc="best")
    if out_path is not None:
        out_path = Path(out_path)
        out_path.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(out_path, format="png")
    return figure


def _colormap(n_groups: int) -> Any:
    from matplotlib import colormaps

    if n_groups <= 10:
        return colormaps["tab10"]
    # A sequential map for long sweeps (e.g. σ = 0 … 0.5): neighbours get neighbouring colours.
    viridis = colormaps["viridis"]
    return lambda index: viridis(index / max(n_groups - 1, 1))


def _default_title(results: pd.DataFrame, confidence: float) -> str:
    env = ", ".join(str(value) for value in results["env"].unique()) if "env" in results.columns else ""
    seeds = results.groupby("run_id").ngroups if "run_id" in results.columns else None
    band = f"mean ± {confidence:.0%} bootstrap CI"
    return " · ".join(part for part in (env, f"{seeds} runs" if seeds else "", band) if part)


def final_returns(results: pd.DataFrame, y: str = RETURN_COLUMN, x: str = TRIAL_COLUMN) -> pd.DataFrame:
    """:return: each run's last evaluation (largest ``x``)"""
    return results.sort_values(x).groupby("run_id", sort=False).tail(1)


def summary_table(
    results: pd.DataFrame,
    group_by: str = "config",
    y: str = RETURN_COLUMN,
    confidence: float = 0.95,
    n_resamples: int = 1000,
) -> pd.DataFrame:
    """
    The final greedy return per configuration: mean over seeds and its bootstrap interval.

    :param results: tidy rows
    :param group_by: the column that names configurations
    :param y: the value summarised
    :param confidence: coverage of the interval
    :param n_resamples: bootstrap resamples
    :return: one row per group: ``group, n_seeds, final_trial, mean, ci_low, ci_high, std``,
        in order of first appearance
    """
    import pandas as pd

    finals = final_returns(results, y)
    finals = finals.assign(_group=_group_labels(finals, group_by))
    order = list(dict.fromkeys(_group_labels(results, group_by)))
    records = []
    rng = np.random.default_rng(0)
    for group in order:
        rows = finals[finals["_group"] == group]
        values = rows[y].to_numpy(dtype=float)
        low, high = bootstrap_ci(values, confidence, n_resamples, rng)
        records.append(
            {
                "group": group,
                "n_seeds": len(values),
                "final_trial": int(rows[TRIAL_COLUMN].max()) if TRIAL_COLUMN in rows else None,
                "mean": float(values.mean()),
                "ci_low": low,
                "ci_high": high,
                "std": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
            }
        )
    return pd.DataFrame.from_records(records, columns=["group", "n_seeds", "final_trial", "mean", "ci_low", "ci_high", "std"])


def format_summary(table: pd.DataFrame, confidence: float = 0.95) -> str:
    """
    :param table: the output of :func:`summary_table`
    :param confidence: the interval's coverage (for the header)
    :return: an aligned plain-text table
    """
    header = ("configuration", "seeds", "trial", "final return", f"{confidence:.0%} CI")
    lines = [
        (
            str(row.group),
            str(row.n_seeds),
            str(row.final_trial),
            f"{row.mean:.3f}",
            f"[{row.ci_low:.3f}, {row.ci_high:.3f}]",
        )
        for row in table.itertuples()
    ]
    return format_text_table(header, lines)


def curve_summary_table(
    results: pd.DataFrame,
    trials: int | None = None,
    early_fraction: float = EARLY_FRACTION,
    late_fraction: float = LATE_FRACTION,
) -> pd.DataFrame:
    """
    The final-return summary (:func:`summary_table`) with, per curve, the mean return over the
    first ``early_fraction`` of the trials (speed) and over the last ``late_fraction`` (the level
    reached, less noisy than the last evaluation alone), each with its bootstrap CI over seeds, and
    the mean over all trials (the area under the curve).

    :param results: tidy rows of a figure
    :param trials: the planned trials (default the largest trial in ``results``)
    :param early_fraction: the early part of the curve
    :param late_fraction: the late part of the curve
    :return: one row per curve, in legend order
    """
    table = summary_table(results)
    trials = int(results[TRIAL_COLUMN].max()) if trials is None else int(trials)
    early_end = max(math.ceil(early_fraction * trials), 1)
    late_start = min(trials - math.ceil(late_fraction * trials) + 1, trials)
    returns = results.groupby("run_id")[RETURN_COLUMN]
    windows = {
        "early": results[results[TRIAL_COLUMN] <= early_end].groupby("run_id")[RETURN_COLUMN].mean(),
        "late": results[results[TRIAL_COLUMN] >= late_start].groupby("run_id")[RETURN_COLUMN].mean(),
    }
    config_of_run = results.groupby("run_id")["config"].first()
    rng = np.random.default_rng(0)
    columns: dict[str, list[float]] = {f"{name}_{part}": [] for name in windows for part in ("mean", "ci_low", "ci_high")}
    area = []
    for group in table["group"]:
        runs = config_of_run.index[config_of_run == group]
        for name, per_run in windows.items():
            values = per_run.reindex(runs).dropna().to_numpy()
            low, high = bootstrap_ci(values, rng=rng) if values.size else (np.nan, np.nan)
            columns[f"{name}_mean"].append(float(values.mean()) if values.size else np.nan)
            columns[f"{name}_ci_low"].append(low)
            columns[f"{name}_ci_high"].append(high)
        area.append(float(returns.mean().reindex(runs).mean()))
    return table.assign(early_trials=early_end, late_from_trial=late_start, **columns, auc_mean=area)


def format_curve_summary(table: pd.DataFrame) -> str:
    """
    :param table: the output of :func:`curve_summary_table`
    :return: an aligned plain-text table: final return, early and late means with their CIs, area
    """
    early = int(table["early_trials"].iloc[0]) if len(table) else 0
    late = int(table["late_from_trial"].iloc[0]) if len(table) else 0
    final = int(table["final_trial"].iloc[0]) if len(table) else 0
    header = (
        "curve",
        "seeds",
        f"final (trial {final})",
        "95% CI",
        f"mean, trials 1-{early}",
        "95% CI",
        f"mean, trials {late}-{final}",
        "95% CI",
        "mean, all",
    )
    lines = [
        (
            str(row.group),
            str(row.n_seeds),
            f"{row.mean:.3f}",
            f"[{row.ci_low:.3f}, {row.ci_high:.3f}]",
            f"{row.early_mean:.3f}",
            f"[{row.early_ci_low:.3f}, {row.early_ci_high:.3f}]",
            f"{row.late_mean:.3f}",
            f"[{row.late_ci_low:.3f}, {row.late_ci_high:.3f}]",
            f"{row.auc_mean:.3f}",
        )
        for row in table.itertuples()
    ]
    return format_text_table(header, lines)


def format_text_table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> str:
    """
    :param header: the column titles
    :param lines: the rows, as strings
    :return: the columns left-aligned and padded to their widest cell
    """
    widths = [max(len(cell) for cell in column) for column in zip(header, *lines, strict=True)]
    return "\n".join(
        "  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)).rstrip() for line in (header, *lines)
    )
