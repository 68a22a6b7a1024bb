"""`backend: auto` factorizes up to DIRECT_LIMIT free cells and uses multigrid above, at the real
threshold (README: the direct/multigrid switch), and both give the same field."""

from __future__ import annotations

import numpy as np

from cosim.fields.problem import GridProblem
from cosim.fields.solvers import DIRECT_LIMIT, solve_linear


def _problem(n_free: int) -> GridProblem:
    """A square grid with a fixed ring (one hot cell on it) and extra fixed cells from the far corner,
    leaving exactly ``n_free`` free ones."""
    side = int(np.ceil(np.sqrt(n_free))) + 2
    fixed = np.zeros((side, side), bool)
    fixed[[0, -1], :] = fixed[:, [0, -1]] = True
    values = np.zeros((side, side))
    values[0, side // 2] = 1.0
    extra = int((~fixed).sum()) - n_free
    interior = np.flatnonzero(~fixed.ravel())[::-1][:extra]  # fix cells from the far corner
    fixed.ravel()[interior] = True
    assert int((~fixed).sum()) == n_free
    cx, cy = np.ones((side, side + 1)), np.ones((side + 1, side))
    return GridProblem(cx, cy, fixed, values, np.zeros_like(fixed))


def test_auto_switches_at_direct_limit():
    assert DIRECT_LIMIT == 40_000  # documented in README (fields section)
    at, above = _problem(DIRECT_LIMIT), _problem(DIRECT_LIMIT + 1)
    u_at, info_at = solve_linear(at, "auto")
    u_above, info_above = solve_linear(above, "auto")
    assert info_at.method == "splu"
    assert info_above.method != "splu" and info_above.iterations > 1
    # the same problem either way: multigrid to tol 1e-8 agrees with the factorization
    ref, _ = solve_linear(above, "direct")
    assert np.max(np.abs(u_above - ref)) < 1e-6
    assert np.max(u_at) == 1.0 and 0 < u_at[1, 101] < 1  # the direct solve conducts heat from the hot cell


def test_a_large_factorized_coarse_level_is_logged_as_a_slower_path(caplog, monkeypatch):
    """Coarsening that stops at a split (walls between coarse cells) factorizes that level: above
    SLOW_COARSE free cells the program says so (measured coarse levels: <= 2 624 cells on the benchmark maps)."""
    import logging

    from cosim.fields import multigrid

    ny = nx = 64
    fixed = np.zeros((ny, nx), bool)
    fixed[:, 1::2] = True  # one-cell walls every other column: 2x2 coarsening would merge the corridors
    fixed[0, 0::2] = False
    values = np.zeros((ny, nx))
    fixed[0, 0], values[0, 0] = True, 1.0
    cx, cy = np.ones((ny, nx + 1)), np.ones((ny + 1, nx))
    cx[:, 1:-1][:, 0::2] = 0.0  # no-flux walls: faces into the wall columns
    cx[:, 1:-1][:, 1::2] = 0.0
    problem = GridProblem(cx, cy, fixed, values, fixed & (values > 0))
    with caplog.at_level(logging.WARNING, logger="cosim.fields.multigrid"):
        mg = multigrid.MultigridPreconditioner(problem)
    assert mg.stopped_at_split and mg._coarse_cells.size <= multigrid.SLOW_COARSE and not caplog.records
    monkeypatch.setattr(multigrid, "SLOW_COARSE", 100)
    monkeypatch.setattr(multigrid, "_WARNED", set())  # warned once per process: another test may have been first
    with caplog.at_level(logging.WARNING, logger="cosim.fields.multigrid"):
        multigrid.MultigridPreconditioner(problem)
    (rec,) = caplog.records
    assert "coarsening stopped" in rec.getMessage() and "sparse LU" in rec.getMessage()


def test_auto_rescaled_pieces_of_a_large_grid_go_to_multigrid(studies, monkeypatch):
    """On a grid above DIRECT_LIMIT, `auto` factorizes only the rescaled solve's pieces up to PIECE_DIRECT
    free cells (batched), as `multigrid` does (factorizing pieces up to DIRECT_LIMIT made the 980^2 maze 0.47 -> 0.60 s):
    the same pieces go to the same solvers, so the iteration counts are equal; on a small grid `auto` is
    the direct solve throughout."""
    from cosim.fields import SolverSpec, Workspace, WorkspaceSpec, solve, solvers

    def maze(resolution):
        return Workspace(WorkspaceSpec(extent=[0, 49, 0, 49], resolution=resolution, start=[46.5, 46.5], target=[2.5, 2.5],
                                       map={"file": str(studies / "maze.png"), "extent": [0, 49, 0, 49],
                                            "kind": "occupancy"}),
                         source="maze")

    factorized = []
    plain = solvers.solve_linear

    def counted(p, backend="auto", tol=1e-8, x0=None):
        factorized.append(int((~p.fixed).sum()))
        return plain(p, backend, tol, x0)

    monkeypatch.setattr(solvers, "solve_linear", counted)
    large = maze(0.1)  # 490^2, 172 000 free cells
    auto, mg = (solve(large, SolverSpec(backend=b)) for b in ("auto", "multigrid"))
    assert int((~auto.problem.fixed).sum()) > DIRECT_LIMIT
    assert auto.info.method == "rescaled gmg-pcg" and auto.info.iterations == mg.info.iterations
    assert factorized == []  # pieces up to PIECE_DIRECT are batched into one LU (rescaled._solve_small), none alone
    assert np.array_equal(np.isfinite(auto.log_u), np.isfinite(mg.log_u))
    factorized.clear()
    small = solve(maze(0.25), SolverSpec(backend="auto"))  # 196^2: one factorization of the whole grid
    assert small.info.method == "splu" and factorized == [int((~small.problem.fixed).sum())]
