"""Incremental obstacle update (section 2.2) against a full re-solve, and the CLI."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from cosim.fields import add_obstacle, load_field, solve
from cosim.fields.workspace import Circle
from cosim.outdir import MARKER


@pytest.mark.parametrize("name", ["cluttered_7_10.yaml", "neumann.yaml"])
@pytest.mark.parametrize("center", [(25.0, 12.0), (35.0, 35.0)])
def test_local_resolve_matches_full_resolve(studies, name, center):
    field = load_field(studies / name)
    sol = field.solution
    shape = Circle(type="circle", center=center, radius=1.5)
    local, info = add_obstacle(sol, shape)
    full = solve(local.workspace, sol.spec)
    r0, r1, c0, c1 = info.box
    assert 0 < info.cells < 0.5 * sol.V.size  # only a neighbourhood was re-solved
    assert info.residual < 1e-8
    newly = local.workspace.blocked & ~sol.workspace.blocked
    assert newly.any() and local.problem.fixed[newly].all()
    free = ~local.problem.fixed
    change = np.abs(full.V - sol.V)[free].max()
    err = np.abs(local.V - full.V)[free].max()
    # the local update captures most of the change: 90% for the Dirichlet HPF; an eq 1 field
    # shifts V everywhere (the obstacle changes the resistance between start and target), so
    # there a local box captures only about 75%
    assert err < (0.1 if sol.log_u is not None else 0.3) * change
    if local.log_u is not None:  # log U, where the guidance direction comes from, less well: measured 11-24 %
        err_log = np.abs(local.log_u[free] - full.log_u[free]).max()
        change_log = np.abs(sol.log_u[free] - full.log_u[free]).max()
        assert 0.05 * change_log < err_log < 0.3 * change_log
    wider, _ = add_obstacle(sol, shape, margin=60)
    assert np.abs(wider.V - full.V)[free].max() < err  # and more with a wider box
    if local.log_u is not None:  # and far from the obstacle the old digits survive untouched
        outside = np.ones(sol.V.shape, bool)
        outside[r0:r1, c0:c1] = False
        assert np.array_equal(local.V[outside & ~local.problem.fixed], sol.V[outside & ~local.problem.fixed])


def test_cli_writes_outputs_and_reports(tmp_path, studies):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "field", str(studies / "maze.yaml"), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "solve time" in proc.stdout and "relative residual" in proc.stdout and "reaches the target" in proc.stdout
    V = np.load(out / "V.npy")
    field = load_field(studies / "maze.yaml")
    np.testing.assert_array_equal(V, field.solution.V)
    path = pd.read_csv(out / "path.csv")
    assert list(path.columns) == ["x", "y"] and np.allclose(path.iloc[-1], field.target)
    assert (out / "field.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [MARKER]  # no temporary files left
    assert sorted(p.name for p in out.parent.iterdir() if p.name.startswith(".")) == []


def test_cli_bad_input_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("workspace:\n  extent: [0, 10, 0, 10]\n  resolution: 0.5\n  target: [5, 5]\n"
                   "  obstacles:\n    - {type: circle, center: [5, 5], radius: 2}\n")
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "field", str(bad), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "bad.yaml" in proc.stderr and "target [5.0, 5.0] is inside an obstacle" in proc.stderr


def test_add_obstacle_warm_starts_its_local_multigrid_solve(studies, monkeypatch):
    """README: the local re-solve is warm-started from the old field; measured against the same local
    problem started cold."""
    import cosim.fields.incremental as incremental
    from cosim.fields.solvers import solve_linear

    sol = load_field(studies / "neumann.yaml").solution
    calls = []

    def spy(problem, backend="auto", tol=1e-8, x0=None):
        calls.append((problem, tol, x0))
        return solve_linear(problem, backend, tol, x0=x0)

    monkeypatch.setattr(incremental, "solve_linear", spy)
    add_obstacle(sol, Circle(type="circle", center=(25.0, 12.0), radius=1.5), backend="multigrid")
    (problem, tol, x0), = calls
    assert x0 is not None
    _, warm = solve_linear(problem, "multigrid", tol, x0=x0)
    _, cold = solve_linear(problem, "multigrid", tol)
    assert warm.iterations <= cold.iterations - 2, (warm.iterations, cold.iterations)  # measured 9 against 11
