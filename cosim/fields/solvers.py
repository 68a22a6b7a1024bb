"""The BVP variants of paper section 2.1 on a :class:`Workspace` grid.

- ``dirichlet``: the classic HPF, walls and obstacles V = 1, target V = 0.  Solved as
  U = 1 - V (U = 0 on walls, 1 at the target) so that the exponentially small
  values of U far from the target keep their relative precision (see ``log_u``).
- ``neumann`` (eq 1): dV/dn = 0 on walls and obstacles, V(X_S) = 1, V(X_T) = 0.
- ``oriented`` (eq 3): eq 1 plus V(X_T + eps h) = 1.
- ``gamma`` (eq 6): div(gamma grad V) = 0, V(X_S) = 1, V(X_T) = 0, gamma = 0 forbidden;
  the paper states no wall condition, so walls are no-flux as in eq 1.
- ``directional`` (eq 4-5): Dirichlet walls as the classic HPF, with the
  conductivity sigma of eq 5 in Omega'; see :mod:`cosim.fields.directional`.

Backends: ``direct`` (sparse LU), ``multigrid`` (GMG-PCG to ``tol``) and ``auto``
(direct up to ``DIRECT_LIMIT`` free cells, else multigrid).  Dirichlet-type fields are
solved for log U by rescaled sub-domain solves (:mod:`cosim.fields.rescaled`), so that
the exponentially small U of a maze (1e-80 and below) keeps its guidance in every free
cell with either backend; ``SolveInfo.note`` says when more than one stage was needed.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse.linalg as spl
from pydantic import BaseModel, ConfigDict, Field as PydField

from cosim.heap import kept_heap
from cosim.hugepages import no_huge_pages
from cosim.progress import notice, working

from .errors import FieldError
from .multigrid import SolveInfo, solve_multigrid
from .problem import GridProblem, assemble
from .workspace import Point, Shape, Workspace

Method = Literal["dirichlet", "neumann", "oriented", "directional", "gamma"]
log = logging.getLogger(__name__)
DIRECT_LIMIT = 40_000  # free cells up to which "auto" factorizes (above, multigrid is faster and leaner)


class DirectionalRegion(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    region: Shape
    direction: Point


class DirectionalSpec(BaseModel):
    """Eq 5: sigma = sigma_f where -grad V . Lambda > 0, else sigma_b, inside the regions Omega'."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    regions: list[DirectionalRegion] = PydField(min_length=1)
    sigma_f: float = PydField(1.0, gt=0)
    sigma_b: float = PydField(0.01, gt=0)
    max_iter: int = PydField(60, ge=1)
    relaxation: float = PydField(0.5, gt=0, le=1)


class SolverSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    method: Method = "dirichlet"
    tol: float = PydField(1e-8, gt=0, lt=1)
    backend: Literal["auto", "direct", "multigrid"] = "auto"
    epsilon: float | None = PydField(None, gt=0)  # eq 3 offset; default three cells
    directional: DirectionalSpec | None = None


@dataclass
class GridSolution:
    """A solved field: V at cell centres (and log(1 - V) for the Dirichlet HPF)."""

    workspace: Workspace
    spec: SolverSpec
    problem: GridProblem
    V: np.ndarray
    log_u: np.ndarray | None  # log(1 - V), -inf on walls: precise where V rounds to 1
    info: SolveInfo
    outer_iterations: int = 0
    switch_residual: float = 0.0


def face_conductances(ws: Workspace, k: "np.ndarray | float", dirichlet_edges: bool) -> tuple[np.ndarray, np.ndarray]:
    """Faces of div(k grad V) (eq 6): harmonic mean of the two cells' k, scaled for the cell aspect
    (``k`` a scalar: the same on every cell, so every interior face is k)."""
    rx, ry = ws.hy / ws.hx, ws.hx / ws.hy
    if np.ndim(k) == 0:
        cx, cy = np.full((ws.ny, ws.nx + 1), rx * float(k)), np.full((ws.ny + 1, ws.nx), ry * float(k))
        cx[:, [0, -1]], cy[[0, -1], :] = 0.0, 0.0
    else:
        with np.errstate(invalid="ignore", divide="ignore"):
            hx = np.nan_to_num(2 * k[:, :-1] * k[:, 1:] / (k[:, :-1] + k[:, 1:]))
            hy = np.nan_to_num(2 * k[:-1, :] * k[1:, :] / (k[:-1, :] + k[1:, :]))
        cx = np.zeros((ws.ny, ws.nx + 1))
        cy = np.zeros((ws.ny + 1, ws.nx))
        cx[:, 1:-1] = rx * hx
        cy[1:-1, :] = ry * hy
    if dirichlet_edges:
        k = np.broadcast_to(k, (ws.ny, ws.nx))  # a scalar k as a view: the edge cells' values
        cx[:, 0], cx[:, -1] = 2 * rx * k[:, 0], 2 * rx * k[:, -1]
        cy[0, :], cy[-1, :] = 2 * ry * k[0, :], 2 * ry * k[-1, :]
    return cx, cy


def _point_cell(ws: Workspace, point: np.ndarray, name: str) -> tuple[int, int]:
    cell = ws.cell_of(point)
    if ws.blocked[cell] or not ws.in_domain(point)[0]:
        raise FieldError.at(ws.source, ("workspace", name if name in ("start", "target") else "target_direction"),
                            f"{name} {np.round(point, 6).tolist()} is not in free space")
    return cell


def build_problem(ws: Workspace, spec: SolverSpec,
                  sigma: tuple[np.ndarray, np.ndarray] | None = None) -> GridProblem:
    """The discrete BVP of ``spec.method`` (``sigma``: eq 5 factors of the interior x and y faces)."""
    shape = (ws.ny, ws.nx)
    fixed = np.zeros(shape, bool)
    values = np.zeros(shape)
    anchor = np.zeros(shape, bool)
    target = ws.cell_of(ws.target)
    unreachable = ws.blocked | ~ws.reachable()
    if spec.method in ("dirichlet", "directional"):
        cx, cy = face_conductances(ws, 1.0, dirichlet_edges=True)
        if sigma is not None:
            cx[:, 1:-1] *= sigma[0]
            cy[1:-1, :] *= sigma[1]
        fixed |= unreachable
        # solved for U = 1 - V: U = 0 on walls and obstacles, U(X_T) = 1
        fixed[target], values[target], anchor[target] = True, 1.0, True
        return GridProblem(cx, cy, fixed, values, anchor, {})
    if ws.start is None:
        raise FieldError.at(ws.source, ("solver", "method"), f"method {spec.method!r} needs workspace.start "
                            "(V(X_S) = 1, eq 1)")
    k = np.where(unreachable, 0.0, 1.0)
    if spec.method == "gamma":
        if ws.gamma is None:
            raise FieldError.at(ws.source, ("solver", "method"), "method 'gamma' needs workspace.map with kind: gamma (eq 6)")
        k = np.where(unreachable, 0.0, ws.gamma)
    cx, cy = face_conductances(ws, k, dirichlet_edges=False)
    fixed |= unreachable
    values[unreachable] = 1.0
    points = [(ws.target, 0.0, "target"), (ws.start, 1.0, "start")]
    if spec.method == "oriented":
        if ws.spec.target_direction is None:
            raise FieldError.at(ws.source, ("solver", "method"), "method 'oriented' (eq 3) needs workspace.target_direction")
        h = np.asarray(ws.spec.target_direction, float)
        if np.linalg.norm(h) == 0:
            raise FieldError.at(ws.source, ("workspace", "target_direction"), "must be a non-zero vector")
        eps = spec.epsilon if spec.epsilon is not None else 3 * max(ws.hx, ws.hy)
        points.append((ws.target + eps * h / np.linalg.norm(h), 1.0, "X_T + eps h"))  # eq 3
    cells = [_point_cell(ws, p, name) for p, _, name in points]
    if len(cells) == 3 and cells[2] == cells[0]:
        raise FieldError.at(ws.source, ("solver", "epsilon"), f"{eps:g} puts X_T + eps h in the target's grid cell; "
                         f"use at least one cell ({max(ws.hx, ws.hy):g})")
    for cell, (_, v, _) in zip(cells, points):
        fixed[cell], values[cell], anchor[cell] = True, v, True
    if ws.cell_of(ws.start) == target:
        raise FieldError.at(ws.source, ("workspace", "start"),
                            f"start {ws.start.tolist()} and target {ws.target.tolist()} share one grid cell")
    return GridProblem(cx, cy, fixed, values, anchor, {})


def solve_linear(problem: GridProblem, backend: str = "auto", tol: float = 1e-8,
                 x0: np.ndarray | None = None) -> tuple[np.ndarray, SolveInfo]:
    """Solve a :class:`GridProblem` by sparse LU ("direct") or GMG-PCG ("multigrid")."""
    n_free = int((~problem.fixed).sum())
    if backend == "direct" or (backend == "auto" and n_free <= DIRECT_LIMIT):
        t0 = time.perf_counter()
        a, b, cells = assemble(problem)
        u = problem.initial()
        if cells.size:
            u.ravel()[cells] = spl.splu(a.tocsc()).solve(b)
        return u, SolveInfo(1, problem.relative_residual(u), time.perf_counter() - t0, "splu")
    return solve_multigrid(problem, tol=tol, x0=x0)


PIECE_DIRECT = 4096  # sub-domains of the rescaled solve up to this many free cells are factorized (exact, cheaper)
PIECE_TOL = 1e-14  # multigrid sub-domain solves run to about the roundoff floor: more orders per stage


def resolved_level(tol: float) -> float:
    """The level (relative to the largest Dirichlet datum, 1) below which a multigrid solve to ``tol``
    leaves U's relative error above about 1e-4 / 1e4: measured against sparse LU on the cluttered
    1024^2 map, relative error 1e-4 is reached at U = 1.2e-5 for tol 1e-8, 2.8e-12 for tol 1e-14;
    this bound (0.2 tol + 3e-16) is above both measured levels / 1e4."""
    return 0.2 * tol + 3e-16


def piece_solver(backend: str, tol: float):
    """The sub-domain solver of :func:`cosim.fields.rescaled.solve_log_u`: ``(u, info, resolved level)``.

    ``backend``: "direct" factorizes every piece, "multigrid" those up to :data:`PIECE_DIRECT` free
    cells.  A direct solve is componentwise accurate (level 0); multigrid runs to ``min(tol, PIECE_TOL)``
    and resolves U down to :func:`resolved_level` of its largest Dirichlet datum, which the
    rescaled solve keeps at 1.
    """
    tol = min(tol, PIECE_TOL)

    def solve_piece(p: GridProblem, x0: np.ndarray | None = None):
        n = int((~p.fixed).sum())
        if backend == "direct" or n <= PIECE_DIRECT:
            u, info = solve_linear(p, "direct", tol)
            return u, info, 0.0
        u, info = solve_multigrid(p, tol=tol, x0=x0, overwrite_x0=True)  # x0 is the piece's own
        return u, info, resolved_level(tol)
    return solve_piece


def dirichlet_log_u(ws: Workspace, spec: SolverSpec, problem: GridProblem, backend: str | None = None,
                    log_scale: float = 0.0) -> tuple[np.ndarray, SolveInfo]:
    """log U of a Dirichlet-type problem by rescaled sub-domain solves (:mod:`cosim.fields.rescaled`):
    guidance in every free cell, however flat, at multigrid speed.  ``log_scale``: the problem's
    data are U / exp(log_scale) (keeps tiny boundary data of a local re-solve in range)."""
    from .rescaled import solve_log_u

    backend = spec.backend if backend is None else backend
    n_free = int((~problem.fixed).sum())
    # "auto": a grid up to DIRECT_LIMIT free cells is factorized whole (exact down to 1e-250: one stage on
    # most maps); on a larger one only the pieces up to PIECE_DIRECT are, as with "multigrid" (factorizing
    # pieces up to DIRECT_LIMIT as well made the 980^2 maze 0.47 -> 0.60 s, a 24 x 24-room 1000^2 maze 0.84 -> 1.82 s)
    direct = backend == "direct" or (backend == "auto" and n_free <= DIRECT_LIMIT)
    log_u, st = solve_log_u(problem, piece_solver("direct" if direct else "multigrid", spec.tol), PIECE_DIRECT)
    log_u = log_u + log_scale
    method = "splu" if direct and st.stages == 1 else ("rescaled splu" if direct else "rescaled gmg-pcg")
    note = "" if st.stages == 1 else (
        f"U = 1 - V spans {-log_u[~problem.fixed].min() / np.log(10):.0f} orders: solved in {st.stages} rescaled "
        f"stages ({st.solves} sub-domain solves)")
    return log_u, SolveInfo(max(st.iterations, 1), st.residual, st.seconds, method, note, st.solves)


def solve(ws: Workspace, spec: SolverSpec) -> GridSolution:
    """Solve the BVP named by ``spec.method`` on ``ws`` (kernels compiled first, outside the solve time; a
    solve over 2 s shows its elapsed time on stderr; numpy's huge-page advice off, see
    :mod:`cosim.hugepages`; freed memory kept in the C heap while it runs, see :mod:`cosim.heap`)."""
    from .kernels import ensure_compiled

    ensure_compiled(notify=notice)  # "compiling solver kernels (first run only)" where progress shows
    with working(f"solving field {ws.source} ({spec.method}, {ws.nx}x{ws.ny} cells)"), no_huge_pages(), \
            kept_heap():
        solution = _solve(ws, spec)
    info = solution.info
    log.info("%s: %s on %dx%d cells in %.3f s (%s, %d iterations)", ws.source, spec.method, ws.nx, ws.ny,
             info.seconds, info.method, info.iterations)
    return solution


def _solve(ws: Workspace, spec: SolverSpec) -> GridSolution:
    if spec.method == "directional":
        from .directional import solve_directional

        return solve_directional(ws, spec)
    problem = build_problem(ws, spec)
    if spec.method == "dirichlet":
        log_u, info = dirichlet_log_u(ws, spec, problem)
        return GridSolution(ws, spec, problem, -np.expm1(log_u), log_u, info)
    u, info = solve_linear(problem, spec.backend, spec.tol)
    return GridSolution(ws, spec, problem, u, None, info)
