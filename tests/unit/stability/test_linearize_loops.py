"""linearize(): exact Jacobians with names, against hand-derived matrices and finite differences."""

import numpy as np
import pytest

import cosim.models
from cosim.blocks.field_block import FieldBlock
from cosim.blocks.model_block import ModelBlock
from cosim.linearize import LinearizationError, linearize, operating_point
from cosim.simulate import Settings, simulate
from cosim.system import System
from stability_loops import centerline, closed_loop, simulate as cvodes

CONSTRAINED = ["robot.y", "robot.theta", "robot.v", "robot.omega"]


def paper_loop(KD: float = 2.0, eta: float = 0.0, start=None) -> System:
    """The dynamic DDR loop of paper 7.6/7.7 on the centerline field, as a System."""
    robot = ModelBlock("robot", "ddr_dynamic", start=start or {"y": -1.0, "theta": np.pi / 2})
    ctrl = ModelBlock("ctrl", "sync_dynamic_ddr", params={"K1": 1, "K2": 4, "KD1": KD, "KD2": KD, "eta_mode": eta})
    field = FieldBlock("field", centerline())
    conn = [("robot.x", "field.x"), ("robot.y", "field.y"), ("field.gx", "ctrl.gx"), ("field.gy", "ctrl.gy"),
            ("ctrl.T_R", "robot.T_R"), ("ctrl.T_L", "robot.T_L")]
    conn += [(f"robot.{n}", f"ctrl.{n}") for n in ("x", "y", "theta", "v", "omega")]
    return System("loop", [robot, ctrl, field], conn)


def hand_A(K1, K2, KD1, KD2, eta, v):
    """Centerline linearization by hand: dtheta ~ -(y + theta), |g| = 1 + O(y^2), eta1 ~ 0 (directional)."""
    kv = K1 + (KD1 if eta == 0 else 0.0)
    return np.array([[0, 0, 0, 1, 0],           # xdot = v cos theta
                     [0, 0, v, 0, 0],           # ydot = v sin theta
                     [0, 0, 0, 0, 1],           # thetadot = omega
                     [0, 0, 0, -kv, 0],         # vdot = K1 (|g| - v) cos dth - KD1 eta1 v (eq 19-21)
                     [0, -K2, -K2, 0, -KD2]])   # omegadot = K2 dth - KD2 omega (eq 19-20)


@pytest.mark.parametrize("KD,eta", [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.7, 1.0)])
def test_system_linearization_along_centerline_matches_hand_derivation(KD, eta):
    v = 1.0 if eta == 1.0 else 1.0 / (1.0 + KD)  # steady speed: K1 (1 - v) = KD1 eta1 v
    lin = linearize(paper_loop(KD, eta), at={"robot.y": 0.0, "robot.theta": 0.0, "robot.v": v})
    assert lin.state_labels == ["robot.x", "robot.y", "robot.theta", "robot.v", "robot.omega"]
    np.testing.assert_allclose(lin.A, hand_A(1, 4, KD, KD, eta, v), atol=1e-12)
    np.testing.assert_allclose(lin.xdot, [v, 0, 0, 0, 0], atol=1e-12)  # a motion, not an equilibrium
    assert not lin.is_equilibrium
    assert lin.methods == {"robot": "casadi", "ctrl": "casadi", "field": "casadi"}


def test_analysis_inputs_perturb_a_connected_signal_and_outputs_pick_states():
    lin = linearize(paper_loop(), at={"robot.v": 1 / 3, "robot.y": 0.0, "robot.theta": 0.0},
                    inputs=["robot.T_R", "robot.T_L"], outputs=["robot.y", "ctrl.T_R"])
    assert lin.input_names == ("robot.T_R", "robot.T_L")
    assert lin.input_labels == ["robot_T_R", "robot_T_L"]  # python-control forbids '.' in signal names
    M, I, r, W = 1.0, 0.125, 1.0, 1.0
    B = np.zeros((5, 2))
    B[3] = 1 / (M * r)                              # eq 12: vdot = (T_R + T_L)/(M r)
    B[4] = [W / (2 * r * I), -W / (2 * r * I)]      # omegadot = W/(2 r I) (T_R - T_L)
    np.testing.assert_allclose(lin.B, B, atol=1e-12)
    np.testing.assert_allclose(lin.C[0], [0, 1, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(lin.D[0], [0, 0], atol=1e-12)
    # ctrl.T_R = (M r a_v + 2 r I/W a_w)/2 with a_v = -(K1 + KD1) v_err.. : its row, by finite differences
    model = closed_loop("ddr_dynamic", "sync_dynamic_ddr", centerline(), ctrl_params={"KD1": 2, "KD2": 2})
    x0 = np.array([0.0, 0.0, 0.0, 1 / 3, 0.0])
    k = model.outputs.index("ctrl.T_R")
    h = lambda x: float(np.asarray(model.h(x, [], model.p0))[k, 0])
    fd = [(h(x0 + e) - h(x0 - e)) / 2e-6 for e in np.eye(5) * 1e-6]
    np.testing.assert_allclose(lin.C[1], fd, atol=1e-7)


def test_model_jacobian_equals_finite_differences_at_a_random_state():
    model = closed_loop("ddr_dynamic", "sync_dynamic_ddr", centerline(), ctrl_params={"eta_mode": 1})
    x0 = np.array([0.3, -0.7, 2.1, 0.4, -0.9])
    lin = linearize(model, at=dict(zip(model.states, x0)))
    f = lambda x: np.asarray(model.f(x, [], model.p0)).ravel()
    fd = np.column_stack([(f(x0 + e) - f(x0 - e)) / 2e-6 for e in np.eye(5) * 1e-6])
    np.testing.assert_allclose(lin.A, fd, atol=1e-7)
    assert lin.methods == {model.name: "casadi"}


def test_open_loop_robot_model_with_named_inputs_and_outputs():
    m = cosim.models.get("ddr_kinematic")
    lin = linearize(m, at={"theta": 0.5, "omega_R": 1.0, "omega_L": 1.0}, outputs=["v", "theta"])
    np.testing.assert_allclose(lin.A[1, 2], np.cos(0.5) * 1.0, atol=1e-12)  # d ydot/d theta = v cos theta, v = 1
    np.testing.assert_allclose(lin.D, [[0.5, 0.5], [0, 0]], atol=1e-12)    # v = r/2 (wR + wL) (eq 8)
    assert lin.input_labels == ["omega_R", "omega_L"] and lin.output_labels == ["v", "theta"]


def test_at_a_time_along_a_simulated_trajectory():
    loop = paper_loop()
    res = simulate(loop, Settings(stop_time=2.0, step=0.01, fused=True))
    lin = linearize(loop, at=1.5, trajectory=res)
    row = operating_point(res, 1.5)
    assert lin.time == 1.5
    assert lin.operating_point["robot.theta"] == pytest.approx(row["robot.theta"])
    direct = linearize(loop, at={n: row[n] for n in lin.state_labels})
    np.testing.assert_allclose(lin.A, direct.A, atol=1e-14)


def test_hand_composed_loop_and_system_flatten_agree():
    model = closed_loop("ddr_dynamic", "sync_dynamic_ddr", centerline(), ctrl_params={"KD1": 2, "KD2": 2})
    at = {"robot.x": 0.2, "robot.y": -0.4, "robot.theta": 1.0, "robot.v": 0.3, "robot.omega": 0.2}
    np.testing.assert_allclose(linearize(model, at=at).A, linearize(paper_loop(), at=at).A, atol=1e-12)


def test_errors_name_the_variable():
    loop = paper_loop()
    with pytest.raises(LinearizationError, match="'robot.thet'.*did you mean 'robot.theta'"):
        linearize(loop, at={"robot.thet": 0.0})
    with pytest.raises(LinearizationError, match="analysis input 'robot.T_X'"):
        linearize(loop, inputs=["robot.T_X"])
    with pytest.raises(LinearizationError, match="needs trajectory"):
        linearize(loop, at=3.0)
    df = cvodes(closed_loop("ddr_dynamic", "sync_dynamic_ddr", centerline()), 1.0, samples=11)
    with pytest.raises(LinearizationError, match="outside the trajectory"):
        linearize(loop, at=5.0, trajectory=df)
