"""Controllers (eq 15-22) and the separable stages (eq 8, 9, 12) against numpy."""

import numpy as np
import pytest

import cosim.models
from hpf_models import stages

rng = np.random.default_rng(11)


def _call(fun, *args):
    return np.array(fun(*args)).ravel()


def _wrap(a):
    """Independent wrap to (-pi, pi]."""
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def _numpy_sync(theta, gx, gy, K1, K2, v=None):
    dth = _wrap(np.arctan2(gy, gx) - theta)
    speed = np.hypot(gx, gy)
    s1 = K1 * (speed if v is None else speed - v) * np.cos(dth)  # eq 15 / eq 19
    return s1, K2 * dth, dth


def test_heading_error_is_wrapped_difference():
    for _ in range(200):
        th = rng.uniform(-10, 10)
        gx, gy = rng.normal(size=2)
        got = float(stages.heading_error(th, gx, gy))
        assert got == pytest.approx(float(_wrap(np.arctan2(gy, gx) - th)), abs=1e-12)
        assert -np.pi < got <= np.pi


def test_heading_error_is_zero_for_vanishing_guidance():
    assert float(stages.heading_error(1.3, 0.0, 0.0)) == 0.0


def test_sync_kinematic_ddr_matches_eq15_17():
    m = cosim.models.get("sync_kinematic_ddr")
    for _ in range(30):
        x, y, th, gx, gy = rng.uniform(-3, 3, 5)
        K1, K2, r, W = rng.uniform(0.2, 4, 4)
        s1, s2, dth = _numpy_sync(th, gx, gy, K1, K2)
        wR, wL = np.array([[1 / r, W / (2 * r)], [1 / r, -W / (2 * r)]]) @ [s1, s2]  # eq 17
        got = _call(m.h, [], [x, y, th, gx, gy], [K1, K2, r, W, 0.0, 0.01])  # arrival: paper
        np.testing.assert_allclose(got, [wR, wL, s1, s2, dth], rtol=1e-12, atol=1e-12)


def test_sync_kinematic_fsr_inverts_eq9():
    """Our eq 18: omega_h = s1/r, phi = atan(L s2/s1) (the inverse of eq 9, not the printed eq 18)."""
    m = cosim.models.get("sync_kinematic_fsr")
    for _ in range(30):
        th, gx, gy = rng.uniform(-3, 3, 3)
        K1, K2, r, L = rng.uniform(0.2, 4, 4)
        s1, s2, dth = _numpy_sync(th, gx, gy, K1, K2)
        got = _call(m.h, [], [0, 0, th, gx, gy], [K1, K2, r, L, 1e-6, 0.0, 0.01])  # arrival: paper
        np.testing.assert_allclose(got[:2], [s1 / r, np.arctan(L * s2 / s1)], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(got[2:], [s1, s2, dth], rtol=1e-12, atol=1e-12)


def test_fsr_controller_realizes_S_on_the_plant_but_printed_eq18_does_not():
    plant = cosim.models.get("fsr_kinematic")
    ctrl = cosim.models.get("sync_kinematic_fsr")
    r, L = 1.5, 0.5
    th, gx, gy = 0.3, 1.0, 0.4
    U = _call(ctrl.h, [], [0, 0, th, gx, gy], [1.0, 4.0, r, L, 1e-9, 1.0, 0.01])
    v, om = _call(plant.h, [0, 0, th], U[:2], [r, L])[3:]
    np.testing.assert_allclose([v, om], U[2:4], rtol=1e-9)
    s1, s2 = U[2:4]
    printed = [s1, np.arctan(s2 / (L * s1))]  # eq 18 as printed
    v2, om2 = _call(plant.h, [0, 0, th], printed, [r, L])[3:]
    assert abs(v2 - s1) > 0.1 and abs(om2 - s2) > 0.1


def test_sync_dynamic_ddr_matches_eq19_22():
    m = cosim.models.get("sync_dynamic_ddr")
    for mode in (0.0, 1.0):
        for _ in range(20):
            th, v, om, gx, gy = rng.uniform(-2, 2, 5)
            K1, K2, KD1, KD2, M, I, r, W = rng.uniform(0.2, 3, 8)
            s1, s2, dth = _numpy_sync(th, gx, gy, K1, K2, v=v)
            eta1 = 1.0 if mode == 0 else 1 - np.cos(dth)  # eq 21
            a_v, a_om = s1 - KD1 * eta1 * v, s2 - KD2 * om  # eq 20, 22
            TR = (M * r * a_v + 2 * r * I / W * a_om) / 2
            TL = (M * r * a_v - 2 * r * I / W * a_om) / 2
            got = _call(m.h, [], [0, 0, th, v, om, gx, gy], [K1, K2, KD1, KD2, mode, M, I, r, W, 0.0, 0.01])
            np.testing.assert_allclose(got, [TR, TL, s1, s2, dth], rtol=1e-11, atol=1e-12)


def test_dynamic_closed_loop_gives_eq54():
    """Controller + plant with equal parameters: vdot and thetaddot are exactly eq 54."""
    plant = cosim.models.get("ddr_dynamic")
    ctrl = cosim.models.get("sync_dynamic_ddr")
    K1, K2, KD1, KD2, M, I, r, W = 1.0, 4.0, 2.0, 2.0, 1.3, 0.4, 0.7, 1.1
    for mode in (0.0, 1.0):
        for _ in range(10):
            P = rng.uniform(-2, 2, 5)
            gx, gy = rng.normal(size=2)
            T = _call(ctrl.h, [], [*P, gx, gy], [K1, K2, KD1, KD2, mode, M, I, r, W, 0.0, 0.01])[:2]
            vdot, omdot = _call(plant.f, P, T, [M, I, r, W])[3:]
            dth = _wrap(np.arctan2(gy, gx) - P[2])
            eta1 = 1.0 if mode == 0 else 1 - np.cos(dth)
            assert vdot == pytest.approx(K1 * (np.hypot(gx, gy) - P[3]) * np.cos(dth) - KD1 * eta1 * P[3], abs=1e-11)
            assert omdot == pytest.approx(K2 * dth - KD2 * P[4], abs=1e-11)


def test_ddr_Q_inverse_roundtrip():
    for _ in range(100):
        v, om = rng.uniform(-5, 5, 2)
        r, W = rng.uniform(0.1, 3, 2)
        wR, wL = stages.ddr_actuation_inverse(v, om, r, W)
        back = stages.ddr_actuation(wR, wL, r, W)
        np.testing.assert_allclose([float(b) for b in back], [v, om], rtol=1e-12, atol=1e-12)


def test_fsr_Q_inverse_roundtrip_including_backing():
    for _ in range(200):
        v = rng.choice([-1, 1]) * rng.uniform(0.01, 5)
        om = rng.uniform(-5, 5)
        r, L = rng.uniform(0.1, 3, 2)
        wh, phi = stages.fsr_actuation_inverse(v, om, r, L, 1e-9)
        assert abs(float(phi)) < np.pi / 2
        back = stages.fsr_actuation(wh, phi, r, L)
        np.testing.assert_allclose([float(b) for b in back], [v, om], rtol=1e-6, atol=1e-9)


def test_fsr_inverse_does_not_steer_without_speed():
    wh, phi = stages.fsr_actuation_inverse(0.0, 2.0, 1.0, 1.0, 1e-6)
    assert float(wh) == 0.0 and float(phi) == 0.0


def test_ddr_dynamic_Q_inverse_roundtrip():
    for _ in range(100):
        a = rng.uniform(-3, 3, 2)
        M, I, r, W = rng.uniform(0.1, 3, 4)
        T = stages.ddr_dynamic_actuation_inverse(a[0], a[1], M, I, r, W)
        back = stages.ddr_dynamic_actuation(T[0], T[1], M, I, r, W)
        np.testing.assert_allclose([float(b) for b in back], a, rtol=1e-12, atol=1e-12)


def test_eta_choice_by_name():
    m = cosim.models.get("sync_dynamic_ddr")
    i = m.params.index("eta_mode")
    assert m.param_vector({"eta_mode": "directional"})[i] == 1.0
    assert m.param_vector({"eta_mode": "omni"})[i] == 0.0
    with pytest.raises(ValueError, match="did you mean 'directional'"):
        m.param_vector({"eta_mode": "directonal"})
    with pytest.raises(ValueError, match="it takes a number"):
        m.param_vector({"K1": "fast"})
    with pytest.raises(ValueError, match="expects a number"):
        m.param_vector({"K1": [1.0]})


def _sigma(speed, g_arrive):
    """Independent: 0 up to g_arrive / 2, 1 from g_arrive, the cubic smoothstep in between."""
    if speed <= g_arrive / 2:
        return 0.0
    if speed >= g_arrive:
        return 1.0
    rho = (speed - g_arrive / 2) / (g_arrive / 2)
    return 3 * rho**2 - 2 * rho**3


@pytest.mark.parametrize("name, ins, pars", [
    ("sync_kinematic_ddr", lambda th, gx, gy: [0, 0, th, gx, gy], lambda K1, K2, a, ga: [K1, K2, 1.0, 1.0, a, ga]),
    ("sync_kinematic_fsr", lambda th, gx, gy: [0, 0, th, gx, gy], lambda K1, K2, a, ga: [K1, K2, 1.0, 1.0, 1e-6, a, ga]),
    ("sync_dynamic_ddr", lambda th, gx, gy: [0, 0, th, 0.3, -0.2, gx, gy],
     lambda K1, K2, a, ga: [K1, K2, 2.0, 2.0, 1.0, 1.0, 0.125, 1.0, 1.0, a, ga]),
])
def test_vanishing_arrival_weights_s2_by_the_smoothstep_of_the_guidance(name, ins, pars):
    """arrival: vanishing gives s2 = K2 sigma(|g|) delta theta (ours), arrival: paper eq 15/19's K2 delta theta."""
    m = cosim.models.get(name)
    out = m.outputs
    for speed in (1e-5, 3e-3, 0.005, 0.0051, 0.007, 0.0099, 0.01, 0.5, 2.0):
        th, ang = rng.uniform(-3, 3, 2)
        K1, K2 = rng.uniform(0.5, 4, 2)
        gx, gy = speed * np.cos(ang), speed * np.sin(ang)
        dth = float(_wrap(ang - th))
        vanishing = _call(m.h, [], ins(th, gx, gy), pars(K1, K2, 1.0, 0.01))
        paper = _call(m.h, [], ins(th, gx, gy), pars(K1, K2, 0.0, 0.01))
        assert paper[out.index("s2")] == pytest.approx(K2 * dth, abs=1e-12)
        assert vanishing[out.index("s2")] == pytest.approx(K2 * _sigma(speed, 0.01) * dth, rel=1e-12, abs=1e-15)
        assert vanishing[out.index("s1")] == paper[out.index("s1")]
        if speed >= 0.01:  # the paper's law, untouched, wherever the guidance is not weak
            np.testing.assert_array_equal(vanishing, paper)


def test_arrival_defaults_to_vanishing_and_takes_names():
    m = cosim.models.get("sync_dynamic_ddr")
    i = m.params.index("arrival")
    assert m.p0[i] == 1.0 and m.p0[m.params.index("g_arrive")] == 0.01
    assert m.param_vector({"arrival": "paper"})[i] == 0.0


def test_dynamic_robot_at_the_target_keeps_only_the_damping():
    """eq 57: with the vanishing command, near |g| = 0 the angular acceleration is -KD2 omega."""
    m = cosim.models.get("sync_dynamic_ddr")
    g = 1e-7
    dth = 3 * np.pi / 4 - 0.3  # arg(-g, g) - theta
    for arrival, sigma in ((1.0, _sigma(np.hypot(g, g), 0.01)), (0.0, 1.0)):
        T_R, T_L = _call(m.h, [], [0, 0, 0.3, 0.0, 0.7, -g, g], [1, 4, 2, 2, 1, 1, 0.125, 1, 1, arrival, 0.01])[:2]
        omegadot = 1 / (2 * 0.125) * (T_R - T_L)  # eq 12 (sign as in our ddr_dynamic), W = r = 1
        assert omegadot == pytest.approx(4 * sigma * dth - 2 * 0.7, rel=1e-12)
    assert _sigma(np.hypot(g, g), 0.01) == 0.0  # vanishing: the damping -KD2 omega is all that is left
