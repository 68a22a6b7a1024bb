"""The yield factor of the conflict field (eq C5) against independent computations: the stream
braked by the neighbours ahead, the source and circulation kept, and the CasADi Jacobian against
finite differences (eq C3 with it: tests/unit/multirobot/test_conflict_field.py)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.fields.conflict import conflict_model

R, MARGIN, GAMMA, MU, EPS, L = 0.5, 0.25, 1.0, 0.3, 1e-3, 1.5
A = 2 * R + MARGIN
BRAKE = {"brake": 1.0, "brake_range": L}


def _g(model, u, **params):
    return np.asarray(model.h([], u, model.param_vector({**BRAKE, **params}))).ravel()


def _quintic(t: float) -> float:
    t = min(max(t, 0.0), 1.0)
    return 6 * t ** 5 - 15 * t ** 4 + 10 * t ** 3


@pytest.mark.parametrize("gap", [0.0, 0.3, 0.75, 1.2, 2.0])
def test_neighbour_straight_ahead_brakes_the_stream_not_source_and_circulation(gap):
    """Heading +x, a neighbour straight ahead at r = a + gap (< r_in): f = S(gap/L); along the axis f (1 - a^2/r^2) - mu a s / r, across it -gamma a s / r with
    s = |U| unbraked (eq C1 with the stream f U)."""
    m = conflict_model(1)
    r = A + gap
    g = _g(m, [0.0, 0.0, 1.0, 0.0, r, 0.0])
    f = _quintic(gap / L)  # independent: 1 - 1 * 1 * (1 - S(gap / L)), the neighbour dead ahead
    s = np.sqrt(1 + EPS ** 2)
    assert g[0] == pytest.approx(f * (1 - A ** 2 / r ** 2) - MU * A * s / r, rel=1e-12, abs=1e-14)
    assert g[1] == pytest.approx(-GAMMA * A * s / r, rel=1e-12)


def test_side_counts_half_behind_not_and_factors_multiply():
    """S((1 + cos phi)/2): a neighbour at 90 degrees brakes with weight S(1/2) = 1/2, one behind
    with 0; two neighbours multiply. Checked through the guidance with mu = gamma = 0, where
    g = f U + the doublets of f U (the doublet of a neighbour at zeta = +-i r along x: +a^2/r^2)."""
    m = conflict_model(2)
    gap = 0.6
    r = A + gap
    w = 1 - _quintic(gap / L)
    side = 1 - 0.5 * w
    g = _g(m, [0.0, 0.0, 1.0, 0.0, 0.0, r, -r, 0.0], source=0.0, circulation=0.0)  # one at the side, one behind
    doublets = A ** 2 / r ** 2 - A ** 2 / r ** 2  # side: +a^2/r^2 along x; behind: -a^2/r^2 (zeta = +r)
    assert g[0] == pytest.approx(side * (1 + doublets), rel=1e-12) and abs(g[1]) < 1e-15
    g2 = _g(m, [0.0, 0.0, 1.0, 0.0, 0.0, r, 0.0, -r], source=0.0, circulation=0.0)  # both sides
    assert g2[0] == pytest.approx(side ** 2 * (1 + 2 * A ** 2 / r ** 2), rel=1e-12)


@pytest.mark.parametrize("velocities", [False, True])
def test_jacobian_with_the_yield_factor_against_finite_differences(velocities):
    """Two neighbours, one ahead within the braking range and one in the blend zone: CasADi's
    d(gx, gy)/d(inputs) against central differences."""
    m = conflict_model(2, velocities)
    extra = [0.3, 0.4] if velocities else []
    u = np.array([0.0, 0.0, 0.8, 0.35, 1.9, 0.7, *extra, -3.1, 3.0, *extra])  # r = 2.02 (gap 0.77), r = 4.31
    p = m.param_vector(BRAKE)
    uu = ca.SX.sym("u", len(u))
    J = np.asarray(ca.Function("J", [uu], [ca.jacobian(m.h([], uu, p)[:2], uu)])(u))
    fd = np.column_stack([(_g(m, u + e)[:2] - _g(m, u - e)[:2]) / 2e-6 for e in np.eye(len(u)) * 1e-6])
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-8)
    assert np.all(J[:, 4:6] != 0)
