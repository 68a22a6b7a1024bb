"""README "Arrival needs a gentle sink": near a linear attractor g = -k (X - X_T), the kinematic laws
(v = K1 |g| cos delta theta, theta' = K2 delta theta) give psi' = -K2 psi + K1 k sin psi cos psi for the
heading error psi = -delta theta, so alignment decays at the rate K2 - K1 k when K2 > K1 k and is lost
(the robot settles at K2 psi = K1 k sin psi cos psi and orbits) when K2 < K1 k. Checked against the
whole closed loop (DDR, controller of eq 15-17, the field block) simulated by the master."""

import casadi as ca
import numpy as np
import pytest

from cosim.blocks.field_block import FieldBlock
from cosim.blocks.model_block import ModelBlock
from cosim.simulate import Settings, simulate
from cosim.system import System


def _loop(k: float, K1: float, K2: float, psi0: float) -> np.ndarray:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    attractor = ca.Function("attractor", [x, y], [0.5 * k * (x**2 + y**2), -k * x, -k * y])
    # start 1 m east of the target, heading west (straight at it) turned by psi0
    robot = ModelBlock("robot", "ddr_kinematic", start={"x": 1.0, "y": 0.0, "theta": np.pi + psi0})
    ctrl = ModelBlock("ctrl", "sync_kinematic_ddr", params={"K1": K1, "K2": K2, "arrival": "paper"})
    loop = System("loop", [robot, FieldBlock("field", attractor), ctrl], [
        "robot.x -> field.x", "robot.y -> field.y", "robot.x -> ctrl.x", "robot.y -> ctrl.y",
        "robot.theta -> ctrl.theta", "field.gx -> ctrl.gx", "field.gy -> ctrl.gy",
        "ctrl.omega_R -> robot.omega_R", "ctrl.omega_L -> robot.omega_L"])
    frame = simulate(loop, Settings(stop_time=1.0, step=0.001, fused=True, substeps=4)).frame
    return frame["time"].to_numpy(), -frame["ctrl.delta_theta"].to_numpy()


@pytest.mark.parametrize("k, K1, K2", [(1.0, 1.0, 4.0), (2.0, 1.0, 4.0), (2.78, 1.0, 4.0)])
def test_alignment_decays_at_K2_minus_K1_k(k, K1, K2):
    t, psi = _loop(k, K1, K2, 1e-3)
    rate = -np.polyfit(t[100:], np.log(np.abs(psi[100:])), 1)[0]  # small psi: sin psi cos psi = psi
    assert rate == pytest.approx(K2 - K1 * k, rel=2e-3)


def test_alignment_is_lost_when_K1_k_exceeds_K2():
    t, psi = _loop(100.0, 1.0, 4.0, 1e-3)  # 7.1's sink core: k = 1/eps^2 = 100
    target = 1.5095  # root of 4 psi = 50 sin(2 psi) (computed independently below)
    root = target
    for _ in range(50):  # Newton on f(p) = K2 p - K1 k sin p cos p
        root -= (4 * root - 50 * np.sin(2 * root)) / (4 - 100 * np.cos(2 * root))
    assert abs(psi[-1]) == pytest.approx(root, abs=2e-3)
    assert abs(root - target) < 1e-3
