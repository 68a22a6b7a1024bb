"""Geometric multigrid preconditioned conjugate gradients for a :class:`GridProblem`.

Why this design: the grid is structured, so the hierarchy is built by plain
array arithmetic (no sparse matrix products, no AMG setup, which dominate
pyamg's time), and every kernel is a stencil loop compiled with numba.  The
V-cycle uses red-black Gauss-Seidel (forward before, reversed after, so the
preconditioner is symmetric), cell-centred bilinear prolongation with its
transpose as restriction, and re-discretised coarse conductances (the mean of
the fine faces under a coarse face).  Obstacles and walls blur on coarse
levels; CG absorbs that coarse-grid error, so convergence stays robust on mazes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numba
import numpy as np

from .problem import GridProblem

_COARSEST_CELLS = 64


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


def _restrict_py(r, rc, freec):  # pragma: no cover - compiled
    """Transpose of bilinear prolongation: weights 1/4, 3/4, 3/4, 1/4 per axis."""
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
                                s += w[a] * w[b] * r[i, j]
            rc[ic, jc] = s


def _prolong_add_py(ec, e, free):  # pragma: no cover - compiled
    """Cell-centred bilinear interpolation (9/16, 3/16, 3/16, 1/16) added on free cells."""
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
                e[i, j] += s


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

    @property
    def kernels(self):
        k = int(self.free.size >= PARALLEL_CELLS)
        return _SWEEP[k], _RESIDUAL[k], _RESTRICT[k], _PROLONG[k]


def _coarsen(cx: np.ndarray, cy: np.ndarray, fixed: np.ndarray, anchor: np.ndarray):
    """Coarse conductances (mean of the two fine faces under a coarse face) and coarse fixed cells."""
    ny, nx = fixed.shape
    nyc, nxc = (ny + 1) // 2, (nx + 1) // 2
    pad_f = np.ones((2 * nyc, 2 * nxc), bool)
    pad_f[:ny, :nx] = fixed
    pad_a = np.zeros((2 * nyc, 2 * nxc), bool)
    pad_a[:ny, :nx] = anchor
    blocks_f = pad_f.reshape(nyc, 2, nxc, 2)
    anchor_c = pad_a.reshape(nyc, 2, nxc, 2).any(axis=(1, 3))
    fixed_c = blocks_f.all(axis=(1, 3)) | anchor_c
    cols = np.minimum(2 * np.arange(nxc + 1), nx)
    rows = np.minimum(2 * np.arange(nyc + 1), ny)
    cxp = np.zeros((2 * nyc, nx + 1))
    cxp[:ny] = cx
    cxc = 0.5 * (cxp[0::2, cols] + cxp[1::2, cols])
    cyp = np.zeros((ny + 1, 2 * nxc))
    cyp[:, :nx] = cy
    cyc = 0.5 * (cyp[rows, 0::2] + cyp[rows, 1::2])
    return cxc, cyc, fixed_c, anchor_c


def _level(cx: np.ndarray, cy: np.ndarray, fixed: np.ndarray) -> _Level:
    diag = cx[:, :-1] + cx[:, 1:] + cy[:-1, :] + cy[1:, :]
    free = (~fixed) & (diag > 0)
    return _Level(np.ascontiguousarray(cx), np.ascontiguousarray(cy),
                  np.where(free, diag, 1.0), free.astype(np.uint8))


class MultigridPreconditioner:
    """Symmetric V-cycle for the correction equation of a :class:`GridProblem`."""

    def __init__(self, problem: GridProblem, smoothing: int = 2):
        self.smoothing = smoothing
        cx, cy, fixed, anchor = problem.cx, problem.cy, problem.fixed, problem.anchor
        self.levels = [_level(cx, cy, fixed)]
        while fixed.size > _COARSEST_CELLS and min(fixed.shape) > 2:
            cx, cy, fixed, anchor = _coarsen(cx, cy, fixed, anchor)
            self.levels.append(_level(cx, cy, fixed))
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
        nxt.kernels[2](r, fc, nxt.free)
        self._cycle(k + 1, fc, ec)
        prolong(ec, e, lv.free)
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
