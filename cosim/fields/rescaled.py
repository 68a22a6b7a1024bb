"""Dirichlet HPF guidance everywhere at multigrid speed: log U by rescaled sub-domain solves.

In a maze U = 1 - V decays exponentially along corridors (1e-80 and below), and an
iterative solve to relative residual ``tol`` resolves U only down to about ``1e-3 tol``:
below that its guidance is flat.  Rescaling per sub-domain resolves all of it:

1. Solve A U = b (the discrete Laplace equation of the HPF, U = 0 on walls, 1 at X_T).
   Accept every free cell whose U >= theta (``theta = ACCEPT_MARGIN x`` the resolved
   level, or every cell above ``1e-250`` for a direct solve).
2. The cells left form sub-domains Omega_k (4-connected components).  On each, U
   solves the same Laplace equation with Dirichlet data on its boundary: the accepted
   neighbours' U.  Write U = s_k W on Omega_k with s_k the largest of those data, so W's
   data are <= 1, solve for W by the same solver, accept W >= theta, and repeat on what
   is left.  log U = log s_k + log W is kept in the log domain: it never underflows.  Small
   sub-domains (pockets behind obstacles) are solved all at once by one sparse LU, each with
   its own s_k: they are uncoupled, so one factorization serves them all.
3. A stage need not solve all of Omega_k: only a band of cells within ``depth``
   (4-neighbour steps) of its interface, with W = 0 on the band's far side (the cut).
   By the maximum principle the truncated W~ <= W, and W - W~ is bounded by the true W
   on the cut, which in a maze has decayed by many orders; a cell is accepted only where
   W~ >= ``CUT_MARGIN`` x the largest W~ next to the cut as well, so the cut's error
   stays below ~1/CUT_MARGIN relative.  ``depth`` adapts (``BAND_FACTOR`` x the depth accepted in
   the last stage -- for the first, whole-grid stage, the steps from the target -- doubled
   when a band is accepted through), so the total work is a few full solves however long the
   maze, and an open map whose U decays slowly needs no band at all.  On a large grid whose free
   cells lie mostly (``FIRST_CUT``) beyond ``FIRST_DEPTH`` x sqrt(free cells) steps of the data
   -- a maze -- the first stage is such a band too: a whole-grid first stage of the 980^2 maze
   accepted 7 % of it at the cost of a full solve (0.6 -> 0.3 s measured).

Why this is the harmonic field: each stage solves the discrete Laplace equation of the
full problem restricted to Omega_k with the exact interface condition (the values of its
neighbours), so the stages together solve A U = b.  Errors do not grow from stage to
stage: by the discrete maximum principle W at any cell of Omega_k is a convex
combination of its boundary data (harmonic measure), so a relative error epsilon of the
data gives a relative error of at most epsilon in Omega_k, and each stage adds the
``floor / theta`` relative error of its own solve.  A relative error epsilon of U is an
absolute error epsilon of log U, so the direction of grad log U -- the direction of the
harmonic field's streamlines, -grad V = U grad log U (eq 2) -- is reproduced wherever
|grad log U| h >> epsilon, i.e. in every free cell.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable

import numba
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from .errors import FieldError
from .multigrid import _free_runs
from .problem import GridProblem

log = logging.getLogger(__name__)

CUT_MARGIN = 1e6  # accept cells at least this far above the truncated solution next to the band's cut
MIN_DEPTH = 32  # smallest band depth (cells)
FIRST_DEPTH = 1.2  # the first stage's band: this many times sqrt(free cells) steps from the data (a square's diagonal and more)
FIRST_CUT = 0.5  # ... unless that leaves less than this fraction of the free cells out: then the whole grid (a maze: 82 %, the cluttered 2048^2 map: 26 %, where the band made 4 stages of 3)
FIRST_BAND_MIN = 65_536  # ... and only from this many free cells (smaller grids: one whole-grid solve is cheap)
BAND_FACTOR = 1.8  # band depth over the depth the last stage accepted (a stage accepts ~10 orders, the cut needs 6 more)
ACCEPT_MARGIN = 1e4  # accept cells at least this far above the level a solve resolves (relative error <= 1e-4)
DIRECT_FLOOR = 1e-250  # a direct solve is componentwise accurate down to underflow; accept above this
MAX_STAGES = 10_000
PROGRESS_AFTER = 2.0  # seconds: longer solves log their progress at INFO (else DEBUG)


@dataclass(frozen=True)
class StageInfo:
    """How the rescaled solve went."""

    stages: int  # sequential rounds (the first is the whole grid)
    solves: int  # sub-domain solves over all rounds
    iterations: int  # multigrid iterations over all solves
    residual: float  # worst relative residual of a sub-domain solve
    seconds: float


@numba.njit(cache=True)
def _steps(mask, seeds, limit):  # pragma: no cover - compiled
    """4-neighbour steps from ``seeds`` within ``mask`` (breadth-first), ``limit + 1`` beyond ``limit``.
    The queue holds rows and columns apart (no division per cell: the 980^2 maze 8.0 -> 5.6 ms, the 2048^2
    cluttered map 76 -> 73 ms)."""
    ny, nx = mask.shape
    dist = np.full((ny, nx), limit + 1, np.int32)  # 32-bit: half the memory to touch (grids below 2^31 cells)
    qi, qj = np.empty(ny * nx, np.int32), np.empty(ny * nx, np.int32)
    head = tail = 0
    for i in range(ny):
        for j in range(nx):
            if seeds[i, j]:
                dist[i, j] = 0
                qi[tail] = i
                qj[tail] = j
                tail += 1
    while head < tail:  # the four neighbours written out: an inlined helper for them compiled 10x slower
        i, j = qi[head], qj[head]
        head += 1
        d = dist[i, j] + 1
        if d > limit:
            continue
        if i + 1 < ny and mask[i + 1, j] and dist[i + 1, j] > d:
            dist[i + 1, j] = d
            qi[tail] = i + 1
            qj[tail] = j
            tail += 1
        if i > 0 and mask[i - 1, j] and dist[i - 1, j] > d:
            dist[i - 1, j] = d
            qi[tail] = i - 1
            qj[tail] = j
            tail += 1
        if j + 1 < nx and mask[i, j + 1] and dist[i, j + 1] > d:
            dist[i, j + 1] = d
            qi[tail] = i
            qj[tail] = j + 1
            tail += 1
        if j > 0 and mask[i, j - 1] and dist[i, j - 1] > d:
            dist[i, j - 1] = d
            qi[tail] = i
            qj[tail] = j - 1
            tail += 1
    return dist


@numba.njit(cache=True)
def _root(parent, k):  # pragma: no cover - compiled
    while parent[k] != k:
        parent[k] = parent[parent[k]]
        k = parent[k]
    return k


@numba.njit(cache=True)
def _components(todo):  # pragma: no cover - compiled
    """4-connected components of ``todo``: labels (1, 2, ... in raster order of their first cell, 0 off
    ``todo``: the numbering of ``scipy.ndimage.label``), and per label its size and bounding box
    (size, first row, last row + 1, first column, last column + 1; row 0 unused).  The cells are
    taken as runs along rows, joined where runs of adjacent rows overlap (union-find): one pass
    over the grid, then work in proportion to the runs (label + bincount + find_objects took 12 ms
    a stage at 980^2, a breadth-first search 27 ms)."""
    ny, nx = todo.shape
    ptr, runs = _free_runs(todo)
    n = runs.shape[0]
    parent = np.arange(n)
    for i in range(1, ny):  # join the runs of row i with the overlapping runs of row i - 1
        p, q = ptr[i - 1], ptr[i]
        while p < ptr[i] and q < ptr[i + 1]:
            if runs[p, 1] > runs[q, 0] and runs[q, 1] > runs[p, 0]:
                a, b = _root(parent, p), _root(parent, q)
                if a != b:
                    parent[max(a, b)] = min(a, b)  # the root is a component's first run (raster order)
            if runs[p, 1] < runs[q, 1]:
                p += 1
            else:
                q += 1
    label_of = np.zeros(n, np.int32)
    count = 0
    for k in range(n):  # roots come first in raster order: number them as they appear
        r = _root(parent, k)
        if r == k:
            count += 1
            label_of[k] = count
        else:
            label_of[k] = label_of[r]
    labels = np.zeros((ny, nx), np.int32)
    boxes = np.zeros((count + 1, 5), np.int64)
    boxes[:, 1] = boxes[:, 3] = np.iinfo(np.int64).max
    for i in range(ny):
        for k in range(ptr[i], ptr[i + 1]):
            c, a, b = label_of[k], runs[k, 0], runs[k, 1]
            labels[i, a:b] = c
            boxes[c, 0] += b - a
            boxes[c, 1] = min(boxes[c, 1], i)
            boxes[c, 2] = i + 1
            boxes[c, 3] = min(boxes[c, 3], a)
            boxes[c, 4] = max(boxes[c, 4], b)
    boxes[0, 1:] = 0
    return labels, boxes


@numba.njit(cache=True)
def _interface(mask, known):  # pragma: no cover - compiled
    """The interface of region ``mask``: the cells outside it next to it (4-neighbours) whose ``known``
    value is finite (its Dirichlet data), and the region's cells next to those (where the steps from the
    interface start).  One pass: numpy took five over the box (``~mask & dilate(mask) & isfinite``, then
    ``mask & dilate(data)``)."""
    ny, nx = mask.shape
    data, seeds = np.zeros((ny, nx), np.bool_), np.zeros((ny, nx), np.bool_)
    for i in range(ny):
        for j in range(nx):
            if not mask[i, j]:
                continue
            for a, b in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)):
                if 0 <= a < ny and 0 <= b < nx and not mask[a, b] and np.isfinite(known[a, b]):
                    data[a, b] = True
                    seeds[i, j] = True
    return data, seeds


@numba.njit(cache=True)
def _unknown(fixed, log_u):  # pragma: no cover - compiled
    """Free cells whose log U is not known yet (not finite), in one pass."""
    out = np.empty(fixed.shape, np.bool_)
    f, v, o = fixed.ravel(), log_u.ravel(), out.ravel()
    for k in range(f.size):
        o[k] = not f[k] and not np.isfinite(v[k])
    return out


def _dilate4(mask: np.ndarray) -> np.ndarray:
    """``mask`` grown by one 4-neighbour step."""
    out = mask.copy()
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    return out


@dataclass
class _Piece:
    problem: GridProblem
    box: tuple[slice, slice]
    log_s: float
    near_cut: np.ndarray | None  # band cells next to the cut (None: the band is the whole region)
    dist: np.ndarray | None  # steps from the interface
    x0: np.ndarray | None = None  # initial guess: the last stage's unaccepted but resolved W, rescaled


def _grow(box: tuple[slice, slice], shape: tuple[int, int], mask: np.ndarray | None = None) -> tuple[slice, slice]:
    if mask is not None:
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        box = (slice(box[0].start + rows[0], box[0].start + rows[-1] + 1),
               slice(box[1].start + cols[0], box[1].start + cols[-1] + 1))
    return (slice(max(box[0].start - 1, 0), min(box[0].stop + 1, shape[0])),
            slice(max(box[1].start - 1, 0), min(box[1].stop + 1, shape[1])))


def rescaled(values: np.ndarray, log_s: float) -> np.ndarray:
    """values / exp(log_s) without forming exp(-log_s), which overflows below U = 1e-308 (a wall's
    0 stays 0 however small the scale)."""
    out = np.zeros(values.shape)
    nz = values != 0
    out[nz] = np.sign(values[nz]) * np.exp(np.log(np.abs(values[nz])) - log_s)
    return out


def _piece(problem: GridProblem, log_u: np.ndarray, labels: np.ndarray, k: int, box: tuple[slice, slice],
           depth: int, guess: np.ndarray | None) -> _Piece:
    """The band of component ``k`` within ``depth`` steps of its interface, cropped, with Dirichlet data
    from ``log_u`` on the interface and 0 on the cut, and an initial guess from ``guess`` (log U)."""
    ny, nx = problem.shape
    rs, cs = _grow(box, (ny, nx))
    mask = labels[rs, cs] == k
    known = log_u[rs, cs]
    data, seeds = _interface(mask, known)  # the interface: known 4-neighbours
    if not data.any():  # cannot happen for cells connected to the target; guard against a silent zero
        raise FieldError(f"rescaled solve: a region of {int(mask.sum())} cells has no known neighbour")
    dist = _steps(mask, seeds, depth)
    band = mask & (dist <= depth)
    near_cut = None
    if not band.all() or (mask & ~band).any():
        cut = mask & ~band
        if cut.any():
            near_cut = band & _dilate4(cut)
            rs2, cs2 = _grow((rs, cs), (ny, nx), band)
            off = (slice(rs2.start - rs.start, rs2.stop - rs.start), slice(cs2.start - cs.start, cs2.stop - cs.start))
            rs, cs = rs2, cs2
            band, data, near_cut, dist, known = band[off], data[off], near_cut[off], dist[off], known[off]
    log_s = float(known[data].max())
    values = np.zeros(data.shape)
    values[data] = np.exp(known[data] - log_s)
    g = problem.edge_values()
    ghost = {"left": rescaled(g["left"][rs], log_s) if cs.start == 0 else np.zeros(rs.stop - rs.start),
             "right": rescaled(g["right"][rs], log_s) if cs.stop == nx else np.zeros(rs.stop - rs.start),
             "bottom": rescaled(g["bottom"][cs], log_s) if rs.start == 0 else np.zeros(cs.stop - cs.start),
             "top": rescaled(g["top"][cs], log_s) if rs.stop == ny else np.zeros(cs.stop - cs.start)}
    local = GridProblem(problem.cx[rs, cs.start:cs.stop + 1], problem.cy[rs.start:rs.stop + 1, cs], ~band,
                        values, np.zeros(band.shape, bool), ghost)
    x0 = None
    if guess is not None:
        g0 = guess[rs, cs]
        seeded = band & np.isfinite(g0)
        if seeded.any():
            x0 = np.zeros(band.shape)
            # at most 1, the largest datum (maximum principle): a guess left from a stage solved at a higher scale can
            # be noise far above this band's data (next to a pocket solved exactly down to 1e-40), and a start whose
            # residual is far above ||b|| costs CG its accuracy
            x0[seeded] = np.exp(np.minimum(g0[seeded].astype(np.float64) - log_s, 0.0))
    return _Piece(local, (rs, cs), log_s, near_cut, dist, x0)


def _split(problem: GridProblem, log_u: np.ndarray, todo: np.ndarray, depth: int, guess: np.ndarray | None,
           direct_cells: int) -> tuple[list[_Piece], tuple[np.ndarray, np.ndarray, np.ndarray] | None, int]:
    """The next stage: a band piece per sub-domain (4-connected component of ``todo``) larger than
    ``direct_cells``, the cells (rows, columns, labels) of the smaller ones (None if none), and how many
    sub-domains there are."""
    labels, boxes = _components(todo)
    pieces, small = [], []
    for k in range(1, boxes.shape[0]):
        size, r0, r1, c0, c1 = boxes[k]
        sl = (slice(int(r0), int(r1)), slice(int(c0), int(c1)))
        if size > direct_cells:
            pieces.append(_piece(problem, log_u, labels, k, sl, depth, guess))
        else:
            i, j = np.nonzero(labels[sl] == k)
            small.append((i + sl[0].start, j + sl[1].start, np.full(i.size, k)))
    return pieces, (tuple(np.concatenate(a) for a in zip(*small)) if small else None), boxes.shape[0] - 1


SolveFn = Callable[[GridProblem, "np.ndarray | None"], tuple[np.ndarray, object, float]]  # -> (u, info, resolved level)
GUESS_MARGIN = 0.1  # unaccepted cells above this fraction of the resolved level seed the next stage's initial guess
# (10 -> 0.1: 12 % fewer multigrid iterations on the maze at 98, 196 and 980 cells per side; the worst log U error
# against sparse LU over those 3.2e-4 -> 1.9e-4)


def _solve_small(problem: GridProblem, log_u: np.ndarray, ii: np.ndarray, jj: np.ndarray, k: np.ndarray) -> np.ndarray:
    """log U at the cells (ii, jj) of small sub-domains (labels k), all by one sparse LU: each scaled by its
    own largest Dirichlet datum (they are uncoupled, so the scales do not mix); LU of this M-matrix is
    componentwise accurate (-inf below DIRECT_FLOOR).  A stage of the cluttered 2048^2 map leaves ~250
    such pockets of 1-1000 cells: one factorization instead of a GridProblem each."""
    ny, nx = problem.shape
    n = ii.size
    flat = ii * nx + jj
    order = np.argsort(flat)
    g = problem.edge_values()
    with np.errstate(divide="ignore"):
        log_g = {side: np.log(np.abs(v)) for side, v in g.items()}
    # the four faces of each cell: (conductance, index of the neighbour if it is an unknown else -1, log datum)
    faces = []
    for di, dj, c, side, along in ((0, -1, problem.cx[ii, jj], "left", ii), (0, 1, problem.cx[ii, jj + 1], "right", ii),
                                   (-1, 0, problem.cy[ii, jj], "bottom", jj), (1, 0, problem.cy[ii + 1, jj], "top", jj)):
        a, b = ii + di, jj + dj
        inside = (a >= 0) & (a < ny) & (b >= 0) & (b < nx)
        ac, bc = np.clip(a, 0, ny - 1), np.clip(b, 0, nx - 1)
        at = np.minimum(np.searchsorted(flat, ac * nx + bc, sorter=order), n - 1)
        nb = np.where(inside & (flat[order[at]] == ac * nx + bc), order[at], -1)
        datum = np.where(inside, log_u[ac, bc], log_g[side][along])
        faces.append((c, nb, np.where(nb >= 0, -np.inf, datum)))  # a neighbour in the batch is an unknown
    k = np.unique(k, return_inverse=True)[1]  # the sub-domains numbered 0 .. m - 1
    log_s = np.full(int(k.max()) + 1, -np.inf)
    for c, _, datum in faces:
        np.maximum.at(log_s, k, np.where(c != 0, datum, -np.inf))
    if not np.isfinite(log_s).all():
        bad = int(np.flatnonzero(~np.isfinite(log_s))[0])
        raise FieldError(f"rescaled solve: a region of {int((k == bad).sum())} cells has no known neighbour")
    diag = sum(c for c, _, _ in faces)
    rhs = sum(np.where(np.isfinite(d), c * np.exp(np.where(np.isfinite(d), d - log_s[k], 0.0)), 0.0) for c, _, d in faces)
    rows = [np.arange(n)] + [np.flatnonzero(nb >= 0) for _, nb, _ in faces]
    cols = [np.arange(n)] + [nb[nb >= 0] for _, nb, _ in faces]
    vals = [diag] + [-c[nb >= 0] for c, nb, _ in faces]
    a_mat = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    u = spl.splu(a_mat).solve(rhs)
    out = np.full(n, -np.inf)
    ok = u >= DIRECT_FLOOR
    out[ok] = log_s[k[ok]] + np.log(u[ok])
    return out


def solve_log_u(problem: GridProblem, solve_piece: SolveFn, direct_cells: int = 0) -> tuple[np.ndarray, StageInfo]:
    """log U (-inf on walls) of a Dirichlet-type ``problem`` by rescaled sub-domain solves.

    ``solve_piece(p, x0)`` returns ``(u, info, floor)``: the solution of ``p`` (an iterative solver
    starting from ``x0``, None or an array), its SolveInfo and the level of u below which it is not
    resolved (0 for a direct solve).  A stage's band overlaps the last one's unaccepted part, whose
    resolved values start the next solve closer to its answer (fewer iterations, same tolerance).
    Sub-domains of at most ``direct_cells`` free cells are solved together by one sparse LU
    (:func:`_solve_small`).
    """
    t0 = time.perf_counter()
    log_u = np.full(problem.shape, -np.inf)
    known = problem.fixed & (problem.values > 0)
    log_u[known] = np.log(problem.values[known])
    free = ~problem.fixed
    # log U of resolved but unaccepted cells: the next initial guess, allocated when the first stage has solved
    # (not beside its multigrid) and in single precision (a guess to ~1e-4 relative, log U to 1e-7 is plenty)
    guess = None
    n_free = int(free.sum())
    depth = max(MIN_DEPTH, int(FIRST_DEPTH * np.sqrt(n_free)))
    # steps from the data of the first stage: how deep it reaches sets the next band's depth
    first = _steps(free, _interface(free, log_u)[1], free.size)
    ghosts = any(np.any(v) for v in problem.edge_values().values())
    far = int((first > depth)[free].sum())
    if n_free < FIRST_BAND_MIN or ghosts or far < FIRST_CUT * n_free or (first > free.size)[free].any():
        # small, fed by edge data, or (nearly) everything is near the data: the whole grid
        pieces = [_Piece(problem, (slice(None), slice(None)), 0.0, None, first)]
        batch = None
    else:  # a long maze: the first stage is a band around the data, as the later ones
        pieces, batch, _ = _split(problem, log_u, free, depth, None, direct_cells)
    del first, free  # the whole-grid piece keeps its steps while it is solved, not after
    stages = solves = iterations = 0
    worst = 0.0
    while pieces or batch is not None:
        stages += 1
        if stages > MAX_STAGES:
            raise FieldError(f"rescaled solve: no progress after {MAX_STAGES} stages")
        reached, through = 0, False
        if batch is not None:
            log_u[batch[0], batch[1]] = _solve_small(problem, log_u, *batch)  # todo cells: -inf before, and below the floor
            solves += 1
            iterations += 1
        for k in range(len(pieces)):
            pc, pieces[k] = pieces[k], None  # a solved piece's arrays go when it is done (its x0 becomes u)
            u, info, floor = solve_piece(pc.problem, pc.x0)
            solves += 1
            iterations += info.iterations
            worst = max(worst, info.residual)
            free = ~pc.problem.fixed
            theta = ACCEPT_MARGIN * floor if floor > 0 else DIRECT_FLOOR
            cut_limited = False
            if pc.near_cut is not None:
                at_cut = CUT_MARGIN * float(u[pc.near_cut].max(initial=0.0))
                cut_limited = at_cut > theta
                theta = max(theta, at_cut)
            ok = free & (u >= theta)
            if not ok.any() and not cut_limited:
                theta = 0.5 * float(u[free].max(initial=0.0))  # always progress: the best-resolved cells
                ok = free & (u >= theta) & (u > 0)
                if not ok.any():
                    raise FieldError("rescaled solve: a sub-domain solve returned no positive U")
            sub = log_u[pc.box]
            sub[ok] = pc.log_s + np.log(u[ok])
            seed = free & ~ok & (u > GUESS_MARGIN * floor)
            if guess is None:
                guess = np.full(problem.shape, -np.inf, np.float32)
            guess[pc.box][seed] = pc.log_s + np.log(u[seed])
            through |= cut_limited
            if pc.dist is not None and ok.any():
                reached = max(reached, int(pc.dist[ok].max()))
            del u, ok, seed, free, pc  # not beside the next piece's solve
        todo = _unknown(problem.fixed, log_u)
        depth = max(MIN_DEPTH, int(BAND_FACTOR * reached), 2 * depth if through else 0)
        log.debug("rescaled solve: stage %d reached %d steps, next depth %d", stages, reached, depth)
        pieces, batch = [], None
        if todo.any():
            pieces, batch, regions = _split(problem, log_u, todo, depth, guess, direct_cells)
            elapsed = time.perf_counter() - t0
            (log.info if elapsed > PROGRESS_AFTER else log.debug)(
                "rescaled solve: stage %d done after %.1f s, %d of %d free cells left in %d sub-domains",
                stages, elapsed, int(todo.sum()), n_free, regions)
    return log_u, StageInfo(stages, solves, iterations, worst, time.perf_counter() - t0)
