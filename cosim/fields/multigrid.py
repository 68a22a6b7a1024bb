"""Geometric multigrid preconditioned conjugate gradients for a :class:`GridProblem`.

Why this design: the grid is structured, so the hierarchy is built by plain
array arithmetic (no sparse matrix products, no AMG setup, which dominate
pyamg's time), and every kernel is a stencil loop compiled with numba.  The
V-cycle uses red-black Gauss-Seidel (forward before, reversed after, so the
preconditioner is symmetric), cell-centred bilinear prolongation with its
transpose as restriction, and re-discretised coarse conductances (the mean of
the fine faces under a coarse face, between free cells).  A fixed fine cell that
a coarse level does not keep (its coarse cell still has free children) becomes a
"ground" conductance on the coarse diagonal, so obstacles and walls keep acting
as Dirichlet conditions on every level; CG absorbs the remaining coarse-grid error.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numba
import numpy as np

from .problem import GridProblem

_COARSEST_CELLS = 64
GF = 3.0





def _sweep_py(e, f, cx, cy, diag, free, color):  # pragma: no cover - compiled
    ny, nx = e.shape
    for i in numba.prange(ny):
        for j in range((i + color) % 2, nx, 2):
            if free[i, j]:
                s = f[i, j]
                if j > 0:
                    s += cx[i, j] * e[i, j - 1]
                if j < nx - 1:
                    s += cx[i, j + 1] * e[i, j + 1]
                if i > 0:
                    s += cy[i, j] * e[i - 1, j]
                if i < ny - 1:
                    s += cy[i + 1, j] * e[i + 1, j]
                e[i, j] = s / diag[i, j]


def _residual_py(e, f, cx, cy, diag, free, r):  # pragma: no cover - compiled
    ny, nx = e.shape
    for i in numba.prange(ny):
        for j in range(nx):
            if free[i, j]:
                s = f[i, j] - diag[i, j] * e[i, j]
                if j > 0:
                    s += cx[i, j] * e[i, j - 1]
                if j < nx - 1:
                    s += cx[i, j + 1] * e[i, j + 1]
                if i > 0:
                    s += cy[i, j] * e[i - 1, j]
                if i < ny - 1:
                    s += cy[i + 1, j] * e[i + 1, j]
                r[i, j] = s
            else:
                r[i, j] = 0.0


def _restrict_py(r, rc, freec, inv_w):  # pragma: no cover - compiled
    """Transpose of the prolongation: bilinear weights 1/4, 3/4, 3/4, 1/4 per axis, renormalized."""
    ny, nx = r.shape
    nyc, nxc = rc.shape
    w = (0.25, 0.75, 0.75, 0.25)
    for ic in numba.prange(nyc):
        for jc in range(nxc):
            s = 0.0
            if freec[ic, jc]:
                for a in range(4):
                    i = 2 * ic - 1 + a
                    if 0 <= i < ny:
                        for b in range(4):
                            j = 2 * jc - 1 + b
                            if 0 <= j < nx:
                                s += w[a] * w[b] * r[i, j] * inv_w[i, j]
            rc[ic, jc] = s


def _prolong_add_py(ec, e, free, inv_w):  # pragma: no cover - compiled
    """Cell-centred bilinear interpolation (9/16, 3/16, 3/16, 1/16) added on free cells, the weights
    renormalized over active coarse cells (``inv_w``), so that a no-flux obstacle does not pull the
    correction to zero as a Dirichlet one must."""
    ny, nx = e.shape
    nyc, nxc = ec.shape
    for i in numba.prange(ny):
        ic = i // 2
        ic2 = ic - 1 if i % 2 == 0 else ic + 1
        for j in range(nx):
            if free[i, j]:
                jc = j // 2
                jc2 = jc - 1 if j % 2 == 0 else jc + 1
                s = 0.5625 * ec[ic, jc]
                if 0 <= jc2 < nxc:
                    s += 0.1875 * ec[ic, jc2]
                if 0 <= ic2 < nyc:
                    s += 0.1875 * ec[ic2, jc]
                    if 0 <= jc2 < nxc:
                        s += 0.0625 * ec[ic2, jc2]
                e[i, j] += s * inv_w[i, j]


@numba.njit(cache=True)
def _interpolation_weights(active_c, inv_w):  # pragma: no cover - compiled
    """1 / (sum of the bilinear weights of a fine cell's active coarse neighbours)."""
    ny, nx = inv_w.shape
    nyc, nxc = active_c.shape
    for i in range(ny):
        ic = i // 2
        ic2 = ic - 1 if i % 2 == 0 else ic + 1
        for j in range(nx):
            jc = j // 2
            jc2 = jc - 1 if j % 2 == 0 else jc + 1
            s = 0.5625 * active_c[ic, jc]
            if 0 <= jc2 < nxc:
                s += 0.1875 * active_c[ic, jc2]
            if 0 <= ic2 < nyc:
                s += 0.1875 * active_c[ic2, jc]
                if 0 <= jc2 < nxc:
                    s += 0.0625 * active_c[ic2, jc2]
            inv_w[i, j] = 1.0 / s if s > 0 else 0.0


def _compiled(fn):
    """(serial, parallel) compiled versions: threads only pay off on large levels, and on a busy
    machine small parallel regions cost more in waiting than they save."""
    return numba.njit(cache=True)(fn), numba.njit(parallel=True, cache=True)(fn)


_SWEEP, _RESIDUAL, _RESTRICT, _PROLONG = (_compiled(f) for f in (_sweep_py, _residual_py, _restrict_py, _prolong_add_py))
PARALLEL_CELLS = 1 << 17  # levels at least this large use the threaded kernels


@dataclass
class _Level:
    cx: np.ndarray
    cy: np.ndarray
    diag: np.ndarray
    free: np.ndarray  # uint8
    ground: np.ndarray  # conductance to zero of fixed fine cells the level does not resolve
    active: np.ndarray  # bool: free or Dirichlet-coupled (interpolation uses only these)
    inv_w: np.ndarray  # renormalization of the interpolation from the next coarser level

    @property
    def kernels(self):
        k = int(self.free.size >= PARALLEL_CELLS)
        return _SWEEP[k], _RESIDUAL[k], _RESTRICT[k], _PROLONG[k]


@numba.njit(cache=True)
def _coarsen_faces(cx, cy, free, ground, fixed_c, cxc, cyc, ground_c):  # pragma: no cover - compiled
    """Accumulate coarse conductances (half the fine faces between free cells of different coarse
    cells, or towards a fixed coarse cell) and coarse ground conductances (half the fine faces from
    a free cell to a fixed cell that the coarse grid does not keep fixed, plus half the fine ground)."""
    ny, nx = free.shape
    nyc, nxc = fixed_c.shape
    for i in range(ny):
        ic = i // 2
        for j in range(nx + 1):
            c = 0.5 * cx[i, j]
            if c == 0.0:
                continue
            if j == 0 or j == nx:
                if free[i, 0 if j == 0 else nx - 1]:
                    cxc[ic, 0 if j == 0 else nxc] += c
                continue
            ja, jb = (j - 1) // 2, j // 2
            fa, fb = free[i, j - 1], free[i, j]
            if fa and fb:
                if ja != jb:
                    cxc[ic, jb] += c
            elif fa:
                if ja != jb and fixed_c[ic, jb]:
                    cxc[ic, jb] += c
                else:
                    ground_c[ic, ja] += GF * c
            elif fb:
                if ja != jb and fixed_c[ic, ja]:
                    cxc[ic, jb] += c
                else:
                    ground_c[ic, jb] += GF * c
    for i in range(ny + 1):
        for j in range(nx):
            jc = j // 2
            c = 0.5 * cy[i, j]
            if c == 0.0:
                continue
            if i == 0 or i == ny:
                if free[0 if i == 0 else ny - 1, j]:
                    cyc[0 if i == 0 else nyc, jc] += c
                continue
            ia, ib = (i - 1) // 2, i // 2
            fa, fb = free[i - 1, j], free[i, j]
            if fa and fb:
                if ia != ib:
                    cyc[ib, jc] += c
            elif fa:
                if ia != ib and fixed_c[ib, jc]:
                    cyc[ib, jc] += c
                else:
                    ground_c[ia, jc] += GF * c
            elif fb:
                if ia != ib and fixed_c[ia, jc]:
                    cyc[ib, jc] += c
                else:
                    ground_c[ib, jc] += GF * c
    for i in range(ny):
        for j in range(nx):
            if free[i, j]:
                ground_c[i // 2, j // 2] += 0.5 * ground[i, j]


def _coarsen(lv: "_Level") -> "_Level":
    """The next coarser level: a coarse cell is fixed when all its children are, active when any is."""
    ny, nx = lv.free.shape
    nyc, nxc = (ny + 1) // 2, (nx + 1) // 2
    pad_f = np.ones((2 * nyc, 2 * nxc), bool)
    pad_f[:ny, :nx] = lv.free == 0
    pad_a = np.zeros((2 * nyc, 2 * nxc), bool)
    pad_a[:ny, :nx] = lv.active
    fixed_c = pad_f.reshape(nyc, 2, nxc, 2).all(axis=(1, 3))
    active_c = pad_a.reshape(nyc, 2, nxc, 2).any(axis=(1, 3))
    cxc, cyc, ground_c = np.zeros((nyc, nxc + 1)), np.zeros((nyc + 1, nxc)), np.zeros((nyc, nxc))
    _coarsen_faces(lv.cx, lv.cy, lv.free, lv.ground, fixed_c, cxc, cyc, ground_c)
    _interpolation_weights(active_c.astype(np.float64), lv.inv_w)
    return _level(cxc, cyc, fixed_c, ground_c, active_c)


def _level(cx: np.ndarray, cy: np.ndarray, fixed: np.ndarray, ground: np.ndarray,
           active: np.ndarray | None = None) -> _Level:
    faces = cx[:, :-1] + cx[:, 1:] + cy[:-1, :] + cy[1:, :]
    diag = faces + ground
    free = (~fixed) & (diag > 0)
    if active is None:  # finest level: free, or fixed with a coupling (Dirichlet, not a no-flux obstacle)
        active = free | (fixed & (faces > 0))
    return _Level(np.ascontiguousarray(cx), np.ascontiguousarray(cy), np.where(free, diag, 1.0),
                  free.astype(np.uint8), ground, active, np.ones(fixed.shape))


class MultigridPreconditioner:
    """Symmetric V-cycle for the correction equation of a :class:`GridProblem`."""

    def __init__(self, problem: GridProblem, smoothing: int = 2):
        self.smoothing = smoothing
        self.levels = [_level(problem.cx, problem.cy, problem.fixed, np.zeros(problem.shape))]
        while self.levels[-1].free.size > _COARSEST_CELLS and min(self.levels[-1].free.shape) > 2:
            self.levels.append(_coarsen(self.levels[-1]))
        self._coarse_inverse()
        self._work = [(np.zeros(lv.diag.shape), np.zeros(lv.diag.shape)) for lv in self.levels]

    def _coarse_inverse(self) -> None:
        lv = self.levels[-1]
        ny, nx = lv.diag.shape
        cells = np.flatnonzero(lv.free.ravel())
        n = cells.size
        a = np.zeros((ny * nx, ny * nx))
        idx = np.arange(ny * nx).reshape(ny, nx)
        a[idx.ravel(), idx.ravel()] = lv.diag.ravel()
        for c, p, q in ((lv.cx[:, 1:-1], idx[:, :-1], idx[:, 1:]), (lv.cy[1:-1, :], idx[:-1, :], idx[1:, :])):
            a[p.ravel(), q.ravel()] -= c.ravel()
            a[q.ravel(), p.ravel()] -= c.ravel()
        self._coarse_cells = cells
        self._coarse_pinv = np.linalg.pinv(a[np.ix_(cells, cells)], hermitian=True) if n else np.zeros((0, 0))

    def _cycle(self, k: int, f: np.ndarray, e: np.ndarray) -> None:
        lv = self.levels[k]
        if k == len(self.levels) - 1:
            e.ravel()[self._coarse_cells] = self._coarse_pinv @ f.ravel()[self._coarse_cells]
            return
        sweep, residual, _, prolong = lv.kernels
        for _ in range(self.smoothing):
            sweep(e, f, lv.cx, lv.cy, lv.diag, lv.free, 0)
            sweep(e, f, lv.cx, lv.cy, lv.diag, lv.free, 1)
        r = self._work[k][0]
        residual(e, f, lv.cx, lv.cy, lv.diag, lv.free, r)
        nxt = self.levels[k + 1]
        fc, ec = self._work[k + 1][1], np.zeros(nxt.diag.shape)
        nxt.kernels[2](r, fc, nxt.free, lv.inv_w)
        self._cycle(k + 1, fc, ec)
        prolong(ec, e, lv.free, lv.inv_w)
        for _ in range(self.smoothing):
            sweep(e, f, lv.cx, lv.cy, lv.diag, lv.free, 1)
            sweep(e, f, lv.cx, lv.cy, lv.diag, lv.free, 0)

    def apply(self, r: np.ndarray) -> np.ndarray:
        """Approximate ``A_ff^{-1} r`` (r zero on fixed cells)."""
        e = np.zeros_like(r)
        self._cycle(0, np.ascontiguousarray(r), e)
        return e

    def operator(self, e: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``A_ff e`` on the finest level (e zero on fixed cells)."""
        lv = self.levels[0]
        lv.kernels[1](e, np.zeros_like(e), lv.cx, lv.cy, lv.diag, lv.free, out)
        np.negative(out, out=out)
        return out


@dataclass(frozen=True)
class SolveInfo:
    """How a solve went: iterations, relative residual ||b - A u|| / ||b||, wall time."""

    iterations: int
    residual: float
    seconds: float
    method: str = "gmg-pcg"


def solve_multigrid(problem: GridProblem, tol: float = 1e-8, x0: np.ndarray | None = None,
                    max_iter: int = 200) -> tuple[np.ndarray, SolveInfo]:
    """Solve ``problem`` to relative residual ``tol`` by GMG-preconditioned CG (warm start ``x0``)."""
    t0 = time.perf_counter()
    mg = MultigridPreconditioner(problem)
    free = mg.levels[0].free.astype(bool)
    u = problem.initial()
    if x0 is not None:
        u[free] = x0[free]
    b_norm = problem.load_norm() or 1.0
    r = problem.flux_residual(u)
    r[~free] = 0.0
    z = mg.apply(r)
    p = z.copy()
    rz = float(np.vdot(r, z))
    q = np.empty_like(r)
    res = float(np.linalg.norm(r)) / b_norm
    it = 0
    while res > tol and it < max_iter:
        mg.operator(p, q)
        alpha = rz / float(np.vdot(p, q))
        u += alpha * p
        r -= alpha * q
        res = float(np.linalg.norm(r)) / b_norm
        it += 1
        if res <= tol:
            break
        z = mg.apply(r)
        rz_new = float(np.vdot(r, z))
        p *= rz_new / rz
        p += z
        rz = rz_new
    res = problem.relative_residual(u)
    return u, SolveInfo(it, res, time.perf_counter() - t0)
