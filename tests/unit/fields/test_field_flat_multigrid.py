"""An iterative solve resolves U = 1 - V only down to 1e-3 tol: on a maze most free cells lie
below that, so multigrid must never hand back a silently flat Dirichlet field: "auto" falls
back to sparse LU, an explicit "multigrid" warns and records it."""

import argparse
import warnings

import numpy as np
import pytest
import yaml

from cosim.fields import FieldWarning, SolverSpec, Workspace, WorkspaceSpec, add_obstacle, load_field, solve
from cosim.fields import solvers
from cosim.fields.block import build_field, parse_field_spec
from cosim.fields.command import run
from cosim.fields.path import gradient_path
from cosim.fields.workspace import Circle


def maze_with(studies, **solver):
    data = yaml.safe_load((studies / "maze.yaml").read_text())
    data["solver"] = {**data["solver"], **solver}
    return data


def test_explicit_multigrid_on_the_maze_warns_and_records_the_floored_cells(studies):
    with pytest.warns(FieldWarning, match=r"maze.yaml: solver.backend 'multigrid' .* [0-9]+ of 6899 free cells "
                                          r"are below it .*use solver.backend: direct"):
        field = build_field(parse_field_spec(maze_with(studies, backend="multigrid"), "maze.yaml"),
                            base=studies, source="maze.yaml")
    info = field.solution.info
    assert info.method == "gmg-pcg" and "free cells are below it and their guidance is flat" in info.note
    n = int(info.note.split(";")[1].split()[0])
    assert n > 0.5 * 6899  # most of the maze: the reviewer's 6246 of 6899


def test_auto_falls_back_to_direct_when_multigrid_would_be_flat(studies, monkeypatch, tmp_path, capsys):
    direct = load_field(studies / "maze.yaml").solution
    monkeypatch.setattr(solvers, "DIRECT_LIMIT", 0)  # "auto" picks multigrid as for a large grid
    field = load_field(studies / "maze.yaml")
    info = field.solution.info
    assert info.method == "splu" and "re-solved by sparse LU" in info.note
    assert info.note.startswith("auto: multigrid left") and "of 6899 free cells" in info.note
    np.testing.assert_array_equal(field.solution.log_u, direct.log_u)
    assert np.linalg.norm(field.direction(field.start[None])) > 1e-3  # not flat at the start
    path = gradient_path(field)
    assert np.linalg.norm(path[-1] - field.target) < 1e-12
    # and `cosim field` says so
    assert run(argparse.Namespace(field=studies / "maze.yaml", out=tmp_path, no_plot=True)) == 0
    assert "note: auto: multigrid left" in capsys.readouterr().out


def test_multigrid_is_kept_where_it_resolves_every_cell(monkeypatch):
    monkeypatch.setattr(solvers, "DIRECT_LIMIT", 0)
    ws = Workspace(WorkspaceSpec(extent=[0, 10, 0, 10], resolution=0.25, start=[2, 2], target=[7, 7],
                                 obstacles=[{"type": "circle", "center": [4, 6], "radius": 1}]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        info = solve(ws, SolverSpec()).info
        assert solve(ws, SolverSpec(backend="multigrid")).info.note == ""
    assert info.method == "gmg-pcg" and info.note == ""


def test_incremental_update_on_the_maze(studies):
    """The old U comes from log U (1 - V rounds it to 0), and a multigrid box that would be flat is an error."""
    sol = load_field(studies / "maze.yaml").solution
    shape = Circle(type="circle", center=(24.5, 24.5), radius=1.0)
    local, info = add_obstacle(sol, shape)
    r0, r1, c0, c1 = info.box
    outside = np.ones(sol.V.shape, bool)
    outside[r0:r1, c0:c1] = False
    keep = outside & ~local.problem.fixed
    np.testing.assert_array_equal(local.log_u[keep], sol.log_u[keep])
    assert np.isfinite(local.log_u[~local.problem.fixed]).all()
    with pytest.warns(FieldWarning, match=r"'multigrid' .* free cells are below it"):
        flat, _ = add_obstacle(sol, shape, backend="multigrid")
    assert "guidance is flat" in flat.info.note
