"""
Speed and memory benchmarks of sb3-dpg, measured side by side in one run on one machine.

    python benchmarks/bench.py            # full run (20.0 min in the committed RESULTS.md, 2 cores)
    python benchmarks/bench.py --quick    # smaller step counts and grid slice (about 2 minutes)

Sections (issue 5):

(a) the floor: SB3's ``DummyVecEnv`` stepping ``ToyMDP-v0`` wrapped as ``learn()`` wraps it
    (``Monitor`` + ``DummyVecEnv``), with pre-drawn random actions;
(b) ``learn()`` of DPG, NDPG, ANDPG and SPG (on their ``thesis_settings``, as earlier runs measured
    them, and DPG and NDPG on their defaults too) on the same env and step count, with the greedy
    evaluation every trial (``callback=GreedyEvalCallback(eval_freq=1, n_eval_episodes=10)``) and
    without, as a ratio to (a);
(c) SB3's TD3 and DDPG (``MlpPolicy``) with rl-zoo's Pendulum-v1 hyperparameters, on ``ToyMDP-v0``;
(d) the cost of one ``train()`` (critic fit + actor update) as the RBF feature count grows;
(e) the thesis's Toy grid (100 (a, b) pairs x 25 seeds x 200 trials), extrapolated from a slice run
    on two worker processes, and the peak RSS of one such worker;
(f) a profile of where ``learn()``'s time goes;
(g) the per-call cost of going through SB3's and the policy's abstractions in the loop, next to the
    shortcuts older versions took (issue 13).

Timings use ``time.perf_counter`` (wall) and, alongside, ``time.process_time`` (CPU time of this
process), which other processes' load moves much less: on a shared machine the CPU columns are the ones
to compare across runs. Repeated measurements are interleaved (floor, each configuration, the floor
again, ...) so that load hits all of them alike, and the best of the repeats is reported, as
``timeit`` does; all samples are kept in ``results.json``.

Threads: the LSTD systems are small, and a multi-threaded BLAS (or torch) on a loaded 2-core machine
spends its time waiting for its own threads -- TD3's gradient step ran 25x slower with torch's 2
threads than with 1 here, and a 201-unknown LSTD-Q fit 300x slower with OpenBLAS's 2. So TD3/DDPG
run with one torch thread (as DPG runs on one core), the grid workers and section (d) with
``OPENBLAS_NUM_THREADS=1``, and (d) also shows the default for comparison.

Results go to ``benchmarks/results.json`` and ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import importlib.resources
import json
import math
import multiprocessing
import os
import platform
import resource
import statistics
import sys
import time
import timeit
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch as th
import yaml
from stable_baselines3 import DDPG, TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import DummyVecEnv

import sb3_dpg_envs  # noqa: F401  (registers ToyMDP-v0)
from sb3_dpg import __version__ as sb3_dpg_version
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.dpg import ANDPG, DPG, NDPG
from sb3_dpg.spg import SPG

ENV_ID = "ToyMDP-v0"
ALGORITHMS = {"DPG": DPG, "NDPG": NDPG, "ANDPG": ANDPG, "SPG": SPG}
#: The thesis's step-size grid for the decay rule a/(t + b) (Islam 2015, §2.9, Fig. 4-6).
GRID_A = (1, 2, 4, 10, 20, 30, 40, 50, 100, 200)
GRID_B = (10, 30, 50, 75, 100, 150, 200, 300, 500, 1000)
GRID_SEEDS = 25
GRID_TRIALS = 200
FEATURE_COUNTS = (10, 20, 50, 100, 200, 400)
SINGLE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

TARGETS = {
    "learn_vs_floor_no_eval": 1.8,
    "learn_vs_floor_eval": 2.6,
    "speedup_vs_td3": 200.0,
    "grid_minutes": 15.0,
    "train_ms_n100": 1.0,
    "worker_peak_rss_mb": 400.0,
}


class Clock:
    """Wall and CPU seconds of a block (``with Clock() as clock: ...; clock.wall, clock.cpu``)."""

    def __enter__(self) -> Clock:
        self._wall, self._cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self._wall
        self.cpu = time.process_time() - self._cpu


@contextlib.contextmanager
def environment(variables: dict[str, str]) -> Iterator[None]:
    """Set environment variables for child processes started inside the block."""
    saved = {name: os.environ.get(name) for name in variables}
    os.environ.update(variables)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def in_child(function: Callable[..., Any], *args: Any, variables: dict[str, str] | None = None) -> Any:
    """:return: ``function(*args)`` run in a fresh (spawned) process with extra environment variables"""
    with environment(variables or {}):
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=context) as pool:
            return pool.submit(function, *args).result()


# ----------------------------------------------------------------------------------------------
# (a) the floor and (b) learn()
# ----------------------------------------------------------------------------------------------


def make_wrapped_env(seed: int = 0) -> DummyVecEnv:
    """:return: ``ToyMDP-v0`` wrapped as ``BaseAlgorithm`` wraps an env id: ``Monitor`` in ``DummyVecEnv``"""
    env = DummyVecEnv([lambda: Monitor(gym.make(ENV_ID))])
    env.seed(seed)
    return env


def time_floor(n_steps: int) -> Clock:
    """Time ``n_steps`` random-action steps of the wrapped env (actions drawn beforehand)."""
    env = make_wrapped_env()
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(n_steps, 1, 1)).astype(np.float32)
    env.reset()
    step = env.step
    with Clock() as clock:
        for action in actions:
            step(action)
    return clock


def make_model(name: str, defaults: bool = False) -> Any:
    """
    :param name: a key of :data:`ALGORITHMS`
    :param defaults: the class's defaults (the shared learning rule: trust-region step, annealed
        exploration, a critic refitted on the last 10 trials) instead of its ``thesis_settings`` (the
        thesis's decay step and one-trial critic, what the earlier benchmark runs measured)
    :return: the model on the Toy MDP, seed 0
    """
    cls = ALGORITHMS[name]
    return cls(ENV_ID, seed=0, **({} if defaults else cls.thesis_settings))


def time_learn(name: str, n_steps: int, evaluate: bool, defaults: bool = False) -> Clock:
    """
    Time ``learn(n_steps)`` (the model and the callback are built outside the timing); ``evaluate``
    attaches a :class:`~sb3_dpg.common.callbacks.GreedyEvalCallback` evaluating every trial on 10
    episodes; ``defaults``: see :func:`make_model`.
    """
    model = make_model(name, defaults)
    callback = GreedyEvalCallback(eval_freq=1, n_eval_episodes=10) if evaluate else None
    with Clock() as clock:
        model.learn(n_steps, callback=callback)
    return clock


def learn_key(name: str, evaluate: bool, defaults: bool = False) -> str:
    settings = "defaults" if defaults else "thesis settings"
    return f"{name} ({settings}) eval={'every trial (GreedyEvalCallback)' if evaluate else 'off'}"


def bench_learn(n_steps: int, repeats: int) -> dict[str, Any]:
    """Sections (a) and (b), interleaved; the best of ``repeats`` per configuration."""
    samples: dict[str, list[Clock]] = {"floor": []}
    configs = [(name, evaluate, False) for name in ALGORITHMS for evaluate in (False, True)]
    configs += [(name, evaluate, True) for name in ("DPG", "NDPG") for evaluate in (False, True)]
    time_learn("DPG", min(n_steps, 2000), True)  # lazy imports and first-call caches, once
    for _ in range(repeats):
        samples["floor"].append(time_floor(n_steps))
        for name, evaluate, defaults in configs:
            key = learn_key(name, evaluate, defaults)
            samples.setdefault(key, []).append(time_learn(name, n_steps, evaluate, defaults))
    floor_wall = min(clock.wall for clock in samples["floor"])
    floor_cpu = min(clock.cpu for clock in samples["floor"])
    rows = {}
    for key, clocks in samples.items():
        wall, cpu = min(clock.wall for clock in clocks), min(clock.cpu for clock in clocks)
        rows[key] = {
            "steps_per_s": n_steps / wall,
            "us_per_step": 1e6 * wall / n_steps,
            "ratio_to_floor": wall / floor_wall,
            "cpu_us_per_step": 1e6 * cpu / n_steps,
            "cpu_ratio_to_floor": cpu / floor_cpu,
            "wall_samples_s": [clock.wall for clock in clocks],
            "cpu_samples_s": [clock.cpu for clock in clocks],
        }
    return {"n_steps": n_steps, "repeats": repeats, "rows": rows}


#: The parts of learn() that section (f) times, in the order they are reported.
PROFILE_PARTS = (
    "env.step (DummyVecEnv + Monitor)",
    "acting and recording (collect_trial - env.step - evaluation - logging)",
    "trial assembly (ψ, next-ψ; TrialBuffer.batch)",
    "LSTD-Q fit (critic.fit)",
    "rest of train() (checks, direction, step rule)",
    "evaluation (GreedyEvalCallback.evaluate)",
    "logging (dump_logs)",
    "rest of learn()",
)


def profile_learn(name: str, n_steps: int, evaluate: bool) -> dict[str, float]:
    """
    Section (f): where ``learn()``'s time goes, in µs per env step. Each part is wrapped in a
    ``perf_counter`` timer, which adds about a tenth of a µs per call (once per env step for
    ``env.step``), so the parts add up to slightly more than an untimed run.
    """
    model = make_model(name)
    callback = GreedyEvalCallback(eval_freq=1, n_eval_episodes=10) if evaluate else None
    seconds: dict[str, float] = {}

    def timed(owner: Any, attribute: str, label: str) -> None:
        inner = getattr(owner, attribute)

        def wrapper(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                seconds[label] = seconds.get(label, 0.0) + time.perf_counter() - start

        setattr(owner, attribute, wrapper)

    timed(model.env, "step", "env")
    timed(model, "collect_trial", "collect")
    timed(model._trial_buffer, "batch", "batch")
    timed(model.policy.critic, "fit", "fit")
    timed(model, "train", "train")
    if callback is not None:
        timed(callback, "evaluate", "evaluate")
    timed(model, "dump_logs", "dump")
    with Clock() as clock:
        model.learn(n_steps, callback=callback)
    get = seconds.get
    parts = [
        get("env", 0.0),
        # The callback evaluates, and the logger dumps, as a trial starts: inside collect_trial.
        get("collect", 0.0) - get("env", 0.0) - get("evaluate", 0.0) - get("dump", 0.0),
        get("batch", 0.0),
        get("fit", 0.0),
        get("train", 0.0) - get("batch", 0.0) - get("fit", 0.0),
        get("evaluate", 0.0),
        get("dump", 0.0),
    ]
    parts.append(clock.wall - sum(parts))
    per_step = {label: 1e6 * part / n_steps for label, part in zip(PROFILE_PARTS, parts, strict=True)}
    return {"total": 1e6 * clock.wall / n_steps, **per_step}


def bench_profile(n_steps: int, repeats: int) -> dict[str, Any]:
    """Section (f) for NDPG and DPG with and without evaluation: the repeat with the smallest total."""
    out = {}
    for name, evaluate in (("NDPG", False), ("NDPG", True), ("DPG", False), ("DPG", True)):
        runs = [profile_learn(name, n_steps, evaluate) for _ in range(repeats)]
        out[learn_key(name, evaluate)] = min(runs, key=lambda run: run["total"])
    floor = min(time_floor(n_steps).wall for _ in range(repeats))
    return {"n_steps": n_steps, "floor_us_per_step": 1e6 * floor / n_steps, "rows": out}


# ----------------------------------------------------------------------------------------------
# (g) the cost of going through the abstractions
# ----------------------------------------------------------------------------------------------


def _per_call_us(function: Callable[[], Any], number: int) -> float:
    """:return: the best of 5 ``timeit`` rounds of ``number`` calls, in µs per call"""
    return 1e6 * min(timeit.repeat(function, number=number, repeat=5)) / number


def bench_micro(number: int) -> dict[str, Any]:
    """
    Section (g): what each call the learning loop makes through SB3's and the policy's abstractions
    costs, next to the shortcut that older versions took instead (issue 13). Per env step: SB3's
    empty ``ConvertCallback`` (``update_locals(locals())`` and ``on_step()``, called in a frame with
    as many locals as ``collect_trial``), ``policy.mean_actions`` against ``phi.dot(Θᵀ)``,
    ``TrialBuffer.add`` against appending to its list, ``np.count_nonzero(dones)`` against indexing one
    env's flag; and the other way round, two places where a plain numpy form replaced a costlier one:
    ``np.clip`` against ``np.minimum``/``np.maximum`` (``to_env_actions``), and the ridge added on the
    diagonal's indices against a stored ``λI`` (the LSTD fit). Per trial or per evaluation:
    ``np.linalg.norm`` against ``sqrt(v @ v)`` (four per logger dump), ``np.mean``/``np.std`` against
    their reductions written out, and ``sum(axis=0)`` against ``np.add.accumulate(...)[-1]`` (two per
    evaluation).
    """
    model = NDPG(ENV_ID, seed=0).learn(40)
    policy, buffer = model.policy, model._trial_buffer
    callback = model._init_callback(None)  # what learn() builds without callbacks: ConvertCallback(None)
    phi = policy.feature_map(np.zeros((1, 1)))
    weights_t = policy.weight_matrix.T
    row = (np.zeros((1, 1)), phi, np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1))
    dones = np.zeros(1, dtype=bool)
    vector = np.arange(41.0)
    returns = np.linspace(0.0, 5.0, 10)
    rewards = np.random.default_rng(0).random((21, 10))
    action = np.full((1, 1), 0.5)
    statistics, ridge_matrix = np.random.default_rng(1).random((41, 41)), 0.03 * np.eye(41)

    def ridge_on_diagonal() -> np.ndarray:
        ridged = statistics.copy()
        ridged[np.diag_indices_from(ridged)] += 0.03
        return ridged

    def with_callback() -> None:
        # The 25 locals of collect_trial, whose dict update_locals receives.
        a = b = c = d = e = f = g = h = i = j = k = l = m = n = o = p = q = r = s = t = u = v = w = x = 0  # noqa: E741
        callback.update_locals(locals())
        callback.on_step()

    def without_callback() -> None:
        a = b = c = d = e = f = g = h = i = j = k = l = m = n = o = p = q = r = s = t = u = v = w = x = 0  # noqa: E741, F841

    def mean_and_std() -> tuple[float, float]:
        mean = np.add.reduce(returns) / len(returns)
        deviations = returns - mean
        deviations *= deviations
        return float(mean), math.sqrt(np.add.reduce(deviations) / len(returns))

    def buffer_add() -> None:
        buffer.add(*row)
        if len(buffer.steps) > 1000:
            buffer.steps.clear()

    def list_append() -> None:
        buffer.steps.append(row)
        if len(buffer.steps) > 1000:
            buffer.steps.clear()

    pairs: list[tuple[str, str, Callable[[], Any], Callable[[], Any]]] = [
        (
            "per env step",
            "SB3's empty ConvertCallback (update_locals + on_step) vs skipping it",
            with_callback,
            without_callback,
        ),
        (
            "per env step",
            "policy.mean_actions(phi) vs phi.dot(weights_t)",
            lambda: policy.mean_actions(phi),
            lambda: phi.dot(weights_t),
        ),
        ("per env step", "TrialBuffer.add(...) vs buffer.steps.append(...)", buffer_add, list_append),
        (
            "per env step (x2 with evaluation)",
            "np.clip(a, -1, 1) vs np.minimum(np.maximum(a, -1), 1), what to_env_actions uses",
            lambda: np.clip(action, -1.0, 1.0),
            lambda: np.minimum(np.maximum(action, -1.0), 1.0),
        ),
        (
            "per env step",
            "np.count_nonzero(dones) vs int(dones[0]) (one env)",
            lambda: np.count_nonzero(dones),
            lambda: int(dones[0]),
        ),
        (
            "per logger dump (x4)",
            "np.linalg.norm(v) vs sqrt(v @ v), 41 entries",
            lambda: np.linalg.norm(vector),
            lambda: math.sqrt(vector @ vector),
        ),
        (
            "per trial",
            "A[np.diag_indices_from(A)] += λ on a copy vs A + λI (stored), what the LSTD fit uses, 41 x 41",
            ridge_on_diagonal,
            lambda: statistics + ridge_matrix,
        ),
        (
            "per evaluation",
            "np.mean + np.std vs the reductions written out, 10 returns",
            lambda: (np.mean(returns), np.std(returns)),
            mean_and_std,
        ),
        (
            "per evaluation (x2)",
            "sum(axis=0) vs np.add.accumulate(axis=0)[-1], 21 x 10",
            lambda: rewards.sum(axis=0),
            lambda: np.add.accumulate(rewards, axis=0)[-1],
        ),
    ]
    rows = []
    for when, what, abstraction, shortcut in pairs:
        through, around = _per_call_us(abstraction, number), _per_call_us(shortcut, number)
        rows.append(
            {"when": when, "what": what, "abstraction_us": through, "shortcut_us": around, "difference_us": through - around}
        )
    return {"number": number, "rows": rows}


# ----------------------------------------------------------------------------------------------
# (c) SB3 TD3 and DDPG
# ----------------------------------------------------------------------------------------------


def zoo_hyperparameters(algo: str, env_id: str = "Pendulum-v1") -> dict[str, Any]:
    """:return: rl-zoo's hyperparameters of ``algo`` for ``env_id``, read from the installed rl_zoo3"""
    path = importlib.resources.files("rl_zoo3") / "hyperparams" / f"{algo}.yml"
    return dict(yaml.safe_load(path.read_text())[env_id])


class PhaseTimer(BaseCallback):
    """Records when an off-policy algorithm passes ``learning_starts`` (random warm-up vs training)."""

    def __init__(self, boundary: int) -> None:
        super().__init__()
        self.boundary = boundary
        self.start = self.crossed = (float("nan"), float("nan"))

    def _on_training_start(self) -> None:
        self.start = (time.perf_counter(), time.process_time())

    def _on_step(self) -> bool:
        if self.num_timesteps == self.boundary:
            self.crossed = (time.perf_counter(), time.process_time())
        return True


def bench_sb3(algo: str, n_steps: int, train_steps: int | None) -> dict[str, Any]:
    """
    Section (c): ``learn()`` of TD3 or DDPG with rl-zoo's Pendulum-v1 settings on the Toy MDP.

    The run is split at ``learning_starts`` (warm-up: random actions, no gradient steps; then one
    gradient step per env step). With ``train_steps=None`` the run covers ``n_steps`` itself;
    otherwise it stops ``train_steps`` past ``learning_starts`` and the time for ``n_steps`` is
    estimated from the two phase rates.
    """
    hp = zoo_hyperparameters(algo)
    zoo_steps = int(hp.pop("n_timesteps"))
    hp.pop("policy")
    noise_std = hp.pop("noise_std")
    if hp.pop("noise_type") != "normal":
        raise ValueError("rl-zoo's Pendulum-v1 settings changed: expected normal action noise")
    # rl-zoo evaluates this string too; only ``dict`` is needed.
    policy_kwargs = eval(hp.pop("policy_kwargs"), {"__builtins__": {}, "dict": dict})
    learning_starts = int(hp["learning_starts"])
    run_steps = n_steps if train_steps is None else learning_starts + train_steps
    threads = th.get_num_threads()
    th.set_num_threads(1)
    try:
        model = (TD3 if algo == "td3" else DDPG)(
            "MlpPolicy",
            ENV_ID,
            action_noise=NormalActionNoise(np.zeros(1), noise_std * np.ones(1)),
            policy_kwargs=policy_kwargs,
            seed=0,
            device="cpu",
            **hp,
        )
        timer = PhaseTimer(learning_starts)
        model.learn(run_steps, callback=timer)
        end = (time.perf_counter(), time.process_time())
    finally:
        th.set_num_threads(threads)
    out: dict[str, Any] = {
        "hyperparameters": {**hp, "noise_std": noise_std, "policy_kwargs": policy_kwargs, "zoo_n_timesteps": zoo_steps},
        "torch_threads": 1,
        "run_steps": run_steps,
        "learning_starts": learning_starts,
        "n_steps": n_steps,
        "seconds_for_n_steps_is_estimate": run_steps != n_steps,
    }
    for index, clock in enumerate(("", "cpu_")):
        warmup_rate = learning_starts / (timer.crossed[index] - timer.start[index])
        train_rate = (run_steps - learning_starts) / (end[index] - timer.crossed[index])
        seconds = min(n_steps, learning_starts) / warmup_rate + max(n_steps - learning_starts, 0) / train_rate
        if run_steps == n_steps:
            seconds = end[index] - timer.start[index]
        out.update(
            {
                f"{clock}warmup_steps_per_s": warmup_rate,
                f"{clock}train_steps_per_s": train_rate,
                f"{clock}seconds_for_n_steps": seconds,
                f"{clock}us_per_step": 1e6 * seconds / n_steps,
                f"{clock}train_us_per_step": 1e6 / train_rate,
            }
        )
    return out


# ----------------------------------------------------------------------------------------------
# (d) train() as the feature count grows
# ----------------------------------------------------------------------------------------------


def scaling_rows(counts: tuple[int, ...], episodes: int, budget_s: float, cutoff: float | None) -> list[dict[str, Any]]:
    """
    Median seconds of ``NDPG.train()`` (the trial's ψ and next-ψ, LSTD-Q fit, natural direction,
    decay step) plus writing its ``train/`` diagnostics to the logger (which ``learn`` does once per
    dump), on a trial buffer the algorithm itself filled on the Toy MDP, with ``n`` RBF centres on
    the 1-D state box (the LSTD system has ``2n + 1`` unknowns). Runs in the calling process.
    """
    warnings.simplefilter("ignore")
    rows = []
    for n in counts:
        features_kwargs: dict[str, Any] = dict(n_centres=n)
        if cutoff is not None:
            features_kwargs["cutoff"] = cutoff
        model = NDPG(ENV_ID, seed=0, n_episodes=episodes, policy_kwargs=dict(features_kwargs=features_kwargs))
        model.learn(3 * 20 * episodes)  # three trials: the buffer now holds a real trial
        times = []
        deadline = time.perf_counter() + budget_s
        while len(times) < 5 or (time.perf_counter() < deadline and len(times) < 500):
            start = time.perf_counter()
            model.train()
            model._record_train_diagnostics()
            times.append(time.perf_counter() - start)
        rows.append(
            {
                "n_features": n,
                "system_size": 2 * n + 1,
                "trial_rows": len(model._trial_buffer),
                "ms_median": 1e3 * statistics.median(times),
                "ms_best": 1e3 * min(times),
                "calls": len(times),
                "critic_fallbacks": model.policy.critic.n_fallbacks,
            }
        )
    return rows


def bench_scaling(budget_s: float, rounds: int) -> dict[str, Any]:
    """
    Section (d): each variant in a fresh process, so that its BLAS thread count takes effect. The
    variants run round-robin ``rounds`` times and each row keeps its round with the lowest median,
    as (b) keeps the best repeat: a slow phase of a shared machine lasts longer than one variant.
    """
    variants = {
        "T=20": (1, None, SINGLE_THREAD),
        "T=200": (10, None, SINGLE_THREAD),
        "T=20, default BLAS threads": (1, None, {}),
        "T=20, no RBF cutoff": (1, 0.0, SINGLE_THREAD),
    }
    runs: dict[str, list[list[dict[str, Any]]]] = {key: [] for key in variants}
    for _ in range(rounds):
        for key, (episodes, cutoff, variables) in variants.items():
            runs[key].append(in_child(scaling_rows, FEATURE_COUNTS, episodes, budget_s, cutoff, variables=variables))
    out: dict[str, Any] = {}
    for key, (_, _, variables) in variants.items():
        rows = []
        for candidates in zip(*runs[key], strict=True):  # one feature count's row from every round
            best = dict(min(candidates, key=lambda row: row["ms_median"]))
            best["ms_median_rounds"] = [candidate["ms_median"] for candidate in candidates]
            rows.append(best)
        log_n = np.log([row["n_features"] for row in rows])
        log_t = np.log([row["ms_median"] for row in rows])
        large = log_n >= np.log(100)
        out[key] = {
            "rows": rows,
            "blas_threads": variables.get("OPENBLAS_NUM_THREADS", "default"),
            "exponent_all": float(np.polyfit(log_n, log_t, 1)[0]),
            "exponent_n_ge_100": float(np.polyfit(log_n[large], log_t[large], 1)[0]),
        }
    return out


# ----------------------------------------------------------------------------------------------
# (e) the Toy grid and the sweep worker's memory
# ----------------------------------------------------------------------------------------------


def peak_rss_mb() -> tuple[float, float]:
    """
    :return: this process's peak resident set size in MB, as ``VmHWM`` (Linux's high-water mark of
        the current process image) and as ``getrusage``'s ``ru_maxrss``. The latter is the wrong
        number for a spawned worker: Linux carries the high-water mark across ``exec``, so it includes
        the resident memory of the parent at spawn time (a 480 MB parent makes a 28 MB child report 486).
    """
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    with contextlib.suppress(OSError, StopIteration), open("/proc/self/status") as status:
        return int(next(line for line in status if line.startswith("VmHWM:")).split()[1]) / 1024, maxrss
    return maxrss, maxrss


def grid_run(task: tuple[float, float, int]) -> tuple[float, float, tuple[float, float]]:
    """
    One run of the thesis's Toy grid: DPG with ``α_t = a/(t + b)``, 200 trials, the greedy policy
    evaluated every trial on 10 episodes (the thesis's curves).

    :return: the run's wall and CPU seconds, and the worker's peak RSS so far (see :func:`peak_rss_mb`)
    """
    a, b, seed = task
    warnings.simplefilter("ignore")  # a diverging (a, b) may warn; the timing is what matters here
    with Clock() as clock:
        model = DPG(ENV_ID, **{**DPG.thesis_settings, "step_rule_kwargs": dict(a=a, b=b)}, seed=seed)
        model.learn(GRID_TRIALS * 20, callback=GreedyEvalCallback(eval_freq=1, n_eval_episodes=10))
    return clock.wall, clock.cpu, peak_rss_mb()


def worker_ready(_: int) -> tuple[float, float]:
    """:return: the worker's peak RSS once imported (see :func:`peak_rss_mb`); times the pool's start-up"""
    time.sleep(0.2)  # long enough that every worker of the pool gets one of these
    return peak_rss_mb()


def bench_grid(n_pairs: int, n_seeds: int, workers: int) -> dict[str, Any]:
    """
    Section (e): ``n_pairs`` (a, b) pairs x ``n_seeds`` seeds on ``workers`` fresh (spawned) processes
    with single-threaded BLAS. The pool's start-up (spawn + imports) is timed apart; the grid's wall
    time is extrapolated as start-up + slice time x (grid runs / slice runs).
    """
    pairs = [(a, b) for a in GRID_A for b in GRID_B]
    chosen = [pairs[i] for i in np.linspace(0, len(pairs) - 1, n_pairs).round().astype(int)]
    tasks = [(float(a), float(b), seed) for a, b in chosen for seed in range(n_seeds)]
    context = multiprocessing.get_context("spawn")
    with environment(SINGLE_THREAD), concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
        with Clock() as startup:
            import_rss = max(rss for rss, _ in pool.map(worker_ready, range(workers)))
        with Clock() as run:
            results = list(pool.map(grid_run, tasks))
    total_runs = len(pairs) * GRID_SEEDS
    scale = total_runs / len(tasks)
    cpu = sum(result[1] for result in results)
    return {
        "pairs": chosen,
        "seeds": n_seeds,
        "workers": workers,
        "runs": len(tasks),
        "startup_wall_s": startup.wall,
        "slice_wall_s": run.wall,
        "run_wall_s_median": statistics.median(result[0] for result in results),
        "run_cpu_s_median": statistics.median(result[1] for result in results),
        "grid_runs": total_runs,
        "grid_wall_s_extrapolated": startup.wall + run.wall * scale,
        "grid_wall_s_from_cpu": startup.wall + cpu * scale / workers,
        "worker_rss_after_import_mb": import_rss,
        "worker_peak_rss_mb": max(result[2][0] for result in results),
        "worker_ru_maxrss_mb": max(result[2][1] for result in results),
        "parent_rss_mb_at_spawn": peak_rss_mb()[0],
    }


# ----------------------------------------------------------------------------------------------
# report
# ----------------------------------------------------------------------------------------------


def machine() -> dict[str, Any]:
    cpu = platform.processor()
    with contextlib.suppress(OSError, StopIteration), open("/proc/cpuinfo") as cpuinfo:
        cpu = next(line.split(":", 1)[1].strip() for line in cpuinfo if line.startswith("model name"))
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": th.__version__,
        "torch_threads_default": th.get_num_threads(),
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_dpg": sb3_dpg_version,
        "load_average_at_start": os.getloadavg(),
    }


def evaluate_targets(results: dict[str, Any]) -> list[dict[str, Any]]:
    """:return: one row per target: its value by wall and by CPU time, and the verdicts"""
    rows = results["learn"]["rows"]
    out = []

    def add(name: str, limit: str, wall: float, cpu: float, unit: str, ok: Callable[[float], bool]) -> None:
        out.append(
            {
                "target": name,
                "limit": limit,
                "wall": f"{wall:,.2f}{unit}",
                "cpu": f"{cpu:,.2f}{unit}",
                "ok": ok(wall),
                "cpu_ok": ok(cpu),
            }
        )

    for evaluate, key, limit in ((False, "learn_vs_floor_no_eval", "≤ 1.8×"), (True, "learn_vs_floor_eval", "≤ 2.6×")):
        for name in ("DPG", "NDPG"):
            row = rows[learn_key(name, evaluate)]
            label = f"{name} learn() / floor, {'eval every trial' if evaluate else 'no eval'}"
            add(label, limit, row["ratio_to_floor"], row["cpu_ratio_to_floor"], "×", lambda v, k=key: v <= TARGETS[k])
    td3 = results["sb3"]["td3"]
    for name in ("DPG", "NDPG"):
        row = rows[learn_key(name, False)]
        add(
            f"{name} vs TD3 per step, same step count",
            "≥ 200×",
            td3["us_per_step"] / row["us_per_step"],
            td3["cpu_us_per_step"] / row["cpu_us_per_step"],
            "×",
            lambda v: v >= TARGETS["speedup_vs_td3"],
        )
    grid = results["grid"]
    add(
        "Toy grid on 2 cores (extrapolated)",
        "≤ 15 min",
        grid["grid_wall_s_extrapolated"] / 60,
        grid["grid_wall_s_from_cpu"] / 60,
        " min",
        lambda v: v <= TARGETS["grid_minutes"],
    )
    ms = next(row["ms_median"] for row in results["scaling"]["T=20"]["rows"] if row["n_features"] == 100)
    add("one train() with n = 100 (T = 20, 1 BLAS thread)", "< 1 ms", ms, ms, " ms", lambda v: v < TARGETS["train_ms_n100"])
    rss = grid["worker_peak_rss_mb"]
    add("sweep worker peak RSS", "≤ 400 MB", rss, rss, " MB", lambda v: v <= TARGETS["worker_peak_rss_mb"])
    return out


def profile_table(profile: dict[str, Any]) -> list[str]:
    """:return: the markdown lines of section (f)"""
    keys = list(profile["rows"])
    lines = [
        "| part | " + " | ".join(keys) + " |",
        "|---|" + "---:|" * len(keys),
    ]
    for part in (*PROFILE_PARTS, "total"):
        cells = " | ".join(f"{profile['rows'][key][part]:.1f}" for key in keys)
        lines.append(f"| {'**total**' if part == 'total' else part} | {cells} |")
    lines += [
        "",
        f"{profile['n_steps']} steps, wall time, the fastest of the repeats; the floor (a) of this section's own runs is "
        f"{profile['floor_us_per_step']:.1f} µs per step. Each part is timed by a wrapper (a tenth of a µs per call), "
        "so the totals are slightly above section (b). env.step inside learn() costs more than the bare floor: "
        "the learner's own work between steps evicts the env's code and data from the CPU caches.",
    ]
    return lines


def report(results: dict[str, Any]) -> str:
    """:return: the markdown tables (also printed)"""
    learn, m = results["learn"], results["machine"]
    n, rows = learn["n_steps"], learn["rows"]
    lines = [
        f"# sb3-dpg benchmarks ({'quick' if results['quick'] else 'full'} run)",
        "",
        f"`{results['command']}` — {m['cpu']}, {m['cores']} cores, load average {m['load_average_at_start'][0]:.1f} at "
        f"start; Python {m['python']}, numpy {m['numpy']}, torch {m['torch']}, SB3 {m['stable_baselines3']}, "
        f"sb3-dpg {m['sb3_dpg']}; {results['total_seconds'] / 60:.1f} min in all. Wall = `perf_counter`; CPU = "
        "`process_time` of the timed process, which the load of other processes moves much less.",
        "",
        f"## (a, b) learn() on {ENV_ID}: {n} steps, best of {learn['repeats']} interleaved repeats",
        "",
        "| what | steps/s | µs/step | × floor | CPU µs/step | CPU × floor |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for key, row in rows.items():
        label = "(a) floor: Monitor + DummyVecEnv, random actions" if key == "floor" else key
        lines.append(
            f"| {label} | {row['steps_per_s']:,.0f} | {row['us_per_step']:.1f} | {row['ratio_to_floor']:.2f} | "
            f"{row['cpu_us_per_step']:.1f} | {row['cpu_ratio_to_floor']:.2f} |"
        )
    td3 = results["sb3"]["td3"]
    lines += [
        "",
        f"## (c) SB3 TD3 and DDPG on {ENV_ID}, rl-zoo's Pendulum-v1 hyperparameters, N = {td3['n_steps']} steps",
        "",
        "| algorithm | warm-up steps/s | training steps/s | s for N | µs/step over N | CPU µs/step over N "
        "| DPG × faster | NDPG × faster | DPG × faster, training phase | DPG (defaults) × faster |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for algo, row in results["sb3"].items():
        estimate = " (est.)" if row["seconds_for_n_steps_is_estimate"] else ""
        speedups = [row["us_per_step"] / rows[learn_key(name, False)]["us_per_step"] for name in ("DPG", "NDPG")]
        training = row["train_us_per_step"] / rows[learn_key("DPG", False)]["us_per_step"]
        against_defaults = row["us_per_step"] / rows[learn_key("DPG", False, defaults=True)]["us_per_step"]
        lines.append(
            f"| {algo.upper()} (learning_starts={row['learning_starts']}) | {row['warmup_steps_per_s']:,.0f} | "
            f"{row['train_steps_per_s']:,.1f} | {row['seconds_for_n_steps']:,.1f}{estimate} | {row['us_per_step']:,.0f} | "
            f"{row['cpu_us_per_step']:,.0f} | {speedups[0]:,.0f} | {speedups[1]:,.0f} | {training:,.0f} | "
            f"{against_defaults:,.0f} |"
        )
    lines += [
        "",
        f"N = rl-zoo's Pendulum-v1 budget; the first {td3['learning_starts']} steps are random warm-up without "
        f"gradient steps, then one gradient step per env step ({td3['run_steps']} steps run; "
        f"{'time for N estimated from the two phase rates' if td3['seconds_for_n_steps_is_estimate'] else 'measured'}). "
        f"MlpPolicy {td3['hyperparameters']['policy_kwargs']}, one torch thread. Speed-ups divide µs per step by "
        f"DPG/NDPG's learn() without evaluation on their thesis settings (section b, {n} steps), the last column by "
        "DPG's on its defaults, whose critic refits ten trials' data every trial. TD3 and DDPG are timed once, "
        "DPG as the best of section (b)'s repeats.",
        "",
        "## (d) one train() (trial assembly + LSTD-Q fit + natural step + logging), NDPG, n RBF centres on the Toy box",
        "",
    ]
    scaling = results["scaling"]
    lines += [
        "| n features | LSTD unknowns | " + " | ".join(f"ms, {key}" for key in scaling) + " |",
        "|---:|---:|" + "---:|" * len(scaling),
    ]
    for i, n_features in enumerate(FEATURE_COUNTS):
        cells = " | ".join(f"{scaling[key]['rows'][i]['ms_median']:.3f}" for key in scaling)
        lines.append(f"| {n_features} | {2 * n_features + 1} | {cells} |")
    lines.append(
        "| growth exponent (log-log slope: all n / n ≥ 100) | | "
        + " | ".join(f"{s['exponent_all']:.2f} / {s['exponent_n_ge_100']:.2f}" for s in scaling.values())
        + " |"
    )
    grid = results["grid"]
    lines += [
        "",
        "T = rows in the trial buffer (20 = one Toy episode, the default trial); median of repeated calls (the "
        f"lowest of the rounds: {len(scaling['T=20']['rows'][0]['ms_median_rounds'])}); one OpenBLAS thread unless "
        "marked. 'No RBF cutoff' keeps kernel values below 1e-80, whose products are subnormal floats.",
        "",
        "## (e) the thesis's Toy grid: 100 (a, b) pairs × 25 seeds × 200 trials, DPG, evaluation every trial",
        "",
        f"Slice: {len(grid['pairs'])} pairs × {grid['seeds']} seeds = {grid['runs']} runs on {grid['workers']} spawned "
        f"workers (one BLAS thread each): pool start-up {grid['startup_wall_s']:.1f} s, then {grid['slice_wall_s']:.1f} s "
        f"(median run {grid['run_wall_s_median']:.2f} s wall, {grid['run_cpu_s_median']:.2f} s CPU). "
        f"**Extrapolated** to {grid['grid_runs']} runs: {grid['grid_wall_s_extrapolated'] / 60:.1f} min wall "
        f"(start-up + slice × {grid['grid_runs'] // grid['runs']}), {grid['grid_wall_s_from_cpu'] / 60:.1f} min from "
        f"the runs' CPU time on {grid['workers']} idle cores. Peak RSS of a sweep worker (VmHWM): "
        f"{grid['worker_peak_rss_mb']:.0f} MB, {grid['worker_rss_after_import_mb']:.0f} MB of it after the imports "
        f"(torch, SB3); its `ru_maxrss`, {grid['worker_ru_maxrss_mb']:.0f} MB, also counts the benchmark process "
        "it was spawned from, which Linux carries across exec.",
        "",
        "## (f) where learn()'s time goes, µs per env step",
        "",
        *profile_table(results["profile"]),
        "",
        "## (g) going through SB3's and the policy's abstractions: µs per call",
        "",
        "| when | the call, vs the shortcut older versions took | through | shortcut | difference |",
        "|---|---|---:|---:|---:|",
        *(
            f"| {row['when']} | {row['what']} | {row['abstraction_us']:.3f} | {row['shortcut_us']:.3f} | "
            f"{row['difference_us']:+.3f} |"
            for row in results["micro"]["rows"]
        ),
        "",
        f"Best of 5 `timeit` rounds of {results['micro']['number']} calls each. A Toy trial is 20 env steps, with "
        "one evaluation (every trial) and at most one logger dump.",
        "",
        "## Targets",
        "",
        "| target | limit | wall | verdict | CPU time | verdict |",
        "|---|---|---:|---|---:|---|",
    ]
    for row in results["targets"]:
        lines.append(
            f"| {row['target']} | {row['limit']} | {row['wall']} | {'PASS' if row['ok'] else 'MISS'} | {row['cpu']} | "
            f"{'PASS' if row['cpu_ok'] else 'MISS'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller step counts and grid slice")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent, help="folder for the results")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore", UserWarning)
    begin = time.perf_counter()
    results: dict[str, Any] = {
        "quick": args.quick,
        "command": "python benchmarks/bench.py" + (" --quick" if args.quick else ""),
        "machine": machine(),
    }
    print("(a, b) floor and learn() ...", flush=True)
    # 20000 steps = 1000 Toy trials = rl-zoo's TD3/DDPG budget for Pendulum-v1.
    # Nine repeats: on a shared VM single runs vary by a tenth, and the best of five still moved by 0.1x.
    results["learn"] = bench_learn(4000 if args.quick else 20000, repeats=3 if args.quick else 9)
    print("(c) TD3, DDPG ...", flush=True)
    # Always at rl-zoo's budget: below learning_starts TD3 and DDPG would never train.
    results["sb3"] = {algo: bench_sb3(algo, 20000, 500 if args.quick else None) for algo in ("td3", "ddpg")}
    print("(f) profile of learn() ...", flush=True)
    results["profile"] = bench_profile(4000 if args.quick else 20000, repeats=2 if args.quick else 3)
    print("(d) train() vs feature count ...", flush=True)
    results["scaling"] = bench_scaling(budget_s=0.3 if args.quick else 1.0, rounds=1 if args.quick else 3)
    print("(e) Toy grid slice ...", flush=True)
    results["grid"] = bench_grid(2 if args.quick else 4, 10 if args.quick else GRID_SEEDS, workers=2)
    print("(g) the abstractions' per-call costs ...", flush=True)
    results["micro"] = bench_micro(2000 if args.quick else 20000)
    results["total_seconds"] = time.perf_counter() - begin
    results["targets"] = evaluate_targets(results)
    text = report(results)
    print()
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(results, indent=2, default=float) + "\n")
    (args.out / "RESULTS.md").write_text(text)
    print(f"wrote {args.out / 'results.json'} and {args.out / 'RESULTS.md'}")


if __name__ == "__main__":
    main(sys.argv[1:])
