"""A run producing inf or leaving a declared bound stops, names block, variable and time, and
keeps what it computed."""

import numpy as np
import pytest

from cosim.blocks.model_block import ModelBlock
from cosim.model import ModelBuilder
from cosim.simulate import Settings, simulate
from cosim.system import System


def _blowup(max_x=None):
    """x' = x^2, x(0) = 1: x = 1 / (1 - t) blows up at t = 1."""
    b = ModelBuilder("blowup", "x' = x^2")
    x = b.state("x", 1.0, max=max_x)
    b.der("x", x**2)
    return System("s", [ModelBlock("grow", b.build(), substeps=4)])


@pytest.mark.parametrize("mode", [dict(compiled=False), dict(compiled=True), dict(fused=True),
                                  dict(algorithm="variable")])
def test_blowup_stops_with_block_variable_time(mode):
    r = simulate(_blowup(), Settings(stop_time=2.0, step=0.01, **mode))
    assert r.stopped is not None and "block 'grow', variable 'x'" in r.stopped and "not finite" in r.stopped
    assert "np.float64" not in r.stopped and ("= inf " in r.stopped or "= nan " in r.stopped), r.stopped
    t_stop = float(r.stopped.rsplit("t=", 1)[1])
    assert 0.95 < t_stop <= 1.1
    assert len(r.frame) > 50 and np.all(np.isfinite(r["grow.x"]))
    assert r["time"].iloc[-1] < t_stop
    early = r["time"] < 0.8
    np.testing.assert_allclose(r["grow.x"][early], 1 / (1 - r["time"][early]), rtol=2e-3)
    assert r.messages[-1].category == "error" and r.messages[-1].block == "grow"


@pytest.mark.parametrize("compiled", [False, True])
def test_declared_bound_stops_the_run(compiled):
    r = simulate(_blowup(max_x=4.0), Settings(stop_time=2.0, step=0.01, compiled=compiled))
    assert "left its declared bounds [-inf, 4]" in r.stopped
    t = r["time"].to_numpy()
    assert r["grow.x"].max() <= 4.0 and t[-1] == pytest.approx(0.75, abs=0.011)  # x = 4 at t = 0.75
