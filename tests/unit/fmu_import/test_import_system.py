"""FMU blocks in a System with native blocks, stepped by the master."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.blocks.field_block import FieldBlock
from cosim.blocks.fmu_block import FMUBlock
from cosim.blocks.model_block import ModelBlock
from cosim.blocks.signals import Constant, Gain, Sum
from cosim.errors import RollbackError
from cosim.simulate import Settings, simulate
from cosim.system import System

START = {"x": 0.0, "y": -1.0, "theta": np.pi / 2}  # paper 7.2 on the centerline field


def centerline() -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    return ca.Function("centerline", [x, y], [-x + 0.5 * y**2, 1.0 + 0 * x, -y])


def loop(robot) -> System:
    field = FieldBlock("field", centerline())
    ctrl = ModelBlock("ctrl", "sync_kinematic_ddr", params={"K1": 1.0, "K2": 4.0})
    conns = [("robot.x", "field.x"), ("robot.y", "field.y"), ("robot.x", "ctrl.x"), ("robot.y", "ctrl.y"),
             ("robot.theta", "ctrl.theta"), ("field.gx", "ctrl.gx"), ("field.gy", "ctrl.gy"),
             ("ctrl.omega_R", "robot.omega_R"), ("ctrl.omega_L", "robot.omega_L")]
    return System("loop", [robot, field, ctrl], conns)


def fmu_robot(fmus, nsub: int = 2) -> FMUBlock:
    return FMUBlock("robot", fmus["ddr"], params={"r": 1.0, "W": 1.0, "nsub": nsub}, start=START)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss_seidel"])
def test_fmu_plant_loop_matches_native_loop(fmus, algorithm):
    settings = Settings(stop_time=3.0, step=0.01, algorithm=algorithm, compiled=False)
    ours = simulate(loop(fmu_robot(fmus)), settings)
    native = simulate(loop(ModelBlock("robot", "ddr_kinematic", start=START, substeps=2)), settings)
    assert ours.completed and native.completed
    for v in ("x", "y", "theta"):
        np.testing.assert_allclose(ours[f"robot.{v}"], native[f"robot.{v}"], rtol=0, atol=1e-12, err_msg=v)
    assert abs(ours["robot.y"].iloc[-1]) < 0.05  # converged onto the centerline


def test_variable_step_rolls_back_the_fmu(fmus):
    settings = Settings(stop_time=1.0, step=0.2, algorithm="variable", rtol=1e-4, atol=1e-6)
    ours = simulate(loop(fmu_robot(fmus, nsub=1)), settings)
    native = simulate(loop(ModelBlock("robot", "ddr_kinematic", start=START)), settings)
    assert ours.statistics["rejected"] > 0
    assert ours.statistics == native.statistics
    np.testing.assert_allclose(ours.frame[["robot.x", "robot.y", "robot.theta"]].to_numpy(),
                               native.frame[["robot.x", "robot.y", "robot.theta"]].to_numpy(), atol=1e-12)


def test_variable_step_names_the_fmu_without_rollback(fmus):
    system = System("s", [FMUBlock("osc", fmus["casadi_osc"]), Constant("force", {"F": 0.0})],
                    [("force.F", "osc.F")])
    with pytest.raises(RollbackError, match="'osc'"):
        simulate(system, Settings(stop_time=1.0, step=0.1, algorithm="variable"))


def test_model_exchange_fmu_in_a_system_keeps_its_events_and_log(fmus):
    system = System("s", [FMUBlock("ball", fmus["bouncing_ball"], logging=True), Gain("double", 2.0)],
                    [("ball.h", "double.u")])
    result = simulate(system, Settings(stop_time=2.0, step=0.01, compiled=False))
    np.testing.assert_array_equal(result["double.y"], 2 * result["ball.h"])  # Gain feeds through
    assert list(result["ball.bounces"].iloc[[0, 50, 120, 200]]) == [0, 1, 2, 4]
    log = result.log_frame()
    bounces = log[(log.block == "ball") & (log.category == "logEvents")]
    assert len(bounces) == 4 and bounces.time.iloc[0] == pytest.approx(np.sqrt(2 / 9.81), abs=1e-11)


def test_algebraic_loop_through_a_feedthrough_fmu(fmus):
    # ft.y = g * ft.u1 with ft.u1 = 1 - 0.5 * ft.y  ->  y = g / (1 + 0.5 g)
    system = System("s", [FMUBlock("ft", fmus["feedthrough"], params={"gain": 0.8}), Constant("one", 1.0),
                          Gain("half", 0.5), Sum("sum", "+-")],
                    [("one.y", "sum.u1"), ("half.y", "sum.u2"), ("sum.y", "ft.u1"), ("ft.y", "half.u")])
    assert system.describe_loops()
    result = simulate(system, Settings(stop_time=0.2, step=0.1, compiled=False))
    np.testing.assert_allclose(result["ft.y"], 0.8 / 1.4, rtol=1e-9)


def test_boolean_and_string_outputs_are_recorded(fmus):
    system = System("s", [FMUBlock("dq", fmus["dahlquist"], params={"k": 0.0}, start={"x": 0.25}),
                          Constant("u", -1.0)], [("u.y", "dq.u")])
    result = simulate(system, Settings(stop_time=0.5, step=0.1, compiled=False))
    assert list(result["dq.sign"]) == ["+", "+", "+", "-", "-", "-"]
    assert list(result["dq.positive"]) == [True, True, True, False, False, False]
    np.testing.assert_allclose(result["dq.x"], 0.25 - result["time"], atol=1e-12)


def impact_times(e: float, g: float = 9.81, v_min: float = 0.1) -> np.ndarray:
    """Impacts of the ball dropped from 1 m; it rests after the first rebound slower than v_min."""
    t, v = np.sqrt(2 / g), np.sqrt(2 * g)
    times = [t]
    while e * v >= v_min:
        v *= e
        t += 2 * v / g
        times.append(t)
    return np.array(times)


def test_two_model_exchange_instances_of_one_fmu(fmus):
    balls = [FMUBlock(name, fmus["bouncing_ball"], params={"e": e}) for name, e in (("soft", 0.5), ("hard", 0.8))]
    result = simulate(System("pair", balls), Settings(stop_time=2.0, step=0.01, compiled=False))
    for name, e in (("soft", 0.5), ("hard", 0.8)):
        expected = np.searchsorted(impact_times(e), result["time"].to_numpy() + 1e-12, side="right")
        np.testing.assert_array_equal(result[f"{name}.bounces"], expected, err_msg=name)
    assert result["soft.bounces"].iloc[-1] == 6 and result["soft.h"].iloc[-1] == 0.0  # at rest
    assert result["hard.bounces"].iloc[-1] == 3
