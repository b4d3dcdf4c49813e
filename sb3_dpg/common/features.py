"""
Feature maps φ(s) for linear policies and baselines.

Islam (2015), §3.1, eq. 3.2-3.3: the policy mean is linear in Gaussian kernel features
``φ_i(s) = K(s, c_i)`` centred on points ``c_i`` of the state space. A full grid of centres grows
exponentially with the observation dimension, so this module also has maps whose size is linear in
it (uncoupled Fourier basis, random Fourier features, per-dimension tile coding, additive RBFs),
baselines for the usual value shapes (quadratic, polynomial) and a fixed normalisation of
unbounded observations.

Maps are built by name through :data:`FEATURE_MAPS`; ``features="rbf"`` and ``features_kwargs=dict(...)``
of the policy are the name and keyword arguments given to :func:`make_feature_map`. Every name
also takes ``normalize=True`` (see :class:`ObservationNormalizer`). New names are added with
:func:`register_feature_map`; a model saved with a registered map loads once the name is
registered again (the policy rebuilds the map from its name and restores its :meth:`FeatureMap.arrays`).
"""

from __future__ import annotations

import inspect
import itertools
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

import numpy as np
from gymnasium import spaces

#: Largest feature count a map may build. The critic's statistics are square in the count
#: (``(n·m + n_ψ)²`` floats), so this only catches grids that would exhaust memory while being built.
MAX_FEATURES = 100_000

#: Observation dimensions up to which linear features get a quadratic default baseline (496 features at
#: 30 dimensions; see :meth:`LinearFeatures.default_baseline`).
QUADRATIC_BASELINE_DIMS = 30


class FeatureMap(ABC):
    """
    A map from a batch of observations ``(N, obs_dim)`` to features ``(N, n_features)``.

    Arrays returned by :meth:`arrays` are the map's persistent state: the policy registers them as
    buffers so that ``save``/``load`` restores them. Subclasses must update those arrays in place
    (never rebind them), since the buffers share their memory.
    """

    n_features: int

    #: ``True`` when a constant function is already a linear combination of the features (a constant
    #: feature, or features that sum to one): a baseline ``ψ = [φ, 1]`` would then be linearly
    #: dependent, so ``ψ = φ`` is used instead.
    has_constant: bool = False

    #: The index of a feature that is the constant 1, if the map has one (``None`` where it has none, or
    #: where the constant is only a combination of features, as for tile coding): the critic's ridge
    #: leaves that feature's weight of the baseline unshrunk (``critic_ridge_intercept``).
    constant_index: int | None = None

    @abstractmethod
    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """
        :param observations: array of shape ``(N, obs_dim)``
        :return: float64 features of shape ``(N, n_features)``
        """

    def arrays(self) -> dict[str, np.ndarray]:
        """:return: the named arrays that define this map (saved with the model)."""
        return {}

    def default_baseline(self) -> FeatureMap:
        """
        :return: the baseline ``ψ`` of a policy on these features that is given none: ``[φ, 1]``, or ``φ``
            itself where it already has a constant (a second one would make the critic's system singular)
        """
        return self if self.has_constant else WithBias(self)


def _check_count(count: int, what: str, alternatives: str) -> None:
    if count > MAX_FEATURES:
        raise ValueError(
            f"{what} gives {count} features, more than MAX_FEATURES = {MAX_FEATURES} (the critic's statistics "
            f"grow with the square of the count). {alternatives}"
        )


_LINEAR_SIZE_MAPS = (
    "Maps whose size is linear in the dimension: features='additive_rbf', 'random_fourier', "
    "'fourier' with max_coupling=1, or 'tile' with per_dimension=True."
)


def _check_periods(periodic: Mapping[int, float] | None, dim: int) -> np.ndarray | None:
    """:return: the period of each dimension (0 where it is not periodic), or ``None`` if none is"""
    if not periodic:
        return None
    periods = np.zeros(dim)
    for index, period in periodic.items():
        if not (isinstance(index, (int, np.integer)) and 0 <= index < dim):
            raise ValueError(f"periodic: dimension {index!r} is not an index of a {dim}-dimensional input")
        if not (np.isfinite(period) and period > 0):
            raise ValueError(f"periodic: the period of dimension {index} must be positive and finite, got {period}")
        periods[index] = float(period)
    return periods


def _wrap(differences: np.ndarray, periods: np.ndarray, inverse_periods: np.ndarray) -> np.ndarray:
    """
    Wrap differences along periodic dimensions into ``[-P/2, P/2]`` in place (the shortest way round).
    Non-periodic dimensions have ``periods = inverse_periods = 0`` and are left bitwise unchanged.
    """
    differences -= periods * np.rint(differences * inverse_periods)
    return differences


class RBFFeatures(FeatureMap):
    """
    Gaussian radial basis functions ``φ_i(s) = exp(-½ Σ_d ((s_d - c_id) / w_d)²)``
    (Islam 2015, eq. 3.2-3.3).

    Along a periodic dimension (an angle) the difference ``s_d - c_id`` is taken the shortest way
    round the circle, so ``s_d`` and ``s_d + P`` give the same features, and the grid's centres
    divide ``[low_d, low_d + P)`` evenly (no centre is repeated at both ends).

    :param low: lower corner of the box the centres cover
    :param high: upper corner of that box (not used along periodic dimensions)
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
    :param periodic: ``{dimension: period}`` for dimensions that wrap around (``2π`` for an angle)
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
        periodic: Mapping[int, float] | None = None,
    ) -> None:
        low = np.asarray(low, dtype=np.float64).reshape(-1)
        high = np.asarray(high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape:
            raise ValueError(f"RBF bounds: low {low.shape} and high {high.shape} must have the same shape")
        periods = _check_periods(periodic, low.size)
        if periods is not None:
            high = np.where(periods > 0, low + periods, high)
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
            _check_count(
                math.prod(int(k) for k in counts), f"An RBF grid of {tuple(int(k) for k in counts)} centres", _LINEAR_SIZE_MAPS
            )
            axis_periods = np.zeros(dim) if periods is None else periods
            grid = [_grid_axis(*axis) for axis in zip(low, high, counts.tolist(), axis_periods, strict=True)]
            axes = [centres_on_axis for centres_on_axis, _ in grid]
            spacing = np.array([axis_spacing for _, axis_spacing in grid])
            centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
        elif placement == "random":
            total = int(np.prod(n_centres))
            if total < 1:
                raise ValueError(f"n_centres must be >= 1, got {n_centres}")
            _check_count(total, f"n_centres={n_centres}", "Use fewer centres.")
            rng = np.random.default_rng() if rng is None else rng
            centres = rng.uniform(low, high, size=(total, dim))
            per_dimension = round(total ** (1.0 / dim))
            spacing = (high - low) / max(per_dimension - 1, 1)
            if periods is not None:
                spacing = np.where(periods > 0, periods / max(per_dimension, 1), spacing)
        else:
            raise ValueError(f"placement must be 'grid' or 'random', got {placement!r}")
        self.widths = np.asarray(width_scale * spacing, dtype=np.float64)
        # Centres are stored pre-divided by the widths: one subtraction and one square per call.
        self.scaled_centres = np.ascontiguousarray(centres / self.widths)
        self.n_features = centres.shape[0]
        self.cutoff = float(cutoff)
        self._one_dimensional = dim == 1 and periods is None
        # A periodic grid is computed as the product of one-dimensional kernels per axis (the Gaussian
        # factorises over dimensions): one (N, Σ_d k_d) pass and the outer products, instead of the
        # (N, n, d) differences, each wrapped, which cost 20x more for a batch. Grid centres follow from
        # the arguments, so the per-axis centres built here are those a loaded model restores.
        self._axis_kernels = None
        if periods is not None and placement == "grid":
            self._axis_kernels = AdditiveRBFFeatures(low, high, counts, width_scale, cutoff=0.0, periodic=periodic)
            self._axis_sizes = [int(k) for k in counts]
        # Periods in units of the widths (0 where a dimension is not periodic).
        self._periods = None if periods is None else periods / self.widths
        self._inverse_periods = (
            None if periods is None else np.where(periods > 0, self.widths / np.where(periods > 0, periods, 1.0), 0.0)
        )
        # Centres lie in the box, so an observation in it is at most the box's diagonal away from each.
        self._truncates = self.cutoff > 0.0 and 0.5 * float(np.sum(((high - low) / self.widths) ** 2)) > -np.log(self.cutoff)

    @property
    def centres(self) -> np.ndarray:
        """:return: centres in observation units, ``(n_features, obs_dim)``"""
        return self.scaled_centres * self.widths

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        observations = np.asarray(observations)
        if self._axis_kernels is not None:
            return self._product_of_axis_kernels(observations)
        if self._one_dimensional:
            # One dimension: the sum of squares has a single term, so squaring the (N, n) differences
            # is bitwise the einsum below, which costs several times as much for one observation.
            squares = observations / self.widths - self.scaled_centres.T
            np.square(squares, out=squares)
        else:
            # The division promotes float32 observations to float64 (the widths' dtype): no separate cast.
            scaled = observations / self.widths
            diff = scaled[:, None, :] - self.scaled_centres
            if self._periods is not None:
                _wrap(diff, self._periods, self._inverse_periods)
            squares = np.einsum("ijk,ijk->ij", diff, diff)
        features = np.exp(np.multiply(squares, -0.5, out=squares), out=squares)
        if self._truncates:
            features[features < self.cutoff] = 0.0
        return features

    def _product_of_axis_kernels(self, observations: np.ndarray) -> np.ndarray:
        kernels = self._axis_kernels(observations)
        n_observations, first = kernels.shape[0], self._axis_sizes[0]
        features = kernels[:, :first]
        for size in self._axis_sizes[1:]:
            features = features[:, :, None] * kernels[:, None, first : first + size]
            features = features.reshape(n_observations, features.shape[1] * size)
            first += size
        if self._truncates:
            features[features < self.cutoff] = 0.0
        return features

    def arrays(self) -> dict[str, np.ndarray]:
        return {"scaled_centres": self.scaled_centres, "widths": self.widths}


def _grid_axis(low: float, high: float, count: int, period: float) -> tuple[np.ndarray, float]:
    """:return: the centres of one grid axis and their spacing (as :class:`RBFFeatures` places them)"""
    if period > 0:
        return low + period * np.arange(count) / count, period / count
    if count == 1:
        return np.array([(low + high) / 2]), high - low
    return np.linspace(low, high, count), (high - low) / (count - 1)


class AdditiveRBFFeatures(FeatureMap):
    """
    One-dimensional Gaussian RBFs on each dimension, concatenated:
    ``φ(s) = [exp(-½ ((s_d - c_dk) / w_d)²) for each dimension d and centre k]``.

    A linear function of these features is a sum of one-dimensional functions, ``Σ_d f_d(s_d)``:
    an additive model (Hastie & Tibshirani 1990, *Generalized Additive Models*), the per-dimension
    case of the Gaussian kernel features of Islam (2015, eq. 3.2-3.3). The count is ``Σ_d k_d``
    instead of the grid's ``Π_d k_d``; the price is that interactions between dimensions are lost.

    :param low: lower corner of the box the centres cover
    :param high: upper corner of that box (not used along periodic dimensions)
    :param n_centres: centres per dimension (an int, or one int per dimension), endpoints included
    :param width_scale: widths are ``width_scale`` times the spacing of the centres on each axis
    :param cutoff: kernel values below this are set to 0 (see :class:`RBFFeatures`)
    :param periodic: ``{dimension: period}`` for dimensions that wrap around (``2π`` for an angle)
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        n_centres: int | Sequence[int] = 10,
        width_scale: float = 1.0,
        cutoff: float = 1e-80,
        periodic: Mapping[int, float] | None = None,
    ) -> None:
        low = np.asarray(low, dtype=np.float64).reshape(-1)
        high = np.asarray(high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape:
            raise ValueError(f"Additive RBF bounds: low {low.shape} and high {high.shape} must have the same shape")
        dim = low.size
        periods = _check_periods(periodic, dim)
        if periods is None:
            periods = np.zeros(dim)
        high = np.where(periods > 0, low + periods, high)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError(f"Additive RBF features need a finite box, got low={low}, high={high}")
        if np.any(high <= low):
            raise ValueError(f"Additive RBF bounds: every high must exceed low, got low={low}, high={high}")
        if width_scale <= 0:
            raise ValueError(f"width_scale must be positive, got {width_scale}")
        if not 0.0 <= cutoff < 1.0:
            raise ValueError(f"cutoff must be in [0, 1), got {cutoff}")
        counts = np.broadcast_to(np.asarray(n_centres, dtype=int), (dim,))
        if np.any(counts < 1):
            raise ValueError(f"n_centres must be >= 1 per dimension, got {n_centres}")
        _check_count(int(counts.sum()), f"n_centres={n_centres}", "Use fewer centres.")
        centres, widths = [], []
        for d in range(dim):
            axis, spacing = _grid_axis(low[d], high[d], int(counts[d]), periods[d])
            centres.append(axis)
            widths.append(np.full(axis.size, width_scale * spacing))
        self.feature_dims = np.repeat(np.arange(dim), counts)
        self.widths = np.concatenate(widths)
        self.scaled_centres = np.concatenate(centres) / self.widths
        self.n_features = int(self.scaled_centres.size)
        self.cutoff = float(cutoff)
        feature_periods = periods[self.feature_dims]
        self._periodic = bool(np.any(feature_periods > 0))
        self._periods = feature_periods / self.widths
        self._inverse_periods = np.where(
            feature_periods > 0, self.widths / np.where(feature_periods > 0, feature_periods, 1.0), 0.0
        )
        extents = (high - low)[self.feature_dims] / self.widths
        self._truncates = self.cutoff > 0.0 and 0.5 * float(np.max(extents) ** 2) > -np.log(self.cutoff)

    @property
    def centres(self) -> np.ndarray:
        """:return: the centre of each feature on its own dimension (``feature_dims``), ``(n_features,)``"""
        return self.scaled_centres * self.widths

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        diff = np.asarray(observations)[:, self.feature_dims] / self.widths
        diff -= self.scaled_centres
        if self._periodic:
            _wrap(diff, self._periods, self._inverse_periods)
        np.square(diff, diff)
        features = np.exp(np.multiply(diff, -0.5, out=diff), out=diff)
        if self._truncates:
            features[features < self.cutoff] = 0.0
        return features


class FourierFeatures(FeatureMap):
    """
    The Fourier basis of Konidaris, Osentoski & Thomas (2011), *Value Function Approximation in
    Reinforcement Learning using the Fourier Basis*, AAAI: ``φ_c(s) = cos(π c·x)`` with ``x`` the
    observation rescaled from the box to ``[0, 1]^d`` and ``c ∈ {0, …, k}^d`` for order ``k``.

    The full basis has ``(k+1)^d`` functions. ``max_coupling=j`` keeps only the ``c`` with at most
    ``j`` non-zero entries (the paper's way of keeping high-dimensional bases small), giving
    ``Σ_{i≤j} C(d, i) k^i`` functions: ``max_coupling=1`` (uncoupled) gives ``1 + d·k``, linear in ``d``.

    :param low: lower corner of the box the observations are rescaled from
    :param high: upper corner of that box
    :param order: the largest frequency ``k`` per dimension (>= 1)
    :param max_coupling: the most dimensions one basis function may depend on (``None``: all of them)
    :param bias: keep ``c = 0``, the constant function (then :attr:`has_constant` is ``True``)
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        order: int = 3,
        max_coupling: int | None = None,
        bias: bool = True,
    ) -> None:
        low, high = _finite_box(low, high, "Fourier")
        dim = low.size
        if not (isinstance(order, (int, np.integer)) and order >= 1):
            raise ValueError(f"order must be an int >= 1, got {order!r}")
        coupling = dim if max_coupling is None else max_coupling
        if not (isinstance(coupling, (int, np.integer)) and coupling >= 1):
            raise ValueError(f"max_coupling must be an int >= 1 or None, got {max_coupling!r}")
        coupling = min(int(coupling), dim)
        count = int(bias) + sum(math.comb(dim, j) * order**j for j in range(1, coupling + 1))
        _check_count(
            count, f"A Fourier basis of order {order} over {dim} dimensions (max_coupling={max_coupling})", _LINEAR_SIZE_MAPS
        )
        rows = [np.zeros(dim)] if bias else []
        for j in range(1, coupling + 1):
            for dims in itertools.combinations(range(dim), j):
                for values in itertools.product(range(1, order + 1), repeat=j):
                    row = np.zeros(dim)
                    row[list(dims)] = values
                    rows.append(row)
        #: the frequency vectors ``c``, one row per feature
        self.coefficients = np.array(rows)
        self.bias = bias
        self.has_constant = bias
        self.n_features = count
        # π c·x = s·(π c / (high - low)) - π c·(low / (high - low)): one product and one cosine per call.
        frequencies = self.coefficients * (np.pi / (high - low))
        self._frequencies = np.ascontiguousarray(frequencies.T)
        self._phases = -(frequencies @ low)

    @property
    def constant_index(self) -> int | None:  # type: ignore[override]
        """:return: the index of the constant function ``c = 0`` (the first), if kept"""
        return 0 if self.bias else None

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        angles = np.asarray(observations) @ self._frequencies
        angles += self._phases
        return np.cos(angles, angles)


class RandomFourierFeatures(FeatureMap):
    """
    Random Fourier features of a Gaussian kernel (Rahimi & Recht 2007, *Random Features for
    Large-Scale Kernel Machines*, NIPS): ``φ_i(s) = √2 cos(ω_iᵀ s + b_i)`` with ``ω_i ~ N(0, diag(σ)⁻²)``
    and ``b_i ~ U[0, 2π)``, so that ``φ(s)ᵀφ(s') / n ≈ exp(-½ Σ_d ((s_d - s'_d)/σ_d)²)``.

    The bandwidth is relative to the box, ``σ_d = bandwidth · (high_d - low_d)``, so one value suits
    dimensions of any scale. Rahimi & Recht scale by ``√(2/n)`` to approximate the kernel itself;
    here every feature has mean square one whatever ``n`` is, like the RBF features, which keeps the
    step sizes tuned for those meaningful. The frequencies and phases are saved with the model.

    :param low: lower corner of the box the bandwidth is relative to
    :param high: upper corner of that box
    :param n_features: number of features ``n``
    :param bandwidth: the kernel's width per dimension as a fraction of the box's side (0.25 is
        about the width of an RBF grid of 5 centres per dimension)
    :param rng: generator of the frequencies and phases
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        n_features: int = 100,
        bandwidth: float = 0.25,
        rng: np.random.Generator | None = None,
    ) -> None:
        low, high = _finite_box(low, high, "Random Fourier")
        if not (isinstance(n_features, (int, np.integer)) and n_features >= 1):
            raise ValueError(f"n_features must be an int >= 1, got {n_features!r}")
        _check_count(int(n_features), f"n_features={n_features}", "Use fewer features.")
        if not (np.isfinite(bandwidth) and bandwidth > 0):
            raise ValueError(f"bandwidth must be positive and finite, got {bandwidth}")
        rng = np.random.default_rng() if rng is None else rng
        self.n_features = int(n_features)
        self.bandwidth = float(bandwidth)
        sigma = self.bandwidth * (high - low)
        #: ``(obs_dim, n_features)``: column ``i`` is ``ω_i``
        self.frequencies = rng.standard_normal((low.size, self.n_features)) / sigma[:, None]
        #: ``(n_features,)``: the phases ``b_i``
        self.phases = rng.uniform(0.0, 2 * np.pi, size=self.n_features)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        features = np.asarray(observations) @ self.frequencies
        features += self.phases
        np.cos(features, features)
        features *= np.sqrt(2.0)
        return features

    def arrays(self) -> dict[str, np.ndarray]:
        return {"frequencies": self.frequencies, "phases": self.phases}


class TileCoding(FeatureMap):
    """
    Tile coding (Sutton & Barto 2018, *Reinforcement Learning: An Introduction*, 2nd ed., §9.5.4):
    ``n_tilings`` grids over the box, each offset from the last by a fraction of a tile; a feature
    is 1 when the observation lies in its tile and 0 otherwise, so each tiling has one active tile.

    Tilings are offset by the asymmetric displacement ``(1, 3, 5, …, 2d−1) / n_tilings`` of a tile
    width the book recommends (after Miller & Glanz); each tiling has ``n_tiles + 1`` tiles per
    dimension so that the shifted grid still covers the box. Observations outside the box fall in
    the edge tiles. With ``per_dimension=True`` each dimension is tiled on its own (the count is
    ``n_tilings · Σ_d (n_tiles_d + 1)``, linear in ``d``, and interactions are lost); otherwise the
    tilings are joint grids of ``n_tilings · Π_d (n_tiles_d + 1)`` tiles.

    The tiles of one tiling sum to one, so a constant is in the features' span: :attr:`has_constant`
    is ``True``. (With several tilings the features are linearly dependent among themselves as well;
    the critic's ridge term keeps its system solvable.)

    :param low: lower corner of the box the tilings cover
    :param high: upper corner of that box
    :param n_tilings: number of tilings (Sutton & Barto suggest a power of 2, at least ``4d``)
    :param n_tiles: tiles per dimension across the box (an int, or one per dimension)
    :param per_dimension: tile each dimension separately instead of jointly
    """

    has_constant = True

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        n_tilings: int = 8,
        n_tiles: int | Sequence[int] = 4,
        per_dimension: bool = False,
    ) -> None:
        low, high = _finite_box(low, high, "Tile")
        dim = low.size
        if not (isinstance(n_tilings, (int, np.integer)) and n_tilings >= 1):
            raise ValueError(f"n_tilings must be an int >= 1, got {n_tilings!r}")
        tiles = np.broadcast_to(np.asarray(n_tiles, dtype=int), (dim,)).copy()
        if np.any(tiles < 1):
            raise ValueError(f"n_tiles must be >= 1 per dimension, got {n_tiles}")
        sizes = tiles + 1
        self.n_tilings = int(n_tilings)
        self.per_dimension = bool(per_dimension)
        if self.per_dimension:
            block = int(sizes.sum())
            first_tile = np.concatenate([[0], np.cumsum(sizes)[:-1]])
            # Index of tile 0 of each (tiling, dimension): (n_tilings, dim).
            self._base = np.arange(self.n_tilings)[:, None] * block + first_tile[None, :]
        else:
            block = math.prod(int(size) for size in sizes)
            _check_count(
                self.n_tilings * block, f"{n_tilings} joint tilings of {tuple(int(t) for t in tiles)} tiles", _LINEAR_SIZE_MAPS
            )
            self._strides = np.array([math.prod(int(size) for size in sizes[d + 1 :]) for d in range(dim)], dtype=np.intp)
            self._base = np.arange(self.n_tilings) * block
        self.n_features = self.n_tilings * block
        _check_count(self.n_features, f"{n_tilings} tilings", "Use fewer tilings or tiles.")
        self._low = low
        self._tiles_per_unit = tiles / (high - low)
        self._last_tile = tiles.astype(np.float64)
        # Offset of each tiling in tile widths, in [0, 1): the displacement (2d + 1) t / n_tilings, modulo one tile.
        tiling, dimension = np.meshgrid(np.arange(self.n_tilings), np.arange(dim), indexing="ij")
        self.offsets = ((tiling * (2 * dimension + 1)) % self.n_tilings) / self.n_tilings

    def active_tiles(self, observations: np.ndarray) -> np.ndarray:
        """
        :param observations: ``(N, obs_dim)``
        :return: the indices of the active features, ``(N, n_tilings)`` (``(N, n_tilings·obs_dim)`` per dimension)
        """
        positions = (np.asarray(observations) - self._low) * self._tiles_per_unit
        tiles = np.floor(positions[:, None, :] + self.offsets)
        np.clip(tiles, 0.0, self._last_tile, out=tiles)
        tiles = tiles.astype(np.intp)
        if self.per_dimension:
            return (tiles + self._base).reshape(tiles.shape[0], tiles.shape[1] * tiles.shape[2])
        return tiles @ self._strides + self._base

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        active = self.active_tiles(observations)
        features = np.zeros((active.shape[0], self.n_features))
        features[np.arange(active.shape[0])[:, None], active] = 1.0
        return features


class PolynomialFeatures(FeatureMap):
    """
    Monomials of the observation up to a degree: for degree 2,
    ``ψ(s) = [s_i s_j for i ≤ j, s, 1]``, which represents any quadratic form ``sᵀPs + qᵀs + r``:
    the shape of a linear-quadratic regulator's value function (Bradtke, Ydstie & Barto 1994,
    *Adaptive linear quadratic control using policy iteration*). Terms come highest degree first,
    each degree's in lexicographic order of the indices, then ``s``, then the constant.

    :param obs_dim: observation dimension ``d``
    :param degree: the highest degree (the count is ``C(d + degree, degree)`` with every term)
    :param linear_terms: include the degree-1 terms ``s``
    :param bias: include the constant (then :attr:`has_constant` is ``True``)
    """

    def __init__(self, obs_dim: int, degree: int = 2, linear_terms: bool = True, bias: bool = True) -> None:
        if not (isinstance(degree, (int, np.integer)) and degree >= 1):
            raise ValueError(f"degree must be an int >= 1, got {degree!r}")
        self.obs_dim = int(obs_dim)
        self.degree = int(degree)
        self.linear_terms = bool(linear_terms)
        self.bias = bool(bias)
        self.has_constant = self.bias
        count = sum(math.comb(obs_dim + k - 1, k) for k in range(2, degree + 1)) + obs_dim * self.linear_terms + self.bias
        if count < 1:
            raise ValueError("Polynomial features with neither higher-degree nor linear terms nor bias would be empty")
        _check_count(count, f"Degree-{degree} monomials of {obs_dim} dimensions", "Lower the degree.")
        #: for each degree from ``degree`` down to 2, the index tuples of its monomials, ``(n_k, k)``
        self.monomials = [
            np.array(list(itertools.combinations_with_replacement(range(obs_dim), k)), dtype=np.intp).reshape(-1, k)
            for k in range(degree, 1, -1)
        ]
        self.n_features = int(count)

    @property
    def constant_index(self) -> int | None:  # type: ignore[override]
        """:return: the index of the constant (the last), if included"""
        return self.n_features - 1 if self.bias else None

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        observations = np.asarray(observations, dtype=np.float64)
        features = np.empty((observations.shape[0], self.n_features))
        column = 0
        for indices in self.monomials:
            block = features[:, column : column + indices.shape[0]]
            np.multiply(observations[:, indices[:, 0]], observations[:, indices[:, 1]], block)
            for k in range(2, indices.shape[1]):
                block *= observations[:, indices[:, k]]
            column += indices.shape[0]
        if self.linear_terms:
            features[:, column : column + self.obs_dim] = observations
            column += self.obs_dim
        if self.bias:
            features[:, column] = 1.0
        return features


class LinearFeatures(FeatureMap):
    """
    The observation itself plus a constant: ``φ(s) = [s, 1]``.

    :param obs_dim: observation dimension
    :param bias: append the constant feature
    """

    def __init__(self, obs_dim: int, bias: bool = True) -> None:
        self.obs_dim = int(obs_dim)
        self.bias = bias
        self.n_features = obs_dim + int(bias)

    @property
    def has_constant(self) -> bool:  # type: ignore[override]
        """:return: whether the constant feature is appended"""
        return bool(self.bias)

    @property
    def constant_index(self) -> int | None:  # type: ignore[override]
        """:return: the index of the appended constant feature (the last), if any"""
        return self.obs_dim if self.bias else None

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float64)
        if not self.bias:
            return obs.copy()
        return np.concatenate([obs, np.ones((obs.shape[0], 1))], axis=1)

    def default_baseline(self) -> FeatureMap:
        """
        A quadratic form of the observation, ``ψ(s) = [s_i s_j for i ≤ j, s, 1]`` (:class:`PolynomialFeatures`
        of degree 2), up to :data:`QUADRATIC_BASELINE_DIMS` observation dimensions; ``[s, 1]`` beyond.

        With behaviour noise independent of the state, LSTD-Q's compatible weights are the slope in the
        action of ``r + γψ(s')ᵀv`` (the noise's rows of the fixed point), so the baseline's gradient in
        ``s'`` is all the critic says about the future. With ``ψ = [s, 1]`` that gradient is the constant
        ``v``: at every state the critic asks the policy to push the next state further along ``v``, a
        direction with no maximum. On HalfCheetah-v5 NDPG so learned large actions that hold a posture and
        earn only the control cost (-182.9 after 50k steps, 5 seeds, against -0.1 untrained); with the
        quadratic baseline, 266.2, the lowest seed -9.0 (``benchmarks/held_out.py``). On InvertedPendulum-v5,
        whose value comes from termination, the linear baseline did better; pass ``value_features="policy"``
        for it (``docs/site/features.md`` has the measurements).
        """
        if self.obs_dim > QUADRATIC_BASELINE_DIMS:
            return super().default_baseline()
        return PolynomialFeatures(self.obs_dim, degree=2)


class CallableFeatures(FeatureMap):
    """
    Wraps a user function from ``(N, obs_dim)`` observations to ``(N, n_features)`` features.

    :param function: the feature function (must be picklable by cloudpickle to save the model)
    :param n_features: its output width
    :param has_constant: whether a constant is in the span of its features (see :attr:`FeatureMap.has_constant`)
    :param constant_index: the column that is a constant (negative counts from the end, as in numpy):
        as a baseline, the critic's ridge then leaves its weight unshrunk (``critic_ridge_intercept``), and
        a constant is in the span (``has_constant``). Each call checks that the column is constant.
        ``None``: no column is named, and the ridge shrinks every weight
    """

    def __init__(
        self,
        function: Callable[[np.ndarray], np.ndarray],
        n_features: int,
        has_constant: bool = False,
        constant_index: int | None = None,
    ) -> None:
        if n_features < 1:
            raise ValueError(f"n_features must be >= 1, got {n_features}")
        if constant_index is not None and not (
            isinstance(constant_index, (int, np.integer)) and -n_features <= constant_index < n_features
        ):
            raise ValueError(
                f"constant_index must name one of the {n_features} feature columns (an integer in "
                f"[{-n_features}, {n_features})), got {constant_index!r}"
            )
        self.function = function
        self.n_features = int(n_features)
        self.constant_index = None if constant_index is None else int(constant_index) % self.n_features
        self.has_constant = bool(has_constant) or self.constant_index is not None

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        features = np.asarray(self.function(np.asarray(observations, dtype=np.float64)), dtype=np.float64)
        if features.shape != (len(observations), self.n_features):
            raise ValueError(
                f"The feature function returned shape {features.shape}, expected {(len(observations), self.n_features)}"
            )
        if self.constant_index is not None and len(features):
            column = features[:, self.constant_index]
            if not np.all(column == column[0]):
                raise ValueError(
                    f"The feature function's column {self.constant_index} (constant_index) is not constant: it ranges "
                    f"over [{column.min()}, {column.max()}]. Name the constant column, or pass constant_index=None."
                )
        return features


class WithBias(FeatureMap):
    """
    Appends a constant feature to another map (the default baseline ψ(s) = [φ(s), 1]).

    :param base: the map to extend
    """

    has_constant = True

    def __init__(self, base: FeatureMap) -> None:
        self.base = base
        self.n_features = base.n_features + 1

    @property
    def constant_index(self) -> int:  # type: ignore[override]
        """:return: the index of the appended constant feature, the last"""
        return self.n_features - 1

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        features = self.base(observations)
        return np.concatenate([features, np.ones((features.shape[0], 1))], axis=1)

    def arrays(self) -> dict[str, np.ndarray]:
        return self.base.arrays()


# ------------------------------------------------------------------------------------------------
# Fixed transforms of the observation, applied before a map
# ------------------------------------------------------------------------------------------------
class ObservationNormalizer:
    """
    A fixed map of the observation box onto ``[-1, 1]^d``: a dimension with finite bounds is mapped
    affinely, ``z = 2 (s - low) / (high - low) - 1``; a dimension without them is squashed,
    ``z = tanh(s / obs_scale)`` (near-linear for ``|s|`` below the scale, saturating beyond ~3 scales).

    The map is fixed on purpose: no running mean or variance. The LSTD-Q critic carries its
    statistics ``A``, ``b`` across trials (forgetting factor ``κ``), and those sums are only
    meaningful if every term was formed with the same features; a running normaliser would change
    the features under them (and make a saved model's features depend on its training history).

    Observations outside finite bounds map outside ``[-1, 1]`` (the map is affine, not clipped).

    :param low: lower bounds per dimension (``-inf`` where there is none)
    :param high: upper bounds per dimension (``inf`` where there is none)
    :param obs_scale: the typical magnitude of the dimensions without finite bounds (a float, or one
        per dimension: entries of bounded dimensions are not used); needed when there is such a dimension
    :param passthrough: dimensions left unchanged (angles, which a periodic map handles itself)
    """

    def __init__(
        self,
        low: np.ndarray,
        high: np.ndarray,
        obs_scale: float | Sequence[float] | None = None,
        passthrough: Sequence[int] = (),
    ) -> None:
        low = np.asarray(low, dtype=np.float64).reshape(-1)
        high = np.asarray(high, dtype=np.float64).reshape(-1)
        dim = low.size
        kept = np.zeros(dim, dtype=bool)
        kept[list(passthrough)] = True
        bounded = np.isfinite(low) & np.isfinite(high) & ~kept
        squashed = ~bounded & ~kept
        if np.any(high[bounded] <= low[bounded]):
            raise ValueError(f"normalize: every high must exceed low, got low={low}, high={high}")
        if obs_scale is None:
            if np.any(squashed):
                raise ValueError(
                    f"normalize: observation dims {np.flatnonzero(squashed).tolist()} have no finite bounds. Pass "
                    "their typical magnitude, features_kwargs=dict(normalize=True, obs_scale=...) (a float or one "
                    "per dim; they are squashed by tanh(s / obs_scale)), or their bounds with low=/high= "
                    "(None for a dim without)."
                )
            scale = np.ones(dim)
        else:
            if not np.any(squashed):
                raise ValueError(
                    "normalize: obs_scale is only used for dims without finite bounds, and every dim has them "
                    "(drop obs_scale, or pass low=/high= with None for the dims to squash)"
                )
            scale = np.broadcast_to(np.asarray(obs_scale, dtype=np.float64), (dim,)).copy()
            if not (np.all(np.isfinite(scale[squashed])) and np.all(scale[squashed] > 0)):
                raise ValueError(f"normalize: obs_scale must be positive and finite, got {obs_scale}")
        # Infinite bounds are replaced before the arithmetic (inf - inf would be NaN).
        finite_low, finite_high = np.where(bounded, low, -1.0), np.where(bounded, high, 1.0)
        width = finite_high - finite_low
        self.multiplier = np.where(bounded, 2.0 / width, np.where(squashed, 1.0 / np.where(squashed, scale, 1.0), 1.0))
        self.offset = np.where(bounded, -(finite_high + finite_low) / width, 0.0)
        self.squashed = np.flatnonzero(squashed)
        self._squash_all = bool(np.all(squashed))
        #: the box of the normalised observations (passed-through dimensions keep their bounds)
        self.output_low = np.where(kept, low, -1.0)
        self.output_high = np.where(kept, high, 1.0)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        normalized = np.asarray(observations) * self.multiplier
        normalized += self.offset
        if self._squash_all:
            np.tanh(normalized, normalized)
        elif self.squashed.size:
            normalized[:, self.squashed] = np.tanh(normalized[:, self.squashed])
        return normalized


class AnglePairs:
    """
    Replaces each pair of observation dimensions ``(cos θ, sin θ)`` by the angle ``θ = atan2(sin θ, cos θ)``
    in ``[-π, π]``. The outputs follow the observation's order, each pair's angle at the place of the
    first of its two dimensions: for Pendulum-v1's ``(cos θ, sin θ, θ̇)`` and the pair ``(0, 1)``, ``(θ, θ̇)``.

    :param obs_dim: observation dimension
    :param angle_pairs: ``(cos index, sin index)`` pairs; no dimension may appear twice
    """

    def __init__(self, obs_dim: int, angle_pairs: Sequence[Sequence[int]]) -> None:
        pairs = [tuple(pair) for pair in angle_pairs]
        used = [d for pair in pairs for d in pair]
        if any(len(pair) != 2 for pair in pairs) or not all(
            isinstance(d, (int, np.integer)) and 0 <= d < obs_dim for d in used
        ):
            raise ValueError(f"angle_pairs must be (cos index, sin index) pairs of dims in [0, {obs_dim}), got {angle_pairs}")
        if len(set(used)) != len(used):
            raise ValueError(f"angle_pairs: each dim may appear in one pair only, got {angle_pairs}")
        first = {min(pair): pair for pair in pairs}
        #: for each output dimension, the observation dim it copies or the ``(cos, sin)`` pair it is the angle of
        self.sources: list[int | tuple[int, int]] = [first.get(d, d) for d in range(obs_dim) if d in first or d not in used]
        self.output_dim = len(self.sources)
        # The outputs as runs of basic slices: ("angle", output, cos, sin) or ("copy", output, input, length).
        self._segments: list[tuple[str, int, int, int]] = []
        for k, source in enumerate(self.sources):
            if isinstance(source, tuple):
                self._segments.append(("angle", k, source[0], source[1]))
            elif (
                self._segments and self._segments[-1][0] == "copy" and self._segments[-1][2] + self._segments[-1][3] == source
            ):
                kind, output, start, length = self._segments[-1]
                self._segments[-1] = (kind, output, start, length + 1)
            else:
                self._segments.append(("copy", k, source, 1))

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        observations = np.asarray(observations)
        transformed = np.empty((observations.shape[0], self.output_dim))
        for kind, output, index, other in self._segments:
            if kind == "angle":  # index, other: the cos and sin dims
                sin, cos = observations[:, other : other + 1], observations[:, index : index + 1]
                np.arctan2(sin, cos, transformed[:, output : output + 1], dtype=np.float64)
            else:  # index, other: the first dim copied and the run's length
                transformed[:, output : output + other] = observations[:, index : index + other]
        return transformed


class TransformedFeatures(FeatureMap):
    """
    A map applied to a fixed transform of the observation: ``φ(s) = base(transform(s))``
    (e.g. :class:`ObservationNormalizer` or :class:`AnglePairs` before RBFs).

    :param transform: the fixed transform, ``(N, obs_dim) -> (N, d)``
    :param base: the map on its output
    """

    def __init__(self, transform: Callable[[np.ndarray], np.ndarray], base: FeatureMap) -> None:
        self.transform = transform
        self.base = base
        self.n_features = base.n_features

    @property
    def has_constant(self) -> bool:  # type: ignore[override]
        """:return: the base map's :attr:`FeatureMap.has_constant`"""
        return self.base.has_constant

    @property
    def constant_index(self) -> int | None:  # type: ignore[override]
        """:return: the base map's :attr:`FeatureMap.constant_index`"""
        return self.base.constant_index

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        return self.base(self.transform(observations))

    def arrays(self) -> dict[str, np.ndarray]:
        return self.base.arrays()

    def default_baseline(self) -> FeatureMap:
        """:return: the base map's default baseline, on the same transform of the observation"""
        baseline = self.base.default_baseline()
        if baseline is self.base:
            return self
        if isinstance(baseline, WithBias) and baseline.base is self.base:
            return WithBias(self)
        return TransformedFeatures(self.transform, baseline)


# ------------------------------------------------------------------------------------------------
# The registry
# ------------------------------------------------------------------------------------------------
#: A factory ``(observation_space, rng, **kwargs) -> FeatureMap``: a function, or a class with that constructor.
FeatureMapFactory = Callable[..., FeatureMap]
_Factory = TypeVar("_Factory", bound=Callable[..., FeatureMap])

#: Feature maps by name: what ``features="..."`` and ``value_features="..."`` of the policy look up.
FEATURE_MAPS: dict[str, FeatureMapFactory] = {}


def register_feature_map(name: str) -> Callable[[_Factory], _Factory]:
    """
    A decorator that registers a feature map factory under a name::

        @register_feature_map("my_map")
        def my_map(observation_space, rng=None, *, n_features=10):
            ...

    The factory is called as ``factory(observation_space, rng, **features_kwargs)``; ``rng`` is the
    policy's seeded generator, from which random maps must draw. A class whose constructor has that
    signature can be decorated directly. Keyword arguments the factory does not name are rejected
    with the list of those it does (unless it takes ``**kwargs``).

    :param name: the name ``features=`` will take; must not be registered yet
    :return: the decorator, which returns the factory unchanged
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"A feature map name must be a non-empty string, got {name!r}")

    def decorator(factory: _Factory) -> _Factory:
        if name in FEATURE_MAPS:
            raise ValueError(f"A feature map named {name!r} is already registered ({FEATURE_MAPS[name]!r})")
        if not callable(factory):
            raise TypeError(f"A feature map factory must be callable, got {factory!r}")
        FEATURE_MAPS[name] = factory
        return factory

    return decorator


def _bounds(observation_space: spaces.Box, low: Any, high: Any) -> tuple[np.ndarray, np.ndarray]:
    """
    :return: float64 ``low``/``high`` of the observation's length: the given ones (``None`` entries
        meaning no bound) or the space's
    """
    obs_dim = int(np.prod(observation_space.shape))

    def convert(values: Any, default: np.ndarray, infinity: float, name: str) -> np.ndarray:
        if values is None:
            return np.asarray(default, dtype=np.float64).reshape(-1)
        if np.ndim(values) == 0:
            values = [values] * obs_dim
        array = np.array(
            [infinity if v is None else v for v in np.asarray(values, dtype=object).reshape(-1)], dtype=np.float64
        )
        if array.size != obs_dim:
            raise ValueError(f"{name} has {array.size} entries, but the observation has {obs_dim} dims")
        return array

    return convert(low, observation_space.low, -np.inf, "low"), convert(high, observation_space.high, np.inf, "high")


def _finite_box(low: Any, high: Any, map_name: str) -> tuple[np.ndarray, np.ndarray]:
    low = np.asarray(low, dtype=np.float64).reshape(-1)
    high = np.asarray(high, dtype=np.float64).reshape(-1)
    if low.shape != high.shape:
        raise ValueError(f"{map_name} bounds: low {low.shape} and high {high.shape} must have the same shape")
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise ValueError(f"{map_name} features need a finite box, got low={low}, high={high}")
    if np.any(high <= low):
        raise ValueError(f"{map_name} bounds: every high must exceed low, got low={low}, high={high}")
    return low, high


def _unbounded_error(map_name: str, observation_space: spaces.Space, dims: Sequence[int]) -> ValueError:
    return ValueError(
        f"{map_name!r} features need a bounded observation space, but {observation_space} is unbounded "
        f"(dims {list(dims)}). Pass the box to cover with features_kwargs=dict(low=..., high=...), "
        "or normalise with features_kwargs=dict(normalize=True, obs_scale=...) (tanh squashes the dims "
        "without bounds onto [-1, 1]), wrap the env so its observations are bounded "
        "(e.g. gymnasium's ClipObservation), or use features='linear'."
    )


def _box(map_name: str, observation_space: spaces.Box, low: Any, high: Any) -> tuple[np.ndarray, np.ndarray]:
    """:return: the finite box a map covers: ``low``/``high`` if given, else the space's (or a clear error)"""
    low, high = _bounds(observation_space, low, high)
    unbounded = np.flatnonzero(~(np.isfinite(low) & np.isfinite(high)))
    if unbounded.size:
        raise _unbounded_error(map_name, observation_space, unbounded.tolist())
    return low, high


def _periodic_input(
    map_name: str,
    observation_space: spaces.Box,
    low: Any,
    high: Any,
    periodic: Mapping[int, float] | None,
    angles: Sequence[int] | None,
    angle_pairs: Sequence[Sequence[int]] | None,
) -> tuple[AnglePairs | None, np.ndarray, np.ndarray, dict[int, float]]:
    """
    Resolve the periodic options of the RBF maps (all in observation dims).

    :return: the angle-pair transform (or ``None``), the box in the transformed coordinates and the
        periods there. A periodic dimension without finite ``low`` covers ``[-P/2, P/2)``.
    """
    obs_dim = int(np.prod(observation_space.shape))
    low, high = _bounds(observation_space, low, high)
    periods: dict[int, float] = {}
    for index, period in dict(periodic or {}).items():
        periods[index] = period
    for index in angles or ():
        if index in periods and periods[index] != 2 * np.pi:
            raise ValueError(f"Dim {index} is in angles (period 2π) and in periodic with period {periods[index]}")
        periods[index] = 2 * np.pi
    for index, period in periods.items():
        if not (isinstance(index, (int, np.integer)) and 0 <= index < obs_dim):
            raise ValueError(f"periodic/angles: {index!r} is not a dim of the {obs_dim}-dimensional observation")
        if not (np.isfinite(period) and period > 0):
            raise ValueError(f"periodic: the period of dim {index} must be positive and finite, got {period}")
    transform = AnglePairs(obs_dim, angle_pairs) if angle_pairs else None
    sources: list[int | tuple[int, int]] = transform.sources if transform is not None else list(range(obs_dim))
    in_pairs = {d for source in sources if isinstance(source, tuple) for d in source}
    if in_pairs & set(periods):
        raise ValueError(f"Dims {sorted(in_pairs & set(periods))} are in angle_pairs and in periodic/angles: choose one")
    box_low, box_high, box_periods, unbounded = [], [], {}, []
    for k, source in enumerate(sources):
        if isinstance(source, tuple):
            box_low.append(-np.pi)
            box_high.append(np.pi)
            box_periods[k] = 2 * np.pi
        elif source in periods:
            period = periods[source]
            start = low[source] if np.isfinite(low[source]) else -period / 2
            box_low.append(start)
            box_high.append(start + period)
            box_periods[k] = period
        else:
            if not (np.isfinite(low[source]) and np.isfinite(high[source])):
                unbounded.append(source)
            box_low.append(low[source])
            box_high.append(high[source])
    if unbounded:
        raise _unbounded_error(map_name, observation_space, unbounded)
    return transform, np.array(box_low), np.array(box_high), box_periods


@register_feature_map("rbf")
def rbf_features(
    observation_space: spaces.Box,
    rng: np.random.Generator | None = None,
    *,
    low: Any = None,
    high: Any = None,
    n_centres: int | Sequence[int] | None = None,
    placement: str = "grid",
    width_scale: float = 1.0,
    cutoff: float = 1e-80,
    periodic: Mapping[int, float] | None = None,
    angles: Sequence[int] | None = None,
    angle_pairs: Sequence[Sequence[int]] | None = None,
) -> FeatureMap:
    """
    Gaussian RBFs (:class:`RBFFeatures`, Islam 2015, eq. 3.2-3.3) on the observation box, with angles.

    :param observation_space: the centres cover its bounds unless ``low``/``high`` are given
    :param rng: generator for random placement
    :param low: lower bounds, one per observation dim (default: the space's; a ``None`` entry means
        no bound). Not used for the dims of ``angle_pairs``; for a periodic dim, the start of its period.
    :param high: upper bounds, one per observation dim (not used for periodic dims)
    :param n_centres: per resulting dim (after ``angle_pairs``); default :func:`default_rbf_centres`
    :param placement: ``"grid"`` or ``"random"``
    :param width_scale: widths in grid spacings
    :param cutoff: see :class:`RBFFeatures`
    :param periodic: ``{observation dim: period}``, e.g. ``{0: 6.283185307179586}``: wrapped distance
    :param angles: observation dims that are angles (``periodic`` with period ``2π``)
    :param angle_pairs: ``(cos index, sin index)`` pairs of observation dims, each replaced by its
        angle ``θ = atan2(sin, cos)`` with wrapped distance (:class:`AnglePairs`)
    """
    if not (periodic or angles or angle_pairs):
        low, high = _bounds(observation_space, low, high)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise _unbounded_error("rbf", observation_space, np.flatnonzero(~(np.isfinite(low) & np.isfinite(high))).tolist())
        if n_centres is None:
            n_centres = default_rbf_centres(int(np.prod(observation_space.shape)))
        return RBFFeatures(
            low, high, n_centres=n_centres, placement=placement, width_scale=width_scale, rng=rng, cutoff=cutoff
        )
    transform, box_low, box_high, periods = _periodic_input("rbf", observation_space, low, high, periodic, angles, angle_pairs)
    if n_centres is None:
        n_centres = default_rbf_centres(box_low.size)
    rbf = RBFFeatures(
        box_low,
        box_high,
        n_centres=n_centres,
        placement=placement,
        width_scale=width_scale,
        rng=rng,
        cutoff=cutoff,
        periodic=periods,
    )
    return rbf if transform is None else TransformedFeatures(transform, rbf)


@register_feature_map("additive_rbf")
def additive_rbf_features(
    observation_space: spaces.Box,
    rng: np.random.Generator | None = None,
    *,
    low: Any = None,
    high: Any = None,
    n_centres: int | Sequence[int] = 10,
    width_scale: float = 1.0,
    cutoff: float = 1e-80,
    periodic: Mapping[int, float] | None = None,
    angles: Sequence[int] | None = None,
    angle_pairs: Sequence[Sequence[int]] | None = None,
) -> FeatureMap:
    """
    One-dimensional RBFs per dim, concatenated (:class:`AdditiveRBFFeatures`); the options are those of ``"rbf"``.

    :param observation_space: the centres cover its bounds unless ``low``/``high`` are given
    :param rng: unused (the centres are a grid)
    :param low: lower bounds, one per observation dim (default: the space's; a ``None`` entry means no bound)
    :param high: upper bounds, one per observation dim
    :param n_centres: centres per resulting dim, after ``angle_pairs`` (an int or a list)
    :param width_scale: widths in spacings of the centres on each axis
    :param cutoff: see :class:`RBFFeatures`
    :param periodic: ``{observation dim: period}``: wrapped distance
    :param angles: observation dims that are angles (period ``2π``)
    :param angle_pairs: ``(cos index, sin index)`` pairs, each replaced by its angle (:class:`AnglePairs`)
    """
    transform, box_low, box_high, periods = _periodic_input(
        "additive_rbf", observation_space, low, high, periodic, angles, angle_pairs
    )
    additive = AdditiveRBFFeatures(
        box_low, box_high, n_centres=n_centres, width_scale=width_scale, cutoff=cutoff, periodic=periods
    )
    return additive if transform is None else TransformedFeatures(transform, additive)


@register_feature_map("fourier")
def fourier_features(
    observation_space: spaces.Box,
    rng: np.random.Generator | None = None,
    *,
    low: Any = None,
    high: Any = None,
    order: int = 3,
    max_coupling: int | None = None,
    bias: bool = True,
) -> FeatureMap:
    """
    The Fourier basis (:class:`FourierFeatures`, Konidaris, Osentoski & Thomas 2011) over the box.

    :param observation_space: rescaled from its bounds unless ``low``/``high`` are given
    :param rng: unused (the basis is deterministic)
    :param low: lower bounds, one per observation dim (default: the space's; a ``None`` entry means no bound)
    :param high: upper bounds, one per observation dim
    :param order: the largest frequency ``k`` per dim
    :param max_coupling: the most dims one basis function depends on (``1``: ``1 + d·k`` functions; ``None``: all)
    :param bias: keep the constant function ``c = 0``
    """
    low, high = _box("fourier", observation_space, low, high)
    return FourierFeatures(low, high, order=order, max_coupling=max_coupling, bias=bias)


@register_feature_map("random_fourier")
def random_fourier_features(
    observation_space: spaces.Box,
    rng: np.random.Generator | None = None,
    *,
    low: Any = None,
    high: Any = None,
    n_features: int = 100,
    bandwidth: float = 0.25,
) -> FeatureMap:
    """
    Random Fourier features (:class:`RandomFourierFeatures`, Rahimi & Recht 2007), bandwidth relative to the box.

    :param observation_space: its bounds set the bandwidth unless ``low``/``high`` are given
    :param rng: generator of the frequencies and phases (the policy's seeded one)
    :param low: lower bounds, one per observation dim (default: the space's; a ``None`` entry means no bound)
    :param high: upper bounds, one per observation dim
    :param n_features: number of features
    :param bandwidth: the kernel's width per dim as a fraction of the box's side
    """
    low, high = _box("random_fourier", observation_space, low, high)
    return RandomFourierFeatures(low, high, n_features=n_features, bandwidth=bandwidth, rng=rng)


@register_feature_map("tile")
def tile_coding(
    observation_space: spaces.Box,
    rng: np.random.Generator | None = None,
    *,
    low: Any = None,
    high: Any = None,
    n_tilings: int = 8,
    n_tiles: int | Sequence[int] = 4,
    per_dimension: bool = False,
) -> FeatureMap:
    """
    Tile coding (:class:`TileCoding`, Sutton & Barto 2018, §9.5.4) over the box.

    :param observation_space: the tilings cover its bounds unless ``low``/``high`` are given
    :param rng: unused (the offsets are deterministic)
    :param low: lower bounds, one per observation dim (default: the space's; a ``None`` entry means no bound)
    :param high: upper bounds, one per observation dim
    :param n_tilings: number of tilings
    :param n_tiles: tiles per dim across the box (an int or a list)
    :param per_dimension: tile each dim on its own (count linear in the dimension)
    """
    low, high = _box("tile", observation_space, low, high)
    return TileCoding(low, high, n_tilings=n_tilings, n_tiles=n_tiles, per_dimension=per_dimension)


@register_feature_map("quadratic")
def quadratic_features(
    observation_space: spaces.Box,
    rng: np.random.Generator | None = None,
    *,
    linear_terms: bool = True,
    bias: bool = True,
) -> FeatureMap:
    """
    ``[s_i s_j for i ≤ j, s, 1]`` (:class:`PolynomialFeatures` of degree 2): an LQR value's shape.

    :param observation_space: a flat Box (needs no bounds)
    :param rng: unused
    :param linear_terms: include ``s``
    :param bias: include the constant
    """
    return PolynomialFeatures(int(np.prod(observation_space.shape)), degree=2, linear_terms=linear_terms, bias=bias)


@register_feature_map("polynomial")
def polynomial_features(
    observation_space: spaces.Box,
    rng: np.random.Generator | None = None,
    *,
    degree: int = 3,
    linear_terms: bool = True,
    bias: bool = True,
) -> FeatureMap:
    """
    All monomials up to ``degree`` (:class:`PolynomialFeatures`).

    :param observation_space: a flat Box (needs no bounds)
    :param rng: unused
    :param degree: the highest degree
    :param linear_terms: include ``s``
    :param bias: include the constant
    """
    return PolynomialFeatures(int(np.prod(observation_space.shape)), degree=degree, linear_terms=linear_terms, bias=bias)


@register_feature_map("linear")
def linear_features(observation_space: spaces.Box, rng: np.random.Generator | None = None, *, bias: bool = True) -> FeatureMap:
    """
    ``[s, 1]`` (:class:`LinearFeatures`).

    :param observation_space: a flat Box (needs no bounds)
    :param rng: unused
    :param bias: append the constant feature
    """
    return LinearFeatures(int(np.prod(observation_space.shape)), bias=bias)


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


def _check_factory_kwargs(name: str, factory: FeatureMapFactory, kwargs: dict[str, Any]) -> None:
    """Reject keyword arguments a registered factory does not take, listing those it does."""
    try:
        parameters = list(inspect.signature(factory).parameters.values())
    except (TypeError, ValueError):  # a builtin or C callable: let the call report
        return
    if any(parameter.kind is inspect.Parameter.VAR_KEYWORD for parameter in parameters):
        return
    accepted = [
        p.name for p in parameters[2:] if p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    ]
    unknown = sorted(set(kwargs) - set(accepted))
    if unknown:
        hint = " (obs_scale goes with normalize=True)" if "obs_scale" in unknown else ""
        raise ValueError(
            f"Unknown keyword arguments {unknown} for feature map {name!r}{hint}; it takes {accepted} "
            "and normalize=True with low, high, obs_scale"
        )


def _periodic_dims(kwargs: Mapping[str, Any]) -> list[int]:
    """:return: the observation dims a map treats as angles (left out of the normalisation)"""
    dims = [int(d) for d in dict(kwargs.get("periodic") or {})]
    dims += [int(d) for d in kwargs.get("angles") or ()]
    dims += [int(d) for pair in kwargs.get("angle_pairs") or () for d in pair]
    return dims


def make_feature_map(
    spec: Any,
    observation_space: spaces.Space,
    rng: np.random.Generator | None = None,
    **kwargs: Any,
) -> FeatureMap:
    """
    Build a feature map from a name, an instance or a callable.

    With ``normalize=True`` the map is built on the observations normalised by a fixed
    :class:`ObservationNormalizer` (``low``, ``high`` and ``obs_scale`` are then its arguments, and
    the map sees the box ``[-1, 1]^d``); the dims named in ``periodic``, ``angles`` or
    ``angle_pairs`` pass through unchanged.

    :param spec: a name in :data:`FEATURE_MAPS` (``"rbf"``, ``"linear"``, ``"fourier"``,
        ``"random_fourier"``, ``"tile"``, ``"additive_rbf"``, ``"quadratic"``, ``"polynomial"``, or
        one added with :func:`register_feature_map`), a :class:`FeatureMap` (returned as is), or a
        callable (then pass ``n_features`` in ``kwargs``)
    :param observation_space: a flat ``Box``; maps that need a box cover its bounds unless
        ``low``/``high`` are given in ``kwargs``
    :param rng: generator for random maps (random centres, random Fourier features)
    :param kwargs: keyword arguments of the feature map's factory
    :return: the feature map
    """
    check_observation_space(observation_space)
    if isinstance(spec, FeatureMap):
        return spec
    kwargs = dict(kwargs)
    if kwargs.pop("normalize", False):
        low, high = _bounds(observation_space, kwargs.pop("low", None), kwargs.pop("high", None))
        normalizer = ObservationNormalizer(low, high, kwargs.pop("obs_scale", None), passthrough=_periodic_dims(kwargs))
        normalized_space = spaces.Box(normalizer.output_low, normalizer.output_high, dtype=np.float64)
        return TransformedFeatures(normalizer, make_feature_map(spec, normalized_space, rng, **kwargs))
    if isinstance(spec, str):
        if spec not in FEATURE_MAPS:
            raise ValueError(
                f"Unknown feature map {spec!r}: use one of {sorted(FEATURE_MAPS)} (register more with "
                "register_feature_map), a FeatureMap instance or a callable"
            )
        factory = FEATURE_MAPS[spec]
        _check_factory_kwargs(spec, factory, kwargs)
        return factory(observation_space, rng, **kwargs)
    if callable(spec):
        if "n_features" not in kwargs:
            raise ValueError("A callable feature map needs its output width: pass features_kwargs=dict(n_features=...)")
        return CallableFeatures(spec, **kwargs)
    raise ValueError(f"Unknown feature map {spec!r}: use one of {sorted(FEATURE_MAPS)}, a FeatureMap instance or a callable")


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
