"""The sweep section: grids, log-spaced ranges, seeds, random parameters, run ids, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.study.loader import StudyError
from cosim.sweep.overrides import apply_value, check_keys, loaded_study, run_study_data
from cosim.sweep.spec import SEED_STRIDE, load_sweep, parse_grid_option


def _sweep(study_dir, text):
    path = study_dir / "sweep.yaml"
    path.write_text("study: small.yaml\n" + text)
    return load_sweep(path)


def test_grid_logspace_and_seeds_give_every_combination(study_dir):
    sw = _sweep(study_dir, "sweep:\n  grid:\n    controller.K1: [0.5, 1]\n"
                           "    signals.saturation.upper: {logspace: [1, 0.001], num: 4}\n  seeds: {count: 3, start: 7}\n")
    points = sw.points()
    assert len(points) == 2 * 4 * 3
    uppers = sorted({dict(p.values)["signals.saturation.upper"] for p in points}, reverse=True)
    np.testing.assert_allclose(uppers, [1.0, 0.1, 0.01, 0.001], rtol=1e-12)  # a decade apart
    assert {p.seed for p in points} == {7, 8, 9}
    assert len({p.run_id for p in points}) == len(points)
    again = _sweep(study_dir, "sweep:\n  grid:\n    controller.K1: [0.5, 1]\n"
                              "    signals.saturation.upper: {logspace: [1, 0.001], num: 4}\n  seeds: {count: 3, start: 7}\n")
    assert [p.run_id for p in again.points()] == [p.run_id for p in points]  # ids are a hash of the parameters


def test_random_parameters_are_drawn_per_seed_reproducibly(study_dir):
    text = ("sweep:\n  seeds: {count: 400}\n  random:\n    controller.L: {distribution: normal, mean: 1.0, std: 0.1}\n"
            "    controller.r: {distribution: uniform, low: 0.9, high: 1.1}\n")
    points = _sweep(study_dir, text).points()
    L = np.array([dict(p.values)["controller.L"] for p in points])
    r = np.array([dict(p.values)["controller.r"] for p in points])
    # 400 draws: the sample mean is within 4 standard errors of the declared one
    assert abs(L.mean() - 1.0) < 4 * 0.1 / math.sqrt(400) and 0.08 < L.std() < 0.12
    assert r.min() >= 0.9 and r.max() < 1.1 and abs(r.mean() - 1.0) < 4 * 0.2 / math.sqrt(12 * 400)
    assert abs(np.corrcoef(L, r)[0, 1]) < 0.2  # independent streams per key
    assert [dict(p.values) for p in _sweep(study_dir, text).points()] == [dict(p.values) for p in points]


def test_seeds_reach_the_noise_and_values_reach_variants(study_dir):
    sw = _sweep(study_dir, "sweep:\n  grid: {controller.K1: [2.5]}\n  seeds: {count: 1, start: 11}\n")
    data = run_study_data(sw, sw.points()[0])
    assert data["signals"]["noise"]["seed"] == 11
    assert data["blocks"]["controller"]["parameters"]["K1"] == 2.5
    data["variants"]["quiet"]["parameters"] = {"controller.K1": 9.0}
    apply_value(data, "controller.K1", 3.0)  # a variant's own value is swept too
    assert data["variants"]["quiet"]["parameters"]["controller.K1"] == 3.0
    loaded = loaded_study(sw, run_study_data(sw, sw.points()[0]))
    assert loaded.config.blocks["controller"].parameters["K1"] == 2.5


def test_several_noise_signals_get_distinct_seeds(study_dir):
    (study_dir / "small.yaml").write_text((study_dir / "small.yaml").read_text().replace(
        "  saturation:", "  noise2: {type: gaussian_noise, std: 0.1, at: [robot.phi]}\n  saturation:"))
    sw = _sweep(study_dir, "sweep:\n  seeds: {count: 1, start: 5}\n")
    data = run_study_data(sw, sw.points()[0])
    assert (data["signals"]["noise"]["seed"], data["signals"]["noise2"]["seed"]) == (5, 5 + SEED_STRIDE)


def test_unknown_key_is_a_study_error_at_its_line(study_dir):
    sw = _sweep(study_dir, "sweep:\n  grid:\n    controller.K1: [1]\n    controler.K2: [1]\n")
    with pytest.raises(StudyError, match="controler.K2.*not in the study") as info:
        check_keys(sw)
    assert info.value.line == 5 and info.value.source.endswith("sweep.yaml")


def test_sweep_section_errors(study_dir):
    with pytest.raises(StudyError, match="logspace ends must be > 0") as info:
        _sweep(study_dir, "sweep:\n  grid:\n    controller.K1: {logspace: [0, 1], num: 3}\n")
    assert info.value.line == 4
    with pytest.raises(StudyError, match="unknown key 'seed'"):
        _sweep(study_dir, "sweep:\n  seed: {count: 3}\n")
    with pytest.raises(StudyError, match="drawn per seed"):
        _sweep(study_dir, "sweep:\n  random:\n    controller.L: {distribution: normal, mean: 1, std: 0.1}\n")


def test_study_with_its_own_sweep_section_and_command_line_grid(study_dir):
    path = study_dir / "small.yaml"
    path.write_text(path.read_text() + "sweep:\n  grid: {controller.K2: [2, 4]}\n")
    sw = load_sweep(path, grid=dict([parse_grid_option("controller.K1=log:1:100:3")]), seeds=2)
    values = {(dict(p.values)["controller.K1"], dict(p.values)["controller.K2"], p.seed) for p in sw.points()}
    assert len(values) == 2 * 3 * 2
    assert {round(v[0], 9) for v in values} == {1.0, 10.0, 100.0}
    assert parse_grid_option("controller.eta_mode=omni,directional") == ("controller.eta_mode", ["omni", "directional"])
    assert parse_grid_option("a.b=1,2.5") == ("a.b", [1, 2.5])
    with pytest.raises(ValueError, match="expected KEY=V1"):
        parse_grid_option("controller.K1")


def test_command_bad_input_exits_2_before_starting_a_cluster(study_dir, capsys):
    from cosim.cli import main

    (study_dir / "sweep.yaml").write_text("study: small.yaml\nsweep:\n  grid:\n    controller.K9: [1, 2]\n")
    assert main(["sweep", str(study_dir / "sweep.yaml"), "--out", str(study_dir / "out")]) == 2
    err = capsys.readouterr().err
    assert "small.yaml:10: blocks.controller.parameters.K9: model 'sync_kinematic_fsr' has no parameter 'K9'" in err
    assert not (study_dir / "out").exists()
    assert main(["sweep", str(study_dir / "small.yaml"), "--grid", "controller.K1"]) == 2
    assert "expected KEY=V1" in capsys.readouterr().err


@pytest.mark.parametrize("path", sorted((__import__("pathlib").Path(__file__).resolve().parents[3]
                                         / "studies" / "paper").glob("*_sweep.yaml")), ids=lambda p: p.stem)
def test_every_shipped_sweep_builds_its_runs(path):
    """Each paper sweep's runs load as studies: dropping the other variants also drops the paper
    figures that draw them (7.10's figure_57 lists several variants)."""
    sw = load_sweep(path)
    points = sw.points()
    for point in (points[0], points[-1]):
        loaded = loaded_study(sw, run_study_data(sw, point))
        figures = loaded.config.outputs.figures if loaded.config.outputs else {}
        kept = set(loaded.config.variant_names())
        for spec in (figures or {}).values():
            assert set(getattr(spec, "variants", None) or []) <= kept
