"""Study validation: every error names the file, the line and the key path, with near misses."""

from __future__ import annotations

import pytest

from cosim.study.build import build_system, build_fields
from cosim.study.run import prepare
from cosim.study.schema import load_study
from cosim.study.loader import StudyError


def _error(text: str, build: bool = False) -> StudyError:
    with pytest.raises(StudyError) as info:
        loaded = load_study(text, source="s.yaml")
        if build:
            prepare(loaded)
    return info.value


def _line(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_valid_study_loads(study_text):
    loaded = load_study(study_text, source="s.yaml")
    assert loaded.config.blocks["controller"].parameters == {"K1": 1.0, "K2": 4.0}
    assert loaded.config.variant_names() == ["base"]


def test_unknown_key_has_line_path_and_suggestion(study_text):
    text = study_text.replace("    parameters: {K1", "    paramters: {K1")
    err = _error(text)
    assert err.source == "s.yaml" and err.line == _line(text, "paramters")
    assert err.path == ("blocks", "controller", "paramters")
    assert "did you mean 'parameters'" in str(err) and str(err).startswith(f"s.yaml:{err.line}: ")


def test_wrong_type_names_the_value(study_text):
    text = study_text.replace("step: 0.01", "step: fast")
    err = _error(text)
    assert err.line == _line(text, "step: fast") and err.path == ("simulation", "step") and "'fast'" in str(err)


def test_unknown_check_type_suggests(study_text):
    text = study_text.replace("type: band", "type: bnad")
    err = _error(text)
    assert err.path == ("checks", 0, "measure", "type") and "did you mean 'band'" in str(err)
    assert err.line == _line(text, "type: bnad")


def test_missing_key(study_text):
    text = study_text.replace("  stop_time: 2.0\n", "")
    err = _error(text)
    assert "missing key 'stop_time'" in str(err) and err.path == ("simulation",)


def test_duplicate_key_and_boolean_key(study_text):
    err = _error(study_text + "name: again\n")
    assert "duplicate key" in str(err) and err.line == study_text.count("\n") + 1
    err = _error(study_text.replace("connections:", "on: 1\nconnections:"))
    assert "quote it" in str(err)


def test_invalid_yaml_has_line(study_text):
    err = _error(study_text.replace("  - robot.y -> guidance.y", "  - [robot.y"))
    assert err.line is not None and "invalid YAML" in str(err)


def test_bad_expression_is_a_load_error(study_text):
    text = study_text.replace("signal: robot.y,", "signal: \"__import__('os').system('true')\",")
    err = _error(text)
    assert err.path == ("checks", 0, "measure", "signal") and "is not allowed" in str(err)
    err = _error(study_text.replace("signal: robot.y,", "signal: \"__import__('os')\","))
    assert "unknown function '__import__'" in str(err)


def test_unknown_variable_in_connection_suggests(study_text):
    text = study_text.replace("robot.theta -> controller.theta", "robot.thta -> controller.theta")
    err = _error(text, build=True)
    assert err.path == ("connections", 4) and err.line == _line(text, "robot.thta")
    assert "did you mean 'theta'" in str(err)


def test_unknown_block_in_connection(study_text):
    text = study_text.replace("guidance.gx -> controller.gx", "guidence.gx -> controller.gx")
    err = _error(text, build=True)
    assert "unknown block 'guidence'" in str(err) and "did you mean 'guidance'" in str(err)


def test_unknown_model_and_parameter(study_text):
    err = _error(study_text.replace("model: fsr_kinematic", "model: fsr_kinematik"), build=True)
    assert err.path == ("blocks", "robot", "model") and "fsr_kinematic" in str(err)
    text = study_text.replace("{K1: 1.0, K2: 4.0}", "{K1: 1.0, K3: 4.0}")
    err = _error(text, build=True)
    assert err.path == ("blocks", "controller", "parameters", "K3") and "known: K1, K2" in str(err)
    assert err.line == _line(text, "K3")


def test_unknown_signal_column_in_check(study_text):
    text = study_text.replace("signal: robot.y,", "signal: robot.yy,")
    err = _error(text, build=True)
    assert err.path == ("checks", 0, "measure", "signal") and "did you mean 'robot.y'" in str(err)


def test_unconnected_signal_target_and_double_connection(study_text):
    text = study_text + "signals:\n  sat: {type: saturation, lower: -1, upper: 1, at: [robot.omega_hh]}\n"
    err = _error(text, build=True)
    assert err.path == ("signals", "sat", "at", 0) and "did you mean 'omega_h'" in str(err)
    text = study_text.replace("  - robot.y -> guidance.y\n", "  - robot.y -> guidance.y\n  - robot.x -> guidance.y\n")
    err = _error(text, build=True)
    assert "already connected" in str(err) and err.path == ("connections", 2)


def test_variant_errors(study_text):
    text = study_text + "variants:\n  fast:\n    parameters: {controler.K1: 4}\n"
    err = _error(text, build=True)
    assert err.path == ("variants", "fast", "parameters", "controler.K1") and "did you mean 'controller'" in str(err)
    text = study_text + "variants:\n  fast:\n    parameters: {controller.K9: 4}\n"
    err = _error(text, build=True)
    assert err.path == ("variants", "fast", "parameters", "controller.K9") and err.line == _line(text, "K9")
    text = study_text.replace("after: 1.5}", "after: 1.5, variant: slow}")
    err = _error(text, build=True)
    assert "unknown variant 'slow'" in str(err)


def test_ratio_needs_a_metric(study_text):
    text = study_text + ("variants:\n  fast: {parameters: {controller.K1: 4}}\n"
                         "metrics:\n  ts: {type: settling_time, signal: robot.y, tolerance: 0.1}\n")
    text = text.replace("measure: {type: band, signal: robot.y, after: 1.5}",
                        "measure: {type: ratio, metric: tss, numerator: fast, denominator: base}")
    err = _error(text, build=True)
    assert err.path == ("checks", 0, "measure", "metric") and "did you mean 'ts'" in str(err)


def test_saturation_needs_consistent_limits(study_text):
    text = study_text + "signals:\n  sat: {type: saturation, lower: 1, relative: 0.5, at: [robot.phi]}\n"
    err = _error(text)
    assert err.path == ("signals", "sat") and "either" in str(err)


def test_field_errors_are_anchored(study_text):
    text = study_text.replace("  speed: 1.0\n", "  sped: 1.0\n")
    err = _error(text, build=True)
    assert err.path == ("field", "sped") and err.line == _line(text, "sped") and "not permitted" in str(err)
    err = _error(study_text.replace("  type: centerline", "  type: centreline"), build=True)
    assert err.path == ("field",) and "centreline" in str(err)


def test_variant_overrides_apply(study_text):
    text = study_text + ("signals:\n  noise: {type: uniform_noise, low: -0.1, high: 0.1, at: [robot.phi]}\n"
                         "variants:\n  quiet:\n    parameters: {controller.K1: 2}\n    start: {robot.y: -2}\n"
                         "    signals: {noise: null}\n")
    loaded = load_study(text, source="s.yaml")
    fields = build_fields(loaded)
    quiet = build_system(loaded, "quiet", fields)
    base = build_system(loaded, "base", fields)
    assert "noise" in base.system.blocks and "noise" not in quiet.system.blocks
    assert quiet.config.blocks["controller"].parameters["K1"] == 2
    assert quiet.config.blocks["robot"].start == {"x": 0.0, "y": -2, "theta": 1.5707963267948966}
    assert loaded.config.blocks["controller"].parameters["K1"] == 1.0  # the base is untouched


def test_check_window_after_the_run_is_an_error(study_text):
    text = study_text.replace("after: 1.5}", "after: 2.5}")
    err = _error(text, build=True)
    assert err.path == ("checks", 0, "measure", "after") and "after the run's end" in str(err)
    loaded = load_study(study_text.replace("after: 1.5}", "after: 1.8}"), source="s.yaml")
    prepare(loaded)  # fine for the full run (2 s) ...
    with pytest.raises(StudyError, match="quick"):
        prepare(loaded, quick=True)  # ... but not for the quick one (1.6 s)


def test_simulation_settings_are_checked(study_text):
    err = _error(study_text.replace("  fused: true\n", "  fused: true\n  master: variable\n"))
    assert err.path == ("simulation",) and "fused: false" in str(err)
    err = _error(study_text.replace("stop_time: 2.0", "stop_time: 2.005"))
    assert "whole number of steps" in str(err)
    text = study_text + "variants:\n  long:\n    simulation: {stop_time: 2.001}\n"
    err = _error(text, build=True)
    assert err.path == ("variants", "long", "simulation") and "whole number" in str(err)


def test_parameter_error_names_are_checked(study_text):
    text = study_text + "signals:\n  err: {type: parameter_error, block: controller, parameters: {LL: 0.5}}\n"
    err = _error(text, build=True)
    assert err.path == ("signals", "err", "parameters", "LL") and "did you mean 'L'" in str(err)
    text = study_text + "signals:\n  err: {type: parameter_error, block: guidance, parameters: {L: 0.5}}\n"
    err = _error(text, build=True)
    assert err.path == ("signals", "err", "block") and "unknown model or FMU block 'guidance'" in str(err)


def test_model_parameters_are_numbers(study_text):
    text = study_text.replace("{K1: 1.0, K2: 4.0}", "{K1: fast, K2: 4.0}")
    err = _error(text, build=True)
    assert err.path == ("blocks", "controller", "parameters", "K1") and "takes a number" in str(err)


@pytest.mark.parametrize("measure", ["{type: obstacle_samples, robot: robot}",
                                     "{type: path_fitness_gain, robot: robot, target: [1.0, 0.0]}"])
def test_grid_measurements_on_an_analytic_field_fail_before_the_run(study_text, measure):
    text = study_text + f"  - name: grid\n    measure: {measure}\n    max: 0\n"
    err = _error(text, build=True)
    assert err.path == ("checks", 1, "measure", "type") and err.line == _line(text, "name: grid") + 1
    assert "needs a field with a workspace" in str(err) and "'field' is analytic" in str(err)


def test_path_fitness_needs_a_gamma_map(study_text, tmp_path):
    grid = "field:\n  workspace: {extent: [-5, 5, -5, 5], resolution: 0.5, target: [1, 0]}\n"
    text = study_text.replace("field:\n  type: centerline\n  speed: 1.0\n  gain: 1.0\n", grid)
    text += "  - name: fit\n    measure: {type: path_fitness_gain, robot: robot, target: [1.0, 0.0]}\n    min: 0\n"
    loaded = load_study(text, source="s.yaml")
    with pytest.raises(StudyError) as info:
        prepare(loaded)
    assert info.value.path == ("checks", 1, "measure", "type") and "gamma (cost) map" in str(info.value)
    obstacles = text.replace("type: path_fitness_gain, robot: robot, target: [1.0, 0.0]",
                             "type: obstacle_samples, robot: robot")
    prepare(load_study(obstacles, source="s.yaml"))  # a workspace without a gamma map is enough for obstacles


def test_binary_study_file_is_a_study_error(tmp_path, capsys):
    from cosim.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"name: x\n\xff\xfe\x00garbage")
    with pytest.raises(StudyError) as info:
        load_study(bad)
    assert info.value.source == str(bad) and "not UTF-8" in str(info.value)
    assert main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert "not UTF-8" in capsys.readouterr().err and not (tmp_path / "out").exists()


@pytest.mark.parametrize("what, change", [("parameters", "guidance.speed: 2.0"), ("start", "guidance.x: 1.0")])
def test_variant_cannot_change_a_field_block(study_text, what, change):
    text = study_text + f"variants:\n  fast:\n    {what}: {{{change}}}\n"
    err = _error(text, build=True)
    assert err.path == ("variants", "fast", what, change.split(":")[0]) and err.line == _line(text, change)
    assert "'guidance' is a field block" in str(err) and "'fields' key" in str(err)


def test_lyapunov_expression_uses_the_variants_parameters(study_text):
    text = study_text + ("  - name: xi\n    measure: {type: lyapunov_increase, function: \"controller.K1 * guidance.V\","
                         " variant: k1_4}\n    max: 1.0e9\n"
                         "variants:\n  k1_4:\n    parameters: {controller.K1: 4.0}\n")
    built, _ = prepare(load_study(text, source="s.yaml"))
    assert built["base"].parameters["controller.K1"] == 1.0 and built["k1_4"].parameters["controller.K1"] == 4.0
    bad = text.replace("controller.K1 * guidance.V", "controller.K9 * guidance.V")
    err = _error(bad, build=True)
    assert err.path == ("checks", 1, "measure", "function") and "unknown variable 'controller.K9'" in str(err)


@pytest.mark.parametrize("expr", ["atan2(robot.y)", "hypot(robot.x, robot.y, robot.x)", "sin()"])
def test_wrong_argument_count_is_a_study_error_with_the_line(study_text, expr):
    text = study_text.replace("signal: robot.y, after: 1.5", f"signal: \"{expr}\", after: 1.5")
    err = _error(text)
    assert err.line == _line(text, expr) and err.path == ("checks", 0, "measure", "signal")
    assert "takes" in str(err) and str(err).count(repr(expr)) == 1  # quoted once, not again as "(got ...)"
