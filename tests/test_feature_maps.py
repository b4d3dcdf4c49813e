"""
The feature-map registry and the maps for real observation spaces: periodic RBFs, the Fourier basis
(Konidaris, Osentoski & Thomas 2011), random Fourier features (Rahimi & Recht 2007), tile coding
(Sutton & Barto 2018, §9.5.4), additive RBFs, polynomial baselines and the fixed normalisation.
"""

from __future__ import annotations

import re
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from sb3_dpg import NDPG
from sb3_dpg.common.features import (
    FEATURE_MAPS,
    MAX_FEATURES,
    AdditiveRBFFeatures,
    AnglePairs,
    FeatureMap,
    FourierFeatures,
    ObservationNormalizer,
    PolynomialFeatures,
    RandomFourierFeatures,
    RBFFeatures,
    TileCoding,
    TransformedFeatures,
    make_feature_map,
    register_feature_map,
)
from sb3_dpg.experiments.zoo import hyperparams_to_config

#: Pendulum-v1's observation space: (cos θ, sin θ, θ̇).
PENDULUM = spaces.Box(np.array([-1.0, -1.0, -8.0], np.float32), np.array([1.0, 1.0, 8.0], np.float32), dtype=np.float32)
#: An unbounded 17-dimensional space (HalfCheetah's size).
UNBOUNDED_17 = spaces.Box(-np.inf, np.inf, shape=(17,), dtype=np.float64)
UNBOUNDED_3 = spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float32)
BOX_17 = spaces.Box(-2.0, 2.0, shape=(17,), dtype=np.float64)


def pendulum_observations(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """:return: angles θ and the matching observations (cos θ, sin θ, θ̇)"""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-np.pi, np.pi, n)
    return theta, np.stack([np.cos(theta), np.sin(theta), rng.uniform(-8.0, 8.0, n)], axis=1)


# --------------------------------------------------------------------------------------------
# The registry
# --------------------------------------------------------------------------------------------
def test_registry_names() -> None:
    expected = {"rbf", "linear", "fourier", "random_fourier", "tile", "additive_rbf", "quadratic", "polynomial"}
    assert expected <= set(FEATURE_MAPS)


def test_register_feature_map_adds_a_name_and_rejects_duplicates() -> None:
    @register_feature_map("test_squares")
    def squares(observation_space: spaces.Box, rng: np.random.Generator | None = None, *, scale: float = 1.0) -> FeatureMap:
        from sb3_dpg.common.features import CallableFeatures

        return CallableFeatures(lambda s: scale * s**2, n_features=int(observation_space.shape[0]))

    try:
        feature_map = make_feature_map("test_squares", PENDULUM, scale=2.0)
        np.testing.assert_array_equal(feature_map(np.array([[1.0, 2.0, 3.0]])), [[2.0, 8.0, 18.0]])
        with pytest.raises(ValueError, match="already registered"):
            register_feature_map("test_squares")(squares)
        with pytest.raises(ValueError, match=re.escape("Unknown keyword arguments ['width'] for feature map 'test_squares'")):
            make_feature_map("test_squares", PENDULUM, width=1.0)
    finally:
        del FEATURE_MAPS["test_squares"]
    with pytest.raises(ValueError, match="non-empty string"):
        register_feature_map("")


def test_unknown_kwargs_list_the_accepted_ones() -> None:
    with pytest.raises(ValueError, match=r"Unknown keyword arguments \['n_centers'\] for feature map 'rbf'.*'n_centres'"):
        make_feature_map("rbf", PENDULUM, n_centers=5)
    with pytest.raises(ValueError, match="obs_scale goes with normalize=True"):
        make_feature_map("fourier", PENDULUM, obs_scale=1.0)


# --------------------------------------------------------------------------------------------
# Shapes and counts
# --------------------------------------------------------------------------------------------
MAP_CASES: list[tuple[str, dict[str, Any], spaces.Box, int]] = [
    ("rbf", dict(angle_pairs=[(0, 1)], n_centres=[11, 11]), PENDULUM, 121),
    ("rbf", dict(angles=[0], n_centres=[6, 4, 3]), PENDULUM, 72),
    ("additive_rbf", dict(angle_pairs=[(0, 1)], n_centres=[11, 7]), PENDULUM, 18),
    ("additive_rbf", dict(n_centres=5), BOX_17, 85),
    ("fourier", dict(order=3), PENDULUM, 64),  # (k + 1)^d
    ("fourier", dict(order=3, max_coupling=1), BOX_17, 1 + 17 * 3),  # uncoupled: 1 + d k
    ("fourier", dict(order=2, max_coupling=2, bias=False), PENDULUM, 3 * 2 + 3 * 4),  # C(3,1) k + C(3,2) k²
    ("random_fourier", dict(n_features=40), BOX_17, 40),
    ("tile", dict(n_tilings=4, n_tiles=3), PENDULUM, 4 * 4**3),
    ("tile", dict(n_tilings=8, n_tiles=4, per_dimension=True), BOX_17, 8 * 17 * 5),
    ("quadratic", {}, BOX_17, 17 * 18 // 2 + 17 + 1),
    ("quadratic", dict(linear_terms=False), PENDULUM, 6 + 1),
    ("polynomial", dict(degree=3), PENDULUM, 20),  # C(3 + 3, 3)
    ("fourier", dict(normalize=True, obs_scale=2.0, order=2, max_coupling=1), UNBOUNDED_17, 1 + 17 * 2),
]


@pytest.mark.parametrize(("name", "kwargs", "space", "n_features"), MAP_CASES)
def test_shapes_and_counts(name: str, kwargs: dict[str, Any], space: spaces.Box, n_features: int) -> None:
    feature_map = make_feature_map(name, space, np.random.default_rng(0), **kwargs)
    assert feature_map.n_features == n_features
    rng = np.random.default_rng(1)
    low, high = np.maximum(space.low, -3.0), np.minimum(space.high, 3.0)
    for n in (0, 1, 7):
        observations = rng.uniform(low, high, size=(n, space.shape[0])).astype(np.float32)
        features = feature_map(observations)
        assert features.shape == (n, n_features)
        assert features.dtype == np.float64
        assert np.all(np.isfinite(features))


def test_grids_that_explode_with_dimension_fail_clearly() -> None:
    with pytest.raises(ValueError, match=rf"MAX_FEATURES = {MAX_FEATURES}.*additive_rbf"):
        make_feature_map("rbf", BOX_17)  # 3^17 centres
    with pytest.raises(ValueError, match="max_coupling=1"):
        make_feature_map("fourier", BOX_17)  # 4^17 functions
    with pytest.raises(ValueError, match="per_dimension=True"):
        make_feature_map("tile", BOX_17)


# --------------------------------------------------------------------------------------------
# Periodic RBFs
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["rbf", "additive_rbf"])
def test_angles_are_periodic(name: str) -> None:
    space = spaces.Box(np.array([-np.pi, -8.0]), np.array([np.pi, 8.0]), dtype=np.float64)
    feature_map = make_feature_map(name, space, angles=[0], n_centres=[8, 5])
    rng = np.random.default_rng(2)
    observations = np.stack([rng.uniform(-np.pi, np.pi, 50), rng.uniform(-8.0, 8.0, 50)], axis=1)
    features = feature_map(observations)
    for turns in (-1, 1, 3):
        shifted = observations + np.array([2 * np.pi * turns, 0.0])
        np.testing.assert_allclose(feature_map(shifted), features, rtol=1e-9, atol=1e-12)
    # The same as a period given explicitly.
    explicit = make_feature_map(name, space, periodic={0: 2 * np.pi}, n_centres=[8, 5])
    np.testing.assert_array_equal(explicit(observations), features)


def test_periodic_grid_places_centres_once_round_the_circle() -> None:
    rbf = RBFFeatures(low=[-np.pi], high=[np.pi], n_centres=8, periodic={0: 2 * np.pi})
    np.testing.assert_allclose(rbf.centres[:, 0], -np.pi + 2 * np.pi * np.arange(8) / 8)  # no centre at +π
    np.testing.assert_allclose(rbf.widths, [2 * np.pi / 8])
    # The wrapped distance: π - 0.1 is 0.1 from the centre at -π.
    features = rbf(np.array([[np.pi - 0.1]]))
    np.testing.assert_allclose(features[0, 0], np.exp(-0.5 * (0.1 / rbf.widths[0]) ** 2), rtol=1e-12)
    # A periodic dimension without finite bounds covers [-P/2, P/2).
    unbounded = make_feature_map("rbf", spaces.Box(-np.inf, np.inf, shape=(1,)), angles=[0], n_centres=4)
    np.testing.assert_allclose(unbounded.centres[:, 0], [-np.pi, -np.pi / 2, 0.0, np.pi / 2])


@pytest.mark.parametrize("name", ["rbf", "additive_rbf"])
def test_angle_pair_equals_the_angle_map(name: str) -> None:
    theta, observations = pendulum_observations(40)
    by_pair = make_feature_map(name, PENDULUM, angle_pairs=[(0, 1)], n_centres=[11, 7])
    angle_space = spaces.Box(np.array([-np.pi, -8.0]), np.array([np.pi, 8.0]), dtype=np.float64)
    by_angle = make_feature_map(name, angle_space, angles=[0], n_centres=[11, 7])
    np.testing.assert_allclose(by_pair(observations), by_angle(np.stack([theta, observations[:, 2]], axis=1)), atol=1e-12)
    assert isinstance(by_pair, TransformedFeatures) and isinstance(by_pair.transform, AnglePairs)


def test_angle_pairs_keep_the_observation_order() -> None:
    # dims: (x, sin θ, cos θ, v): the angle sits where the pair's first dim was.
    pairs = AnglePairs(4, [(2, 1)])
    assert pairs.sources == [0, (2, 1), 3]
    observation = np.array([[5.0, np.sin(0.7), np.cos(0.7), -2.0]])
    np.testing.assert_allclose(pairs(observation), [[5.0, 0.7, -2.0]])
    # InvertedDoublePendulum's layout: (x, sin θ1, sin θ2, cos θ1, cos θ2, velocities...).
    pairs = AnglePairs(7, [(3, 1), (4, 2)])
    assert pairs.sources == [0, (3, 1), (4, 2), 5, 6]
    theta = np.array([0.3, -2.0])
    observation = np.array([[9.0, *np.sin(theta), *np.cos(theta), 5.0, 6.0]], dtype=np.float32)
    np.testing.assert_allclose(pairs(observation), [[9.0, 0.3, -2.0, 5.0, 6.0]], rtol=1e-6)


@pytest.mark.parametrize("placement", ["grid", "random"])
def test_periodic_rbf_matches_the_wrapped_gaussian(placement: str) -> None:
    rbf = RBFFeatures(
        low=[-np.pi, 0.0],
        high=[np.pi, 2.0],
        n_centres=(5, 3) if placement == "grid" else 15,
        placement=placement,
        rng=np.random.default_rng(0),
        periodic={0: 2 * np.pi},
    )
    observations = np.random.default_rng(1).uniform([-7.0, -1.0], [7.0, 3.0], size=(20, 2))
    difference = observations[:, None, :] - rbf.centres
    difference[..., 0] = (difference[..., 0] + np.pi) % (2 * np.pi) - np.pi
    expected = np.exp(-0.5 * np.sum((difference / rbf.widths) ** 2, axis=-1))
    np.testing.assert_allclose(rbf(observations), expected, rtol=1e-10, atol=1e-14)


# --------------------------------------------------------------------------------------------
# The other maps, against their definitions
# --------------------------------------------------------------------------------------------
def test_fourier_basis_matches_its_definition() -> None:
    fourier = FourierFeatures(low=[-1.0, 0.0], high=[1.0, 4.0], order=1)
    # Constant first, then one dimension at a time, then the coupled term.
    np.testing.assert_array_equal(fourier.coefficients, [[0, 0], [1, 0], [0, 1], [1, 1]])
    assert fourier.has_constant
    s = np.array([[0.2, 3.0]])
    x = np.array([(0.2 + 1.0) / 2, 3.0 / 4])  # rescaled to [0, 1]^2
    expected = [np.cos(np.pi * c @ x) for c in fourier.coefficients]
    np.testing.assert_allclose(fourier(s), [expected], atol=1e-12)
    rng = np.random.default_rng(3)
    features = fourier(rng.uniform([-1.0, 0.0], [1.0, 4.0], size=(100, 2)))
    assert np.all(np.abs(features) <= 1.0) and np.all(features[:, 0] == 1.0)
    assert not FourierFeatures([-1.0], [1.0], order=2, bias=False).has_constant


def test_random_fourier_features_approximate_the_gaussian_kernel() -> None:
    low, high = np.array([-1.0, -8.0]), np.array([1.0, 8.0])
    rff = RandomFourierFeatures(low, high, n_features=20_000, bandwidth=0.25, rng=np.random.default_rng(4))
    points = np.array([[0.0, 0.0], [0.2, 1.0], [-0.5, 3.0]])
    features = rff(points)
    assert np.all(np.abs(features) <= np.sqrt(2.0))
    sigma = 0.25 * (high - low)
    for i in range(3):
        for j in range(3):
            kernel = np.exp(-0.5 * np.sum(((points[i] - points[j]) / sigma) ** 2))
            assert abs(features[i] @ features[j] / rff.n_features - kernel) < 0.03


def test_tile_coding_matches_hand_computation() -> None:
    # 1-D, [0, 1], 2 tiles of width 0.5, 2 tilings offset by 0 and half a tile: 3 tiles per tiling.
    tiles = TileCoding(low=[0.0], high=[1.0], n_tilings=2, n_tiles=2)
    np.testing.assert_allclose(tiles.offsets[:, 0], [0.0, 0.5])
    assert tiles.n_features == 6
    # 0.3 is 0.6 tiles in: tile 0 of tiling 0, tile floor(1.1) = 1 of tiling 1 (index 3 + 1).
    np.testing.assert_array_equal(tiles(np.array([[0.3]])), [[1, 0, 0, 0, 1, 0]])
    # Outside the box: the edge tiles.
    np.testing.assert_array_equal(tiles(np.array([[-5.0], [7.0]])), [[1, 0, 0, 1, 0, 0], [0, 0, 1, 0, 0, 1]])


@pytest.mark.parametrize("per_dimension", [False, True])
def test_tile_coding_activates_one_tile_per_tiling(per_dimension: bool) -> None:
    tiles = make_feature_map("tile", PENDULUM, n_tilings=4, n_tiles=3, per_dimension=per_dimension)
    _, observations = pendulum_observations(50)
    outside = observations * 3.0  # beyond the box as well
    for batch in (observations, outside):
        features = tiles(batch)
        assert set(np.unique(features)) <= {0.0, 1.0}
        np.testing.assert_array_equal(features.sum(axis=1), 4 * (3 if per_dimension else 1))
    assert tiles.has_constant
    # Nearby points share most tiles, distant ones few: the generalisation tile coding is for.
    near = tiles(np.array([[0.5, 0.5, 1.0], [0.52, 0.5, 1.0]]))
    far = tiles(np.array([[0.5, 0.5, 1.0], [-0.9, -0.9, -7.0]]))
    assert near[0] @ near[1] > far[0] @ far[1]


def test_additive_rbf_is_the_concatenation_of_one_dimensional_rbfs() -> None:
    low, high = np.array([-1.0, 0.0]), np.array([1.0, 10.0])
    additive = AdditiveRBFFeatures(low, high, n_centres=[3, 4], width_scale=0.5)
    observations = np.random.default_rng(5).uniform(low, high, size=(6, 2))
    first = RBFFeatures(low[:1], high[:1], n_centres=3, width_scale=0.5)(observations[:, :1])
    second = RBFFeatures(low[1:], high[1:], n_centres=4, width_scale=0.5)(observations[:, 1:])
    np.testing.assert_allclose(additive(observations), np.concatenate([first, second], axis=1), rtol=1e-12)
    np.testing.assert_array_equal(additive.feature_dims, [0, 0, 0, 1, 1, 1, 1])


def test_quadratic_and_polynomial_terms() -> None:
    s = np.array([[2.0, 3.0]], dtype=np.float32)
    quadratic = make_feature_map("quadratic", spaces.Box(-np.inf, np.inf, shape=(2,)))
    np.testing.assert_array_equal(quadratic(s), [[4.0, 6.0, 9.0, 2.0, 3.0, 1.0]])  # [s_i s_j (i ≤ j), s, 1]
    assert quadratic.has_constant
    pure = PolynomialFeatures(2, degree=2, linear_terms=False, bias=False)
    np.testing.assert_array_equal(pure(s), [[4.0, 6.0, 9.0]])
    assert not pure.has_constant
    cubic = PolynomialFeatures(2, degree=3)
    np.testing.assert_array_equal(cubic(s), [[8.0, 12.0, 18.0, 27.0, 4.0, 6.0, 9.0, 2.0, 3.0, 1.0]])


# --------------------------------------------------------------------------------------------
# Normalisation and bounds
# --------------------------------------------------------------------------------------------
def test_normalizer_maps_the_box_affinely_and_squashes_unbounded_dims() -> None:
    normalizer = ObservationNormalizer(
        np.array([0.0, -np.inf, -np.pi]), np.array([4.0, np.inf, np.pi]), obs_scale=2.0, passthrough=[2]
    )
    observations = np.array([[0.0, 0.0, 3.0], [4.0, 2.0, -3.0], [2.0, -1e6, 0.5]])
    np.testing.assert_allclose(normalizer(observations), [[-1.0, 0.0, 3.0], [1.0, np.tanh(1.0), -3.0], [0.0, -1.0, 0.5]])
    np.testing.assert_array_equal(normalizer.output_low, [-1.0, -1.0, -np.pi])
    np.testing.assert_array_equal(normalizer.output_high, [1.0, 1.0, np.pi])


def test_normalize_option_wraps_any_map() -> None:
    feature_map = make_feature_map("tile", UNBOUNDED_17, normalize=True, obs_scale=5.0, n_tilings=4, per_dimension=True)
    assert isinstance(feature_map, TransformedFeatures) and isinstance(feature_map.transform, ObservationNormalizer)
    assert feature_map.has_constant  # the base map's
    huge = np.full((2, 17), 1e8)
    np.testing.assert_array_equal(feature_map(huge).sum(axis=1), 4 * 17)
    # low/high with None entries: those dims are squashed, the others scaled.
    mixed = make_feature_map(
        "linear", spaces.Box(-np.inf, np.inf, shape=(2,)), normalize=True, low=[0.0, None], high=[10.0, None], obs_scale=1.0
    )
    np.testing.assert_allclose(mixed(np.array([[5.0, 1.0]])), [[0.0, np.tanh(1.0), 1.0]])
    # The angle dims pass through to the periodic map untouched.
    space = spaces.Box(-np.inf, np.inf, shape=(3,))
    wrapped = make_feature_map("rbf", space, normalize=True, obs_scale=8.0, angle_pairs=[(0, 1)], n_centres=[9, 5])
    _, observations = pendulum_observations(10)
    direct = make_feature_map(
        "rbf", spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float64), angle_pairs=[(0, 1)], n_centres=[9, 5]
    )
    squashed = observations.copy()
    squashed[:, 2] = np.tanh(observations[:, 2] / 8.0)
    np.testing.assert_allclose(wrapped(observations), direct(squashed), atol=1e-12)


@pytest.mark.parametrize("name", ["rbf", "fourier", "random_fourier", "tile", "additive_rbf"])
def test_box_maps_on_unbounded_spaces_name_the_fix(name: str) -> None:
    with pytest.raises(ValueError, match="unbounded") as info:
        make_feature_map(name, UNBOUNDED_17)
    message = str(info.value)
    assert "features_kwargs=dict(low=..., high=...)" in message and "normalize=True, obs_scale=..." in message
    with pytest.raises(ValueError, match=r"obs_scale=\.\.\."):  # normalising needs the scale of the unbounded dims
        make_feature_map(name, UNBOUNDED_17, normalize=True)


def test_normalize_rejects_an_unused_scale() -> None:
    with pytest.raises(ValueError, match="obs_scale is only used"):
        make_feature_map("fourier", PENDULUM, normalize=True, obs_scale=1.0)


@pytest.mark.parametrize(
    ("name", "kwargs", "match"),
    [
        ("fourier", dict(order=0), "order"),
        ("fourier", dict(max_coupling=0), "max_coupling"),
        ("random_fourier", dict(bandwidth=-1.0), "bandwidth"),
        ("random_fourier", dict(n_features=0), "n_features"),
        ("tile", dict(n_tiles=0), "n_tiles"),
        ("tile", dict(n_tilings=0), "n_tilings"),
        ("polynomial", dict(degree=0), "degree"),
        ("polynomial", dict(degree=1, linear_terms=False, bias=False), "empty"),
        ("rbf", dict(angle_pairs=[(0, 1), (1, 2)]), "one pair only"),
        ("rbf", dict(angle_pairs=[(0, 3)]), "angle_pairs"),
        ("rbf", dict(angle_pairs=[(0, 1)], angles=[1]), "choose one"),
        ("rbf", dict(periodic={0: -1.0}), "positive"),
        ("rbf", dict(angles=[5]), "not a dim"),
        ("additive_rbf", dict(n_centres=0), "n_centres"),
        ("fourier", dict(low=[0.0, 0.0], high=[1.0, 1.0]), "2 entries"),
        ("tile", dict(low=[0.0, 0.0, 1.0], high=[1.0, 1.0, 1.0]), "exceed"),
    ],
)
def test_bad_kwargs_fail_clearly(name: str, kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_feature_map(name, PENDULUM, **kwargs)


# --------------------------------------------------------------------------------------------
# Seeds, saving and rl-zoo strings
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "kwargs"), [("random_fourier", dict(n_features=30)), ("rbf", dict(placement="random", n_centres=30))]
)
def test_random_maps_draw_from_the_given_generator(name: str, kwargs: dict[str, Any]) -> None:
    def arrays(seed: int) -> dict[str, np.ndarray]:
        return make_feature_map(name, PENDULUM, np.random.default_rng(seed), **kwargs).arrays()

    first, again, other = arrays(0), arrays(0), arrays(1)
    assert first.keys() == again.keys() and first
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    assert any(not np.array_equal(first[key], other[key]) for key in first)


SAVE_CASES: list[dict[str, Any]] = [
    dict(features="rbf", features_kwargs=dict(angle_pairs=[(0, 1)], n_centres=[7, 5])),
    dict(features="additive_rbf", features_kwargs=dict(angle_pairs=[(0, 1)], n_centres=[9, 5])),
    dict(features="fourier", features_kwargs=dict(order=2)),
    dict(features="random_fourier", features_kwargs=dict(n_features=30)),
    dict(features="tile", features_kwargs=dict(n_tilings=4, n_tiles=3, per_dimension=True)),
    dict(features="rbf", features_kwargs=dict(normalize=True), value_features="quadratic"),
    dict(features="linear", value_features="polynomial", value_features_kwargs=dict(degree=3)),
    dict(features="rbf", value_features="random_fourier", value_features_kwargs=dict(n_features=20)),
]


@pytest.mark.parametrize(
    "policy_kwargs", SAVE_CASES, ids=lambda kwargs: f"{kwargs['features']}-{kwargs.get('value_features')}"
)
def test_save_load_predicts_identically(policy_kwargs: dict[str, Any], tmp_path: Any) -> None:
    # seed=None: the loaded policy draws other random arrays on construction, and must get the saved ones back.
    model = NDPG("Pendulum-v1", policy_kwargs=policy_kwargs, seed=None).learn(200)
    assert np.any(model.policy.theta != 0.0)
    model.save(tmp_path / "model")
    loaded = NDPG.load(tmp_path / "model")
    _, observations = pendulum_observations(16, seed=6)
    observations = observations.astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )
    for key, array in model.policy.feature_map.arrays().items():
        np.testing.assert_array_equal(loaded.policy.feature_map.arrays()[key], array)
    np.testing.assert_array_equal(
        loaded.policy.value_features(observations, loaded.policy.feature_map(observations)),
        model.policy.value_features(observations, model.policy.feature_map(observations)),
    )


def test_rl_zoo_policy_kwargs_strings_build() -> None:
    policy_kwargs = (
        "dict(features='rbf', features_kwargs=dict(angle_pairs=[(0, 1)], n_centres=[11, 11]), value_features='quadratic')"
    )
    config = hyperparams_to_config(
        "ndpg", "Pendulum-v1", {"n_timesteps": 200, "policy": "LinearPolicy", "policy_kwargs": policy_kwargs}
    )
    model = config.make_model(seed=0)
    assert model.policy.feature_map.n_features == 121
    assert model.policy.value_map.n_features == 10
    env = gym.make("Pendulum-v1")
    observation, _ = env.reset(seed=0)
    assert model.predict(observation, deterministic=True)[0].shape == (1,)
    # A period without numpy in scope, and the normalisation of an unbounded space.
    other = (
        "dict(features='additive_rbf', "
        "features_kwargs=dict(periodic={0: 6.283185307179586}, normalize=True, obs_scale=[1.0, 1.0, 8.0]))"
    )
    kwargs = hyperparams_to_config("ndpg", "Pendulum-v1", {"n_timesteps": 1, "policy_kwargs": other}).model_kwargs[
        "policy_kwargs"
    ]
    assert make_feature_map(kwargs["features"], UNBOUNDED_3, **kwargs["features_kwargs"]).n_features == 30
