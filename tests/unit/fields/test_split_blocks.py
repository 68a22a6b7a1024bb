"""multigrid._split_blocks (where geometric coarsening would merge regions that walls keep apart) against
a breadth-first search of each 2x2 block's free cells through its conducting faces."""

import numpy as np
from hypothesis import given, settings, strategies as st

from cosim.fields import multigrid as mgmod


def _reference(cx, cy, free, active) -> int:
    ny, nx = free.shape
    bad = 0
    for i0 in range(0, ny, 2):
        for j0 in range(0, nx, 2):
            cells = [(i, j) for i in range(i0, min(i0 + 2, ny)) for j in range(j0, min(j0 + 2, nx))]
            if any(not free[c] and active[c] for c in cells):
                continue  # a Dirichlet cell in the block: the coarse ground conductance keeps the regions apart
            open_ = [c for c in cells if free[c]]
            if len(open_) < 2:
                continue
            seen, todo = {open_[0]}, [open_[0]]
            while todo:
                i, j = todo.pop()
                for a, b, c in ((i, j + 1, cx[i, j + 1]), (i, j - 1, cx[i, j]), (i + 1, j, cy[i + 1, j]), (i - 1, j, cy[i, j])):
                    if (a, b) in open_ and (a, b) not in seen and c > 0:
                        seen.add((a, b))
                        todo.append((a, b))
            bad += len(seen) < len(open_)
    return bad


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 9), st.integers(1, 9))
def test_split_blocks_counts_blocks_whose_free_cells_are_disconnected(seed, ny, nx):
    rng = np.random.default_rng(seed)
    free = (rng.random((ny, nx)) < 0.7).astype(np.uint8)
    active = free.astype(bool) | (rng.random((ny, nx)) < 0.3)  # fixed and coupled: Dirichlet
    cx = np.where(rng.random((ny, nx + 1)) < 0.3, 0.0, 1.0)  # no-flux faces (maze walls between cells)
    cy = np.where(rng.random((ny + 1, nx)) < 0.3, 0.0, 1.0)
    assert mgmod._split_blocks(cx, cy, free, active) == _reference(cx, cy, free != 0, active)
