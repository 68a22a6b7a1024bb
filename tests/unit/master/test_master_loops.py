"""Algebraic loops: detected by block names, solved by Newton or fixed point, or a clear error."""

import casadi as ca
import numpy as np
import pytest

from cosim.blocks.base import RunInfo
from cosim.blocks.model_block import ModelBlock
from cosim.blocks.signals import Constant, Gain, Sum
from cosim.errors import AlgebraicLoopError
from cosim.model import ModelBuilder
from cosim.simulate import Settings, simulate
from cosim.system import System


def _static(name, expr):
    b = ModelBuilder(name, f"y = {name}(u)")
    u = b.input("u")
    b.output("y", expr(u))
    return b.build()


def test_fixed_point_loop_of_signal_blocks():
    """y = c + k y  ->  y = c / (1 - k)."""
    s = System("s", [Constant("c", 3.0), Sum("add"), Gain("k", 0.5)],
               [("c.y", "add.u1"), ("k.y", "add.u2"), ("add.y", "k.u")])
    assert len(s.loops) == 1 and "add, k" in s.describe_loops()[0]
    r = simulate(s, Settings(stop_time=0.1, step=0.05, compiled=False))
    np.testing.assert_allclose(r["add.y"], 6.0, rtol=1e-9)


def test_newton_loop_with_directional_derivatives():
    """a: y = cos(u), b: y = u / 2 + 0.1: the fixed point of y = cos(y/2 + 0.1) by Newton."""
    a = ModelBlock("a", _static("cosine", ca.cos))
    b = ModelBlock("b", _static("affine", lambda u: u / 2 + 0.1))
    s = System("s", [a, b], [("a.y", "b.u"), ("b.y", "a.u")])
    assert a.provides_directional_derivatives and len(s.loops) == 1
    out = s.initialize(RunInfo()).outputs
    # independent: bisection on g(y) = y - cos(y/2 + 0.1)
    lo, hi = 0.0, 1.0
    for _ in range(80):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if mid - np.cos(mid / 2 + 0.1) < 0 else (lo, mid)
    assert out["a"]["y"] == pytest.approx(lo, abs=1e-10)
    fused = simulate(s, Settings(stop_time=0.1, step=0.05, fused=True))
    np.testing.assert_allclose(fused["a.y"], lo, atol=1e-9)


def test_diverging_fixed_point_names_blocks():
    s = System("s", [Constant("c", 1.0), Sum("add"), Gain("k", 2.0)],
               [("c.y", "add.u1"), ("k.y", "add.u2"), ("add.y", "k.u")])
    with pytest.raises(AlgebraicLoopError, match=r"blocks add, k.*did not converge at t=0"):
        simulate(s, Settings(stop_time=0.1, step=0.05, compiled=False))
