"""Compiling the numba solver kernels once, outside the reported solve time.

The kernels are compiled with ``cache=True``: the first process in a fresh install
compiles them (about 60 s on this 2-core machine) and writes them next to the modules (``__pycache__``);
later processes load them.  :func:`ensure_compiled` runs every kernel on tiny problems
before the first timed solve, so the compile never counts as solve time, and logs
"compiling solver kernels (first run only)" when the on-disk cache is missing.
"""

from __future__ import annotations

import logging
import os
import time
from typing import Callable

import numpy as np

log = logging.getLogger(__name__)
MESSAGE = "compiling solver kernels (first run only)"
_ready = False


def _dispatchers() -> list:
    from . import block, multigrid, replan, rescaled

    out = [block._spline_gradient, rescaled._steps, rescaled._components, rescaled._interface, rescaled._unknown,
           replan._rim, replan._append_rows, replan._factor, replan._field_kernel,
           multigrid._split_blocks, multigrid._coarsen_faces, multigrid._coarse_masks, multigrid._level_arrays,
           multigrid._interpolation_weights, multigrid._free_runs, multigrid._regular_masks, multigrid._regular_coarse,
           multigrid._all_equal]
    # not the single sweep and the prolongation: with the default two sweeps a side the V-cycle runs
    # neither (the prolongation is fused into the post-smoothing's pass); they compile on first use
    for pair in (multigrid._SWEEP2, multigrid._RESIDUAL, multigrid._RESTRICT, multigrid._STEP,
                 multigrid._DOT, multigrid._ADVANCE):
        out += list(pair)
    return out


def cached() -> bool:
    """Whether every kernel has an on-disk cache index (a new process will not compile)."""
    try:
        return all(os.path.exists(d._cache._cache_file._index_path) for d in _dispatchers())
    except AttributeError:  # a numba without this cache layout: assume it must compile
        return False


def _tiny_problems():
    from .problem import GridProblem

    n = 12
    fixed = np.zeros((n, n), bool)
    fixed[5, 2:9] = True  # a wall
    values = np.zeros((n, n))
    fixed[1, 1], values[1, 1] = True, 1.0
    uniform_x, uniform_y = np.ones((n, n + 1)), np.ones((n + 1, n))
    for c in (uniform_x[:, [0, -1]], uniform_y[[0, -1], :]):
        c[...] = 2.0
    varying_x, varying_y = uniform_x.copy(), uniform_y.copy()
    varying_x[5, 2:10] = 0.0  # no-flux faces: the general (non-uniform) kernels
    return [GridProblem(uniform_x, uniform_y, fixed, values, fixed & (values > 0)),
            GridProblem(varying_x, varying_y, fixed, values, fixed & (values > 0))]


def ensure_compiled(notify: Callable[[str], None] | None = None) -> float:
    """Compile (or load) every solver kernel once per process; returns the seconds it took.

    ``notify(MESSAGE)`` is called (and the message logged) before compiling when the on-disk
    cache is missing, so that a user sees why the first run pauses.
    """
    global _ready
    if _ready:
        return 0.0
    from . import multigrid
    from .rescaled import _components, _interface, _steps, _unknown

    t0 = time.perf_counter()
    if not cached():
        log.info(MESSAGE)
        if notify is not None:
            notify(MESSAGE)
    saved = multigrid.PARALLEL_CELLS
    try:
        for parallel in (0, saved):  # threaded kernels on every level, then the serial ones
            multigrid.PARALLEL_CELLS = parallel if parallel else 1
            for p in _tiny_problems():
                multigrid.solve_multigrid(p, tol=1e-8)
    finally:
        multigrid.PARALLEL_CELLS = saved
    _steps(np.ones((3, 3), np.bool_), np.eye(3, dtype=np.bool_), 2)
    _components(np.eye(3, dtype=np.bool_))
    _interface(np.eye(3, dtype=np.bool_), np.zeros((3, 3)))
    _interface(np.eye(3, dtype=np.bool_), np.zeros((3, 4))[:, :3])  # a band's values: a view into the grid's log U
    _unknown(np.eye(3, dtype=np.bool_), np.zeros((3, 3)))
    from .block import _spline_gradient  # the guidance spline's gradient (gradient paths, plots)

    _spline_gradient(np.zeros((8, 8)), 0.0, 0.0, 1.0, 1.0, np.full((1, 2), 4.0), np.empty((1, 2)))
    from .replan import warm_up

    warm_up()  # the replanner's update and field (cosim.fields.Replanner)
    _ready = True
    return time.perf_counter() - t0
