"""System composition: every connection error is caught when the System is built."""

import pytest

from cosim.blocks.base import Block, Port, PortType
from cosim.blocks.model_block import ModelBlock
from cosim.blocks.signals import Constant, Gain
from cosim.errors import CompositionError
from cosim.system import System

from master_loops import kinematic_loop


class _Flag(Block):
    """A block with a Boolean output, to check type mismatches."""

    def __init__(self, name):
        super().__init__(name, [], [Port("on", PortType.BOOLEAN)], [], {})


def _robot():
    return ModelBlock("robot", "ddr_kinematic")


def test_unknown_block_suggests_near_miss():
    with pytest.raises(CompositionError, match=r"no block 'robto'.*did you mean 'robot'"):
        System("s", [_robot(), Constant("c", 1.0)], [("c.y", "robto.omega_R")])


def test_unknown_variable_suggests_near_miss():
    with pytest.raises(CompositionError, match=r"no input 'omega_r'.*did you mean 'omega_R'"):
        System("s", [_robot(), Constant("c", 1.0)], [("c.y", "robot.omega_r")])


def test_output_used_as_target_is_explained():
    with pytest.raises(CompositionError, match="is an output of block 'robot'"):
        System("s", [_robot(), Constant("c", 1.0)], [("c.y", "robot.x")])


def test_two_sources_for_one_input():
    blocks = [_robot(), Constant("a", 1.0), Constant("b", 2.0)]
    with pytest.raises(CompositionError, match=r"'robot.omega_R' has two sources, 'a.y' and 'b.y'"):
        System("s", blocks, [("a.y", "robot.omega_R"), ("b.y", "robot.omega_R"), ("a.y", "robot.omega_L")])


def test_type_mismatch():
    with pytest.raises(CompositionError, match=r"'f.on' is Boolean but 'g.u' expects Real"):
        System("s", [_Flag("f"), Gain("g", 2.0)], [("f.on", "g.u")])


def test_unconnected_input_without_default():
    with pytest.raises(CompositionError, match=r"robot.omega_L are not connected and have no default"):
        System("s", [_robot(), Constant("a", 1.0)], [("a.y", "robot.omega_R")])


def test_default_or_exposed_input_is_accepted():
    robot = ModelBlock("robot", "ddr_kinematic", inputs={"omega_L": 0.5})
    s = System("s", [robot, Constant("a", 1.0)], [("a.y", "robot.omega_R")])
    assert s.blocks["robot"].inputs["omega_L"].default == 0.5
    s2 = System("s2", [_robot()], [], inputs=["robot.omega_R", "robot.omega_L"])
    assert list(s2.inputs) == ["robot.omega_R", "robot.omega_L"]
    assert s2.feedthrough["robot.v"] == {"robot.omega_R", "robot.omega_L"}
    assert s2.feedthrough["robot.x"] == frozenset()


def test_duplicate_block_names_and_bad_reference():
    with pytest.raises(CompositionError, match="two blocks are named 'robot'"):
        System("s", [_robot(), _robot()])
    with pytest.raises(CompositionError, match="expected 'block.variable'"):
        System("s", [_robot(), Constant("a", 1.0)], [("a", "robot.omega_R")])


def test_same_model_many_instances():
    """Paper 7.11: two robots of one type under different names, each with its own start."""
    a = ModelBlock("r1", "fsr_kinematic", start={"x": -8.0}, inputs={"omega_h": 0.0, "phi": 0.0})
    b = ModelBlock("r2", "fsr_kinematic", start={"x": 8.0}, inputs={"omega_h": 0.0, "phi": 0.0})
    s = System("two", [a, b])
    assert a.x0[0] == -8.0 and b.x0[0] == 8.0 and a.model is b.model
    assert "r1.x" in s.outputs and "r2.x" in s.outputs


def test_unknown_parameter_of_model_block():
    with pytest.raises(ValueError, match=r"block 'robot' has no parameter 'R'.*did you mean 'r'"):
        ModelBlock("robot", "ddr_kinematic", params={"R": 1.0})


def test_schedule_separates_state_outputs_from_feedthrough_outputs():
    """The robot's x, y, theta come first; its v, omega (fed through from the wheels) last:
    the loop robot -> field -> controller -> robot is not an algebraic loop."""
    s = kinematic_loop()
    assert s.loops == []
    assert [c.blocks[0] for c in s.calls] == ["robot", "field", "ctrl", "robot"]
    assert set(s.calls[-1].nodes) == {("robot", "v"), ("robot", "omega")}
    assert s.order == ["robot", "field", "ctrl"]
