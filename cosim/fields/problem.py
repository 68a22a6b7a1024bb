"""A finite-volume boundary value problem on a cell-centred grid.

Every BVP variant of the paper (eq 1, 3, 4-6 and the Dirichlet HPF) is the same
discrete problem: for each free cell i, ``sum_faces c_f (u_i - u_nb) = 0`` (the
flux balance of div(c grad u) = 0, eq 6; c constant gives Laplace, eq 1), with
fixed cells holding their values and edge faces leading to ghost values.
Only the face conductances ``c`` and the fixed cells differ between variants.

Array layout: cell (i, j) is row i (y) and column j (x); ``cx[i, j]`` is the face
left of cell j (``cx[:, 0]`` and ``cx[:, nx]`` are the domain edges), ``cy[i, j]``
the face below cell i.  Conductances are in flux units (face length / distance),
so a uniform square grid has c = 1 inside and c = 2 on a Dirichlet edge (the wall
sits half a cell from the centre).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp


@dataclass
class GridProblem:
    """Conductances, fixed cells and ghost values of one discrete BVP."""

    cx: np.ndarray  # (ny, nx + 1)
    cy: np.ndarray  # (ny + 1, nx)
    fixed: np.ndarray  # (ny, nx) bool: value prescribed
    values: np.ndarray  # (ny, nx) prescribed values where fixed (ignored elsewhere)
    anchor: np.ndarray  # (ny, nx) bool: point constraints (start, target, X_T + eps h), part of the field
    ghost: dict[str, np.ndarray] = field(default_factory=dict)  # edge values: left/right (ny,), bottom/top (nx,)

    @property
    def shape(self) -> tuple[int, int]:
        return self.fixed.shape

    def edge_values(self) -> dict[str, np.ndarray]:
        ny, nx = self.shape
        zero = {"left": np.zeros(ny), "right": np.zeros(ny), "bottom": np.zeros(nx), "top": np.zeros(nx)}
        return {k: np.asarray(self.ghost.get(k, v), float) for k, v in zero.items()}

    def flux_residual(self, u: np.ndarray) -> np.ndarray:
        """``sum_faces c (u_nb - u_i)`` per cell (zero at fixed cells): the residual of eq 1/6."""
        g = self.edge_values()
        left = np.concatenate([g["left"][:, None], u[:, :-1]], axis=1)
        right = np.concatenate([u[:, 1:], g["right"][:, None]], axis=1)
        below = np.concatenate([g["bottom"][None, :], u[:-1, :]], axis=0)
        above = np.concatenate([u[1:, :], g["top"][None, :]], axis=0)
        r = (self.cx[:, :-1] * (left - u) + self.cx[:, 1:] * (right - u)
             + self.cy[:-1, :] * (below - u) + self.cy[1:, :] * (above - u))
        r[self.fixed] = 0.0
        return r

    def initial(self) -> np.ndarray:
        """Fixed values in place, zero elsewhere."""
        return np.where(self.fixed, self.values, 0.0)

    def load_norm(self) -> float:
        """||b|| of the reduced system A_ff u_f = b (b from fixed and ghost values)."""
        return float(np.linalg.norm(self.flux_residual(self.initial())))

    def relative_residual(self, u: np.ndarray) -> float:
        b = self.load_norm()
        return float(np.linalg.norm(self.flux_residual(u)) / (b if b > 0 else 1.0))


def assemble(problem: GridProblem) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """The reduced sparse system ``A u_f = b`` over free cells and the flat indices of those cells.

    Vectorized over faces; used by the baselines (spsolve, pyamg) and the precise solve.
    """
    ny, nx = problem.shape
    free = ~problem.fixed
    index = -np.ones((ny, nx), dtype=np.int64)
    cells = np.flatnonzero(free.ravel())
    index.ravel()[cells] = np.arange(cells.size)
    u0 = problem.initial()
    diag = (problem.cx[:, :-1] + problem.cx[:, 1:] + problem.cy[:-1, :] + problem.cy[1:, :])
    rows, cols, vals = [index[free]], [index[free]], [diag[free]]
    for c, a, b in ((problem.cx[:, 1:-1], (slice(None), slice(None, -1)), (slice(None), slice(1, None))),
                    (problem.cy[1:-1, :], (slice(None, -1), slice(None)), (slice(1, None), slice(None)))):
        ia, ib = index[a], index[b]
        both = (ia >= 0) & (ib >= 0) & (c != 0)
        rows += [ia[both], ib[both]]
        cols += [ib[both], ia[both]]
        vals += [-c[both], -c[both]]
    n = cells.size
    a_mat = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    b = problem.flux_residual(u0)[free]
    return a_mat, b, cells
