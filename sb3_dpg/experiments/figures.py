"""
The figures of the thesis's chapter 4 (Islam 2015), each as data: which curves (algorithm and
keyword arguments), on which MDP, for how many seeds and trials. :func:`reproduce` runs a recipe
(in parallel and resumably, through :func:`~sb3_dpg.experiments.sweep.run_sweep`) and writes its
learning curves, plot and final-return summary.

Example::

    sb3-dpg reproduce 4-22 --out results/figure-4-22
    python -c "from sb3_dpg.experiments.figures import reproduce; reproduce('4-5', 'results/fig-4-5')"

The recipes are built when asked for (:func:`figure_recipes`), so the Figure 4-22 configurations
(:data:`~sb3_dpg.experiments.configurations.FIGURE_4_22`) and the algorithms' tuned defaults are
read as they are at that moment. A curve that names a Figure 4-22 label is resolved into its
algorithm and keyword arguments at build time: the run ids then hash the actual settings, and a
changed configuration is rerun instead of being resumed from a stale result.

Seeds, trials and RBF centres default to the thesis's protocol of the MDP
(:data:`~sb3_dpg.common.planning.PROTOCOLS`). The prose of a recipe (its title, what the thesis
reports, the note on choices made here) is also the prose of ``docs/RESULTS.md``:
``sb3-dpg reproduce --write-docs docs/RESULTS.md`` (:func:`write_results_docs`) rewrites those
paragraphs of the page from the recipes and leaves its numbers alone.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import re
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sb3_dpg import ALGORITHMS
from sb3_dpg.common.planning import PROTOCOLS
from sb3_dpg.experiments import configurations
from sb3_dpg.experiments.results import COMBINED_CSV, MANIFEST, SUMMARY_CSV, write_text
from sb3_dpg.experiments.runner import RunSpec, merge_params, resolve_algorithm
from sb3_dpg.experiments.sweep import ProgressPrinter, report_failures, run_file, run_sweep

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: The plot :func:`reproduce` writes into its output directory (besides the sweep's ``runs/`` etc.).
FIGURE_PNG = "figure.png"

TOY, GRID_WORLD, CART_POLE = "ToyMDP-v0", "GridWorldMDP-v0", "CartPoleMDP-v0"

#: ``quick=True``: at most this many seeds per curve (a smoke test, not a result).
QUICK_SEEDS = 2
#: ``quick=True``: at most this many learning trials per run.
QUICK_TRIALS = 10

# The thesis's exploration sweeps (Fig. 4-5 and 4-11): σ = 0, 0.05, …, 0.5.
_SIGMAS = tuple(round(0.05 * k, 2) for k in range(11))
# Fig. 4-6 varies b of α = a/(t + b); the values are the thesis's grid (§2.9, §3.4).
_DECAY_OFFSETS = (10, 30, 50, 75, 100, 150, 200, 300, 500, 1000)
# Fig. 4-7's legend: c of ε = c/√t.
_ADAPTIVE_SCALES = (1 / 64, 1 / 16, 1 / 4, 1, 4, 16, 64, 128, 256, 512)


@dataclasses.dataclass(frozen=True)
class Curve:
    """
    One curve of a figure: a configuration run for every seed of the figure.

    :param label: the legend entry
    :param algorithm: a key of ``sb3_dpg.ALGORITHMS`` or a label of ``FIGURE_4_22``
    :param params: constructor keyword arguments (merged into the label's configuration)
    :param seed_offset: added to the figure's seeds; the thesis's "two different experiments"
        (e.g. "Natural DPG 1" and "2") are the same configuration on disjoint seeds
    """

    label: str
    algorithm: str
    params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    seed_offset: int = 0


@dataclasses.dataclass(frozen=True)
class FigureRecipe:
    """
    How to reproduce one figure of the thesis's chapter 4.

    :param figure: the figure's id, e.g. ``"4-22"``
    :param title: its caption (shortened)
    :param env_id: the MDP
    :param curves: the curves, in legend order
    :param seeds: seeds per curve (the thesis's "experiments" averaged over)
    :param trials: learning trials per run
    :param n_centres: RBF centres per observation dimension of the policy features
    :param reference_levels: horizontal lines, label → return; ``None`` takes the env's defaults
        (:data:`~sb3_dpg.experiments.plotting.REFERENCE_LEVELS`)
    :param thesis: what the thesis reports for the figure (quoted or paraphrased from chapter 4)
    :param note: choices made here where the thesis is garbled or silent
    :param sweep: the curves are one parameter's values in order (drawn in a sequential colour map);
        otherwise they are told apart by colour and line style
    """

    figure: str
    title: str
    env_id: str
    curves: tuple[Curve, ...]
    seeds: int
    trials: int
    n_centres: int
    reference_levels: Mapping[str, float] | None = None
    thesis: str = ""
    note: str = ""
    sweep: bool = False

    def __post_init__(self) -> None:
        labels = [curve.label for curve in self.curves]
        if not labels or len(set(labels)) != len(labels):
            raise ValueError(f"Figure {self.figure}: curve labels must be non-empty and unique, got {labels}")
        if self.seeds < 1 or self.trials < 1:
            raise ValueError(f"Figure {self.figure}: seeds and trials must be >= 1")

    def specs(self, seeds: int | None = None, trials: int | None = None) -> list[RunSpec]:
        """
        :param seeds: seeds per curve (default the recipe's ``seeds``)
        :param trials: learning trials per run (default the recipe's ``trials``)
        :return: one spec per curve and seed, curves in legend order, seeds innermost
        """
        n_seeds = self.seeds if seeds is None else int(seeds)
        n_trials = self.trials if trials is None else int(trials)
        if n_seeds < 1 or n_trials < 1:
            raise ValueError(f"seeds and trials must be >= 1, got {n_seeds} and {n_trials}")
        features = {"policy_kwargs": {"features_kwargs": {"n_centres": self.n_centres}}}
        specs = []
        for curve in self.curves:
            # Resolve a Figure 4-22 label now: its settings then enter the run id (see the module docstring).
            table = configurations.FIGURE_4_22
            if curve.algorithm in table:
                algorithm, base = table[curve.algorithm][0], copy.deepcopy(dict(table[curve.algorithm][1]))
            else:
                algorithm, base = resolve_algorithm(curve.algorithm)
            # The recipes reproduce the thesis: its step rule, exploration and critic, not today's defaults.
            base = merge_params(copy.deepcopy(ALGORITHMS[algorithm].thesis_settings), base)
            params = merge_params(merge_params(features, base), curve.params)
            budget = PROTOCOLS[self.env_id].timesteps(1, params.get("n_episodes"), params.get("n_steps"), trials=n_trials)
            for seed in range(curve.seed_offset, curve.seed_offset + n_seeds):
                specs.append(RunSpec(algorithm, self.env_id, seed, budget, params, label=curve.label))
        return specs


# ------------------------------------------------------------------------------------------ recipes


def _momentum(rule: str, momentum: float, b: float) -> dict[str, Any]:
    # The thesis's momentum step size is 1/(p + b) (§2.13.1, the legends of Fig. 4-12 to 4-15): a = 1.
    return {"step_rule": rule, "step_rule_kwargs": {"momentum": momentum, "a": 1.0, "b": float(b)}}


def _momentum_curves(algorithm: str, rule: str, settings: Sequence[tuple[float, float]]) -> tuple[Curve, ...]:
    name = "CM" if rule == "momentum" else "NAG"
    return tuple(
        Curve(f"{algorithm} {name} μ={momentum:g}, α=1/(t+{b:g})", algorithm, _momentum(rule, momentum, b))
        for momentum, b in settings
    )


def _modified_initial(algorithm: str) -> float:
    # A of the modified rule A/(1 + 10t/T): the first step of the class's tuned decay a/(t + b).
    decay = ALGORITHMS[algorithm].default_decay
    return float(decay["a"]) / (1.0 + float(decay["b"]))


def _two_runs(label: str, algorithm: str, seeds: int) -> tuple[Curve, Curve]:
    return Curve(f"{label} 1", algorithm), Curve(f"{label} 2", algorithm, seed_offset=seeds)


def _protocol(env_id: str) -> dict[str, int]:
    # The FigureRecipe fields that the thesis's protocol of the MDP sets (§3.4).
    protocol = PROTOCOLS[env_id]
    return {"seeds": protocol.seeds, "trials": protocol.trials, "n_centres": protocol.n_centres}


def _toy(figure: str, title: str, curves: Sequence[Curve], thesis: str, note: str = "", **kwargs: Any) -> FigureRecipe:
    return FigureRecipe(figure, title, TOY, tuple(curves), **{**_protocol(TOY), **kwargs}, thesis=thesis, note=note)


def figure_recipes() -> dict[str, FigureRecipe]:
    """
    Build every recipe, reading ``FIGURE_4_22`` and the algorithms' defaults as they are now.

    :return: figure id → recipe, Toy MDP figures first and the long Cart Pole figure last
    """
    toy_seeds = PROTOCOLS[TOY].seeds
    fig_4_22 = configurations.FIGURE_4_22
    cm_dpg = ((0.999, 10), (0.999, 100), (0.999, 1000), (0.995, 10))
    cm_spg = ((0.999, 1000), (0.995, 1000), (0.999, 100))
    vanilla_natural = (
        Curve("Vanilla DPG", "DPG"),
        Curve("Vanilla SPG", "SPG"),
        *_two_runs("Natural DPG", "NDPG", toy_seeds),
        *_two_runs("Natural SPG", "NSPG", toy_seeds),
    )
    recipes = [
        _toy(
            "4-1",
            "Stochastic Policy Gradient on Toy MDP",
            [Curve("SPG", "SPG")],
            "§4.1.1: over the learning trials SPG learns a near-optimal policy, reaching a cumulative reward "
            'close to the optimal one ("our algorithm is working effectively").',
        ),
        _toy(
            "4-2",
            "Deterministic Policy Gradient on Toy MDP",
            [Curve("DPG", "DPG")],
            "§4.1.1: DPG also works effectively to maximise the cumulative reward on the Toy MDP.",
        ),
        _toy(
            "4-5",
            "Effect of exploration on vanilla DPG, Toy MDP with local blobs",
            [*(Curve(f"σ={sigma:g}", "DPG", {"behaviour_std": sigma}) for sigma in _SIGMAS), Curve("SPG", "SPG")],
            "§4.2.1: with σ = 0 (no exploration) DPG performs the worst and gets stuck in the worst local blob; "
            "performance improves with σ and is best at σ = 0.4, which is used from then on (4-11 and 4-22's "
            "legend say 0.3).",
            "The plot's title says 'Without Local Reward Blobs', its caption and text 'With Multiple Local Reward "
            "Blobs': run with the blobs. The legend lists σ = 0.35 twice; σ = 0, 0.05, …, 0.5 is run. The thesis's "
            "'SPG Cum Rwd' line is drawn as an SPG curve.",
            sweep=True,
        ),
        _toy(
            "4-6",
            "Effect of the step-size parameter b on DPG (α = a/(t + b))",
            [Curve(f"b={b}", "DPG", {"step_rule": "decay", "step_rule_kwargs": {"b": float(b)}}) for b in _DECAY_OFFSETS],
            "§4.3.1: b = 1000 (a very small step) converges very slowly to a local optimum; b = 100 or b = 50 "
            "converge faster and outperform the other step sizes.",
            "The figure's legend is missing from the text. b runs over the thesis's grid (§2.9); a is DPG's tuned "
            "default (the thesis does not say which a the figure used).",
            sweep=True,
        ),
        _toy(
            "4-7",
            "Effect of c (ε = c/√t) on adaptive vanilla DPG",
            [Curve(f"c={_fraction(c)}", "ADPG", {"step_rule_kwargs": {"c": float(c)}}) for c in _ADAPTIVE_SCALES],
            "§4.3.2: the c parameter can be chosen arbitrarily high; it only needs to keep ε from becoming too small.",
            "ADPG's step is capped at max_step_norm (default 0.5) and its denominator floored (sb3-dpg's guard "
            "against the unbounded adaptive step of Islam 2015, §4.8): with a large c every step hits the cap, so "
            "the large-c curves coincide by construction.",
            sweep=True,
        ),
        _toy(
            "4-8",
            "Natural Stochastic Policy Gradient on Toy MDP",
            _two_runs("NSPG", "NSPG", toy_seeds),
            '§4.4.1: results of natural SPG "for two different experiments", each averaged over 25 experiments.',
            "The two experiments are read as the same configuration on disjoint seeds (0–24 and 25–49).",
        ),
        _toy(
            "4-9",
            "Natural Deterministic Policy Gradient on Toy MDP",
            _two_runs("NDPG", "NDPG", toy_seeds),
            "§4.4.2: natural DPG works on the Toy MDP with blobs, again for two different experiments.",
            "Two experiments = disjoint seeds (0–24 and 25–49), as in 4-8.",
        ),
        _toy(
            "4-10",
            "Natural and vanilla SPG and DPG",
            [Curve("SPG", "SPG"), Curve("NSPG", "NSPG"), Curve("DPG", "DPG"), Curve("NDPG", "NDPG")],
            "§4.4.3: vanilla and natural gradients perform similarly; natural DPG seems worse than vanilla DPG; "
            "the stochastic algorithms perform best, for both vanilla and natural directions.",
        ),
        _toy(
            "4-11",
            "Effect of exploration on natural DPG, Toy MDP with local blobs",
            [Curve(f"σ={sigma:g}", "NDPG", {"behaviour_std": sigma}) for sigma in _SIGMAS],
            "§4.4.4: σ changes natural DPG's convergence significantly; with no exploration it gets stuck in the "
            "worst blob; the best σ is again about 0.3 (4-22's legend: 0.25).",
            "The figure's legend is missing from the text; the σ grid of 4-5 is used.",
            sweep=True,
        ),
        _toy(
            "4-12",
            "SPG with classical momentum: μ and step size",
            _momentum_curves("SPG", "momentum", [(m, b) for b in (10, 100, 1000) for m in (0.99, 0.995)]),
            "§4.5.1: the convergence speed of SPG with classical momentum varies significantly with μ.",
        ),
        _toy(
            "4-13",
            "DPG with classical momentum: μ and step size",
            _momentum_curves("DPG", "momentum", [(m, b) for b in (10, 100, 1000) for m in (0.999, 0.995, 0.99)]),
            "§4.5.1: at a certain μ and ε classical-momentum DPG achieves a significantly better convergence rate; "
            "the best pair is kept for later experiments. The plot marks 'Local Blob 2'.",
        ),
        _toy(
            "4-14",
            "DPG with Nesterov's accelerated gradient: μ and step size",
            _momentum_curves("DPG", "nesterov", [(m, b) for m in (0.999, 0.995) for b in (10, 100, 1000)]),
            "§4.5.2: with optimal μ and ε Nesterov DPG obtains a fast convergence rate.",
            "The legend is garbled (μ = 0.999 appears for both triples); μ ∈ {0.999, 0.995} × b ∈ {10, 100, 1000} is run.",
        ),
        _toy(
            "4-15",
            "Vanilla, natural and classical-momentum SPG and DPG",
            [*vanilla_natural, *_momentum_curves("DPG", "momentum", cm_dpg), *_momentum_curves("SPG", "momentum", cm_spg)],
            "§4.5.3: vanilla and natural SPG avoid the local optima and converge near the global optimum; classical "
            "momentum converges fastest but gets stuck in a worse local optimum.",
            "Curves as in the thesis's legend; 'Natural DPG/SPG 1' and '2' are disjoint seeds.",
        ),
        _toy(
            "4-16",
            "Vanilla, natural and Nesterov SPG and DPG",
            [*vanilla_natural, *_momentum_curves("DPG", "nesterov", cm_dpg), *_momentum_curves("SPG", "nesterov", cm_spg)],
            "§4.5.3: natural SPG outperforms and avoids the local optima; Nesterov's gradient converges fast but to "
            "a worse local optimum.",
            "The legend is missing from the text: 4-15's curves with Nesterov in place of classical momentum.",
        ),
        _toy(
            "4-17",
            "Deterministic vanilla, natural and classical-momentum gradients",
            [
                Curve("Vanilla DPG", "DPG"),
                *_two_runs("Natural DPG", "NDPG", toy_seeds),
                *_momentum_curves("DPG", "momentum", cm_dpg),
            ],
            "§4.6.1: four classical-momentum settings, two natural-DPG runs and vanilla DPG; classical momentum "
            "converges to a worse local optimum than the others; vanilla DPG with the optimal σ converges fast to a "
            "good local optimum.",
            "The four momentum settings are 4-15's DPG ones.",
        ),
        _toy(
            "4-18",
            "DPG vanilla, natural and Nesterov",
            [
                Curve("Vanilla DPG", "DPG"),
                *_two_runs("Natural DPG", "NDPG", toy_seeds),
                Curve("DPG Nesterov (Figure 4-22 setting)", "DPG Nesterov"),
                *_momentum_curves("DPG", "nesterov", [(0.999, 100)]),
            ],
            "§4.6.2: vanilla DPG with the optimal σ outperforms, converging fast to a better local optimum; "
            "Nesterov's gradient has a high convergence rate but gets stuck in a worse local optimum.",
            "The two Nesterov runs are not specified: the tuned Figure 4-22 setting and μ = 0.999, α = 1/(t+100).",
        ),
        _toy(
            "4-19",
            "Adaptive deterministic policy gradients",
            [Curve("ADPG", "ADPG"), Curve("ANDPG", "ANDPG"), Curve("DPG (tuned decay)", "DPG")],
            "§4.6.3: adaptive natural DPG outperforms the other adaptive DPG methods, converging to a better local "
            "optimum with a convergence rate as fast as vanilla DPG with the optimal σ.",
        ),
        _toy(
            "4-20",
            "Adaptive vs grid-searched step sizes, SPG and DPG",
            [
                Curve("SPG (tuned decay)", "SPG"),
                Curve("ASPG", "ASPG"),
                Curve("NSPG (tuned decay)", "NSPG"),
                Curve("ANSPG", "ANSPG"),
                Curve("DPG (tuned decay)", "DPG"),
                Curve("ADPG", "ADPG"),
                Curve("NDPG (tuned decay)", "NDPG"),
                Curve("ANDPG", "ANDPG"),
            ],
            "§4.6.4: the adaptive step-size methods perform as well as the grid-searched step size.",
            "'Grid-searched' is each class's tuned default a/(t + b) (sb3_dpg's defaults, not the thesis's grid).",
        ),
        _toy(
            "4-21",
            "Deterministic policy gradients: adaptive natural DPG against the others",
            [Curve(label, label) for label in ("DPG", "NDPG", "ADPG", "ANDPG", "DPG momentum", "DPG Nesterov")],
            "§4.6.4: adaptive natural DPG performs as well as the vanilla and natural DPG that are fine-tuned for "
            "exploration and learning rate (caption: 'Adaptive Natural DPG Outperforming Other Algorithms').",
            "The legend is missing from the text: the six Figure 4-22 DPG configurations with exploration.",
        ),
        _toy(
            "4-22",
            "All fourteen algorithms on the Toy MDP",
            [Curve(label, label) for label in fig_4_22],
            "§4.6.5: the adaptive DPGs perform as well as the stochastic gradients; adaptive natural DPG "
            "outperforms and converges to a better local optimum than its deterministic counterparts.",
            "Configurations from FIGURE_4_22 as they are when the recipe is built. The thesis's plot stops at about "
            "120 trials; the §3.4 protocol of 200 trials is run.",
        ),
        FigureRecipe(
            "4-3",
            "Stochastic and deterministic policy gradient on Grid World",
            GRID_WORLD,
            (Curve("SPG", "SPG"), Curve("DPG", "DPG")),
            **_protocol(GRID_WORLD),
            thesis="§4.1.1: averaged over 5 experiments of 500 trials, SPG performs better than DPG on the Grid World "
            "(plot: both between about 4 and 16).",
            note="Step sizes and σ are the Toy-tuned defaults (σ in normalised action units: 0.4 is 1.0 of the [0, 5] "
            "action range).",
        ),
        FigureRecipe(
            "4-23",
            "Comparing algorithms on Grid World",
            GRID_WORLD,
            tuple(Curve(label, label) for label in ("DPG", "NDPG", "ADPG", "ANDPG", "DPG Nesterov")),
            **_protocol(GRID_WORLD),
            thesis="§4.7.1: adaptive vanilla and natural DPG outperform the other algorithms (Nesterov's, vanilla and "
            "natural) and converge to a better policy without tuning of the learning rate.",
            note="The legend is missing from the text; the Figure 4-22 settings (tuned on the Toy MDP) are used as they are.",
        ),
        FigureRecipe(
            "4-25",
            "Modified step size: vanilla and natural DPG on Grid World",
            GRID_WORLD,
            (
                Curve(
                    "DPG, modified step",
                    "DPG",
                    {"step_rule": "modified", "step_rule_kwargs": {"initial": _modified_initial("DPG")}},
                ),
                Curve(
                    "NDPG, modified step",
                    "NDPG",
                    {"step_rule": "modified", "step_rule_kwargs": {"initial": _modified_initial("NDPG")}},
                ),
                Curve("DPG, decay step (as in 4-23)", "DPG"),
            ),
            seeds=PROTOCOLS[GRID_WORLD].seeds,
            trials=1500,
            n_centres=PROTOCOLS[GRID_WORLD].n_centres,
            thesis="§4.8: with α = A/(1 + 10t/T), a small step and more trials, convergence is slower but to a much "
            "better local optimum; vanilla DPG improves significantly on its Figure 4-23 result (plot: up to about 30 "
            "over 1600 trials).",
            note="A is not given: it is the first step a/(1 + b) of the class's tuned decay. 1500 trials (the plot's "
            "axis runs to 1600). The decay-step DPG curve, run as long, is added as the baseline of the claim.",
        ),
        FigureRecipe(
            "4-24",
            "Comparison of algorithms on the Cart Pole MDP",
            CART_POLE,
            tuple(Curve(label, label) for label in ("DPG", "NDPG", "ADPG", "ANDPG")),
            **_protocol(CART_POLE),
            thesis="§4.7.2: without tuning, adaptive natural DPG converges to a good local optimum close to the optimal "
            "cumulative reward of 52 (text: averaged over 5 experiments; §3.4: 3 experiments of 1800 trials).",
            note="The legend is missing from the text; the curves are the four DPG variants at their (Toy-tuned) "
            "defaults. 3 seeds × 1800 trials as in §3.4.",
        ),
    ]
    return {recipe.figure: recipe for recipe in recipes}


def _fraction(value: float) -> str:
    if value >= 1:
        return f"{value:g}"
    return f"1/{round(1 / value):g}"


def figure_ids() -> list[str]:
    """:return: the figure ids :func:`reproduce` knows, in the order ``"all"`` runs them"""
    return list(figure_recipes())


def get_recipe(figure: str) -> FigureRecipe:
    """
    :param figure: a figure id: ``"4-22"`` (also ``"4.22"``, ``"fig-4-22"``, ``"Figure 4-22"``)
    :return: its recipe
    """
    recipes = figure_recipes()
    key = normalise_figure_id(figure)
    if key not in recipes:
        raise ValueError(f"Unknown figure {figure!r}: choose one of {', '.join(recipes)} or 'all'")
    return recipes[key]


def normalise_figure_id(figure: str) -> str:
    """:return: ``"4-22"`` for ``"4-22"``, ``"4.22"``, ``"fig-4-22"`` or ``"Figure 4-22"`` (and ``"all"`` for ``"ALL"``)"""
    text = str(figure).strip().lower()
    for prefix in ("figure", "fig"):
        if text.startswith(prefix):
            text = text[len(prefix) :].lstrip(" -_.")
            break
    return text.replace(".", "-").replace(" ", "")


# ------------------------------------------------------------------------------------------ documentation

_FIGURE_HEADING = re.compile(r"### Figure (?P<figure>\S+) — (?P<title>.*)")
_THESIS_LINE = re.compile(r"^\*\*Thesis:\*\* .*$", re.MULTILINE)
_NOTE_PARAGRAPH = re.compile(r"^\*\*Recipe note:\*\* .*\n(\n|\Z)", re.MULTILINE)


def update_results_markdown(text: str, recipes: Mapping[str, FigureRecipe] | None = None) -> str:
    """
    Rewrite the recipe prose of a results page (``docs/RESULTS.md``) from the recipes: in each
    section ``### Figure <id> — <title>``, the title, the ``**Thesis:**`` paragraph and the
    ``**Recipe note:**`` paragraph after it (added, replaced or removed as the recipe says). Every
    other line (the numbers of the runs and what they show) is left as it is.

    :param text: the Markdown page
    :param recipes: figure id → recipe (default :func:`figure_recipes`)
    :return: the page with the recipes' prose
    """
    recipes = figure_recipes() if recipes is None else recipes
    sections = re.split(r"(?m)^(?=#{1,3} )", text)
    documented = []
    for index, section in enumerate(sections):
        match = _FIGURE_HEADING.match(section)
        if match is None:
            continue
        figure = match["figure"]
        if figure not in recipes:
            raise ValueError(f"The page has a section for Figure {figure}, which has no recipe")
        documented.append(figure)
        sections[index] = _update_section(section, recipes[figure])
    missing = [figure for figure in recipes if figure not in documented]
    if missing:
        raise ValueError(f"The page has no section '### Figure <id> — <title>' for {', '.join(missing)}")
    return "".join(sections)


def _update_section(section: str, recipe: FigureRecipe) -> str:
    _, _, body = section.partition("\n")
    body = _NOTE_PARAGRAPH.sub("", body)
    thesis = _THESIS_LINE.search(body)
    if thesis is None:
        raise ValueError(f"The section of Figure {recipe.figure} has no '**Thesis:** ...' paragraph")
    prose = f"**Thesis:** {recipe.thesis}" + (f"\n\n**Recipe note:** {recipe.note}" if recipe.note else "")
    return f"### Figure {recipe.figure} — {recipe.title}\n{body[: thesis.start()]}{prose}{body[thesis.end() :]}"


def write_results_docs(path: str | os.PathLike[str], check: bool = False) -> bool:
    """
    Bring the recipe prose of a results page up to date (see :func:`update_results_markdown`);
    ``sb3-dpg reproduce --write-docs docs/RESULTS.md`` calls this. Nothing is run.

    :param path: the Markdown page
    :param check: only compare, do not write
    :return: whether the page was already up to date
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    updated = update_results_markdown(text)
    if updated != text and not check:
        write_text(path, updated)
    return updated == text


# ------------------------------------------------------------------------------------------ running


def _distinguish_curves(figure: Figure, n_curves: int) -> None:
    # plot_learning_curves colours more than ten curves along viridis, right for a sweep but not for
    # fourteen unrelated algorithms: use tab10 with a second line style past ten instead.
    if n_curves <= 10:
        return
    from matplotlib import colormaps

    axes = figure.axes[0]
    palette = colormaps["tab10"]
    for index, (line, band) in enumerate(zip(axes.get_lines()[:n_curves], axes.collections[:n_curves], strict=True)):
        color = palette(index % 10)
        line.set_color(color)
        line.set_linestyle(("-", "--", ":")[index // 10 % 3])
        band.set_facecolor(color)
    axes.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))


def reuse_sibling_runs(specs: Sequence[RunSpec], out_dir: Path) -> int:
    """
    Copy finished runs of these specs from the other results directories beside ``out_dir``
    (e.g. ``results/figures/fig-4-1`` for ``results/figures/fig-4-22``): many figures share
    curves (vanilla DPG on 25 seeds appears in ten), and a run id fixes the result.

    :param specs: the runs wanted
    :param out_dir: the figure's results directory
    :return: the number of runs copied
    """
    parent = out_dir.parent
    if not parent.is_dir():
        return 0
    siblings = [path for path in sorted(parent.iterdir()) if path != out_dir and (path / MANIFEST).is_file()]
    copied = 0
    for spec in specs:
        target = run_file(out_dir, spec.run_id)
        if target.is_file():
            continue
        sources = (run_file(sibling, spec.run_id) for sibling in siblings)
        source = next((path for path in sources if path.is_file()), None)
        if source is not None:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
            copied += 1
    return copied


def _reproduce_one(
    recipe: FigureRecipe,
    out_dir: Path,
    seeds: int | None,
    workers: int | None,
    quick: bool,
    force: bool,
    share_runs: bool,
) -> dict[str, Any]:
    import pandas as pd

    from sb3_dpg.experiments.plotting import REFERENCE_LEVELS, curve_summary_table, format_curve_summary, plot_learning_curves
    from sb3_dpg.experiments.results import load_results

    start = time.perf_counter()
    n_seeds = recipe.seeds if seeds is None else int(seeds)
    n_trials = recipe.trials
    if quick:
        n_seeds, n_trials = min(n_seeds, QUICK_SEEDS), min(n_trials, QUICK_TRIALS)
    specs = recipe.specs(seeds=n_seeds, trials=n_trials)
    print(
        f"Figure {recipe.figure}: {recipe.title} — {recipe.env_id}, {len(recipe.curves)} curve(s) × {n_seeds} seed(s) × "
        f"{n_trials} trials = {len(specs)} runs → {out_dir}" + (" (quick: not a result)" if quick else ""),
        flush=True,
    )
    reused = 0 if force or not share_runs else reuse_sibling_runs(specs, out_dir)
    if reused:
        print(f"  {reused} finished run(s) copied from sibling results directories of {out_dir.parent}", flush=True)
    sweep = run_sweep(specs, out_dir, n_workers=workers, resume=not force, on_outcome=ProgressPrinter(every_run=False))
    outcome: dict[str, Any] = {
        "figure": recipe.figure,
        "out_dir": out_dir,
        "results": None,
        "png": None,
        "summary": None,
        "runs": len(specs),
        "completed": len(sweep.completed),
        "resumed": len(sweep.skipped),
        "copied": reused,
        "failed": len(sweep.failed) + len(sweep.not_retried),
        "seeds": n_seeds,
        "trials": n_trials,
    }
    # Only this recipe's runs (the sweep's own results.csv holds every run ever planned in out_dir),
    # labelled as this recipe labels them (a resumed or copied run keeps the label it ran under).
    frames = [
        load_results(run_file(out_dir, spec.run_id)).assign(config=spec.config)
        for spec in specs
        if run_file(out_dir, spec.run_id).is_file()
    ]
    if not frames:
        report_failures(sweep)
        print(f"Figure {recipe.figure}: every run failed, nothing to plot", file=sys.stderr, flush=True)
        return {**outcome, "wall_time": time.perf_counter() - start}
    results = pd.concat(frames, ignore_index=True)
    results_path = out_dir / COMBINED_CSV
    results.to_csv(results_path, index=False)
    references = dict(REFERENCE_LEVELS.get(recipe.env_id, {}) if recipe.reference_levels is None else recipe.reference_levels)
    png_path = out_dir / FIGURE_PNG
    title = f"Figure {recipe.figure}: {recipe.title}\n{recipe.env_id}, {n_seeds} seeds, mean ± 95% bootstrap CI"
    plot = plot_learning_curves(results, reference_levels=references, title=title)
    if not recipe.sweep:
        _distinguish_curves(plot, len(recipe.curves))
    plot.savefig(png_path, format="png")
    table = curve_summary_table(results, trials=n_trials)
    summary_path = out_dir / SUMMARY_CSV
    table.to_csv(summary_path, index=False)
    wall_time = time.perf_counter() - start
    print("Final greedy discounted return (mean, 95% bootstrap CI over seeds):")
    print(format_curve_summary(table))
    for label, value in references.items():
        print(f"  reference: {label} = {value:g}")
    print(
        f"Figure {recipe.figure}: {wall_time:.1f} s wall time ({outcome['completed']} run(s) done, "
        f"{outcome['resumed']} resumed, {outcome['failed']} failed); {png_path}, {summary_path}",
        flush=True,
    )
    report_failures(sweep)
    return {**outcome, "results": results_path, "png": png_path, "summary": summary_path, "wall_time": wall_time}


def reproduce(
    figure: str,
    out_dir: str | os.PathLike[str],
    seeds: int | None = None,
    workers: int | None = None,
    quick: bool = False,
    force: bool = False,
    share_runs: bool = True,
) -> dict[str, Any]:
    """
    Reproduce a figure: run its recipe (resumably: finished runs in ``out_dir`` are kept), then
    write ``<out_dir>/results.csv`` (this recipe's runs only), ``figure.png`` and ``summary.csv``,
    and print the summary table and the wall time.

    :param figure: a figure id (see :func:`figure_ids`) or ``"all"`` (each figure in
        ``<out_dir>/fig-<id>``, the Cart Pole figure last)
    :param out_dir: the output directory
    :param seeds: seeds per curve; default the thesis's (Toy 25, Grid World 5, Cart Pole 3)
    :param workers: parallel worker processes; default all cores
    :param quick: at most :data:`QUICK_SEEDS` seeds and :data:`QUICK_TRIALS` trials (a smoke test)
    :param force: rerun finished runs instead of resuming them (e.g. after changing a default);
        implies no ``share_runs``
    :param share_runs: first copy finished runs of the recipe from the results directories beside
        ``out_dir`` (see :func:`reuse_sibling_runs`)
    :return: for one figure: ``figure, out_dir, results, png, summary`` (paths; ``None`` when every
        run failed), ``wall_time`` (seconds), ``runs, completed, resumed, copied, failed, seeds, trials``;
        for ``"all"``: figure id → that dict, and ``"wall_time"`` → the total (see :func:`failed_runs`)
    """
    if seeds is not None and int(seeds) < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    out_dir = Path(out_dir)
    if str(figure).strip().lower() != "all":
        return _reproduce_one(get_recipe(figure), out_dir, seeds, workers, quick, force, share_runs)
    start = time.perf_counter()
    outcomes: dict[str, Any] = {}
    for figure_id, recipe in figure_recipes().items():
        outcomes[figure_id] = _reproduce_one(recipe, out_dir / f"fig-{figure_id}", seeds, workers, quick, force, share_runs)
        print()
    total = time.perf_counter() - start
    print("Wall time per figure:")
    for figure_id, outcome in outcomes.items():
        print(f"  Figure {figure_id}: {outcome['wall_time']:8.1f} s  ({outcome['runs']} runs, {outcome['failed']} failed)")
    print(f"  all: {total:.1f} s")
    outcomes["wall_time"] = total
    return outcomes


def failed_runs(outcome: Mapping[str, Any]) -> int:
    """
    :param outcome: what :func:`reproduce` returned, for one figure or for ``"all"``
    :return: the runs that failed (this call's and earlier ones left alone)
    """
    if "figure" in outcome:
        return int(outcome["failed"])
    return sum(int(value["failed"]) for value in outcome.values() if isinstance(value, Mapping))
