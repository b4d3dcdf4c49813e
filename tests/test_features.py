"""Feature maps φ(s) (Islam 2015, §3.1, eq. 3.2-3.3)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from gymnasium import spaces

from sb3_dpg.common.features import (
    FEATURE_MAPS,
    CallableFeatures,
    FeatureMap,
    LinearFeatures,
    RBFFeatures,
    WithBias,
    default_rbf_centres,
    make_feature_map,
)


def box(low, high) -> spaces.Box:
    return spaces.Box(np.asarray(low, dtype=np.float32), np.asarray(high, dtype=np.float32), dtype=np.float32)


# --------------------------------------------------------------------------------------------
# RBFFeatures
# --------------------------------------------------------------------------------------------
def test_rbf_grid_1d_matches_hand_computation() -> None:
    rbf = RBFFeatures(low=[0.0], high=[4.0], n_centres=5, width_scale=1.0)
    np.testing.assert_allclose(rbf.centres[:, 0], [0.0, 1.0, 2.0, 3.0, 4.0])  # endpoints included
    np.testing.assert_allclose(rbf.widths, [1.0])  # width_scale × spacing (4 / 4)
    features = rbf(np.array([[1.5], [0.0], [4.0]]))
    expected = [
        [np.exp(-0.5 * (1.5 - c) ** 2) for c in (0, 1, 2, 3, 4)],
        [np.exp(-0.5 * (0.0 - c) ** 2) for c in (0, 1, 2, 3, 4)],
        [np.exp(-0.5 * (4.0 - c) ** 2) for c in (0, 1, 2, 3, 4)],
    ]
    np.testing.assert_allclose(features, expected, rtol=1e-12)
    assert features.dtype == np.float64
    assert features[1, 0] == 1.0  # a state on a centre gives that centre's feature exactly 1


def test_rbf_grid_2d_matches_hand_computation() -> None:
    rbf = RBFFeatures(low=[-1.0, 0.0], high=[1.0, 2.0], n_centres=(3, 2), width_scale=0.5)
    # Grid in "ij" order: the first coordinate varies slowest.
    expected_centres = [[-1, 0], [-1, 2], [0, 0], [0, 2], [1, 0], [1, 2]]
    np.testing.assert_allclose(rbf.centres, expected_centres)
    np.testing.assert_allclose(rbf.widths, [0.5 * 1.0, 0.5 * 2.0])  # spacings 1 and 2
    assert rbf.n_features == 6
    s = np.array([0.3, 1.2])
    expected = [np.exp(-0.5 * (((s[0] - cx) / 0.5) ** 2 + ((s[1] - cy) / 1.0) ** 2)) for cx, cy in expected_centres]
    np.testing.assert_allclose(rbf(s[None]), [expected], rtol=1e-12)


def test_rbf_single_centre_sits_mid_box_with_box_width() -> None:
    rbf = RBFFeatures(low=[-2.0], high=[4.0], n_centres=1, width_scale=2.0)
    np.testing.assert_allclose(rbf.centres, [[1.0]])
    np.testing.assert_allclose(rbf.widths, [12.0])


def test_rbf_shapes() -> None:
    rbf = RBFFeatures(low=[-4.0, -4.0, 0.0], high=[4.0, 4.0, 1.0], n_centres=(4, 3, 2))
    assert rbf.n_features == 24
    assert rbf(np.zeros((7, 3))).shape == (7, 24)
    assert rbf(np.zeros((0, 3))).shape == (0, 24)
    assert set(rbf.arrays()) == {"scaled_centres", "widths"}


def test_rbf_random_placement_is_reproducible_and_inside_box() -> None:
    low, high = np.array([-4.0, 0.0]), np.array([4.0, 1.0])
    first = RBFFeatures(low, high, n_centres=30, placement="random", rng=np.random.default_rng(7))
    second = RBFFeatures(low, high, n_centres=30, placement="random", rng=np.random.default_rng(7))
    other = RBFFeatures(low, high, n_centres=30, placement="random", rng=np.random.default_rng(8))
    np.testing.assert_array_equal(first.centres, second.centres)
    assert not np.allclose(first.centres, other.centres)
    assert first.n_features == 30
    assert np.all(first.centres >= low - 1e-12) and np.all(first.centres <= high + 1e-12)
    # Widths are those of a grid with as many centres: round(√30) = 5 per dimension, spacing / 4.
    np.testing.assert_allclose(first.widths, (high - low) / 4)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"low": [0.0], "high": [0.0]}, "exceed"),
        ({"low": [0.0], "high": [np.inf]}, "finite"),
        ({"low": [0.0, 0.0], "high": [1.0]}, "same shape"),
        ({"low": [0.0], "high": [1.0], "width_scale": 0.0}, "width_scale"),
        ({"low": [0.0], "high": [1.0], "n_centres": 0}, "n_centres"),
        ({"low": [0.0], "high": [1.0], "placement": "hexagonal"}, "placement"),
    ],
)
def test_rbf_rejects_bad_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        RBFFeatures(**kwargs)


# --------------------------------------------------------------------------------------------
# LinearFeatures, CallableFeatures, WithBias
# --------------------------------------------------------------------------------------------
def test_linear_features_append_bias() -> None:
    obs = np.array([[1.0, -2.0], [0.5, 3.0]], dtype=np.float32)
    linear = LinearFeatures(obs_dim=2)
    assert linear.n_features == 3
    np.testing.assert_array_equal(linear(obs), [[1.0, -2.0, 1.0], [0.5, 3.0, 1.0]])
    assert linear(obs).dtype == np.float64
    without_bias = LinearFeatures(obs_dim=2, bias=False)
    assert without_bias.n_features == 2
    np.testing.assert_array_equal(without_bias(obs), obs)


def test_callable_features_checks_output_shape() -> None:
    squares = CallableFeatures(lambda s: np.concatenate([s, s**2], axis=1), n_features=2)
    np.testing.assert_array_equal(squares(np.array([[3.0]])), [[3.0, 9.0]])
    wrong_width = CallableFeatures(lambda s: s, n_features=2)
    with pytest.raises(ValueError, match=r"shape \(4, 1\), expected \(4, 2\)"):
        wrong_width(np.zeros((4, 1)))
    with pytest.raises(ValueError, match="n_features"):
        CallableFeatures(lambda s: s, n_features=0)


def test_callable_features_can_name_their_constant() -> None:
    quadratic = CallableFeatures(lambda s: np.concatenate([s**2, np.ones_like(s)], axis=1), n_features=2, constant_index=-1)
    assert (quadratic.constant_index, quadratic.has_constant) == (1, True)
    np.testing.assert_array_equal(quadratic(np.array([[2.0], [3.0]])), [[4.0, 1.0], [9.0, 1.0]])
    assert CallableFeatures(lambda s: s, n_features=1).constant_index is None
    for bad in (2, -3, 1.0):
        with pytest.raises(ValueError, match=r"constant_index must name one of the 2 feature columns"):
            CallableFeatures(lambda s: s, n_features=2, constant_index=bad)
    # The column named must be constant: otherwise the critic would leave a real feature's weight unshrunk.
    misnamed = CallableFeatures(lambda s: np.concatenate([s**2, np.ones_like(s)], axis=1), n_features=2, constant_index=0)
    with pytest.raises(ValueError, match=r"column 0 \(constant_index\) is not constant: it ranges over \[4\.0, 9\.0\]"):
        misnamed(np.array([[2.0], [3.0]]))


def test_with_bias_extends_base_map() -> None:
    rbf = RBFFeatures(low=[0.0], high=[1.0], n_centres=3)
    extended = WithBias(rbf)
    assert extended.n_features == 4
    obs = np.array([[0.2], [0.9]])
    features = extended(obs)
    np.testing.assert_array_equal(features[:, :3], rbf(obs))
    np.testing.assert_array_equal(features[:, 3], 1.0)
    assert extended.arrays().keys() == rbf.arrays().keys()


# --------------------------------------------------------------------------------------------
# make_feature_map
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("obs_dim", "per_dimension", "total"), [(1, 20, 20), (2, 5, 25), (3, 3, 27), (4, 3, 81)])
def test_default_centre_counts(obs_dim: int, per_dimension: int, total: int) -> None:
    assert default_rbf_centres(obs_dim) == per_dimension
    feature_map = make_feature_map("rbf", box([-1.0] * obs_dim, [1.0] * obs_dim))
    assert isinstance(feature_map, RBFFeatures)
    assert feature_map.n_features == total


def test_make_feature_map_builds_each_kind() -> None:
    space = box([-4.0], [4.0])
    rbf = make_feature_map("rbf", space, n_centres=7, width_scale=0.5)
    assert isinstance(rbf, RBFFeatures) and rbf.n_features == 7
    np.testing.assert_allclose(rbf.centres[[0, -1], 0], [-4.0, 4.0])  # the space's bounds by default
    np.testing.assert_allclose(rbf.widths, [0.5 * 8.0 / 6])
    narrowed = make_feature_map("rbf", space, low=[-1.0], high=[1.0], n_centres=3)
    np.testing.assert_allclose(narrowed.centres[:, 0], [-1.0, 0.0, 1.0])
    assert isinstance(make_feature_map("linear", space), LinearFeatures)
    instance = LinearFeatures(1, bias=False)
    assert make_feature_map(instance, space) is instance
    from_callable = make_feature_map(lambda s: s**2, space, n_features=1)
    assert isinstance(from_callable, CallableFeatures) and isinstance(from_callable, FeatureMap)
    np.testing.assert_array_equal(from_callable(np.array([[3.0]])), [[9.0]])


def test_make_feature_map_random_placement_uses_given_generator() -> None:
    space = box([0.0, 0.0], [1.0, 1.0])
    first = make_feature_map("rbf", space, np.random.default_rng(3), placement="random", n_centres=9)
    second = make_feature_map("rbf", space, np.random.default_rng(3), placement="random", n_centres=9)
    other = make_feature_map("rbf", space, np.random.default_rng(4), placement="random", n_centres=9)
    np.testing.assert_array_equal(first.centres, second.centres)
    assert first.n_features == 9 and not np.allclose(first.centres, other.centres)


def test_make_feature_map_errors() -> None:
    space = box([-1.0], [1.0])
    with pytest.raises(ValueError, match="Unknown feature map 'hexagonal'") as info:
        make_feature_map("hexagonal", space)
    assert all(repr(name) in str(info.value) for name in FEATURE_MAPS)  # the message lists the registered names
    with pytest.raises(ValueError, match="n_features"):
        make_feature_map(lambda s: s, space)
    with pytest.raises(ValueError, match="Unknown feature map 3"):
        make_feature_map(3, space)


def test_registry_builds_the_thesis_rbf_map_unchanged() -> None:
    # "rbf" by name is the RBFFeatures of the space's box with the default centre count, bit for bit.
    space = box([-4.0, 0.0], [4.0, 1.0])
    by_name = make_feature_map("rbf", space)
    direct = RBFFeatures(space.low, space.high, n_centres=default_rbf_centres(2))
    assert type(by_name) is RBFFeatures
    for key, array in direct.arrays().items():
        np.testing.assert_array_equal(by_name.arrays()[key], array)
    observations = np.random.default_rng(0).uniform(space.low, space.high, size=(9, 2)).astype(np.float32)
    np.testing.assert_array_equal(by_name(observations), direct(observations))


def test_has_constant_of_the_basic_maps() -> None:
    assert LinearFeatures(2).has_constant and not LinearFeatures(2, bias=False).has_constant
    rbf = RBFFeatures(low=[0.0], high=[1.0], n_centres=3)
    assert not rbf.has_constant and WithBias(rbf).has_constant
    assert not CallableFeatures(lambda s: s, n_features=1).has_constant
    assert CallableFeatures(lambda s: np.ones_like(s), n_features=1, has_constant=True).has_constant


def test_unbounded_space_with_rbf_names_space_and_way_out() -> None:
    unbounded = spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
    with pytest.raises(ValueError, match=re.escape("features_kwargs=dict(low=..., high=...)")) as info:
        make_feature_map("rbf", unbounded)
    assert str(unbounded) in str(info.value)
    # The way out the message names does work.
    bounded = make_feature_map("rbf", unbounded, low=[-1.0, -1.0], high=[1.0, 1.0])
    assert bounded.n_features == 25
    # Linear features need no bounds.
    assert make_feature_map("linear", unbounded).n_features == 3


@pytest.mark.parametrize(
    ("space", "match"),
    [
        (spaces.Discrete(3), "Box observation"),
        (spaces.Box(0.0, 1.0, shape=(2, 2)), "flat"),
        (spaces.Dict({"x": spaces.Box(0.0, 1.0, shape=(1,))}), "Dict"),
    ],
)
def test_make_feature_map_rejects_unsupported_spaces(space: spaces.Space, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_feature_map("linear", space)
