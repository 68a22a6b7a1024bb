"""The compiled Jacobi loop for native blocks plus FMI 2 CS FMUs gives the Python master's Result."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.blocks.field_block import FieldBlock
from cosim.blocks.fmu_block import FMUBlock, FMUError
from cosim.blocks.fmu_loop import fmu_loop_unsupported, run_fmu_loop
from cosim.blocks.model_block import ModelBlock
from cosim.blocks.signals import Constant, Gain, TimeTable
from cosim.simulate import Settings, simulate
from cosim.system import System

from test_import_system import START, loop


def robot(fmus, **params) -> FMUBlock:
    return FMUBlock("robot", fmus["ddr"], params={"r": 1.0, "W": 1.0, **params}, start=START)


def test_loop_result_equals_python_master(fmus):
    system = loop(robot(fmus, nsub=3))
    settings = Settings(stop_time=2.0, step=0.01)
    assert fmu_loop_unsupported(system) is None
    ours = run_fmu_loop(system, settings)
    ref = simulate(system, settings.model_copy(update={"compiled": False}))
    assert list(ours.frame.columns) == list(ref.frame.columns) and len(ours.frame) == 201
    np.testing.assert_allclose(ours.frame.to_numpy(), ref.frame.to_numpy(), rtol=0, atol=1e-12)
    assert ours.completed and ours.statistics == {"steps": 200}


def test_fmi3_cs_in_the_loop_equals_python_master_and_fmi2(fmus):
    robot3 = FMUBlock("robot", fmus["ddr3"], params={"r": 1.0, "W": 1.0, "nsub": 3}, start=START)
    system = loop(robot3)
    settings = Settings(stop_time=2.0, step=0.01)
    assert fmu_loop_unsupported(system) is None
    ours = run_fmu_loop(system, settings)
    ref = simulate(system, settings.model_copy(update={"compiled": False}))
    np.testing.assert_allclose(ours.frame.to_numpy(), ref.frame.to_numpy(), rtol=0, atol=1e-12)
    fmi2 = run_fmu_loop(loop(robot(fmus, nsub=3)), settings)  # the same C model compiled as FMI 2.0
    np.testing.assert_allclose(ours.frame.to_numpy(), fmi2.frame.to_numpy(), rtol=0, atol=1e-12)
    assert ours.completed and len(ours.frame) == 201


def test_two_fmus_and_fmu_to_fmu_connections(fmus):
    a, b = robot(fmus), FMUBlock("twin", fmus["ddr"], params={"r": 0.5, "W": 1.0})
    ctrl = ModelBlock("ctrl", "sync_kinematic_ddr")
    field = FieldBlock("field", ca.Function("f", [x := ca.SX.sym("x"), y := ca.SX.sym("y")], [x, 1 + 0 * x, -y]))
    conns = [("robot.x", "field.x"), ("robot.y", "field.y"), ("robot.x", "ctrl.x"), ("robot.y", "ctrl.y"),
             ("robot.theta", "ctrl.theta"), ("field.gx", "ctrl.gx"), ("field.gy", "ctrl.gy"),
             ("ctrl.omega_R", "robot.omega_R"), ("ctrl.omega_L", "robot.omega_L"),
             ("robot.theta", "twin.omega_R")]  # an FMU input from another FMU
    system = System("pair", [a, field, ctrl, b], conns)
    settings = Settings(stop_time=1.0, step=0.01)
    ours = run_fmu_loop(system, settings)
    ref = simulate(system, settings.model_copy(update={"compiled": False}))
    np.testing.assert_allclose(ours.frame.to_numpy(), ref.frame.to_numpy(), rtol=0, atol=1e-12)
    assert ours["twin.theta"].iloc[-1] != 0.0


def test_fmu_error_names_block_function_and_time(fmus):
    system = System("s", [robot(fmus), Constant("w", {"omega_R": 3e13, "omega_L": 3e13})],
                    [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L")])
    settings = Settings(stop_time=1.0, step=0.01)
    ours = run_fmu_loop(system, settings)  # the run stops, keeping its rows, as the Python master does
    assert ours.stopped.startswith("FMU block 'robot': fmi2DoStep returned Error at t=0.03: state 1 left")
    ref = simulate(system, settings.model_copy(update={"compiled": False}))
    assert ref.stopped == ours.stopped and len(ours.frame) == len(ref.frame) == 4  # t = 0 .. 0.03
    np.testing.assert_allclose(ours.frame.to_numpy(), ref.frame.to_numpy(), rtol=0, atol=1e-12)
    assert ours.messages[-1].block == "robot" and ours.messages[-1].category == "error"


def test_a_failing_initialize_frees_the_fmus_already_opened(fmus):
    opened = []

    class Tracked(FMUBlock):
        def initialize(self, info):
            opened.append(super().initialize(info))
            return opened[-1]

    class Broken(FMUBlock):
        def initialize(self, info):
            raise RuntimeError("initialize of 'twin' failed")

    a = Tracked("robot", fmus["ddr"], params={"r": 1.0, "W": 1.0}, start=START)
    b = Broken("twin", fmus["ddr"], params={"r": 1.0, "W": 1.0})
    system = System("pair", [a, b, Constant("w", {"omega_R": 1.0, "omega_L": 1.0})],
                    [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L"),
                     ("w.omega_R", "twin.omega_R"), ("w.omega_L", "twin.omega_L")])
    for compiled in (True, False):  # the C loop and System.start
        opened.clear()
        with pytest.raises(RuntimeError, match="initialize of 'twin' failed"):
            simulate(system, Settings(stop_time=0.1, step=0.01, compiled=compiled))
        assert len(opened) == 1 and not opened[0].instance.alive


def test_non_finite_value_stops_like_the_python_master(fmus):
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    field = FieldBlock("field", ca.Function("f", [x, y], [x, ca.sqrt(0.3 - x), -y]))  # NaN once x > 0.3
    ctrl = ModelBlock("ctrl", "sync_kinematic_ddr")
    system = System("s", [robot(fmus), field, ctrl], loop(robot(fmus)).connections)
    settings = Settings(stop_time=5.0, step=0.01)
    ours = run_fmu_loop(system, settings)
    ref = simulate(system, settings.model_copy(update={"compiled": False}))
    assert ours.stopped == ref.stopped and "variable 'gx' = nan is not finite at t=" in ours.stopped
    assert len(ours.frame) == len(ref.frame) < 501
    np.testing.assert_allclose(ours.frame.to_numpy(), ref.frame.to_numpy(), rtol=0, atol=1e-12)


def test_a_feedthrough_chain_of_fmus_runs_in_the_loop_as_in_python(fmus):
    """FMU outputs with direct feedthrough may feed other FMUs: each row sets an FMU's inputs after the
    FMUs whose feedthrough outputs it reads (robot -> first -> second -> robot here, the blocks listed
    out of that order), the same arithmetic as the Python master's."""
    first = FMUBlock("first", fmus["feedthrough"], params={"gain": 0.5})
    second = FMUBlock("second", fmus["feedthrough"], params={"gain": -2.0})
    system = System("chain", [second, robot(fmus), first, Constant("c", {"v": 0.25})], [
        ("robot.theta", "first.u1"), ("c.v", "first.u2"), ("first.y", "second.u1"), ("robot.x", "second.u2"),
        ("second.y", "robot.omega_R"), ("first.w", "robot.omega_L")])
    assert fmu_loop_unsupported(system) is None
    settings = Settings(stop_time=2.0, step=0.01)
    ours = run_fmu_loop(system, settings)
    ref = simulate(system, settings.model_copy(update={"compiled": False}))
    assert list(ours.frame.columns) == list(ref.frame.columns) and len(ours.frame) == 201
    np.testing.assert_array_equal(ours.frame.to_numpy(), ref.frame.to_numpy())
    theta = ref["robot.theta"].to_numpy()
    np.testing.assert_allclose(ref["second.y"], -2.0 * 0.5 * theta, rtol=0, atol=1e-15)  # y = gain u1, chained
    np.testing.assert_allclose(ref["first.w"], 0.25 * theta, rtol=0, atol=1e-15)  # w = u1 u2
    assert np.ptp(theta) > 0.1  # the chain drives the robot


def test_fmu_feedthrough_into_native_blocks_runs_in_the_loop_as_in_python(fmus):
    """FMU -> native -> FMU through feedthrough (robot -> first -> gain -> second -> robot): the native
    blocks are evaluated again once the FMU outputs they read are in, and the FMU that reads the gain
    comes after that; a native plant whose outputs are its states (no feedthrough) fed by an FMU
    controller with feedthrough needs no second evaluation before the controller."""
    first = FMUBlock("first", fmus["feedthrough"], params={"gain": 0.5})
    second = FMUBlock("second", fmus["feedthrough"], params={"gain": -2.0})
    chain = System("chain", [second, robot(fmus), Gain("g", 3.0), first, Constant("c", {"v": 0.25})], [
        ("robot.theta", "first.u1"), ("c.v", "first.u2"), ("first.y", "g.u"), ("g.y", "second.u1"),
        ("c.v", "second.u2"), ("second.y", "robot.omega_R"), ("first.w", "robot.omega_L")])
    ctrl = FMUBlock("ctrl", fmus["feedthrough"], params={"gain": -1.5})
    plant = System("plant", [ctrl, ModelBlock("robot", "ddr_kinematic", start=START)], [
        ("robot.theta", "ctrl.u1"), ("robot.x", "ctrl.u2"), ("ctrl.y", "robot.omega_R"), ("ctrl.w", "robot.omega_L")])
    settings = Settings(stop_time=2.0, step=0.01)
    for system in (chain, plant):
        assert fmu_loop_unsupported(system) is None
        ours = run_fmu_loop(system, settings)
        ref = simulate(system, settings.model_copy(update={"compiled": False}))
        assert list(ours.frame.columns) == list(ref.frame.columns) and len(ours.frame) == 201
        np.testing.assert_array_equal(ours.frame.to_numpy(), ref.frame.to_numpy())
    theta = ref["robot.theta"].to_numpy()
    np.testing.assert_allclose(ref["ctrl.y"], -1.5 * theta, rtol=0, atol=1e-15)
    assert np.ptp(theta) > 0.1


@pytest.mark.parametrize("make, reason", [
    (lambda f: System("s", [FMUBlock("ball", f["bouncing_ball"], integrator="bdf"), Gain("g", 1.0)],
                      [("ball.h", "g.u")]),
     "model-exchange FMU block 'ball' integrates with 'bdf' (the compiled loop integrates with RK4)"),
    (lambda f: System("s", [FMUBlock("ft", f["feedthrough"])], inputs=["ft.u1"]), "external inputs"),
    (lambda f: System("s", [FMUBlock("ft", f["feedthrough"]), Gain("g", 1.0), Constant("c", {"v": 1.0})],
                      [("ft.y", "g.u"), ("g.y", "ft.u1"), ("c.v", "ft.u2")]),
     "the FMUs' direct-feedthrough outputs and inputs form an algebraic loop"),
    (lambda f: System("s", [FMUBlock("a", f["feedthrough"]), FMUBlock("b", f["feedthrough"]), Constant("c", {"v": 1.0})],
                      [("a.y", "b.u1"), ("b.y", "a.u1"), ("c.v", "a.u2"), ("c.v", "b.u2")]),
     "the FMUs' direct-feedthrough outputs and inputs form an algebraic loop"),
    (lambda f: System("s", [FMUBlock("dq", f["dahlquist"])]),
     "'dq' has outputs other than scalar Real (Float64), Integer (Int32) and Boolean ones"),
    (lambda f: System("s", [FMUBlock("t", f["types3"])]),
     "'t' has outputs other than scalar Real (Float64), Integer (Int32) and Boolean ones"),
    (lambda f: System("s", [FMUBlock("a", f["sampler"]), FMUBlock("b", f["sampler"])], [("a.events", "b.n")]),
     "'b' has connected inputs other than scalar Real (Float64) ones"),
    (lambda f: System("s", [TimeTable("u", {"time": [0.0, 1.0], "g": [1.0, 2.0]}, interpolation="previous"),
                            FMUBlock("s", f["sampler"]), Gain("k", 1.0)], [("u.g", "s.g"), ("s.x", "k.u")]),
     "model-exchange FMU block 's': its discrete inputs' sources and the outputs other blocks read are evaluated "
     "around its input events"),
])
def test_unsupported_systems_say_why(fmus, make, reason):
    system = make(fmus)
    assert reason in fmu_loop_unsupported(system)
    with pytest.raises(ValueError, match="cannot run in the compiled FMU loop"):
        run_fmu_loop(system, Settings(stop_time=1.0, step=0.1))


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss_seidel", "variable"])
def test_an_exception_in_a_step_frees_the_fmu_instances(fmus, algorithm):
    from cosim.blocks.base import Block, Port

    opened = []

    class Tracked(FMUBlock):
        def initialize(self, info):
            opened.append(super().initialize(info))
            return opened[-1]

    class Fails(Block):
        def __init__(self):
            super().__init__("fails", [Port("u")], [Port("y")], can_rollback=True)

        def initialize(self, info):
            return 0.0

        def outputs_at(self, t, state, inputs):
            return {"y": 0.0}

        def advance(self, t, h, state, inputs):
            if t >= 0.02:
                raise ValueError("block 'fails' broke at t=0.02")
            return state

    plant = Tracked("robot", fmus["ddr"], params={"r": 1.0, "W": 1.0}, start=START)
    system = System("s", [plant, Fails(), Constant("w", {"omega_R": 1.0, "omega_L": 1.0})],
                    [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L"), ("robot.x", "fails.u")])
    with pytest.raises(ValueError, match="block 'fails' broke"):
        simulate(system, Settings(stop_time=1.0, step=0.01, algorithm=algorithm))
    assert len(opened) == 1 and not opened[0].instance.alive


def test_an_fmu_error_in_the_python_master_stops_the_run_with_its_rows(fmus):
    system = System("s", [robot(fmus), Constant("w", {"omega_R": 3e13, "omega_L": 3e13})],
                    [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L")])
    for algorithm in ("gauss_seidel", "variable"):
        result = simulate(system, Settings(stop_time=1.0, step=0.01, algorithm=algorithm))
        assert result.stopped.startswith("FMU block 'robot': fmi2DoStep returned Error at t=0.0"), algorithm
        assert len(result.frame) >= 1 and np.isfinite(result.frame.to_numpy(dtype=float)).all()


def test_without_a_c_compiler_the_default_path_falls_back_to_the_python_loop(fmus, monkeypatch, tmp_path):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))  # empty: the loop must be compiled
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    system = loop(robot(fmus))
    settings = Settings(stop_time=0.2, step=0.01)
    assert fmu_loop_unsupported(system) is None
    ours = simulate(system, settings)
    ref = simulate(system, settings.model_copy(update={"compiled": False}))
    assert ours.completed and len(ours.frame) == 21
    np.testing.assert_allclose(ours.frame.to_numpy(), ref.frame.to_numpy(), rtol=0, atol=0)
    note = ours.messages[0]
    assert note.category == "warning" and "no-such-cc" in note.text and "Python Jacobi loop" in note.text


@pytest.mark.parametrize("algorithm, expected", [("jacobi", {1}), ("variable", {0})])
def test_no_set_fmu_state_prior_is_false_when_the_run_may_roll_back(fmus, algorithm, expected):
    flags = []

    class Recording(FMUBlock):
        def initialize(self, info):
            run = super().initialize(info)
            do_step = run.instance._do_step

            def recorded(c, t, h, no_set):
                flags.append(no_set)
                return do_step(c, t, h, no_set)

            run.instance._do_step = recorded
            return run

    plant = Recording("robot", fmus["ddr"], params={"r": 1.0, "W": 1.0}, start=START)
    system = System("s", [plant, Constant("w", {"omega_R": 1.0, "omega_L": 0.5})],
                    [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L")])
    result = simulate(system, Settings(stop_time=0.1, step=0.01, algorithm=algorithm, compiled=False))
    assert result.completed and flags and set(flags) == expected
