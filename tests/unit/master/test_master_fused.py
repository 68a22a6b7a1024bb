"""The fused path against an independent scipy integration of the paper's closed loops, against
the block-by-block master, compiled C, and flatten()."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.blocks.signals import UniformNoise
from cosim.errors import CompositionError
from cosim.fused import flatten
from cosim.simulate import Settings, simulate

from master_loops import K1, K2, START, ddr_numpy_rhs, kinematic_loop, wrap

STATES = ["robot.x", "robot.y", "robot.theta"]
X0 = [START["x"], START["y"], START["theta"]]


def test_fused_ddr_matches_scipy_closed_loop():
    r = simulate(kinematic_loop(), Settings(stop_time=5.0, step=0.01, fused=True))
    ref = solve_ivp(ddr_numpy_rhs, (0, 5.0), X0, t_eval=r["time"].to_numpy(), rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(r.frame[STATES].to_numpy(), ref.y.T, atol=1e-7)


def _fsr_rhs(t, s, r=1.0, L=1.0):
    """Kinematic FSR (eq 9) under eq 15 + the inverse of eq 9 on the centerline field."""
    x, y, th = s
    gx, gy = 1.0, -y
    dth = wrap(np.arctan2(gy, gx) - th)
    s1, s2 = K1 * np.hypot(gx, gy) * np.cos(dth), K2 * dth  # eq 15
    v, w = s1, s2  # Q(Q^-1(S)) = S: the controller realises (v, omega) = (s1, s2)
    return [v * np.cos(th), v * np.sin(th), w]


def test_fused_fsr_matches_scipy_and_master():
    loop = kinematic_loop("fsr_kinematic")
    fused = simulate(loop, Settings(stop_time=4.0, step=0.005, fused=True))
    t = fused["time"].to_numpy()
    ref = solve_ivp(_fsr_rhs, (0, 4.0), X0, t_eval=t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(fused.frame[STATES].to_numpy(), ref.y.T, atol=1e-5)
    master = simulate(loop, Settings(stop_time=4.0, step=0.005, algorithm="gauss_seidel"))
    np.testing.assert_allclose(master.frame[STATES].to_numpy(), ref.y.T, atol=2e-2)


def test_fused_and_block_master_agree_within_the_step_error():
    loop = kinematic_loop()
    gaps = []
    for h in (0.02, 0.005):
        fused = simulate(loop, Settings(stop_time=4.0, step=h, fused=True))
        master = simulate(loop, Settings(stop_time=4.0, step=h, compiled=False))
        gaps.append(np.max(np.abs(fused.frame[STATES].to_numpy() - master.frame[STATES].to_numpy())))
    assert gaps[1] < 2e-2 and gaps[1] < gaps[0] / 3  # the zero-order hold error is O(h)


def test_fused_compiled_c_equals_vm(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    settings = dict(stop_time=1.0, step=0.01, fused=True, chunk=50)
    vm = simulate(kinematic_loop(), Settings(**settings))
    cc = simulate(kinematic_loop(), Settings(**settings, compile_c=True))
    assert list((tmp_path / "fused").glob("*.so"))
    np.testing.assert_allclose(cc.frame.to_numpy(), vm.frame.to_numpy(), rtol=1e-12, atol=1e-12)


def test_flatten_gives_the_closed_loop_model():
    model = flatten(kinematic_loop())
    assert model.states == ("robot.x", "robot.y", "robot.theta")
    assert "ctrl.K1" in model.params and "robot.r" in model.params and model.inputs == ()
    assert "field.gx" in model.outputs and "8" in model.equations
    for s in ([0.3, -0.7, 1.1], [2.0, 0.4, -2.5]):
        np.testing.assert_allclose(np.array(model.f(s, [], model.p0)).ravel(), ddr_numpy_rhs(0, s), atol=1e-12)
    assert model.variables["robot.x"].unit == "m"


def test_flatten_refuses_noise():
    loop = kinematic_loop()
    noisy = type(loop)("noisy", [*loop.blocks.values(), UniformNoise("n", -0.1, 0.1)],
                       [c for c in loop.connections if c[1] != "robot.omega_R"]
                       + [("ctrl.omega_R", "n.u"), ("n.y", "robot.omega_R")])
    with pytest.raises(CompositionError, match="block\\(s\\) n depend on time, noise"):
        flatten(noisy)
    r = simulate(noisy, Settings(stop_time=1.0, step=0.01, fused=True))
    b = simulate(noisy, Settings(stop_time=1.0, step=0.01, compiled=False))
    np.testing.assert_allclose(r["n.y"] - r["ctrl.omega_R"], b["n.y"] - b["ctrl.omega_R"], atol=1e-15)
