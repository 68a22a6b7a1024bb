"""Field files are validated as strictly as study files (issue 10): unknown keys, a string or a boolean
where a number is expected, a fraction for a count, NaN, inf and overflowing numbers are each one
`error: FILE:LINE: key.path: ...` line with exit 2, before anything is solved or written."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosim.cli import main
from cosim.fields.block import parse_field_spec
from cosim.study.loader import load_yaml, read_source

ROOT = Path(__file__).resolve().parents[3]
GRID = """\
workspace:
  extent: [0, 10, 0, 10]
  resolution: 0.5
  start: [1, 1]
  target: [8, 8]
  obstacles:
    - {type: circle, center: [4, 4], radius: 1}
solver: {method: dirichlet, tol: 1.0e-8}
guidance: {mode: normalized, scale: 1.0, radius: 1.0}
"""
POINT = "name: p\ntype: point\ntarget: [1, 0]\ngain: 1.0\n"

CASES = {  # name: (file text, line, key path, message)
    "unknown key": (POINT.replace("gain:", "gainn:"), 4, "gainn", "unknown key 'gainn' (not permitted here)"),
    "string number": (POINT.replace("gain: 1.0", 'gain: "2"'), 4, "gain", "Input should be a valid number (got '2')"),
    "bool number": ("type: centerline\nspeed: yes\n", 2, "speed", "Input should be a valid number (got True)"),
    "nan point": (POINT.replace("[1, 0]", "[1, .nan]"), 3, "target[1]", "Input should be a finite number (got nan)"),
    "inf": (POINT.replace("gain: 1.0", "gain: .inf"), 4, "gain", "Input should be a finite number (got inf)"),
    "overflow": (POINT.replace("gain: 1.0", "gain: 1e400"), 4, "gain", "Input should be a finite number (got inf)"),
    "string resolution": (GRID.replace("resolution: 0.5", 'resolution: "0.5"'), 3, "workspace.resolution",
                          "Input should be a valid number (got '0.5')"),
    "nan extent": (GRID.replace("[0, 10, 0, 10]", "[0, 10, 0, .nan]"), 2, "workspace.extent[3]",
                   "Input should be a finite number (got nan)"),
    "string radius": (GRID.replace("radius: 1}", 'radius: "1"}'), 7, "workspace.obstacles[0].radius",
                      "Input should be a valid number (got '1')"),
    "nan tol": (GRID.replace("tol: 1.0e-8", "tol: .nan"), 8, "solver.tol", "Input should be a finite number (got nan)"),
    "nan formula parameter": ("type: formula\nV: x**2 + a*y\nparameters: {a: .nan}\n", 3, "parameters.a",
                              "Input should be a finite number (got nan)"),
    "list for a point": (POINT.replace("[1, 0]", "[1, 0, 2]"), 3, "target", "Tuple should have at most 2 items"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_malformed_field_file_is_one_error_line_with_exit_2(tmp_path, capsys, case):
    text, line, key, message = CASES[case]
    path = tmp_path / "f.yaml"
    path.write_text(text)
    assert main(["field", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {path}:{line}: {key}: {message}"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.yaml"]  # nothing solved or written


def test_the_strict_file_still_takes_yaml_ints_for_floats_and_lists_for_points(tmp_path):
    spec = parse_field_spec({"type": "point", "target": [1, 0], "gain": 2})
    assert spec.target == (1.0, 0.0) and spec.gain == 2.0 and isinstance(spec.gain, float)


@pytest.mark.parametrize("path", sorted((ROOT / "studies" / "fields").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_field_file_passes_the_strict_schema(path):
    data, marks = load_yaml(read_source(path, "field file"), str(path))
    parse_field_spec(data, str(path), marks)
