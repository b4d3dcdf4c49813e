"""
Reliability: what the algorithms do with bad input, degenerate data, saved files and seeds.

Unsupported spaces and invalid hyperparameters fail at construction with a message naming the
culprit; non-finite env data never reaches θ or the critic; degenerate batches never give NaN;
save/load is exact and continued training identical; the same seed gives bitwise the same θ.
"""

from __future__ import annotations

import importlib.util
import json
import re
import warnings
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_dpg import ADPG, ANDPG, DPG, NDPG, SPG
from sb3_dpg.common.base_class import LinearPolicyGradient, NonFiniteDataError
from sb3_dpg.common.callbacks import GreedyEvalCallback
from sb3_dpg.common.step_rules import STEP_RULES

FIXTURES = Path(__file__).resolve().parent / "fixtures"
BOX = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------
class SpaceEnv(gym.Env):
    """
    An env with the given spaces and trivial dynamics, for construction checks.

    :param observation_space: its observation space
    :param action_space: its action space
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        return self.observation_space.sample(), 0.0, False, False, {}


class ConstantStateEnv(gym.Env):
    """
    Every observation is the same state; the reward is the action, so the critic has a signal.

    :param one_step: end every episode after one step, from a random start
    """

    observation_space = BOX
    action_space = BOX

    def __init__(self, one_step: bool = False) -> None:
        self.one_step = one_step

    def _observation(self) -> np.ndarray:
        if self.one_step:
            return self.np_random.uniform(-1.0, 1.0, size=1).astype(np.float32)
        return np.full(1, 0.25, dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return self._observation(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        return self._observation(), float(action[0]), self.one_step, False, {}


class FaultyEnv(gym.Wrapper):
    """
    Replaces the reward or the observation of the ``at``-th step (counted over episodes) by ``value``.

    :param env: the env to corrupt
    :param at: the step to corrupt, from 1
    :param field: ``"reward"`` or ``"observation"``
    :param value: the non-finite value to inject
    """

    def __init__(self, env: gym.Env, at: int, field: str, value: float = np.nan) -> None:
        super().__init__(env)
        self.at, self.field, self.value, self.steps = at, field, value, 0

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        if self.steps == self.at:
            if self.field == "reward":
                reward = self.value
            else:
                obs = np.full_like(obs, self.value)
        return obs, reward, terminated, truncated, info


class Recorder(KVWriter):
    """Keeps every dump of the logger in memory."""

    def __init__(self) -> None:
        self.dumps: list[dict[str, Any]] = []

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, Any], step: int = 0) -> None:
        self.dumps.append(dict(key_values))

    def close(self) -> None:
        pass


def record_logs(model: LinearPolicyGradient) -> Recorder:
    """:return: a recorder receiving the model's logger dumps"""
    recorder = Recorder()
    model.set_logger(Logger(folder=None, output_formats=[recorder]))
    return recorder


def vec_env(make: Any, seed: int | None = None) -> DummyVecEnv:
    """:return: a one-env DummyVecEnv of Monitor(make()), seeded for its next reset"""
    env = DummyVecEnv([lambda: Monitor(make())])
    if seed is not None:
        env.seed(seed)
    return env


def critic_state(model: LinearPolicyGradient) -> dict[str, np.ndarray]:
    """:return: copies of θ and of every array the critic saves"""
    state = {name: array.copy() for name, array in model.policy.critic.arrays().items()}
    state["theta"] = model.policy.theta.copy()
    return state


def assert_same_state(left: Any, right: Any, where: str = "") -> None:
    """Recursively compare two objects' attributes: arrays bitwise, everything else with ``==``."""
    assert type(left) is type(right), where
    if isinstance(left, np.ndarray):
        np.testing.assert_array_equal(left, right, err_msg=where)
    elif isinstance(left, np.random.Generator):
        assert left.bit_generator.state == right.bit_generator.state, where
    elif hasattr(left, "__dict__"):
        assert left.__dict__.keys() == right.__dict__.keys(), where
        for key in left.__dict__:
            assert_same_state(left.__dict__[key], right.__dict__[key], f"{where}.{key}")
    else:
        assert left == right, where


# --------------------------------------------------------------------------------------------
# Unsupported spaces fail at construction, naming the space and the way out
# --------------------------------------------------------------------------------------------
UNSUPPORTED_SPACES = {
    "discrete action": (BOX, spaces.Discrete(3), ["Discrete(3)", "continuous Box action", "PPO or DQN", "wrap the env"]),
    "multi-discrete action": (BOX, spaces.MultiDiscrete([2, 3]), ["MultiDiscrete([2 3])", "continuous Box action"]),
    "unbounded action": (
        BOX,
        spaces.Box(-np.inf, np.inf, (1,)),
        ["Box(-inf, inf, (1,)", "finite bounds", "gymnasium.ActionWrapper"],
    ),
    "dict observation": (spaces.Dict({"x": BOX}), BOX, ["Dict('x'", "FlattenObservation"]),
    "image observation": (spaces.Box(0, 255, (8, 8, 3), np.uint8), BOX, ["Box(0, 255, (8, 8, 3), uint8)", "flatten"]),
    "unbounded observation with RBF": (
        spaces.Box(-np.inf, np.inf, (2,), np.float32),
        BOX,
        ["Box(-inf, inf, (2,), float32)", "features_kwargs=dict(low=..., high=...)", "features='linear'"],
    ),
}


@pytest.mark.parametrize("case", list(UNSUPPORTED_SPACES))
def test_unsupported_space_fails_at_construction(case: str, algorithm_class: type[LinearPolicyGradient]) -> None:
    observation_space, action_space, fragments = UNSUPPORTED_SPACES[case]
    with pytest.raises(ValueError) as error:
        algorithm_class(SpaceEnv(observation_space, action_space))
    for fragment in fragments:
        assert fragment in str(error.value)


@pytest.mark.parametrize(
    "policy_kwargs",
    [dict(features_kwargs=dict(low=[-5.0, -5.0], high=[5.0, 5.0])), dict(features="linear")],
    ids=["explicit-bounds", "linear-features"],
)
def test_the_way_out_for_an_unbounded_observation_works(policy_kwargs: dict) -> None:
    env = SpaceEnv(spaces.Box(-np.inf, np.inf, (2,), np.float32), BOX)
    model = DPG(env, policy_kwargs=policy_kwargs, n_steps=5, seed=0)
    model.learn(10)
    assert model.n_trials == 2 and model.num_timesteps == 10 and np.all(np.isfinite(model.policy.theta))


# --------------------------------------------------------------------------------------------
# Invalid hyperparameters fail at construction, naming the parameter
# --------------------------------------------------------------------------------------------
#: (keyword arguments, regex the message must match); each is checked on DPG and on SPG.
INVALID_COMMON = [
    (dict(gamma=1.01), r"\bgamma\b.*\[0, 1\]"),
    (dict(gamma=-0.01), r"\bgamma\b"),
    (dict(gamma=float("nan")), r"\bgamma\b"),
    (dict(n_episodes=0), r"\bn_episodes\b.*>= 1"),
    (dict(n_episodes=2.5), r"\bn_episodes\b"),
    (dict(n_steps=0), r"\bn_steps\b.*>= 1"),
    (dict(n_episodes=2, n_steps=10), r"either n_episodes or n_steps"),
    (dict(step_rule="decay", step_rule_kwargs=dict(a=0.0)), r"\ba must be a positive"),
    (dict(step_rule="decay", step_rule_kwargs=dict(a=-1.0)), r"\ba must be a positive"),
    (dict(step_rule="decay", step_rule_kwargs=dict(b=-1.0)), r"\bb must be >= 0"),
    (dict(step_rule="constant", step_rule_kwargs=dict(learning_rate=0.0)), r"\blearning_rate must be a positive"),
    (dict(step_rule="constant", step_rule_kwargs=dict(learning_rate=-0.1)), r"\blearning_rate must be a positive"),
    (dict(step_rule="adaptive", step_rule_kwargs=dict(c=0.0)), r"\bc must be a positive"),
    (dict(step_rule="adaptive", step_rule_kwargs=dict(c=float("nan"))), r"\bc must be a positive"),
    (dict(step_rule="modified", step_rule_kwargs=dict(initial=0.0)), r"\binitial must be a positive"),
    (dict(step_rule="momentum", step_rule_kwargs=dict(momentum=1.0)), r"\bmomentum must be in \[0, 1\)"),
    (dict(step_rule="nesterov", step_rule_kwargs=dict(momentum=-0.1)), r"\bmomentum must be in \[0, 1\)"),
    (dict(step_rule="momentum", step_rule_kwargs=dict(b=-5.0)), r"\bb must be >= 0"),
    (dict(critic_ridge=-1e-3), r"\bcritic_ridge\b.*>= 0"),
    (dict(critic_ridge=float("nan")), r"\bcritic_ridge\b"),
    (dict(critic_forgetting=1.5), r"\bcritic_forgetting\b.*\[0, 1\]"),
    (dict(critic_forgetting=-0.1), r"\bcritic_forgetting\b"),
    (dict(step_rule="sgd"), r"Unknown step_rule 'sgd'.*nesterov"),
    (dict(direction="sideways"), r"\bdirection\b.*'vanilla', 'natural'.*'sideways'"),
]
INVALID_SPECIFIC = [
    (DPG, dict(behaviour_std=-0.1), r"\bbehaviour_std\b.*>= 0"),
    (DPG, dict(behaviour_std=float("nan")), r"\bbehaviour_std\b"),
    (NDPG, dict(behaviour_std=-1.0), r"\bbehaviour_std\b"),
    (SPG, dict(behaviour_std=-0.1), r"\bbehaviour_std\b"),
    (SPG, dict(policy_std=0.0), r"\bpolicy_std\b.*> 0"),
    (SPG, dict(policy_std=-0.5), r"\bpolicy_std\b.*> 0"),
]
INVALID_CASES = [
    pytest.param(algorithm, kwargs, match, id=f"{algorithm.__name__}-{kwargs}")
    for algorithm in (DPG, SPG)
    for kwargs, match in INVALID_COMMON
] + [
    pytest.param(algorithm, kwargs, match, id=f"{algorithm.__name__}-{kwargs}")
    for algorithm, kwargs, match in INVALID_SPECIFIC
]


@pytest.mark.parametrize(("algorithm", "kwargs", "match"), INVALID_CASES)
def test_invalid_hyperparameter_fails_at_construction(algorithm: type[LinearPolicyGradient], kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        algorithm("ToyMDP-v0", **kwargs)


# --------------------------------------------------------------------------------------------
# Non-finite data from the env never reaches θ or the critic
# --------------------------------------------------------------------------------------------
#: The Toy MDP has 20 steps per episode, so with one episode per trial step 45 lies in trial 3.
FAULT_STEP, STEPS_PER_TRIAL = 45, 20


def faulty_model(field: str, value: float, **kwargs: Any) -> NDPG:
    """:return: an NDPG trained for the two clean trials before the faulty one"""
    env = vec_env(lambda: FaultyEnv(gym.make("ToyMDP-v0"), FAULT_STEP, field, value))
    model = NDPG(env, **{**NDPG.thesis_settings, **kwargs}, log_interval=1, seed=0)
    model.learn(2 * STEPS_PER_TRIAL)
    return model


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("field", ["reward", "observation"])
@pytest.mark.parametrize("recursive", [False, True], ids=["batch", "recursive"])
def test_non_finite_data_raises_and_leaves_theta_and_critic_unchanged(field: str, value: float, recursive: bool) -> None:
    model = faulty_model(field, value, critic_recursive=recursive)
    before, t_before = critic_state(model), model.step_rule.t
    assert np.any(before["theta"] != 0.0)
    with pytest.raises(NonFiniteDataError, match=rf"non-finite {field}.*trial 3; θ was not updated.*on_nonfinite='skip'"):
        model.learn(STEPS_PER_TRIAL, reset_num_timesteps=False)
    after = critic_state(model)
    for name in before:
        np.testing.assert_array_equal(after[name], before[name], err_msg=name)
    assert (model.n_trials, model.step_rule.t) == (2, t_before)


@pytest.mark.parametrize("field", ["reward", "observation"])
def test_non_finite_data_with_skip_drops_the_trial_and_carries_on(field: str) -> None:
    model = faulty_model(field, np.nan, on_nonfinite="skip")
    recorder = record_logs(model)
    before = critic_state(model)
    with pytest.warns(RuntimeWarning, match=rf"non-finite {field}.*trial 3"):
        model.learn(STEPS_PER_TRIAL, reset_num_timesteps=False)
    after = critic_state(model)
    for name in before:
        np.testing.assert_array_equal(after[name], before[name], err_msg=name)
    assert (model.n_trials, model.skipped_trials) == (2, 1)
    assert recorder.dumps == []  # the skipped trial made no update, so no logger row
    # The next trial is clean again: learning resumes, and nothing non-finite got in.
    model.learn(STEPS_PER_TRIAL, reset_num_timesteps=False)
    assert model.n_trials == 3
    assert len(recorder.dumps) == 1 and recorder.dumps[-1]["train/skipped_trials"] == 1
    assert not np.array_equal(model.policy.theta, before["theta"])
    assert all(np.all(np.isfinite(array)) for array in critic_state(model).values())


# --------------------------------------------------------------------------------------------
# Degenerate data never gives NaN
# --------------------------------------------------------------------------------------------
def degenerate_model(case: str, algorithm: type[LinearPolicyGradient], **kwargs: Any) -> LinearPolicyGradient:
    """
    :param case: ``"sigma_zero"`` (no exploration), ``"one_step"`` (one-step episodes, one per trial),
        ``"identical_states"`` or ``"inactive_features"`` (RBF centres far from every visited state)
    :return: a model whose trials are degenerate in that way
    """
    common = dict(log_interval=1, seed=0, **kwargs)
    if case == "sigma_zero":
        return algorithm("ToyMDP-v0", behaviour_std=0.0, **common)
    if case == "one_step":
        return algorithm(vec_env(lambda: ConstantStateEnv(one_step=True)), **common)
    if case == "identical_states":
        return algorithm(vec_env(lambda: gym.wrappers.TimeLimit(ConstantStateEnv(), 10)), **common)
    assert case == "inactive_features"
    far_away = dict(features_kwargs=dict(low=[100.0], high=[110.0]))
    return algorithm("ToyMDP-v0", policy_kwargs=far_away, **common)


DEGENERATE_CASES = [
    pytest.param(case, algorithm, id=f"{case}-{algorithm.__name__}")
    for case in ("sigma_zero", "one_step", "identical_states", "inactive_features")
    for algorithm in (DPG, NDPG, SPG)
    if not (case == "sigma_zero" and algorithm is SPG)  # SPG's behaviour density needs σ > 0
]


def learn_evaluated(model: LinearPolicyGradient, timesteps: int) -> GreedyEvalCallback:
    """:return: the greedy evaluation of every trial of ``model.learn(timesteps)``"""
    evaluation = GreedyEvalCallback(n_eval_episodes=2)
    model.learn(timesteps, callback=evaluation)
    return evaluation


def assert_all_finite(model: LinearPolicyGradient, evaluation: GreedyEvalCallback) -> None:
    assert all(np.all(np.isfinite(array)) for array in critic_state(model).values())
    assert evaluation.history and all(np.isfinite(entry["discounted_return"]) for entry in evaluation.history)


@pytest.mark.parametrize(("case", "algorithm"), DEGENERATE_CASES)
def test_degenerate_data_without_ridge_falls_back_warns_once_and_counts(
    case: str, algorithm: type[LinearPolicyGradient]
) -> None:
    # No forgetting: each trial's system stands alone, so every trial is singular (one-step trials
    # accumulated across trials would become regular).
    model = degenerate_model(case, algorithm, critic_ridge=0.0, critic_forgetting=0.0)
    recorder = record_logs(model)
    with pytest.warns(RuntimeWarning, match="least squares") as caught:
        evaluation = learn_evaluated(model, 60)
    assert sum(issubclass(w.category, RuntimeWarning) for w in caught) == 1
    assert model.n_trials >= 3
    assert model.policy.critic.n_fallbacks == model.n_trials
    assert recorder.dumps[-1]["train/critic_fallbacks"] == model.n_trials
    assert_all_finite(model, evaluation)


@pytest.mark.parametrize(("case", "algorithm"), DEGENERATE_CASES)
def test_degenerate_data_with_default_ridge_stays_finite(case: str, algorithm: type[LinearPolicyGradient]) -> None:
    model = degenerate_model(case, algorithm)
    recorder = record_logs(model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluation = learn_evaluated(model, 60)
    assert model.policy.critic.n_fallbacks == 0
    assert recorder.dumps[-1]["train/critic_fallbacks"] == 0
    assert_all_finite(model, evaluation)


@pytest.mark.parametrize("form", ["linear", "sqrt"])
@pytest.mark.parametrize("algorithm", [ADPG, ANDPG])
def test_adaptive_step_at_zero_gradient_is_guarded_and_counted(algorithm: type[LinearPolicyGradient], form: str) -> None:
    # σ = 0: the compatible features vanish, so w = 0 and g = 0, and gᵀd = 0 is the step's denominator.
    model = algorithm("ToyMDP-v0", behaviour_std=0.0, step_rule_kwargs=dict(form=form), log_interval=1, seed=0)
    recorder = record_logs(model)
    model.learn(100)
    assert model.n_trials == 5
    assert model.step_rule.guard_events == model.n_trials
    assert [dump["train/guard_events"] for dump in recorder.dumps] == [1, 2, 3, 4, 5]
    assert all(np.isfinite(dump["train/step_size"]) for dump in recorder.dumps)
    np.testing.assert_array_equal(model.policy.theta, 0.0)


# --------------------------------------------------------------------------------------------
# Save and load
# --------------------------------------------------------------------------------------------
def trained_model(step_rule: str, recursive: bool = False) -> NDPG:
    """:return: an NDPG after five trials, with a forgetting critic"""
    model = NDPG("ToyMDP-v0", **{**NDPG.thesis_settings, "step_rule": step_rule}, critic_recursive=recursive, seed=3)
    return model.learn(100)


@pytest.mark.parametrize("recursive", [False, True], ids=["batch", "recursive"])
@pytest.mark.parametrize("step_rule", ["nesterov", "adaptive_initial", "adaptive", "modified"])
def test_save_load_round_trip_is_exact(tmp_path: Path, step_rule: str, recursive: bool) -> None:
    model = trained_model(step_rule, recursive)
    model.save(tmp_path / "model.zip")
    loaded = NDPG.load(tmp_path / "model.zip")
    assert loaded.env is None
    for name, array in model.policy.state_dict().items():
        np.testing.assert_array_equal(loaded.policy.state_dict()[name].numpy(), array.numpy(), err_msg=name)
    for name, array in critic_state(model).items():
        np.testing.assert_array_equal(critic_state(loaded)[name], array, err_msg=name)
    # The step rule's whole state (t, velocity, schedule, guard counter), and the noise's generator.
    assert loaded.step_rule.t == model.step_rule.t == 5
    assert_same_state(loaded.step_rule, model.step_rule, "step_rule")
    assert_same_state(loaded._behaviour_noise, model._behaviour_noise, "_behaviour_noise")
    assert (loaded.n_trials, loaded.num_timesteps) == (model.n_trials, model.num_timesteps)
    observations = np.linspace(-5.0, 5.0, 11, dtype=np.float32)[:, None]
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )


def test_continued_training_after_load_is_identical(tmp_path: Path) -> None:
    model = trained_model("nesterov")
    model.save(tmp_path / "model.zip")
    loaded = NDPG.load(tmp_path / "model.zip", env=vec_env(lambda: gym.make("ToyMDP-v0"), seed=7))
    model.set_env(vec_env(lambda: gym.make("ToyMDP-v0"), seed=7))
    evaluations = [GreedyEvalCallback(n_eval_episodes=2) for _ in range(2)]
    for each, evaluation in zip((model, loaded), evaluations, strict=True):
        each.learn(100, callback=evaluation, reset_num_timesteps=False)
    assert model.n_trials == loaded.n_trials == 10
    np.testing.assert_array_equal(loaded.policy.theta, model.policy.theta)
    np.testing.assert_array_equal(loaded.policy.critic.A, model.policy.critic.A)
    assert_same_state(loaded.step_rule, model.step_rule, "step_rule")
    assert evaluations[0].history == evaluations[1].history and len(evaluations[0].history) == 5


def test_load_without_env_predicts_then_set_env_trains(tmp_path: Path) -> None:
    trained_model("decay").save(tmp_path / "model")  # SB3 adds the .zip
    loaded = NDPG.load(tmp_path / "model")
    assert loaded.predict(np.zeros(1, dtype=np.float32), deterministic=True)[0].shape == (1,)
    with pytest.raises(ValueError, match=r"set_env"):
        loaded.learn(20)
    theta = loaded.policy.theta.copy()
    loaded.set_env(gym.make("ToyMDP-v0"))
    loaded.learn(40, reset_num_timesteps=False)
    assert loaded.n_trials == 7
    assert np.all(np.isfinite(loaded.policy.theta)) and not np.array_equal(loaded.policy.theta, theta)


def corrupt(kind: str, good: bytes) -> bytes:
    """:return: a damaged copy of a model file's bytes"""
    if kind == "random bytes":
        return np.random.default_rng(0).bytes(len(good))
    if kind == "truncated":
        return good[: len(good) // 2]
    if kind == "empty":
        return b""
    assert kind == "bit flip"
    damaged = bytearray(good)
    damaged[len(good) // 2] ^= 0xFF
    return bytes(damaged)


@pytest.mark.parametrize("kind", ["random bytes", "truncated", "empty", "bit flip"])
def test_damaged_model_file_fails_clearly(tmp_path: Path, kind: str) -> None:
    trained_model("decay").save(tmp_path / "good.zip")
    path = tmp_path / "damaged.zip"
    path.write_bytes(corrupt(kind, (tmp_path / "good.zip").read_bytes()))
    with pytest.raises(ValueError, match=rf"^{re.escape(str(path))} is not a valid sb3-dpg \(Stable-Baselines3\) model file"):
        NDPG.load(path)


def test_zip_that_is_not_a_model_fails_clearly(tmp_path: Path) -> None:
    path = tmp_path / "notes.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("notes.txt", "not a model")
    with pytest.raises(ValueError, match=r"notes\.zip is not a valid sb3-dpg .* lacks \['data', 'policy.pth'\]"):
        DPG.load(path)


def test_a_file_of_the_other_estimator_fails_clearly_and_one_of_the_same_loads(tmp_path: Path) -> None:
    NDPG("ToyMDP-v0", seed=0).save(tmp_path / "ndpg.zip")
    other_estimator = r"LinearDeterministicPolicy, and SPG runs LinearGaussianPolicy: .*\(DPG, NDPG, ADPG, ANDPG\)"
    with pytest.raises(ValueError, match=other_estimator):
        SPG.load(tmp_path / "ndpg.zip")
    # Another class of the same estimator loads it, with the file's settings (SB3's load keeps the saved attributes).
    assert DPG.load(tmp_path / "ndpg.zip").direction == "natural"


def test_a_file_of_another_library_fails_clearly(tmp_path: Path) -> None:
    from stable_baselines3 import TD3

    TD3("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(net_arch=[4])).save(tmp_path / "td3.zip")
    with pytest.raises(ValueError, match=r"TD3Policy, and NDPG runs .*saved by another algorithm: .*TD3\.load"):
        NDPG.load(tmp_path / "td3.zip")


@pytest.mark.parametrize(
    ("policy_kwargs", "match"),
    [
        (dict(net_arch=[64, 64]), r"\['net_arch'\] is not an argument of LinearDeterministicPolicy.*no network"),
        (dict(feature="rbf"), r"\(did you mean: 'feature' -> 'features'\?\); it takes \['features', "),
    ],
)
def test_policy_arguments_the_policy_lacks_fail_at_construction(policy_kwargs: dict, match: str) -> None:
    with pytest.raises(TypeError, match=match):
        NDPG("ToyMDP-v0", policy_kwargs=policy_kwargs)


def test_a_network_policy_name_fails_clearly() -> None:
    with pytest.raises(ValueError, match=r"Policy 'MlpPolicy' unknown: NDPG takes 'LinearPolicy'"):
        NDPG("MlpPolicy", "ToyMDP-v0")


def test_saved_model_fixture_still_loads_and_predicts() -> None:
    # A file saved by an earlier version: if this fails, the saved format changed (see make_fixture.py).
    expected = json.loads((FIXTURES / "ndpg_toy_v1.json").read_text())
    model = NDPG.load(FIXTURES / "ndpg_toy_v1.zip")
    np.testing.assert_array_equal(model.policy.theta, np.asarray(expected["theta"]))
    assert (model.n_trials, model.num_timesteps, model.step_rule.t) == (
        expected["n_trials"],
        expected["num_timesteps"],
        expected["step_rule_t"],
    )
    observations = np.asarray(expected["observations"], dtype=np.float32)
    actions, _ = model.predict(observations, deterministic=True)
    np.testing.assert_allclose(actions, np.asarray(expected["actions"]), rtol=1e-6, atol=1e-7)
    means = model.policy.mean_actions(model.policy.feature_map(np.asarray(expected["observations"])))
    np.testing.assert_allclose(means, np.asarray(expected["mean_actions"]), rtol=1e-10, atol=1e-12)
    # The file holds the built-in evaluation of its version (eval_freq, eval_history, ...): dropped on load.
    assert not any(hasattr(model, name) for name in ("eval_freq", "n_eval_episodes", "eval_env", "eval_history", "_eval_rng"))
    # It was trained while the ridge shrank every weight of the critic, and goes on so.
    assert model.critic_ridge_intercept and model.policy.critic.intercept is None
    # Everything training needs came back too.
    model.set_env(gym.make("ToyMDP-v0"))
    model.learn(20, reset_num_timesteps=False)
    assert model.n_trials == expected["n_trials"] + 1 and np.all(np.isfinite(model.policy.theta))


def test_fixture_script_writes_a_loadable_model(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("make_fixture", FIXTURES / "make_fixture.py")
    assert spec is not None and spec.loader is not None
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    model_path, expected_path = script.make_fixture(tmp_path)
    expected = json.loads(expected_path.read_text())
    model = NDPG.load(model_path)
    np.testing.assert_array_equal(model.policy.theta, np.asarray(expected["theta"]))
    actions, _ = model.predict(np.asarray(expected["observations"], dtype=np.float32), deterministic=True)
    np.testing.assert_array_equal(actions, np.asarray(expected["actions"], dtype=np.float32))


# --------------------------------------------------------------------------------------------
# Determinism
# --------------------------------------------------------------------------------------------
def theta_after_training(algorithm: type[LinearPolicyGradient], step_rule: str, direction: str, seed: int) -> np.ndarray:
    model = algorithm("ToyMDP-v0", step_rule=step_rule, direction=direction, seed=seed)
    return model.learn(100).policy.theta.copy()


@pytest.mark.parametrize("direction", ["vanilla", "natural"])
@pytest.mark.parametrize("step_rule", STEP_RULES)
@pytest.mark.parametrize("algorithm", [DPG, SPG])
def test_same_seed_gives_bitwise_identical_theta(
    algorithm: type[LinearPolicyGradient], step_rule: str, direction: str
) -> None:
    first, second, other = (theta_after_training(algorithm, step_rule, direction, seed) for seed in (5, 5, 6))
    assert np.any(first != 0.0)
    np.testing.assert_array_equal(first, second)
    assert not np.array_equal(first, other)
