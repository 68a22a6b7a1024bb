"""Field solves keep freed memory in the C heap, so that the next array reuses pages already mapped.

glibc's ``malloc`` serves every request above 32 MB (a 2048^2 float64 array is 33.5 MB) by a fresh
``mmap`` and unmaps it on ``free``: each such array is faulted in page by page on first touch,
however many arrays of that size were freed before.  A rescaled Dirichlet solve allocates its
multigrid levels, work vectors and masks anew for every sub-domain solve, so on the 2048^2
cluttered map one solve faulted in 1.3 GB (311 000 minor faults, 0.8 s of system time on 2 cores).
Inside :func:`kept_heap`, ``mmap`` is off for ``malloc`` (``M_MMAP_MAX`` 0) and the heap is not
trimmed (``M_TRIM_THRESHOLD``), so a freed array's pages serve the next one; on leaving, the
defaults are restored and ``malloc_trim`` returns the free memory to the system.  Elsewhere than
glibc (no ``mallopt``) it does nothing; ``COSIM_KEEP_HEAP=off`` turns it off.

A free chunk the block leaves below an array still alive (one the caller keeps) stays in malloc's
bins after it: its pages are returned, but later large arrays are taken from it rather than mapped
afresh, so they keep reusing each other's pages outside the block as well (and are not unmapped
when freed) until that chunk is used up or the array above it is freed.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import threading
from collections.abc import Iterator

M_TRIM_THRESHOLD, M_MMAP_MAX = -1, -4  # glibc's mallopt parameters (malloc.h)
DEFAULT_TRIM_THRESHOLD, DEFAULT_MMAP_MAX = 128 * 1024, 65_536  # glibc's defaults
KEPT_TRIM_THRESHOLD = 2**31 - 1  # mallopt takes an int: keep up to 2 GiB free at the heap's top

_depth = 0
_lock = threading.Lock()


@functools.cache
def _libc():
    """The process's C library if it has glibc's ``mallopt`` and ``malloc_trim``, else None (looked up once)."""
    try:
        libc = ctypes.CDLL(None)
        libc.mallopt, libc.malloc_trim  # noqa: B018 - AttributeError where they are missing
    except (OSError, AttributeError):
        return None
    libc.mallopt.argtypes, libc.mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    libc.malloc_trim.argtypes, libc.malloc_trim.restype = (ctypes.c_size_t,), ctypes.c_int
    return libc


def enabled() -> bool:
    """Whether :func:`kept_heap` acts here (glibc, and not turned off by ``COSIM_KEEP_HEAP``)."""
    off = os.environ.get("COSIM_KEEP_HEAP", "").lower() in ("0", "off", "no", "false")
    return not off and _libc() is not None


@contextlib.contextmanager
def kept_heap() -> Iterator[None]:
    """Freed memory stays mapped in the heap inside the block (nested blocks: the outermost decides)."""
    global _depth
    libc = _libc() if enabled() else None
    if libc is None:
        yield
        return
    with _lock:
        _depth += 1
        if _depth == 1:
            libc.mallopt(M_MMAP_MAX, 0)
            libc.mallopt(M_TRIM_THRESHOLD, KEPT_TRIM_THRESHOLD)
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                libc.mallopt(M_MMAP_MAX, DEFAULT_MMAP_MAX)
                libc.mallopt(M_TRIM_THRESHOLD, DEFAULT_TRIM_THRESHOLD)
                libc.malloc_trim(0)
