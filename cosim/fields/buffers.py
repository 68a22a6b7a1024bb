"""Reusing the large work arrays of consecutive field solves instead of allocating them fresh.

A fresh array's memory is mapped by the kernel on first touch, page by page (numpy's huge-page
advice is off, see :mod:`cosim.hugepages`): the cluttered 2048^2 rescaled solve touched 2 GB of
fresh pages per solve (500 000 page faults, 1.1-1.3 s of system time in a 5.5 s solve).  Inside
``reuse()``, :func:`empty` and :func:`zeros` hand out arrays carved from buffers that earlier solves
in the same block gave back (each :func:`reuse` block gives back what it took when it ends); the
outermost block frees them all.  Outside any block, and for small arrays, they are numpy's.

An array from the pool is valid only inside the block that took it: callers return copies.
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Iterator

import numpy as np

POOLED_BYTES = 1 << 20  # arrays from this size come from the pool (smaller ones are cheap for malloc)
WASTE = 2.0  # a free buffer serves a request of at least 1 / WASTE of its size


class _Pool(threading.local):
    def __init__(self) -> None:
        self.depth = 0
        self.free: list[np.ndarray] = []  # 1-D uint8 buffers given back
        self.taken: list[np.ndarray] = []


_pool = _Pool()


@contextlib.contextmanager
def reuse() -> Iterator[None]:
    """Arrays from :func:`empty` / :func:`zeros` inside the block come from (and go back to) the pool."""
    _pool.depth += 1
    mark = len(_pool.taken)
    try:
        yield
    finally:
        _pool.free.extend(_pool.taken[mark:])
        del _pool.taken[mark:]
        _pool.depth -= 1
        if _pool.depth == 0:
            _pool.free.clear()


def empty(shape: tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """An uninitialized array (from the pool inside :func:`reuse`)."""
    dtype = np.dtype(dtype)
    nbytes = math.prod(shape) * dtype.itemsize
    if _pool.depth == 0 or nbytes < POOLED_BYTES:
        return np.empty(shape, dtype)
    fits = [k for k, b in enumerate(_pool.free) if nbytes <= b.size <= WASTE * nbytes]
    if fits:
        buf = _pool.free.pop(min(fits, key=lambda k: _pool.free[k].size))
    else:
        buf = np.empty(nbytes, np.uint8)
    _pool.taken.append(buf)
    return buf[:nbytes].view(dtype).reshape(shape)


def zeros(shape: tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """A zero array (from the pool inside :func:`reuse`, zeroed)."""
    out = empty(shape, dtype)
    out.fill(0)
    return out
