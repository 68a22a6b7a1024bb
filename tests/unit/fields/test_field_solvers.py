"""Solvers: GMG-PCG against sparse LU, an independent numpy stencil, second-order
convergence on a known harmonic function, and the discrete maximum principle."""

import numpy as np
import pytest
import scipy.sparse.linalg as spl

from cosim.fields import GridProblem, SolverSpec, Workspace, WorkspaceSpec, assemble, build_problem
from cosim.fields import solve_linear, solve_multigrid


def stencil_residual(u, cx, cy, fixed, ghost):
    """Plain numpy flux balance sum c (u_nb - u) per free cell, written independently of the package."""
    ny, nx = u.shape
    pad = np.zeros((ny + 2, nx + 2))
    pad[1:-1, 1:-1] = u
    pad[1:-1, 0], pad[1:-1, -1] = ghost["left"], ghost["right"]
    pad[0, 1:-1], pad[-1, 1:-1] = ghost["bottom"], ghost["top"]
    r = np.zeros_like(u)
    for i in range(ny):
        for j in range(nx):
            if fixed[i, j]:
                continue
            c = pad[i + 1, j + 1]
            r[i, j] = (cx[i, j] * (pad[i + 1, j] - c) + cx[i, j + 1] * (pad[i + 1, j + 2] - c)
                       + cy[i, j] * (pad[i, j + 1] - c) + cy[i + 1, j] * (pad[i + 2, j + 1] - c))
    return r


def random_problem(n, seed=0, gamma=False):
    rng = np.random.default_rng(seed)
    yy, xx = (np.mgrid[0:n, 0:n] + 0.5) / n
    fixed = np.zeros((n, n), bool)
    for _ in range(8):
        c, r = rng.uniform(0.15, 0.85, 2), rng.uniform(0.03, 0.1)
        fixed |= (xx - c[0]) ** 2 + (yy - c[1]) ** 2 < r * r
    k = rng.uniform(0.05, 1.0, (n, n)) if gamma else np.ones((n, n))
    cx = np.zeros((n, n + 1))
    cy = np.zeros((n + 1, n))
    cx[:, 1:-1] = 2 * k[:, 1:] * k[:, :-1] / (k[:, 1:] + k[:, :-1])
    cy[1:-1, :] = 2 * k[1:, :] * k[:-1, :] / (k[1:, :] + k[:-1, :])
    cx[:, 0], cx[:, -1], cy[0, :], cy[-1, :] = 2 * k[:, 0], 2 * k[:, -1], 2 * k[0, :], 2 * k[-1, :]
    values = np.where(fixed, 1.0, 0.0)
    anchor = np.zeros_like(fixed)
    t = (n // 2, n // 8)
    fixed[t], values[t], anchor[t] = True, 0.0, True
    ghost = {k_: np.ones(n) for k_ in ("left", "right", "bottom", "top")}
    return GridProblem(cx, cy, fixed, values, anchor, ghost)


@pytest.mark.parametrize("gamma", [False, True])
def test_multigrid_matches_sparse_lu_and_independent_stencil(gamma):
    p = random_problem(96, seed=3, gamma=gamma)
    u, info = solve_multigrid(p, tol=1e-10)
    assert info.residual <= 1e-10
    a, b, cells = assemble(p)
    x = spl.spsolve(a.tocsc(), b)
    assert np.max(np.abs(u.ravel()[cells] - x)) < 1e-7
    r = stencil_residual(u, p.cx, p.cy, p.fixed, p.ghost)
    assert np.linalg.norm(r) / np.linalg.norm(stencil_residual(p.initial(), p.cx, p.cy, p.fixed, p.ghost)) < 1e-9


def test_assembled_matrix_is_the_stencil():
    p = random_problem(20, seed=1, gamma=True)
    a, b, cells = assemble(p)
    v = np.random.default_rng(0).standard_normal(cells.size)
    u = p.initial()
    u.ravel()[cells] = v
    # A v - b = -(flux residual) at free cells
    np.testing.assert_allclose(a @ v - b, -stencil_residual(u, p.cx, p.cy, p.fixed, p.ghost).ravel()[cells], atol=1e-12)
    assert abs(a - a.T).max() == 0


def test_warm_start_needs_fewer_iterations():
    p = random_problem(128, seed=2)
    u, cold = solve_multigrid(p, tol=1e-8)
    noisy = u + 1e-6 * np.random.default_rng(1).standard_normal(u.shape)
    _, warm = solve_multigrid(p, tol=1e-8, x0=noisy)
    assert warm.iterations < cold.iterations


def test_a_start_far_above_the_solution_still_converges_to_the_tolerance():
    """A start 1e12 above the solution's scale: CG's recursive residual drifts from the true one by roundoff of
    that size (the rescaled solve once got relative residual 2 from a stale guess); the solve restarts from its
    iterate with the true residual and meets the tolerance, and its answer is the sparse LU's."""
    p = random_problem(64, seed=4)
    a, b, cells = assemble(p)
    x = spl.spsolve(a.tocsc(), b)
    wild = np.zeros(p.shape)
    wild.ravel()[cells[::7]] = 1e12
    u, info = solve_multigrid(p, tol=1e-12, x0=wild.copy())
    assert info.residual <= 10 * 1e-12
    assert np.max(np.abs(u.ravel()[cells] - x)) < 1e-9
    plain = np.linalg.norm(a @ x - b) / np.linalg.norm(b)
    assert plain < 1e-12  # the reference itself resolves the tolerance


def test_the_start_is_overwritten_only_when_asked():
    p = random_problem(48, seed=5)
    x0 = np.full(p.shape, 0.5)
    kept = x0.copy()
    u, _ = solve_multigrid(p, tol=1e-10, x0=x0)
    assert np.array_equal(x0, kept) and u is not x0
    u2, _ = solve_multigrid(p, tol=1e-10, x0=x0, overwrite_x0=True)
    assert u2 is x0 and np.max(np.abs(u2 - u)) < 1e-8


def test_values_on_free_cells_are_ignored():
    """GridProblem.values counts only where fixed: junk elsewhere gives the same solution (the solver reads the
    values in place only where they are 0 off the fixed cells, else it takes a clean copy)."""
    p = random_problem(48, seed=6)
    clean, _ = solve_multigrid(p, tol=1e-10)
    junk = p.values.copy()
    junk[~p.fixed] = np.random.default_rng(2).uniform(-5, 5, int((~p.fixed).sum()))
    q = GridProblem(p.cx, p.cy, p.fixed, junk, p.anchor, p.ghost)
    u, info = solve_multigrid(q, tol=1e-10)
    assert info.residual <= 1e-10 and np.max(np.abs(u - clean)) < 1e-9
    assert np.array_equal(u[p.fixed], p.values[p.fixed])


def _uniform_problem(n, seed):
    rng = np.random.default_rng(seed)
    fixed = rng.random((n, n)) < 0.2
    values = np.zeros((n, n))
    fixed[n // 3, n // 4], values[n // 3, n // 4] = True, 1.0
    cx, cy = np.ones((n, n + 1)), np.ones((n + 1, n))
    cx[:, [0, -1]], cy[[0, -1], :] = 2.0, 2.0
    return GridProblem(cx, cy, fixed, values, np.zeros_like(fixed))


@pytest.mark.parametrize("n", [6, 97])
def test_a_uniform_finest_level_writes_only_its_ring_and_solves_the_same(n, monkeypatch):
    """A uniform finest level leaves its diagonal's inner cells unwritten (its kernels compute them): the
    solve is bit for bit the one with the diagonal stored everywhere as well, and a grid too small to
    coarsen (6 x 6: the level is factorized) gets its whole diagonal first."""
    from cosim.fields import multigrid

    p = _uniform_problem(n, seed=n)
    mg = multigrid.MultigridPreconditioner(p)
    assert mg.levels[0].uniform == (1.0, 1.0) and (len(mg.levels) == 1) == (n == 6)
    u, info = solve_multigrid(p, tol=1e-12)
    plain = multigrid._level

    def stored_everywhere(cx, cy, fixed, ground, active=None, uniform=None):
        lv = plain(cx, cy, fixed, ground, active)
        lv.uniform = uniform
        return lv

    monkeypatch.setattr(multigrid, "_level", stored_everywhere)
    full = multigrid.MultigridPreconditioner(p).levels[0]
    assert full.uniform == (1.0, 1.0)
    np.testing.assert_array_equal(full.diag[1:-1, 1:-1][full.free[1:-1, 1:-1] == 1], 4.0)  # what the kernels compute
    u_full, info_full = solve_multigrid(p, tol=1e-12)
    assert np.array_equal(u, u_full) and info.iterations == info_full.iterations
    a, b, cells = assemble(p)
    assert np.max(np.abs(u.ravel()[cells] - spl.spsolve(a.tocsc(), b))) < 1e-10


def harmonic(x, y):
    return np.exp(np.pi * x) * np.sin(np.pi * y) / np.exp(np.pi)


@pytest.mark.parametrize("backend", ["direct", "multigrid"])
def test_second_order_convergence_on_known_harmonic_function(backend):
    errors = []
    for n in (16, 32, 64, 128):
        h = 1.0 / n
        c = (np.arange(n) + 0.5) * h
        cx = np.ones((n, n + 1))
        cy = np.ones((n + 1, n))
        cx[:, 0] = cx[:, -1] = cy[0] = cy[-1] = 2.0  # wall half a cell from the centre
        ghost = {"left": harmonic(0.0, c), "right": harmonic(1.0, c), "bottom": harmonic(c, 0.0), "top": harmonic(c, 1.0)}
        fixed = np.zeros((n, n), bool)
        p = GridProblem(cx, cy, fixed, np.zeros((n, n)), fixed.copy(), ghost)
        u, info = solve_linear(p, backend, tol=1e-12)
        xx, yy = np.meshgrid(c, c)
        errors.append(np.abs(u - harmonic(xx, yy)).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), (errors, orders)


def neighbour_extremes(problem, u):
    """Min and max over the neighbours (ghost edge values included) each cell is coupled to (non-zero face)."""
    ny, nx = u.shape
    g = problem.edge_values()
    pad = np.zeros((ny + 2, nx + 2))
    pad[1:-1, 1:-1] = u
    pad[1:-1, 0], pad[1:-1, -1], pad[0, 1:-1], pad[-1, 1:-1] = g["left"], g["right"], g["bottom"], g["top"]
    faces = [(problem.cx[:, :-1], pad[1:-1, :-2]), (problem.cx[:, 1:], pad[1:-1, 2:]),
             (problem.cy[:-1, :], pad[:-2, 1:-1]), (problem.cy[1:, :], pad[2:, 1:-1])]
    lo = np.min([np.where(c > 0, nb, np.inf) for c, nb in faces], axis=0)
    hi = np.max([np.where(c > 0, nb, -np.inf) for c, nb in faces], axis=0)
    return lo, hi


@pytest.mark.parametrize("name,method", [("cluttered_7_10.yaml", "dirichlet"), ("neumann.yaml", "neumann"),
                                         ("costmap.yaml", "gamma")])
def test_discrete_maximum_principle(studies, name, method):
    import yaml

    data = yaml.safe_load((studies / name).read_text())
    ws = Workspace(WorkspaceSpec(**data["workspace"]), base=studies)
    problem = build_problem(ws, SolverSpec(method=method))
    u, _ = solve_linear(problem, "direct")
    free = ~problem.fixed
    lo, hi = neighbour_extremes(problem, u)
    # weighted average of the neighbours: never outside their range ...
    assert np.all(u[free] >= lo[free] - 1e-12) and np.all(u[free] <= hi[free] + 1e-12)
    # ... and no strict interior extremum: only the fixed cells (start, target, walls) hold extremes
    strict_min = free & (u < lo)
    strict_max = free & (u > hi)
    assert not strict_min.any() and not strict_max.any()
    assert u[free].min() >= problem.values[problem.fixed].min() - 1e-12
    assert u[free].max() <= problem.values[problem.fixed].max() + 1e-12


@pytest.mark.parametrize("method", ["neumann", "oriented"])
def test_multigrid_matches_sparse_lu_on_no_flux_problems(studies, method):
    """Eq 1 and eq 3: only point constraints hold V; obstacles and walls are no-flux."""
    import yaml

    data = yaml.safe_load((studies / "oriented.yaml").read_text())["workspace"]
    data["obstacles"] = data["obstacles"] + [{"type": "rectangle", "min": [12, 11], "max": [19, 12]}]
    ws = Workspace(WorkspaceSpec(**data))
    problem = build_problem(ws, SolverSpec(method=method, epsilon=0.5))
    u, info = solve_multigrid(problem, tol=1e-10)
    assert info.residual <= 1e-10 and info.iterations < 30
    d, _ = solve_linear(problem, "direct")
    assert np.abs(u - d).max() < 1e-7


def test_eq3_offset_must_leave_the_target_cell(studies):
    import yaml

    from cosim.fields import FieldError, load_field

    data = yaml.safe_load((studies / "oriented.yaml").read_text())
    with pytest.raises(FieldError, match="solver.epsilon: 0.01 puts X_T"):
        load_field({**data, "solver": {"method": "oriented", "epsilon": 0.01}})
