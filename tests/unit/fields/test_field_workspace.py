"""Workspace YAML, rasterization, inside_obstacle and the bad-input errors."""

import numpy as np
import pytest
from PIL import Image

from cosim.fields import FieldError, Workspace, WorkspaceSpec, load_field


def ws(base_dir=None, **kw):
    base = dict(extent=[0, 10, 0, 10], resolution=0.1, start=[1, 1], target=[9, 9])
    base.update(kw)
    return Workspace(WorkspaceSpec(**base), base=base_dir)


def test_shapes_rasterize_to_their_area():
    w = ws(obstacles=[{"type": "circle", "center": [5, 5], "radius": 2},
                      {"type": "rectangle", "min": [0.5, 6], "max": [2.5, 9]},
                      {"type": "polygon", "points": [[6, 1], [9, 1], [9, 4]]}])
    cell = w.hx * w.hy
    assert w.blocked.sum() * cell == pytest.approx(np.pi * 4 + 6 + 4.5, rel=0.02)
    p = np.array([[5, 5], [5, 7.1], [1.5, 7], [8.5, 1.5], [6.5, 3.5], [-1, 5]])
    np.testing.assert_array_equal(w.inside_obstacle(p), [True, False, True, True, False, True])


def test_segment_is_a_line_obstacle_of_given_width():
    w = ws(obstacles=[{"type": "segment", "start": [2, 5], "end": [8, 5], "width": 0.4}])
    p = np.array([[5, 5.15], [5, 5.25], [8.1, 5], [1.7, 5]])
    np.testing.assert_array_equal(w.inside_obstacle(p), [True, False, True, False])


@pytest.mark.parametrize("suffix", [".npy", ".csv", ".png"])
def test_occupancy_maps_in_three_formats_agree(tmp_path, suffix):
    occ = np.zeros((20, 40))
    occ[2:6, 30:35] = 1.0  # near the top (row 0 = top edge) and to the right
    path = tmp_path / f"map{suffix}"
    if suffix == ".npy":
        np.save(path, occ)
    elif suffix == ".csv":
        np.savetxt(path, occ, delimiter=",")
    else:
        Image.fromarray(((1 - occ) * 255).astype(np.uint8)).save(path)
    w = ws(tmp_path, extent=[0, 20, 0, 10], resolution=0.5, start=[1, 1], target=[2, 2],
           map={"file": path.name, "extent": [0, 20, 0, 10]})
    # pixel (row 2..5, col 30..34) covers x in [15, 17.5], y in [7, 9]
    assert w.inside_obstacle(np.array([[16, 8]]))[0] and not w.inside_obstacle(np.array([[16, 2]]))[0]
    assert w.blocked.sum() == 5 * 4 * 1  # 2.5 x 2 m at 0.5 m cells


def test_yaml_file_loads_and_names_keys_on_error(tmp_path):
    f = tmp_path / "f.yaml"
    f.write_text("workspace:\n  extent: [0, 10, 0, 10]\n  resolution: 0.5\n  target: [5, 5]\n  colour: red\n")
    with pytest.raises(FieldError, match=r"f.yaml.*workspace.colour"):
        load_field(f)
    f.write_text("workspace:\n  extent: [0, 10, 0, 10]\n  resolution: 0.5\n  target: [5, 5]\nsolver: {method: magic}\n")
    with pytest.raises(FieldError, match=r"solver.method"):
        load_field(f)


@pytest.mark.parametrize("kw,pattern", [
    (dict(target=[5, 5], obstacles=[{"type": "circle", "center": [5, 5], "radius": 1}]), r"target \[5.0, 5.0\] is inside an obstacle"),
    (dict(start=[11, 5]), r"start \[11.0, 5.0\] is outside the domain"),
    (dict(target=[5, -0.5]), r"target \[5.0, -0.5\] is outside the domain"),
    (dict(obstacles=[{"type": "rectangle", "min": [4, 0], "max": [5, 10]}]), "disconnected free regions"),
    (dict(obstacles=[{"type": "rectangle", "min": [0, 0], "max": [10, 10]}]), "no free space"),
    (dict(target=[5.05, 5.05], obstacles=[{"type": "rectangle", "min": [x - 0.04, y - 0.04], "max": [x + 0.04, y + 0.04]}
                                          for x, y in ((4.95, 5.05), (5.15, 5.05), (5.05, 4.95), (5.05, 5.15))]),
     r"target \[5.05, 5.05\] is enclosed"),  # its four neighbours blocked (a random map's corner cell, found by a probe)
    (dict(extent=[0, -1, 0, 10]), "xmax > xmin"),
])
def test_bad_workspaces_raise_clear_errors(kw, pattern):
    with pytest.raises((FieldError, ValueError), match=pattern):
        ws(**kw)


@pytest.mark.parametrize("bad,pattern", [(np.nan, "NaN or negative"), (-0.5, "NaN or negative")])
def test_bad_cost_map_values(tmp_path, bad, pattern):
    g = np.ones((10, 10))
    g[3, 4] = bad
    np.save(tmp_path / "g.npy", g)
    spec = WorkspaceSpec(extent=[0, 10, 0, 10], resolution=0.5, start=[1, 1], target=[9, 9],
                         map={"file": "g.npy", "extent": [0, 10, 0, 10], "kind": "gamma"})
    with pytest.raises(FieldError, match=rf"g.npy.*{pattern}.*row 3, column 4"):
        Workspace(spec, base=tmp_path)


@pytest.mark.parametrize("extent,pattern", [([0, 20, 0, 10], "non-square pixels"), ([2, 10, 0, 10], "does not cover")])
def test_mismatched_map_extent(tmp_path, extent, pattern):
    np.save(tmp_path / "g.npy", np.ones((10, 10)))
    spec = WorkspaceSpec(extent=[0, 10, 0, 10], resolution=0.5, start=[1, 1], target=[9, 9],
                         map={"file": "g.npy", "extent": extent, "kind": "gamma"})
    with pytest.raises(FieldError, match=pattern):
        Workspace(spec, base=tmp_path)


def test_gamma_zero_is_forbidden(tmp_path):
    g = np.ones((10, 10))
    g[:, 5] = 0.0  # a forbidden column splits the map
    np.save(tmp_path / "g.npy", g)
    spec = WorkspaceSpec(extent=[0, 10, 0, 10], resolution=0.5, start=[1, 1], target=[9, 9],
                         map={"file": "g.npy", "extent": [0, 10, 0, 10], "kind": "gamma"})
    with pytest.raises(FieldError, match="disconnected"):
        Workspace(spec, base=tmp_path)


def test_missing_map_file_is_named(tmp_path):
    spec = WorkspaceSpec(extent=[0, 10, 0, 10], resolution=0.5, target=[9, 9],
                         map={"file": "nothere.png", "extent": [0, 10, 0, 10]})
    with pytest.raises(FieldError, match="nothere.png does not exist"):
        Workspace(spec, base=tmp_path)


def test_schema_errors_name_the_key_without_union_tags_and_the_line(tmp_path):
    f = tmp_path / "f.yaml"
    f.write_text("name: x\nworkspace:\n  extent: [0, 10, 0, 10]\n  resolution: 0.5\n  target: [5, 5]\n"
                 "  obstacles:\n    - {type: rectangle, min: [1, 1], max: [2, 2]}\n"
                 "    - type: circle\n      center: [3, 3]\n      radius: -1\n")
    with pytest.raises(FieldError) as info:
        load_field(f)
    err = info.value
    assert str(err).startswith(f"{f}:10: workspace.obstacles[1].radius: Input should be greater than 0")
    assert err.path == ("workspace", "obstacles", 1, "radius") and err.line == 10
    assert "grid." not in str(err) and "circle.radius" not in str(err)
    f.write_text("type: formula\nV: x\nV: y\n")
    with pytest.raises(FieldError, match=r"f.yaml:3: V: duplicate key"):
        load_field(f)
    f.write_text("type: formula\nV: x\nparameters: {k: one}\n")
    with pytest.raises(FieldError, match=r"f.yaml:3: parameters.k: "):
        load_field(f)
    # the field: section of a study file, and a dict without marks (no line)
    f.write_text("field:\n  type: point\n  target: [0, 0]\n  gain: -1\n")
    with pytest.raises(FieldError, match=r"f.yaml:4: field.gain: "):
        load_field(f)
    with pytest.raises(FieldError, match=r"^field: workspace.obstacles\[0\].radius: "):
        load_field({"workspace": {"extent": [0, 10, 0, 10], "resolution": 0.5, "target": [5, 5],
                                  "obstacles": [{"type": "circle", "center": [3, 3], "radius": 0}]}})


def test_obstacles_rasterized_in_their_bounding_boxes_match_every_centre_tested():
    """Each shape is tested only at the cell centres inside its bounding box (2048^2 with 120 obstacles:
    0.12 s, was 14.7 s); the mask equals testing every centre against every shape."""
    obstacles = [{"type": "rectangle", "min": [0.1, 0.2], "max": [0.3, 0.25]},
                 {"type": "circle", "center": [0.5, 0.5], "radius": 0.1},
                 {"type": "circle", "center": [0.98, 0.02], "radius": 0.2},  # crosses the domain edge
                 {"type": "polygon", "points": [[0.6, 0.1], [0.9, 0.15], [0.7, 0.4]]},
                 {"type": "segment", "start": [0.1, 0.9], "end": [0.4, 0.6], "width": 0.02}]
    ws = Workspace(WorkspaceSpec(extent=[0, 1, 0, 1], resolution=0.01, target=[0.9, 0.9], obstacles=obstacles))
    centres = ws.centers()
    brute = np.zeros(len(centres), bool)
    for shape in ws.obstacles:
        brute |= shape.contains(centres)
    assert brute.sum() > 500
    np.testing.assert_array_equal(ws.blocked, brute.reshape(ws.ny, ws.nx))
