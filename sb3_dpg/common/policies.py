"""The linear policy with its LSTD-Q critic, shared by the DPG and SPG families."""

from __future__ import annotations

import copy
import dataclasses
import math
import warnings
from abc import abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.common.utils import is_vectorized_observation

from sb3_dpg.common.features import FeatureMap, WithBias, check_observation_space, make_feature_map
from sb3_dpg.common.lstd import CriticFit, LSTDQCritic
from sb3_dpg.common.model_check import QuadraticModelCheck, check_from_weights, hermite_features


def _rms(offsets: np.ndarray) -> float:
    """:return: the RMS of the offsets from the mean action (1 where all are zero), the unit of the critic's action features"""
    return math.sqrt(float(np.mean(offsets * offsets))) or 1.0


#: ``value_features`` that names the policy's own features, plus a constant, as the baseline.
POLICY_BASELINE = "policy"


def check_action_space(action_space: spaces.Space) -> None:
    """
    Fail early, with the way out, on action spaces a linear-Gaussian actor cannot use.

    :param action_space: the environment's action space
    """
    if not isinstance(action_space, spaces.Box):
        raise ValueError(
            f"sb3-dpg needs a continuous Box action space, got {action_space}. The deterministic and "
            "stochastic policy gradients here are defined for continuous actions: for discrete actions "
            "use a discrete-action algorithm (e.g. SB3's PPO or DQN), or wrap the env so it takes a Box action."
        )
    if len(action_space.shape) != 1:
        raise ValueError(f"Only flat (1-D) Box action spaces are supported, got shape {action_space.shape}")
    if not (np.all(np.isfinite(action_space.low)) and np.all(np.isfinite(action_space.high))):
        raise ValueError(
            f"The action space {action_space} must have finite bounds (actions are clipped to it and the "
            "policy acts in its normalised box). Wrap the env in a gymnasium.ActionWrapper whose action_space "
            "is a Box of the finite range the env should receive (its action() can pass the action through)."
        )


class LinearPolicy(BasePolicy):
    """
    A policy whose mean action is linear in features, ``μ_θ(s) = Θᵀ φ(s)`` (Islam 2015, eq. 3.2),
    together with the LSTD-Q critic on its compatible features.

    θ is kept as ``vec(Θ)``: index ``j·n + i`` holds ``Θ[i, j]`` (feature ``i``, action ``j``).
    θ, the feature centres and the critic's statistics are numpy arrays on the hot path; the torch
    buffers registered for SB3's ``save``/``load`` share their memory, so nothing is copied per step.

    :param observation_space: a flat Box
    :param action_space: a flat, bounded Box
    :param lr_schedule: unused (SB3 signature); the step rule lives in the algorithm
    :param features: the policy features ``φ``: ``"rbf"``, ``"linear"``, a FeatureMap (copied: its arrays
        become this policy's buffers, which another policy built from the same map must not share) or a callable
    :param features_kwargs: keyword arguments of the feature map
    :param value_features: the baseline features ``ψ``: a feature map's name, a FeatureMap or a callable;
        ``"policy"``: ``[φ(s), 1]`` (or ``φ`` itself when it already has a constant); ``None``: the policy
        features' default baseline (:meth:`~sb3_dpg.common.features.FeatureMap.default_baseline`), which is
        ``"policy"`` for every map but ``"linear"``, whose default is quadratic (files saved before it
        load with the linear baseline they were trained with)
    :param value_features_kwargs: keyword arguments of the baseline feature map
    :param init_scale: θ is drawn from ``U[-init_scale, init_scale]`` (0 gives zeros)
    :param gamma: discount factor of the critic
    :param critic_ridge: ridge term ``λ`` of LSTD-Q
    :param critic_forgetting: forgetting factor ``κ`` for statistics kept across trials
    :param critic_recursive: Sherman-Morrison updates instead of one solve per trial
    :param critic_curvature: give the critic the action features of a quadratic form,
        ``½(a - μ_θ(s))ᵀH(a - μ_θ(s))``, one per pair of action coordinates (``m(m+1)/2``), whose weights
        estimate the Hessian ``H`` of ``Q`` in the actions, and so the critic's maximiser (read by the
        trust-region step's Newton step and by adaptive exploration). ``"isotropic"`` keeps one feature,
        ``½‖a - μ_θ(s)‖²`` (``H = hI``): the critic of files saved before the Hessian had a feature per
        pair, which :meth:`load_state_dict` recognises by their shape
    :param critic_reward_centering: fit the critic to centred rewards (see
        :class:`~sb3_dpg.common.lstd.LSTDQCritic`)
    :param critic_ridge_intercept: let the ridge shrink the weight of the baseline's constant feature too
        (the thesis's critic); ``False`` leaves it unshrunk while ``γ < 1`` (``intercept`` of
        :class:`~sb3_dpg.common.lstd.LSTDQCritic`). A baseline without an explicit constant feature
        (:attr:`~sb3_dpg.common.features.FeatureMap.constant_index`) is shrunk whole either way
    :param seed: seed for random centres and the initial θ
    """

    #: The arguments a user sets through ``policy_kwargs``; the algorithm passes the others from its own.
    user_arguments: ClassVar[tuple[str, ...]] = (
        "features",
        "features_kwargs",
        "value_features",
        "value_features_kwargs",
        "init_scale",
    )

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        features: Any = "rbf",
        features_kwargs: dict[str, Any] | None = None,
        value_features: Any = None,
        value_features_kwargs: dict[str, Any] | None = None,
        init_scale: float = 0.0,
        gamma: float = 0.99,
        critic_ridge: float = 0.03,
        critic_forgetting: float = 0.9,
        critic_recursive: bool = False,
        critic_curvature: bool | str = False,
        critic_reward_centering: bool = False,
        critic_ridge_intercept: bool = True,
        seed: int | None = None,
    ) -> None:
        check_observation_space(observation_space)
        check_action_space(action_space)
        super().__init__(observation_space, action_space)
        if not init_scale >= 0:
            raise ValueError(f"init_scale must be >= 0, got {init_scale}")
        rng = np.random.default_rng(seed)
        # One copy of both, so a map given as the policy's and the baseline's features stays one map.
        features, value_features = copy.deepcopy((features, value_features))
        self.feature_map: FeatureMap = make_feature_map(features, observation_space, rng, **(features_kwargs or {}))
        self.value_map: FeatureMap = self._make_value_map(value_features, value_features_kwargs, observation_space, rng)
        self._value_extends_policy = isinstance(self.value_map, WithBias) and self.value_map.base is self.feature_map
        self.n_features = self.feature_map.n_features
        self.action_dim = int(action_space.shape[0])
        self.n_params = self.n_features * self.action_dim
        low, high = action_space.low.astype(np.float64), action_space.high.astype(np.float64)
        self.action_centre = (high + low) / 2
        self.action_half_width = (high - low) / 2
        self._action_bounds = (low, high)
        # The thesis's MDPs and most MuJoCo tasks act in [-1, 1]^m itself, where the map is the identity.
        self._box_is_normalised = bool(np.all(low == -1.0) and np.all(high == 1.0))
        # Rounding is monotone, so if the ends of [-1, 1] map exactly onto the bounds, every action
        # lands inside them; otherwise (some float64 boxes) centre ± half-width is one ulp outside.
        self._clip_env_actions = not (
            np.array_equal(self.action_centre - self.action_half_width, low)
            and np.array_equal(self.action_centre + self.action_half_width, high)
        )
        self.theta = rng.uniform(-init_scale, init_scale, size=self.n_params) if init_scale > 0 else np.zeros(self.n_params)
        if critic_curvature not in (False, True, "isotropic"):
            raise ValueError(f"critic_curvature must be True, False or 'isotropic', got {critic_curvature!r}")
        self.critic_curvature: bool | str = critic_curvature if critic_curvature == "isotropic" else bool(critic_curvature)
        self.critic_ridge_intercept = bool(critic_ridge_intercept)
        self.critic = self._make_critic(gamma, critic_ridge, critic_forgetting, critic_recursive, critic_reward_centering)
        self._check_critic: LSTDQCritic | None = None  # made when first needed (check_quadratic_model)
        self._constructor_kwargs = dict(
            features=features,
            features_kwargs=features_kwargs,
            value_features=value_features,
            value_features_kwargs=value_features_kwargs,
            init_scale=init_scale,
            gamma=gamma,
            critic_ridge=critic_ridge,
            critic_forgetting=critic_forgetting,
            critic_recursive=critic_recursive,
            critic_curvature=critic_curvature,
            critic_reward_centering=critic_reward_centering,
            critic_ridge_intercept=critic_ridge_intercept,
            seed=seed,
        )
        self._register_numpy_buffer("actor_theta", self.theta)
        for name, array in self.feature_map.arrays().items():
            self._register_numpy_buffer(f"features_{name}", array)
        if not (self._value_extends_policy or self.value_map is self.feature_map):
            for name, array in self.value_map.arrays().items():
                self._register_numpy_buffer(f"value_features_{name}", array)
        self._register_critic_buffers()

    def _make_value_map(
        self,
        value_features: Any,
        value_features_kwargs: dict[str, Any] | None,
        observation_space: spaces.Space,
        rng: np.random.Generator,
    ) -> FeatureMap:
        """:return: the baseline feature map (see ``value_features``)"""
        if value_features is None:
            return self.feature_map.default_baseline()
        if value_features == POLICY_BASELINE:
            if value_features_kwargs:
                raise ValueError(
                    f"value_features={POLICY_BASELINE!r} is the policy's own features (plus a constant) and takes "
                    f"no value_features_kwargs, got {value_features_kwargs}; set features_kwargs instead"
                )
            return FeatureMap.default_baseline(self.feature_map)
        return make_feature_map(value_features, observation_space, rng, **(value_features_kwargs or {}))

    def _make_critic(
        self,
        gamma: float,
        ridge: float,
        forgetting: float,
        recursive: bool,
        reward_centering: bool,
        extra_action_features: int = 0,
    ) -> LSTDQCritic:
        """
        :param extra_action_features: action features beyond the compatible and curvature ones (the
            model check's Hermite terms), which join their block
        :return: a new LSTD-Q critic on the compatible and curvature features and the baseline features
        """
        n_action_features = self.n_params + self.n_curvature_features + extra_action_features
        constant = None if self.critic_ridge_intercept else self.value_map.constant_index
        return LSTDQCritic(
            n_action_features,
            self.value_map.n_features,
            gamma=gamma,
            ridge=ridge,
            forgetting=forgetting,
            recursive=recursive,
            reward_centering=reward_centering,
            intercept=None if constant is None else n_action_features + constant,
        )

    def _register_critic_buffers(self) -> None:
        for name, array in self.critic.arrays().items():
            self._register_numpy_buffer(f"critic_{name}", array)

    def load_state_dict(self, state_dict: Any, strict: bool = True, assign: bool = False) -> Any:
        if assign:
            # assign=True would replace the buffers by the file's tensors, and θ, the features and the
            # critic, which are numpy views of the buffers, would keep their old values.
            raise ValueError(
                "LinearPolicy.load_state_dict does not support assign=True: its buffers share memory with the "
                "numpy arrays that act and learn. Load with assign=False (the default), which copies in place."
            )
        saved = state_dict.get("critic_weights")
        # A file saved before linear features had a quadratic default baseline was trained with [φ, 1].
        if self._constructor_kwargs["value_features"] is None and saved is not None:
            policy_baseline = FeatureMap.default_baseline(self.feature_map)
            action_features = self.n_params + self.n_curvature_features
            isotropic = self.n_params + 1
            if (
                self.value_map is not policy_baseline
                and policy_baseline.n_features != self.value_map.n_features
                and (len(saved) in (action_features + policy_baseline.n_features, isotropic + policy_baseline.n_features))
            ):
                self._constructor_kwargs["value_features"] = POLICY_BASELINE
                self.value_map = policy_baseline
                self._value_extends_policy = isinstance(policy_baseline, WithBias)
                self._rebuild_critic()
        # A file saved before the curvature features were a matrix has one, ½‖a - μ‖²; with one action the two agree.
        isotropic_size = self.n_params + 1 + self.value_map.n_features
        if self.critic_curvature is True and self.action_dim > 1 and saved is not None and len(saved) == isotropic_size:
            self.critic_curvature = self._constructor_kwargs["critic_curvature"] = "isotropic"
            self._rebuild_critic()
        return super().load_state_dict(state_dict, strict, assign)

    def _rebuild_critic(self) -> None:
        """A new critic with the current one's settings, for the current features (before loading a file)."""
        critic = self.critic
        self.critic = self._make_critic(
            critic.gamma, critic.ridge, critic.forgetting, critic.recursive, critic.reward_centering
        )
        self._register_critic_buffers()

    def _register_numpy_buffer(self, name: str, array: np.ndarray) -> None:
        # th.from_numpy shares memory: in-place numpy updates are what state_dict() saves, and
        # load_state_dict()'s in-place copy lands in the numpy arrays.
        self.register_buffer(name, th.from_numpy(array))

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(self._constructor_kwargs)
        return data

    # ------------------------------------------------------------------ features and actions

    @property
    def n_curvature_features(self) -> int:
        """:return: the number of the critic's curvature features (see ``critic_curvature``)"""
        if self.critic_curvature is False:
            return 0
        return 1 if self.critic_curvature == "isotropic" else self.action_dim * (self.action_dim + 1) // 2

    def curvature_features(self, offsets: np.ndarray) -> np.ndarray:
        """
        :param offsets: ``a - μ_θ(s)`` of a batch, ``(T, m)``
        :return: the critic's curvature features, whose weights ``h`` make ``½ offsetᵀ H offset``:
            ``½ o_i²`` for the diagonal of ``H`` and ``o_i o_j`` (``i < j``) for the rest, ``(T, m(m+1)/2)``
            (one column, ``½‖o‖²``, for ``critic_curvature="isotropic"``)
        """
        if self.critic_curvature == "isotropic":
            return 0.5 * np.sum(offsets * offsets, axis=1, keepdims=True)
        rows, columns = np.triu_indices(self.action_dim)
        products = offsets[:, rows] * offsets[:, columns]
        products[:, rows == columns] *= 0.5
        return products

    def curvature_matrix(self, weights: np.ndarray) -> np.ndarray:
        """:return: ``H``, ``(m, m)``, from the weights of :meth:`curvature_features`"""
        if self.critic_curvature == "isotropic":
            return float(weights[0]) * np.eye(self.action_dim)
        hessian = np.zeros((self.action_dim, self.action_dim))
        hessian[np.triu_indices(self.action_dim)] = weights
        return hessian + np.triu(hessian, 1).T

    @property
    def compatible_scale(self) -> float:
        """
        :return: ``c`` with compatible features ``c (a - μ) ⊗ φ``: 1 for the deterministic policy's
            ``∇_θμ (a - μ)``; the Gaussian policy's score has ``1/σ²``
        """
        return 1.0

    def action_gradient_weights(self, compatible_weights: np.ndarray) -> np.ndarray:
        """
        :param compatible_weights: the critic's ``w``
        :return: ``W`` with ``∇_a Q(s, a)|_{a = μ_θ(s)} = W φ(s)``, ``(m, n_features)``: ``w`` itself for the
            deterministic policy's compatible features ``(a - μ) ⊗ φ``
        """
        return compatible_weights.reshape(self.action_dim, self.n_features)

    def newton_step(self, fit: CriticFit) -> np.ndarray | None:
        """
        The step of θ to the maximiser of the critic's model of ``Q`` along the actions.

        At every state the model is ``Q(s, μ + Δ) = Q(s, μ) + (Wφ)ᵀΔ + ½ΔᵀHΔ``; where ``H`` is negative
        definite its maximiser is ``Δ(s) = -H⁻¹Wφ(s)``, linear in ``φ``: the step ``ΔΘ = -H⁻¹W`` of the
        linear policy reaches it at every state at once. It is the Newton step of the expected ``Q``
        in θ, whose Hessian is ``H ⊗ ΦᵀΦ/T`` and gradient ``(I ⊗ ΦᵀΦ/T) vec(W)`` (Nocedal & Wright 2006,
        ch. 2), the same for the vanilla and the natural direction.

        :param fit: a critic fit with the curvature
        :return: ``Δθ``, or ``None`` where the critic has no curvature or ``H`` is not negative definite
        """
        if fit.curvature is None or not np.all(np.linalg.eigvalsh(fit.curvature) < 0.0):
            return None
        return np.linalg.solve(-fit.curvature, self.action_gradient_weights(fit.compatible_weights)).ravel()

    @property
    def weight_matrix(self) -> np.ndarray:
        """:return: ``Θᵀ`` as an ``(action_dim, n_features)`` view of θ"""
        return self.theta.reshape(self.action_dim, self.n_features)

    def features(self, observations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        :param observations: ``(N, obs_dim)``
        :return: policy features ``φ(s)`` and baseline features ``ψ(s)``, computed once
        """
        phi = self.feature_map(observations)
        return phi, self.value_features(observations, phi)

    def value_features(self, observations: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """
        :param observations: ``(N, obs_dim)``
        :param phi: their policy features ``φ(s)``, so that ``ψ = [φ, 1]`` does not recompute them
        :return: the baseline features ``ψ(s)``, ``(N, n_ψ)``
        """
        if self._value_extends_policy:
            return np.concatenate([phi, np.ones((len(phi), 1))], axis=1)
        if self.value_map is self.feature_map:
            return phi
        return self.value_map(observations)

    def mean_actions(self, phi: np.ndarray, theta: np.ndarray | None = None) -> np.ndarray:
        """
        :param phi: policy features ``(N, n_features)``
        :param theta: parameters to use instead of the current θ
        :return: ``μ_θ(s) = Θᵀφ(s)``, unclipped, ``(N, action_dim)``
        """
        theta = self.theta if theta is None else theta
        return phi @ theta.reshape(self.action_dim, self.n_features).T

    def to_env_actions(self, actions: np.ndarray) -> np.ndarray:
        """
        :param actions: policy actions in the normalised box ``[-1, 1]^m`` (may lie outside it)
        :return: the env's actions: clipped to ``[-1, 1]`` and mapped affinely onto the action box
        """
        # maximum/minimum rather than np.clip, whose argument handling costs more than both (benchmarks/README.md).
        clipped = np.minimum(np.maximum(actions, -1.0), 1.0)
        if self._box_is_normalised:
            return clipped
        env_actions = self.action_centre + self.action_half_width * clipped
        if self._clip_env_actions:
            np.clip(env_actions, *self._action_bounds, out=env_actions)
        return env_actions

    def greedy_actions(self) -> Callable[[np.ndarray], np.ndarray]:
        """
        :return: observations ``(N, obs_dim)`` -> env actions of ``μ_θ``, like ``act(obs)``, with
            ``Θᵀ`` looked up once: for an evaluation's batched steps at a fixed θ
        """
        feature_map, weights_t, to_env_actions = self.feature_map, self.weight_matrix.T, self.to_env_actions
        return lambda observations: to_env_actions(feature_map(observations) @ weights_t)

    def act(self, observations: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """
        :param observations: ``(N, obs_dim)``
        :param deterministic: return the mean; otherwise sample the policy's own distribution
        :return: env actions ``(N, action_dim)``, inside the action box
        """
        mean = self.feature_map(observations) @ self.weight_matrix.T
        if not deterministic:
            mean = self.sample_target(mean, np.random)
        return self.to_env_actions(mean)

    def sample_target(self, mean: np.ndarray, rng: Any) -> np.ndarray:
        """
        Sample the target policy at the given means (deterministic policies return the mean).

        :param mean: ``(N, action_dim)``
        :param rng: a numpy generator (or the ``np.random`` module)
        """
        return mean

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """
        The SB3 ``predict``, computed in numpy (no tensor round trip).

        :param observation: one observation or a batch
        :param state: unused (no recurrent state)
        :param episode_start: unused
        :param deterministic: return ``μ_θ(s)``; otherwise sample the target policy
        :return: clipped actions and ``state``
        """
        if isinstance(observation, tuple) and len(observation) == 2 and isinstance(observation[1], dict):
            raise ValueError(
                "You passed a tuple to predict() instead of an observation: with the Gymnasium API, "
                "use `obs, info = env.reset()` and pass `obs`."
            )
        observation = np.asarray(observation)
        vectorized = is_vectorized_observation(observation, self.observation_space)
        actions = self.act(observation.reshape(-1, *self.observation_space.shape), deterministic)
        actions = actions.astype(self.action_space.dtype).reshape(-1, *self.action_space.shape)
        return (actions if vectorized else actions[0]), state

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        actions = self.act(observation.detach().cpu().numpy().reshape(-1, *self.observation_space.shape), deterministic)
        return th.as_tensor(actions)

    def forward(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        """:return: clipped actions for a batch of observations, as a tensor"""
        return self._predict(observation, deterministic)

    # ------------------------------------------------------------------ the gradient estimator

    @abstractmethod
    def compatible_features(self, phi: np.ndarray, actions: np.ndarray, mean: np.ndarray) -> np.ndarray:
        """
        :param phi: policy features ``(T, n)``
        :param actions: the behaviour actions (unclipped) ``(T, m)``
        :param mean: ``μ_θ(s)`` at the parameters being evaluated ``(T, m)``
        :return: compatible features ``(T, n·m)``
        """

    @abstractmethod
    def gradient(
        self, phi: np.ndarray, compatible: np.ndarray, w: np.ndarray, sample_weights: np.ndarray | None
    ) -> np.ndarray:
        """
        :return: the policy-gradient estimate ``g`` given the critic's compatible weights ``w``
        """

    def importance_weights(
        self, actions: np.ndarray, mean: np.ndarray, behaviour_mean: np.ndarray, behaviour_std: float | np.ndarray
    ) -> np.ndarray | None:
        """
        :return: ``ρ_t = π_θ(a_t|s_t) / β(a_t|s_t)``, or ``None`` where no correction is needed
        """
        return None

    def fit_critic(
        self,
        phi: np.ndarray,
        psi: np.ndarray,
        next_psi: np.ndarray,
        rewards: np.ndarray,
        actions: np.ndarray,
        behaviour_mean: np.ndarray,
        behaviour_std: float | np.ndarray,
        theta: np.ndarray | None = None,
        terminal: np.ndarray | None = None,
    ) -> tuple[CriticFit, np.ndarray]:
        """
        Fit the LSTD-Q critic on a batch for the policy with parameters ``theta`` and return the
        gradient estimate there.

        :param phi: ``φ(s_t)``, ``(T, n)``
        :param psi: ``ψ(s_t)``
        :param next_psi: ``ψ(s_{t+1})``, zero rows at true terminal states
        :param rewards: ``(T,)``
        :param actions: behaviour actions, unclipped, ``(T, m)``
        :param behaviour_mean: the behaviour policy's means at collection time
        :param behaviour_std: the behaviour policy's standard deviation: a float, or one per row (a critic
            window of trials collected at different σ)
        :param theta: the parameters to evaluate (default: the current θ)
        :param terminal: the rows whose next state is a true terminal state (``None``: none)
        :return: the critic fit and ``g``
        """
        fit, gradient = self.fit_critic_deferred(
            phi, psi, next_psi, rewards, actions, behaviour_mean, behaviour_std, theta, terminal=terminal
        )
        return fit, gradient()

    def fit_critic_deferred(
        self,
        phi: np.ndarray,
        psi: np.ndarray,
        next_psi: np.ndarray,
        rewards: np.ndarray,
        actions: np.ndarray,
        behaviour_mean: np.ndarray,
        behaviour_std: float | np.ndarray,
        theta: np.ndarray | None = None,
        instrument_mean: np.ndarray | None = None,
        terminal: np.ndarray | None = None,
    ) -> tuple[CriticFit, Callable[[], np.ndarray]]:
        """
        :meth:`fit_critic` with ``g`` left to a function: the natural direction is ``w`` itself, so
        ``g`` is formed only if a step rule or the logger asks for it.

        :param instrument_mean: if given, the critic's action block is instrumented by the same features
            of ``actions - instrument_mean`` instead of ``actions - μ_θ(s)`` (see
            :meth:`~sb3_dpg.common.lstd.LSTDQCritic.fit`'s ``instruments``)
        :param terminal: the rows whose next state is a true terminal state (``None``: none; see
            :meth:`~sb3_dpg.common.lstd.LSTDQCritic.fit`)
        :return: the critic fit and a function returning ``g``
        """
        mean = self.mean_actions(phi, theta)
        compatible = self.compatible_features(phi, actions, mean)
        rho = self.importance_weights(actions, mean, behaviour_mean, behaviour_std)
        instruments = None if instrument_mean is None else self.compatible_features(phi, actions, instrument_mean)
        if not self.critic_curvature:
            fit = self.critic.fit(compatible, psi, next_psi, rewards, rho, instruments=instruments, terminal=terminal)
            return fit, lambda: self.gradient(phi, compatible, fit.compatible_weights, rho)
        # ½(a - μ)ᵀH(a - μ) is zero under the target policy at s', like the compatible features: it joins their block.
        offset = actions - mean
        # The action features enter the fit in units of the offsets' RMS (about the behaviour σ), and their
        # weights are converted back: the same model of Q, but the ridge weighs the same whatever σ is. In
        # absolute units the features shrink with σ, and as σ anneals the ridge ends up holding the curvature.
        # The compatible block is divided by its own scale too: the Gaussian score's 1/σ² would otherwise
        # make the ridge 1/σ⁴ weaker for SPG than for DPG, too weak to hold the weights of features the
        # trial hardly excites (Cart Pole, σ_π = 0.1: θ's norm grew six-fold and the policy broke on a
        # quarter of the seeds). The critic's own weights (and the saved critic_weights) stay in these
        # units; the fit returned has w and H in the policy's.
        unit = _rms(offset)
        if instruments is not None:
            instruments = self._action_block(instruments, actions - instrument_mean, unit)
        joint = self.critic.fit(
            self._action_block(compatible, offset, unit),
            psi,
            next_psi,
            rewards,
            rho,
            instruments=instruments,
            terminal=terminal,
        )
        fit = dataclasses.replace(
            joint,
            compatible_weights=joint.compatible_weights[: self.n_params] / (unit * self.compatible_scale),
            curvature=self.curvature_matrix(joint.compatible_weights[self.n_params :] / unit**2),
        )
        return fit, lambda: self.gradient(phi, compatible, fit.compatible_weights, rho)

    def _action_block(self, compatible: np.ndarray, offsets: np.ndarray, unit: float) -> np.ndarray:
        """
        :param compatible: compatible features (or their instruments) of a batch
        :param offsets: the actions' offsets from the mean they were formed with, ``(T, m)``
        :param unit: the offsets' RMS
        :return: the critic's action block in units of the offsets' RMS: the compatible features over
            ``unit`` times their scale, and the curvature features over ``unit²``
        """
        curvature = self.curvature_features(offsets) / unit**2
        return np.concatenate([compatible / (unit * self.compatible_scale), curvature], axis=1)

    def check_quadratic_model(
        self,
        phi: np.ndarray,
        psi: np.ndarray,
        next_psi: np.ndarray,
        rewards: np.ndarray,
        actions: np.ndarray,
        behaviour_mean: np.ndarray,
        behaviour_std: float | np.ndarray,
        theta: np.ndarray | None = None,
        instrument_mean: np.ndarray | None = None,
        terminal: np.ndarray | None = None,
    ) -> QuadraticModelCheck | None:
        """
        Fit the critic's model once more on a batch, with the Hermite terms of the offsets from the mean
        added (:func:`~sb3_dpg.common.model_check.hermite_features`), and summarise what they find: a
        lack-of-fit check of the quadratic model along the actions (see :mod:`sb3_dpg.common.model_check`).
        The fit has a critic of its own, with the settings of the policy's but no statistics carried over:
        the policy's critic and its weights are left as they are.

        :param phi: ``φ(s_t)``, ``(T, n)``
        :param psi: ``ψ(s_t)``
        :param next_psi: ``ψ(s_{t+1})``, zero rows at true terminal states
        :param rewards: ``(T,)``
        :param actions: the actions the critic fits (see :meth:`fit_critic`)
        :param behaviour_mean: the behaviour policy's means at collection time
        :param behaviour_std: the behaviour policy's standard deviation, a float or one per row
        :param theta: the parameters whose mean the offsets are taken from (default: the current θ)
        :param instrument_mean: instruments of the action block, as for :meth:`fit_critic_deferred`
        :param terminal: the rows whose next state is a true terminal state (``None``: none)
        :return: the check, or ``None`` where its system is singular (too few samples for the added terms)
        """
        if not self.critic_curvature:
            raise ValueError("The quadratic model check needs the critic's curvature features (critic_curvature=True)")
        mean = self.mean_actions(phi, theta)
        offset = actions - mean
        unit = _rms(offset)
        rho = self.importance_weights(actions, mean, behaviour_mean, behaviour_std)

        def action_features(centre: np.ndarray) -> np.ndarray:
            offsets = actions - centre
            model = self._action_block(self.compatible_features(phi, actions, centre), offsets, unit)
            return np.concatenate([model, hermite_features(offsets / unit, phi)], axis=1)

        features = action_features(mean)
        instruments = None if instrument_mean is None else action_features(instrument_mean)
        n_model = self.n_params + self.n_curvature_features
        if self._check_critic is None or self._check_critic.n_compatible != features.shape[1]:
            critic = self.critic
            self._check_critic = self._make_critic(
                critic.gamma, critic.ridge, 0.0, False, critic.reward_centering, features.shape[1] - n_model
            )
        self._check_critic.gamma = self.critic.gamma
        with warnings.catch_warnings():
            # A singular check says nothing about the model; the caller is told by the None.
            warnings.simplefilter("ignore", RuntimeWarning)
            fit = self._check_critic.fit(features, psi, next_psi, rewards, rho, instruments=instruments, terminal=terminal)
        if fit.fallback:
            return None
        weights = fit.compatible_weights
        curvature = self.curvature_matrix(weights[self.n_params : n_model])
        return check_from_weights(curvature, weights[n_model:], phi, self.action_dim)
