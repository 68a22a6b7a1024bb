"""Mazes at multigrid speed: the rescaled log U solve gives guidance in every free cell (U = 1 - V
reaches 1e-120 here), agrees with the componentwise-accurate sparse LU, and every BVP variant's
multigrid converges in a bounded number of iterations on a maze (link-aware interpolation)."""

import numpy as np
import pytest
import yaml

from cosim.fields import SolverSpec, Workspace, WorkspaceSpec, add_obstacle, build_problem, gradient_paths, solve
from cosim.fields import solvers
from cosim.fields.block import grid_field
from cosim.fields.workspace import Circle


def maze(studies, resolution=0.5, **extra):
    data = yaml.safe_load((studies / "maze.yaml").read_text())["workspace"]
    return Workspace(WorkspaceSpec(**{**data, "resolution": resolution, **extra}), base=studies, source="maze.yaml")


def ascent_reaches_target(ws, log_u):
    """Discrete steepest ascent of log U over 4-neighbours from every free cell ends at the target."""
    free = np.isfinite(log_u)
    pad = np.full((ws.ny + 2, ws.nx + 2), -np.inf)
    pad[1:-1, 1:-1] = log_u
    nbrs = np.stack([pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]])
    best = nbrs.argmax(axis=0)
    target = ws.cell_of(ws.target)
    others = free.copy()
    others[target] = False
    assert (nbrs.max(axis=0) > log_u)[others].all()  # a strictly better neighbour everywhere but the target
    step = np.array([(-1, 0), (1, 0), (0, -1), (0, 1)])
    pos = np.argwhere(free)
    for _ in range(int(free.sum())):
        at = (pos[:, 0] == target[0]) & (pos[:, 1] == target[1])
        if at.all():
            return True
        pos = np.where(at[:, None], pos, pos + step[best[pos[:, 0], pos[:, 1]]])
    return False


@pytest.mark.parametrize("first_band", [False, True], ids=["whole-grid first stage", "banded first stage"])
def test_rescaled_multigrid_reproduces_the_lu_solution_on_the_maze(studies, monkeypatch, first_band):
    from cosim.fields import rescaled

    ws = maze(studies)
    lu = solve(ws, SolverSpec(backend="direct"))
    monkeypatch.setattr(solvers, "PIECE_DIRECT", 0)  # every sub-domain by multigrid
    if first_band:  # as on grids of 65 536 free cells and more: the first stage is a band around the target
        monkeypatch.setattr(rescaled, "FIRST_BAND_MIN", 0)
        monkeypatch.setattr(rescaled, "FIRST_DEPTH", 0.6)  # 0.6 sqrt(6 900) = 49 steps, of a maze 1 100 steps long
    mg = solve(ws, SolverSpec(backend="multigrid"))
    free = ~mg.problem.fixed
    assert lu.info.method == "splu" and lu.log_u[free].min() / np.log(10) < -110  # 1 - V below 1e-110
    assert mg.info.method == "rescaled gmg-pcg" and "rescaled stages" in mg.info.note
    assert mg.info.solves > 10 and mg.info.iterations <= 12 * mg.info.solves
    err = np.abs(mg.log_u[free] - lu.log_u[free])
    # measured 1.9e-5 over a range of 258 in log U with a whole-grid first stage, 4.5e-6 with a 49-step
    # first band; each stage's bound is 1 / ACCEPT_MARGIN = 1e-4 (1.8e-3 when the pieces stopped at tol 1e-8
    # and accepted U down to 1e-7; 3.2e-6 and 4.5e-6 with initial guesses only from 10x the resolved level,
    # which on the 196^2 maze left 3.2e-4 where 0.1x leaves 3.8e-5)
    assert err.max() < (1e-5 if first_band else 3e-5)
    assert ascent_reaches_target(ws, mg.log_u)


def test_guidance_in_every_free_cell_of_a_finer_maze(studies):
    """196 x 196 cells by multigrid (27 599 free): a non-zero direction at every free cell centre,
    discrete ascent and the eq 2 gradient path reach the target from every (sampled) free cell."""
    ws = maze(studies, 0.25)
    sol = solve(ws, SolverSpec(backend="multigrid"))
    free = ~sol.problem.fixed
    assert np.isfinite(sol.log_u[free]).all() and sol.log_u[free].min() / np.log(10) < -120
    assert ascent_reaches_target(ws, sol.log_u)
    field = grid_field(sol, "maze")
    cells = np.argwhere(free)
    centres = np.column_stack([ws.x[cells[:, 1]], ws.y[cells[:, 0]]])
    assert (np.linalg.norm(field.direction(centres), axis=1) > 0.5).all()  # unit near the target, |grad log U| far
    ends = np.array([p[-1] for p in gradient_paths(field, centres[::97])])
    assert np.all(np.linalg.norm(ends - field.target, axis=1) == 0.0)


def _gamma_maze(studies, tmp_path):
    from PIL import Image

    occ = 1 - np.asarray(Image.open(studies / "maze.png").convert("L"), float) / 255
    g = np.where(occ > 0.5, 0.0, 0.3 + 0.7 * np.random.default_rng(0).random(occ.shape))
    np.save(tmp_path / "g.npy", g)
    return {"map": {"file": str(tmp_path / "g.npy"), "extent": [0, 49, 0, 49], "kind": "gamma"}}


@pytest.mark.parametrize("method", ["neumann", "oriented", "gamma", "dirichlet", "directional"])
def test_every_variant_converges_in_bounded_iterations_on_the_maze(studies, tmp_path, monkeypatch, method):
    """Before link-aware interpolation eq 1 on this maze took 43 iterations (71 at 980^2)."""
    monkeypatch.setattr(solvers, "PIECE_DIRECT", 0)
    extra = {"target_direction": (0, 1)} if method == "oriented" else {}
    if method == "gamma":
        extra = _gamma_maze(studies, tmp_path)
    spec = {"method": method, "backend": "multigrid"}
    if method == "directional":
        spec["directional"] = {"regions": [{"region": {"type": "rectangle", "min": [0, 0], "max": [49, 10]},
                                            "direction": [-1, 0]}]}
    ws = maze(studies, 0.25 if method in ("neumann", "oriented", "gamma") else 0.5, **extra)
    sol = solve(ws, SolverSpec(**spec))
    assert sol.info.residual <= 1e-8
    assert sol.info.iterations <= 12 * sol.info.solves  # measured 10 (linear), 4-6 per rescaled sub-domain
    if method == "directional":
        assert sol.switch_residual == 0.0 and sol.outer_iterations <= 20


def test_incremental_update_on_the_maze_keeps_guidance_everywhere(studies):
    ws = maze(studies)
    sol = solve(ws, SolverSpec())
    shape = Circle(type="circle", center=(24.5, 24.5), radius=1.0)
    full = solve(ws.with_obstacle(shape), SolverSpec())
    for backend in ("auto", "multigrid"):
        local, info = add_obstacle(sol, shape, backend=backend)
        r0, r1, c0, c1 = info.box
        outside = np.ones(sol.V.shape, bool)
        outside[r0:r1, c0:c1] = False
        keep = outside & ~local.problem.fixed
        np.testing.assert_array_equal(local.log_u[keep], sol.log_u[keep])
        free = ~local.problem.fixed
        assert np.isfinite(local.log_u[free]).all()
        box = (slice(r0, r1), slice(c0, c1))
        inside = free[box]
        # the local re-solve approximates the full one (old values on the box edge): measured 0.39 in log U
        # where the obstacle changed log U by up to 1.78
        err = np.abs(local.log_u[box][inside] - full.log_u[box][inside]).max()
        change = np.abs(sol.log_u[box][inside] - full.log_u[box][inside]).max()
        assert change > 1.0 and err < 0.3 * change



def test_a_maze_spanning_hundreds_of_orders_to_the_domain_edge(tmp_path):
    """1-cell corridors and no border wall: U spans over 700 orders (exp(-log U) overflows), the free
    cells touch the domain edge (the rescaled pieces carry the edge's ghost data) -- every free cell has
    a finite log U equal to the direct solve's, ascent reaches the target, and an obstacle added where
    U is below 1e-308 re-solves locally with guidance everywhere."""
    from cosim.fields.mazes import maze_occupancy

    occ = maze_occupancy(30, 1, 2, seed=5)[2:-2, 2:-2]
    n = occ.shape[0]
    np.save(tmp_path / "m.npy", occ)
    ws = Workspace(WorkspaceSpec(extent=[0, n, 0, n], resolution=0.5, start=[n - 0.5, n - 0.5], target=[0.5, 0.5],
                                 map={"file": str(tmp_path / "m.npy"), "extent": [0, n, 0, n], "kind": "occupancy"}),
                   source="deep")
    with np.errstate(over="raise", invalid="raise"):  # no overflow, no 0 * inf
        lu = solve(ws, SolverSpec(backend="direct"))
        mg = solve(ws, SolverSpec(backend="multigrid"))
    free = ~mg.problem.fixed
    assert free[:, 0].any() and lu.log_u[free].min() / np.log(10) < -700  # measured: 757 orders
    assert np.isfinite(mg.log_u[free]).all() and np.isfinite(lu.log_u[free]).all()
    assert np.abs(mg.log_u[free] - lu.log_u[free]).max() < 1e-6  # measured 1.1e-7 (8 stages; bound 1e-4 per stage)
    assert ascent_reaches_target(ws, mg.log_u)
    far = np.argwhere(free & (lu.log_u < -720 * np.log(10)) & (np.arange(n * 2)[None, :] > 4))[0]
    shape = Circle(type="circle", center=(float(ws.x[far[1]]), float(ws.y[far[0]])), radius=0.3)
    with np.errstate(over="raise", invalid="raise"):
        local, _ = add_obstacle(lu, shape)
    free2 = ~local.problem.fixed
    assert np.isfinite(local.log_u[free2]).all() and ascent_reaches_target(ws.with_obstacle(shape), local.log_u)


@pytest.mark.parametrize("corridor, wall, narrow", [(2, 1, True), (1, 2, True), (3, 1, False), (4, 2, False)])
def test_passages_narrower_than_three_cells_are_warned_about(tmp_path, caplog, corridor, wall, narrow):
    """Gradient paths of the guidance spline (4 x 4 cells) stall in 1-2-cell corridors (measured: 16-35 of
    40 paths, none from 3 cells on): building such a field warns, naming a cell; 3-cell corridors do not,
    and there every sampled path reaches the target."""
    import logging

    from cosim.fields.block import build_field
    from cosim.fields.mazes import maze_occupancy
    from cosim.fields.spec import GridFieldSpec

    occ = maze_occupancy(8, corridor, wall, seed=7)
    n = occ.shape[0]
    np.save(tmp_path / "m.npy", occ)
    spec = GridFieldSpec(type="grid", name="f", workspace={
        "extent": [0, n, 0, n], "resolution": 1.0, "target": [wall + 0.5, wall + 0.5],
        "map": {"file": str(tmp_path / "m.npy"), "extent": [0, n, 0, n], "kind": "occupancy"}})
    with caplog.at_level(logging.WARNING, logger="cosim.fields.block"):
        field = build_field(spec, source="narrow.yaml")
    warned = [r.getMessage() for r in caplog.records if "narrower than 3 cells" in r.getMessage()]
    free = ~field.workspace.blocked
    if narrow:
        assert len(warned) == 1 and warned[0].startswith("narrow.yaml: ")
        assert field.workspace.narrow_cells().sum() > 0.9 * free.sum()  # all but the target's corner
        return
    assert not warned and field.workspace.narrow_cells().sum() == 0
    cells = np.argwhere(free)[:: max(1, int(free.sum()) // 40)]
    starts = np.column_stack([field.workspace.x[cells[:, 1]], field.workspace.y[cells[:, 0]]])
    ends = np.array([p[-1] for p in gradient_paths(field, starts)])
    assert np.all(np.linalg.norm(ends - field.target, axis=1) <= 2.0)


def _thin_walled(tmp_path, rooms, corridor, wall, name="thin"):
    """A maze of many rooms at one pixel a cell (walls thinner than a coarse level's cells), start and
    target in opposite corners."""
    from cosim.fields.mazes import maze_occupancy

    occ = maze_occupancy(rooms, corridor, wall, seed=4)
    n = occ.shape[0]
    np.save(tmp_path / f"{name}.npy", occ)
    c = wall + 0.5
    return Workspace(WorkspaceSpec(extent=[0, n, 0, n], resolution=1.0, start=[n - c, n - c], target=[c, c],
                                   target_direction=(0, 1),
                                   map={"file": str(tmp_path / f"{name}.npy"), "extent": [0, n, 0, n], "kind": "occupancy"}),
                     source=name)


@pytest.mark.parametrize("method", ["neumann", "oriented"])
def test_walls_thinner_than_the_coarse_cells_keep_multigrid_convergent(tmp_path, caplog, method):
    """A 601^2 maze of 200 x 200 rooms (2-cell corridors, 1-cell walls): 2 x 2 coarsening merges corridors
    on a level of over 65 536 free cells, too large to factorize; that level is corrected by one
    smoothed-aggregation cycle instead.  Before, coarsening went on through the walls and eq 1 / eq 3 stopped
    at 200 iterations with residual 3e-4 (silently); now 22 iterations, the direct solve's field."""
    import logging

    from cosim.fields import multigrid

    ws = _thin_walled(tmp_path, 200, 2, 1)
    multigrid._WARNED.clear()
    with caplog.at_level(logging.WARNING, logger="cosim.fields.multigrid"):
        mg = solve(ws, SolverSpec(method=method, backend="multigrid"))
    assert mg.info.residual <= 1e-8 and mg.info.iterations <= 30  # measured 22
    assert any("algebraic multigrid" in r.getMessage() and "merge regions" in r.getMessage() for r in caplog.records)
    lu = solve(ws, SolverSpec(method=method, backend="direct"))
    free = ~mg.problem.fixed
    assert np.abs(mg.V[free] - lu.V[free]).max() < 1e-6  # tol 1e-8 on a field of range 1


def test_geometric_levels_above_an_algebraic_coarse_correction(tmp_path, monkeypatch):
    """4-cell corridors, 2-cell walls: the two finest levels coarsen cleanly, the third would merge corridors.
    With the factorization limit below that level's size it gets the AMG correction under two geometric
    levels: bounded iterations and the same field as with the factorized level."""
    from cosim.fields import multigrid
    from cosim.fields.multigrid import MultigridPreconditioner, solve_multigrid

    ws = _thin_walled(tmp_path, 40, 4, 2)
    problem = build_problem(ws, SolverSpec(method="neumann"))
    ref, ref_info = solve_multigrid(problem, tol=1e-10)
    assert MultigridPreconditioner(problem)._coarse_amg is None  # factorized at the split (measured 3 600 cells)
    monkeypatch.setattr(multigrid, "COARSE_DIRECT_MAX", 2000)
    pre = MultigridPreconditioner(problem)
    assert pre.stopped_at_split and len(pre.levels) == 3 and pre._coarse_amg is not None
    u, info = solve_multigrid(problem, tol=1e-10)
    assert info.iterations <= 25  # measured 19 (one AMG cycle, not an exact coarse solve: 10)
    assert np.abs(u - ref).max() < 1e-8
    monkeypatch.setattr(multigrid, "SPLIT_FRACTION", np.inf)  # what it replaces: coarsening through the walls
    assert solve_multigrid(problem, tol=1e-10, max_iter=500)[1].iterations > 100  # measured 281


def test_no_convergence_is_an_error(studies):
    """A solve that stops at max_iter above its tolerance raises, naming the grid and the residual."""
    from cosim.fields import FieldError
    from cosim.fields.multigrid import solve_multigrid

    problem = build_problem(maze(studies), SolverSpec(method="neumann"))
    with pytest.raises(FieldError, match=r"no convergence on the 98x98 grid .* after 2 CG iterations: relative residual"):
        solve_multigrid(problem, tol=1e-14, max_iter=2)
    solve_multigrid(problem, tol=1e-8, max_iter=40)  # the same solve, with room to converge
