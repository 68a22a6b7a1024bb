"""Geometric multigrid preconditioned conjugate gradients for a :class:`GridProblem`.

Why this design: the grid is structured, so the hierarchy is built by plain
array arithmetic (no sparse matrix products, no AMG setup, which dominate
pyamg's time), and every kernel is a stencil loop compiled with numba (threaded
on large levels).  The V-cycle uses red-black Gauss-Seidel, each sweep one fused
pass over memory (red then black before the coarse correction, black then red
after, so the preconditioner is symmetric), cell-centred bilinear prolongation
renormalized over the active coarse cells, with its transpose as restriction,
and re-discretised coarse conductances (half the fine faces under a coarse face,
between free cells).  A fixed fine cell that a coarse level does not keep (its
coarse cell still has free children) becomes a "ground" conductance on the coarse
diagonal, so obstacles and walls keep acting as Dirichlet conditions on every
level, while no-flux obstacles (inactive cells) do not pull the interpolated
correction to zero.  With these, 8-10 CG iterations reach 1e-8 from 64^2 to
2048^2, for Dirichlet, eq 1 and gamma-harmonic problems alike.  Where 2x2 coarsening
would merge regions that no-flux walls keep apart, the hierarchy stops: that level is
factorized if small, else corrected by one algebraic (smoothed aggregation) cycle, the
one place where geometric coarsening cannot follow the map.
"""

from __future__ import annotations

import logging
import os
import time
import types
from dataclasses import dataclass

# Threads that spin while waiting are costly on a busy 2-core machine (measured at 1024^2 with
# another process competing: 3.7 s spinning, 0.34 s passive); let idle OpenMP threads sleep.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba.core import types as nbtypes  # noqa: E402
from numba.extending import overload  # noqa: E402

from .errors import FieldError  # noqa: E402
from .problem import GridProblem  # noqa: E402

log = logging.getLogger(__name__)
_COARSEST_CELLS = (64, 256)  # coarsest level size: small grids (fewer levels to call) / large grids
GROUND = 1.5  # coarse ground conductance per unresolved fine Dirichlet face (tuned at 512^2: 0.5 -> 14, 1.5 -> 9 iterations)


@numba.njit(cache=True)
def _free_runs(free):  # pragma: no cover - compiled
    """The free cells of each row as runs: cells ``runs[k, 0] <= j < runs[k, 1]`` of row i for
    ``ptr[i] <= k < ptr[i + 1]``.  The kernels visit only these, so a sub-domain in a large box
    costs in proportion to its free cells, not to the box."""
    ny, nx = free.shape
    ptr = np.zeros(ny + 1, np.int64)
    count = 0
    for i in range(ny):
        inside = False
        for j in range(nx):
            if free[i, j] and not inside:
                count += 1
            inside = free[i, j] != 0
    runs = np.empty((count, 2), np.int64)
    k = 0
    for i in range(ny):
        j = 0
        while j < nx:
            if free[i, j]:
                a = j
                while j < nx and free[i, j]:
                    j += 1
                runs[k, 0], runs[k, 1] = a, j
                k += 1
            else:
                j += 1
        ptr[i + 1] = k
    return ptr, runs


def _face(c, i, j):  # pragma: no cover - compiled (see the overload below)
    """Conductance of face (i, j): ``c[i, j]``, or ``c`` itself when every interior face shares it."""
    return c if np.isscalar(c) else c[i, j]


@overload(_face, inline="always")
def _face_compiled(c, i, j):  # pragma: no cover - compiled
    """The kernels are compiled once for face arrays and once for scalar conductances (the Dirichlet
    HPF's finest level: two fewer arrays to stream)."""
    if isinstance(c, nbtypes.Array):
        return lambda c, i, j: c[i, j]
    return lambda c, i, j: c


def _inner_diag(diag, cx, cy, i, j):  # pragma: no cover - compiled (see the overload below)
    """The diagonal of free cell (i, j), which has four in-grid neighbours: ``diag[i, j]``, or computed
    from the conductances when they are the uniform level's scalars."""
    return diag[i, j] if not np.isscalar(cx) else cx + cx + cy + cy


def _inner_inv_diag(inv_diag, cx, cy, i, j):  # pragma: no cover - compiled (see the overload below)
    """The inverse of :func:`_inner_diag` (``inv_diag[i, j]``, or from the scalars)."""
    return inv_diag[i, j] if not np.isscalar(cx) else 1.0 / (cx + cx + cy + cy)


@overload(_inner_diag, inline="always")
def _inner_diag_compiled(diag, cx, cy, i, j):  # pragma: no cover - compiled
    """With scalar conductances (the uniform finest level, whose ground is 0) every inner cell's diagonal
    is cx + cx + cy + cy, the sum :func:`_level_arrays` forms, in its order: the same number bit for bit,
    computed instead of read (one grid array less to stream per sweep, residual and CG product: the
    2048^2 sweep 10.3 -> 7.1 ms, the residual 10.5 -> 7.6 ms, alternating processes)."""
    if isinstance(cx, nbtypes.Array):
        return lambda diag, cx, cy, i, j: diag[i, j]
    return lambda diag, cx, cy, i, j: cx + cx + cy + cy


@overload(_inner_inv_diag, inline="always")
def _inner_inv_diag_compiled(inv_diag, cx, cy, i, j):  # pragma: no cover - compiled
    if isinstance(cx, nbtypes.Array):
        return lambda inv_diag, cx, cy, i, j: inv_diag[i, j]
    return lambda inv_diag, cx, cy, i, j: 1.0 / (cx + cx + cy + cy)  # loop-invariant: hoisted by the compiler


@numba.njit(inline="always", cache=True)
def _plus_neighbours(s, e, cx, cy, i, j):  # pragma: no cover - compiled
    """``s`` plus the face-weighted neighbours of cell (i, j) (face conductances cx, cy: arrays, or
    scalars shared by every interior face), in one order."""
    ny, nx = e.shape
    if j > 0:
        s += _face(cx, i, j) * e[i, j - 1]
    if j < nx - 1:
        s += _face(cx, i, j + 1) * e[i, j + 1]
    if i > 0:
        s += _face(cy, i, j) * e[i - 1, j]
    if i < ny - 1:
        s += _face(cy, i + 1, j) * e[i + 1, j]
    return s


# Column indices of the inner loops are unsigned: numba adds a negative-index wrap-around to every
# access with a signed index that the compiler cannot prove non-negative, which kept the residual's
# loop from vectorizing (a plain 512^2 residual loop 2.1 -> 0.9 ns a cell with unsigned indices).
# Mixed signed/unsigned integer arithmetic is float64 in numba, so unsigned code adds these.
_ONE, _TWO = np.uint64(1), np.uint64(2)


@numba.njit(inline="always", cache=True)
def _inner(s, e, cx, cy, i, j):  # pragma: no cover - compiled
    """:func:`_plus_neighbours` of a cell with all four neighbours in the grid (0 < i < ny - 1,
    0 < j < nx - 1): no bounds tests, the same order of additions (the same numbers, bit for bit).
    Without the tests the sweep's inner loop is 30 % faster (compute-bound on one thread).  ``j`` is
    unsigned (see :data:`_ONE`)."""
    s += _face(cx, i, j) * e[i, j - _ONE]
    s += _face(cx, i, j + _ONE) * e[i, j + _ONE]
    s += _face(cy, i, j) * e[i - 1, j]
    s += _face(cy, i + 1, j) * e[i + 1, j]
    return s


@numba.njit(inline="always", cache=True)
def _update(e, f, cx, cy, inv_diag, i, j, zero):  # pragma: no cover - compiled
    """Gauss-Seidel update of cell (i, j) with bounds tests (``zero``: its neighbours are all 0)."""
    s = _face(f, i, j) if zero else _plus_neighbours(_face(f, i, j), e, cx, cy, i, j)
    e[i, j] = s * inv_diag[i, j]


@numba.njit(inline="always", cache=True)
def _row(e, f, cx, cy, inv_diag, i, color, zero, ptr, runs):  # pragma: no cover - compiled
    """Gauss-Seidel update of one colour of the free cells of row i (fixed cells stay 0)."""
    ny, nx = e.shape
    inner_row = 0 < i < ny - 1
    for k in range(ptr[i], ptr[i + 1]):
        a, b = runs[k, 0], runs[k, 1]
        start = a + ((a + i + color) & 1)
        # zero: the sweep starts from e = 0, so this colour's neighbours are all zero
        if not inner_row:
            for j in range(start, b, 2):
                _update(e, f, cx, cy, inv_diag, i, j, zero)
            continue
        j0 = start
        if j0 == 0:
            _update(e, f, cx, cy, inv_diag, i, 0, zero)
            j0 = 2
        # j = j0, j0 + 2, ... < min(b, nx - 1) by a unit-step loop: numba compiles range(j0, stop, 2) to slower
        # code (a plain 512^2 sweep 0.50 -> 0.30 ms); one loop per case, so that neither branches per cell
        count = max((min(b, nx - 1) - j0 + 1) // 2, 0)
        ju = np.uint64(j0)
        if zero:
            for k2 in range(np.uint64(count)):
                j = ju + _TWO * k2
                e[i, j] = _face(f, i, j) * _inner_inv_diag(inv_diag, cx, cy, i, j)
        else:
            for k2 in range(np.uint64(count)):
                j = ju + _TWO * k2
                e[i, j] = _inner(_face(f, i, j), e, cx, cy, i, j) * _inner_inv_diag(inv_diag, cx, cy, i, j)
        last = nx - 1
        if b == nx and last >= j0 and (last - start) % 2 == 0:
            _update(e, f, cx, cy, inv_diag, i, last, zero)


def _sweep_py(e, f, cx, cy, inv_diag, first, zero, ptr, runs, parts):  # pragma: no cover - compiled
    """One red-black sweep, colour ``first`` then the other, in a single pass over memory: the
    second colour of row i-1 is updated right after the first colour of row i.  Rows are split
    into chunks ``parts[k] <= i < parts[k + 1]`` (one per thread, balanced by free cells, see
    :func:`_partition`); the second colour of each chunk's edge rows waits for all chunks' first colour."""
    second = 1 - first
    for k in numba.prange(parts.size - 1):
        a, b = parts[k], parts[k + 1]
        for i in range(a, b):
            _row(e, f, cx, cy, inv_diag, i, first, zero, ptr, runs)
            if i - 1 > a:
                _row(e, f, cx, cy, inv_diag, i - 1, second, False, ptr, runs)
    for k in numba.prange(parts.size - 1):
        a, b = parts[k], parts[k + 1]
        if b > a:
            _row(e, f, cx, cy, inv_diag, a, second, False, ptr, runs)
        if b - 1 > a:
            _row(e, f, cx, cy, inv_diag, b - 1, second, False, ptr, runs)


def _sweep2_py(e, f, cx, cy, inv_diag, first, zero, ptr, runs, parts,
               ec, inv_w, links, tptr, truns, trptr, trruns, prolong):  # pragma: no cover - compiled
    """Two red-black sweeps (the first from e = 0 if ``zero``), each colour ``first`` then the other, in
    one pass over memory: the second sweep trails the first by two rows, so each row is read from
    memory once for both (the finest level of a large map is memory-bound).  Every cell sees the
    values it sees in two :func:`_sweep_py` calls, so the result is the same, bit for bit.  Per chunk of
    rows a <= i < b: the first sweep as in :func:`_sweep_py`; the second sweep's first colour at row
    i - 2 >= a + 2 (the first sweep is complete on rows i - 3 .. i - 1) and its second colour at row
    i - 3 >= a + 3.  Then, once all chunks are there: the first sweep's second colour on the chunks'
    edge rows; the second sweep's first colour on the rows it skipped; its second colour on the rest.

    ``prolong``: first add the coarse correction ``ec`` (:func:`_prolong_add_py`, with the prolongation's
    ``inv_w``, ``links`` and runs), row i + 1 just before the sweep's first update of row i reads it (the
    chunks' edge rows before any sweep), so the post-smoothing reads e from memory once for the
    prolongation and both sweeps: the same numbers as the two kernels one after the other, bit for bit."""
    second = 1 - first
    if prolong:
        for k in numba.prange(parts.size - 1):
            a, b = parts[k], parts[k + 1]
            for edge in range(2):
                if (edge == 0 and b > a) or (edge == 1 and b - 1 > a):
                    _prolong_row(ec, e, inv_w, links, tptr, truns, trptr, trruns, a if edge == 0 else b - 1)
    for k in numba.prange(parts.size - 1):
        a, b = parts[k], parts[k + 1]
        for i in range(a, b):
            if prolong and a + 1 <= i + 1 < b - 1:
                _prolong_row(ec, e, inv_w, links, tptr, truns, trptr, trruns, i + 1)
            for lag in range(4):  # one call site: every inlined copy of _row costs compile time
                row = i - lag
                if row >= a + lag:  # rows i, i - 1 > a, i - 2 >= a + 2, i - 3 >= a + 3
                    _row(e, f, cx, cy, inv_diag, row, second if lag % 2 else first, zero and lag == 0, ptr, runs)
    for k in numba.prange(parts.size - 1):
        a, b = parts[k], parts[k + 1]
        for edge in range(2):
            if (edge == 0 and b > a) or (edge == 1 and b - 1 > a):
                _row(e, f, cx, cy, inv_diag, a if edge == 0 else b - 1, second, False, ptr, runs)
    for phase in range(2):  # the second sweep on the rows the first phase skipped: colour first, then second
        for k in numba.prange(parts.size - 1):
            a, b = parts[k], parts[k + 1]
            for i in range(a, b):
                if not a + 2 + phase <= i <= b - 3 - phase:
                    _row(e, f, cx, cy, inv_diag, i, second if phase else first, False, ptr, runs)


@numba.njit(inline="always", cache=True)
def _edge_residual(e, f, cx, cy, diag, r, i, j):  # pragma: no cover - compiled
    """r = f - A e at cell (i, j) with bounds tests; returns e r there."""
    r[i, j] = _plus_neighbours(_face(f, i, j) - diag[i, j] * e[i, j], e, cx, cy, i, j)
    return e[i, j] * r[i, j]


def _residual_py(e, f, cx, cy, diag, r, ptr, runs, parts):  # pragma: no cover - compiled
    """r = f - A e on free cells (r is left untouched, i.e. 0, on fixed cells, where f is 0 too); returns
    sum e r (with f = 0: -e A e, the CG step's denominator, in the same pass).  ``f`` may be the scalar 0."""
    ny, nx = e.shape
    acc = 0.0
    for t in numba.prange(parts.size - 1):
        for i in range(parts[t], parts[t + 1]):
            inner_row = 0 < i < ny - 1
            for k in range(ptr[i], ptr[i + 1]):
                a, b = runs[k, 0], runs[k, 1]
                if not inner_row:
                    for j in range(a, b):
                        acc += _edge_residual(e, f, cx, cy, diag, r, i, j)
                    continue
                j0 = a
                if j0 == 0:
                    acc += _edge_residual(e, f, cx, cy, diag, r, i, 0)
                    j0 = 1
                for j in range(np.uint64(j0), np.uint64(min(b, nx - 1))):
                    r[i, j] = _inner(_face(f, i, j) - _inner_diag(diag, cx, cy, i, j) * e[i, j], e, cx, cy, i, j)
                    acc += e[i, j] * r[i, j]
                last = nx - 1
                if b == nx and last >= j0:
                    acc += _edge_residual(e, f, cx, cy, diag, r, i, last)
    return acc


def _step_py(r, q, alpha, ptr, runs, parts):  # pragma: no cover - compiled
    """r += alpha q on free cells; returns |r|^2 (one pass for CG; the iterate's own update, x += alpha p,
    waits for :func:`_advance_py`, which reads p anyway)."""
    acc = 0.0
    for t in numba.prange(parts.size - 1):
        for i in range(parts[t], parts[t + 1]):
            for k in range(ptr[i], ptr[i + 1]):
                for j in range(np.uint64(runs[k, 0]), np.uint64(runs[k, 1])):
                    r[i, j] += alpha * q[i, j]
                    acc += r[i, j] * r[i, j]
    return acc


def _dot_py(a, b, ptr, runs, parts):  # pragma: no cover - compiled
    """sum a b over free cells."""
    acc = 0.0
    for t in numba.prange(parts.size - 1):
        for i in range(parts[t], parts[t + 1]):
            for k in range(ptr[i], ptr[i + 1]):
                for j in range(np.uint64(runs[k, 0]), np.uint64(runs[k, 1])):
                    acc += a[i, j] * b[i, j]
    return acc


def _advance_py(x, p, z, alpha, beta, ptr, runs, parts):  # pragma: no cover - compiled
    """x += alpha p, then p = z + beta p, on free cells: the CG iterate and search direction in one pass
    over p (12 grid-array passes per iteration instead of 13)."""
    for t in numba.prange(parts.size - 1):
        for i in range(parts[t], parts[t + 1]):
            for k in range(ptr[i], ptr[i + 1]):
                for j in range(np.uint64(runs[k, 0]), np.uint64(runs[k, 1])):
                    x[i, j] += alpha * p[i, j]
                    p[i, j] = z[i, j] + beta * p[i, j]


@numba.njit(inline="always", cache=True)
def _gather(r, inv_w, links, ic, jc):  # pragma: no cover - compiled
    """The restriction at coarse cell (ic, jc), with bounds tests (see :func:`_restrict_py`)."""
    ny, nx = r.shape
    s = 0.0
    for a in range(4):
        i = 2 * ic - 1 + a
        if i < 0 or i >= ny:
            continue
        yown = a == 1 or a == 2  # the fine row's own coarse row is ic (else its y neighbour)
        for b in range(4):
            j = 2 * jc - 1 + b
            if j < 0 or j >= nx:
                continue
            v = r[i, j]
            if v == 0.0:
                continue
            fl = links[i, j]
            if b == 1 or b == 2:
                if yown:
                    s += 0.5625 * v * inv_w[i, j]
                elif fl & 2:
                    s += 0.1875 * v * inv_w[i, j]
            elif yown:
                if fl & 1:
                    s += 0.1875 * v * inv_w[i, j]
            elif fl & 4:
                s += 0.0625 * v * inv_w[i, j]
    return s


@numba.njit(inline="always", cache=True)
def _gather_inner(r, inv_w, links, ic, jc):  # pragma: no cover - compiled
    """:func:`_gather` of a coarse cell whose 4 x 4 fine cells are all in the grid, without branches:
    a term the links exclude gets weight 0 (and r is 0 on fixed cells), so the sum is the same, bit for
    bit, with the same terms in the same order (the restriction 1.3x faster at 512^2 and 2048^2)."""
    s = 0.0
    j_left = _TWO * jc - _ONE  # jc >= 1 and unsigned
    for a in range(4):
        i = 2 * ic - 1 + a
        yown = a == 1 or a == 2
        for b in range(4):
            j = j_left + np.uint64(b)
            fl = links[i, j]
            if b == 1 or b == 2:
                w = 0.5625 if yown else 0.1875 * ((fl >> 1) & 1)
            elif yown:
                w = 0.1875 * (fl & 1)
            else:
                w = 0.0625 * ((fl >> 2) & 1)
            s += w * r[i, j] * inv_w[i, j]
    return s


@numba.njit(inline="always", cache=True)
def _gather_regular(r, ic, jc):  # pragma: no cover - compiled
    """:func:`_gather_inner` of a regular coarse cell (every free fine cell of its 4 x 4 has all three links
    and inv_w 1, see :func:`_transfer_runs`): the weights without loading links or inv_w, the same terms in
    the same order (w r inv_w with inv_w = 1 is w r), so the same sum bit for bit."""
    s = 0.0
    j_left = _TWO * jc - _ONE
    for a in range(4):
        i = 2 * ic - 1 + a
        yown = a == 1 or a == 2
        for b in range(4):
            mid = b == 1 or b == 2
            w = (0.5625 if mid else 0.1875) if yown else (0.1875 if mid else 0.0625)
            s += w * r[i, j_left + np.uint64(b)]
    return s


def _restrict_py(r, rc, inv_w, links, ptrc, runsc, rptrc, rrunsc, partsc):  # pragma: no cover - compiled
    """Transpose of the prolongation on the free coarse cells, given as the runs of irregular ones (``ptrc``,
    ``runsc``) and of regular ones (``rptrc``, ``rrunsc``, see :func:`_transfer_runs`): each gathers the
    4 x 4 fine cells around it with bilinear weights 1/4, 3/4, 3/4, 1/4 per axis, renormalized by
    ``inv_w``, where the fine cell's ``links`` allow it (r is 0 on fixed fine cells)."""
    ny, nx = r.shape
    last = (nx - 3) // 2  # the last coarse column whose fine columns 2 jc - 1 .. 2 jc + 2 are in the grid
    for t in numba.prange(partsc.size - 1):
        for ic in range(partsc[t], partsc[t + 1]):
            for k in range(rptrc[ic], rptrc[ic + 1]):
                for jc in range(np.uint64(rrunsc[k, 0]), np.uint64(rrunsc[k, 1])):
                    rc[ic, jc] = _gather_regular(r, ic, jc)
            inner_row = 2 * ic - 1 >= 0 and 2 * ic + 2 < ny
            for k in range(ptrc[ic], ptrc[ic + 1]):
                a, b = runsc[k, 0], runsc[k, 1]
                if not inner_row:
                    for jc in range(a, b):
                        rc[ic, jc] = _gather(r, inv_w, links, ic, jc)
                    continue
                j0 = min(max(a, 1), b)  # a <= j0 <= j1 <= b: [j0, j1) without bounds tests
                j1 = max(min(b, last + 1), j0)
                for jc in range(a, j0):
                    rc[ic, jc] = _gather(r, inv_w, links, ic, jc)
                for jc in range(np.uint64(j0), np.uint64(j1)):
                    rc[ic, jc] = _gather_inner(r, inv_w, links, ic, jc)
                for jc in range(j1, b):
                    rc[ic, jc] = _gather(r, inv_w, links, ic, jc)


@numba.njit(inline="always", cache=True)
def _interpolate_regular(ec, e, i, ic, ic2, j):  # pragma: no cover - compiled
    """The prolongation at a regular fine cell (i, j) (unsigned j; see :func:`_prolong_add_py`)."""
    jc = j // _TWO
    jc2 = jc - _ONE if j % _TWO == 0 else jc + _ONE
    e[i, j] += 0.5625 * ec[ic, jc] + 0.1875 * ec[ic, jc2] + 0.1875 * ec[ic2, jc] + 0.0625 * ec[ic2, jc2]


@numba.njit(inline="always", cache=True)
def _prolong_row(ec, e, inv_w, links, ptr, runs, rptr, rruns, i):  # pragma: no cover - compiled
    """:func:`_prolong_add_py` on row i."""
    ic = i // 2
    ic2 = ic - 1 if i % 2 == 0 else ic + 1
    for k in range(rptr[i], rptr[i + 1]):
        a, b = rruns[k, 0], rruns[k, 1]
        if a % 2:
            _interpolate_regular(ec, e, i, ic, ic2, np.uint64(a))
            a += 1
        for jc in range(np.uint64(a // 2), np.uint64(b // 2)):  # fine cells 2 jc, 2 jc + 1: unit-stride loads
            own, own_y = ec[ic, jc], ec[ic2, jc]
            j = _TWO * jc
            e[i, j] += 0.5625 * own + 0.1875 * ec[ic, jc - _ONE] + 0.1875 * own_y + 0.0625 * ec[ic2, jc - _ONE]
            e[i, j + _ONE] += 0.5625 * own + 0.1875 * ec[ic, jc + _ONE] + 0.1875 * own_y + 0.0625 * ec[ic2, jc + _ONE]
        if b % 2 and b - 1 >= a:
            _interpolate_regular(ec, e, i, ic, ic2, np.uint64(b - 1))
    for k in range(ptr[i], ptr[i + 1]):
        for j in range(np.uint64(runs[k, 0]), np.uint64(runs[k, 1])):
            jc = j // _TWO
            jc2 = jc - _ONE if j % _TWO == 0 else jc + _ONE  # wraps at j = 0: then unlinked, not read
            fl = links[i, j]
            s = 0.5625 * ec[ic, jc]
            if fl & 1:
                s += 0.1875 * ec[ic, jc2]
            if fl & 2:
                s += 0.1875 * ec[ic2, jc]
            if fl & 4:
                s += 0.0625 * ec[ic2, jc2]
            e[i, j] += s * inv_w[i, j]


def _prolong_add_py(ec, e, inv_w, links, ptr, runs, rptr, rruns, parts):  # pragma: no cover - compiled
    """Cell-centred bilinear interpolation (9/16, 3/16, 3/16, 1/16) added on free cells, from the
    coarse neighbours ``links`` allows (bit 1: x, 2: y, 4: diagonal), the weights renormalized over
    active coarse cells (``inv_w``), so that a no-flux obstacle does not pull the correction to zero
    as a Dirichlet one must.  The free cells come as runs of irregular ones (``ptr``, ``runs``) and of
    regular ones (``rptr``, ``rruns``: all links, inv_w 1, see :func:`_transfer_runs`), which skip
    loading links and inv_w (the same sum: s inv_w with inv_w = 1 is s)."""
    for t in numba.prange(parts.size - 1):
        for i in range(parts[t], parts[t + 1]):
            _prolong_row(ec, e, inv_w, links, ptr, runs, rptr, rruns, i)


@numba.njit(cache=True)
def _interpolation_weights(free, active_c, inv_w, links, cxc, cyc):  # pragma: no cover - compiled
    """Per free fine cell: which coarse neighbours it interpolates from besides its own coarse cell (``links``
    bits 1: the x neighbour, 2: the y neighbour, 4: the diagonal one), and 1 / (sum of the bilinear
    weights of those that are active).  A neighbour is linked when the coarse face between it and the
    own coarse cell conducts (a diagonal one: along either two-face path): interpolating across a
    no-flux face (a maze wall inside the coarse cells) would mix corridors whose values have nothing
    in common.  Fixed fine cells take no correction: links and inv_w 0 (a maze band's box is 60 % fixed)."""
    ny, nx = inv_w.shape
    nyc, nxc = active_c.shape
    for i in range(ny):
        ic = i // 2
        ic2 = ic - 1 if i % 2 == 0 else ic + 1
        yin = 0 <= ic2 < nyc
        iy = max(ic, ic2)  # the coarse y face between rows ic and ic2
        for j in range(nx):
            if not free[i, j]:
                inv_w[i, j], links[i, j] = 0.0, 0
                continue
            jc = j // 2
            jc2 = jc - 1 if j % 2 == 0 else jc + 1
            xin = 0 <= jc2 < nxc
            jx = max(jc, jc2)
            lx = xin and cxc[ic, jx] > 0.0
            ly = yin and cyc[iy, jc] > 0.0
            ld = xin and yin and ((lx and cyc[iy, jc2] > 0.0) or (ly and cxc[ic2, jx] > 0.0))
            s = 0.5625 * active_c[ic, jc]
            fl = 0
            if lx:
                s += 0.1875 * active_c[ic, jc2]
                fl |= 1
            if ly:
                s += 0.1875 * active_c[ic2, jc]
                fl |= 2
            if ld:
                s += 0.0625 * active_c[ic2, jc2]
                fl |= 4
            inv_w[i, j] = 1.0 / s if s > 0 else 0.0
            links[i, j] = fl


@numba.njit(cache=True)
def _regular_masks(free, links, inv_w):  # pragma: no cover - compiled
    """Masks (uint8) of the regular and the irregular free cells of a level (see :func:`_transfer_runs`):
    one branch-free pass over the flat arrays."""
    f, fl, w = free.ravel(), links.ravel(), inv_w.ravel()
    reg, irr = np.empty(f.size, np.uint8), np.empty(f.size, np.uint8)
    for k in range(f.size):
        regular = np.uint8(fl[k] == 7) & np.uint8(w[k] == 1.0)
        reg[k] = f[k] & regular
        irr[k] = f[k] & (regular ^ np.uint8(1))
    return reg.reshape(free.shape), irr.reshape(free.shape)


@numba.njit(cache=True)
def _regular_coarse(free_c, ptr, runs, ny, nx):  # pragma: no cover - compiled
    """Masks (uint8) of the regular and the irregular free coarse cells, given the irregular fine cells' runs
    (``ptr``, ``runs``) of an ``ny`` x ``nx`` fine level: fine row i is in the 4 x 4 of coarse rows
    (i - 1) // 2 .. (i + 1) // 2, columns likewise, and a 4 x 4 beyond the grid is irregular too."""
    nyc, nxc = free_c.shape
    reg = free_c.copy()
    for i in range(ny):
        for k in range(ptr[i], ptr[i + 1]):
            a, b = runs[k, 0], runs[k, 1]
            for ic in range(max((i - 1) // 2, 0), min((i + 1) // 2, nyc - 1) + 1):
                reg[ic, max((a - 1) // 2, 0):min(b // 2, nxc - 1) + 1] = 0
    reg[0, :] = 0
    reg[:, 0] = 0
    for ic in range(nyc):
        if 2 * ic + 2 >= ny:
            reg[ic, :] = 0
    for jc in range(nxc):
        if 2 * jc + 2 >= nx:
            reg[:, jc] = 0
    return reg, free_c & (reg ^ 1)


def _transfer_runs(fine: "_Level", coarse: "_Level") -> tuple[np.ndarray, ...]:
    """The free cells of ``fine`` split for the transfers to and from ``coarse``: runs (see :func:`_free_runs`)
    of irregular and of regular fine cells, then of irregular and of regular coarse cells.  A fine cell is
    regular when it interpolates from all four coarse cells with weights that need no renormalization
    (links 7, inv_w 1): away from the grid's edge and from no-flux cells, 99.7 % of the 2048^2 cluttered
    map's cells and all of the maze's.  A coarse cell is regular when its 4 x 4 fine cells are in the grid
    and each is fixed or regular."""
    reg, irr = _regular_masks(fine.free, fine.links, fine.inv_w)
    irr_runs = _free_runs(irr)
    reg_c, irr_c = _regular_coarse(coarse.free, *irr_runs, *reg.shape)
    return irr_runs + _free_runs(reg) + _free_runs(irr_c) + _free_runs(reg_c)


def _compiled(fn, helpers: bool = False, reassoc: bool = False):
    """(serial, parallel) compiled versions: threads only pay off on large levels, and on a busy
    machine small parallel regions cost more in waiting than they save.  The parallel one is
    compiled from a renamed copy: numba's on-disk cache is keyed by the function's name, and two
    dispatchers of one function would load each other's binaries.  A serial kernel that hands arrays
    to inlined stencil helpers (``helpers``: _row, _plus_neighbours, _face) is compiled without numba's
    reference counting (it allocates nothing): numba's plain pipeline kept an increment and decrement of
    every such array per cell, which made the serial sweep and residual 5-13x slower than the threaded
    ones on one thread (coarse levels of a maze band); its parallel pipeline prunes them but costs
    0.1-10 ms per call in thread-pool overhead on small grids."""
    twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_parallel", fn.__defaults__, fn.__closure__)
    twin.__qualname__ = fn.__qualname__ + "_parallel"
    fm = {"fastmath": {"reassoc"}} if reassoc else {}
    serial = numba.njit(cache=True, _nrt=False, **fm) if helpers else numba.njit(cache=True, **fm)
    return serial(fn), numba.njit(parallel=True, cache=True, **fm)(twin)


_SWEEP, _SWEEP2 = _compiled(_sweep_py, helpers=True), _compiled(_sweep2_py, helpers=True)
_RESIDUAL = _compiled(_residual_py, helpers=True, reassoc=True)
_RESTRICT, _PROLONG, _ADVANCE = (_compiled(f) for f in (_restrict_py, _prolong_add_py, _advance_py))
_STEP, _DOT = (_compiled(f, reassoc=True) for f in (_step_py, _dot_py))
PARALLEL_CELLS = 3 << 16  # levels with at least this many free cells use the threaded kernels. A threaded call costs 10-40 us, and the vectorized kernels do 65 536 cells in less: in-process A/B of whole solves, the 980^2 maze (bands of 10 000 - 180 000 cells) 0.71 s at 1 << 14, 0.73 at 1 << 16, 0.67 at 3 << 16; cluttered 2048^2 (levels of 3.5 M, 900 000, 230 000 cells) unchanged down to 1 << 16, slower at 1 << 18, which leaves its 230 000-cell level serial



def _partition(ptr: np.ndarray, runs: np.ndarray, chunks: int) -> np.ndarray:
    """Row bounds splitting the free cells into ``chunks`` nearly equal parts.  Splitting the rows evenly
    left one thread idle wherever the free cells sit on one side of the box (the far half of a map, a
    maze band): the 2048^2 V-cycle on half a grid took as long on 2 threads as on 1."""
    before = np.concatenate(([0], np.cumsum(runs[:, 1] - runs[:, 0])))[ptr]  # free cells in the rows above
    shares = before[-1] * np.arange(1, chunks) / chunks
    return np.concatenate(([0], np.searchsorted(before, shares), [ptr.size - 1])).astype(np.int64)


@dataclass
class _Level:
    cx: np.ndarray
    cy: np.ndarray
    diag: np.ndarray  # 0 on fixed cells
    inv_diag: np.ndarray  # 0 on fixed cells
    free: np.ndarray  # uint8
    ground: np.ndarray  # conductance to zero of fixed fine cells the level does not resolve (1x1 on the finest: none)
    active: np.ndarray  # bool: free or Dirichlet-coupled (interpolation uses only these)
    inv_w: np.ndarray  # renormalization of the interpolation from the next coarser level
    links: np.ndarray  # uint8: coarse neighbours the interpolation from the next level uses
    ptr: np.ndarray  # the free cells as runs per row (see _free_runs): what the kernels visit
    runs: np.ndarray
    cells: int  # free cells: what a kernel pass costs
    uniform: tuple[float, float] | None = None  # (cx, cy) when all interior faces share them
    grounded: bool = True  # whether ``ground`` may be non-zero (the finest level, built without ``active``, has none)
    # irregular and regular runs of this level's free cells (prolongation) and of the next level's (restriction)
    transfer: tuple[np.ndarray, ...] | None = None

    _parts: tuple[int, np.ndarray] | None = None

    @property
    def parallel(self) -> bool:
        return self.cells >= PARALLEL_CELLS

    @property
    def parts(self) -> np.ndarray:
        """Row bounds of the kernels' chunks: one per thread on a threaded level, balanced by free cells."""
        chunks = numba.get_num_threads() if self.parallel else 1
        if self._parts is None or self._parts[0] != chunks:
            self._parts = (chunks, _partition(self.ptr, self.runs, chunks))
        return self._parts[1]

    @property
    def kernels(self):
        """(sweep, residual, restrict, prolong, cx-argument, cy-argument, two fused sweeps)."""
        k = int(self.parallel)
        cx, cy = self.uniform if self.uniform is not None else (self.cx, self.cy)
        return _SWEEP[k], _RESIDUAL[k], _RESTRICT[k], _PROLONG[k], cx, cy, _SWEEP2[k]


@numba.njit(cache=True)
def _coarsen_faces(cx, cy, free, ground, fixed_c, cxc, cyc, ground_c, grounded):  # pragma: no cover - compiled
    """Accumulate coarse conductances (half the fine faces between free cells of different coarse
    cells, or towards a fixed coarse cell) and coarse ground conductances (half the fine faces from
    a free cell to a fixed cell that the coarse grid does not keep fixed, plus half the fine ground,
    if ``grounded``: the finest level has none).  The common face, between two free cells, takes one
    test of its parity; the rest the general case (the 2048^2 level 28 -> 23 ms)."""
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
            fa, fb = free[i, j - 1], free[i, j]
            if fa and fb:
                if j % 2 == 0:  # between coarse cells (j - 1) // 2 and j // 2
                    cxc[ic, j // 2] += c
                continue
            ja, jb = (j - 1) // 2, j // 2
            if fa:
                if ja != jb and fixed_c[ic, jb]:
                    cxc[ic, jb] += c
                else:
                    ground_c[ic, ja] += 2 * GROUND * c
            elif fb:
                if ja != jb and fixed_c[ic, ja]:
                    cxc[ic, jb] += c
                else:
                    ground_c[ic, jb] += 2 * GROUND * c
    for i in range(ny + 1):
        edge = i == 0 or i == ny
        between = i % 2 == 0  # rows i - 1 and i in coarse rows (i - 1) // 2 and i // 2
        ia, ib = (i - 1) // 2, i // 2
        for j in range(nx):
            c = 0.5 * cy[i, j]
            if c == 0.0:
                continue
            jc = j // 2
            if edge:
                if free[0 if i == 0 else ny - 1, j]:
                    cyc[0 if i == 0 else nyc, jc] += c
                continue
            fa, fb = free[i - 1, j], free[i, j]
            if fa and fb:
                if between:
                    cyc[ib, jc] += c
            elif fa:
                if between and fixed_c[ib, jc]:
                    cyc[ib, jc] += c
                else:
                    ground_c[ia, jc] += 2 * GROUND * c
            elif fb:
                if between and fixed_c[ia, jc]:
                    cyc[ib, jc] += c
                else:
                    ground_c[ib, jc] += 2 * GROUND * c
    if grounded:
        for i in range(ny):
            for j in range(nx):
                if free[i, j]:
                    ground_c[i // 2, j // 2] += 0.5 * ground[i, j]


@numba.njit(cache=True)
def _coarse_masks(free, active, fixed_c, active_c):  # pragma: no cover - compiled
    """A coarse cell is fixed when all its children are (missing children count as fixed),
    active when any child is.  Coarse cells with four children without bounds tests (the 2048^2
    level 9.7 -> 0.5 ms); the last row and column, which may have fewer, with them."""
    ny, nx = free.shape
    nyc, nxc = fixed_c.shape
    for ic in range(nyc):
        i0 = 2 * ic
        start = 0
        if i0 + 1 < ny:
            for jc in range(nx // 2):
                j0 = 2 * jc
                fixed_c[ic, jc] = (free[i0, j0] | free[i0, j0 + 1] | free[i0 + 1, j0] | free[i0 + 1, j0 + 1]) == 0
                active_c[ic, jc] = active[i0, j0] | active[i0, j0 + 1] | active[i0 + 1, j0] | active[i0 + 1, j0 + 1]
            start = nx // 2
        for jc in range(start, nxc):
            all_fixed, any_active = True, False
            for i in range(i0, min(i0 + 2, ny)):
                for j in range(2 * jc, min(2 * jc + 2, nx)):
                    all_fixed &= free[i, j] == 0
                    any_active |= active[i, j]
            fixed_c[ic, jc] = all_fixed
            active_c[ic, jc] = any_active


@numba.njit(cache=True)
def _level_arrays(cx, cy, fixed, ground, active, diag, inv_diag, free, fine, ring_only):  # pragma: no cover - compiled
    """Diagonal (0 on fixed cells), its inverse, the free mask, and on the finest level the active
    mask: free, or fixed with a coupling (Dirichlet, not a no-flux obstacle).  ``ring_only``: the
    diagonal and its inverse on the grid's outer ring of cells only -- a uniform level's kernels compute
    them for every inner cell (:func:`_inner_diag`), so the rest of both arrays is never read, and left
    unwritten it is never faulted in (64 MB at 2048^2)."""
    ny, nx = fixed.shape
    for i in range(ny):
        ring_row = i == 0 or i == ny - 1
        for j in range(nx):
            faces = cx[i, j] + cx[i, j + 1] + cy[i, j] + cy[i + 1, j]
            d = faces if fine else faces + ground[i, j]  # the finest level has no ground (a 1x1 placeholder)
            is_free = (not fixed[i, j]) and d > 0
            free[i, j] = is_free
            if not ring_only or ring_row or j == 0 or j == nx - 1:
                diag[i, j] = d if is_free else 0.0
                inv_diag[i, j] = 1.0 / d if is_free else 0.0
            if fine:
                active[i, j] = is_free or (fixed[i, j] and faces > 0)


def _level_matrix(lv: "_Level", cells: np.ndarray):
    """A level's operator on its free cells ``cells`` (flat indices) as a CSC matrix."""
    import scipy.sparse as sp

    ny, nx = lv.diag.shape
    index = -np.ones(ny * nx, np.int64)
    index[cells] = np.arange(cells.size)
    index = index.reshape(ny, nx)
    rows, cols, vals = [index.ravel()[cells]], [index.ravel()[cells]], [lv.diag.ravel()[cells]]
    for c, a, b in ((lv.cx[:, 1:-1], index[:, :-1], index[:, 1:]), (lv.cy[1:-1, :], index[:-1, :], index[1:, :])):
        both = (a >= 0) & (b >= 0) & (c != 0)
        rows += [a[both], b[both]]
        cols += [b[both], a[both]]
        vals += [-c[both], -c[both]]
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(cells.size,) * 2)


def _regularized(m, lv: "_Level", cells: np.ndarray):
    """``m`` with a tiny diagonal shift: a region without Dirichlet coupling (pure no-flux) is singular."""
    import scipy.sparse as sp

    return (m + 1e-12 * float(lv.diag.ravel()[cells].mean()) * sp.identity(cells.size)).tocsc()


def _sparse_level_lu(lv: "_Level", cells: np.ndarray):
    """Sparse LU of a level's operator on its free cells (singular regions get a tiny diagonal shift)."""
    import scipy.sparse.linalg as spl

    m = _level_matrix(lv, cells)
    try:
        return spl.splu(m)
    except RuntimeError:
        return spl.splu(_regularized(m, lv, cells))


def _algebraic_cycle(lv: "_Level", cells: np.ndarray):
    """One smoothed-aggregation V-cycle (pyamg) for a level's operator: the coarse correction where geometric
    coarsening would merge regions apart and the level is too large to factorize.  Symmetric (symmetric
    Gauss-Seidel before and after), so the V-cycle around it stays a CG preconditioner."""
    import pyamg

    return pyamg.smoothed_aggregation_solver(_regularized(_level_matrix(lv, cells), lv, cells).tocsr()).aspreconditioner(cycle="V")


def _coarsen(lv: "_Level") -> "_Level":
    """The next coarser level."""
    ny, nx = lv.free.shape
    nyc, nxc = (ny + 1) // 2, (nx + 1) // 2
    fixed_c, active_c = np.empty((nyc, nxc), np.bool_), np.empty((nyc, nxc), np.bool_)
    _coarse_masks(lv.free, lv.active, fixed_c, active_c)
    cxc, cyc, ground_c = np.zeros((nyc, nxc + 1)), np.zeros((nyc + 1, nxc)), np.zeros((nyc, nxc))
    _coarsen_faces(lv.cx, lv.cy, lv.free, lv.ground, fixed_c, cxc, cyc, ground_c, lv.grounded)
    _interpolation_weights(lv.free, active_c.astype(np.float64), lv.inv_w, lv.links, cxc, cyc)
    coarse = _level(cxc, cyc, fixed_c, ground_c, active_c)
    lv.transfer = _transfer_runs(lv, coarse)
    return coarse


def _level(cx: np.ndarray, cy: np.ndarray, fixed: np.ndarray, ground: np.ndarray,
           active: np.ndarray | None = None, uniform: tuple[float, float] | None = None) -> _Level:
    """A level's arrays; ``uniform``: the finest level's shared interior conductances (cx, cy), if any."""
    cx, cy = np.ascontiguousarray(cx, dtype=np.float64), np.ascontiguousarray(cy, dtype=np.float64)
    fixed = np.ascontiguousarray(fixed)
    shape = fixed.shape
    diag, inv_diag, free = np.empty(shape), np.empty(shape), np.empty(shape, np.uint8)
    fine = active is None
    active = np.empty(shape, np.bool_) if fine else active
    _level_arrays(cx, cy, fixed, ground, active, diag, inv_diag, free, fine, uniform is not None)
    ptr, runs = _free_runs(free)
    return _Level(cx, cy, diag, inv_diag, free, ground, active, np.empty(shape), np.zeros(shape, np.uint8),
                  ptr, runs, int((runs[:, 1] - runs[:, 0]).sum()), uniform=uniform, grounded=not fine)


def _full_diagonal(lv: _Level) -> None:
    """Write a ring-only finest level's whole diagonal (it became the coarsest, which is factorized)."""
    _level_arrays(lv.cx, lv.cy, lv.free == 0, np.zeros((1, 1)), np.empty(lv.free.shape, np.bool_), lv.diag,
                  lv.inv_diag, np.empty(lv.free.shape, np.uint8), True, False)


@numba.njit(cache=True)
def _all_equal(a):  # pragma: no cover - compiled
    """Whether every element of the 2-d array ``a`` (not empty) equals its first (stops at the first that
    does not; numpy's ``(a == a[0, 0]).all()`` forms the whole comparison first: 0.45 ms a maze band)."""
    first = a[0, 0]
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if a[i, j] != first:
                return False
    return True


@numba.njit(cache=True)
def _split_blocks(cx, cy, free, active):  # pragma: no cover - compiled
    """How many 2x2 blocks (the next coarser cells) hold free cells that are not connected through
    faces inside the block and are kept apart by no-flux cells (not by Dirichlet ones, which the
    coarse ground conductance keeps): coarsening would merge regions apart (two corridors of a maze)."""
    ny, nx = free.shape
    bad = 0
    for ic in range((ny + 1) // 2):
        for jc in range((nx + 1) // 2):
            i0, j0 = 2 * ic, 2 * jc
            right, up = j0 + 1 < nx, i0 + 1 < ny
            # the block's cells 0 (i0, j0), 1 (i0, j0 + 1), 2 (i0 + 1, j0), 3 (i0 + 1, j0 + 1); missing ones are not free
            f0 = free[i0, j0] != 0
            f1 = right and free[i0, j0 + 1] != 0
            f2 = up and free[i0 + 1, j0] != 0
            f3 = right and up and free[i0 + 1, j0 + 1] != 0
            n = int(f0) + int(f1) + int(f2) + int(f3)
            if n < 2:
                continue
            dirichlet = (not f0 and active[i0, j0]) or (right and not f1 and active[i0, j0 + 1]) or \
                (up and not f2 and active[i0 + 1, j0]) or (right and up and not f3 and active[i0 + 1, j0 + 1])
            if dirichlet:
                continue
            # links: 0-1 and 2-3 (x faces), 0-2 and 1-3 (y faces)
            l01 = f0 and f1 and cx[i0, j0 + 1] > 0
            l23 = f2 and f3 and cx[i0 + 1, j0 + 1] > 0
            l02 = f0 and f2 and cy[i0 + 1, j0] > 0
            l13 = f1 and f3 and cy[i0 + 1, j0 + 1] > 0
            links = int(l01) + int(l23) + int(l02) + int(l13)
            if links < n - 1:
                bad += 1  # fewer links than a spanning tree needs (in a 2x2 block, enough links always connect)
    return bad


SPLIT_FRACTION = 0.01  # stop coarsening where more coarse cells than this would merge separated regions
COARSE_DIRECT_MAX = 65_536  # ... and factorize that level by sparse LU if it is at most this large, else correct it by AMG
DENSE_COARSE_MAX = 100  # coarsest levels up to this many free cells are inverted densely (no scipy call per cycle)
SLOW_COARSE = 16_384  # a factorized coarse level larger than this is logged as a warning (a slower path)


_WARNED: set[str] = set()


def _warn_once(message: str, key: str) -> None:
    """``message`` as a warning the first time per process for ``key`` (a rescaled solve builds a hierarchy per
    sub-domain: one line, not hundreds), at DEBUG after that."""
    (log.debug if key in _WARNED else log.warning)(message)
    _WARNED.add(key)


class MultigridPreconditioner:
    """Symmetric V-cycle for the correction equation of a :class:`GridProblem`: ``smoothing`` red-black
    sweeps before and after the coarse correction, two at a time in one pass (:func:`_sweep2_py`; an
    odd count's last one by :func:`_sweep_py`, compiled on first use), the coarse correction added in
    the first pair's pass after it (by :func:`_prolong_add_py` only with fewer than two sweeps a side)."""

    def __init__(self, problem: GridProblem, smoothing: int = 2):
        self.smoothing = smoothing
        inner_x, inner_y = problem.cx[:, 1:-1], problem.cy[1:-1, :]
        uniform = None
        if inner_x.size and inner_y.size and _all_equal(inner_x) and _all_equal(inner_y):
            uniform = (float(inner_x.flat[0]), float(inner_y.flat[0]))
        self.levels = [_level(problem.cx, problem.cy, problem.fixed, np.zeros((1, 1)), uniform=uniform)]  # no ground
        coarsest = _COARSEST_CELLS[problem.fixed.size >= 1 << 16]
        self.stopped_at_split = False
        while self.levels[-1].free.size > coarsest and min(self.levels[-1].free.shape) > 2:
            lv = self.levels[-1]
            n_free = int(lv.free.sum())
            if _split_blocks(lv.cx, lv.cy, lv.free, lv.active) > SPLIT_FRACTION * max(n_free // 4, 1):
                self.stopped_at_split = True  # geometric coarsening would join separate corridors: solve here
                break
            self.levels.append(_coarsen(lv))
        if len(self.levels) == 1 and uniform is not None:
            _full_diagonal(self.levels[0])  # the finest level is the coarsest too: its matrix reads every cell
        self._coarse_inverse()
        if self.stopped_at_split and self._coarse_cells.size > SLOW_COARSE:
            how = ("factorized by sparse LU (memory grows with it)" if self._coarse_amg is None else
                   "corrected by algebraic multigrid (pyamg smoothed aggregation, whose setup is slower than the "
                   "geometric levels)")
            _warn_once(f"multigrid: coarsening stopped at a {self.levels[-1].free.shape[1]}x{self.levels[-1].free.shape[0]} "
                       f"level ({self._coarse_cells.size} free cells) because coarser cells would merge regions "
                       f"separated by walls thinner than its cells; that level is {how}", how)
        self._r = [np.zeros(lv.diag.shape) for lv in self.levels]
        self._f = [None] + [np.empty(lv.diag.shape) for lv in self.levels[1:]]  # read on free cells only, after the restriction writes them
        self._e = [np.zeros(lv.diag.shape) for lv in self.levels]

    def _coarse_inverse(self) -> None:
        lv = self.levels[-1]
        ny, nx = lv.diag.shape
        cells = np.flatnonzero(lv.free.ravel())
        self._coarse_cells = cells
        self._coarse_lu = self._coarse_amg = None
        if cells.size > COARSE_DIRECT_MAX:  # stopped at a split of a large level: one AMG cycle, not a factorization
            self._coarse_amg = _algebraic_cycle(lv, cells)
            return
        if cells.size > DENSE_COARSE_MAX:  # sparse LU: 0.5-1 ms, against 1.5-6.5 ms for the dense inverse of the
            # 130-233-cell coarsest levels of the 980^2 maze's bands (a solve costs 10-16 us a cycle either way)
            self._coarse_lu = _sparse_level_lu(lv, cells)
            return
        a = np.zeros((ny * nx, ny * nx))
        idx = np.arange(ny * nx).reshape(ny, nx)
        a[idx.ravel(), idx.ravel()] = lv.diag.ravel()
        for c, p, q in ((lv.cx[:, 1:-1], idx[:, :-1], idx[:, 1:]), (lv.cy[1:-1, :], idx[:-1, :], idx[1:, :])):
            a[p.ravel(), q.ravel()] -= c.ravel()
            a[q.ravel(), p.ravel()] -= c.ravel()
        a = a[np.ix_(cells, cells)]
        try:  # SPD unless a coarse region lost every Dirichlet coupling; then the pseudo-inverse
            l_inv = np.linalg.inv(np.linalg.cholesky(a))  # a^-1 = L^-T L^-1 (numpy: no scipy call overhead)
            self._coarse_pinv = l_inv.T @ l_inv
        except np.linalg.LinAlgError:
            self._coarse_pinv = np.linalg.pinv(a, hermitian=True)

    def _cycle(self, k: int, f: np.ndarray) -> np.ndarray:
        lv, e = self.levels[k], self._e[k]
        if k == len(self.levels) - 1:
            e.fill(0.0)
            rhs = f.ravel()[self._coarse_cells]
            if self._coarse_amg is not None:
                e.ravel()[self._coarse_cells] = self._coarse_amg.matvec(rhs)
            elif self._coarse_lu is not None:
                e.ravel()[self._coarse_cells] = self._coarse_lu.solve(rhs)
            else:
                e.ravel()[self._coarse_cells] = self._coarse_pinv @ rhs
            return e
        sweep, residual, _, prolong, cx, cy, sweep2 = lv.kernels
        parts = lv.parts
        nxt = self.levels[k + 1]
        fc = self._f[k + 1]

        transfer = lv.transfer

        def smooth(first: int, zero: bool, ec: np.ndarray | None = None) -> None:
            """``smoothing`` sweeps, two at a time in one pass; after adding the correction ``ec`` (fused into
            the first pair's pass)."""
            if ec is not None and self.smoothing < 2:
                prolong(ec, e, lv.inv_w, lv.links, *transfer[:4], parts)
            for n in range(self.smoothing // 2):
                fuse = ec is not None and n == 0
                sweep2(e, f, cx, cy, lv.inv_diag, first, zero and n == 0, lv.ptr, lv.runs, parts,
                       ec if fuse else e, lv.inv_w, lv.links, *transfer[:4], fuse)
            if self.smoothing % 2:
                sweep(e, f, cx, cy, lv.inv_diag, first, zero and self.smoothing == 1, lv.ptr, lv.runs, parts)

        smooth(0, True)  # the first sweep from e = 0: no fill
        r = self._r[k]
        residual(e, f, cx, cy, lv.diag, r, lv.ptr, lv.runs, parts)
        nxt.kernels[2](r, fc, lv.inv_w, lv.links, *transfer[4:], nxt.parts)
        smooth(1, False, self._cycle(k + 1, fc))
        return e

    @property
    def fine_residual_buffer(self) -> np.ndarray:
        """The finest level's residual array, overwritten by every :meth:`apply` (0 on fixed cells)."""
        return self._r[0]

    def apply(self, r: np.ndarray) -> np.ndarray:
        """Approximate ``A_ff^{-1} r`` (r zero on fixed cells); returns an internal buffer."""
        return self._cycle(0, r)

    def residual(self, e: np.ndarray, f: "np.ndarray | float", out: np.ndarray) -> float:
        """``out = f - A_ff e`` on the free cells of the finest level (``out`` is left as it is on fixed
        cells; ``f`` an array or 0.0); returns sum e out over them."""
        lv = self.levels[0]
        kernels = lv.kernels
        return kernels[1](e, f, kernels[4], kernels[5], lv.diag, out, lv.ptr, lv.runs, lv.parts)


@dataclass(frozen=True)
class SolveInfo:
    """How a solve went: iterations, relative residual ||b - A u|| / ||b||, wall time."""

    iterations: int
    residual: float
    seconds: float
    method: str = "gmg-pcg"
    note: str = ""  # e.g. how many rescaled stages a flat Dirichlet field needed
    solves: int = 1  # linear solves behind ``iterations`` (rescaled sub-domain solves)


def _fixed_values(problem: GridProblem) -> np.ndarray:
    """The fixed values with 0 on the other cells: ``problem.values`` itself where it is 0 there already (the
    problems the solvers build), else a copy (:meth:`GridProblem.initial`); one grid array fewer to fault in."""
    v = problem.values
    if v.dtype == np.float64 and v.flags.c_contiguous and not np.any(v, where=~problem.fixed):
        return v
    return problem.initial()


def _load(problem: GridProblem, mg: MultigridPreconditioner, u0: np.ndarray) -> np.ndarray:
    """b of ``A_ff u_f = b``: couplings of free cells to fixed values (``u0``, 0 on the other cells) and to
    the edge ghosts."""
    b = np.zeros(u0.shape)
    mg.residual(u0, 0.0, b)  # the stencil reads fixed neighbours' values
    g = problem.edge_values()
    b[:, 0] += problem.cx[:, 0] * g["left"]
    b[:, -1] += problem.cx[:, -1] * g["right"]
    b[0, :] += problem.cy[0, :] * g["bottom"]
    b[-1, :] += problem.cy[-1, :] * g["top"]
    b[mg.levels[0].free == 0] = 0.0
    return b


TRUE_SLACK = 10.0  # CG restarts from its iterate when the recomputed residual is above this many times the tolerance
MAX_RESTARTS = 3


def solve_multigrid(problem: GridProblem, tol: float = 1e-8, x0: np.ndarray | None = None,
                    max_iter: int = 200, overwrite_x0: bool = False) -> tuple[np.ndarray, SolveInfo]:
    """Solve ``problem`` to relative residual ``tol`` by GMG-preconditioned CG (warm start ``x0``; with
    ``overwrite_x0`` a float64 C-contiguous ``x0`` becomes the solution, so no grid array is copied)."""
    t0 = time.perf_counter()
    mg = MultigridPreconditioner(problem)
    lv = mg.levels[0]
    k = int(lv.parallel)
    runs = (lv.ptr, lv.runs, lv.parts)
    _step, _dot, _advance = _STEP[k], _DOT[k], _ADVANCE[k]
    free = lv.free.view(np.bool_)
    u0 = _fixed_values(problem)
    b = _load(problem, mg, u0)
    b_norm = float(np.sqrt(_dot(b, b, *runs))) or 1.0
    if x0 is None:
        x = np.zeros(b.shape)
    elif overwrite_x0 and x0.dtype == np.float64 and x0.flags.c_contiguous and x0.shape == b.shape:
        x = x0
        np.copyto(x, 0.0, where=~free)  # 0 off the free cells, in place
    else:
        x = np.where(free, x0, 0.0)
    r, p = np.zeros(b.shape), None
    q = mg.fine_residual_buffer  # dead while a V-cycle runs, so the two share it (one grid array less to touch)
    it = restarts = 0
    while True:
        mg.residual(x, b, r)  # every vector is 0 on fixed cells: the kernels visit only free ones
        z = mg.apply(r)
        if p is None:
            p = z.copy()
        else:
            np.copyto(p, z)
        rz = _dot(r, z, *runs)
        res = float(np.sqrt(_dot(r, r, *runs))) / b_norm
        while res > tol and it < max_iter:
            alpha = -rz / mg.residual(p, 0.0, q)  # q = -A p, and p q
            res = float(np.sqrt(_step(r, q, alpha, *runs))) / b_norm
            it += 1
            if res <= tol:
                x += np.multiply(p, alpha, out=q)  # the last step's iterate update (p is 0 on fixed cells, as x is)
                break
            z = mg.apply(r)
            rz_new = _dot(r, z, *runs)
            _advance(x, p, z, alpha, rz_new / rz, *runs)
            rz = rz_new
        if res > tol:  # max_iter reached: a field that is not the solution is an error, not a result
            raise FieldError(f"multigrid: no convergence on the {b.shape[1]}x{b.shape[0]} grid ({lv.cells} free cells) after "
                             f"{it} CG iterations: relative residual {res:.1e} above the tolerance {tol:g} (solver.tol); "
                             "backend: direct solves grids up to a few 100 000 cells exactly")
        mg.residual(x, b, q)
        true = float(np.sqrt(_dot(q, q, *runs))) / b_norm
        if true <= TRUE_SLACK * tol or restarts == MAX_RESTARTS:
            break
        # the recursive residual drifted from the true one (roundoff from a start whose residual was far
        # above ||b||, e.g. a poor initial guess): restart from x with the true residual
        restarts += 1
        log.debug("multigrid: true residual %.1e against the recursive %.1e: restart %d", true, res, restarts)
    if true > TRUE_SLACK * tol:
        raise FieldError(f"multigrid: on the {b.shape[1]}x{b.shape[0]} grid ({lv.cells} free cells) the relative residual "
                         f"stays at {true:.1e}, above the tolerance {tol:g} (solver.tol), after {restarts} restarts "
                         f"({it} CG iterations): the tolerance is below what double precision resolves on this problem")
    np.copyto(x, problem.values, where=problem.fixed)  # the fixed values, in place (x is 0 there until now)
    return x, SolveInfo(it, true, time.perf_counter() - t0)
