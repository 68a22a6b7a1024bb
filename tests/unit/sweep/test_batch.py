"""Batched fused runs (one CasADi map over many runs) give the metrics of runs made one at a time."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim.sweep.execute import run_batch, run_single
from cosim.sweep.spec import load_sweep

SWEEP = """\
study: small.yaml
sweep:
  grid:
    controller.K1: [1, 2]
    blocks.robot.start.y: [-1, -0.5]
    signals.saturation.upper: [2.0]
  seeds: {count: 2, start: 3}
"""


def _measured(row):
    return {k: v for k, v in row.items() if k.startswith(("metric:", "check:", "passed"))}


@pytest.mark.parametrize("compile", [False, True])
def test_batched_metrics_equal_single_runs(study_dir, compile):
    (study_dir / "sweep.yaml").write_text(SWEEP)
    sweep = load_sweep(study_dir / "sweep.yaml")
    points = sweep.points()
    batched = run_batch(sweep, points, size=8, compile=compile)
    assert [r["run_id"] for r, _ in batched] == [p.run_id for p in points]
    assert all(r["batched"] and r["status"] == "ok" for r, _ in batched)
    values = set()
    for (row, _), point in zip(batched, points):
        single, _ = run_single(sweep, point)
        assert not single["batched"]
        a, b = _measured(row), _measured(single)
        assert a.keys() == b.keys() and len(a) == 9  # 2 variants x 1 metric, 3 checks x (value, verdict), passed
        for k in a:
            if compile:  # compiled C against CasADi's virtual machine: the same arithmetic, rounding apart
                np.testing.assert_allclose(a[k], b[k], rtol=1e-10, atol=1e-13, err_msg=k)
            else:
                assert a[k] == b[k], k
        values.add(round(row["check:near the centerline"], 12))
    assert len(values) == len(points)  # every K1, start and seed changed the run


def test_random_parameter_errors_batch_like_single_runs(study_dir):
    study = study_dir / "small.yaml"
    study.write_text(study.read_text().replace(
        "    signals: {noise: null}",
        "    signals:\n      noise: null\n      saturation: null\n"
        "      controller_error: {type: parameter_error, block: controller, parameters: {L: 0.5, r: 1.5}}"))
    (study_dir / "sweep.yaml").write_text(
        "study: small.yaml\nvariants: [quiet]\nsweep:\n  seeds: {count: 3}\n  random:\n"
        "    signals.controller_error.parameters.L: {distribution: uniform, low: 0.5, high: 1.5}\n"
        "    signals.controller_error.parameters.r: {distribution: lognormal, median: 1.0, sigma: 0.2}\n")
    sweep = load_sweep(study_dir / "sweep.yaml")
    points = sweep.points()
    batched = run_batch(sweep, points, size=4, compile=False)
    overshoots = set()
    for (row, _), point in zip(batched, points):
        single, _ = run_single(sweep, point)
        assert row["batched"] and _measured(row) == _measured(single)
        overshoots.add(row["check:quiet overshoot"])
    assert len(overshoots) == 3  # each draw of the controller's L and r changes the run


def test_what_cannot_be_batched_runs_alone(study_dir):
    (study_dir / "sweep.yaml").write_text("study: small.yaml\nsweep:\n  grid:\n    simulation.stop_time: [2.5, 3.0]\n")
    sweep = load_sweep(study_dir / "sweep.yaml")
    rows = [r for r, _ in run_batch(sweep, sweep.points(), compile=False)]
    assert [r["batched"] for r in rows] == [False, False] and all(r["status"] == "ok" for r in rows)


def test_a_bad_value_fails_only_its_run(study_dir):
    (study_dir / "sweep.yaml").write_text("study: small.yaml\nsweep:\n  grid:\n    controller.K1: [1, oops, 2]\n")
    sweep = load_sweep(study_dir / "sweep.yaml")
    rows = [r for r, _ in run_batch(sweep, sweep.points(), compile=False)]
    assert [r["status"] for r in rows] == ["ok", "ok", "failed"]  # the bad one runs alone, after the batch
    assert [r["controller.K1"] for r in rows] == [1, 2, "oops"]
    assert "oops" in rows[2]["error"] and "controller" in rows[2]["error"]
    assert rows[0]["batched"] and rows[1]["batched"]


def test_a_diverging_run_is_failed_with_where_it_stopped(study_dir):
    (study_dir / "sweep.yaml").write_text("study: small.yaml\nvariants: [base]\nsweep:\n  grid:\n"
                                          "    robot.r: [1, 1.0e308]\n")  # r = 1e308: the speed overflows
    sweep = load_sweep(study_dir / "sweep.yaml")
    rows = run_batch(sweep, sweep.points(), size=2, compile=False)
    (ok, _), (bad, _) = rows
    single, _ = run_single(sweep, sweep.points()[1])
    assert ok["status"] == "ok" and bad["status"] == "failed" and bad["batched"]
    assert "variant 'base' stopped: run stopped at t=0: block 'controller', variable 'omega_h' = inf is not finite " \
           "at t=0.01" == bad["error"] == single["error"]
    assert not bad["passed:near the centerline"] and bad["check:near the centerline"] != bad["check:near the centerline"]


def test_a_run_stopped_at_its_first_sample_is_a_failed_row(study_dir):
    (study_dir / "sweep.yaml").write_text("study: small.yaml\nvariants: [base]\nsweep:\n  grid:\n"
                                          "    controller.K1: [1, 1.0e308]\n")  # K1 = 1e308: phi is NaN at t = 0
    sweep = load_sweep(study_dir / "sweep.yaml")
    (ok, _), (bad, _) = run_batch(sweep, sweep.points(), size=2, compile=False)
    single, _ = run_single(sweep, sweep.points()[1])
    assert ok["status"] == "ok" and bad["status"] == "failed" and bad["batched"] and not single["batched"]
    assert bad["error"] == single["error"] == ("variant 'base' stopped: run stopped at its first sample: block "
                                               "'controller', variable 'phi' = nan is not finite at t=0")
    assert math.isnan(bad["check:near the centerline"]) and math.isnan(bad["metric:base:late_y"])
    assert not bad["passed"] and not bad["passed:speed"]


def test_the_7_3_noise_sweep_batched_gives_every_metric_of_single_runs(monkeypatch):
    """Every metric and check of paper 7.3's study (sign changes with dead bands, total variation,
    peak rates, path curvature, bands, overshoot) measured on the batch's arrays at once, against
    run_study run by run; in CasADi's VM, so equal to the last bit."""
    sweep = load_sweep(Path(__file__).parents[3] / "studies" / "paper" / "7_3_noise_sweep.yaml", seeds=3)
    sweep.file.quick = True
    points = sweep.points()
    import cosim.study.run as study_run

    with monkeypatch.context() as m:  # complete runs are judged on the arrays, never one by one
        m.setattr(study_run, "judge", lambda *a: pytest.fail("a complete batched run was judged alone"))
        batched = run_batch(sweep, points, size=3, compile=False)
    seen = set()
    for (row, _), point in zip(batched, points):
        single, _ = run_single(sweep, point)
        a, b = _measured(row), _measured(single)
        assert row["batched"] and a.keys() == b.keys() and len(a) == 10 + 2 * 6 + 1
        assert a == b
        seen.add(row["metric:base:phi_total_variation"])
    assert len(seen) == 3  # each seed its own noise
