"""Signal blocks: noise seeds, saturation (eq 58), delay, time table, gain, sum - on both the
block-by-block path and the compiled/fused path."""

import numpy as np
import pandas as pd
import pytest

from cosim.blocks.signals import (Constant, Delay, GaussianNoise, Gain, Saturation, Sum, TimeTable, UniformNoise,
                                  peak_magnitude)
from cosim.simulate import Settings, simulate
from cosim.system import System


def _chain(*blocks, conns=()):
    return System("chain", list(blocks), list(conns))


def _run(system, fused=False, compiled=True, stop=1.0, step=0.1):
    return simulate(system, Settings(stop_time=stop, step=step, fused=fused, compiled=compiled))


def test_uniform_noise_is_seeded_bounded_and_held_per_step():
    s = _chain(Constant("c", 1.0), UniformNoise("n", -0.2, 0.2, seed=7), conns=[("c.y", "n.u")])
    a, b = _run(s, compiled=False), _run(s, compiled=True)
    noise = a["n.y"].to_numpy() - 1.0
    expected = np.random.default_rng(7).uniform(-0.2, 0.2, size=len(noise))
    np.testing.assert_allclose(noise, expected, atol=1e-15)
    np.testing.assert_array_equal(a["n.y"], b["n.y"])
    np.testing.assert_array_equal(a["n.y"], _run(s, fused=True)["n.y"])
    other = _chain(Constant("c", 1.0), UniformNoise("n", -0.2, 0.2, seed=8), conns=[("c.y", "n.u")])
    assert not np.allclose(_run(other)["n.y"], a["n.y"])


def test_noise_sample_time_longer_than_step_holds_values():
    s = _chain(Constant("c", 0.0), UniformNoise("n", 0, 1, seed=1, sample_time=0.2), conns=[("c.y", "n.u")])
    y = _run(s, compiled=False)["n.y"].to_numpy()
    table = np.random.default_rng(1).uniform(0, 1, size=len(y))
    np.testing.assert_allclose(y, table[np.arange(len(y)) // 2], atol=1e-15)
    np.testing.assert_array_equal(_run(s)["n.y"], y)


def test_gaussian_noise_statistics():
    s = _chain(Constant("c", 0.0), GaussianNoise("n", std=0.5, mean=1.0, seed=3), conns=[("c.y", "n.u")])
    y = _run(s, stop=2000.0, step=0.1)["n.y"].to_numpy()
    assert abs(y.mean() - 1.0) < 4 * 0.5 / np.sqrt(len(y))
    assert abs(y.std() - 0.5) < 0.02


def test_saturation_and_relative_limit_eq58():
    table = {"time": [0.0, 1.0], "a": [-2.0, 2.0], "b": [3.0, -1.0]}
    s = _chain(TimeTable("tt", table), Saturation("sat", -0.5, 0.5, channels=("a", "b")),
               conns=[("tt.a", "sat.u_a"), ("tt.b", "sat.u_b")])
    r = _run(s)
    np.testing.assert_allclose(r["sat.y_a"], np.clip(r["tt.a"], -0.5, 0.5))
    np.testing.assert_allclose(r["sat.y_b"], np.clip(r["tt.b"], -0.5, 0.5))
    peak = peak_magnitude(r.frame, ["tt.a", "tt.b"])
    assert peak == 3.0
    rel = Saturation.relative("rel", 0.15, peak)
    assert (rel.lower, rel.upper) == pytest.approx((-0.45, 0.45))  # T_m = C max(max|T_R|, max|T_L|)
    with pytest.raises(ValueError, match="0 < C <= 1"):
        Saturation.relative("rel", 1.5, peak)


def test_time_table_from_csv_linear_and_previous(tmp_path):
    path = tmp_path / "table.csv"
    pd.DataFrame({"time": [0.0, 0.35, 1.0], "u": [0.0, 1.0, -1.0]}).to_csv(path, index=False)
    for interp in ("linear", "previous"):
        s = _chain(TimeTable("tt", path, interpolation=interp))
        for r in (_run(s, compiled=False), _run(s, fused=True)):
            t = r["time"].to_numpy()
            want = np.interp(t, [0, 0.35, 1], [0, 1, -1]) if interp == "linear" else np.where(t < 0.35, 0.0, np.where(t < 1.0, 1.0, -1.0))
            np.testing.assert_allclose(r["tt.u"], want, atol=1e-12)


def test_delay_shifts_by_whole_steps():
    s = _chain(TimeTable("tt", {"time": [0.0, 1.0], "u": [0.0, 1.0]}), Delay("d", 0.3, initial=-1.0),
               conns=[("tt.u", "d.u")])
    for r in (_run(s, compiled=False), _run(s)):
        y, u = r["d.y"].to_numpy(), r["tt.u"].to_numpy()
        np.testing.assert_allclose(y[:3], -1.0)
        np.testing.assert_allclose(y[3:], u[:-3], atol=1e-12)
    with pytest.raises(ValueError, match="whole number"):
        simulate(s, Settings(stop_time=1.0, step=0.25, compiled=False))
    with pytest.raises(ValueError, match="block\\(s\\) 'd' need a fixed step"):
        simulate(s, Settings(stop_time=1.0, step=0.1, algorithm="variable"))


def test_gain_and_sum():
    s = _chain(Constant("c", {"a": 2.0, "b": 5.0}), Gain("g", -3.0), Sum("s", "+-"),
               conns=[("c.a", "g.u"), ("g.y", "s.u1"), ("c.b", "s.u2")])
    for r in (_run(s, compiled=False), _run(s), _run(s, fused=True)):
        np.testing.assert_allclose(r["s.y"], -6.0 - 5.0)
