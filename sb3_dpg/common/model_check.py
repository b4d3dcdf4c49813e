"""
A lack-of-fit check of the critic's quadratic model of ``Q`` along the actions.

The critic models ``Q(s, μ + o)`` as ``Q(s, μ) + (Wφ(s))ᵀo + ½oᵀHo`` over the behaviour noise's offsets ``o``.
Whether that model holds over the width of the noise is what decides whether a wider noise is free: on an
LQR, whose ``Q`` is exactly quadratic, a wider σ only adds information; on the Toy MDP, whose reward peaks
are narrower than the noise, the model's slope and curvature change with σ. The check fits the critic
again with higher terms added, in the spirit of Ramsey's RESET test (Ramsey 1969, "Tests for
specification errors in classical linear least-squares regression analysis"): per action dimension,
with ``z = o / RMS(o)``, the Hermite polynomials

    ``He₄(z) = z⁴ - 6z² + 3``  and  ``He₃(z) φ(s)``,  ``He₃(z) = z³ - 3z``,

which under Gaussian noise are orthogonal to the model's terms (``1``, ``z``, ``z²``; Hermite polynomials
are orthogonal under the Gaussian, e.g. Abramowitz & Stegun 1964, §22.2), so their weights measure what
the quadratic model misses and leave its own weights as they were in expectation. A term's spread
over the noise is its weight times the polynomial's standard deviation under ``N(0, 1)``: ``√24`` for
``He₄``, ``√6`` for ``He₃``, and ``1/√2`` for the model's own ``½hz²``.

:func:`quadratic_misfit` turns checks on disjoint data into an equivalence test (Schuirmann 1987): the
upper confidence bound of the higher terms' spread relative to the quadratic term's, largest over the
action dimensions, so that a rule acting on it widens the noise only on evidence that the model holds,
not on a lack of evidence that it fails.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Standard deviations of ``He₄(z)``, ``He₃(z)`` and ``½z²`` under ``z ~ N(0, 1)``: ``√4!``, ``√3!`` and ``√2/2``.
HE4_SPREAD, HE3_SPREAD, HALF_SQUARE_SPREAD = math.sqrt(24.0), math.sqrt(6.0), math.sqrt(0.5)


@dataclass(frozen=True)
class QuadraticModelCheck:
    """
    The higher terms of one fit of the critic with :func:`hermite_features` added, per action dimension.

    :param curvature: ``h_d``, the diagonal of the critic's ``H`` in units of the noise (the weight of ``½z_d²``), ``(m,)``
    :param quartic: the weight of ``He₄(z_d)``, ``(m,)``
    :param cubic: the RMS over the fit's states of the weight of ``He₃(z_d)``, a linear function of ``φ(s)``, ``(m,)``
    """

    curvature: np.ndarray
    quartic: np.ndarray
    cubic: np.ndarray


def hermite_features(z: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """
    :param z: the offsets from the policy's mean in units of their RMS, ``(T, m)``
    :param phi: the policy features ``φ(s)``, ``(T, n)``
    :return: ``[He₄(z_d) for each d, He₃(z_d) φ(s) for each d]``, ``(T, m + m·n)``
    """
    squares = z * z
    quartic = squares * squares - 6.0 * squares + 3.0
    cubic = (z * (squares - 3.0))[:, :, None] * phi[:, None, :]
    return np.concatenate([quartic, cubic.reshape(len(z), -1)], axis=1)


def check_from_weights(
    curvature: np.ndarray, hermite_weights: np.ndarray, phi: np.ndarray, action_dim: int
) -> QuadraticModelCheck:
    """
    :param curvature: the critic's ``H`` in units of the noise, ``(m, m)``
    :param hermite_weights: the weights of :func:`hermite_features`, ``(m + m·n,)``
    :param phi: the fit's policy features, ``(T, n)``
    :param action_dim: ``m``
    :return: the check's summary of the fit
    """
    cubic_weights = hermite_weights[action_dim:].reshape(action_dim, phi.shape[1])
    cubic_rms = np.sqrt(np.mean(np.square(phi @ cubic_weights.T), axis=0))
    return QuadraticModelCheck(np.diag(curvature).copy(), hermite_weights[:action_dim].copy(), cubic_rms)


def quadratic_misfit(checks: Sequence[QuadraticModelCheck], z: float = 2.0) -> float:
    """
    The equivalence test's statistic: how large the terms the quadratic model misses may be, relative to
    the model's own curvature.

    Each check's higher weights are taken relative to its own curvature ``|h_d|``, so that checks made at
    different widths of the noise (the anneal) or discounts pool: ``q̃ = q/|h|`` and ``c̃ = c/|h|``, and
    ``½hz²`` spreads ``1/√2`` in those units. Over ``k >= 2`` checks on disjoint data, with ``ū ± z·se``
    a confidence interval of a mean, per action dimension the ratio is
    ``√2 · √(24 (|q̃̄| + z·se)² + 6 (c̃̄ + z·se)²)``, the higher terms' spread, bounded from above, over the
    quadratic term's. A check whose curvature is not negative along a dimension makes the ratio
    infinite: there the model has no maximum to hold.

    :param checks: the checks, each on its own data
    :param z: the half-width of the intervals in standard errors
    :return: the largest ratio over the action dimensions (``inf`` where a check's model is not concave)
    """
    if len(checks) < 2:
        raise ValueError(f"quadratic_misfit needs at least 2 checks to estimate their spread, got {len(checks)}")
    curvature = np.array([check.curvature for check in checks])
    if not np.all(curvature < 0.0):
        return math.inf
    root_k = math.sqrt(len(checks))

    def upper_bound(values: np.ndarray) -> np.ndarray:
        return np.abs(values.mean(axis=0)) + z * values.std(axis=0, ddof=1) / root_k

    quartic = upper_bound(np.array([check.quartic for check in checks]) / -curvature)
    cubic = upper_bound(np.array([check.cubic for check in checks]) / -curvature)
    ratio = float(np.max(np.hypot(HE4_SPREAD * quartic, HE3_SPREAD * cubic) / HALF_SQUARE_SPREAD))
    return ratio if math.isfinite(ratio) else math.inf
