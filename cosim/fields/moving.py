"""A grid HPF whose target is an input: re-solved by :class:`cosim.fields.replan.Replanner` (one
factorization, a normalized Green's column per target cell) whenever the target enters a new cell,
with the block function of that solution cached per cell; the sink and the slow-down radius
follow the exact target point (:func:`cosim.fields.block.grid_field` with ``moving_target``)."""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from .block import Field, grid_field
from .errors import FieldError
from .multigrid import SolveInfo
from .replan import Replanner
from .solvers import GridSolution, build_problem

CACHE_CELLS = 256  # block functions kept (least recently used dropped)
UNDERFLOW = 1e-280  # U below this in a reachable cell: log U would not be precise (use a smaller workspace)


class MovingTargetField:
    """``function_for(xt, yt)``: a ``casadi.Function`` (x, y, xt, yt) -> (V, gx, gy) (passed through
    ``wrap``) valid while the target stays in the cell of (xt, yt); ``solves`` counts the re-solves."""

    def __init__(self, field: Field, wrap=None):
        sol = field.solution
        if sol is None or sol.spec.method != "dirichlet":
            raise FieldError(f"field {field.name!r}: a moving target needs a grid field with solver method "
                             f"'dirichlet' (got {getattr(getattr(sol, 'spec', None), 'method', 'an analytic field')!r})")
        self.field = field
        self.replanner = Replanner(sol.workspace)
        self.solves = 0
        self._wrap = wrap if wrap is not None else (lambda fn: fn)  # e.g. a compiled caller of the function
        self._cache: OrderedDict[tuple[int, int], object] = OrderedDict()

    def function_for(self, xt: float, yt: float):
        ws = self.field.workspace
        cell = ws.cell_of(np.array([xt, yt]))
        fn = self._cache.get(cell)
        if fn is not None:
            self._cache.move_to_end(cell)
            return fn
        point = (float(xt), float(yt))
        u = self.replanner.move_target(point)
        moved = ws.with_target(point)
        problem = build_problem(moved, self.field.solution.spec)
        free = ~problem.fixed
        if (u[free] < UNDERFLOW).any():
            raise FieldError(f"field {self.field.name!r}: with the target at {list(point)} U = 1 - V underflows "
                             f"({float(u[free].min()):.1e}) in reachable cells; use a smaller or more open workspace")
        with np.errstate(divide="ignore"):
            log_u = np.where(free | problem.anchor, np.log(u), -np.inf)
        sol = GridSolution(moved, self.field.solution.spec, problem, 1.0 - u, log_u,
                           SolveInfo(1, 0.0, 0.0, "replan (Green's column)"))
        fn = self._wrap(grid_field(sol, self.field.name, self.field.guidance, moving_target=True).function)
        self.solves += 1
        self._cache[cell] = fn
        if len(self._cache) > CACHE_CELLS:
            self._cache.popitem(last=False)
        return fn
