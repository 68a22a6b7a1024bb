"""The large work arrays of field solves: mapped in one call, and reused by consecutive solves.

A fresh array's memory is mapped by the kernel on first touch, page by page (numpy's huge-page
advice is off, see :mod:`cosim.hugepages`), and on these virtual machines a page fault is slow:
touching a fresh 32 MB array took 140-275 ms, against 15 ms for a mapping populated in one call
(``MAP_POPULATE``, zero-filled by the kernel); the cluttered 2048^2 rescaled solve touched 2 GB of
fresh pages (500 000 page faults).  :func:`fresh` allocates that way.  Inside ``reuse()``,
:func:`empty` and :func:`zeros` hand out arrays carved from buffers that earlier solves in the same
block gave back (each :func:`reuse` block gives back what it took when it ends); the outermost block
frees them all.  Outside any block they are fresh arrays; small arrays are numpy's.

An array from the pool is valid only inside the block that took it: callers return copies.
"""

from __future__ import annotations

import contextlib
import math
import mmap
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


def _mapped(nbytes: int) -> np.ndarray:
    """``nbytes`` zero bytes in a mapping populated at once (plain numpy where ``MAP_POPULATE`` is missing)."""
    flags = getattr(mmap, "MAP_POPULATE", None)
    if flags is None:
        return np.zeros(nbytes, np.uint8)
    return np.frombuffer(mmap.mmap(-1, nbytes, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS | flags), np.uint8)


def fresh(shape: tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """A zero array of its own (not pooled), mapped in one call when large."""
    dtype = np.dtype(dtype)
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes < POOLED_BYTES:
        return np.zeros(shape, dtype)
    return _mapped(nbytes).view(dtype).reshape(shape)


def _take(shape: tuple[int, ...], dtype: np.dtype) -> tuple[np.ndarray, bool]:
    """An array from the pool, and whether it is known to be zero (a new mapping)."""
    nbytes = math.prod(shape) * dtype.itemsize
    fits = [k for k, b in enumerate(_pool.free) if nbytes <= b.size <= WASTE * nbytes]
    zero = not fits
    buf = _pool.free.pop(min(fits, key=lambda k: _pool.free[k].size)) if fits else _mapped(nbytes)
    _pool.taken.append(buf)
    return buf[:nbytes].view(dtype).reshape(shape), zero


def empty(shape: tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """An uninitialized array (from the pool inside :func:`reuse`)."""
    dtype = np.dtype(dtype)
    if math.prod(shape) * dtype.itemsize < POOLED_BYTES:
        return np.empty(shape, dtype)
    if _pool.depth == 0:
        return fresh(shape, dtype)
    return _take(shape, dtype)[0]


def zeros(shape: tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """A zero array (from the pool inside :func:`reuse`)."""
    dtype = np.dtype(dtype)
    if math.prod(shape) * dtype.itemsize < POOLED_BYTES:
        return np.zeros(shape, dtype)
    if _pool.depth == 0:
        return fresh(shape, dtype)
    out, zero = _take(shape, dtype)
    if not zero:
        out.fill(0)
    return out
