"""Incremental update (paper section 2.2): an obstacle added to a solved field is
re-solved only in a box around it, warm-started, with the old solution as the
box's boundary values."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .problem import GridProblem
from .rescaled import rescaled
from .solvers import GridSolution, build_problem, dirichlet_log_u, solve_linear
from .workspace import Shape


@dataclass(frozen=True)
class IncrementalInfo:
    """Where and how fast the local re-solve ran."""

    box: tuple[int, int, int, int]  # row0, row1, col0, col1 (half open)
    cells: int
    seconds: float
    residual: float


def add_obstacle(solution: GridSolution, shape: Shape, margin: int | None = None,
                 backend: str = "auto") -> tuple[GridSolution, IncrementalInfo]:
    """The solution with ``shape`` added, re-solved in its bounding box grown by ``margin`` cells
    on each side (default: three times the obstacle's size plus 8).

    An approximation: the box edge and everything outside the box keep the old values, while
    the change an obstacle makes decays only slowly (log-like for an absorbing Dirichlet
    obstacle), so the error falls with the margin but not fast.  Measured with the default
    margin, largest error over all free cells against a full re-solve, as a fraction of the
    largest change the obstacle makes (tests/unit/fields/test_field_incremental_cli.py cases):
    Dirichlet V 1.5-5.5 % (``studies/fields/cluttered_7_10.yaml``), but log U -- what the
    guidance direction is computed from -- 11-24 % there and 40 % on the 98 x 98 maze (22 %
    inside the box); eq 1 V 18-27 % (``neumann.yaml``).  Use it to react fast, and a full or
    wider (``margin``) re-solve when accuracy matters; for small grids
    :class:`cosim.fields.replan.Replanner` is exact.  Dirichlet-type fields are re-solved for
    log U (:func:`~cosim.fields.solvers.dirichlet_log_u`, resolved in every cell however
    flat), the box edge data scaled by their largest value.
    """
    if solution.spec.method == "directional":
        raise ValueError("incremental update is not available for method 'directional' (sigma depends on V globally)")
    t0 = time.perf_counter()
    ws = solution.workspace.with_obstacle(shape)
    problem = build_problem(ws, solution.spec)
    changed = problem.fixed != solution.problem.fixed
    dirichlet = solution.log_u is not None
    old = solution.log_u if dirichlet else solution.V  # the solved unknown (log U: 1 - V rounds U < 1e-16 to 0)
    if not changed.any():
        return solution, IncrementalInfo((0, 0, 0, 0), 0, time.perf_counter() - t0, 0.0)
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    pad = margin if margin is not None else 3 * (max(rows[-1] - rows[0], cols[-1] - cols[0]) + 1) + 8
    ny, nx = problem.shape
    r0, r1 = max(0, rows[0] - pad), min(ny, rows[-1] + 1 + pad)
    c0, c1 = max(0, cols[0] - pad), min(nx, cols[-1] + 1 + pad)
    g = problem.edge_values()
    edges = {
        "left": old[r0:r1, c0 - 1] if c0 > 0 else None,
        "right": old[r0:r1, c1] if c1 < nx else None,
        "bottom": old[r0 - 1, c0:c1] if r0 > 0 else None,
        "top": old[r1, c0:c1] if r1 < ny else None,
    }
    box = (slice(r0, r1), slice(c0, c1))
    values = problem.values[box]
    log_s = 0.0
    if dirichlet:  # scale the edge data by their largest value (in a maze they may be 1e-80)
        logs = [e.max() for e in edges.values() if e is not None and e.size] + [0.0 if (values > 0).any() else -np.inf]
        log_s = float(max(logs)) if np.isfinite(max(logs)) else 0.0
        edges = {k: None if e is None else np.exp(e - log_s) for k, e in edges.items()}
        values = rescaled(values, log_s)  # walls' 0 stays 0 where exp(-log_s) overflows
    ghost = {k: rescaled(g[k][(slice(r0, r1) if k in ("left", "right") else slice(c0, c1))], log_s) if e is None else e
             for k, e in edges.items()}
    local = GridProblem(problem.cx[r0:r1, c0:c1 + 1], problem.cy[r0:r1 + 1, c0:c1], problem.fixed[box],
                        values, problem.anchor[box], ghost)
    if dirichlet:  # outside the box V and log U keep their old digits
        log_box, info = dirichlet_log_u(ws, solution.spec, local, backend, log_scale=log_s)
        V, log_u = solution.V.copy(), solution.log_u.copy()
        log_u[box] = log_box
        V[box] = -np.expm1(log_u[box])
        new = GridSolution(ws, solution.spec, problem, V, log_u, info)
    else:
        u_box, info = solve_linear(local, backend, solution.spec.tol, x0=old[box])
        u = old.copy()
        u[problem.fixed] = problem.values[problem.fixed]
        u[box] = u_box
        new = GridSolution(ws, solution.spec, problem, u, None, info)
    return new, IncrementalInfo((r0, r1, c0, c1), local.fixed.size, time.perf_counter() - t0, info.residual)
