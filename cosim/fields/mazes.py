"""Seeded maze occupancy images: the generator of studies/fields/maze.png (a test regenerates it)."""

from __future__ import annotations

import numpy as np


def maze_occupancy(cells: int, corridor: int = 3, wall: int = 1, seed: int = 0) -> np.ndarray:
    """A perfect maze (depth-first backtracker) of ``cells x cells`` rooms as an occupancy image.

    Returns a float array (1 = wall) of side ``cells * (corridor + wall) + wall``,
    row 0 at the top, every room reachable from every other.
    """
    rng = np.random.default_rng(seed)
    pitch = corridor + wall
    n = cells * pitch + wall
    occ = np.ones((n, n))
    seen = np.zeros((cells, cells), bool)

    def room(r: int, c: int) -> tuple[slice, slice]:
        return slice(wall + r * pitch, wall + r * pitch + corridor), slice(wall + c * pitch, wall + c * pitch + corridor)

    stack = [(0, 0)]
    seen[0, 0] = True
    occ[room(0, 0)] = 0.0
    while stack:
        r, c = stack[-1]
        options = [(r + dr, c + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= r + dr < cells and 0 <= c + dc < cells and not seen[r + dr, c + dc]]
        if not options:
            stack.pop()
            continue
        nr, nc = options[rng.integers(len(options))]
        seen[nr, nc] = True
        occ[room(nr, nc)] = 0.0
        (ra, ca), (rb, cb) = room(r, c), room(nr, nc)
        occ[min(ra.start, rb.start):max(ra.stop, rb.stop), min(ca.start, cb.start):max(ca.stop, cb.stop)] = 0.0
        stack.append((nr, nc))
    return occ
