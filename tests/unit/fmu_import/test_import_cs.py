"""Co-simulation FMUs as blocks: results vs fmpy.simulate_fmu, values by name, instances, state, errors."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.blocks.base import LogMessage, PortType, RollbackError, RunInfo
from cosim.blocks.fmu_block import FMUBlock, FMUError, load_fmu


def run(block: FMUBlock, h: float, n: int, inputs=None, state=None, t0: float = 0.0):
    """Step ``block`` n times from t0; the (n+1, ny) Real outputs at the communication points."""
    inputs = inputs or {}
    state = state if state is not None else block.initialize(RunInfo(t0=t0, stop_time=t0 + n * h, step=h))
    reals = [k for k, p in block.outputs.items() if p.type is PortType.REAL]
    rows = [[block.outputs_at(t0, state, inputs)[k] for k in reals]]
    for i in range(n):
        state = block.advance(t0 + i * h, h, state, inputs)
        y = block.outputs_at(t0 + (i + 1) * h, state, inputs)
        rows.append([y[k] for k in reals])
    return np.array(rows), state


def rk4_power(z: float, n: int) -> float:
    """x(n steps)/x0 of RK4 on x' = lambda x with lambda*dt = z."""
    return (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** n


DAHLQUIST = pytest.mark.parametrize("fmu", ["dahlquist", "dahlquist3"])  # FMI 2.0 and FMI 3.0 builds


@DAHLQUIST
def test_dahlquist_matches_fmpy_and_exact_solution(fmus, fmu):
    block = FMUBlock("dq", fmus[fmu], params={"k": -2.0, "nsub": 8}, start={"x": 1.5})
    ours, state = run(block, 0.01, 100)
    ref = simulate_fmu(str(fmus[fmu]), stop_time=1.0, output_interval=0.01, output=["x"],
                       start_values={"k": -2.0, "nsub": 8, "x": 1.5})
    assert len(ref) == 101
    np.testing.assert_allclose(ours[:, 0], ref["x"], rtol=1e-14, atol=0)
    np.testing.assert_allclose(ours[:, 0], 1.5 * np.exp(-2.0 * np.linspace(0, 1, 101)), rtol=1e-10)
    np.testing.assert_allclose(ours[:, 0], 1.5 * rk4_power(-2.0 * 0.01 / 8, 8 * np.arange(101)), rtol=1e-12)
    block.terminate(state)


@DAHLQUIST
def test_ports_parameters_and_types(fmus, fmu):
    block = FMUBlock("dq", fmus[fmu], params={"label": "first", "nsub": 2}, inputs={"u": 0.5})
    assert list(block.inputs) == ["u"] and block.inputs["u"].default == 0.5
    assert block.outputs["positive"].type is PortType.BOOLEAN and block.outputs["sign"].type is PortType.STRING
    assert block.parameters["nsub"].type is PortType.INTEGER and block.parameters["nsub"].value == 2
    assert block.parameters["label"].value == "first"
    assert block.parameters["k"].value == -1.0  # the FMU's own start value
    assert block.can_rollback and not block.provides_directional_derivatives
    state = block.initialize(RunInfo(0.0, 1.0, 0.1))
    y = block.outputs_at(0.0, state, {"u": 0.5})
    assert y == {"x": 1.0, "positive": True, "sign": "+"}
    assert isinstance(y["positive"], bool)
    inst = state.instance  # String parameter went in: read it back through the same buffers
    vr, buf = inst.buffers("String", [block.variables["label"].valueReference])
    inst.get("String", vr, buf)
    assert buf[0] == b"first"
    block.terminate(state)


def test_boolean_output_follows_state(fmus):
    block = FMUBlock("dq", fmus["dahlquist"], params={"k": 0.0}, start={"x": 0.2})
    state = block.initialize(RunInfo(0.0, 1.0, 0.1))
    assert block.outputs_at(0.0, state, {"u": -1.0})["positive"] is True
    state = block.advance(0.0, 0.5, state, {"u": -1.0})
    y = block.outputs_at(0.5, state, {"u": -1.0})
    assert y["positive"] is False and y["sign"] == "-" and y["x"] == pytest.approx(-0.3, abs=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    ({"params": {"kk": 1.0}}, "no parameter 'kk'; did you mean 'k'"),
    ({"params": {"nsubs": 1}}, "did you mean 'nsub'"),
    ({"start": {"xx": 1.0}}, "did you mean 'x'"),
    ({"start": {"k": 1.0}}, "set parameters with params="),
    ({"inputs": {"uu": 1.0}}, "no input 'uu'; did you mean 'u'"),
    ({"params": {"k": "fast"}}, "variable 'k' expects a Real value, got 'fast'"),
    ({"kind": "me"}, "kind 'me' not provided; the FMU implements cs"),
])
def test_bad_names_and_values_are_clear_errors(fmus, kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")) as err:
        FMUBlock("plant", fmus["dahlquist"], **kwargs)
    assert "'plant'" in str(err.value) and "dahlquist.fmu" in str(err.value)


def test_calculated_variable_has_no_settable_start(fmus):
    with pytest.raises(ValueError, match=r"variable 'positive' \(causality output, initial calculated\)"):
        FMUBlock("plant", fmus["dahlquist"], start={"positive": True})


def test_several_instances_are_independent(fmus):
    archive = load_fmu(fmus["dahlquist"])
    assert load_fmu(fmus["dahlquist"]) is archive  # extracted once
    a = FMUBlock("a", archive, params={"k": -1.0})
    b = FMUBlock("b", archive, params={"k": -3.0}, start={"x": 2.0})
    sa, sb = a.initialize(RunInfo(0, 1, 0.1)), b.initialize(RunInfo(0, 1, 0.1))
    sa2 = a.initialize(RunInfo(0, 1, 0.1))  # a second run of the same block
    for i in range(10):
        t = 0.1 * i
        sa = a.advance(t, 0.1, sa, {"u": 0.0})
        sb = b.advance(t, 0.1, sb, {"u": 0.0})
    assert a.outputs_at(1.0, sa, {"u": 0})["x"] == pytest.approx(rk4_power(-1.0 * 0.1 / 4, 40), rel=1e-12)
    assert b.outputs_at(1.0, sb, {"u": 0})["x"] == pytest.approx(2.0 * rk4_power(-3.0 * 0.1 / 4, 40), rel=1e-12)
    assert a.outputs_at(0.0, sa2, {"u": 0})["x"] == 1.0
    for block, state in ((a, sa), (b, sb), (a, sa2)):
        block.terminate(state)


@DAHLQUIST
def test_get_set_state_round_trip_is_bit_for_bit(fmus, fmu):
    block = FMUBlock("dq", fmus[fmu], params={"k": -0.7})
    state = block.initialize(RunInfo(0, 2, 0.1))
    state = block.advance(0.0, 0.1, state, {"u": 0.3})
    snap = block.get_state(state)
    first, state = run(block, 0.1, 5, {"u": 0.3}, state, t0=0.1)
    state = block.set_state(state, snap)
    assert state.time == pytest.approx(0.1)
    again, state = run(block, 0.1, 5, {"u": 0.3}, state, t0=0.1)
    assert np.array_equal(first, again)
    other, state = run(block, 0.1, 5, {"u": -0.3}, block.set_state(state, snap), t0=0.1)
    assert not np.array_equal(first[1:], other[1:])
    del snap
    block.terminate(state)


def test_rollback_refused_without_capability(fmus):
    block = FMUBlock("osc", fmus["casadi_osc"])  # CasADi 3.8's FMI 3 wrapper has no FMU state
    assert not block.can_rollback
    state = block.initialize(RunInfo(0, 1, 0.1))
    with pytest.raises(RollbackError, match="'osc'"):
        block.get_state(state)
    block.terminate(state)


@DAHLQUIST
def test_bad_status_names_block_function_and_time(fmus, fmu):
    block = FMUBlock("blowup", fmus[fmu], params={"k": 30.0})
    state = block.initialize(RunInfo(0, 1, 0.1))
    fmi = "fmi3" if fmu.endswith("3") else "fmi2"
    with pytest.raises(FMUError, match=rf"FMU block 'blowup': {fmi}DoStep returned Error at t=0.4: "
                                       r"state 0 left \[-1e\+06, 1e\+06\]"):
        for i in range(10):
            state = block.advance(0.1 * i, 0.1, state, {"u": 0.0})
    block.terminate(state)


@DAHLQUIST
def test_initialization_error_and_log_messages(fmus, fmu):
    seen: list[LogMessage] = []
    block = FMUBlock("bad", fmus[fmu], params={"nsub": 0})
    fmi = "fmi3" if fmu.endswith("3") else "fmi2"
    with pytest.raises(FMUError, match=rf"'bad' \({fmu}.fmu\): {fmi}ExitInitializationMode returned Error at t=0: "
                                       r"nsub must be >= 1, got 0"):
        block.initialize(RunInfo(0, 1, 0.1, log=seen.append))
    assert seen == [LogMessage(0.0, "bad", "logStatusError", "nsub must be >= 1, got 0")]
