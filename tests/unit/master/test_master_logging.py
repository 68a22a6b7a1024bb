"""Block log messages reach the Result with their block and category; the fused path handles
delays (discrete states) and nested systems like the master."""

import numpy as np

from cosim.blocks.base import Block, LogMessage, Port, RunInfo
from cosim.blocks.signals import Delay, TimeTable
from cosim.simulate import Settings, simulate
from cosim.system import System

from master_loops import kinematic_loop


class _Chatty(Block):
    """Logs one message at initialization (as an FMU's logger callback would)."""

    def __init__(self, name):
        super().__init__(name, [], [Port("y")], [], {})

    def initialize(self, info: RunInfo):
        info.log(LogMessage(info.t0, self.name, "logStatusWarning", "hello from the block"))
        return ()

    def outputs_at(self, t, state, inputs):
        return {"y": 2.0 * t}


def test_messages_are_collected_with_block_and_category():
    r = simulate(System("s", [_Chatty("talker")]), Settings(stop_time=0.5, step=0.1))
    assert [(m.block, m.category, m.text) for m in r.messages] == [("talker", "logStatusWarning",
                                                                     "hello from the block")]
    np.testing.assert_allclose(r["talker.y"], 2 * r["time"])
    assert list(r.log_frame().columns) == ["time", "block", "category", "text"]


def test_fused_delay_matches_master():
    s = System("s", [TimeTable("tt", {"time": [0.0, 1.0], "u": [0.0, 1.0]}), Delay("d", 0.2)], [("tt.u", "d.u")])
    fused = simulate(s, Settings(stop_time=1.0, step=0.1, fused=True))
    master = simulate(s, Settings(stop_time=1.0, step=0.1, compiled=False))
    np.testing.assert_allclose(fused["d.y"], master["d.y"], atol=1e-12)
    np.testing.assert_allclose(fused["d.y"][2:], fused["tt.u"][:-2], atol=1e-12)


def test_fused_nested_system_equals_flat():
    inner = kinematic_loop(name="agent")
    outer = System("world", [inner])
    a = simulate(outer, Settings(stop_time=2.0, step=0.01, fused=True))
    b = simulate(kinematic_loop(), Settings(stop_time=2.0, step=0.01, fused=True))
    np.testing.assert_allclose(a["agent.robot.x"], b["robot.x"], atol=1e-13)
    c = simulate(outer, Settings(stop_time=2.0, step=0.01, compiled=False))
    d = simulate(kinematic_loop(), Settings(stop_time=2.0, step=0.01, compiled=False))
    np.testing.assert_allclose(c["agent.robot.theta"], d["robot.theta"], atol=1e-13)
