"""Measurements over many runs at once (cosim.study.batch_measures) against checks.measure run by run."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from cosim.study import batch_measures as B
from cosim.study import checks as C
from cosim.study import schema as S

T = np.round(np.linspace(0.0, 6.0, 601), 12)
COLUMNS = ["robot.x", "robot.y", "robot.theta", "robot.v", "other.x", "other.y"]


def _runs(n: int = 7, seed: int = 1) -> np.ndarray:
    """(n, len(T), columns): paths with noise, plateaus of exact zeros (dead bands) and sign flips."""
    rng = np.random.default_rng(seed)
    rows = np.empty((n, len(T), len(COLUMNS)))
    for i in range(n):
        a = rng.uniform(0.2, 2.0)
        rows[i, :, 0] = a * T + 0.05 * rng.standard_normal(len(T))
        rows[i, :, 1] = (i % 3 - 1) * np.exp(-T) * np.cos(3 * T) + 0.01 * rng.standard_normal(len(T))
        rows[i, :, 2] = np.cumsum(rng.normal(0, 0.05, len(T)))
        v = np.sin(5 * T + i) + 0.3 * rng.standard_normal(len(T))
        v[100:150] = 0.0  # exactly zero: skipped by every dead band
        rows[i, :, 3] = v
        rows[i, :, 4] = 3 - T
        rows[i, :, 5] = np.full(len(T), 0.5 * i)
    rows[0, :, 1] = 0.0  # starts exactly at the overshoot target: the other branch of overshoot
    return rows


MEASURES = [
    {"type": "band", "signal": "robot.y", "after": 2.0},
    {"type": "band", "signal": "robot.v * cos(robot.theta)", "center": 0.5, "after": 1.0},
    {"type": "band", "signal": "robot.y * controller.K1"},  # a parameter, not a column
    {"type": "extreme", "signal": "robot.y", "kind": "min", "until": 3.0},
    {"type": "extreme", "signal": "robot.theta", "kind": "max", "after": 1.0, "until": 4.0},
    {"type": "settling_time", "signal": "robot.y", "tolerance": 0.05},
    {"type": "settling_time", "signal": "robot.v", "tolerance": 0.5},  # never settles: inf
    {"type": "overshoot", "signal": "robot.y", "target": 0.0},
    {"type": "overshoot", "signal": "robot.theta", "target": 0.1},
    {"type": "sign_time", "signal": "robot.v", "sign": "negative"},
    {"type": "sign_time", "signal": "robot.v", "sign": "positive", "tolerance": 0.2},
    {"type": "sign_changes", "signal": "robot.v", "tolerance": 0.3},
    {"type": "sign_changes", "signal": "robot.v", "rate": True, "tolerance": 1.0e-3, "after": 0.5},
    {"type": "sign_changes", "signal": "robot.y", "center": 0.01},
    {"type": "total_variation", "signal": "robot.v", "after": 1.0},
    {"type": "peak_rate", "signal": "robot.theta", "until": 5.0},
    {"type": "final_distance", "position": "robot", "point": [3.0, 0.0], "by": 4.0},
    {"type": "final_distance", "position": "robot", "point": [3.0, 0.0]},
    {"type": "min_distance", "between": ["robot", "other"]},
    {"type": "lyapunov_increase", "function": "robot.y ** 2 + robot.theta ** 2", "after": 0.5},
    {"type": "path_curvature", "robot": "robot", "spacing": 0.1},
    {"type": "path_curvature", "robot": "robot", "statistic": "sign_changes", "tolerance": 0.1, "after": 1.0},
    {"type": "winding", "robot": "robot", "point": [1.0, 0.5], "outside": 0.2},
]


def _spec(measure: dict):
    return S.CheckSpec.model_validate({"name": "c", "measure": measure, "max": 1.0}).measure


@pytest.mark.parametrize("measure", MEASURES, ids=[f"{m['type']}-{i}" for i, m in enumerate(MEASURES)])
def test_each_measurement_equals_checks_measure_run_by_run(measure):
    rows = _runs()
    params = [{"controller.K1": 0.5 + i} for i in range(len(rows))]
    m = _spec(measure)
    got = B.measure_batch(m, B.RunBatch(T, rows, COLUMNS, params))
    want = [C.measure(m, C.Run(pd.DataFrame({"time": T, **dict(zip(COLUMNS, r.T))}), parameters=p))
            for r, p in zip(rows, params)]
    assert got.shape == (len(rows),)
    np.testing.assert_array_equal(got, want)  # the same arithmetic: equal to the last bit
    assert len(set(np.round(got, 12))) > 1  # the runs differ: nothing was broadcast from one run


def test_sign_changes_with_a_dead_band_against_a_loop():
    rng = np.random.default_rng(4)
    v = rng.choice([-2.0, -0.1, 0.0, 0.05, 1.5], size=(50, 40))
    want = []
    for row in v:  # count sign flips between consecutive samples beyond the band, by hand
        kept = [x for x in row if abs(x) > 0.1]
        want.append(sum(1 for a, b in zip(kept, kept[1:]) if (a > 0) != (b > 0)))
    assert B.sign_changes(v, 0.1).tolist() == want


def test_an_empty_window_is_a_value_error_and_planner_measures_are_not_batched():
    batch = B.RunBatch(T, _runs(3), COLUMNS, [{}] * 3)
    with pytest.raises(ValueError, match="no samples in the window"):
        B.measure_batch(_spec({"type": "band", "signal": "robot.y", "after": 7.0}), batch)
    with pytest.raises(B.NotBatched):
        B.measure_batch(_spec({"type": "path_deviation", "robot": "robot"}), batch)
    with pytest.raises(B.NotBatched):  # a name neither a column nor a parameter of every run
        B.measure_batch(_spec({"type": "band", "signal": "robot.y * controller.K2"}), batch)


def test_judge_batch_gives_judge_of_each_run():
    from cosim.study.run import judge

    cfg = S.StudyConfig.model_validate({
        "name": "j", "field": {"type": "centerline"}, "simulation": {"stop_time": 6.0, "step": 0.01},
        "blocks": {"robot": {"model": "fsr_kinematic"}},
        "metrics": {"tv": {"type": "total_variation", "signal": "robot.v"},
                    "dev": {"type": "path_deviation", "robot": "robot"}},  # run by run (a planner)
        "checks": [{"name": "band", "measure": {"type": "band", "signal": "robot.y", "after": 2.0}, "max": 0.05},
                   {"name": "late", "measure": {"type": "band", "signal": "robot.y", "after": 9.0}, "max": 1.0},
                   {"name": "ratio", "measure": {"type": "ratio", "metric": "tv", "numerator": "base",
                                                 "denominator": "base"}, "min": 1.0}]})
    rows = _runs(5)
    planner = np.column_stack([np.linspace(0, 10, 50), np.zeros(50)])
    runs = [C.Run(pd.DataFrame({"time": T, **dict(zip(COLUMNS, r.T))}), planner=lambda f, s, n: planner,
                  fields={"f": None}) for r in rows]
    got = B.judge_batch(cfg, {"base": B.RunBatch(T, rows, COLUMNS, [{}] * 5)}, lambda i, v: runs[i])
    for (metrics, checks), run in zip(got, runs):
        want_metrics, want_checks = judge(cfg, {"base": run})
        assert metrics == want_metrics
        assert [c.as_dict() for c in checks] == [c.as_dict() for c in want_checks]
    assert {c.passed for _, cs in got for c in cs[:1]} == {True, False}  # the band check both ways
    assert all(math.isnan(cs[1].measured) and "no samples" in cs[1].error for _, cs in got)


def test_a_run_stopped_at_its_first_sample_is_measured_as_nan_with_the_reason():
    empty = C.Run(pd.DataFrame({"time": [], "robot.y": []}), stopped="block 'robot', variable 'v' = nan "
                  "is not finite at t=0")
    spec = S.CheckSpec.model_validate({"name": "c", "measure": {"type": "overshoot", "signal": "robot.y",
                                                                 "target": 0.0}, "max": 1.0})
    r = C.evaluate(spec, {"base": empty}, {})
    assert not r.passed and math.isnan(r.measured)
    assert r.error == "run stopped at its first sample: block 'robot', variable 'v' = nan is not finite at t=0"
    assert math.isnan(C.safe_measure(spec.measure, empty))
