"""Incremental update (paper section 2.2): an obstacle added to a solved field is
re-solved only in a box around it, warm-started, with the old solution as the
box's boundary values."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .problem import GridProblem
from .solvers import GridSolution, build_problem, log_u_of, solve_linear, unflattened, unresolved
from .workspace import Shape


@dataclass(frozen=True)
class IncrementalInfo:
    """Where and how fast the local re-solve ran."""

    box: tuple[int, int, int, int]  # row0, row1, col0, col1 (half open)
    cells: int
    seconds: float
    residual: float


def _unknown(solution: GridSolution) -> np.ndarray:
    """The solved unknown: U from log U for Dirichlet-type fields (1 - V rounds U < 1e-16 to 0)."""
    return np.exp(solution.log_u) if solution.log_u is not None else solution.V


def add_obstacle(solution: GridSolution, shape: Shape, margin: int | None = None,
                 backend: str = "auto") -> tuple[GridSolution, IncrementalInfo]:
    """The solution with ``shape`` added, re-solved in its bounding box grown by ``margin`` cells
    on each side (default: three times the obstacle's size plus 8).

    An approximation: the box edge keeps the old values, and the change an obstacle makes
    decays only slowly (log-like for an absorbing Dirichlet obstacle), so the error falls
    with the margin; the default keeps it to a few percent of the change.  The local solve
    of a Dirichlet field should stay direct ("auto" for small boxes): an iterative solve
    to 1e-8 would lose the exponentially small values of 1 - V.
    """
    if solution.spec.method == "directional":
        raise ValueError("incremental update is not available for method 'directional' (sigma depends on V globally)")
    t0 = time.perf_counter()
    ws = solution.workspace.with_obstacle(shape)
    problem = build_problem(ws, solution.spec)
    changed = problem.fixed != solution.problem.fixed
    u_old = _unknown(solution)
    if not changed.any():
        return solution, IncrementalInfo((0, 0, 0, 0), 0, time.perf_counter() - t0, 0.0)
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    pad = margin if margin is not None else 3 * (max(rows[-1] - rows[0], cols[-1] - cols[0]) + 1) + 8
    ny, nx = problem.shape
    r0, r1 = max(0, rows[0] - pad), min(ny, rows[-1] + 1 + pad)
    c0, c1 = max(0, cols[0] - pad), min(nx, cols[-1] + 1 + pad)
    g = problem.edge_values()
    ghost = {
        "left": u_old[r0:r1, c0 - 1] if c0 > 0 else g["left"][r0:r1],
        "right": u_old[r0:r1, c1] if c1 < nx else g["right"][r0:r1],
        "bottom": u_old[r0 - 1, c0:c1] if r0 > 0 else g["bottom"][c0:c1],
        "top": u_old[r1, c0:c1] if r1 < ny else g["top"][c0:c1],
    }
    box = (slice(r0, r1), slice(c0, c1))
    local = GridProblem(problem.cx[r0:r1, c0:c1 + 1], problem.cy[r0:r1 + 1, c0:c1], problem.fixed[box],
                        problem.values[box], problem.anchor[box], ghost)
    u_box, info = solve_linear(local, backend, solution.spec.tol, x0=u_old[box])
    if solution.log_u is not None:  # no box cell below what the solve resolves (else LU, or an error)
        u_box, info = unflattened(ws, solution.spec, local, u_box, info, backend)
    if solution.log_u is not None:  # outside the box V and log U keep their old digits
        V, log_u = solution.V.copy(), solution.log_u.copy()
        V[box] = 1.0 - u_box
        log_u[box] = log_u_of(ws, u_box, local, unresolved(info, solution.spec))
        new = GridSolution(ws, solution.spec, problem, V, log_u, info)
    else:
        u = u_old.copy()
        u[problem.fixed] = problem.values[problem.fixed]
        u[box] = u_box
        new = GridSolution(ws, solution.spec, problem, u, None, info)
    return new, IncrementalInfo((r0, r1, c0, c1), local.fixed.size, time.perf_counter() - t0, info.residual)
