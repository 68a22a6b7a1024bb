"""Bounds on the work and memory a run may take, checked before it starts (issue 10).

    check_run(system, settings)        # raises LimitError with the estimate and what to change

A fixed-step run keeps one row of ``time, outputs, states`` per communication step; its
results must fit in :func:`memory_budget` (a quarter of the memory available now, or
``$COSIM_MAX_MEMORY`` bytes) and it may not take more than :data:`MAX_STEPS` steps of
:data:`MAX_SUBSTEPS` substeps. Field grids are bounded the same way (:func:`check_grid`).
"""

from __future__ import annotations

import os

MAX_STEPS = 10**8  # communication steps of one run
MAX_SUBSTEPS = 10_000  # integrator steps per communication step (fused path, model blocks)
MAX_GRID_CELLS = 1 << 26  # cells of one field grid (8192 x 8192), before the memory estimate
BYTES_PER_VALUE = 8 * 3  # a recorded float: the rows, the frame, the copy a writer makes
# what a grid field takes per cell: the rescaled multigrid solve, the gradient path, V.npy and the plot
# (`cosim field`) and the CasADi function a study's field block builds; measured 210 B/cell (cluttered,
# 384^2 to 768^2; 182 without the CasADi function) and 211 B/cell at 4096^2 (maze, 3.95 GB peak with the
# interpreter, last session), tests/unit/fields/test_field_memory.py; 1.5x that for other maps
BYTES_PER_CELL = 320


class LimitError(ValueError):
    """A run or a field would exceed a bound; the message gives the estimate and what to change."""


def available_memory() -> int:
    """Bytes of memory available now (``MemAvailable`` of /proc/meminfo, else physical memory)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def memory_budget() -> int:
    """Bytes one run's results or one field may take: ``$COSIM_MAX_MEMORY``, else a quarter of
    the memory available now."""
    env = os.environ.get("COSIM_MAX_MEMORY")
    if env:
        try:
            return max(0, int(float(env)))
        except ValueError:
            raise LimitError(f"$COSIM_MAX_MEMORY={env!r}: expected a number of bytes") from None
    return available_memory() // 4


def gib(n: float) -> str:
    return f"{n / (1 << 30):.3g} GiB" if n >= 1 << 28 else f"{n / (1 << 20):.3g} MiB"


def check_run(system, settings) -> None:
    """Raise :class:`LimitError` when a fixed-step run of ``system`` would take more than
    :data:`MAX_STEPS` steps, more than :data:`MAX_SUBSTEPS` substeps per step, or results over
    :func:`memory_budget` (at least one column per output; the states of blocks come on top)."""
    if settings.substeps > MAX_SUBSTEPS:
        raise LimitError(f"substeps {settings.substeps} exceeds {MAX_SUBSTEPS} (cosim.limits.MAX_SUBSTEPS); "
                         "use a smaller communication step instead")
    if settings.algorithm == "variable":
        return  # its steps adapt; bounded by min_step only as it runs
    steps = settings.steps
    span = f"stop_time {settings.stop_time:g} at step {settings.step:g}"
    if steps > MAX_STEPS:
        raise LimitError(f"{span} is {steps:.3g} steps, more than {MAX_STEPS:.0e} (cosim.limits.MAX_STEPS): "
                         "raise step or lower stop_time")
    columns = 1 + len(system.outputs)
    need = (steps + 1) * columns * BYTES_PER_VALUE
    budget = memory_budget()
    if need > budget:
        raise LimitError(f"{span} records {steps + 1:.3g} rows x {columns} columns, about {gib(need)} of results; "
                         f"more than the {gib(budget)} allowed (a quarter of the available memory, or "
                         "$COSIM_MAX_MEMORY): raise step or lower stop_time")


def check_grid(nx: int, ny: int, where: str) -> None:
    """Raise :class:`LimitError` when an ``nx`` x ``ny`` field grid exceeds :data:`MAX_GRID_CELLS`
    or its estimated solve memory exceeds :func:`memory_budget`."""
    cells = nx * ny
    need = cells * BYTES_PER_CELL
    budget = memory_budget()
    if cells > MAX_GRID_CELLS or need > budget:
        raise LimitError(f"{where}: a {nx}x{ny} grid ({cells:.3g} cells) needs about {gib(need)} to solve; "
                         f"more than {'the ' + gib(budget) + ' allowed' if need > budget else f'{MAX_GRID_CELLS} cells'}"
                         " (cosim.limits; $COSIM_MAX_MEMORY): use a coarser resolution")
