"""Xi(t) of Prop 1 / Prop 5 along the paper studies' own runs (study files, fields and fused master)."""

import numpy as np
import pytest

from cosim import lyapunov as ly
from cosim.simulate import Settings, simulate
from cosim.study.build import build_fields, build_system
from cosim.study.schema import load_study

POSE = dict(x="robot.x", y="robot.y", theta="robot.theta")


def _report(path: str, variant: str = "base", dynamic: bool = False) -> ly.MonotonicityReport:
    loaded = load_study(path)
    fields = build_fields(loaded)
    built = build_system(loaded, variant, fields)
    sim = built.config.simulation
    result = simulate(built.system, Settings(stop_time=sim.stop_time, step=sim.step, fused=True))
    if dynamic:
        lyap = ly.prop5(built.system, fields["field"], **POSE, v="robot.v", omega="robot.omega",
                        K1="controller.K1", K2="controller.K2", M="robot.M", I="robot.I")
    else:
        lyap = ly.prop1(built.system, fields["field"], **POSE)
    return ly.check_decreasing(lyap, result)


@pytest.mark.parametrize("variant,rise", [("base", 1.041), ("k1_4", 0.3086)])  # base: with the arrival dead zone (was 1.016)
def test_7_1_xi_rises_near_the_target(variant, rise):
    rep = _report("studies/paper/7_1_tuning.yaml", variant)
    assert rep.max_rise == pytest.approx(rise, rel=0.01)
    assert np.max(rep.xidot - rep.rotation) < 0  # eq 29 (direction frozen) says it should fall
    assert rep.rotation.max() > 5.0  # the term eq 24 drops


def test_7_2_xi_non_increasing():
    assert _report("studies/paper/7_2_guidance_tracking.yaml").non_increasing


@pytest.mark.parametrize("path", ["studies/paper/7_6_dynamic_omni_damping.yaml",
                                  "studies/paper/7_7_directional_damping.yaml"])
def test_7_6_7_7_xi_rises_only_at_the_start(path):
    rep = _report(path, dynamic=True)
    # Xi of eq 51 is proportional to M (I = M W^4 / (8 r^2)): the studies' M = pi scales the rise by pi
    assert len(rep.rises) == 1 and rep.rises[0].end < 0.1 and np.pi * 1e-5 < rep.max_rise < np.pi * 2e-4
    assert np.max(rep.xidot - rep.rotation) <= 1e-12  # eq 55 <= 0 (KD1 = 2 > K1 = 1)
