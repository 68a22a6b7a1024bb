"""Model-exchange FMUs in the compiled C loop (cosim/blocks/me_engine.c inside run_fmu_loop):
every row, column and event equal to the Python block loop running the pure-Python integrator
(MEIntegrator without the C engine), and close to fmpy.simulate_fmu on the same FMU: state
events (bouncing ball), time and step events (staircase), termination in an event update,
discrete inputs set in input events, a closed loop with native blocks, and FMI call failures."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from fmpy import simulate_fmu

import cosim.blocks.fmu_me as fmu_me
from cosim.blocks.fmu_block import FMUBlock
from cosim.blocks.fmu_loop import fmu_loop_unsupported, run_fmu_loop
from cosim.blocks.signals import Constant, Gain, TimeTable
from cosim.simulate import Settings, simulate
from cosim.system import System

from test_import_me import bounce_times
from test_import_system import START, loop


def python_loop(system: System, settings: Settings, monkeypatch: pytest.MonkeyPatch):
    """The Python block loop with the pure-Python model-exchange integrator (no C engine)."""
    with monkeypatch.context() as m:
        m.setattr(fmu_me, "engine", lambda: None)
        return simulate(system, settings.model_copy(update={"compiled": False}))


def both(system: System, settings: Settings, monkeypatch: pytest.MonkeyPatch):
    assert fmu_loop_unsupported(system) is None
    ours, ref = run_fmu_loop(system, settings), python_loop(system, settings, monkeypatch)
    assert list(ours.frame.columns) == list(ref.frame.columns)
    np.testing.assert_array_equal(ours.frame.to_numpy(dtype=float), ref.frame.to_numpy(dtype=float))
    assert ours.events == ref.events and ours.stopped == ref.stopped
    assert [(m.time, m.text) for m in ours.messages] == [(m.time, m.text) for m in ref.messages]
    return ours


@pytest.mark.parametrize("fmu", ["bouncing_ball", "bouncing_ball3"])
def test_state_events_match_the_python_loop_and_fmpy(fmus, fmu, monkeypatch):
    ours = both(System("s", [FMUBlock("ball", fmus[fmu], logging=True)]), Settings(stop_time=2.0, step=0.01),
                monkeypatch)
    times = [t for t, kind in ours.events["ball"]]
    assert [kind for _, kind in ours.events["ball"]] == ["state"] * 4
    np.testing.assert_allclose(times, bounce_times(4), rtol=0, atol=1e-11)  # RK4 is exact on parabolas
    bounces = [m for m in ours.messages if m.category == "logEvents"]
    np.testing.assert_allclose([m.time for m in bounces], bounce_times(4), rtol=0, atol=1e-11)  # the engine's time
    ref = simulate_fmu(str(fmus[fmu]), stop_time=2.0, output_interval=0.01, relative_tolerance=1e-12,
                       output=["h", "bounces"], record_events=False)
    np.testing.assert_allclose(ours["ball.h"], ref["h"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ours["ball.bounces"], ref["bounces"])
    assert ours.frame["ball.bounces"].dtype == np.int64


def test_time_and_step_events_match_the_python_loop_and_fmpy(fmus, monkeypatch):
    block = FMUBlock("stairs", fmus["staircase"], params={"height": 2.0})
    ours = both(System("s", [block]), Settings(stop_time=2.0, step=0.01), monkeypatch)
    assert ours.events["stairs"] == [(0.5, "time"), (0.73, "step"), (1.0, "time"), (1.5, "time"), (2.0, "time")]
    names = ["x", "y", "count", "step_events"]
    ref = simulate_fmu(str(fmus["staircase"]), stop_time=2.0, output_interval=0.01, output=names,
                       start_values={"height": 2.0}, record_events=False)
    for name in names:
        np.testing.assert_allclose(ours[f"stairs.{name}"], ref[name], rtol=0, atol=1e-12, err_msg=name)
    assert ours["stairs.x"].iloc[-1] == pytest.approx(2.0 * (0 + 1 + 2 + 3) * 0.5, abs=1e-12)


def test_time_events_inside_a_long_step_with_substeps(fmus, monkeypatch):
    block = FMUBlock("stairs", fmus["staircase"], params={"period": 0.3, "t_step": 10.0}, substeps=3)
    ours = both(System("s", [block]), Settings(stop_time=2.0, step=1.0), monkeypatch)
    assert [round(t, 12) for t, _ in ours.events["stairs"]][:3] == [0.3, 0.6, 0.9]
    assert ours["stairs.count"].tolist() == [0, 3, 6]
    assert ours["stairs.x"].iloc[1] == pytest.approx(0.3 * (1 + 2) + 0.1 * 3, abs=1e-12)


@pytest.mark.parametrize("fmu", ["terminator", "terminator3"])
def test_termination_in_an_event_update_ends_the_compiled_run(fmus, fmu, monkeypatch):
    ours = both(System("s", [FMUBlock("p", fmus[fmu], kind="me")]), Settings(stop_time=1.0, step=0.1), monkeypatch)
    assert ours.completed and ours.events["p"] == [(0.55, "time")]
    np.testing.assert_allclose(ours["time"], [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.55], rtol=0, atol=1e-15)
    rk4 = 1 + (z := -0.05) + z**2 / 2 + z**3 / 6 + z**4 / 24  # one RK4 step of der(x) = -0.5 x, h = 0.1
    half = 1 + (z := -0.025) + z**2 / 2 + z**3 / 6 + z**4 / 24
    np.testing.assert_allclose(ours["p.x"], [*(rk4 ** np.arange(6)), rk4**5 * half], rtol=1e-14)
    assert [m.text for m in ours.messages if m.category == "info"] == ["FMU block 'p' ended the simulation at t=0.55"]


@pytest.mark.parametrize("fmu", ["sampler", "sampler3"])
@pytest.mark.parametrize("table_first", [True, False])
def test_discrete_inputs_from_a_native_block_are_set_in_input_events(fmus, fmu, table_first, monkeypatch):
    table = TimeTable("u", {"time": [0.0, 0.3, 1.0], "g": [1.0, 3.0, 3.0]}, interpolation="previous")
    blocks = [table, FMUBlock("s", fmus[fmu])]
    system = System("s", blocks if table_first else blocks[::-1], [("u.g", "s.g")])
    ours = both(system, Settings(stop_time=1.0, step=0.1), monkeypatch)
    t = ours["time"].to_numpy()
    np.testing.assert_allclose(ours["s.x"], np.where(t <= 0.3, t, 0.3 + 3.0 * (t - 0.3)), rtol=0, atol=1e-14)
    assert [(round(te, 12), kind) for te, kind in ours.events["s"]] == [(0.3, "input")]
    # the initial event iteration, then the input event: counted in the row at 0.3 when the Python
    # loop reads the FMU after the table (or when the output depends on g, as in sampler3)
    after = table_first or fmu == "sampler3"
    assert ours["s.events"].tolist() == [1, 1, 1] + [2 if after else 1] + [2] * 7
    signal = np.array([(0.0, 1.0), (0.3, 1.0), (0.3, 3.0), (1.0, 3.0)], dtype=[("time", float), ("g", float)])
    ref = simulate_fmu(str(fmus[fmu]), stop_time=1.0, output_interval=0.1, input=signal, output=["x", "y"],
                       record_events=False, relative_tolerance=1e-10)
    np.testing.assert_allclose(ours["s.x"], ref["x"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours["s.y"], ref["y"], rtol=0, atol=1e-9)


def test_me_plant_in_a_closed_loop_matches_the_python_loop_and_its_cs_twin(fmus, monkeypatch):
    def robot(kind):
        return FMUBlock("robot", fmus["ddr"], kind=kind, params={"r": 1.0, "W": 1.0}, start=START)

    settings = Settings(stop_time=2.0, step=0.01)
    ours = both(loop(robot("me")), settings, monkeypatch)
    cs = run_fmu_loop(loop(robot("cs")), settings)  # the FMU's own doStep: one RK4 step per step too
    np.testing.assert_allclose(ours.frame.to_numpy(), cs.frame.to_numpy(), rtol=0, atol=1e-13)
    assert ours["robot.y"].iloc[-1] == pytest.approx(cs["robot.y"].iloc[-1], abs=1e-14)


def test_an_output_fed_through_only_from_unconnected_inputs_may_feed_a_native_block(fmus, monkeypatch):
    # y = gain * u1 and u1 is unconnected (it keeps its start value), so y is read before the step
    block = FMUBlock("ft", fmus["feedthrough"], params={"gain": 2.0}, inputs={"u1": 1.5})
    system = System("s", [block, Constant("c", {"v": 2.0}), Gain("g", 3.0)], [("c.v", "ft.u2"), ("ft.y", "g.u")])
    ours = both(system, Settings(stop_time=0.5, step=0.1), monkeypatch)
    assert ours.completed and len(ours.frame) == 6
    np.testing.assert_allclose(ours["g.y"], 3.0 * ours["ft.y"], rtol=1e-15)
    np.testing.assert_allclose(ours["ft.y"], 3.0, rtol=1e-15)  # y = gain * u1


@pytest.mark.parametrize("compiled", [True, False])
def test_a_failing_fmi_call_in_the_engine_names_the_function_and_keeps_the_rows(fmus, compiled):
    broken = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t)

    class Failing(FMUBlock):
        def initialize(self, info):
            run = super().initialize(info)
            real = ctypes.cast(run.me.native.fn[fmu_me.ENGINE_FUNCTIONS[2].index("fmi2GetDerivatives")],
                               broken)

            def derivatives(c, dx, nx):
                return 3 if run.me.native.t_inst > 0.25 else real(c, dx, nx)

            self._keep = broken(derivatives)
            run.me.native.fn[3] = ctypes.cast(self._keep, ctypes.c_void_p).value
            return run

    result = simulate(System("s", [Failing("ball", fmus["bouncing_ball"])]),
                      Settings(stop_time=1.0, step=0.1, compiled=compiled))
    assert result.stopped.startswith("FMU block 'ball': fmi2GetDerivatives returned Error at t=0.3")
    assert len(result.frame) == 3 and result["time"].iloc[-1] == pytest.approx(0.2)
    assert math.isclose(result["ball.h"].iloc[-1], 1 - 9.81 / 2 * 0.04, abs_tol=1e-12)
