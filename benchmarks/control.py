"""
Control benchmark: sb3-dpg's linear policy-gradient classes against SB3's SAC and TD3 and
sb3-contrib's ARS, at matched step budgets, on classic control, MuJoCo, the thesis's MDPs at
other reward and action scales, and linear-quadratic regulators with a known optimal gain.

    python benchmarks/control.py                      # everything: results, docs/BENCHMARKS.md, plots
    python benchmarks/control.py --quick              # tiny budgets and 2 seeds, into a temporary folder
    python benchmarks/control.py --tasks lqr,Pendulum-v1 --algos NDPG,SAC --seeds 3 --workers 2
    python benchmarks/control.py --report-only        # rebuild the report from the stored runs

It needs the ``bench`` and ``plot`` extras (``pip install -e ".[bench,plot]"``: sb3-contrib, rl_zoo3,
MuJoCo, matplotlib); without MuJoCo its tasks are skipped, and the report says so.

Protocol:

- **sb3-dpg** classes run with their defaults; only the feature map is chosen per task, in the
  one table :data:`TASKS` (``policy_kwargs``). Each is built by :func:`make_sb3_dpg_model`.
- **Peers** (SAC, TD3, ARS) run with rl-zoo's hyperparameters for the env, read from the
  installed ``rl_zoo3/hyperparams/<algo>.yml`` (an entry for another version of the same env,
  e.g. ``Swimmer-v4`` for ``Swimmer-v5``, counts); where rl-zoo lists the env under no version
  they get rl-zoo's own ``default`` entry, the one rl-zoo itself falls back to (the algorithm's
  defaults plus, for TD3, Gaussian action noise 0.1; for ARS a linear policy with ``n_delta=2``,
  ``n_top=2``, ``delta_std=0.02``). The report
  names the source of every setting. rl-zoo's ``n_timesteps`` is replaced by the task's budget.
- **Budgets** are the same number of env steps for every algorithm of a task (``--budget-scale``
  scales them all). ARS updates in whole rounds of ``2 · n_delta`` episodes and may take more steps
  than the budget; the report gives the steps each algorithm took.
- **Not held out**: the shared defaults of sb3-dpg were chosen with evidence from some of these
  tasks (``scripts/check_learning_rule.py``); the report says which. ``benchmarks/held_out.py`` runs
  tasks outside the benchmark.
- **Returns** are undiscounted episode returns of the deterministic policy, from SB3's
  ``evaluate_policy`` on a separate, separately seeded env: 20 episodes at the end (the final
  return), fewer every ``budget / 10`` steps for the learning curve. A rescaled task's returns are
  divided by its reward factor, so they are in the base MDP's units.
- **Time**: wall (``perf_counter``) and CPU (``process_time``) seconds of ``learn()``, minus the
  learning-curve evaluations done inside it. Every run uses one torch thread
  (``torch.set_num_threads(1)``) and one BLAS thread (threadpoolctl): on a shared machine extra
  threads mostly wait for each other (benchmarks/README.md).
- **LQR tasks** also report the relative gain error ``‖K - K*‖_F / ‖K*‖_F`` against the Riccati
  gain at γ = 0.99: exact for sb3-dpg on bias-free linear features (``gain_of``), the
  least-squares gain of the policy's actions on 1000 start states otherwise (``fitted_gain``).
- **Aggregates**: mean over seeds ± the half-width of a 95% Student-t interval
  (``t_{0.975, n-1} · s / √n``), which, unlike a percentile bootstrap, does not shrink below the
  sampling error for the few seeds used here (5 by default; the committed report has 3).

Every run is written to ``control_results/runs/<task>/<algo>/seed<k>-<config>.json`` as it ends;
``<config>`` is a digest of the run's settings (task, budget, evaluation, hyperparameters and, for
sb3-dpg, the library's code without its docstrings and comments), so a rerun skips finished runs
and a changed setting or library reruns only what it affects. Then ``results.json``, ``runs.csv``, ``curves.csv`` and
``summary.csv`` are written beside them, the tables to ``docs/BENCHMARKS.md`` and the plots to
``docs/figures/control-<task>.png`` (with ``--out DIR``: ``DIR/control_results``,
``DIR/BENCHMARKS.md``, ``DIR/figures``).
"""

from __future__ import annotations

import argparse
import ast
import concurrent.futures
import contextlib
import copy
import csv
import dataclasses
import datetime
import functools
import hashlib
import importlib.metadata
import importlib.resources
import importlib.util
import itertools
import json
import math
import multiprocessing
import os
import platform
import re
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import scipy.stats
import stable_baselines3
import torch as th
import yaml
from sb3_contrib import ARS
from stable_baselines3 import SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecEnv, VecNormalize, sync_envs_normalization
from threadpoolctl import threadpool_limits

import sb3_dpg
from sb3_dpg import ALGORITHMS as SB3_DPG_ALGORITHMS
from sb3_dpg.common.base_class import LinearPolicyGradient
from sb3_dpg_envs.lqr import LQR, expected_cost, fitted_gain, gain_of, optimal_gain, relative_gain_error
from sb3_dpg_envs.wrappers import REGISTRATIONS as SCALED_REGISTRATIONS
from sb3_dpg_envs.wrappers import reward_factor_of

REPOSITORY = Path(__file__).resolve().parent.parent

#: Linear features of the observation, with their default baseline (quadratic in the observation).
LINEAR = dict(features="linear")
#: Linear features with the linear baseline ``[s, 1]``. Chosen on InvertedPendulum-v5 itself, whose value
#: comes from termination: NDPG reached 843 ± 184 with it and 90 ± 15 with the default quadratic
#: baseline (20k steps, seeds 0-9, ``docs/site/features.md``).
LINEAR_BASELINE = dict(features="linear", value_features="policy")
LINEAR_NO_BIAS = dict(features="linear", features_kwargs=dict(bias=False))
#: The angle from (cos θ, sin θ): a 13 × 13 RBF grid over (θ, θ̇) with wrapped distance. Chosen on Pendulum-v1
#: itself, among 9 × 9, 11 × 11, 13 × 13, 15 × 15 and 15 × 11 grids (NDPG's defaults, 100k steps).
PENDULUM_FEATURES = dict(features="rbf", features_kwargs=dict(angle_pairs=[(0, 1)], n_centres=[13, 13]))
#: The thesis's Cart Pole features, 10 RBF centres per dimension (why: :data:`CART_POLE_CHOICE`, which the report prints).
CART_POLE_FEATURES = dict(features_kwargs=dict(n_centres=10))
CART_POLE_CHOICE = (
    "10 centres per dimension are the thesis's Cart Pole features, as its figure recipes and `zoo_configs/` set "
    "them; they replaced the generic 5 per dimension (NDPG 59.5 ± 1.5) after this benchmark showed SAC at 87.9"
)
#: A linear gain (no bias) and the LQR's value shape, a quadratic form plus a constant, as the baseline.
LQR_FEATURES = dict(LINEAR_NO_BIAS, value_features="quadratic", value_features_kwargs=dict(linear_terms=False))


@dataclasses.dataclass(frozen=True)
class Task:
    """
    One benchmark task.

    :param group: ``"classic"``, ``"mujoco"``, ``"thesis"`` or ``"lqr"`` (a ``--tasks`` selector)
    :param budget: env steps of every algorithm's ``learn()`` (before ``--budget-scale``)
    :param policy_kwargs: the sb3-dpg classes' ``policy_kwargs`` (the feature map); ``{}`` keeps
        the defaults (RBF centres over the observation box)
    :param curve_episodes: evaluation episodes per learning-curve point
    :param features_chosen_here: how the feature map was chosen on this task itself, if it was (the
        report prints it next to the map, so that its numbers are labelled as tuned on the task)
    """

    group: str
    budget: int
    policy_kwargs: dict[str, Any]
    curve_episodes: int = 10
    features_chosen_here: str = ""


#: The tasks, keyed by env id: the one place where the sb3-dpg feature maps are chosen.
#: Budgets: rl-zoo's SAC/TD3 budget for Pendulum (20k), rl-zoo's SAC budget for MountainCar
#: (50k); 20k/50k for the MuJoCo tasks (a fraction of rl-zoo's 1M, to keep the peers affordable);
#: the thesis's 200 trials (one episode each) for its MDPs; 200 episodes (400 for 4-D) for the LQRs.
TASKS: dict[str, Task] = {
    "Pendulum-v1": Task(
        "classic",
        20_000,
        PENDULUM_FEATURES,
        features_chosen_here="the grid was chosen on Pendulum-v1 itself, among five, with NDPG's defaults at 100k steps",
    ),
    "MountainCarContinuous-v0": Task("classic", 50_000, dict(features_kwargs=dict(n_centres=5))),
    "InvertedPendulum-v5": Task(  # unbounded observations
        "mujoco",
        20_000,
        LINEAR_BASELINE,
        curve_episodes=5,
        features_chosen_here=(
            "the linear baseline was chosen on InvertedPendulum-v5 itself: NDPG reached 90 ± 15 with the "
            "default quadratic one and 843 ± 184 with it, 10 seeds, `scripts/check_learning_rule.py --parts 8`"
        ),
    ),
    "Swimmer-v5": Task("mujoco", 50_000, LINEAR, curve_episodes=5),
    "ToyMDP-v0": Task("thesis", 4_000, {}),
    "ToyMDPSmallReward-v0": Task("thesis", 4_000, {}),
    "ToyMDPLargeReward-v0": Task("thesis", 4_000, {}),
    "ToyMDPWideAction-v0": Task("thesis", 4_000, {}),
    "GridWorldMDP-v0": Task("thesis", 10_000, {}),
    "GridWorldMDPSmallReward-v0": Task("thesis", 10_000, {}),
    "GridWorldMDPLargeReward-v0": Task("thesis", 10_000, {}),
    "GridWorldMDPWideAction-v0": Task("thesis", 10_000, {}),
    "CartPoleMDP-v0": Task("thesis", 20_000, CART_POLE_FEATURES, features_chosen_here=CART_POLE_CHOICE),
    "CartPoleMDPSmallReward-v0": Task("thesis", 20_000, CART_POLE_FEATURES, features_chosen_here=CART_POLE_CHOICE),
    "CartPoleMDPLargeReward-v0": Task("thesis", 20_000, CART_POLE_FEATURES, features_chosen_here=CART_POLE_CHOICE),
    "CartPoleMDPWideAction-v0": Task("thesis", 20_000, CART_POLE_FEATURES, features_chosen_here=CART_POLE_CHOICE),
    "LQR1D-v0": Task("lqr", 15_000, LQR_FEATURES),
    "LQR2D-v0": Task("lqr", 15_000, LQR_FEATURES),
    "LQR4D-v0": Task("lqr", 20_000, LQR_FEATURES),
}

PEER_CLASSES: dict[str, type[BaseAlgorithm]] = {"SAC": SAC, "TD3": TD3, "ARS": ARS}


@dataclasses.dataclass(frozen=True)
class Variant:
    """
    An sb3-dpg class with its defaults but another exploration.

    :param algo: the class's name
    :param kwargs: its constructor arguments other than the defaults (``behaviour_std``, ``policy_std``)
    :param source: the runs' ``hyperparameter_source`` (part of their digest)
    :param settings: what the report's hyperparameter column says of it
    """

    algo: str
    kwargs: dict[str, Any]
    source: str
    settings: str


#: NDPG with a fixed white-noise σ_β instead of its default exploration ("model_range": σ annealed but kept as
#: wide as half the critic's distance to its maximum and as a width that grows while the critic's quadratic
#: model holds over the noise, the noise correlated over 5 % of the horizon at the start and white at the end):
#: the check that the default is no worse on a task than the best of these fixed σ.
FIXED_STD_VARIANTS: dict[str, Variant] = {
    f"NDPG σ={std:g}": Variant(
        "NDPG",
        {"behaviour_std": std},
        "sb3-dpg defaults but a fixed σ_β, TASKS features",
        "defaults, `behaviour_std` fixed",
    )
    for std in (0.1, 0.2, 0.4)
}
#: The thesis's sampling for the SPG family, on-policy from a fixed σ_π (0.5): SPG's and NSPG's default before
#: their σ_π followed the shared exploration.
SPG_ON_POLICY: dict[str, Any] = {
    name: SB3_DPG_ALGORITHMS["SPG"].thesis_settings[name] for name in ("policy_std", "behaviour_std")
}
#: SPG and NSPG with :data:`SPG_ON_POLICY`: what following the exploration changes, task by task.
ON_POLICY_VARIANTS: dict[str, Variant] = {
    f"{name} σ_π=0.5": Variant(
        name,
        SPG_ON_POLICY,
        "sb3-dpg defaults but on-policy from a fixed σ_π, TASKS features",
        "defaults, `policy_std=0.5, behaviour_std=None` (on-policy)",
    )
    for name in ("SPG", "NSPG")
}
VARIANTS: dict[str, Variant] = {**FIXED_STD_VARIANTS, **ON_POLICY_VARIANTS}
#: The algorithms whose plotted curves carry their CI band: the classes of the shared step rule and critic, and the
#: peers; the thesis's adaptive-step classes and the variants are drawn as dotted lines.
BANDED_ALGORITHMS: tuple[str, ...] = ("DPG", "NDPG", "SPG", "NSPG", *PEER_CLASSES)
ALGORITHM_NAMES: tuple[str, ...] = (
    *SB3_DPG_ALGORITHMS,
    *FIXED_STD_VARIANTS,
    *ON_POLICY_VARIANTS,
    *PEER_CLASSES,
)
ALGORITHM_GROUPS: dict[str, tuple[str, ...]] = {
    "sb3-dpg": tuple(SB3_DPG_ALGORITHMS),
    "fixed-std": tuple(FIXED_STD_VARIANTS),
    "spg-on-policy": tuple(ON_POLICY_VARIANTS),
    "peers": tuple(PEER_CLASSES),
    "all": ALGORITHM_NAMES,
}

#: Seeds of the full run.
DEFAULT_SEEDS = 5
#: The tasks of this benchmark that the evidence for sb3-dpg's shared defaults came from (the parts of
#: ``scripts/check_learning_rule.py``): stated in the report, since these tasks are not held out for them.
CHOSEN_ON = (
    "the critic's first discount on LQR2D-v0 (part 1); the trust region's averaging on ToyMDP-v0 and the LQRs "
    "(parts 2, 3), and its mean of the iterates on Pendulum-v1, ToyMDP-v0, CartPoleMDP-v0, "
    "MountainCarContinuous-v0, InvertedPendulum-v5, Swimmer-v5, LQR4D-v0 and the random LQR-v0 (part 12); "
    "Kesten's rule and the radius decay on Pendulum-v1 (part 4); the adaptive exploration on Swimmer-v5, "
    "MountainCarContinuous-v0 and InvertedPendulum-v5 (part 5); the critic's actions, instruments and baseline on"
    " LQR4D-v0, InvertedPendulum-v5, Swimmer-v5, MountainCarContinuous-v0, Pendulum-v1 and the 1-D and 2-D LQRs "
    "(parts 6-8); SPG's and NSPG's σ_π following the exploration on the three LQRs, ToyMDP-v0, GridWorldMDP-v0, "
    "CartPoleMDP-v0, MountainCarContinuous-v0, InvertedPendulum-v5, Swimmer-v5 and Pendulum-v1 (part 10), and "
    "their samples fitted unweighted on the same tasks (part 11); the critic's constant outside the ridge on "
    "LQR4D-v0 held at its optimum (part 9) and on LQR4D-v0, the random LQR-v0, Pendulum-v1, ToyMDP-v0, "
    "GridWorldMDP-v0, CartPoleMDP-v0, MountainCarContinuous-v0, InvertedPendulum-v5 and Swimmer-v5 (part 13); "
    "the model-range exploration on the four LQRs and the same seven tasks (part 16); the trust region's "
    "earlier averaging once the exploration holds σ at its widest on the four LQRs, and its averaging from 0.3 of "
    "every run on them and the same seven tasks (part 17)"
)
#: Learning-curve points after the one at step 0.
CURVE_POINTS = 10
#: Episodes of the final evaluation.
FINAL_EPISODES = 20
#: Envs of one evaluation VecEnv (episodes are spread over them; the policy acts on a batch).
EVAL_ENVS = 5
#: Evaluation envs are seeded with the run's seed plus this.
EVAL_SEED_OFFSET = 10_000
#: Discount of the Riccati gain K* the LQR gain errors are measured against (sb3-dpg's and SAC's γ).
LQR_GAMMA = 0.99
#: Start states on which the gain of a non-linear (or non-sb3-dpg) policy is fitted.
GAIN_FIT_STATES = 1000
#: Quick mode: budget scale, seeds, curve points and episodes, final episodes, and a floor on budgets.
QUICK = dict(budget_scale=0.05, seeds=2, curve_points=2, curve_episodes=2, final_episodes=5)
MIN_BUDGET = 200
#: rl-zoo hyperparameters that need wrappers or callbacks this benchmark does not build.
UNSUPPORTED_ZOO_KEYS = ("env_wrapper", "vec_env_wrapper", "frame_stack", "callback", "env_kwargs", "monitor_kwargs")


# ----------------------------------------------------------------------------------------------
# Hyperparameters
# ----------------------------------------------------------------------------------------------


def _env_name_and_version(env_id: str) -> tuple[str, int | None]:
    match = re.fullmatch(r"(.+)-v(\d+)", env_id)
    return (match.group(1), int(match.group(2))) if match else (env_id, None)


@functools.cache
def _zoo_file(algo: str) -> dict[str, Any]:
    """:return: the entries of the installed ``rl_zoo3/hyperparams/<algo>.yml`` (read once; callers copy what they use)"""
    return yaml.safe_load((importlib.resources.files("rl_zoo3") / "hyperparams" / f"{algo}.yml").read_text())


def zoo_entry(algo: str, env_id: str) -> tuple[dict[str, Any], str]:
    """
    rl-zoo's hyperparameters of ``algo`` for ``env_id``, as written in its YAML file.

    :param algo: ``"SAC"``, ``"TD3"`` or ``"ARS"``
    :param env_id: the task's env id
    :return: the entry, and where it came from: ``"rl-zoo <id>"``, ``"rl-zoo <other version>
        (for <id>)"`` or ``"rl-zoo default (no entry for <id>)"``
    """
    entries = _zoo_file(algo.lower())
    if env_id in entries:
        return dict(entries[env_id]), f"rl-zoo {env_id}"
    name, _ = _env_name_and_version(env_id)
    versions = [key for key in entries if _env_name_and_version(key)[0] == name and _env_name_and_version(key)[1] is not None]
    if versions:
        newest = max(versions, key=lambda key: _env_name_and_version(key)[1])
        return dict(entries[newest]), f"rl-zoo {newest} (for {env_id})"
    return dict(entries["default"]), f"rl-zoo default (no entry for {env_id})"


def _python_literal(text: str) -> Any:
    """Evaluate one of rl-zoo's ``"dict(...)"`` strings, with only ``dict`` and ``torch.nn`` in scope."""
    return eval(text, {"__builtins__": {}, "dict": dict, "nn": th.nn})


@dataclasses.dataclass
class PeerSettings:
    """
    A peer's constructor arguments and env set-up, from an rl-zoo entry.

    :param policy: the policy name
    :param model_kwargs: the other constructor arguments (schedules and noise built)
    :param n_envs: training envs
    :param normalize_kwargs: ``VecNormalize`` arguments, or ``None`` for no normalisation
    """

    policy: str
    model_kwargs: dict[str, Any]
    n_envs: int
    normalize_kwargs: dict[str, Any] | None


def peer_settings(entry: dict[str, Any], action_dim: int) -> PeerSettings:
    """
    Turn an rl-zoo entry into constructor arguments as rl-zoo's ``ExperimentManager`` does:
    ``lin_<x>`` schedules, ``policy_kwargs`` strings, ``normalize``, action noise; ``n_timesteps``
    is dropped (the task's budget replaces it).

    :param entry: the entry (see :func:`zoo_entry`)
    :param action_dim: the env's action dimension (for the action noise)
    :return: the settings
    """
    kwargs = dict(entry)
    unsupported = [key for key in UNSUPPORTED_ZOO_KEYS if key in kwargs]
    if unsupported:
        raise NotImplementedError(f"rl-zoo settings {unsupported} are not supported by this benchmark")
    kwargs.pop("n_timesteps", None)
    policy = kwargs.pop("policy")
    n_envs = int(kwargs.pop("n_envs", 1))
    for key in ("learning_rate", "clip_range", "clip_range_vf", "delta_std"):
        if isinstance(kwargs.get(key), str):
            schedule, initial = kwargs[key].split("_")
            if schedule != "lin":
                raise NotImplementedError(f"rl-zoo schedule {kwargs[key]!r}")
            kwargs[key] = LinearSchedule(float(initial), 0.0, 1.0)  # value = initial × progress remaining
    for key in ("policy_kwargs", "replay_buffer_kwargs"):
        if isinstance(kwargs.get(key), str):
            kwargs[key] = _python_literal(kwargs[key])
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    normalize = kwargs.pop("normalize", False)
    normalize_kwargs = None
    if normalize:
        normalize_kwargs = _python_literal(normalize) if isinstance(normalize, str) else {}
        if "gamma" in kwargs:
            normalize_kwargs["gamma"] = kwargs["gamma"]
    noise_type = kwargs.pop("noise_type", None)
    noise_std = kwargs.pop("noise_std", None)
    if noise_type is not None:
        noise_class = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}[noise_type.strip()]
        kwargs["action_noise"] = noise_class(mean=np.zeros(action_dim), sigma=float(noise_std) * np.ones(action_dim))
    return PeerSettings(policy, kwargs, n_envs, normalize_kwargs)


def make_sb3_dpg_model(
    algo_class: type[LinearPolicyGradient], env: VecEnv, hyperparameters: dict[str, Any], seed: int
) -> LinearPolicyGradient:
    """
    An sb3-dpg model with the class's defaults and the task's feature map.

    The benchmark evaluates through its own callback, the same for every algorithm (no
    ``GreedyEvalCallback``).

    :param algo_class: the sb3-dpg class
    :param env: the training env
    :param hyperparameters: the task's ``policy_kwargs`` (:data:`TASKS`) and, for a run of
        :data:`VARIANTS`, its ``behaviour_std``
    :param seed: the run's seed
    :return: the model
    """
    return algo_class(env, **copy.deepcopy(hyperparameters), seed=seed)


def make_peer_model(algo: str, env: VecEnv, settings: PeerSettings, seed: int) -> BaseAlgorithm:
    """
    :param algo: ``"SAC"``, ``"TD3"`` or ``"ARS"``
    :param env: the training env (already normalised if the settings say so)
    :param settings: from :func:`peer_settings`
    :param seed: the run's seed
    :return: the model
    """
    return PEER_CLASSES[algo](settings.policy, env, seed=seed, device="cpu", verbose=0, **settings.model_kwargs)


# ----------------------------------------------------------------------------------------------
# One run
# ----------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class RunSpec:
    """
    Everything one run needs; its digest names the result file.

    :param task: the env id (a key of :data:`TASKS`)
    :param algo: a name of :data:`ALGORITHM_NAMES`
    :param seed: the seed
    :param budget: env steps
    :param eval_every: env steps between learning-curve points
    :param curve_episodes: episodes per learning-curve point
    :param final_episodes: episodes of the final evaluation
    :param hyperparameters: the sb3-dpg ``policy_kwargs`` or the peer's rl-zoo entry (JSON-able)
    :param hyperparameter_source: where the hyperparameters come from
    :param library_digest: digest of sb3-dpg's source (sb3-dpg runs) or SB3's version (peers)
    """

    task: str
    algo: str
    seed: int
    budget: int
    eval_every: int
    curve_episodes: int
    final_episodes: int
    hyperparameters: dict[str, Any]
    hyperparameter_source: str
    library_digest: str

    @property
    def digest(self) -> str:
        """:return: 10 hex digits identifying the run's settings"""
        text = json.dumps(dataclasses.asdict(self), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:10]

    def path(self, results_dir: Path) -> Path:
        """:return: the run's result file"""
        return results_dir / "runs" / self.task / self.algo / f"seed{self.seed}-{self.digest}.json"


class LearningCurve(BaseCallback):
    """
    Evaluate the deterministic policy at step 0 and whenever another ``eval_every`` env steps
    have passed, and keep the training time spent so far with the evaluations' time taken out.

    :param evaluate: ``n_episodes -> episode returns`` of the current policy
    :param eval_every: env steps between evaluations
    :param n_episodes: episodes per evaluation
    """

    def __init__(self, evaluate: Callable[[int], np.ndarray], eval_every: int, n_episodes: int) -> None:
        super().__init__()
        self.evaluate = evaluate
        self.eval_every = eval_every
        self.n_episodes = n_episodes
        self.points: list[dict[str, float]] = []
        self.eval_wall = self.eval_cpu = 0.0
        self._start = (0.0, 0.0)
        self._next = 0

    def _on_training_start(self) -> None:
        self._start = (time.perf_counter(), time.process_time())
        self._record()

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._record()
        return True

    def _record(self) -> None:
        wall, cpu = time.perf_counter(), time.process_time()
        returns = self.evaluate(self.n_episodes)
        self.points.append(
            {
                "timesteps": int(self.num_timesteps),
                "train_wall_s": wall - self._start[0] - self.eval_wall,
                "train_cpu_s": cpu - self._start[1] - self.eval_cpu,
                "return_mean": float(np.mean(returns)),
                "return_std": float(np.std(returns)),
            }
        )
        self.eval_wall += time.perf_counter() - wall
        self.eval_cpu += time.process_time() - cpu
        self._next = (self.num_timesteps // self.eval_every + 1) * self.eval_every


def _lqr_gain_record(model: BaseAlgorithm, env_id: str, train_env: VecEnv, seed: int) -> dict[str, Any]:
    """:return: the gain the model applies, ``K*`` and the relative error, for an LQR task"""
    lqr = gym.make(env_id).unwrapped
    assert isinstance(lqr, LQR)
    optimum = optimal_gain(lqr, LQR_GAMMA).gain
    gain, kind = None, "fitted"
    if isinstance(model, LinearPolicyGradient):
        with contextlib.suppress(ValueError):  # not bias-free linear features: fit the gain instead
            gain, kind = gain_of(model), "exact"
    if gain is None:
        normalize = train_env.normalize_obs if isinstance(train_env, VecNormalize) else (lambda obs: obs)
        states = lqr.sample_initial_states(GAIN_FIT_STATES, np.random.default_rng(seed + EVAL_SEED_OFFSET))
        gain = fitted_gain(lambda s: model.predict(normalize(s.astype(np.float32)), deterministic=True)[0], states)
    return {
        "gain": np.asarray(gain).tolist(),
        "gain_kind": kind,
        "optimal_gain": optimum.tolist(),
        "gain_error": relative_gain_error(gain, optimum),
    }


def run_one(spec: RunSpec, results_dir: Path) -> dict[str, Any]:
    """
    Train one algorithm on one task with one seed, evaluate it, and write the result file.

    :param spec: the run
    :param results_dir: the ``control_results`` folder
    :return: the result record (also written to ``spec.path(results_dir)``)
    """
    warnings.simplefilter("ignore")  # diverging step sizes and SB3's VecEnv notes would drown the progress lines
    th.set_num_threads(1)
    reward_factor = reward_factor_of(spec.task)
    with threadpool_limits(limits=1):
        is_peer = spec.algo in PEER_CLASSES
        action_dim = int(np.prod(gym.make(spec.task).action_space.shape))
        settings = peer_settings(spec.hyperparameters, action_dim) if is_peer else None
        n_envs = settings.n_envs if settings else 1
        train_env: VecEnv = make_vec_env(spec.task, n_envs=n_envs, seed=spec.seed)
        eval_env: VecEnv = make_vec_env(spec.task, n_envs=EVAL_ENVS, seed=spec.seed + EVAL_SEED_OFFSET)
        if settings is not None and settings.normalize_kwargs is not None:
            train_env = VecNormalize(train_env, **settings.normalize_kwargs)
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False, norm_obs=train_env.norm_obs)
        if settings is not None:
            model = make_peer_model(spec.algo, train_env, settings, spec.seed)
        else:
            class_name = spec.algo.split(" ")[0]  # a class name, then the variant's label ("NDPG σ=0.4")
            model = make_sb3_dpg_model(SB3_DPG_ALGORITHMS[class_name], train_env, spec.hyperparameters, spec.seed)

        def evaluate(n_episodes: int) -> np.ndarray:
            if isinstance(train_env, VecNormalize):
                sync_envs_normalization(train_env, eval_env)
            returns, _ = evaluate_policy(model, eval_env, n_episodes, deterministic=True, return_episode_rewards=True)
            return np.asarray(returns, dtype=np.float64) / reward_factor

        curve = LearningCurve(evaluate, spec.eval_every, spec.curve_episodes)
        wall, cpu = time.perf_counter(), time.process_time()
        model.learn(spec.budget, callback=curve)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        final_returns = evaluate(spec.final_episodes)
        record: dict[str, Any] = {
            **dataclasses.asdict(spec),
            "config": spec.digest,
            "family": "peer" if is_peer else "sb3-dpg",
            "timesteps": int(model.num_timesteps),
            "reward_factor": reward_factor,
            "final_return_mean": float(np.mean(final_returns)),
            "final_return_std": float(np.std(final_returns)),
            "final_returns": final_returns.tolist(),
            "wall_s": wall - curve.eval_wall,
            "cpu_s": cpu - curve.eval_cpu,
            "eval_wall_s": curve.eval_wall,
            "torch_threads": th.get_num_threads(),
            "packages_digest": packages_digest(),
            "curve": curve.points,
        }
        if spec.task in TASKS and TASKS[spec.task].group == "lqr":  # held_out.py runs tasks of its own
            record.update(_lqr_gain_record(model, spec.task, train_env, spec.seed))
    path = spec.path(results_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(".tmp")
    temporary.write_text(json.dumps(record, indent=1) + "\n")
    temporary.replace(path)  # a run interrupted while writing leaves no result file, so it reruns
    return record


def run_or_fail(spec: RunSpec, results_dir: Path) -> dict[str, Any] | None:
    """:func:`run_one`, with a failure written as a traceback next to where the result would be (then ``None``)"""
    try:
        return run_one(spec, results_dir)
    except Exception:  # one broken run must not stop the others
        failure = spec.path(results_dir).with_suffix(".failed.txt")
        failure.parent.mkdir(parents=True, exist_ok=True)
        failure.write_text(traceback.format_exc())
        return None


# ----------------------------------------------------------------------------------------------
# Planning
# ----------------------------------------------------------------------------------------------


def mujoco_available() -> bool:
    """:return: whether gymnasium's MuJoCo envs can be built (the ``mujoco`` extra)"""
    return importlib.util.find_spec("mujoco") is not None


def select(text: str, names: Sequence[str], groups: dict[str, Sequence[str]], what: str) -> list[str]:
    """
    :param text: comma-separated names or group names
    :param names: the valid names, in report order
    :param groups: group name -> names
    :param what: ``"task"`` or ``"algorithm"``, for the error message
    :return: the selected names, in the order of ``names``
    """
    chosen: set[str] = set()
    for item in (part.strip() for part in text.split(",") if part.strip()):
        if item in groups:
            chosen.update(groups[item])
        elif item in names:
            chosen.add(item)
        else:
            raise SystemExit(f"Unknown {what} {item!r}: choose from {', '.join([*groups, *names])}")
    return [name for name in names if name in chosen]


def task_groups() -> dict[str, tuple[str, ...]]:
    """:return: ``--tasks`` group name -> env ids (``all`` included)"""
    groups: dict[str, tuple[str, ...]] = {"all": tuple(TASKS)}
    for env_id, task in TASKS.items():
        groups[task.group] = (*groups.get(task.group, ()), env_id)
    return groups


def _code_without_docstrings(source: str) -> str:
    """:return: the syntax tree of ``source`` without its docstrings (comments are not in the tree)"""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                node.body = node.body[1:] or [ast.Pass()]
    return ast.dump(tree)


@functools.cache
def sb3_dpg_source_digest() -> str:
    """
    :return: a digest of the code of the sb3-dpg package and the env package, so a change of what a
        run executes reruns its runs; docstrings and comments do not count
    """
    digest = hashlib.sha256()
    for root in (Path(sb3_dpg.__file__).parent, Path(sys.modules["sb3_dpg_envs"].__file__).parent):
        for path in sorted(root.rglob("*.py")):
            digest.update(path.relative_to(root.parent).as_posix().encode())
            digest.update(_code_without_docstrings(path.read_text(encoding="utf-8")).encode())
    return f"sb3-dpg {sb3_dpg.__version__} {digest.hexdigest()[:12]}"


def plan(
    tasks: Iterable[str],
    algos: Iterable[str],
    seeds: int,
    budget_scale: float,
    curve_points: int,
    curve_episodes: int | None,
    final_episodes: int,
    code_digest: str | None = None,
) -> list[RunSpec]:
    """
    :param code_digest: the sb3-dpg source digest whose runs to plan (default: the current source's)
    :return: the runs, seed by seed (so an interrupted benchmark has every algorithm on its first seeds)
    """
    sb3_dpg_digest = sb3_dpg_source_digest() if code_digest is None else code_digest
    peer_digest = f"stable-baselines3 {stable_baselines3.__version__}"
    specs = []
    for seed in range(seeds):
        for env_id in tasks:
            task = TASKS[env_id]
            budget = max(MIN_BUDGET, round(task.budget * budget_scale))
            for algo in algos:
                if algo in PEER_CLASSES:
                    hyperparameters, source = zoo_entry(algo, env_id)
                    digest = peer_digest
                elif algo in VARIANTS:
                    variant = VARIANTS[algo]
                    hyperparameters = {"policy_kwargs": task.policy_kwargs, **variant.kwargs}
                    source, digest = variant.source, sb3_dpg_digest
                else:
                    hyperparameters = {"policy_kwargs": task.policy_kwargs}
                    source, digest = "sb3-dpg defaults, TASKS features", sb3_dpg_digest
                specs.append(
                    RunSpec(
                        task=env_id,
                        algo=algo,
                        seed=seed,
                        budget=budget,
                        eval_every=max(1, budget // curve_points),
                        curve_episodes=curve_episodes or task.curve_episodes,
                        final_episodes=final_episodes,
                        hyperparameters=hyperparameters,
                        hyperparameter_source=source,
                        library_digest=digest,
                    )
                )
    return specs


def stored_records(specs: Sequence[RunSpec], results_dir: Path) -> tuple[list[dict[str, Any]], list[RunSpec]]:
    """:return: the records of the ``specs`` that have a result file, in their order, and the specs that have none"""
    records, missing = [], []
    for spec in specs:
        path = spec.path(results_dir)
        if path.exists():
            records.append(json.loads(path.read_text()))
        else:
            missing.append(spec)
    return records, missing


def execute(specs: list[RunSpec], results_dir: Path, workers: int) -> tuple[list[dict[str, Any]], int, int]:
    """
    Run what has no result file yet (in ``workers`` spawned processes when more than one).

    :return: the records of all ``specs`` that have one, and the numbers of runs skipped and failed
    """
    # Keyed by position: a RunSpec holds dicts, so it cannot be a key itself.
    records: dict[int, dict[str, Any]] = {}
    pending: list[tuple[int, RunSpec]] = []
    for index, spec in enumerate(specs):
        path = spec.path(results_dir)
        if path.exists():
            records[index] = json.loads(path.read_text())
        else:
            pending.append((index, spec))
    skipped, failed = len(specs) - len(pending), 0
    print(f"{len(specs)} runs: {skipped} already done, {len(pending)} to run on {workers} worker(s)", flush=True)

    def report(index: int, record: dict[str, Any] | None, done: int) -> None:
        nonlocal failed
        spec = specs[index]
        prefix = f"[{done}/{len(pending)}] {spec.task} {spec.algo} seed {spec.seed}:"
        if record is None:
            failed += 1
            print(f"{prefix} FAILED, see {spec.path(results_dir).with_suffix('.failed.txt')}", flush=True)
            return
        records[index] = record
        gain = f", gain error {record['gain_error']:.3g}" if "gain_error" in record else ""
        times = f"{record['wall_s']:.1f} s wall, {record['cpu_s']:.1f} s CPU"
        print(f"{prefix} return {record['final_return_mean']:.4g}{gain}, {times}", flush=True)

    if workers <= 1:
        for done, (index, spec) in enumerate(pending, 1):
            report(index, run_or_fail(spec, results_dir), done)
    else:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = {pool.submit(run_or_fail, spec, results_dir): index for index, spec in pending}
            for done, future in enumerate(concurrent.futures.as_completed(futures), 1):
                report(futures[future], future.result(), done)
    return [records[index] for index in sorted(records)], skipped, failed


# ----------------------------------------------------------------------------------------------
# Aggregation
# ----------------------------------------------------------------------------------------------


def mean_and_ci(values: Sequence[float], confidence: float = 0.95) -> tuple[float, float]:
    """
    :param values: one value per seed
    :param confidence: coverage of the interval
    :return: the mean and the half-width of the Student-t interval ``t_{(1+c)/2, n-1} · s / √n``
        (NaN for a single value)
    """
    values = np.asarray(values, dtype=np.float64)
    mean = float(np.mean(values))
    if values.size < 2:
        return mean, float("nan")
    quantile = float(scipy.stats.t.ppf((1.0 + confidence) / 2.0, values.size - 1))
    return mean, quantile * float(np.std(values, ddof=1)) / math.sqrt(values.size)


def summarise(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """:return: one row per (task, algorithm): final return, gain error, times, over seeds"""
    rows = []
    for (task, algo), group in _group(records, ("task", "algo")).items():
        mean, ci = mean_and_ci([record["final_return_mean"] for record in group])
        row = {
            "task": task,
            "algo": algo,
            "family": group[0]["family"],
            "budget": group[0]["budget"],
            "seeds": len(group),
            "final_return_mean": mean,
            "final_return_ci95": ci,
            "wall_s_mean": float(np.mean([record["wall_s"] for record in group])),
            "cpu_s_mean": float(np.mean([record["cpu_s"] for record in group])),
            "hyperparameter_source": group[0]["hyperparameter_source"],
        }
        if "gain_error" in group[0]:
            row["gain_error_mean"], row["gain_error_ci95"] = mean_and_ci([record["gain_error"] for record in group])
            row["gain_kind"] = group[0]["gain_kind"]
        rows.append(row)
    return rows


def _group(records: Iterable[dict[str, Any]], keys: tuple[str, ...]) -> dict[tuple[Any, ...], list[dict[str, Any]]]:
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for record in records:
        groups.setdefault(tuple(record[key] for key in keys), []).append(record)
    return groups


def curve_statistics(group: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """
    :param group: the runs of one (task, algorithm), one per seed
    :return: per curve point (up to the shortest curve): mean timesteps, mean training wall
        seconds, mean return and its 95% CI half-width over seeds
    """
    length = min(len(record["curve"]) for record in group)
    columns: dict[str, list[float]] = {"timesteps": [], "train_wall_s": [], "return_mean": [], "return_ci95": []}
    for index in range(length):
        points = [record["curve"][index] for record in group]
        mean, ci = mean_and_ci([point["return_mean"] for point in points])
        columns["timesteps"].append(float(np.mean([point["timesteps"] for point in points])))
        columns["train_wall_s"].append(float(np.mean([point["train_wall_s"] for point in points])))
        columns["return_mean"].append(mean)
        columns["return_ci95"].append(0.0 if math.isnan(ci) else ci)
    return {key: np.asarray(value) for key, value in columns.items()}


def lqr_references(env_id: str) -> dict[str, float]:
    """:return: the exact expected return of ``K*`` and of the zero policy over the task's horizon (no action box)"""
    lqr = gym.make(env_id)
    horizon = int(lqr.spec.max_episode_steps)
    optimum = optimal_gain(lqr, LQR_GAMMA).gain
    return {
        "K*": -expected_cost(lqr, optimum, gamma=1.0, horizon=horizon),
        "a = 0": -expected_cost(lqr, np.zeros_like(optimum), gamma=1.0, horizon=horizon),
    }


# ----------------------------------------------------------------------------------------------
# Output
# ----------------------------------------------------------------------------------------------


def write_tables(
    records: list[dict[str, Any]], summary: list[dict[str, Any]], results_dir: Path, meta: dict[str, Any]
) -> None:
    """Write ``results.json``, ``runs.csv``, ``curves.csv`` and ``summary.csv``."""
    results_dir.mkdir(parents=True, exist_ok=True)
    (results_dir / "results.json").write_text(json.dumps({"meta": meta, "summary": summary, "runs": records}, indent=1) + "\n")
    run_columns = [
        "task",
        "algo",
        "family",
        "seed",
        "budget",
        "timesteps",
        "reward_factor",
        "final_return_mean",
        "final_return_std",
        "wall_s",
        "cpu_s",
        "eval_wall_s",
        "gain_error",
        "gain_kind",
        "hyperparameter_source",
        "config",
    ]
    _write_csv(results_dir / "runs.csv", run_columns, records)
    curve_rows = [
        {"task": record["task"], "algo": record["algo"], "seed": record["seed"], **point}
        for record in records
        for point in record["curve"]
    ]
    _write_csv(
        results_dir / "curves.csv",
        ["task", "algo", "seed", "timesteps", "train_wall_s", "train_cpu_s", "return_mean", "return_std"],
        curve_rows,
    )
    summary_columns = list(dict.fromkeys(key for row in summary for key in row))
    _write_csv(results_dir / "summary.csv", summary_columns, summary)


def _write_csv(path: Path, columns: list[str], rows: Iterable[dict[str, Any]]) -> None:
    with path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def figure_name(env_id: str) -> str:
    """:return: the file name of a task's plot"""
    return f"control-{env_id}.png"


def plot_task(env_id: str, records: list[dict[str, Any]], algos: Sequence[str], path: Path) -> None:
    """
    Return against env steps and against training wall time, mean over seeds, one line per algorithm;
    the 95% CI as a band for :data:`BANDED_ALGORITHMS` (a band for every algorithm would hide the lines).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _group((record for record in records if record["task"] == env_id), ("algo",))
    figure, (by_steps, by_time) = plt.subplots(1, 2, figsize=(12, 4.5))
    palette = plt.get_cmap("tab20")
    # The dark shades of tab20 for the banded curves, the light ones for the dotted: those stand out.
    dark, light = (itertools.cycle([palette(index) for index in range(first, 20, 2)]) for first in (0, 1))
    spread: list[float] = []
    for algo in (algo for algo in algos if (algo,) in groups):
        stats = curve_statistics(groups[(algo,)])
        banded = algo in BANDED_ALGORITHMS
        style = "--" if algo in PEER_CLASSES else "-" if banded else ":"
        colour = next(dark if banded else light)
        low, high = stats["return_mean"] - stats["return_ci95"], stats["return_mean"] + stats["return_ci95"]
        spread.extend(stats["return_mean"])
        label = f"{algo} ({len(groups[(algo,)])} seeds{'' if banded else ', no CI band'})"
        for axes, x in ((by_steps, stats["timesteps"]), (by_time, np.maximum(stats["train_wall_s"], 1e-3))):
            axes.plot(x, stats["return_mean"], style, color=colour, label=label, linewidth=1.5 if banded else 1.0)
            if banded:
                axes.fill_between(x, low, high, color=colour, alpha=0.15, linewidth=0)
    if TASKS[env_id].group == "lqr":
        for (label, level), line in zip(lqr_references(env_id).items(), (":", "-."), strict=True):
            for axes in (by_steps, by_time):
                axes.axhline(level, color="black", linestyle=line, linewidth=1, label=f"{label} (exact)")
            spread.append(level)
    _set_return_axis((by_steps, by_time), np.asarray(spread))
    by_steps.set_xlabel("env steps")
    by_time.set_xlabel("training wall time (s, log)")
    by_time.set_xscale("log")
    factor = reward_factor_of(env_id)
    ylabel = "return (deterministic policy)" + (f", ÷ {factor:g}" if factor != 1.0 else "")
    by_steps.set_ylabel(ylabel)
    by_steps.set_title(f"{env_id}: return vs env steps")
    by_time.set_title(f"{env_id}: return vs training wall time")
    by_time.legend(fontsize=7, loc="best")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)
    plt.close(figure)


def _set_return_axis(axes_pair: Sequence[Any], levels: np.ndarray) -> None:
    """
    Fit the y-axis to the mean curves and reference levels (the CI bands of a few seeds may reach
    far beyond); a symmetric-log axis when they span more than two orders of magnitude, where a
    diverged run would flatten every other curve.
    """
    levels = levels[np.isfinite(levels)]
    if levels.size == 0:
        return
    low, high = float(levels.min()), float(levels.max())
    magnitudes = np.abs(levels)
    symlog = magnitudes.max() > 100 * max(float(np.median(magnitudes)), 1e-12)
    if symlog:
        low, high = low * 3 if low < 0 else low / 3, high / 3 if high < 0 else high * 3
    else:
        pad = 0.05 * (high - low) or 0.05 * max(abs(high), 1.0)
        low, high = low - pad, high + pad
    for axes in axes_pair:
        if symlog:
            axes.set_yscale("symlog", linthresh=max(float(np.median(magnitudes)), 1e-6))
        axes.set_ylim(low, high)


def _format(mean: float, ci: float, digits: int = 4) -> str:
    if math.isnan(ci):
        return f"{mean:.{digits}g}"
    return f"{mean:.{digits}g} ± {ci:.2g}"


def _hyperparameter_text(record: dict[str, Any]) -> str:
    settings = {key: value for key, value in record["hyperparameters"].items() if key != "n_timesteps"}
    return ", ".join(f"{key}={value}" for key, value in settings.items()) or "—"


def report(
    records: list[dict[str, Any]],
    summary: list[dict[str, Any]],
    tasks: Sequence[str],
    algos: Sequence[str],
    meta: dict[str, Any],
) -> str:
    """:return: the markdown of BENCHMARKS.md"""
    m = meta["machine"]
    total_run_s = sum(record["wall_s"] + record["eval_wall_s"] for record in records)
    lines = [
        "# Control benchmark",
        "",
        f"Generated by `{meta['command']}` on {meta['date']} ({m['cpu']}, {m['cores']} cores, load average "
        f"{m['load_average_at_start'][0]:.1f} at start; Python {m['python']}, torch {m['torch']}, SB3 "
        f"{m['stable_baselines3']}, sb3-contrib {m['sb3_contrib']}, rl_zoo3 {m['rl_zoo3']}, sb3-dpg {m['sb3_dpg']}). "
        f"This invocation took {meta['runtime_s'] / 60:.1f} min ({meta['runs_done']} runs done, {meta['runs_skipped']} "
        f"found done, {meta['runs_failed']} failed); the {meta['runs_reported']} runs reported took "
        f"{total_run_s / 60:.1f} min of wall time in all. {environments_sentence(records)} "
        "Data: `control_results/` (`results.json`, `runs.csv`, `curves.csv`, `summary.csv`).",
        "",
        "## Protocol",
        "",
        "- sb3-dpg classes: their defaults, no `GreedyEvalCallback` (the benchmark evaluates every algorithm alike); "
        "the feature map per task from `TASKS` in "
        "`benchmarks/control.py` (`{}` = RBF centres over the observation box). The adaptive classes (ADPG, ANDPG, "
        "ASPG, ANSPG) are the thesis's Matsubara step, whose `c` is in units of the return, with its exploration and "
        "critic. SPG and NSPG collect with DPG's default exploration and their σ_π follows its σ. Variants: NDPG "
        "with a fixed white σ_β (`NDPG σ=…`); SPG and NSPG on-policy from a fixed σ_π = 0.5 (`… σ_π=0.5`), as the "
        "thesis samples.",
        "- SAC, TD3 (SB3) and ARS (sb3-contrib): rl-zoo's hyperparameters for the env where rl-zoo has them (an "
        "entry for another version of the env counts), otherwise rl-zoo's `default` entry; the source is given per "
        "row. rl-zoo's `n_timesteps` is replaced by the task's budget, the same for every algorithm of a task.",
        f"- Final return: mean undiscounted return of the deterministic policy over {meta['final_episodes']} episodes "
        f"(SB3 `evaluate_policy`, {EVAL_ENVS} evaluation envs seeded apart from training); rescaled tasks divided by "
        "their reward factor (base-MDP units). Learning curves: the same, every budget / "
        f"{meta['curve_points']} steps, with fewer episodes (see the curve file).",
        "- Mean over seeds ± half-width of the 95% Student-t interval (`t_{0.975, n-1} s / √n`).",
        "- Wall and CPU (`process_time`) seconds of `learn()`, minus the learning-curve evaluations inside it; one "
        "torch thread (`torch.set_num_threads(1)`) and one BLAS thread per run "
        + (
            f"({meta['workers']} worker process(es) at a time)."
            if meta.get("workers")
            else "(as many worker processes at a time as the invocations that made the runs chose; CPU time does not "
            "depend on it, wall time does)."
        ),
        f"- LQR: gain error `‖K − K*‖_F / ‖K*‖_F` against the Riccati gain at γ = {LQR_GAMMA}; *exact* for sb3-dpg on "
        f"bias-free linear features, *fitted* (least squares on {GAIN_FIT_STATES} start states) otherwise. The "
        "reference returns are exact expectations over the task's horizon without the action box.",
        "- Steps: the env steps each algorithm took, mean over seeds. ARS updates in whole rounds of `2 · n_delta` "
        "episodes, so it can take more than the budget (one round of HalfCheetah's is 64,000 steps).",
        "- Not held out: sb3-dpg's shared defaults were chosen with evidence from some of these tasks "
        f"(`python scripts/check_learning_rule.py`): {CHOSEN_ON}. `benchmarks/held_out.py` runs NDPG on MuJoCo tasks "
        "outside the benchmark.",
    ]
    if meta.get("skipped_tasks"):
        skipped = ", ".join(meta["skipped_tasks"])
        lines.append(f'- Not run: {skipped} (MuJoCo is not installed: `pip install -e ".[mujoco]"`).')
    by_task = _group(summary, ("task",))
    records_by_run = _group(records, ("task", "algo"))
    for env_id in tasks:
        if (env_id,) not in by_task:
            continue
        rows = {row["algo"]: row for row in by_task[(env_id,)]}
        task = TASKS[env_id]
        factor = reward_factor_of(env_id)
        lqr = task.group == "lqr"
        lines += [
            "",
            f"## {env_id}",
            "",
            f"Budget {next(iter(rows.values()))['budget']:,} env steps; sb3-dpg `policy_kwargs={task.policy_kwargs}`"
            + (f" ({task.features_chosen_here})" if task.features_chosen_here else "")
            + (f"; rewards ×{factor:g} during training, returns ÷{factor:g} here" if factor != 1.0 else "")
            + ".",
            "",
        ]
        if lqr:
            references = lqr_references(env_id)
            lines += [
                f"Reference returns over the horizon: K* {references['K*']:.4g}, zero action {references['a = 0']:.4g}.",
                "",
            ]
        gain_column = "gain error | " if lqr else ""
        header = f"| algorithm | seeds | final return | {gain_column}steps | wall s | CPU s | hyperparameters |"
        lines += [header, "|---|---:|---:|" + ("---:|" if lqr else "") + "---:|---:|---:|---|"]
        for algo in algos:
            if algo not in rows:
                continue
            row = rows[algo]
            gain = f"{_format(row['gain_error_mean'], row['gain_error_ci95'], 3)} ({row['gain_kind']}) | " if lqr else ""
            runs = records_by_run[(env_id, algo)]
            first = runs[0]
            steps = sum(run["timesteps"] for run in runs) / len(runs)
            source = row["hyperparameter_source"]
            if row["family"] != "sb3-dpg":
                settings = f"{source}: {_hyperparameter_text(first)}"
            else:
                settings = VARIANTS[algo].settings if algo in VARIANTS else "defaults"
            lines.append(
                f"| {algo} | {row['seeds']} | {_format(row['final_return_mean'], row['final_return_ci95'])} | {gain}"
                f"{steps:,.0f} | {row['wall_s_mean']:.1f} | {row['cpu_s_mean']:.1f} | {settings} |"
            )
        lines += ["", f"![{env_id}](figures/{figure_name(env_id)})"]
    lines += scale_check(summary, tasks, algos)
    lines += exploration_check(summary, records, tasks)
    lines += missing_runs(meta.get("missing", []), algos)
    return "\n".join(lines) + "\n"


def missing_runs(missing: Sequence[tuple[str, str, int]], reported: Sequence[str]) -> list[str]:
    """
    :param missing: ``(task, algorithm, seed)`` of the planned runs that have no stored result
    :param reported: the algorithms with stored runs (the others are named once, not listed per task)
    :return: the markdown lines that list the missing runs of the reported algorithms per task and
        name the algorithms with none (nothing if nothing is missing)
    """
    never = sorted({algo for _, algo, _ in missing if algo not in reported}, key=ALGORITHM_NAMES.index)
    missing = [run for run in missing if run[1] in reported]
    if not missing and not never:
        return []
    by_run: dict[tuple[str, str], list[int]] = {}
    for task, algo, seed in missing:
        by_run.setdefault((task, algo), []).append(seed)
    lines = [
        "",
        "## Planned runs without a stored result",
        "",
        "The tables above have only the stored runs. "
        + (f"Not run on any task: {', '.join(never)}. " if never else "")
        + f"{len(missing)} runs of the algorithms above are not in `control_results/` (never run, or run with other "
        "settings); `python benchmarks/control.py --tasks T --algos A` runs them.",
        "",
        "| task | algorithms (seeds missing) |",
        "|---|---|",
    ]
    for task in dict.fromkeys(task for task, _ in by_run):
        runs = [f"{algo} ({', '.join(map(str, seeds))})" for (other, algo), seeds in by_run.items() if other == task]
        lines.append(f"| {task} | {'; '.join(runs)} |")
    return lines


def _scale_label(factors: dict[str, Any]) -> str:
    """
    :param factors: a rescaled variant's keyword arguments of ``make_scaled_env`` (its registration's)
    :return: what the variant changes, e.g. ``rewards ×0.01`` or ``action box ×10``
    """
    parts = [f"rewards ×{factors['reward_factor']:g}"] if "reward_factor" in factors else []
    parts += [f"action box ×{factors['action_factor']:g}"] if "action_factor" in factors else []
    return ", ".join(parts)


def scale_check(summary: list[dict[str, Any]], tasks: Sequence[str], algos: Sequence[str]) -> list[str]:
    """
    :return: the markdown lines of the table that sets each algorithm's final return on the rescaled thesis
        MDPs (in base-MDP units) against the 95 % CI of its final return on the base MDP; the variants of
        :data:`VARIANTS` are left out (nothing if no base MDP has a rescaled variant reported)
    """
    rows = {(row["task"], row["algo"]): row for row in summary}
    variants_of: dict[str, list[tuple[str, str]]] = {}
    for env_id, base_id, factors in SCALED_REGISTRATIONS:
        if env_id in tasks and base_id in tasks:
            variants_of.setdefault(base_id, []).append((env_id, _scale_label(factors)))
    labels = list(dict.fromkeys(label for variants in variants_of.values() for _, label in variants))
    table = []
    for base_id, variants in variants_of.items():
        for algo in algos:
            base = rows.get((base_id, algo))
            if algo in VARIANTS or base is None:
                continue
            low = base["final_return_mean"] - base["final_return_ci95"]
            high = base["final_return_mean"] + base["final_return_ci95"]
            cells, inside, reported = {}, 0, 0
            for env_id, label in variants:
                row = rows.get((env_id, algo))
                if row is None:
                    continue
                mean = row["final_return_mean"]
                in_interval = low <= mean <= high
                reported += 1
                inside += in_interval
                text = f"{mean:.4g}" if in_interval else f"**{mean:.4g}**"
                seeds = "" if row["seeds"] == base["seeds"] else f" ({row['seeds']} seed{'s' * (row['seeds'] > 1)})"
                cells[label] = text + seeds
            if reported:
                table.append(
                    f"| {base_id} | {algo} | {_format(base['final_return_mean'], base['final_return_ci95'])} | "
                    + " | ".join(cells.get(label, "–") for label in labels)
                    + f" | {inside} of {reported} |"
                )
    if not table:
        return []
    return [
        "",
        "## The thesis MDPs at other scales",
        "",
        "Each algorithm's final return on the rescaled thesis MDPs, in the base MDP's units (returns divided by the "
        "reward factor), against the mean ± 95% CI of its own runs on the base MDP. **Bold**: outside that "
        "interval. A method that does not depend on the scale gives the same returns but for rounding (SB3's "
        "VecEnv stores rewards as float32, so a scaled reward rounds differently; the wide box's actions are "
        "scaled and unscaled in floating point), which over a long run can grow as a change of seed would. "
        "With few seeds an interval is wide, so *inside* shows no dependence that the seeds can resolve, not "
        "its absence; a narrow one (a method whose seeds agree) can be left by rounding alone. The peers run "
        "rl-zoo's `default` entry on every scale.",
        "",
        "| base MDP | algorithm | unscaled | " + " | ".join(labels) + " | inside the CI |",
        "|---|---|---:|" + "---:|" * len(labels) + "---|",
        *table,
    ]


def exploration_check(summary: list[dict[str, Any]], records: list[dict[str, Any]], tasks: Sequence[str]) -> list[str]:
    """
    :return: the markdown lines of the table comparing NDPG's default exploration with the best of the
        fixed σ_β of :data:`FIXED_STD_VARIANTS`, per task (the higher return; on LQRs the smaller gain error)
    """
    rows = {(row["task"], row["algo"]): row for row in summary}
    lines = [
        "",
        "## NDPG's default exploration against fixed σ",
        "",
        'NDPG\'s default (`behaviour_std="model_range"`: σ_β annealed 0.4 → 0.1 but never below half the distance '
        "the critic sees to its maximum, nor below a width that grows, up to 0.4, while a lack-of-fit check finds "
        "the critic's quadratic model of Q adequate over the noise; the noise's correlation time annealed from 5 % "
        "of the horizon to white noise) against the best of "
        f"{', '.join(FIXED_STD_VARIANTS)} (white noise), each task with its own best: mean ± 95% CI over seeds; "
        "on the LQRs the gain error (lower is better), elsewhere the final return. The last columns test whether "
        "the default is worse than that best: a one-sided t-test on the per-seed differences, paired by seed (a "
        "seed gives every variant the same envs and start): *worse* or *better* where p < 0.05, else *within "
        "noise*; *identical* where every seed gives the same value. The best of three is picked after the fact, "
        "which favours the fixed σ, and the tasks' tests are not corrected for their number.",
        "",
        "| task | default | best fixed σ | that fixed σ | default − best | p (default worse) | verdict |",
        "|---|---:|---:|---|---:|---:|---|",
    ]
    for env_id in tasks:
        default = rows.get((env_id, "NDPG"))
        fixed = [rows[(env_id, algo)] for algo in FIXED_STD_VARIANTS if (env_id, algo) in rows]
        if default is None or not fixed:
            continue
        key = "gain_error" if TASKS[env_id].group == "lqr" else "final_return"
        sign = -1.0 if key == "gain_error" else 1.0
        best = max(fixed, key=lambda row: sign * row[f"{key}_mean"])
        by_seed = {(record["algo"], record["seed"]): record for record in records if record["task"] == env_id}
        seeds = sorted(seed for algo, seed in by_seed if algo == "NDPG" and (best["algo"], seed) in by_seed)
        record_key = "gain_error" if key == "gain_error" else "final_return_mean"
        differences = [sign * (by_seed[("NDPG", s)][record_key] - by_seed[(best["algo"], s)][record_key]) for s in seeds]
        p_worse = paired_p_less(differences)
        verdict = _verdict(differences, p_worse)
        lines.append(
            f"| {env_id} | {_format(default[f'{key}_mean'], default[f'{key}_ci95'], 3)} | "
            f"{_format(best[f'{key}_mean'], best[f'{key}_ci95'], 3)} | {best['algo']} | "
            f"{default[f'{key}_mean'] - best[f'{key}_mean']:+.3g} | {p_worse:.2g} | {verdict} |"
        )
    return lines if len(lines) > 7 else []


def _verdict(differences: Sequence[float], p_worse: float) -> str:
    if differences and not any(differences):
        return "identical"
    if math.isnan(p_worse):
        return "—"
    return "worse" if p_worse < 0.05 else "better" if p_worse > 0.95 else "within noise"


def paired_p_less(differences: Sequence[float]) -> float:
    """
    :param differences: per seed, how much better one variant did than another (the same seed's runs)
    :return: the one-sided p-value of the paired t-test that the mean difference is below 0; NaN with
        fewer than 2 seeds or no difference at all, 0 or 1 where every seed gives the same nonzero difference
    """
    if len(differences) < 2 or not any(differences):
        return math.nan
    if len(set(differences)) == 1:
        return 0.0 if differences[0] < 0 else 1.0
    return float(scipy.stats.ttest_1samp(differences, 0.0, alternative="less").pvalue)


def installed_packages() -> dict[str, str]:
    """:return: every installed distribution's version, by name"""
    return dict(sorted((dist.metadata["Name"], dist.version) for dist in importlib.metadata.distributions()))


def packages_digest() -> str:
    """:return: a digest of :func:`installed_packages`, recorded with each run"""
    listing = "\n".join(f"{name}=={version}" for name, version in installed_packages().items())
    return hashlib.sha256(listing.encode()).hexdigest()[:12]


def environments_sentence(records: list[dict[str, Any]]) -> str:
    """
    :return: how many Python environments (sets of installed distributions) the runs come from: two venvs
        built from the project's files gave different returns for one run digest (benchmarks/README.md)
    """
    digests = {record["packages_digest"] for record in records if "packages_digest" in record}
    unrecorded = sum("packages_digest" not in record for record in records)
    parts = []
    if digests:
        names = ", ".join(f"`{digest}`" for digest in sorted(digests))
        parts.append(f"{len(digests)} environment(s) ({names}) over {len(records) - unrecorded} runs")
    if unrecorded:
        parts.append(f"not recorded for {unrecorded} runs (made before runs recorded them)")
    return "Installed packages: " + "; ".join(parts) + "."


def machine() -> dict[str, Any]:
    """:return: the machine and library versions"""
    import rl_zoo3
    import sb3_contrib

    cpu = platform.processor()
    with contextlib.suppress(OSError, StopIteration), open("/proc/cpuinfo") as cpuinfo:
        cpu = next(line.split(":", 1)[1].strip() for line in cpuinfo if line.startswith("model name"))
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": th.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_contrib": sb3_contrib.__version__,
        "rl_zoo3": rl_zoo3.__version__,
        "gymnasium": gym.__version__,
        "sb3_dpg": sb3_dpg.__version__,
        "load_average_at_start": os.getloadavg(),
        # Every installed distribution: two venvs built from the project's files on one machine gave
        # different returns for the same run digest with the versions above equal (benchmarks/README.md).
        "packages": installed_packages(),
    }


# ----------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------


def parse_arguments(argv: list[str] | None) -> argparse.Namespace:
    """:return: the parsed command line, with quick-mode defaults filled in"""
    parser = argparse.ArgumentParser(description=__doc__.strip().split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="tiny budgets, 2 seeds, into a temporary folder (unless --out)")
    parser.add_argument("--tasks", default="all", help="comma-separated env ids or groups: " + ", ".join(task_groups()))
    parser.add_argument("--algos", default="all", help="comma-separated algorithms or groups: " + ", ".join(ALGORITHM_GROUPS))
    parser.add_argument("--seeds", type=int, default=None, help=f"number of seeds, 0..N-1 (default {DEFAULT_SEEDS}; quick 2)")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--budget-scale", type=float, default=None, help="multiply every budget (quick default 0.05)")
    parser.add_argument("--out", type=Path, default=None, help="folder for control_results/, BENCHMARKS.md and figures/")
    parser.add_argument("--report-only", action="store_true", help="run nothing; report the runs already stored")
    parser.add_argument(
        "--code-digest",
        default=None,
        help="with --report-only: report the sb3-dpg runs made by the source with this digest (e.g. 'sb3-dpg 0.1.0 "
        "e31fe7c54763', the library_digest of their run files) instead of the current source's",
    )
    args = parser.parse_args(argv)
    quick = QUICK if args.quick else {}
    args.seeds = args.seeds if args.seeds is not None else quick.get("seeds", DEFAULT_SEEDS)
    args.budget_scale = args.budget_scale if args.budget_scale is not None else quick.get("budget_scale", 1.0)
    args.curve_points = quick.get("curve_points", CURVE_POINTS)
    args.curve_episodes = quick.get("curve_episodes")
    args.final_episodes = quick.get("final_episodes", FINAL_EPISODES)
    if args.seeds < 1 or args.workers < 1 or args.budget_scale <= 0:
        parser.error("--seeds and --workers must be >= 1 and --budget-scale > 0")
    if args.out is not None:
        args.results_dir, args.docs_dir = args.out / "control_results", args.out
    elif args.quick:
        quick_dir = Path(tempfile.mkdtemp(prefix="control-benchmark-quick-"))
        args.results_dir, args.docs_dir = quick_dir / "control_results", quick_dir
    else:
        args.results_dir, args.docs_dir = REPOSITORY / "benchmarks" / "control_results", REPOSITORY / "docs"
    return args


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """
    Run the benchmark (see the module docstring).

    :param argv: command-line arguments (default ``sys.argv[1:]``)
    :return: the ``meta`` record and the paths written (for tests)
    """
    args = parse_arguments(argv)
    begin = time.perf_counter()
    without_mujoco = [] if mujoco_available() else [env_id for env_id, task in TASKS.items() if task.group == "mujoco"]
    selected = select(args.tasks, list(TASKS), task_groups(), "task")
    skipped_tasks = [env_id for env_id in selected if env_id in without_mujoco]
    tasks = [env_id for env_id in selected if env_id not in without_mujoco]
    if skipped_tasks:
        print(f"Skipping {', '.join(skipped_tasks)}: MuJoCo is not installed (pip install -e '.[mujoco]')", flush=True)
    algos = select(args.algos, ALGORITHM_NAMES, ALGORITHM_GROUPS, "algorithm")
    settings = (args.seeds, args.budget_scale, args.curve_points, args.curve_episodes, args.final_episodes)
    done = skipped = failed = 0
    if not args.report_only:
        records, skipped, failed = execute(plan(tasks, algos, *settings), args.results_dir, args.workers)
        done = len(records) - skipped
    # The report covers every stored run of these settings (seeds, budgets, evaluation), whichever
    # --tasks and --algos ran now: a partial rerun updates the whole report instead of replacing it.
    available = [env_id for env_id in TASKS if env_id not in without_mujoco]
    planned = plan(available, ALGORITHM_NAMES, *settings, code_digest=args.code_digest if args.report_only else None)
    records, not_stored = stored_records(planned, args.results_dir)
    report_tasks = [env_id for env_id in TASKS if any(record["task"] == env_id for record in records)]
    report_algos = [algo for algo in ALGORITHM_NAMES if any(record["algo"] == algo for record in records)]
    runtime = time.perf_counter() - begin
    meta = {
        "command": "python benchmarks/control.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": machine(),
        "quick": args.quick,
        "tasks_run": tasks,
        "algos_run": algos,
        "skipped_tasks": without_mujoco,  # the report's tasks that cannot run here
        "report_tasks": report_tasks,
        "report_algos": report_algos,
        "seeds": args.seeds,
        "budget_scale": args.budget_scale,
        "curve_points": args.curve_points,
        "final_episodes": args.final_episodes,
        "workers": None if args.report_only else args.workers,  # a report of stored runs does not know theirs
        "torch_threads": 1,
        "ci": "95% Student t over seeds",
        "runtime_s": runtime,
        "runs_done": done,
        "runs_skipped": skipped,
        "runs_failed": failed,
        "runs_reported": len(records),
        "missing": [(spec.task, spec.algo, spec.seed) for spec in not_stored],
    }
    summary = summarise(records)
    write_tables(records, summary, args.results_dir, meta)
    figures = args.docs_dir / "figures"
    for env_id in report_tasks:
        plot_task(env_id, records, report_algos, figures / figure_name(env_id))
    report_path = args.docs_dir / "BENCHMARKS.md"
    report_path.parent.mkdir(parents=True, exist_ok=True)
    report_path.write_text(report(records, summary, report_tasks, report_algos, meta))
    print(f"wrote {args.results_dir}, {report_path} and {figures}/control-*.png")
    print(f"runtime {runtime:.1f} s ({runtime / 60:.1f} min)")
    return {"meta": meta, "results_dir": args.results_dir, "report": report_path, "figures": figures}


if __name__ == "__main__":
    main()
