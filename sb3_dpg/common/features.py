"""Feature maps φ(s) for linear policies and baselines.

Islam (2015), §3.1, eq. 3.2-3.3: the policy mean is linear in Gaussian kernel features
``φ_i(s) = K(s, c_i)`` centred on points ``c_i`` of the state space.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces


class FeatureMap(ABC):
    """
    A map from a batch of observations ``(N, obs_dim)`` to features ``(N, n_features)``.

    Arrays returned by :meth:`arrays` are the map's persistent state: the policy registers them as
    buffers so that ``save``/``load`` restores them. Subclasses must update those arrays in place
    (never rebind them), since the buffers share their memory.
    """

    n_features: int

    @abstractmethod
    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """
        :param observations: array of shape ``(N, obs_dim)``
        :return: float64 features of shape ``(N, n_features)``
        """

    def arrays(self) -> dict[str, np.ndarray]:
        """:return: the named arrays that define this map (saved with the model)."""
        return {}


class RBFFeatures(FeatureMap):
    """
    Gaussian radial basis functions ``φ_i(s) = exp(-½ Σ_d ((s_d - c_id) / w_d)²)``
    (Islam 2015, eq. 3.2-3.3).

    :param low: lower corner of the box the centres cover
    :param high: upper corner of that box
    :param n_centres: centres per dimension for a grid (an int, or one int per dimension),
        or the total count for random placement
    :param placement: ``"grid"`` for a regular grid (endpoints included) or ``"random"`` for
        centres drawn uniformly in the box
    :param width_scale: widths are ``width_scale`` times the grid spacing per dimension
        (for random placement, the spacing of a grid with the same number of centres)
    :param rng: generator for random placement
    :param cutoff: kernel values below this are set to 0 (0 keeps them). They carry no information,
        but their products in the critic's statistics fall into the subnormal range, where float
        arithmetic is ~100x slower: the LSTD-Q fit with 100 centres on one axis took 3x longer.
        Only boxes spanning many widths produce such values (``½ Σ_d ((high_d - low_d)/w_d)² >
        -log(cutoff)``, e.g. more than 20 centres on one axis); other maps skip the test entirely.
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        n_centres: int | Sequence[int] = 20,
        placement: str = "grid",
        width_scale: float = 1.0,
        rng: np.random.Generator | None = None,
        cutoff: float = 1e-80,
    ) -> None:
        low = np.asarray(low, dtype=np.float64).reshape(-1)
        high = np.asarray(high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape:
            raise ValueError(f"RBF bounds: low {low.shape} and high {high.shape} must have the same shape")
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError(
                f"RBF features need a finite box, got low={low}, high={high}. Pass finite bounds with "
                "features_kwargs=dict(low=..., high=...), or normalise/clip the observations first."
            )
        if np.any(high <= low):
            raise ValueError(f"RBF bounds: every high must exceed low, got low={low}, high={high}")
        if width_scale <= 0:
            raise ValueError(f"width_scale must be positive, got {width_scale}")
        if not 0.0 <= cutoff < 1.0:
            raise ValueError(f"cutoff must be in [0, 1), got {cutoff}")
        dim = low.size
        if placement == "grid":
            counts = np.broadcast_to(np.asarray(n_centres, dtype=int), (dim,))
            if np.any(counts < 1):
                raise ValueError(f"n_centres must be >= 1 per dimension, got {n_centres}")
            axes = [
                np.linspace(lo, hi, k) if k > 1 else np.array([(lo + hi) / 2])
                for lo, hi, k in zip(low, high, counts, strict=True)
            ]
            centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
            spacing = (high - low) / np.maximum(counts - 1, 1)
        elif placement == "random":
            total = int(np.prod(n_centres))
            if total < 1:
                raise ValueError(f"n_centres must be >= 1, got {n_centres}")
            rng = np.random.default_rng() if rng is None else rng
            centres = rng.uniform(low, high, size=(total, dim))
            spacing = (high - low) / max(round(total ** (1.0 / dim)) - 1, 1)
        else:
            raise ValueError(f"placement must be 'grid' or 'random', got {placement!r}")
        self.widths = np.asarray(width_scale * spacing, dtype=np.float64)
        # Centres are stored pre-divided by the widths: one subtraction and one square per call.
        self.scaled_centres = np.ascontiguousarray(centres / self.widths)
        self.n_features = centres.shape[0]
        self.cutoff = float(cutoff)
        self._one_dimensional = dim == 1
        # Centres lie in the box, so an observation in it is at most the box's diagonal away from each.
        self._truncates = self.cutoff > 0.0 and 0.5 * float(np.sum(((high - low) / self.widths) ** 2)) > -np.log(self.cutoff)

    @property
    def centres(self) -> np.ndarray:
        """:return: centres in observation units, ``(n_features, obs_dim)``"""
        return self.scaled_centres * self.widths

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        observations = np.asarray(observations)
        if self._one_dimensional:
            # One dimension: the sum of squares has a single term, so squaring the (N, n) differences
            # is bitwise the einsum below, at a fraction of its per-call cost (this runs every env step).
            # One observation is divided as a Python float: the same IEEE division, without an array call.
            scaled = observations.item() / self.widths.item() if observations.size == 1 else observations / self.widths
            squares = scaled - self.scaled_centres.T
            np.square(squares, squares)  # in place; a positional out skips the keyword parsing (every env step)
        else:
            # The division promotes float32 observations to float64 (the widths' dtype): no separate cast.
            scaled = observations / self.widths
            diff = scaled[:, None, :] - self.scaled_centres
            squares = np.einsum("ijk,ijk->ij", diff, diff)
        features = np.exp(np.multiply(squares, -0.5, squares), squares)
        if self._truncates:
            features[features < self.cutoff] = 0.0
        return features

    def arrays(self) -> dict[str, np.ndarray]:
        return {"scaled_centres": self.scaled_centres, "widths": self.widths}


class LinearFeatures(FeatureMap):
    """
    The observation itself plus a constant: ``φ(s) = [s, 1]``.

    :param obs_dim: observation dimension
    :param bias: append the constant feature
    """

    def __init__(self, obs_dim: int, bias: bool = True) -> None:
        self.bias = bias
        self.n_features = obs_dim + int(bias)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float64)
        if not self.bias:
            return obs.copy()
        return np.concatenate([obs, np.ones((obs.shape[0], 1))], axis=1)


class CallableFeatures(FeatureMap):
    """
    Wraps a user function from ``(N, obs_dim)`` observations to ``(N, n_features)`` features.

    :param function: the feature function (must be picklable by cloudpickle to save the model)
    :param n_features: its output width
    """

    def __init__(self, function: Callable[[np.ndarray], np.ndarray], n_features: int) -> None:
        if n_features < 1:
            raise ValueError(f"n_features must be >= 1, got {n_features}")
        self.function = function
        self.n_features = int(n_features)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        features = np.asarray(self.function(np.asarray(observations, dtype=np.float64)), dtype=np.float64)
        if features.shape != (len(observations), self.n_features):
            raise ValueError(
                f"The feature function returned shape {features.shape}, expected {(len(observations), self.n_features)}"
            )
        return features


class WithBias(FeatureMap):
    """
    Appends a constant feature to another map (the default baseline ψ(s) = [φ(s), 1]).

    :param base: the map to extend
    """

    def __init__(self, base: FeatureMap) -> None:
        self.base = base
        self.n_features = base.n_features + 1

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        features = self.base(observations)
        return np.concatenate([features, np.ones((features.shape[0], 1))], axis=1)

    def arrays(self) -> dict[str, np.ndarray]:
        return self.base.arrays()


def default_rbf_centres(obs_dim: int) -> int | tuple[int, ...]:
    """
    Centres per dimension when none are given: 20 in one dimension (the thesis's Toy MDP),
    5 per dimension in two (its Grid World), and 3 per dimension beyond (so the count stays small).
    """
    if obs_dim == 1:
        return 20
    if obs_dim == 2:
        return 5
    return 3


def make_feature_map(
    spec: Any,
    observation_space: spaces.Space,
    rng: np.random.Generator | None = None,
    **kwargs: Any,
) -> FeatureMap:
    """
    Build a feature map from a name, an instance or a callable.

    :param spec: ``"rbf"``, ``"linear"``, a :class:`FeatureMap`, or a callable (then pass
        ``n_features`` in ``kwargs``)
    :param observation_space: a flat ``Box``; RBF centres cover its bounds unless
        ``low``/``high`` are given in ``kwargs``
    :param rng: generator for random centre placement
    :param kwargs: keyword arguments of the feature map's constructor
    :return: the feature map
    """
    check_observation_space(observation_space)
    obs_dim = int(np.prod(observation_space.shape))
    if isinstance(spec, FeatureMap):
        return spec
    if spec == "rbf":
        kwargs = dict(kwargs)
        low = kwargs.pop("low", observation_space.low)
        high = kwargs.pop("high", observation_space.high)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError(
                f"RBF features need a bounded observation space, but {observation_space} is unbounded. "
                "Pass the bounds the centres should cover with features_kwargs=dict(low=..., high=...), "
                "wrap the env so its observations are bounded (e.g. gymnasium's ClipObservation), "
                "or use features='linear'."
            )
        kwargs.setdefault("n_centres", default_rbf_centres(obs_dim))
        return RBFFeatures(low, high, rng=rng, **kwargs)
    if spec == "linear":
        return LinearFeatures(obs_dim, **kwargs)
    if callable(spec):
        if "n_features" not in kwargs:
            raise ValueError("A callable feature map needs its output width: pass features_kwargs=dict(n_features=...)")
        return CallableFeatures(spec, **kwargs)
    raise ValueError(f"Unknown feature map {spec!r}: use 'rbf', 'linear', a FeatureMap instance or a callable")


def check_observation_space(observation_space: spaces.Space) -> None:
    """
    Fail early, with the way out, on observation spaces a linear policy cannot use.

    :param observation_space: the environment's observation space
    """
    if isinstance(observation_space, spaces.Dict):
        raise ValueError(
            f"Dict observation spaces are not supported ({observation_space}). "
            "Flatten them first, e.g. with gymnasium.wrappers.FlattenObservation."
        )
    if not isinstance(observation_space, spaces.Box):
        raise ValueError(
            f"Only Box observation spaces are supported, got {observation_space}. "
            "Wrap the env so it returns a flat float vector (e.g. one-hot encode a Discrete observation)."
        )
    if len(observation_space.shape) != 1:
        raise ValueError(
            f"Only flat (1-D) Box observations are supported, got {observation_space} "
            "(image or matrix observations need a feature extractor: flatten them or reduce them to a vector first)."
        )
