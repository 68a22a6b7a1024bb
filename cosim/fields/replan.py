"""Real-time replanning on small grids (paper section 2.2: 100 us on an FPGA at 50 x 50): the
Dirichlet HPF re-solved after a target move or a new obstacle from one factorization.

Let A0 be the Dirichlet HPF's operator on every non-blocked cell (walls U = 0) and G = A0^-1.
For the target cell t, U = G e_t / G_tt: A0 U vanishes at every cell but t (harmonic there) and
U_t = 1, so the field for any target is a normalized Green's column.  New obstacle cells K
(U_K = 0) are a low-rank change (Sherman-Morrison-Woodbury on the rows and columns K):

    x = G e_t - G[:, K] mu,  G[K, K] mu = G[K, t]   (so that x_K = 0),   U = x / x_t.

Up to ``DENSE_MAX`` cells G is kept dense (a target move is a row copy, G being symmetric; an
obstacle |K| rows and a |K| x |K| Cholesky factorization); above, a sparse LU of A0 gives the columns
on demand.  The update and the field are compiled loops (numba): numpy's two dozen small calls took
68 us on 50 x 50 (0.07-0.11 ms in the benchmark against the 0.1 ms target).  Only the
Dirichlet HPF (U = 1 - V); exact to roundoff against a fresh solve (tests), but U is kept in
absolute precision, so it suits small open workspaces, not mazes where U underflows.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spl

from .errors import FieldError
from .problem import GridProblem, assemble
from .solvers import face_conductances
from .workspace import Shape, Workspace

DENSE_MAX = 4096  # cells up to which the inverse is kept dense (128 MB at 4096)
_DI, _DJ = np.array([1, -1, 0, 0]), np.array([0, 0, 1, -1])


@numba.njit(cache=True)
def _rim(flat, index, nbr, is_removed, target):  # pragma: no cover - compiled
    """The grid cells ``flat`` of a new obstacle: (False, empty) if one is the target (nothing changed), else
    (True, rim): the open ones are marked removed and those with a still open 4-neighbour returned
    (``index``: grid cell -> open cell or -1; ``nbr``: the open cells' neighbours, n where there is none;
    ``is_removed[n]`` is True)."""
    new = np.empty(flat.size, np.int64)
    k = 0
    for f in flat:
        c = index[f]
        if c >= 0 and not is_removed[c]:
            if c == target:
                return False, new[:0]
            new[k] = c
            k += 1
    for c in new[:k]:
        is_removed[c] = True
    out = np.empty(k, np.int64)
    r = 0
    for c in new[:k]:
        for d in range(4):
            if not is_removed[nbr[c, d]]:
                out[r] = c
                r += 1
                break
    return True, out[:r]


@numba.njit(cache=True)
def _append_rows(g, rim, rows, removed, m):  # pragma: no cover - compiled
    """rows[m + i] = G[rim[i]] and removed[m + i] = rim[i] (dense G); returns the new count."""
    n = g.shape[1]
    for i in range(rim.size):
        removed[m + i] = rim[i]
        for c in range(n):
            rows[m + i, c] = g[rim[i], c]
    return m + rim.size


@numba.njit(cache=True)
def _factor(rows, removed, m, chol):  # pragma: no cover - compiled
    """``chol[:m, :m]`` = the lower Cholesky factor of G[K, K] (``rows[i] = G[removed[i]]``; an SPD principal
    submatrix of G = A0^-1)."""
    for i in range(m):
        for j in range(i + 1):
            s = rows[i, removed[j]]
            for q in range(j):
                s -= chol[i, q] * chol[j, q]
            chol[i, j] = np.sqrt(s) if i == j else s / chol[j, j]


@numba.njit(cache=True)
def _field_kernel(x, t, rows, removed, m, chol, is_removed, cells, u):  # pragma: no cover - compiled
    """U = x / x_t into ``u`` (the grid, flat, zeros) after the low-rank update x -= G[:, K] mu with
    G[K, K] mu = x_K by the factor ``chol`` (``x`` = G e_t on entry, overwritten); 0 on removed cells."""
    n = x.size
    if m:
        mu = np.empty(m)
        for i in range(m):  # L y = x_K
            s = x[removed[i]]
            for q in range(i):
                s -= chol[i, q] * mu[q]
            mu[i] = s / chol[i, i]
        for i in range(m - 1, -1, -1):  # L^T mu = y
            s = mu[i]
            for q in range(i + 1, m):
                s -= chol[q, i] * mu[q]
            mu[i] = s / chol[i, i]
        for i in range(m):
            w = mu[i]
            for c in range(n):
                x[c] -= w * rows[i, c]
    xt = x[t]
    for c in range(n):
        if not is_removed[c]:
            u[cells[c]] = x[c] / xt


def _grown(a: np.ndarray, rows: int, m: int) -> np.ndarray:
    """A buffer of ``rows`` rows (the rest of ``a``'s shape) holding ``a[:m]``."""
    out = np.empty((rows, *a.shape[1:]), a.dtype)
    out[:m] = a[:m]
    return out


def warm_up() -> None:
    """Compile (or load) the kernels on a 1-cell problem."""
    rows, chol, removed = np.ones((1, 1)), np.ones((1, 1)), np.zeros(1, np.int64)
    is_removed = np.array([False, True])
    _rim(np.zeros(1, np.int64), np.zeros(1, np.int64), np.ones((1, 4), np.int64), is_removed, 0)
    _append_rows(rows, np.zeros(0, np.int64), rows, removed, 0)
    _factor(rows, removed, 1, chol)
    _field_kernel(np.ones(1), 0, rows, removed, 0, chol, is_removed, np.zeros(1, np.int64), np.zeros(1))


class Replanner:
    """The Dirichlet HPF of ``ws`` for a moving target and growing obstacles, from one factorization.

    ``move_target(point)`` and ``add_obstacle(shape)`` return U = 1 - V on the grid (ny, nx)."""

    def __init__(self, ws: Workspace, dense: bool | None = None):
        self.ws = ws
        cx, cy = face_conductances(ws, 1.0, dirichlet_edges=True)
        zeros = np.zeros((ws.ny, ws.nx))
        a, _, self.cells = assemble(GridProblem(cx, cy, ws.blocked.copy(), zeros, np.zeros_like(ws.blocked)))
        n = self.cells.size
        self.index = -np.ones(ws.ny * ws.nx, np.int64)
        self.index[self.cells] = np.arange(n)
        self.dense = n <= DENSE_MAX if dense is None else dense
        if self.dense:
            g = scipy.linalg.cho_solve(scipy.linalg.cho_factor(a.toarray()), np.eye(n))
            self.G = 0.5 * (g + g.T)  # symmetric to the last bit, so a row is the column (contiguous)
        else:
            self.lu = spl.splu(a.tocsc())
        self._is_removed = np.zeros(n + 1, bool)  # every cell blocked since the factorization; entry n (off the
        # grid or blocked from the start) stays True
        self._is_removed[n] = True
        rows, cols = np.divmod(self.cells, ws.nx)
        i, j = rows[:, None] + _DI, cols[:, None] + _DJ  # the four neighbours of every open cell
        inside = (i >= 0) & (i < ws.ny) & (j >= 0) & (j < ws.nx)
        nbr = np.where(inside, self.index[np.where(inside, i * ws.nx + j, 0)], n)
        self._nbr = np.where(nbr >= 0, nbr, n)  # their indices into cells, n where there is none
        self._rows = np.empty((64, n))  # G[removed, :] (the columns K as rows), grown by doubling
        self._chol = np.empty((64, 64))  # the Cholesky factor of G[removed, removed]
        self._removed = np.empty(64, np.int64)  # the cells (indices into cells) of the low-rank update: the first _m
        self.reset()
        self.target = self._cell(ws.target, "target")
        warm_up()  # compiles (or loads) the kernels here, not in the first update

    def reset(self) -> None:
        """Forget the obstacles added since the factorization."""
        self._m = 0
        self._is_removed[:-1] = False

    @property
    def removed(self) -> np.ndarray:
        """The cells (indices into ``cells``) of the low-rank update: the obstacles' rims."""
        return self._removed[:self._m]

    def _cell(self, point, name: str) -> int:
        i, j = self.ws.cell_of(np.asarray(point, float))
        k = int(self.index[i * self.ws.nx + j])
        if k < 0 or self._is_removed[k] or not self.ws.in_domain(np.asarray(point, float))[0]:
            raise FieldError(f"{self.ws.source}: {name} {list(np.round(point, 6))} is not in free space")
        return k

    def _columns(self, ks: np.ndarray) -> np.ndarray:
        """G[:, ks] as rows (ks.size, cells) from the sparse LU."""
        rhs = np.zeros((self.cells.size, ks.size))
        rhs[ks, np.arange(ks.size)] = 1.0
        return self.lu.solve(rhs).T

    def _field(self) -> np.ndarray:
        t = self.target
        x = self.G[t].copy() if self.dense else self._columns(np.array([t]))[0]
        u = np.zeros(self.ws.ny * self.ws.nx)
        _field_kernel(x, t, self._rows, self._removed, self._m, self._chol, self._is_removed, self.cells, u)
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
        ok, rim = _rim(np.flatnonzero(mask.ravel()), self.index, self._nbr, self._is_removed, self.target)
        if not ok:
            raise FieldError(f"{self.ws.source}: the new obstacle covers the target")
        if rim.size:
            m, k = self._m, rim.size
            if m + k > self._chol.shape[0]:
                cap = 2 * (m + k)
                self._rows = _grown(self._rows, cap, m)
                self._removed = _grown(self._removed, cap, m)
                self._chol = np.empty((cap, cap))
            if self.dense:
                self._m = _append_rows(self.G, rim, self._rows, self._removed, m)
            else:
                self._rows[m:m + k] = self._columns(rim)
                self._removed[m:m + k] = rim
                self._m = m + k
            _factor(self._rows, self._removed, self._m, self._chol)
        return self._field()
