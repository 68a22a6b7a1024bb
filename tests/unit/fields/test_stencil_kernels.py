"""The multigrid's stencil kernels against a numpy computation of the same formulas: the residual
f - A e and one red-black Gauss-Seidel sweep, on free cells that touch all four edges of the grid
(the kernels update cells with four in-grid neighbours without bounds tests, and the others with
them), for face arrays and for the scalar conductance of a uniform level, serial and threaded."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cosim.fields import multigrid as mgmod


def _neighbours(e: np.ndarray, cx, cy) -> np.ndarray:
    """sum over in-grid neighbours of face conductance x e (fixed cells hold e = 0)."""
    ny, nx = e.shape
    cx = np.broadcast_to(cx, (ny, nx + 1)) if np.ndim(cx) == 0 else cx
    cy = np.broadcast_to(cy, (ny + 1, nx)) if np.ndim(cy) == 0 else cy
    s = np.zeros_like(e)
    s[:, 1:] += cx[:, 1:-1] * e[:, :-1]
    s[:, :-1] += cx[:, 1:-1] * e[:, 1:]
    s[1:, :] += cy[1:-1, :] * e[:-1, :]
    s[:-1, :] += cy[1:-1, :] * e[1:, :]
    return s


def _case(seed: int, ny: int, nx: int, uniform: bool):
    rng = np.random.default_rng(seed)
    fixed = rng.random((ny, nx)) < 0.25
    fixed[0, 0] = fixed[-1, -1] = False  # free cells in the corners: edge rows and columns at both ends
    kx, ky = rng.uniform(0.5, 2.0, 2)  # a uniform level's interior faces (non-square cells: kx != ky)
    cx = np.full((ny, nx + 1), kx) if uniform else rng.uniform(0.5, 2.0, (ny, nx + 1))
    cy = np.full((ny + 1, nx), ky) if uniform else rng.uniform(0.5, 2.0, (ny + 1, nx))
    cx[:, [0, -1]], cy[[0, -1], :] = 2 * kx, 2 * ky  # Dirichlet edge faces
    lv = mgmod._level(cx, cy, fixed, np.zeros((ny, nx)))
    free = lv.free != 0
    e = np.where(free, rng.normal(size=(ny, nx)), 0.0)
    f = np.where(free, rng.normal(size=(ny, nx)), 0.0)
    faces = (float(kx), float(ky)) if uniform else (lv.cx, lv.cy)
    return lv, free, e, f, faces


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 23), st.integers(2, 23), st.booleans(), st.integers(0, 1),
       st.integers(0, 1))
def test_residual_and_sweep_match_numpy(seed, ny, nx, uniform, first, parallel):
    lv, free, e, f, (cx, cy) = _case(seed, ny, nx, uniform)
    parts = mgmod._partition(lv.ptr, lv.runs, 3 if parallel else 1)
    scale = 1.0 + np.abs(f).max() + 8 * np.abs(e).max()
    r = np.zeros_like(e)
    dot = mgmod._RESIDUAL[parallel](e, f, cx, cy, lv.diag, r, lv.ptr, lv.runs, parts)
    expected = np.where(free, f - lv.diag * e + _neighbours(e, cx, cy), 0.0)
    assert np.abs(r - expected).max() <= 1e-13 * scale
    assert dot == pytest.approx(float((e * expected).sum()), rel=1e-12, abs=1e-12 * scale * e.size)
    zero_f = np.zeros_like(e)  # f given as the scalar 0: q = -A e
    assert np.abs(mgmod._RESIDUAL[parallel](e, 0.0, cx, cy, lv.diag, zero_f, lv.ptr, lv.runs, parts)
                  - float((e * np.where(free, -lv.diag * e + _neighbours(e, cx, cy), 0.0)).sum())) <= 1e-11 * scale ** 2
    i, j = np.indices(e.shape)
    colour = [free & ((i + j) % 2 == c) for c in (0, 1)]
    for zero in (False, True):
        start = np.zeros_like(e) if zero else e
        swept = start.copy()
        mgmod._SWEEP[parallel](swept, f, cx, cy, lv.inv_diag, first, zero, lv.ptr, lv.runs, parts)
        ref = start.copy()
        for c in (first, 1 - first):  # red-black: each colour from the other's current values
            ref = np.where(colour[c], (f + _neighbours(ref, cx, cy)) * lv.inv_diag, ref)
        assert np.abs(swept - ref).max() <= 1e-13 * scale


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 23), st.integers(2, 23), st.integers(0, 1), st.integers(0, 1))
def test_uniform_level_kernels_equal_the_face_array_kernels_bit_for_bit(seed, ny, nx, first, parallel):
    """With scalar conductances the kernels compute an inner cell's diagonal (and its inverse) instead of
    reading it: the same numbers as with the level's face and diagonal arrays, to the last bit."""
    lv, free, e, f, (kx, ky) = _case(seed, ny, nx, True)
    parts = mgmod._partition(lv.ptr, lv.runs, 2 if parallel else 1)
    out = []
    for cx, cy in ((kx, ky), (lv.cx, lv.cy)):
        r = np.zeros_like(e)
        dot = mgmod._RESIDUAL[parallel](e, f, cx, cy, lv.diag, r, lv.ptr, lv.runs, parts)
        swept = [e.copy(), np.zeros_like(e)]
        for zero, x in zip((False, True), swept):
            mgmod._SWEEP[parallel](x, f, cx, cy, lv.inv_diag, first, zero, lv.ptr, lv.runs, parts)
        out.append((r, dot, *swept))
    (r, dot, swept, zero_swept), (r2, dot2, swept2, zero_swept2) = out
    assert np.array_equal(r, r2) and np.array_equal(swept, swept2) and np.array_equal(zero_swept, zero_swept2)
    # the sum e.r may be reassociated (vectorized), and threads group their partial sums either way
    assert abs(dot - dot2) <= 1e-14 * float(np.abs(e * r).sum())


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 30), st.integers(2, 23), st.booleans(), st.integers(0, 1),
       st.integers(0, 1), st.integers(1, 9))
def test_two_fused_sweeps_equal_two_sweeps_bit_for_bit(seed, ny, nx, uniform, first, zero, chunks):
    """The second sweep trailing the first in one pass (multigrid._sweep2_py) updates every cell from the
    values two separate sweeps give it, for any split of the rows into chunks (of one row, or empty)."""
    lv, free, e, f, (cx, cy) = _case(seed, ny, nx, uniform)
    splits = [mgmod._partition(lv.ptr, lv.runs, chunks), np.unique(np.r_[0, np.sort(
        np.random.default_rng(seed).integers(0, ny + 1, chunks)), ny]).astype(np.int64)]
    start = np.zeros_like(e) if zero else e
    expected = start.copy()
    for n in range(2):
        mgmod._SWEEP[0](expected, f, cx, cy, lv.inv_diag, first, bool(zero) and n == 0, lv.ptr, lv.runs,
                        np.array([0, ny]))
    for parallel in (0, 1):
        for parts in splits:
            got = start.copy()
            mgmod._SWEEP2[parallel](got, f, cx, cy, lv.inv_diag, first, bool(zero), lv.ptr, lv.runs, parts,
                                    got, lv.inv_w, lv.links, lv.ptr, lv.runs, lv.ptr, lv.runs, False)
            assert np.array_equal(got, expected)
