"""The conflict field (cosim.fields.conflict, eq C1-C3) against independent computations."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.fields.conflict import conflict_model, hand_jacobian

R, MARGIN, SENSING, GAMMA, MU, EPS = 0.5, 0.25, 6.0, 1.0, 0.3, 1e-3
A = 2 * R + MARGIN


def _g(model, u):
    return np.asarray(model.h([], u, model.param_vector())).ravel()


@pytest.mark.parametrize("brake", [0.0, 1.0])
def test_reference_points_out_of_the_disk_on_its_circle(brake):
    """Eq C3: n . g = mu s on |X - X_j| = a, s = sqrt(|U|^2 + eps^2), for any stream U; also with
    the yield factor of eq C5 on (the doublet cancels the braked stream's normal part, the source
    keeps the unbraked s)."""
    m = conflict_model(1)
    p = m.param_vector({"brake": brake, "brake_range": 1.5})
    rng = np.random.default_rng(3)
    for _ in range(50):
        U, c, phi = rng.normal(size=2) * 2, rng.normal(size=2) * 5, rng.uniform(0, 2 * np.pi)
        n = np.array([np.cos(phi), np.sin(phi)])
        g = np.asarray(m.h([], [*(c + A * n), *U, *c], p)).ravel()
        assert n @ g[:2] == pytest.approx(MU * np.sqrt(U @ U + EPS ** 2), rel=1e-12, abs=1e-14)
        assert g[2] == pytest.approx(A, rel=1e-12)  # nearest: the distance to the neighbour


def test_relative_reference_points_out_of_a_moving_disk():
    """With sensed velocities: n . (g - V_j) = mu |U - V_j| (eq C3 in the neighbour's frame)."""
    m = conflict_model(1, velocities=True)
    rng = np.random.default_rng(4)
    for _ in range(30):
        U, c, phi = rng.normal(size=2), rng.normal(size=2) * 3, rng.uniform(0, 2 * np.pi)
        th, v = rng.uniform(-np.pi, np.pi), rng.uniform(-1.5, 1.5)
        V = v * np.array([np.cos(th), np.sin(th)])
        n = np.array([np.cos(phi), np.sin(phi)])
        g = _g(m, [*(c + A * n), *U, *c, th, v])
        rel = U - V
        assert n @ (g[:2] - V) == pytest.approx(MU * np.sqrt(rel @ rel + EPS ** 2), rel=1e-11, abs=1e-13)


def test_own_field_unchanged_beyond_the_sensing_radius():
    m = conflict_model(2)
    g = _g(m, [0.0, 0.0, 0.7, -0.2, SENSING + 1e-9, 0.0, 0.0, -SENSING - 0.5])
    assert g[:2].tolist() == [0.7, -0.2]


def test_circulation_gives_both_robots_the_same_passing_rule():
    """Head on along x: each robot's conflict term points to its own right (gamma > 0)."""
    m = conflict_model(1)
    left = _g(m, [-1.5, 0.0, 1.0, 0.0, 1.5, 0.0])   # heading +x: right is -y
    right = _g(m, [1.5, 0.0, -1.0, 0.0, -1.5, 0.0])  # heading -x: right is +y
    # independent value: circulation term gamma a s / r (tangential), r = 3 < r_in (the doublet is along x)
    lateral = GAMMA * A * np.sqrt(1 + EPS ** 2) / 3.0
    assert left[1] == pytest.approx(-lateral, rel=1e-12) and right[1] == pytest.approx(lateral, rel=1e-12)
    # along the axis: stream 1, doublet -a^2/r^2, source -mu a s / r (it pushes the robot back)
    assert left[0] == pytest.approx(1 - A ** 2 / 9 - MU * A * np.sqrt(1 + EPS ** 2) / 3, rel=1e-12)


def _symbolic_jacobian(model, u):
    uu = ca.SX.sym("u", len(model.inputs))
    jac = ca.Function("J", [uu], [ca.jacobian(model.h([], uu, model.param_vector())[:2], uu)])
    return np.asarray(jac(u))


def _fd_jacobian(model, u, h=1e-6):
    u = np.asarray(u, float)
    cols = []
    for k in range(len(u)):
        e = np.zeros_like(u)
        e[k] = h
        cols.append((_g(model, u + e)[:2] - _g(model, u - e)[:2]) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("point", [(1.1, 0.9), (-0.3, 2.0), (2.5, -1.2)])
def test_symbolic_jacobian_matches_hand_formula_and_finite_differences(point):
    """Inside r_in: d(gx, gy)/d(x, y) equals the hand-derived J = [[Re D, Im D], [Im D, -Re D]]
    (symmetric, traceless: a potential flow), and every column matches central differences."""
    m = conflict_model(1)
    U, c = np.array([0.8, -0.35]), np.array([0.2, 0.4])
    u = [point[0] + c[0], point[1] + c[1], *U, *c]
    J = _symbolic_jacobian(m, u)
    hand = hand_jacobian(point[0], point[1], U[0], U[1], A, GAMMA, MU, EPS)
    np.testing.assert_allclose(J[:, :2], hand, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(J[:, 4:6], -hand, rtol=1e-12, atol=1e-14)  # zeta = X - X_j
    assert abs(np.trace(J[:, :2])) < 1e-12 and abs(J[0, 1] - J[1, 0]) < 1e-12
    np.testing.assert_allclose(J, _fd_jacobian(m, u), rtol=1e-7, atol=1e-8)


def test_symbolic_jacobian_in_the_blend_zone_and_with_two_neighbours():
    m = conflict_model(2, velocities=True)
    u = [0.0, 0.0, 0.6, 0.3, 4.2, 0.5, 2.0, 0.4, -1.0, 1.7, -0.5, 0.8]  # neighbour 1 at r = 4.23 (blend zone)
    np.testing.assert_allclose(_symbolic_jacobian(m, u), _fd_jacobian(m, u), rtol=1e-6, atol=1e-8)


def test_blend_is_one_inside_and_zero_outside():
    from cosim.fields.conflict import blend

    r = ca.SX.sym("r")
    f = ca.Function("b", [r], [blend(r, A, SENSING)])
    r_in = (A + SENSING) / 2
    assert float(f(r_in - 1e-9)) == 1.0 and float(f(SENSING)) == 0.0
    assert float(f((r_in + SENSING) / 2)) == pytest.approx(0.5, abs=1e-15)  # smoothstep(1/2) = 1/2


def test_speed_cap_keeps_the_direction():
    """Eq C4: g min(1, v_max/|g|); beside a disk the uncapped flow is faster than the stream."""
    m = conflict_model(1)
    p = m.param_vector({"max_speed": 1.0})
    u = [0.0, A, 1.0, 0.0, 0.0, 0.0]  # on top of the disk: tangential 2|U| + gamma s, the source up
    free = _g(m, u)[:2]
    capped = np.asarray(m.h([], u, p)).ravel()[:2]
    s = np.sqrt(1 + EPS ** 2)
    np.testing.assert_allclose(free, [2 - GAMMA * s, MU * s], rtol=1e-12)  # independent: eq C1 at zeta = i a
    np.testing.assert_allclose(capped, free / np.hypot(*free), rtol=1e-12)
    slow = [0.0, 5.0, 0.3, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(np.asarray(m.h([], slow, p)).ravel()[:2], _g(m, slow)[:2], rtol=1e-15)
