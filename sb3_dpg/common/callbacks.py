"""
Greedy-policy evaluation as a Stable-Baselines3 callback: the thesis's learning curves, the
discounted return of ``μ_θ`` after every trial (Islam 2015, §3.4), in the place SB3 gives evaluation
since 1.7.0 (:class:`~stable_baselines3.common.callbacks.EvalCallback` instead of ``eval_freq``
arguments of the algorithm).
"""

from __future__ import annotations

import copy
import dataclasses
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EventCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from sb3_dpg.common.evaluation import Evaluation, GreedyEvaluator

if TYPE_CHECKING:
    from sb3_dpg.common.base_class import LinearPolicyGradient

#: What a seed of the evaluation's generator may be: ``np.random.default_rng`` accepts each of them.
EvalSeed = int | np.random.SeedSequence | np.random.Generator | None


def summarise_evaluation(result: Evaluation) -> dict[str, float]:
    """
    :param result: the returns of greedy episodes
    :return: ``discounted_return`` (mean of ``Σ_t γ^t r_t`` over the episodes, the thesis's cumulative
        reward, Islam 2015, §3.4), ``discounted_return_std`` (their standard deviation) and
        ``mean_reward`` (mean undiscounted return, SB3's ``eval/mean_reward``)
    """
    return {
        "discounted_return": float(np.mean(result.discounted_returns)),
        "discounted_return_std": float(np.std(result.discounted_returns)),
        "mean_reward": float(np.mean(result.returns)),
    }


def copy_training_env(env: VecEnv) -> gym.Env | None:
    """
    :param env: a model's (vectorised) training env
    :return: a fresh env like its first one -- re-made from its spec, or a deep copy of a
        ``DummyVecEnv``'s first env -- or ``None`` if neither is possible
    """
    spec = env.get_attr("spec", [0])[0]
    if spec is not None:
        # SB3's Monitor is recorded in the spec but cannot be re-made; evaluation needs none.
        return gym.make(dataclasses.replace(spec, additional_wrappers=()))
    if isinstance(env, DummyVecEnv):
        return copy.deepcopy(env.envs[0])
    return None


def evaluate_greedy_return(
    model: LinearPolicyGradient,
    env: gym.Env | str | None = None,
    n_episodes: int = 10,
    seed: EvalSeed = None,
) -> dict[str, float]:
    """
    Evaluate a model's greedy policy ``μ_θ`` once: the discounted return (with the model's ``γ``) of
    ``n_episodes`` episodes from the start distribution (Islam 2015, §3.4), batched over the episodes
    on envs with batch dynamics (:class:`~sb3_dpg.common.evaluation.GreedyEvaluator`).

    :param model: a sb3-dpg model
    :param env: the evaluation env or its registered id; default a fresh copy of the training env
    :param n_episodes: number of episodes
    :param seed: seed of the start states and transition noise (anything ``np.random.default_rng`` takes)
    :return: ``discounted_return``, ``discounted_return_std`` and ``mean_reward`` (see :func:`summarise_evaluation`)
    """
    if env is None:
        if model.env is None or (env := copy_training_env(model.env)) is None:
            raise ValueError("No env to evaluate on: pass env=..., or give the model an env with a spec or a DummyVecEnv")
    evaluator = GreedyEvaluator(gym.make(env) if isinstance(env, str) else env, actions_in_box=True)
    result = evaluator(model.policy.greedy_actions(), n_episodes, model.gamma, np.random.default_rng(seed))
    return summarise_evaluation(result)


class GreedyEvalCallback(EventCallback):
    """
    Evaluate the greedy policy ``μ_θ`` every ``eval_freq`` trials: the mean discounted return
    (``γ`` = the model's ``gamma``) of ``n_eval_episodes`` episodes from the start distribution, the
    thesis's cumulative reward (Islam 2015, §3.4), batched over the episodes on envs with batch
    dynamics (the thesis's MDPs; :class:`~sb3_dpg.common.evaluation.GreedyEvaluator`), else one episode
    at a time. Logged as ``eval/discounted_return``, ``eval/discounted_return_std`` and
    ``eval/mean_reward`` and kept in ``history``; the counterpart of SB3's
    :class:`~stable_baselines3.common.callbacks.EvalCallback`, which counts calls (env steps) where a
    learning trial is the unit here.

    θ changes once per trial, after the trial's rollout (``train`` follows ``on_rollout_end``), so the
    callback evaluates the θ of ``model.n_trials`` completed trials when the next rollout starts, and
    the final θ when training ends. The model dumps the logger right after ``on_rollout_start`` (and
    after ``on_training_end``), so the row that holds the ``train/`` values of trial ``k`` holds the
    ``eval/`` values of the θ that trial produced.

    As in ``EvalCallback``, ``callback_on_new_best`` runs when the discounted return beats the best so
    far and ``callback_after_eval`` after every evaluation; they can stop training (for example SB3's
    ``StopTrainingOnRewardThreshold``, which reads ``best_mean_reward``), which then ends at the next
    env step.

    :param eval_env: the evaluation env or its registered id; default a fresh copy of the training env
        (re-made from its spec, or a deep copy of a ``DummyVecEnv``'s first env)
    :param eval_freq: evaluate every this many trials
    :param n_eval_episodes: episodes per evaluation
    :param seed: seed of the evaluation's start states and transition noise (anything
        ``np.random.default_rng`` takes). ``None`` takes the model's evaluation stream,
        ``np.random.SeedSequence(model.seed).spawn(2)[1]`` (the behaviour noise has the first child), so a
        seeded model's curve is reproducible (fresh entropy if the model has no seed)
    :param callback_on_new_best: called when the discounted return is the best so far
    :param callback_after_eval: called after every evaluation
    :param verbose: 1 prints each evaluation
    """

    model: LinearPolicyGradient

    def __init__(
        self,
        eval_env: gym.Env | str | None = None,
        eval_freq: int = 1,
        n_eval_episodes: int = 10,
        seed: EvalSeed = None,
        callback_on_new_best: BaseCallback | None = None,
        callback_after_eval: BaseCallback | None = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(callback_after_eval, verbose=verbose)
        if not (isinstance(eval_freq, (int, np.integer)) and eval_freq >= 1):
            raise ValueError(f"eval_freq must be an integer >= 1 (trials between evaluations), got {eval_freq!r}")
        if not (isinstance(n_eval_episodes, (int, np.integer)) and n_eval_episodes >= 1):
            raise ValueError(f"n_eval_episodes must be an integer >= 1, got {n_eval_episodes!r}")
        if isinstance(eval_env, VecEnv):
            raise TypeError("eval_env must be a gymnasium Env or an env id: the greedy evaluation runs its own batch")
        self.eval_env: gym.Env | None = gym.make(eval_env) if isinstance(eval_env, str) else eval_env
        self.eval_freq = int(eval_freq)
        self.n_eval_episodes = int(n_eval_episodes)
        self.seed = seed
        self.callback_on_new_best = callback_on_new_best
        if callback_on_new_best is not None:
            callback_on_new_best.parent = self
        #: One record per evaluation: ``trial``, ``timesteps``, ``discounted_return``,
        #: ``discounted_return_std``, ``mean_reward``.
        self.history: list[dict[str, float]] = []
        #: The best and the last discounted return (SB3's names, which its stopping callbacks read).
        self.best_mean_reward = -np.inf
        self.last_mean_reward = -np.inf
        self._rng: np.random.Generator | None = None
        self._evaluator: GreedyEvaluator | None = None
        self._last_evaluated_trial: int | None = None
        self._continue_training = True

    def _init_callback(self) -> None:
        if self.eval_env is None:
            assert self.model.env is not None
            self.eval_env = copy_training_env(self.model.env)
            if self.eval_env is None:
                raise ValueError(
                    "GreedyEvalCallback has no evaluation env: the training env has no spec and is not a DummyVecEnv. "
                    "Pass eval_env=..."
                )
        if self._rng is None:  # kept across learn() calls, as the model keeps its generators
            seed = self.seed
            if seed is None and self.model.seed is not None:
                seed = np.random.SeedSequence(self.model.seed).spawn(2)[1]
            self._rng = np.random.default_rng(seed)
        if self._evaluator is None or self._evaluator.env is not self.eval_env:
            self._evaluator = GreedyEvaluator(self.eval_env, actions_in_box=True)  # the policy clips its actions
        if self.callback_on_new_best is not None:
            self.callback_on_new_best.init_callback(self.model)

    def _on_training_start(self) -> None:
        super()._on_training_start()
        if self._last_evaluated_trial is None:
            # θ of the trials before this callback was attached is not part of its curve (nor of the model's own).
            self._last_evaluated_trial = self.model.n_trials
        self._continue_training = True

    def _on_rollout_start(self) -> None:
        self._evaluate_if_due()

    def _on_step(self) -> bool:
        return self._continue_training

    def _on_training_end(self) -> None:
        self._evaluate_if_due()

    def _evaluate_if_due(self) -> None:
        trial = self.model.n_trials
        if trial % self.eval_freq == 0 and trial != self._last_evaluated_trial:
            self.evaluate()

    def evaluate(self) -> dict[str, float]:
        """
        Evaluate the model's current greedy policy, log it, append it to ``history`` and run the
        event callbacks. Called after ``learn`` (to evaluate a final θ that ``eval_freq`` skipped), it
        is not repeated when learning goes on.

        :return: the evaluation record
        """
        self._last_evaluated_trial = self.model.n_trials
        entry: dict[str, float] = {"trial": self.model.n_trials, "timesteps": self.model.num_timesteps}
        entry.update(self._evaluate_policy())
        self.history.append(entry)
        for key in ("discounted_return", "discounted_return_std", "mean_reward"):
            self.logger.record(f"eval/{key}", entry[key])
        if self.verbose >= 1:
            print(
                f"Eval trial={entry['trial']}, num_timesteps={entry['timesteps']}, "
                f"discounted_return={entry['discounted_return']:.3f} +/- {entry['discounted_return_std']:.3f}"
            )
        self.last_mean_reward = entry["discounted_return"]
        continue_training = True
        if entry["discounted_return"] > self.best_mean_reward:
            self.best_mean_reward = entry["discounted_return"]
            if self.callback_on_new_best is not None:
                continue_training = self.callback_on_new_best.on_step()
        if self.callback is not None:
            continue_training = self._on_event() and continue_training
        self._continue_training = self._continue_training and continue_training
        return entry

    def _evaluate_policy(self) -> dict[str, float]:
        """:return: the statistics of the current greedy policy's episodes (see :func:`summarise_evaluation`)"""
        assert self._evaluator is not None and self._rng is not None
        result = self._evaluator(self.model.policy.greedy_actions(), self.n_eval_episodes, self.model.gamma, self._rng)
        return summarise_evaluation(result)

    def update_child_locals(self, locals_: dict[str, Any]) -> None:
        super().update_child_locals(locals_)
        if self.callback_on_new_best is not None:
            self.callback_on_new_best.update_locals(locals_)
