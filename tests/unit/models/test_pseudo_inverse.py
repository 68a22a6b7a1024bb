"""Pseudo-inverse actuation (eq 41-42, Propositions 3-4)."""

import casadi as ca
import numpy as np
import pytest

import cosim.models
from hpf_models.pseudo_inverse import ONE_MOTOR, SKID_STEER

rng = np.random.default_rng(3)


def _A(act, r, W):
    p = {"r": ca.DM(r), "W": ca.DM(W)}
    return np.array(ca.evalf(act.matrix(p, [0.0] * len(act.controls))))


def test_skid_steer_matrix_is_eq41_by_hand():
    r, W = 0.7, 1.3
    expect = np.array([[r / 4] * 4, [r / (2 * W), r / (2 * W), -r / (2 * W), -r / (2 * W)]])
    np.testing.assert_allclose(_A(SKID_STEER, r, W), expect, rtol=1e-14)


def test_B_is_identity_for_redundant_and_full_actuation():
    for act in (SKID_STEER,):
        for r, W in rng.uniform(0.2, 3, (5, 2)):
            A = _A(act, r, W)
            np.testing.assert_allclose(A @ np.linalg.pinv(A), np.eye(2), atol=1e-12)  # Prop 4 case 1
    A = np.array([[0.5, 0.5], [1.0, -1.0]])  # the DDR's full-rank square A (eq 8)
    np.testing.assert_allclose(A @ np.linalg.pinv(A), np.eye(2), atol=1e-12)  # Prop 4 case 2


def test_B_is_positive_semidefinite_for_under_actuation():
    for r, W in rng.uniform(0.2, 3, (5, 2)):
        A = _A(ONE_MOTOR, r, W)
        assert A.shape == (2, 1)
        B = A @ np.linalg.pinv(A)
        eig = np.linalg.eigvalsh((B + B.T) / 2)
        assert eig.min() > -1e-12 and eig.min() < 1e-9  # semi-definite, singular (Prop 3)
        assert np.linalg.matrix_rank(B) == 1


ARRIVAL = [1.0, 0.01]  # arrival: vanishing (the default), g_arrive; |g| >= 0.01 here, so eq 15 exactly


def test_pinv_controller_applies_eq42():
    for name, act in (("sync_kinematic_pinv_skid_steer", SKID_STEER), ("sync_kinematic_pinv_ddr_one_motor", ONE_MOTOR)):
        m = cosim.models.get(name)
        n = len(act.controls)
        th, gx, gy = 0.4, 0.8, -0.3
        K1, K2, r, W = 1.0, 4.0, 0.8, 1.2
        y = np.array(m.h([], [0, 0, th, gx, gy], [K1, K2, r, W] + [0.0] * n + ARRIVAL)).ravel()
        U, s = y[:n], y[n:n + 2]
        np.testing.assert_allclose(U, np.linalg.pinv(_A(act, r, W)) @ s, rtol=1e-12, atol=1e-12)


def test_over_actuated_closed_loop_realizes_S():
    plant = cosim.models.get("skid_steer_kinematic")
    ctrl = cosim.models.get("sync_kinematic_pinv_skid_steer")
    y = np.array(ctrl.h([], [0, 0, 0.2, 1.0, 0.5], [1, 4, 1, 1, 0, 0, 0, 0] + ARRIVAL)).ravel()
    v, om = np.array(plant.h([0, 0, 0.2], y[:4], [1, 1])).ravel()[3:]
    np.testing.assert_allclose([v, om], y[4:6], rtol=1e-12)


def _eq15_by_hand(th, gx, gy, K1, K2):
    dth = np.arctan2(gy, gx) - th  # |dth| < pi here, no wrap needed
    return K1 * np.hypot(gx, gy) * np.cos(dth), K2 * dth


def test_skid_steer_pinv_by_hand_is_the_ddr_inverse_on_each_side():
    """A's rows are orthogonal, so A^+ = A^t (A A^t)^-1 = A^t diag(4 / r^2, W^2 / r^2): every right
    wheel gets s1 / r + W s2 / (2 r) and every left wheel s1 / r - W s2 / (2 r) (eq 17's inverse)."""
    m = cosim.models.get("sync_kinematic_pinv_skid_steer")
    for (th, gx, gy, K1, K2, r, W) in [(0.4, 0.8, -0.3, 1.0, 4.0, 0.8, 1.2), (-1.1, -0.2, 0.9, 2.5, 0.7, 1.7, 0.4)]:
        s1, s2 = _eq15_by_hand(th, gx, gy, K1, K2)
        right, left = s1 / r + W * s2 / (2 * r), s1 / r - W * s2 / (2 * r)
        y = np.array(m.h([], [0, 0, th, gx, gy], [K1, K2, r, W, 0, 0, 0, 0] + ARRIVAL)).ravel()
        np.testing.assert_allclose(y[:4], [right, right, left, left], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(y[4:6], [s1, s2], rtol=1e-13)


def test_one_motor_pinv_and_projection_by_hand():
    """A = [r/2, r/W]^t (eq 8 with omega_L = 0): A^+ = A^t / (A^t A), B = A A^+ = a a^t / |a|^2, a
    projection with eigenvalues exactly 0 and 1 (Prop 3's semi-definite case)."""
    m = cosim.models.get("sync_kinematic_pinv_ddr_one_motor")
    for (th, gx, gy, K1, K2, r, W) in [(0.4, 0.8, -0.3, 1.0, 4.0, 0.8, 1.2), (2.0, -0.5, 0.6, 0.3, 3.0, 0.5, 2.2)]:
        a = np.array([r / 2, r / W])
        s1, s2 = _eq15_by_hand(th, gx, gy, K1, K2)
        u = (a[0] * s1 + a[1] * s2) / (a @ a)
        y = np.array(m.h([], [0, 0, th, gx, gy], [K1, K2, r, W, 0] + ARRIVAL)).ravel()
        assert y[0] == pytest.approx(u, rel=1e-13)
        np.testing.assert_allclose(_A(ONE_MOTOR, r, W), a[:, None], rtol=1e-15)
        B = np.outer(a, a) / (a @ a)
        np.testing.assert_allclose(np.linalg.eigvalsh(B), [0.0, 1.0], atol=1e-15)
        # the plant realises only B S: the part of S along a
        v, om = np.array(cosim.models.get("ddr_one_motor_kinematic").h([0, 0, th], [y[0]], [r, W])).ravel()[3:]
        np.testing.assert_allclose([v, om], B @ [s1, s2], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name", ["sync_kinematic_pinv_skid_steer", "sync_kinematic_pinv_ddr_one_motor"])
def test_pinv_controllers_take_the_arrival_option(name):
    """Near the target (|g| <= g_arrive / 2) the vanishing arrival turns the heading command s2 off;
    arrival: paper keeps eq 15's K2 delta theta."""
    m = cosim.models.get(name)
    g = 0.004  # below g_arrive / 2 = 0.005
    th = 0.4
    p = m.param_vector({"K1": 1.0, "K2": 4.0})
    ins = [0, 0, th, g, 0.0]
    out = m.outputs
    vanishing = np.array(m.h([], ins, p)).ravel()
    paper = np.array(m.h([], ins, m.param_vector({"K1": 1.0, "K2": 4.0, "arrival": "paper"}))).ravel()
    assert vanishing[out.index("s2")] == 0.0
    assert paper[out.index("s2")] == pytest.approx(4.0 * (0.0 - th), rel=1e-12)
    assert vanishing[out.index("s1")] == paper[out.index("s1")] == pytest.approx(g * np.cos(th), rel=1e-12)
