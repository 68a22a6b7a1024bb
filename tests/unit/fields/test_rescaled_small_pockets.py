"""The rescaled solve's small sub-domains (pockets behind obstacles) are solved together by one sparse
LU, each scaled by its own largest datum: checked against a dense solve of each pocket on its own,
with data 800 orders apart (one common scale would underflow) and data from an edge ghost."""

import numpy as np
from scipy import ndimage

from cosim.fields.problem import GridProblem
from cosim.fields.rescaled import _solve_small


def pockets():
    ny, nx = 20, 30
    free = np.zeros((ny, nx), bool)
    free[2:5, 2:6] = True  # A: 3 x 4 cells
    free[10:12, 10:12] = True  # B: 2 x 2
    free[15, 20] = True  # C: one cell
    free[18, 0:2] = True  # D: two cells on the left edge (ghost datum)
    log_u = np.full((ny, nx), -np.inf)
    log_u[1, 3], log_u[5, 2] = -1.0, -3.0  # A's data
    log_u[9, 10] = -800.0  # B: far below 1e-308
    log_u[15, 21] = -5.0  # C
    ghost = {"left": np.zeros(ny)}
    ghost["left"][18] = 1e-3  # D's datum: the edge value left of (18, 0)
    cx, cy = np.ones((ny, nx + 1)), np.ones((ny + 1, nx))
    cx[:, 0] = cx[:, -1] = 2.0  # edge faces half a cell away
    cy[0, :] = cy[-1, :] = 2.0
    cx[3, 4] = 0.0  # a no-flux face inside A
    problem = GridProblem(cx, cy, ~free, np.zeros((ny, nx)), np.zeros((ny, nx), bool), ghost)
    return problem, log_u, free


def dense_pocket(problem, log_u, cells):
    """log U of one pocket by a dense solve, face by face."""
    ny, nx = problem.shape
    g = problem.edge_values()
    where = {c: n for n, c in enumerate(cells)}
    data = []  # (row, conductance, log datum)
    a = np.zeros((len(cells), len(cells)))
    for n, (i, j) in enumerate(cells):
        for di, dj, c, side, along in ((0, -1, problem.cx[i, j], "left", i), (0, 1, problem.cx[i, j + 1], "right", i),
                                       (-1, 0, problem.cy[i, j], "bottom", j), (1, 0, problem.cy[i + 1, j], "top", j)):
            if c == 0:
                continue
            a[n, n] += c
            p, q = i + di, j + dj
            if (p, q) in where:
                a[n, where[(p, q)]] -= c
            elif 0 <= p < ny and 0 <= q < nx:
                if np.isfinite(log_u[p, q]):
                    data.append((n, c, log_u[p, q]))
            elif g[side][along] > 0:
                data.append((n, c, np.log(g[side][along])))
    log_s = max(d for _, _, d in data)
    b = np.zeros(len(cells))
    for n, c, d in data:
        b[n] += c * np.exp(d - log_s)
    return log_s + np.log(np.linalg.solve(a, b))


def test_small_pockets_together_match_each_pocket_solved_alone():
    problem, log_u, free = pockets()
    labels, count = ndimage.label(free)
    assert count == 4
    ii, jj = np.nonzero(free)
    got = np.full(free.shape, -np.inf)
    got[ii, jj] = _solve_small(problem, log_u, ii, jj, labels[ii, jj])
    for k in range(1, count + 1):
        cells = [tuple(c) for c in np.argwhere(labels == k)]
        expected = dense_pocket(problem, log_u, cells)
        np.testing.assert_allclose([got[c] for c in cells], expected, rtol=0, atol=1e-12)
    # by the maximum principle each cell lies below its pocket's largest datum and above (its face to that
    # datum / its diagonal) x the datum: B 800 orders down (1 of 4 faces), D fed by the edge ghost (2 of 5)
    assert -800 - np.log(4) <= got[10, 10] < -800
    assert np.log(1e-3) + np.log(2 / 5) <= got[18, 0] < np.log(1e-3)
