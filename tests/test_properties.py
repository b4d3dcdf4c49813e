"""Property tests (hypothesis): feature maps, the LSTD-Q solve and the action map, for any input."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from sb3_dpg.common.features import LinearFeatures, RBFFeatures
from sb3_dpg.common.lstd import LSTDQCritic
from sb3_dpg.dpg.policies import LinearDeterministicPolicy

FAST = settings(max_examples=40, deadline=None, derandomize=True)

#: Any finite float32, the dtype of a Box observation: most draws lie far outside any box below.
ANY_OBSERVATION = st.floats(allow_nan=False, allow_infinity=False, width=32)


@st.composite
def boxes(draw: st.DrawFn, max_dim: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """:return: ``(low, high)`` of a box with sides between 0.01 and 100, anywhere in [-100, 100]"""
    dim = draw(st.integers(1, max_dim))
    low = np.array(draw(st.lists(st.floats(-100.0, 100.0), min_size=dim, max_size=dim)))
    side = np.array(draw(st.lists(st.floats(0.01, 100.0), min_size=dim, max_size=dim)))
    return low, low + side


@st.composite
def rbf_maps(draw: st.DrawFn) -> RBFFeatures:
    """:return: a grid or random RBF map over a drawn box"""
    low, high = draw(boxes())
    placement = draw(st.sampled_from(["grid", "random"]))
    n_centres = draw(st.integers(1, 5)) if placement == "grid" else draw(st.integers(1, 30))
    width_scale = draw(st.floats(0.1, 5.0))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return RBFFeatures(low, high, n_centres, placement=placement, width_scale=width_scale, rng=rng)


def observations_for(dim: int, elements: st.SearchStrategy[float] = ANY_OBSERVATION) -> st.SearchStrategy[np.ndarray]:
    return hnp.arrays(np.float64, st.tuples(st.integers(1, 8), st.just(dim)), elements=elements)


# --------------------------------------------------------------------------------------------
# Feature maps
# --------------------------------------------------------------------------------------------
@FAST
@given(data=st.data(), feature_map=rbf_maps())
def test_rbf_features_are_finite_and_in_unit_interval_for_any_observation(
    data: st.DataObject, feature_map: RBFFeatures
) -> None:
    observations = data.draw(observations_for(feature_map.centres.shape[1]))
    features = feature_map(observations)
    assert features.shape == (len(observations), feature_map.n_features)
    assert np.all(np.isfinite(features))
    assert np.all((features >= 0.0) & (features <= 1.0))


@FAST
@given(feature_map=rbf_maps())
def test_rbf_feature_is_one_at_its_own_centre(feature_map: RBFFeatures) -> None:
    features = feature_map(feature_map.centres)
    np.testing.assert_allclose(np.diag(features), 1.0, rtol=1e-12)
    assert np.all(features <= 1.0)


@FAST
@given(data=st.data(), box=boxes(max_dim=4))
def test_linear_features_with_bias_on_bounded_inputs(data: st.DataObject, box: tuple[np.ndarray, np.ndarray]) -> None:
    low, high = box
    unit = data.draw(observations_for(low.size, st.floats(0.0, 1.0)))
    observations = low + unit * (high - low)
    features = LinearFeatures(low.size)(observations)
    assert features.shape == (len(observations), low.size + 1)
    assert np.all(np.isfinite(features))
    np.testing.assert_array_equal(features[:, :-1], observations)
    np.testing.assert_array_equal(features[:, -1], 1.0)


# --------------------------------------------------------------------------------------------
# The LSTD-Q solve
# --------------------------------------------------------------------------------------------
@st.composite
def lstd_systems(draw: st.DrawFn) -> dict:
    """:return: a random batch whose LSTD-Q system is well conditioned"""
    n_compatible, n_value = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    size = n_compatible + n_value
    rows = draw(st.integers(3 * size, 6 * size))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    # Next-state features smaller than the current ones keep A = Σ f (f - γ f')ᵀ far from singular.
    return dict(
        compatible=rng.standard_normal((rows, n_compatible)),
        value=rng.standard_normal((rows, n_value)),
        next_value=0.3 * rng.standard_normal((rows, n_value)),
        rewards=rng.standard_normal(rows),
        sample_weights=rng.uniform(0.1, 2.0, rows) if draw(st.booleans()) else None,
        gamma=draw(st.floats(0.0, 1.0)),
        ridge=draw(st.sampled_from([0.0, 1e-3, 0.1])),
    )


def normal_equations(system: dict) -> tuple[np.ndarray, np.ndarray]:
    """:return: ``A = Σ ρ f (f - γ f')ᵀ`` and ``b = Σ ρ f r`` computed directly from the definition"""
    features = np.concatenate([system["compatible"], system["value"]], axis=1)
    next_features = np.concatenate([np.zeros_like(system["compatible"]), system["next_value"]], axis=1)
    weights = np.ones(len(features)) if system["sample_weights"] is None else system["sample_weights"]
    A = np.einsum("t,ti,tj->ij", weights, features, features - system["gamma"] * next_features)
    b = np.einsum("t,ti,t->i", weights, features, system["rewards"])
    return A, b


@FAST
@given(system=lstd_systems())
def test_lstd_fit_matches_numpy_solve_and_least_squares(system: dict) -> None:
    A, b = normal_equations(system)
    regularised = A + system["ridge"] * np.eye(len(b))
    assert np.linalg.cond(regularised) < 1e6  # the strategy's promise; the tolerances below rely on it
    critic = LSTDQCritic(system["compatible"].shape[1], system["value"].shape[1], system["gamma"], ridge=system["ridge"])
    fit = critic.fit(system["compatible"], system["value"], system["next_value"], system["rewards"], system["sample_weights"])
    expected = np.linalg.solve(regularised, b)
    np.testing.assert_allclose(critic.weights, expected, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(critic.weights, np.linalg.lstsq(regularised, b, rcond=None)[0], rtol=1e-8, atol=1e-10)
    np.testing.assert_array_equal(np.concatenate([fit.compatible_weights, fit.value_weights]), critic.weights)
    # The saved statistics are the unregularised sums.
    np.testing.assert_allclose(critic.A, A, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(critic.b, b, rtol=1e-12, atol=1e-10)
    assert not fit.fallback and critic.n_fallbacks == 0
    assert 1.0 <= fit.condition_number < np.inf


@FAST
@given(system=lstd_systems())
def test_recursive_lstd_fit_matches_numpy_solve(system: dict) -> None:
    ridge = max(system["ridge"], 1e-3)  # the recursive form starts from I / λ, so it needs λ > 0
    A, b = normal_equations(system)
    critic = LSTDQCritic(system["compatible"].shape[1], system["value"].shape[1], system["gamma"], ridge=ridge, recursive=True)
    critic.fit(system["compatible"], system["value"], system["next_value"], system["rewards"], system["sample_weights"])
    expected = np.linalg.solve(A + ridge * np.eye(len(b)), b)
    np.testing.assert_allclose(critic.weights, expected, rtol=1e-6, atol=1e-8)


# --------------------------------------------------------------------------------------------
# Actions sent to the env
# --------------------------------------------------------------------------------------------
@st.composite
def action_boxes(draw: st.DrawFn) -> spaces.Box:
    low, high = draw(boxes())
    dtype = draw(st.sampled_from([np.float32, np.float64]))
    return spaces.Box(low.astype(dtype), high.astype(dtype), dtype=dtype)


@FAST
@given(data=st.data(), action_space=action_boxes())
def test_env_actions_stay_in_the_action_box_for_any_finite_input(data: st.DataObject, action_space: spaces.Box) -> None:
    policy = LinearDeterministicPolicy(spaces.Box(-1.0, 1.0, (1,), dtype=np.float32), action_space)
    elements = st.floats(allow_nan=False, allow_infinity=False)  # any finite float64, ±1.8e308 included
    actions = data.draw(
        hnp.arrays(np.float64, st.tuples(st.integers(1, 8), st.just(action_space.shape[0])), elements=elements)
    )
    env_actions = policy.to_env_actions(actions)
    assert np.all(np.isfinite(env_actions))
    assert np.all((env_actions >= action_space.low) & (env_actions <= action_space.high))
    assert all(action_space.contains(action.astype(action_space.dtype)) for action in env_actions)


@FAST
@given(data=st.data(), normalised=st.booleans())
def test_env_actions_are_the_affine_image_of_the_clipped_actions(data: st.DataObject, normalised: bool) -> None:
    # On [-1, 1]^m the map is the identity, and the clipped actions are returned as they are: a fresh
    # array, bit for bit what centre + half-width x clip gives (0 + 1·x = x).
    low, high = data.draw(boxes())
    if normalised:
        low, high = -np.ones_like(low), np.ones_like(high)
    dim = len(low)
    action_space = spaces.Box(low, high, dtype=np.float64)
    policy = LinearDeterministicPolicy(spaces.Box(-1.0, 1.0, (1,), dtype=np.float32), action_space)
    actions = data.draw(hnp.arrays(np.float64, (4, dim), elements=st.floats(-10.0, 10.0)))
    original = actions.copy()
    env_actions = policy.to_env_actions(actions)
    centre, half_width = (high + low) / 2, (high - low) / 2
    expected = np.clip(centre + half_width * np.clip(actions, -1.0, 1.0), low, high)
    np.testing.assert_array_equal(env_actions, expected)
    np.testing.assert_array_equal(actions, original)
    assert not np.shares_memory(env_actions, actions)
