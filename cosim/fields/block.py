"""The field block: V and guidance (gx, gy) at any point as one ``casadi.Function``.

``Field.function`` maps scalar ``(x, y) -> (V, gx, gy)``.  Grid fields use a C2
tensor-product cubic B-spline (:class:`GridSpline`, evaluated by
``casadi.Function.bspline``) and accept MX symbols (CasADi's B-spline node has
no SX form); analytic fields are plain expressions and accept SX and MX.

For the Dirichlet HPF the spline represents L = log(1 - V) rather than V:
V itself is 1 to double precision far from the target (exponentially flat), L is
not.  Then V = 1 - exp(L) and -grad V = exp(L) grad L (eq 2), and the normalized
guidance uses the direction of grad L, which is the same direction.

The sink sits at the exact target point.  The discrete BVP fixes the whole target
cell, so the grid field's streamlines converge on that cell's centre, up to
h / sqrt(2) from X_T (7.10: 40.125 for a target at 40).  Near a point sink a harmonic
field is dominated by its logarithmic singularity, U = 1 - q log(r / rho) + H(X) with
H regular, so grad U = -q (X - X_T) / r^2 + grad H points straight at X_T once
r << q / |grad H|.  The grid resolves the field only down to about a cell, so within
``SINK_INNER`` cells of X_T the block's direction is that inner (radial) one, and
between ``SINK_INNER`` and ``SINK_OUTER`` cells the unit grid direction is blended
into it by a C2 smoothstep weight (a matched inner solution, :func:`sink_blend`).
There the grid direction points at the target cell, within 45 degrees of X_T, so the
blend keeps pointing inward and every streamline ends at X_T itself.
"""

from __future__ import annotations

import json
import logging
import pathlib
from typing import Callable

import casadi as ca
import numba
import numpy as np
from pydantic import TypeAdapter, ValidationError
from scipy import ndimage

from .errors import FieldError
from .formula import ExpressionError, parse_expression
from .solvers import GridSolution, solve
from .spec import (CenterlineFieldSpec, FieldSpec, FormulaFieldSpec, GridFieldSpec, GuidanceSpec,
                   PointFieldSpec)
from .workspace import Workspace

log = logging.getLogger(__name__)


class Field:
    """A guidance field: ``function`` (x, y) -> (V, gx, gy) plus its workspace and solution, if any.

    Grid fields: ``function``'s V does **not** pass through the solved cell values.  It is
    built from a cubic B-spline quasi-interpolant (:class:`GridSpline`) of log(1 - V)
    (Dirichlet-type) or of V, so at a cell centre it is the (1, 4, 1)/6 x (1, 4, 1)/6
    weighted average of the 3x3 neighbouring cell values (of log U for Dirichlet: V = 1 -
    exp(average of log U)), O(h^2) off in smooth regions but O(1) off next to the target,
    where the discrete field has a one-cell point sink.  So V(X_T) is not 0: on
    ``studies/fields/cluttered_7_10.yaml`` it is 0.26 (0.19 even at the target cell's centre,
    where the solved value is exactly 0), and 0.49 on the maze.  The direction of the
    guidance is what the spline is for (C2, monotone between cells, no ringing at walls);
    for the solved values themselves use ``solution.V`` (cell centres) and
    ``solution.log_u``; for "has the robot arrived" use the distance to ``target``.
    """

    def __init__(self, name: str, function: ca.Function | Callable[[], ca.Function], guidance: GuidanceSpec,
                 target: np.ndarray | None = None, workspace: Workspace | None = None,
                 solution: GridSolution | None = None, spec: object = None,
                 direction: Callable[[np.ndarray], np.ndarray] | None = None):
        self.name = name
        self._direction = direction
        self._function = function if isinstance(function, ca.Function) else None
        self._make_function = None if self._function is not None else function
        self.guidance = guidance
        self.target = None if target is None else np.asarray(target, float)
        self.workspace = workspace
        self.solution = solution
        self.spec = spec

    @property
    def function(self) -> ca.Function:
        """(x, y) -> (V, gx, gy) as a CasADi Function (a grid field builds it on first use)."""
        if self._function is None:
            self._function = self._make_function()
        return self._function

    @property
    def start(self) -> np.ndarray | None:
        return None if self.workspace is None else self.workspace.start

    def direction(self, points: np.ndarray) -> np.ndarray:
        """A positive multiple of the guidance (gx, gy) at many points (N, 2) (grid fields: a fast
        numpy evaluation of the same spline)."""
        if self._direction is not None:
            return self._direction(np.atleast_2d(np.asarray(points, float)))
        _, gx, gy = self.evaluate(points)
        return np.column_stack([gx, gy])

    def evaluate(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """V, gx, gy at many points (N, 2) at once."""
        p = np.atleast_2d(np.asarray(points, float))
        out = self.function.map(len(p))(p[:, 0][None, :], p[:, 1][None, :])
        return tuple(np.asarray(o).ravel() for o in out)

    def __repr__(self) -> str:
        return f"Field({self.name!r}, {self.function})" if self._function is not None else f"Field({self.name!r})"


def _guided(name: str, x, y, V, raw_x, raw_y, grad_x, grad_y, target, g: GuidanceSpec,
            extra_inputs: tuple = ()) -> ca.Function:
    """Assemble the block function; raw_* is any positive multiple of -grad V (used for direction).
    ``extra_inputs``: (name, symbol) pairs after x and y (a moving target's xt, yt)."""
    if g.mode == "gradient":
        gx, gy = grad_x, grad_y  # eq 2: X' = -grad V
    else:
        norm = ca.sqrt(raw_x ** 2 + raw_y ** 2 + g.delta ** 2)
        slow = 1.0
        if target is not None:
            rho2 = (x - target[0]) ** 2 + (y - target[1]) ** 2
            slow = ca.sqrt(rho2 / (rho2 + g.radius ** 2))
        gx, gy = g.scale * slow * raw_x / norm, g.scale * slow * raw_y / norm
    return ca.Function(name, [x, y, *(v for _, v in extra_inputs)], [V, gx, gy],
                       ["x", "y", *(k for k, _ in extra_inputs)], ["V", "gx", "gy"])


def _analytic(spec, V_of) -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    V, gx, gy = V_of(x, y)
    target = getattr(spec, "target", None)
    return _guided(spec.name, x, y, V, gx, gy, gx, gy, target, spec.guidance)


def point_field(spec: PointFieldSpec) -> Field:
    """Paper 7.1 free-space attractor.  V = gain/2 |X - X_T|^2 (not harmonic: the harmonic
    log|X - X_T| is singular at the target); -grad V = -gain (X - X_T) slows smoothly at the target."""
    tx, ty = spec.target

    def V_of(x, y):
        return 0.5 * spec.gain * ((x - tx) ** 2 + (y - ty) ** 2), -spec.gain * (x - tx), -spec.gain * (y - ty)

    return Field(spec.name, _analytic(spec, V_of), spec.guidance, target=np.asarray(spec.target), spec=spec)


def centerline_field(spec: CenterlineFieldSpec) -> Field:
    """Paper 7.2 figure 22: move along +x (direction -1: -x, 7.11) at ``speed`` and keep y = y0."""
    s = spec.direction * spec.speed

    def V_of(x, y):
        return -s * x + 0.5 * spec.gain * (y - spec.y0) ** 2, s + 0 * x, -spec.gain * (y - spec.y0)

    return Field(spec.name, _analytic(spec, V_of), spec.guidance, spec=spec)


def formula_field(spec: FormulaFieldSpec, source: str = "field") -> Field:
    reserved = {"x", "y"} & set(spec.parameters)
    if reserved:
        raise FieldError(f"{source}: parameters may not be named {sorted(reserved)}")

    def V_of(x, y):
        names = {"x": x, "y": y, **spec.parameters}
        try:
            V = ca.SX(parse_expression(spec.V, names, f"{source}: V"))
            gx = -ca.gradient(V, x) if spec.gx is None else parse_expression(spec.gx, names, f"{source}: gx")
            gy = -ca.gradient(V, y) if spec.gy is None else parse_expression(spec.gy, names, f"{source}: gy")
        except ExpressionError as exc:
            raise FieldError(str(exc)) from None
        return V + 0 * x, gx + 0 * x, gy + 0 * x

    return Field(spec.name, _analytic(spec, V_of), spec.guidance,
                 target=None if spec.target is None else np.asarray(spec.target), spec=spec)


def wall_fill(values: np.ndarray, free: np.ndarray, lower: bool, penalty: float) -> np.ndarray:
    """Values for non-free cells that repel: ``penalty`` below (``lower``) the local minimum of the
    free values within two cells, or above their maximum, continued outward by nearest extension.

    A local filter (not the nearest free value) keeps a thin wall between corridors whose
    values differ by many orders from leaking one corridor's values into the other.
    """
    sign = 1.0 if lower else -1.0
    filled = np.where(free, sign * values, np.inf)
    m = ndimage.minimum_filter(filled, size=5, mode="nearest")
    hole = ~np.isfinite(m)
    if hole.any():
        dist, (ii, jj) = ndimage.distance_transform_edt(hole, return_indices=True)
        m = np.where(hole, m[ii, jj] + penalty * dist, m)
    return np.where(free, values, sign * (m - penalty))


@numba.njit(inline="always", cache=True)
def _cubic_basis(u):  # pragma: no cover - compiled
    """The four uniform cubic B-splines active on a knot interval at local parameter u in [0, 1),
    and their derivatives in u."""
    return (((1 - u) ** 3 / 6, (3 * u ** 3 - 6 * u ** 2 + 4) / 6, (-3 * u ** 3 + 3 * u ** 2 + 3 * u + 1) / 6, u ** 3 / 6),
            (-(1 - u) ** 2 / 2, (3 * u ** 2 - 4 * u) / 2, (-3 * u ** 2 + 2 * u + 1) / 2, u ** 2 / 2))


@numba.njit(cache=True)
def _spline_gradient(c, tx0, ty0, hx, hy, p, out):  # pragma: no cover - compiled
    """Gradient of the cubic B-spline with uniform knots tx0 + k hx, ty0 + k hy and coefficients
    c[y, x] at the points p (inside the padded knot span)."""
    nyc, nxc = c.shape
    for q in range(p.shape[0]):
        fx, fy = (p[q, 0] - tx0) / hx, (p[q, 1] - ty0) / hy
        m, n = min(max(int(np.floor(fx)), 3), nxc - 1), min(max(int(np.floor(fy)), 3), nyc - 1)
        bu, du = _cubic_basis(fx - m)
        bv, dv = _cubic_basis(fy - n)
        gx = gy = 0.0
        for b in range(4):
            for a in range(4):
                w = c[n - 3 + b, m - 3 + a]
                gx += w * du[a] * bv[b]
                gy += w * bu[a] * dv[b]
        out[q, 0], out[q, 1] = gx / hx, gy / hy


class GridSpline:
    """Cubic B-spline with the (padded, wall-filled) cell values as coefficients.

    A quasi-interpolant rather than an interpolating spline: each value is a convex
    combination of the 4x4 nearest cell values, so it is C2, O(h^2) accurate, local,
    and cannot ring (an interpolating spline overshoots at walls and, being global,
    would carry one corridor's values into a neighbouring corridor many orders smaller).
    """

    PAD = 2

    def __init__(self, ws: Workspace, coefficients: np.ndarray):
        if min(ws.nx, ws.ny) < 2:
            raise FieldError(f"{ws.source}: a grid field needs at least 2 cells per axis, got {ws.nx}x{ws.ny}")
        self.ws = ws
        self.coefficients = coefficients  # (ny + 2 PAD, nx + 2 PAD)
        ky, kx = coefficients.shape
        self.tx = ws.x[0] + ws.hx * (np.arange(kx + 4) - 2 - self.PAD)
        self.ty = ws.y[0] + ws.hy * (np.arange(ky + 4) - 2 - self.PAD)

    def clamp(self, points: np.ndarray) -> np.ndarray:
        x0, x1, y0, y1 = self.ws.extent
        return np.column_stack([np.clip(points[:, 0], x0, x1), np.clip(points[:, 1], y0, y1)])

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """(ds/dx, ds/dy) at ``points`` (clamped to the extent), by the uniform cubic B-spline basis on
        each point's 4 x 4 coefficients (compiled: a path follower calls this per step, where
        scipy's NdBSpline costs ~50 us per call; the same values to roundoff, tested)."""
        p = self.clamp(np.asarray(points, float))
        out = np.empty((len(p), 2))
        _spline_gradient(self.coefficients, self.tx[0], self.ty[0], self.ws.hx, self.ws.hy, p, out)
        return out

    def casadi(self, name: str) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX, ca.MX]:
        """(x, y, s, ds/dx, ds/dy) as MX at (x, y) clamped to the extent.  The gradient is the spline's at
        the clamped point, as :meth:`gradient`'s, not s differentiated through the clamp: CasADi takes
        the derivative of fmin/fmax at a tie as 1/2, which halved the guidance on the extent's edge."""
        spline = ca.Function.bspline(f"{name}_spline", [self.tx.tolist(), self.ty.tolist()],
                                     self.coefficients.ravel().tolist(), [3, 3], 1)
        u, v = ca.MX.sym("u"), ca.MX.sym("v")
        su = spline(ca.vertcat(u, v))
        at = ca.Function(f"{name}_spline_gradient", [u, v], [su, ca.gradient(su, u), ca.gradient(su, v)])
        x0, x1, y0, y1 = self.ws.extent
        x, y = ca.MX.sym("x"), ca.MX.sym("y")
        s, dsx, dsy = at(ca.fmin(ca.fmax(x, x0), x1), ca.fmin(ca.fmax(y, y0), y1))
        return x, y, s, dsx, dsy


def grid_spline(solution: GridSolution) -> GridSpline:
    """The spline of log U (Dirichlet-type fields; walls below) or of V (walls above, mildly, so that
    paths along no-flux walls drift away from them rather than into them)."""
    ws = solution.workspace
    free = ~solution.problem.fixed | solution.problem.anchor
    p = GridSpline.PAD
    free_pad = np.pad(free, p, constant_values=False)
    if solution.log_u is not None:
        data = np.pad(np.where(free, solution.log_u, 0.0), p)
        return GridSpline(ws, wall_fill(data, free_pad, lower=True, penalty=1.0))
    span = float(np.ptp(solution.V[free])) or 1.0
    data = np.pad(np.where(free, solution.V, 0.0), p)
    return GridSpline(ws, wall_fill(data, free_pad, lower=False, penalty=0.02 * span / max(ws.nx, ws.ny)))


SINK_INNER, SINK_OUTER = 1.0, 2.0  # radii (in cells) of the radial inner solution and of the blend's end


def sink_blend(xp, p, raw, target: np.ndarray, h: float):
    """Unit direction that is ``raw``'s direction beyond ``SINK_OUTER * h`` of ``target`` and the radial
    inner solution -(X - X_T) / r within ``SINK_INNER * h`` (module docstring), C2 in between.

    ``xp``: ``numpy`` or ``casadi`` (the same formula for the block's CasADi graph and its numpy twin);
    ``p`` and ``raw``: (x, y) pairs of arrays or expressions.  Returns ``(dx, dy, w)``, w the radial weight.
    """
    dx, dy = target[0] - p[0], target[1] - p[1]
    tiny = 1e-12 * h
    r = xp.sqrt(dx ** 2 + dy ** 2 + tiny ** 2)
    clip = (lambda v: np.clip(v, 0.0, 1.0)) if xp is np else (lambda v: ca.fmin(ca.fmax(v, 0.0), 1.0))
    t = clip((r / h - SINK_INNER) / (SINK_OUTER - SINK_INNER))
    w = 1.0 - t ** 3 * (10.0 - 15.0 * t + 6.0 * t ** 2)  # C2 smoothstep: 1 inside, 0 outside
    n = xp.sqrt(raw[0] ** 2 + raw[1] ** 2 + tiny ** 2)
    return (1 - w) * raw[0] / n + w * dx / r, (1 - w) * raw[1] / n + w * dy / r, w


def grid_field(solution: GridSolution, name: str = "field", guidance: GuidanceSpec = GuidanceSpec(),
               spec: object = None, moving_target: bool = False) -> Field:
    """The field block of a solved grid field, its sink at the exact target point (:func:`sink_blend`).

    ``moving_target``: the function takes the target point as inputs too, ``(x, y, xt, yt)``, and puts
    the sink and the slow-down radius there (the grid values stay those of ``solution``'s target cell:
    :class:`cosim.blocks.field_block.MovingTargetFieldBlock` re-solves when xt, yt leave that cell)."""
    ws = solution.workspace
    spline = grid_spline(solution)
    h = max(ws.hx, ws.hy)
    sign = 1.0 if solution.log_u is not None else -1.0  # grad log U, or -grad V: the descent direction

    def function() -> ca.Function:  # built on first use: CasADi's spline derivatives of 2048^2 cells take 3 s
        x, y, s, dsx, dsy = spline.casadi(name)
        extra = (("xt", ca.MX.sym("xt")), ("yt", ca.MX.sym("yt"))) if moving_target else ()
        target = (extra[0][1], extra[1][1]) if moving_target else ws.target
        raw_x, raw_y, w = sink_blend(ca, (x, y), (sign * dsx, sign * dsy), target, h)
        if solution.log_u is not None:
            U = ca.exp(s)
            V, gx, gy = 1 - U, U * dsx, U * dsy
        else:
            V, gx, gy = s, -dsx, -dsy
        speed = ca.sqrt(gx ** 2 + gy ** 2)
        grad_x, grad_y = (1 - w) * gx + w * speed * raw_x, (1 - w) * gy + w * speed * raw_y  # eq 2, sink at X_T
        return _guided(name, x, y, V, raw_x, raw_y, grad_x, grad_y, target, guidance, extra)

    def direction(p: np.ndarray) -> np.ndarray:
        g = sign * spline.gradient(p)
        bx, by, _ = sink_blend(np, (p[:, 0], p[:, 1]), (g[:, 0], g[:, 1]), ws.target, h)
        return np.column_stack([bx, by])

    return Field(name, function, guidance, target=ws.target, workspace=ws, solution=solution, spec=spec,
                 direction=direction)


def warn_narrow(ws: Workspace) -> int:
    """Warn (log) when free cells are reached only through passages narrower than
    :data:`~cosim.fields.workspace.NARROW` cells: there the spline's gradient paths can stall
    (measured on mazes: 16-35 of 40 paths with 1-2-cell corridors, none from 3 cells on), though
    the grid's discrete ascent still reaches the target.  Returns the number of such cells."""
    from .workspace import NARROW

    narrow = ws.narrow_cells()
    n = int(narrow.sum())
    if n:
        i, j = np.argwhere(narrow)[0]
        log.warning("%s: %d free cells are reached from the target only through passages narrower than %d cells "
                    "(e.g. at (%.6g, %.6g)); the guidance (a C2 spline over 4 x 4 cells) can stall there: use a "
                    "resolution of at most %.6g", ws.source, n, NARROW, ws.x[j], ws.y[i], min(ws.hx, ws.hy) / 2)
    return n


def build_field(spec, base: pathlib.Path | None = None, source: str = "field") -> Field:
    """A :class:`Field` from a validated spec."""
    if isinstance(spec, GridFieldSpec):
        ws = Workspace(spec.workspace, base=base, source=source)
        warn_narrow(ws)
        return grid_field(solve(ws, spec.solver), spec.name, spec.guidance, spec)
    if isinstance(spec, PointFieldSpec):
        return point_field(spec)
    if isinstance(spec, CenterlineFieldSpec):
        return centerline_field(spec)
    return formula_field(spec, source)


def parse_field_spec(data: dict, source: str = "field", marks: dict | None = None):
    """Validate a field mapping (the ``field:`` section of a study, or a field file), strictly:
    unknown keys, a string or boolean where a number is expected, a fraction for a count, NaN,
    inf and overflowing numbers are each a FieldError with the key path (and line).

    ``marks``: key path -> (line, column) of the YAML the data came from
    (:func:`cosim.study.loader.load_yaml`); errors then name the line.
    """
    if not isinstance(data, dict):
        raise FieldError(f"{source}: expected a mapping for the field, got {type(data).__name__}")
    prefix: tuple = ()
    if "field" in data and "type" not in data and "workspace" not in data:
        data, prefix = data["field"], ("field",)
        if not isinstance(data, dict):
            raise FieldError(f"{source}: 'field' must be a mapping", prefix)
    if "type" not in data and "workspace" in data:
        data = {**data, "type": "grid"}
    try:  # strict as a study (cosim.study.schema): "2" or yes is no number, 2.5 no count, NaN/inf refused
        return TypeAdapter(FieldSpec).validate_json(json.dumps(data, default=str), strict=True)
    except ValidationError as exc:
        from cosim.study.loader import data_path, line_of  # cosim.study imports cosim.fields

        first = exc.errors(include_url=False)[0]
        full = prefix + data_path(tuple(first["loc"]), data)
        msg = first["msg"].removeprefix("Value error, ")
        if first["type"] == "extra_forbidden":
            msg = f"unknown key {full[-1]!r} (not permitted here)"
        elif "input" in first and not isinstance(first["input"], (dict, list)):
            msg += f" (got {first['input']!r})"
        raise FieldError.at(source, full, msg, line_of(marks, full) if marks else None) from None


def load_field(spec: dict | str | pathlib.Path, base: pathlib.Path | None = None) -> Field:
    """Load, validate, solve and wrap a field: a YAML path or the dict of a study's ``field:`` section."""
    if isinstance(spec, (str, pathlib.Path)):
        from cosim.study.loader import StudyError, load_yaml, read_source  # line marks of every key (read-only reuse)

        path = pathlib.Path(spec)
        if not path.exists():
            raise FieldError(f"field file {path} does not exist")
        try:
            data, marks = load_yaml(read_source(path, "field file"), str(path))
        except StudyError as exc:
            raise FieldError(str(exc).replace("invalid YAML", "not valid YAML", 1), exc.path, exc.line) from None
        if isinstance(data, dict) and isinstance(data.get("field"), str) and "type" not in data and "workspace" not in data:
            return load_field(path.parent / data["field"])  # a study whose field: names a field file
        spec = parse_field_spec(data, str(path), marks)
        prefix = ("field",) if isinstance(data, dict) and "field" in data and "type" not in data and "workspace" not in data else ()
        try:
            return build_field(spec, base=path.parent, source=str(path))
        except FieldError as exc:  # a semantic error (target inside an obstacle, ...) at its line
            raise exc.located(marks, prefix) from None
    return build_field(parse_field_spec(spec), base=base)
