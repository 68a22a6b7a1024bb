"""Feedthrough from the ModelStructure and directional derivatives of FMU blocks."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.blocks.base import RunInfo
from cosim.blocks.fmu_block import FMUBlock


def test_feedthrough_per_output_from_model_structure(fmus):
    block = FMUBlock("ft", fmus["feedthrough"])
    # y lists u1, z lists nothing, w has no dependencies attribute (depends on every input)
    assert block.feedthrough == {"y": frozenset({"u1"}), "z": frozenset(), "w": frozenset({"u1", "u2"})}
    assert FMUBlock("dq", fmus["dahlquist"]).feedthrough == {"x": frozenset(), "positive": frozenset(),
                                                             "sign": frozenset()}
    assert FMUBlock("ball", fmus["bouncing_ball"]).feedthrough == {"h": frozenset(), "bounces": frozenset()}


def test_feedthrough_of_casadi_fmi3_from_value_references(fmus):
    block = FMUBlock("osc", fmus["casadi_osc"])
    assert block.feedthrough == {"p": frozenset(), "y": frozenset({"F"})}
    assert block.provides_directional_derivatives


def test_outputs_follow_inputs_without_a_step(fmus):
    block = FMUBlock("ft", fmus["feedthrough"], params={"gain": 3.0})
    state = block.initialize(RunInfo(0, 1, 0.1))
    assert block.outputs_at(0.0, state, {"u1": 1.0, "u2": 2.0}) == {"y": 3.0, "z": 0.0, "w": 2.0}
    assert block.outputs_at(0.0, state, {"u1": -1.0, "u2": 2.0}) == {"y": -3.0, "z": 0.0, "w": -2.0}
    state = block.advance(0.0, 0.5, state, {"u1": -1.0, "u2": 2.0})
    assert block.outputs_at(0.5, state, {"u1": 0.0, "u2": 0.0}) == {"y": 0.0, "z": pytest.approx(1.0), "w": 0.0}
    block.terminate(state)


def test_jacobian_from_directional_derivatives(fmus):
    block = FMUBlock("ft", fmus["feedthrough"], params={"gain": 2.5})
    state = block.initialize(RunInfo(0, 1, 0.1))
    jac = block.jacobian(state, inputs={"u1": 1.5, "u2": -4.0})
    np.testing.assert_array_equal(jac, [[2.5, 0.0], [0.0, 0.0], [-4.0, 1.5]])  # rows y, z, w; columns u1, u2
    np.testing.assert_array_equal(block.jacobian(state, of=["w"], wrt=["u2"]), [[1.5]])
    d = block.directional_derivative(0.0, state, {"u1": 1.5, "u2": -4.0}, {"u1": 1.0, "u2": 2.0})
    assert d == {"y": 2.5, "z": 0.0, "w": -1.0}
    with pytest.raises(ValueError, match="no Real variable 'u3'; did you mean 'u2', 'u1'"):
        block.jacobian(state, wrt=["u3"])
    block.terminate(state)


def test_jacobian_of_casadi_fmi3(fmus):
    block = FMUBlock("osc", fmus["casadi_osc"], params={"d": 0.125})
    state = block.initialize(RunInfo(0, 1, 0.1))
    np.testing.assert_allclose(block.jacobian(state, inputs={"F": 1.0}), [[0.0], [0.125]], atol=1e-15)
    block.terminate(state)


def test_no_directional_derivatives_is_a_clear_error(fmus):
    block = FMUBlock("dq", fmus["dahlquist"])
    state = block.initialize(RunInfo(0, 1, 0.1))
    with pytest.raises(ValueError, match="'dq' \\(dahlquist.fmu\\) does not provide directional derivatives"):
        block.jacobian(state)
    block.terminate(state)
