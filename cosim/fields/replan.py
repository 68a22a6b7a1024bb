"""Real-time replanning on small grids (paper section 2.2: 100 us on an FPGA at 50 x 50): the
Dirichlet HPF re-solved after a target move or a new obstacle from one factorization.

Let A0 be the Dirichlet HPF's operator on every non-blocked cell (walls U = 0) and G = A0^-1.
For the target cell t, U = G e_t / G_tt: A0 U vanishes at every cell but t (harmonic there) and
U_t = 1, so the field for any target is a normalized Green's column.  New obstacle cells K
(U_K = 0) are a low-rank change (Sherman-Morrison-Woodbury on the rows and columns K):

    x = G e_t - G[:, K] mu,  G[K, K] mu = G[K, t]   (so that x_K = 0),   U = x / x_t.

Up to ``DENSE_MAX`` cells G is kept dense (a target move is a column copy, an obstacle |K|
columns and a |K| x |K| solve); above, a sparse LU of A0 gives the columns on demand.  Only the
Dirichlet HPF (U = 1 - V); exact to roundoff against a fresh solve (tests), but U is kept in
absolute precision, so it suits small open workspaces, not mazes where U underflows.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spl

from .errors import FieldError
from .problem import GridProblem, assemble
from .solvers import face_conductances
from .workspace import Shape, Workspace

DENSE_MAX = 4096  # cells up to which the inverse is kept dense (128 MB at 4096)
_DI, _DJ = np.array([1, -1, 0, 0]), np.array([0, 0, 1, -1])


class Replanner:
    """The Dirichlet HPF of ``ws`` for a moving target and growing obstacles, from one factorization.

    ``move_target(point)`` and ``add_obstacle(shape)`` return U = 1 - V on the grid (ny, nx)."""

    def __init__(self, ws: Workspace, dense: bool | None = None):
        self.ws = ws
        cx, cy = face_conductances(ws, 1.0, dirichlet_edges=True)
        zeros = np.zeros((ws.ny, ws.nx))
        a, _, self.cells = assemble(GridProblem(cx, cy, ws.blocked.copy(), zeros, np.zeros_like(ws.blocked)))
        self.index = -np.ones(ws.ny * ws.nx, np.int64)
        self.index[self.cells] = np.arange(self.cells.size)
        self.dense = self.cells.size <= DENSE_MAX if dense is None else dense
        if self.dense:
            g = scipy.linalg.cho_solve(scipy.linalg.cho_factor(a.toarray()), np.eye(self.cells.size))
            self.G = 0.5 * (g + g.T)  # symmetric to the last bit, so a row is the column: contiguous rows gather
            # faster than columns of the row-major matrix (the 50x50 obstacle update 68 -> 58 us, best of 2000)
        else:
            self.lu = spl.splu(a.tocsc())
        n = self.cells.size
        self._is_removed = np.zeros(n + 1, bool)  # every cell blocked since the factorization; entry n (off the
        # grid or blocked from the start) stays True
        self._is_removed[n] = True
        rows, cols = np.divmod(self.cells, ws.nx)
        i, j = rows[:, None] + _DI, cols[:, None] + _DJ  # the four neighbours of every open cell
        inside = (i >= 0) & (i < ws.ny) & (j >= 0) & (j < ws.nx)
        nbr = np.where(inside, self.index[np.where(inside, i * ws.nx + j, 0)], n)
        self._nbr = np.where(nbr >= 0, nbr, n)  # their indices into cells, n where there is none (one gather per
        # obstacle instead of ten array operations: the 50x50 update's rim 16 -> 5 us, the update 58 -> 48 us)
        self.reset()  # removed: the cells (indices into cells) of the low-rank update; _gk = G[removed, :] (G is
        # symmetric: the columns K as rows), _gkk_inv = G[removed, removed]^-1 (SPD, small)
        self.target = self._cell(ws.target, "target")

    def reset(self) -> None:
        """Forget the obstacles added since the factorization."""
        self.removed = np.zeros(0, np.int64)
        self._is_removed[:-1] = False
        self._gk = np.zeros((0, self.cells.size))
        self._gkk_inv = np.zeros((0, 0))

    def _cell(self, point, name: str) -> int:
        i, j = self.ws.cell_of(np.asarray(point, float))
        k = int(self.index[i * self.ws.nx + j])
        if k < 0 or self._is_removed[k] or not self.ws.in_domain(np.asarray(point, float))[0]:
            raise FieldError(f"{self.ws.source}: {name} {list(np.round(point, 6))} is not in free space")
        return k

    def _columns(self, ks: np.ndarray) -> np.ndarray:
        """G[:, ks] as rows (ks.size, cells): G is symmetric."""
        if self.dense:
            return self.G[ks]
        rhs = np.zeros((self.cells.size, ks.size))
        rhs[ks, np.arange(ks.size)] = 1.0
        return self.lu.solve(rhs).T

    def _field(self) -> np.ndarray:
        t = self.target
        x = self.G[t].copy() if self.dense else self._columns(np.array([t]))[0]
        if self.removed.size:
            x -= (self._gkk_inv @ x[self.removed]) @ self._gk
            x[self._is_removed[:-1]] = 0.0
        u = np.zeros(self.ws.ny * self.ws.nx)
        u[self.cells] = x / x[t]
        return u.reshape(self.ws.ny, self.ws.nx)

    def move_target(self, point) -> np.ndarray:
        """U for the target at ``point``."""
        self.target = self._cell(point, "target")
        return self._field()

    def add_obstacle(self, shape: Shape) -> np.ndarray:
        """U with ``shape`` blocked as well.  Only its cells next to a still open cell join the low-rank
        update: U = 0 there leaves U = 0 inside (harmonic with zero data), so rank ~ its perimeter."""
        mask = np.zeros((self.ws.ny, self.ws.nx), bool)
        self.ws._rasterize(shape, mask)
        new = self.index[np.flatnonzero(mask.ravel())]
        new = new[new >= 0]
        new = new[~self._is_removed[new]]
        if (new == self.target).any():
            raise FieldError(f"{self.ws.source}: the new obstacle covers the target")
        if new.size:
            self._is_removed[new] = True
            new = new[(~self._is_removed[self._nbr[new]]).any(axis=1)]  # next to a still open cell
            self.removed = np.concatenate([self.removed, new])
            self._gk = np.concatenate([self._gk, self._columns(new)])
            self._gkk_inv = np.linalg.inv(self._gk[:, self.removed])
        return self._field()
