"""Field solves and CLI commands run with numpy's transparent-huge-page advice off.

numpy advises the kernel to back every array of 4 MB or more with transparent huge pages
(``madvise(MADV_HUGEPAGE)``).  Where the kernel's THP ``defrag`` setting is ``madvise`` (a
common default), the first touch of such an array may compact memory synchronously.  The
multigrid allocates its levels and work vectors fresh for every solve, so a single solve
in a fresh process -- what ``cosim field`` and every study run do -- pays for it: measured
on the 2-core CI machine, the first 2048^2 multigrid solve in a process took 7.9 s with the
advice and 2.45 s without (later solves 2.5 s either way).  ``cosim.fields.solve`` and every
``cosim`` command turn the advice off while they run.  ``COSIM_HUGE_PAGES=on`` keeps
numpy's advice (for machines where huge pages come cheap).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator


def _setter():
    """numpy's private switch (``numpy._core`` from 2.0, ``numpy.core`` before), None if it is gone."""
    try:
        from numpy._core.multiarray import _set_madvise_hugepage
    except ImportError:
        try:
            from numpy.core.multiarray import _set_madvise_hugepage
        except ImportError:
            return None
    return _set_madvise_hugepage


@contextlib.contextmanager
def no_huge_pages() -> Iterator[None]:
    """numpy's huge-page advice off inside the block (restored after it)."""
    switch = _setter()
    if switch is None or os.environ.get("COSIM_HUGE_PAGES", "").lower() in ("1", "on", "yes", "true"):
        yield
        return
    previous = switch(False)
    try:
        yield
    finally:
        switch(previous)
