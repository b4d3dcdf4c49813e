"""
The evidence behind the pieces of the shared learning rule, printed as tables.

    python scripts/check_learning_rule.py [--seeds N] [--workers W]

1. **The critic's first discount** (``critic_gamma_start``): on ``LQR2D-v0`` at the gain ``K = 0``,
   the cosine between the compatible weights of one trial's critic fit and the true ``∂Q/∂a``
   (from the discounted Lyapunov equation), with the critic's γ = 0.99 and 0.95, on 1 and 3 episodes.
2. **The Toy MDP with blobs** (``ToyMDP-v0``, 4,000 steps, 25 seeds): the mean greedy discounted return
   (200 episodes per seed) of ``NDPG(env)`` and ``DPG(env)`` with their defaults, of NDPG without the
   trust region's averaging, of NDPG with the averaging but σ annealed until the end of the run, and of
   NDPG with the anneal alone (``behaviour_std="anneal"``).
3. **The LQR family** (``LQR1D-v0``, ``LQR2D-v0`` at 15k steps, ``LQR4D-v0`` at 15k and 20k, the random
   ``LQR-v0`` at 15k): the
   relative gain error of NDPG with its defaults and without the averaging, against the Riccati gain
   at γ = 0.99.
4. **Pendulum-v1** (the benchmark's 13 × 13 angle RBF features, 100k steps): NDPG's mean return over
   20 deterministic episodes, and over the next 200 (one Pendulum episode's return depends much on its
   start state, so 20 episodes of one policy scatter by tens), with its defaults, without Kesten's rule
   in the averaging phase (``reversal_decay=None``, the default before it), at a constant trust radius
   (no time decay either), and with the anneal alone (``behaviour_std="anneal"``, the default before
   ``"adaptive"``).
5. **The default exploration** (``behaviour_std="model_range"``, on these tasks the adaptive rule's σ) against the anneal alone
   and against a fixed white σ = 0.4: NDPG on Swimmer-v5 (50k steps, 10 seeds; the benchmark's linear features),
   on MountainCarContinuous-v0 (50k steps, 8 seeds; 5 RBF centres per dimension) and on InvertedPendulum-v5
   (20k steps, 20 seeds; linear features), the mean return over 20 deterministic episodes.
6. **The critic's actions** (``critic_actions``): on ``LQR4D-v0`` held at the Riccati gain ``K*``, the
   relative error of the maximiser of one critic fit (10 trials of data, the Newton step's target) with
   the executed actions (the default) and with the draws, for σ = 0.1 … 0.6 (12 seeds); and NDPG's mean
   return over 20 deterministic episodes with each, on InvertedPendulum-v5 (20k steps, 10 seeds) and
   Swimmer-v5 (50k steps, 20 seeds), paired by seed.
7. **The critic's instruments** (``critic_instruments``): NDPG's mean return over 20 deterministic
   episodes with the behaviour noise as the instruments of the critic's action block and with the action
   features themselves (the default), paired by seed: InvertedPendulum-v5 (20k steps, 20 seeds),
   Swimmer-v5 (50k steps, 20 seeds), MountainCarContinuous-v0 (50k steps, 8 seeds), and Pendulum-v1 (100k
   steps, 6 seeds) over the 200 episodes after the first 20.

8. **The baseline of linear features** (``LinearFeatures.default_baseline``): NDPG's mean return over 20
   deterministic episodes with the quadratic baseline (the default) and with the linear one
   (``value_features="policy"``), paired by seed: InvertedPendulum-v5 (20k steps, 10 seeds) and Swimmer-v5
   (50k steps, 10 seeds); and the gain error on ``LQR1D-v0`` and ``LQR2D-v0`` (15k steps, seeds 0-2) with
   linear features without bias and each baseline. ``benchmarks/held_out.py`` has six more MuJoCo tasks with both.
9. **The critic's error at the optimum**: on ``LQR4D-v0`` held at the Riccati gain ``K*`` (the critic's
   discount fixed), 200 trials after the critic's window has filled, 4 seeds: the gain error of the mean of
   the fits' maximisers (what the averaging phase averages), and how many standard errors (over the fits on
   disjoint windows) the mean compatible weights lie from their true value 0, for critic windows of 3, 10
   (the default) and 40 trials, without reward centring, on the LQR without its process noise, with white
   noise of a fixed σ = 0.1, 0.2 and 0.4 instead of the default exploration, and with the data collected at
   the gain 1.3 K* (the critic still evaluating K*, as a window of a learning run holds older θ's data);
   and with the baseline's constant shrunk by the ridge (the thesis's critic), at the default exploration,
   at σ = 0.4 and without the process noise.
10. **SPG's σ_π** (``policy_std``): SPG and NSPG with their defaults, whose σ_π follows the exploration's
   σ, and on-policy from a fixed σ_π = 0.5 (``policy_std=0.5, behaviour_std=None``, their default before and
   the thesis's sampling), 10 seeds paired, at the control benchmark's budgets and features: the gain error on
   the three LQRs, and the mean return over 20 deterministic episodes on the Toy MDP, the grid world, the
   Cart Pole, MountainCarContinuous-v0, InvertedPendulum-v5, Swimmer-v5 and Pendulum-v1.
   ``benchmarks/held_out.py`` has both on six more MuJoCo tasks.
11. **SPG's importance weights** (``importance_weighting``): SPG and NSPG with their defaults, whose samples
   the critic fits unweighted, and with every sample weighted by the clipped ``ρ = π/β`` (Degris et al.
   2012; their default before), 10 seeds paired, on part 10's tasks.
12. **The mean of the iterates** (the trust region's ``averaging_start``): NDPG and SPG with their defaults
   (parts 12-15 with the adaptive exploration, :data:`ADAPTIVE`, with which they were documented),
   10 seeds; of each run, the last iterate and the mean of the averaging phase's iterates (what ``learn()``
   returns), paired: the gain error on ``LQR4D-v0`` and ``LQR-v0`` (15k steps), and the mean return over 20
   deterministic episodes on Pendulum-v1, the Toy MDP, the Cart Pole, MountainCarContinuous-v0,
   InvertedPendulum-v5 and Swimmer-v5 at the control benchmark's budgets and features.
13. **The constant in the ridge** (``critic_ridge_intercept``): NDPG and NSPG with their defaults, whose
   critic leaves the baseline's constant out of the ridge, and with it shrunk as the thesis's critic does,
   10 seeds paired: the gain error on ``LQR4D-v0`` and ``LQR-v0`` (15k steps), and the mean return over 20
   deterministic episodes on Pendulum-v1, the Toy MDP, the Grid World, the Cart Pole,
   MountainCarContinuous-v0, InvertedPendulum-v5 and Swimmer-v5 at the control benchmark's budgets.
14. **The exploration's final σ**: NDPG with its defaults (the anneal ends at σ = 0.1) and with the anneal
   ending at 0.3, 10 seeds paired, on part 13's tasks but Swimmer-v5 (the longest runs).
15. **The anneal's length**: NDPG with its defaults (the anneal ends, and the averaging starts, at half the
   planned trials) and with both at 0.3, which leaves the average more trials, 10 seeds paired, on part 14's tasks.
16. **The model-range exploration** (``behaviour_std="model_range"``, the deterministic classes' default):
   NDPG and DPG with it, whose σ also widens while a lack-of-fit check finds the critic's quadratic model
   adequate, and with the adaptive rule alone (the default before), 10 seeds paired: the gain error on the four
   LQRs (15k steps), and the mean return over 20 deterministic episodes on part 13's other tasks at the control
   benchmark's budgets; NSPG with both on the LQRs (it keeps the adaptive rule); and NDPG and NSPG with a fixed
   σ = 0.4 on ``LQR1D-v0`` in its box and in one ten times wider, which shows why.
17. **The spread of the LQR gains**: NDPG and DPG on the four LQRs (15k steps, 40 seeds), with their defaults,
   whose trust region averages from 0.3 of the run once the model-range exploration holds σ at its widest, and
   with the averaging from 0.5 whatever the exploration does (the default before): each seed's gain error against
   the error of the seeds' mean gain (a bias or a variance). Then the averaging from 0.3 of the planned trials in
   every run, against the defaults, for NDPG, DPG, SPG and NSPG, 10 seeds paired on part 16's tasks.
18. **LQRs no setting was chosen on**: six random systems of ``LQR-v0``'s family (2 to 6 states, 1 to 3 actions),
   NDPG with its defaults and with the averaging from 0.5 whatever the exploration does, 15k steps, 10 seeds.

About 55 minutes on 2 cores in the last full run before part 16, which took 9 to 12 more, and part 17 about
22 (part 13 about 9, parts 10 and 11 about 8 each, part 4 about 6, parts 7 and 12 about 5, part 5 about 4, the
others 3 or less); needs the ``bench`` extra, as
``benchmarks/control.py`` does, whose task definitions (feature maps, the LQRs' γ) it reuses.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import control  # the control benchmark's tasks: their feature maps and the LQRs' γ

LQR_POLICY = control.LQR_FEATURES
PENDULUM_POLICY = control.TASKS["Pendulum-v1"].policy_kwargs
NO_AVERAGING = {"step_rule_kwargs": {"averaging_start": None}}
ANNEAL_TO_THE_END = {"behaviour_std_kwargs": {"fraction": 1.0}}
#: The trust region and exploration of the version before the averaging: σ annealed until the end, no averaging.
PREVIOUS = {"behaviour_std_kwargs": {"fraction": 1.0}, "step_rule_kwargs": {"averaging_start": None}}
NO_KESTEN = {"step_rule_kwargs": {"reversal_decay": None}}
CONSTANT_RADIUS = {"step_rule_kwargs": {"decay_trials": None, "reversal_decay": None}}
ANNEAL = {"behaviour_std": "anneal"}
#: Parts 12-15 were measured, and are documented, with the deterministic classes' exploration of their time,
#: the adaptive rule (SPG's and NSPG's default still); part 16 measures what the model range changes.
ADAPTIVE = {"behaviour_std": "adaptive"}
EXPLORATION_VARIANTS = (
    ({}, "defaults (model_range)"),
    (ANNEAL, "anneal"),
    ({"behaviour_std": 0.4}, "fixed σ = 0.4, white"),
)
#: ``LQR-v0`` is the generic family's default draw (3 states, 2 actions, random A and B): a task none was tuned on.
LQR_BUDGETS = (
    ("LQR1D-v0", 15_000),
    ("LQR2D-v0", 15_000),
    ("LQR4D-v0", 15_000),
    ("LQR4D-v0", 20_000),
    ("LQR-v0", 15_000),
)


def true_action_gradient(gamma: float) -> np.ndarray:
    """:return: ``G`` with ``∂Q/∂a = G s`` on ``LQR2D-v0`` at ``K = 0``, ``a = 0``, discount ``gamma``"""
    import scipy.linalg

    from sb3_dpg_envs.lqr import lqr_parameters

    lqr = lqr_parameters("LQR2D-v0")
    # Q^0(s, a) = -sᵀQs - aᵀRa + γ V(As + Ba), V(x) = -xᵀPx + c: ∂Q/∂a at a = 0 is -2γ BᵀPA s.
    value = scipy.linalg.solve_discrete_lyapunov(np.sqrt(gamma) * lqr.A.T, lqr.Q)
    return -2 * gamma * lqr.B.T @ value @ lqr.A


def _cosine(x: np.ndarray, y: np.ndarray) -> float:
    return float(np.sum(x * y) / np.linalg.norm(x) / np.linalg.norm(y))


def first_direction_cosine(critic_gamma: float, n_episodes: int, seed: int) -> float:
    """:return: cos(w, ∂Q/∂a) of one trial's critic fit on ``LQR2D-v0`` at ``K = 0``"""
    from sb3_dpg import NDPG

    true_weights = true_action_gradient(critic_gamma)
    model = NDPG(
        "LQR2D-v0", seed=seed, n_episodes=n_episodes, gamma=critic_gamma, critic_gamma_start=None, policy_kwargs=LQR_POLICY
    )
    model.learn(1)  # one trial: the critic's first fit
    weights = model.policy.critic.compatible_weights[: model.policy.n_params].reshape(true_weights.shape)
    return _cosine(weights, true_weights)


def toy_return(name: str, kwargs: dict[str, Any], seed: int) -> float:
    """:return: the mean greedy discounted return over 200 episodes after 4,000 steps on ``ToyMDP-v0``"""
    import gymnasium as gym

    import sb3_dpg
    from sb3_dpg.common.evaluation import evaluate_greedy

    model = sb3_dpg.ALGORITHMS[name]("ToyMDP-v0", seed=seed, **kwargs).learn(4000)
    env = gym.make("ToyMDP-v0").unwrapped
    evaluation = evaluate_greedy(model.policy.greedy_actions(), env, 200, model.gamma, np.random.default_rng(10_000 + seed))
    return float(np.mean(evaluation.discounted_returns))


def _optimal_gain(env_id: str, env_kwargs: dict[str, Any] | None = None) -> np.ndarray:
    """:return: the Riccati gain ``K*`` of the LQR ``env_id`` (made with ``env_kwargs``) at the benchmark's γ"""
    import gymnasium as gym

    from sb3_dpg_envs.lqr import optimal_gain

    return optimal_gain(gym.make(env_id, **(env_kwargs or {})).unwrapped, control.LQR_GAMMA).gain


def _gain_error(model: Any, env_id: str) -> float:
    """:return: ``‖K - K*‖_F / ‖K*‖_F`` of the gain ``model``'s policy applies, against the Riccati gain at the LQR's γ"""
    from sb3_dpg_envs.lqr import gain_of, relative_gain_error

    return relative_gain_error(gain_of(model), _optimal_gain(env_id))


def _evaluation_env(env_id: str, seed: int) -> Any:
    """:return: the env that the returns of the run with ``seed`` are measured on: SB3's ``Monitor``, seeded apart"""
    import gymnasium as gym
    from stable_baselines3.common.monitor import Monitor

    env = Monitor(gym.make(env_id))
    env.reset(seed=10_000 + seed)
    return env


def _mean_return(model: Any, env: Any, n_episodes: int = 20) -> float:
    """:return: the mean return of ``model``'s deterministic policy over the next ``n_episodes`` of ``env``"""
    from stable_baselines3.common.evaluation import evaluate_policy

    return float(evaluate_policy(model, env, n_eval_episodes=n_episodes, deterministic=True)[0])


def lqr_gain(
    env_id: str,
    budget: int,
    seed: int,
    kwargs: dict[str, Any] | None = None,
    algorithm: str = "NDPG",
    env_kwargs: dict[str, Any] | None = None,
) -> np.ndarray:
    """
    :return: the gain ``K`` (``a = -K s``) of ``algorithm`` (a class name) after ``budget`` steps, with ``kwargs``,
        on ``env_id`` made with ``env_kwargs``
    """
    import gymnasium as gym

    import sb3_dpg
    from sb3_dpg_envs.lqr import gain_of

    kwargs = dict(kwargs or {})
    policy_kwargs = kwargs.pop("policy_kwargs", LQR_POLICY)
    env = gym.make(env_id, **(env_kwargs or {}))
    return gain_of(sb3_dpg.ALGORITHMS[algorithm](env, seed=seed, policy_kwargs=policy_kwargs, **kwargs).learn(budget))


def lqr_gain_error(env_id: str, budget: int, kwargs: dict[str, Any], seed: int, algorithm: str = "NDPG") -> float:
    """:return: ``‖K - K*‖_F / ‖K*‖_F`` of ``algorithm`` (a class name) after ``budget`` steps"""
    from sb3_dpg_envs.lqr import relative_gain_error

    return relative_gain_error(lqr_gain(env_id, budget, seed, kwargs, algorithm), _optimal_gain(env_id))


def final_returns(
    env_id: str, budget: int, kwargs: dict[str, Any], seed: int, more_episodes: int = 0, algorithm: str = "NDPG"
) -> list[float]:
    """
    :return: the mean return of ``algorithm`` (a class name) over 20 deterministic episodes after ``budget``
        steps (the benchmark's features), and with ``more_episodes`` the mean over that many further
        episodes of the same policy
    """
    import sb3_dpg

    kwargs = dict(kwargs)
    policy_kwargs = {**control.TASKS[env_id].policy_kwargs, **kwargs.pop("policy_kwargs", {})}
    model = sb3_dpg.ALGORITHMS[algorithm](env_id, seed=seed, policy_kwargs=policy_kwargs, **kwargs).learn(budget)
    env = _evaluation_env(env_id, seed)
    means = [_mean_return(model, env)]
    if more_episodes:
        means.append(_mean_return(model, env, more_episodes))
    return means


def last_iterate_and_mean(env_id: str, budget: int, seed: int, algorithm: str) -> tuple[float, float]:
    """
    :return: of one run of ``algorithm`` with its defaults but the adaptive exploration (:data:`ADAPTIVE`), the gain
        error % (an LQR) or the mean return over 20
        deterministic episodes (the benchmark's features) of the last iterate and of the mean of the averaging
        phase's iterates, which ``learn()`` leaves in the policy; both on the same episodes
    """
    import sb3_dpg

    lqr = env_id.startswith("LQR")
    policy_kwargs = LQR_POLICY if lqr else control.TASKS[env_id].policy_kwargs
    model = sb3_dpg.ALGORITHMS[algorithm](env_id, seed=seed, policy_kwargs=policy_kwargs, **ADAPTIVE)
    train, iterate = model.train, []

    def train_and_keep_the_iterate() -> None:
        train()
        iterate[:] = [model.policy.theta.copy()]

    model.train = train_and_keep_the_iterate  # type: ignore[method-assign]
    model.learn(budget)
    results = []
    for theta in (iterate[0], model.policy.theta.copy()):
        model.policy.theta[...] = theta
        results.append(100 * _gain_error(model, env_id) if lqr else _mean_return(model, _evaluation_env(env_id, seed)))
    return results[0], results[1]


def held_at_the_optimum(
    seed: int, env_kwargs: dict[str, Any] | None = None, behaviour_gain: float = 1.0, **kwargs: Any
) -> Any:
    """
    :param env_kwargs: keyword arguments of the env (``noise_std=0.0`` for deterministic dynamics)
    :param behaviour_gain: the data are collected with the gain ``behaviour_gain · K*`` (the critic still
        evaluates ``K*``): data of an older θ, as a critic window holds in a learning run
    :return: NDPG on ``LQR4D-v0`` (the LQR features, γ of the benchmark, the critic's discount fixed)
        whose critic evaluates the Riccati gain ``K*`` after each trial, and whose θ stays where it
        collects; it keeps ``maximisers`` (θ of the maximiser of the trial's critic fit, ``None`` where
        the fit was not concave) and ``compatible_weights`` (the fit's ``w``)
    """
    import gymnasium as gym

    from sb3_dpg import NDPG
    from sb3_dpg_envs.lqr import optimal_gain

    class HeldAtItsStart(NDPG):
        """NDPG whose θ stays where it collects; each trial's critic evaluates ``target`` and keeps its maximiser."""

        def train(self) -> None:
            self.policy.theta[:] = self.target
            super().train()
            fit = self._pending_diagnostics[1]
            newton_step = self.policy.newton_step(fit)
            self.maximisers.append(None if newton_step is None else self.target + newton_step)
            self.compatible_weights.append(fit.compatible_weights[: self.policy.n_params].copy())
            self.policy.theta[:] = behaviour_gain * self.target

    env = gym.make("LQR4D-v0", **(env_kwargs or {}))
    model = HeldAtItsStart(
        env, seed=seed, critic_gamma_start=None, gamma=control.LQR_GAMMA, policy_kwargs=LQR_POLICY, **kwargs
    )
    model.maximisers, model.compatible_weights = [], []
    optimum = optimal_gain(env.unwrapped, control.LQR_GAMMA).gain
    model.target = (-optimum / model.policy.action_half_width[:, None]).ravel()  # gain_of's inverse
    model.policy.theta[:] = behaviour_gain * model.target
    model.optimum = optimum
    return model


def maximiser_error(sigma: float, critic_actions: str, seed: int) -> float:
    """
    :return: ``‖K̂ - K*‖_F / ‖K*‖_F`` of the maximiser ``K̂`` of one critic fit on ``LQR4D-v0``: the fit of
        the 10th trial (its window holds all 10), collected with θ held at ``K*`` and white noise of ``sigma``
        half-widths
    """
    from sb3_dpg_envs.lqr import gain_of, relative_gain_error

    model = held_at_the_optimum(seed, behaviour_std=sigma, critic_actions=critic_actions)
    model.learn(10 * model.env.envs[0].spec.max_episode_steps)
    if model.maximisers[-1] is None:
        return float("inf")  # the fit was not concave: no maximiser
    model.policy.theta[:] = model.maximisers[-1]
    return relative_gain_error(gain_of(model), model.optimum)


def critic_error_at_the_optimum(kwargs: dict[str, Any], seed: int, trials: int = 200) -> tuple[float, float]:
    """
    :param kwargs: NDPG's keyword arguments, and ``env_kwargs`` for the env's
    :return: on ``LQR4D-v0`` held at ``K*`` for ``trials`` trials (after the critic's window has filled):
        the relative gain error of the mean of the fits' maximisers, and the largest ``|t|`` of the mean
        compatible weights (whose true value at the optimum is 0) over the fits on disjoint windows,
        ``t`` = mean / standard error (the fits of overlapping windows are not independent)
    """
    from sb3_dpg_envs.lqr import gain_of, relative_gain_error

    model = held_at_the_optimum(seed, **kwargs)
    window = model.critic_window
    model.learn((window + trials) * model.env.envs[0].spec.max_episode_steps)
    maximisers = [theta for theta in model.maximisers[window:] if theta is not None]
    weights = np.array(model.compatible_weights[window::window])
    t_values = weights.mean(axis=0) / (weights.std(axis=0, ddof=1) / np.sqrt(len(weights)))
    model.policy.theta[:] = np.mean(maximisers, axis=0)
    return relative_gain_error(gain_of(model), model.optimum), float(np.max(np.abs(t_values)))


def _mean_and_ci(values: list[float]) -> str:
    array = np.asarray(values)
    return f"{array.mean():.3f} ± {1.96 * array.std(ddof=1) / np.sqrt(len(array)):.3f}"


def print_first_directions(pool: concurrent.futures.Executor) -> None:
    print("1. LQR2D-v0 at K = 0: cos(w, ∂Q/∂a) of the first critic fit, 12 seeds")
    print(f"{'critic γ':>9} {'episodes':>9} {'cos > 0':>8} {'mean cos':>9}")
    for critic_gamma in (0.99, 0.95):
        for episodes in (1, 3):
            cosines = list(pool.map(first_direction_cosine, [critic_gamma] * 12, [episodes] * 12, range(12)))
            print(f"{critic_gamma:>9} {episodes:>9} {sum(c > 0 for c in cosines):>5}/12 {np.mean(cosines):>9.3f}")
    print(f"cos(∂Q/∂a at γ = 0.99, at γ = 0.95) = {_cosine(true_action_gradient(0.99), true_action_gradient(0.95)):.3f}")


def print_toy_returns(pool: concurrent.futures.Executor) -> None:
    print("2. ToyMDP-v0, 4000 steps, 25 seeds: greedy discounted return (mean ± 95 % CI, min)")
    variants = (
        ("NDPG", {}, "NDPG defaults"),
        ("DPG", {}, "DPG defaults"),
        ("NDPG", NO_AVERAGING, "NDPG averaging_start=None"),
        ("NDPG", ANNEAL_TO_THE_END, "NDPG σ annealed to the end"),
        ("NDPG", PREVIOUS, "NDPG σ to the end, no avg."),
        ("NDPG", ANNEAL, "NDPG anneal"),
    )
    for name, kwargs, label in variants:
        returns = list(pool.map(toy_return, [name] * 25, [kwargs] * 25, range(25)))
        print(f"{label:<28} {_mean_and_ci(returns)}  min {min(returns):.3f}")


def print_lqr_gain_errors(pool: concurrent.futures.Executor, seeds: range) -> None:
    print(f"3. NDPG gain error, seeds {seeds.start}-{seeds.stop - 1}")
    for env_id, budget in LQR_BUDGETS:
        for kwargs, label in (({}, "defaults"), (NO_AVERAGING, "averaging_start=None")):
            n = len(seeds)
            errors = list(pool.map(lqr_gain_error, [env_id] * n, [budget] * n, [kwargs] * n, seeds))
            listed = " ".join(f"{100 * e:.2f}%" for e in errors)
            print(f"{env_id} {budget:>6} {label:<20} max {100 * max(errors):6.2f}%  {listed}")


def print_pendulum_returns(pool: concurrent.futures.Executor, seeds: range) -> None:
    print(
        f"4. Pendulum-v1, 100k steps, NDPG, seeds {seeds.start}-{seeds.stop - 1}: mean return of 20 deterministic "
        "episodes, and of the next 200 (the policy's expected return, without the 20 episodes' luck of the start states)"
    )
    variants = (
        ({}, "defaults"),
        (NO_KESTEN, "reversal_decay=None"),
        (CONSTANT_RADIUS, "constant radius"),
        (ANNEAL, "anneal"),
    )
    for kwargs, label in variants:
        n = len(seeds)
        results = list(pool.map(final_returns, ["Pendulum-v1"] * n, [100_000] * n, [kwargs] * n, seeds, [200] * n))
        twenty, more = [r[0] for r in results], [r[1] for r in results]
        print(f"{label:<18} 20 episodes {_mean_and_ci(twenty)}  " + " ".join(f"{r:.1f}" for r in twenty))
        print(f"{'':<18} 200 more   {_mean_and_ci(more)}  " + " ".join(f"{r:.1f}" for r in more))


def print_exploration_returns(pool: concurrent.futures.Executor) -> None:
    print("5. NDPG's exploration: mean return of 20 deterministic episodes (mean ± 95 % CI, min)")
    tasks = (("Swimmer-v5", 50_000, 10), ("MountainCarContinuous-v0", 50_000, 8), ("InvertedPendulum-v5", 20_000, 20))
    for env_id, budget, n_seeds in tasks:
        for kwargs, label in EXPLORATION_VARIANTS:
            results = pool.map(final_returns, [env_id] * n_seeds, [budget] * n_seeds, [kwargs] * n_seeds, range(n_seeds))
            returns = [twenty for twenty, *_ in results]
            print(f"{env_id:<25} {label:<24} {_mean_and_ci(returns)}  min {min(returns):.1f}")


def print_critic_actions(pool: concurrent.futures.Executor) -> None:
    print("6. The critic's actions, executed (clipped to the box; the default) or the draws")
    print("LQR4D-v0 at K*: relative error of one fit's maximiser (10 trials), 12 seeds: median, max")
    for sigma in (0.1, 0.2, 0.4, 0.6):
        cells = []
        for critic_actions in ("executed", "behaviour"):
            errors = 100 * np.array(list(pool.map(maximiser_error, [sigma] * 12, [critic_actions] * 12, range(12))))
            cells.append(f"{critic_actions} {np.median(errors):6.2f}% {errors.max():6.2f}%")
        print(f"σ = {sigma:<4} " + "   ".join(cells))
    tasks = (("InvertedPendulum-v5", 20_000, 10), ("Swimmer-v5", 50_000, 20))
    print_paired(pool, "critic_actions", ("executed", "behaviour"), tasks)


def print_critic_instruments(pool: concurrent.futures.Executor) -> None:
    print("7. The critic's instruments, the behaviour noise or the action features themselves (the default)")
    tasks = (("InvertedPendulum-v5", 20_000, 20), ("Swimmer-v5", 50_000, 20), ("MountainCarContinuous-v0", 50_000, 8))
    print_paired(pool, "critic_instruments", ("noise", "features"), tasks)
    print_paired(pool, "critic_instruments", ("noise", "features"), (("Pendulum-v1", 100_000, 6),), more_episodes=200)


def print_baselines(pool: concurrent.futures.Executor) -> None:
    print("8. The baseline of linear features: quadratic (the default) or linear ([s, 1], value_features='policy')")
    print("NDPG gain error with linear features without bias, seeds 0-2")
    for env_id, budget in (("LQR1D-v0", 15_000), ("LQR2D-v0", 15_000)):
        for baseline in (None, "policy"):
            kwargs = {"policy_kwargs": {**control.LINEAR_NO_BIAS, "value_features": baseline}}
            errors = list(pool.map(lqr_gain_error, [env_id] * 3, [budget] * 3, [kwargs] * 3, range(3)))
            label = "quadratic (default)" if baseline is None else "[s, 1]"
            print(f"{env_id} {budget:>6} {label:<20} " + " ".join(f"{100 * e:.2f}%" for e in errors))
    tasks = (("InvertedPendulum-v5", 20_000, 10), ("Swimmer-v5", 50_000, 10))
    print_paired(pool, "value_features", ("quadratic", "policy"), tasks, of_the_policy=True)


def print_critic_error(pool: concurrent.futures.Executor) -> None:
    print("9. The critic's error at the optimum: LQR4D-v0 held at K*, 200 trials after the window filled, 4 seeds")
    print("gain error of the mean maximiser (mean over seeds); largest |t| of the mean w over disjoint windows (true w = 0)")
    for kwargs, label in (
        ({"critic_window": 3}, "window 3"),
        ({}, "window 10 (default)"),
        ({"critic_window": 40}, "window 40"),
        ({"critic_reward_centering": False}, "window 10, uncentred"),
        ({"env_kwargs": {"noise_std": 0.0}}, "window 10, no process noise"),
        ({"behaviour_std": 0.1}, "window 10, white σ = 0.1"),
        ({"behaviour_std": 0.2}, "window 10, white σ = 0.2"),
        ({"behaviour_std": 0.4}, "window 10, white σ = 0.4"),
        ({"behaviour_gain": 1.3}, "window 10, data at 1.3 K*"),
        ({"critic_ridge_intercept": True}, "window 10, constant shrunk"),
        ({"critic_ridge_intercept": True, "behaviour_std": 0.4}, "constant shrunk, σ = 0.4"),
        ({"critic_ridge_intercept": True, "env_kwargs": {"noise_std": 0.0}}, "constant shrunk, no noise"),
    ):
        results = list(pool.map(critic_error_at_the_optimum, [kwargs] * 4, range(4)))
        errors, t_values = (np.array(column) for column in zip(*results, strict=True))
        listed = " ".join(f"{100 * e:.2f}%" for e in errors)
        print(f"{label:<28} {100 * errors.mean():5.2f}%  ({listed})  max |t| {' '.join(f'{t:.1f}' for t in t_values)}")


def _at_benchmark_budgets(env_ids: tuple[str, ...]) -> tuple[tuple[str, int], ...]:
    """:return: each env id with the control benchmark's budget for it"""
    return tuple((env_id, control.TASKS[env_id].budget) for env_id in env_ids)


#: The control benchmark's tasks besides the LQRs that the paired parts run, at its budgets and features.
BENCHMARK_TASKS = (
    "Pendulum-v1",
    "ToyMDP-v0",
    "GridWorldMDP-v0",
    "CartPoleMDP-v0",
    "MountainCarContinuous-v0",
    "InvertedPendulum-v5",
    "Swimmer-v5",
)
#: The LQRs at the 15k steps of issue 10's gain target.
LQRS_AT_THE_TARGET = (("LQR4D-v0", 15_000), ("LQR-v0", 15_000))
#: Part 10's tasks: the three LQRs of the benchmark (gain error) and the others, at its budgets and features.
SPG_TASKS = _at_benchmark_budgets(("LQR1D-v0", "LQR2D-v0", "LQR4D-v0", *BENCHMARK_TASKS))


def print_spg_sigma(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"10. SPG's σ_π: following the exploration (the default) or fixed at 0.5, on-policy; {n_seeds} seeds, paired, "
        "the control benchmark's budgets and features: gain error % on the LQRs, else the mean return of 20 "
        "deterministic episodes (mean ± 95 % CI, min / max)"
    )
    variants = (("follows", {}), ("σ_π=0.5", control.SPG_ON_POLICY))
    print_paired_variants(pool, variants, SPG_TASKS, ("SPG", "NSPG"), n_seeds)


def print_spg_weights(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"11. SPG's importance weights: the samples unweighted (the default) or weighted by ρ = π/β; {n_seeds} seeds, "
        "paired, the control benchmark's budgets and features: gain error % on the LQRs, else the mean return of 20 "
        "deterministic episodes (mean ± 95 % CI, min / max)"
    )
    variants = (("unweighted", {}), ("weighted", {"importance_weighting": True}))
    print_paired_variants(pool, variants, SPG_TASKS, ("SPG", "NSPG"), n_seeds)


#: Part 12's tasks and budgets: the LQRs at the gain target's budget, and the benchmark's tasks but the Grid World.
AVERAGING_TASKS = LQRS_AT_THE_TARGET + _at_benchmark_budgets(tuple(t for t in BENCHMARK_TASKS if t != "GridWorldMDP-v0"))


def print_iterate_averaging(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"12. The last iterate and the mean of the averaging phase's iterates (what learn() returns), of the same "
        f"runs, with the adaptive exploration; {n_seeds} seeds: gain error % on the LQRs, else the mean return of 20 "
        "deterministic episodes (mean ± 95 % CI, min / max)"
    )
    n = n_seeds
    for env_id, budget in AVERAGING_TASKS:
        for algorithm in ("NDPG", "SPG"):
            runs = list(pool.map(last_iterate_and_mean, [env_id] * n, [budget] * n, range(n), [algorithm] * n))
            cells = []
            for label, values in (("last iterate", [r[0] for r in runs]), ("mean", [r[1] for r in runs])):
                cells.append(f"{label} {_mean_and_ci(values)} ({min(values):.2f} / {max(values):.2f})")
            difference = _mean_and_ci([mean - last for last, mean in runs])
            print(f"{env_id:<25} {budget:>6} {algorithm:<5} " + "   ".join(cells) + f"   mean - last {difference}")


#: Part 13's tasks and budgets: the LQRs at the gain target's budget, and the benchmark's tasks at theirs.
INTERCEPT_TASKS = LQRS_AT_THE_TARGET + _at_benchmark_budgets(BENCHMARK_TASKS)
#: Parts 14's and 15's: part 13's but Swimmer-v5, the longest runs.
WIDTH_TASKS = tuple(task for task in INTERCEPT_TASKS if task[0] != "Swimmer-v5")


def print_paired_variants(
    pool: concurrent.futures.Executor,
    variants: tuple[tuple[str, dict[str, Any]], tuple[str, dict[str, Any]]],
    tasks: tuple[tuple[str, int], ...],
    algorithms: tuple[str, ...],
    n_seeds: int,
) -> None:
    """
    Print each algorithm's results on ``tasks`` (env id, budget) with each of two variants (label, keyword
    arguments), and their difference paired by seed: the gain error % on an LQR, else the mean return of 20
    deterministic episodes (the benchmark's features).
    """
    n = n_seeds
    (first, _), (second, _) = variants
    for env_id, budget in tasks:
        for algorithm in algorithms:
            values = {}
            for label, kwargs in variants:
                if env_id.startswith("LQR"):
                    runs = pool.map(lqr_gain_error, [env_id] * n, [budget] * n, [kwargs] * n, range(n), [algorithm] * n)
                    values[label] = 100 * np.array(list(runs))
                else:
                    arguments = ([env_id] * n, [budget] * n, [kwargs] * n, range(n), [0] * n, [algorithm] * n)
                    values[label] = np.array([means[0] for means in pool.map(final_returns, *arguments)])
            cells = [f"{label} {_mean_and_ci(list(x))} ({x.min():.2f} / {x.max():.2f})" for label, x in values.items()]
            difference = _mean_and_ci(list(values[first] - values[second]))
            print(f"{env_id:<25} {budget:>6} {algorithm:<5} " + "   ".join(cells) + f"   {first} - {second} {difference}")


def print_constant_in_the_ridge(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"13. The baseline's constant left out of the ridge (the default) or shrunk with the rest "
        f"(critic_ridge_intercept=True), with the adaptive exploration; {n_seeds} seeds paired: gain error % on the "
        "LQRs, else the mean return of 20 deterministic episodes (mean ± 95 % CI, min / max)"
    )
    variants = (("free", ADAPTIVE), ("shrunk", {**ADAPTIVE, "critic_ridge_intercept": True}))
    print_paired_variants(pool, variants, INTERCEPT_TASKS, ("NDPG", "NSPG"), n_seeds)


def print_final_width(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"14. The exploration's final σ: the default 0.1 against 0.3 (behaviour_std_kwargs=dict(final=0.3)), NDPG "
        "with the adaptive exploration, "
        f"{n_seeds} seeds paired: gain error % on the LQRs, else the mean return of 20 deterministic episodes "
        "(mean ± 95 % CI, min / max)"
    )
    variants = (("0.1", ADAPTIVE), ("0.3", {**ADAPTIVE, "behaviour_std_kwargs": {"final": 0.3}}))
    print_paired_variants(pool, variants, WIDTH_TASKS, ("NDPG",), n_seeds)


def print_anneal_length(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"15. The anneal's length and the averaging's start: both at the default 0.5 of the planned trials against "
        f"both at 0.3 (behaviour_std_kwargs=dict(fraction=0.3), step_rule_kwargs=dict(averaging_start=0.3)), NDPG "
        "with the adaptive exploration, "
        f"{n_seeds} seeds paired: gain error % on the LQRs, else the mean return of 20 deterministic episodes "
        "(mean ± 95 % CI, min / max)"
    )
    earlier = {**ADAPTIVE, "behaviour_std_kwargs": {"fraction": 0.3}, "step_rule_kwargs": {"averaging_start": 0.3}}
    print_paired_variants(pool, (("0.5", ADAPTIVE), ("0.3", earlier)), WIDTH_TASKS, ("NDPG",), n_seeds)


#: Part 16's: every LQR at the gain target's budget, and the benchmark's tasks at theirs.
MODEL_RANGE_TASKS = tuple(
    (env_id, 15_000) for env_id in ("LQR1D-v0", "LQR2D-v0", "LQR4D-v0", "LQR-v0")
) + _at_benchmark_budgets(BENCHMARK_TASKS)


def clipped_lqr_gain_error(action_bound: float, behaviour_std: float, seed: int, algorithm: str) -> float:
    """:return: the gain error % on ``LQR1D-v0`` with the action box ``[-action_bound, action_bound]``, 15k steps"""
    import gymnasium as gym

    import sb3_dpg
    from sb3_dpg_envs.lqr import gain_of, optimal_gain, relative_gain_error

    env = gym.make("LQR1D-v0", action_bound=action_bound)
    model = sb3_dpg.ALGORITHMS[algorithm](env, seed=seed, policy_kwargs=LQR_POLICY, behaviour_std=behaviour_std)
    model.learn(15_000)
    return 100 * relative_gain_error(gain_of(model), optimal_gain(env.unwrapped, control.LQR_GAMMA).gain)


def model_range_state(env_id: str, budget: int, seed: int) -> tuple[float, float, float]:
    """:return: NDPG's model-range width σ_w and misfit at the end of a run with its defaults, and its largest σ_w"""
    import sb3_dpg

    policy_kwargs = LQR_POLICY if env_id.startswith("LQR") else control.TASKS[env_id].policy_kwargs
    model = sb3_dpg.NDPG(env_id, seed=seed, policy_kwargs=policy_kwargs)
    exploration, widest = model.exploration, []
    observe = exploration.observe_model_check

    def observe_and_record(check: Any) -> None:
        observe(check)
        widest.append(exploration.width)

    exploration.observe_model_check = observe_and_record  # type: ignore[method-assign]
    model.learn(budget)
    return exploration.width, exploration.misfit, max(widest, default=exploration.width)


def print_model_range(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"16. The exploration widened while the critic's quadratic model holds (behaviour_std='model_range', the "
        f"deterministic classes' default) against the adaptive rule alone (behaviour_std='adaptive', the default "
        f"before, and SPG's and NSPG's), {n_seeds} seeds paired: gain error % on the LQRs, else the mean return of "
        "20 deterministic episodes (mean ± 95 % CI, min / max)"
    )
    print("NDPG's σ_w and misfit at the end of the run, and its largest σ_w, seed 0")
    for (env_id, budget), (width, misfit, widest) in zip(
        MODEL_RANGE_TASKS,
        pool.map(model_range_state, *zip(*MODEL_RANGE_TASKS, strict=True), [0] * len(MODEL_RANGE_TASKS)),
        strict=True,
    ):
        print(f"{env_id:<25} {budget:>6} σ_w {width:.3f}  misfit {misfit:.3g}  largest σ_w {widest:.3f}")
    variants = (("model_range", {"behaviour_std": "model_range"}), ("adaptive", {"behaviour_std": "adaptive"}))
    print_paired_variants(pool, variants, MODEL_RANGE_TASKS, ("NDPG", "DPG"), n_seeds)
    print_paired_variants(pool, variants, MODEL_RANGE_TASKS[:4], ("NSPG",), n_seeds)
    print(
        "A wide σ in a clipped box, LQR1D-v0, 15k steps, seeds 0-2: gain error % with a fixed white σ = 0.4 in the "
        "default box [-5, 5], and with the same noise in the env's units (σ = 0.04) in a box ten times wider"
    )
    for algorithm in ("NDPG", "NSPG"):
        cells = []
        for bound, std in ((5.0, 0.4), (50.0, 0.04)):
            errors = list(pool.map(clipped_lqr_gain_error, [bound] * 3, [std] * 3, range(3), [algorithm] * 3))
            cells.append(f"box ±{bound:g}, σ = {std:g}: " + ", ".join(f"{error:.2f}" for error in errors))
        print(f"{algorithm:<5} " + "   ".join(cells))


#: The averaging from mid-run whatever the exploration holds: the trust region's default before ``early_averaging_start``.
MID_RUN_AVERAGING = {"step_rule_kwargs": {"early_averaging_start": None}}


def lqr_gain_errors(
    pool: concurrent.futures.Executor,
    env_id: str,
    kwargs: dict[str, Any],
    algorithm: str,
    n_seeds: int,
    env_kwargs: dict[str, Any] | None = None,
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """:return: the gains of seeds ``0..n_seeds-1`` after 15k steps, their errors % and the Riccati gain they miss by"""
    from sb3_dpg_envs.lqr import relative_gain_error

    optimum = _optimal_gain(env_id, env_kwargs)
    n = n_seeds
    gains = list(pool.map(lqr_gain, [env_id] * n, [15_000] * n, range(n), [kwargs] * n, [algorithm] * n, [env_kwargs] * n))
    return gains, np.array([100 * relative_gain_error(gain, optimum) for gain in gains]), optimum


def _spread(errors: np.ndarray) -> str:
    """:return: the seeds' gain errors % as mean ± 95 % CI, the worst seed, and how many are above 2 %"""
    worst = int(errors.argmax())
    return f"{_mean_and_ci(list(errors))} (worst {errors[worst]:.2f}, seed {worst}; {int((errors > 2).sum())} above 2 %)"


def print_gain_spread(pool: concurrent.futures.Executor, n_seeds: int = 40) -> None:
    from sb3_dpg_envs.lqr import relative_gain_error

    print(
        f"17. The spread of the LQR gains, 15k steps, {n_seeds} seeds: each seed's gain error % (mean ± 95 % CI, the "
        "worst, the seeds above 2 %) and the error of the mean of the seeds' gains, which a bias common to the seeds "
        "would keep and their variance would not; NDPG and DPG with their defaults, whose trust region averages its "
        "iterates from 0.3 of the run once the exploration holds σ at its widest, and with the averaging from 0.5 "
        "whatever the exploration holds (early_averaging_start=None, the default before). Then the averaging from "
        "0.3 of the run in every run (averaging_start=0.3) against the defaults, each class, 10 seeds paired"
    )
    for algorithm in ("NDPG", "DPG"):
        for env_id, _ in MODEL_RANGE_TASKS[:4]:
            for label, kwargs in (("defaults", {}), ("from 0.5", MID_RUN_AVERAGING)):
                gains, errors, optimum = lqr_gain_errors(pool, env_id, kwargs, algorithm, n_seeds)
                print(
                    f"{algorithm:<5} {env_id:<10} {label:<9} per seed {_spread(errors)}   the seeds' mean gain "
                    f"{100 * relative_gain_error(np.mean(gains, axis=0), optimum):.3f}"
                )
    variants = (("defaults", {}), ("0.3", {"step_rule_kwargs": {"averaging_start": 0.3}}))
    print_paired_variants(pool, variants, MODEL_RANGE_TASKS, ("NDPG", "DPG", "SPG", "NSPG"), 10)


#: Random LQRs of ``LQR-v0``'s family that no setting was chosen on (``LQR-v0`` itself is ``n=3, m=2, matrix_seed=0``).
HELD_OUT_LQRS: tuple[dict[str, int], ...] = (
    {"n": 3, "m": 2, "matrix_seed": 1},
    {"n": 3, "m": 2, "matrix_seed": 2},
    {"n": 3, "m": 2, "matrix_seed": 3},
    {"n": 2, "m": 1, "matrix_seed": 4},
    {"n": 5, "m": 2, "matrix_seed": 5},
    {"n": 6, "m": 3, "matrix_seed": 6},
)


def print_held_out_lqrs(pool: concurrent.futures.Executor, n_seeds: int = 10) -> None:
    print(
        f"18. LQRs no setting was chosen on: random systems of LQR-v0's family, NDPG, 15k steps, {n_seeds} seeds, "
        "with its defaults and with the averaging from 0.5 whatever the exploration holds "
        "(early_averaging_start=None): each seed's gain error % (mean ± 95 % CI, the worst, the seeds above 2 %)"
    )
    for env_kwargs in HELD_OUT_LQRS:
        cells = [
            f"{label} {_spread(lqr_gain_errors(pool, 'LQR-v0', kwargs, 'NDPG', n_seeds, env_kwargs)[1])}"
            for label, kwargs in (("defaults", {}), ("from 0.5", MID_RUN_AVERAGING))
        ]
        system = ", ".join(f"{key}={value}" for key, value in env_kwargs.items())
        print(f"{system:<26} " + "   ".join(cells))


def print_paired(
    pool: concurrent.futures.Executor,
    setting: str,
    values: tuple[str, str],
    tasks: tuple[tuple[str, int, int], ...],
    more_episodes: int = 0,
    of_the_policy: bool = False,
) -> None:
    """
    Print NDPG's final returns with each of two values of ``setting``, and their difference paired by seed:
    over 20 deterministic episodes, or with ``more_episodes`` over that many further episodes of the same policy.
    ``of_the_policy``: ``setting`` is one of the policy's keyword arguments (on top of the task's feature map).
    """
    episodes = f"the {more_episodes} episodes after 20" if more_episodes else "20 deterministic episodes"
    print(f"NDPG, mean return of {episodes} (mean ± 95 % CI, min), paired by seed")
    for env_id, budget, n_seeds in tasks:
        returns = {}
        for value in values:
            kwargs, n = ({"policy_kwargs": {setting: value}} if of_the_policy else {setting: value}), n_seeds
            results = pool.map(final_returns, [env_id] * n, [budget] * n, [kwargs] * n, range(n), [more_episodes] * n)
            returns[value] = array = np.array([means[-1] for means in results])
            print(f"{env_id:<25} {value:<10} {_mean_and_ci(list(array))}  min {array.min():.1f}")
        first, second = values
        print(f"{env_id:<25} {first} - {second}: {_mean_and_ci(list(returns[first] - returns[second]))}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=6, help="seeds of parts 3 and 4 (part 1 runs 12, part 2 25)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--parts", default="1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18", help="which tables to print, e.g. 1,3"
    )
    args = parser.parse_args()
    parts = {int(part) for part in args.parts.split(",")}
    seeds = range(args.seeds)
    with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
        for part, table in (
            (1, lambda: print_first_directions(pool)),
            (2, lambda: print_toy_returns(pool)),
            (3, lambda: print_lqr_gain_errors(pool, seeds)),
            (4, lambda: print_pendulum_returns(pool, seeds)),
            (5, lambda: print_exploration_returns(pool)),
            (6, lambda: print_critic_actions(pool)),
            (7, lambda: print_critic_instruments(pool)),
            (8, lambda: print_baselines(pool)),
            (9, lambda: print_critic_error(pool)),
            (10, lambda: print_spg_sigma(pool)),
            (11, lambda: print_spg_weights(pool)),
            (12, lambda: print_iterate_averaging(pool)),
            (13, lambda: print_constant_in_the_ridge(pool)),
            (14, lambda: print_final_width(pool)),
            (15, lambda: print_anneal_length(pool)),
            (16, lambda: print_model_range(pool)),
            (17, lambda: print_gain_spread(pool)),
            (18, lambda: print_held_out_lqrs(pool)),
        ):
            if part in parts:
                table()
                print()


if __name__ == "__main__":
    main()
