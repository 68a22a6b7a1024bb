"""The rescaled solve's one-pass interface and unknown-cell kernels against numpy's mask algebra."""

import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from cosim.fields.rescaled import _interface, _unknown

VALUES = st.sampled_from([-np.inf, 0.0, -3.5, np.nan, np.inf])


def dilate(mask: np.ndarray) -> np.ndarray:
    """mask grown by one 4-neighbour step, by padding and shifting (independent of the module's helper)."""
    p = np.pad(mask, 1)
    return p[1:-1, 1:-1] | p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]


@settings(max_examples=200, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 9), st.integers(1, 9))), st.data())
def test_interface_and_unknown_cells_match_the_mask_algebra(mask, data):
    known = data.draw(arrays(np.float64, mask.shape, elements=VALUES))
    fixed = data.draw(arrays(np.bool_, mask.shape))
    interface, seeds = _interface(mask, known)
    expected = ~mask & dilate(mask) & np.isfinite(known)  # outside the region, next to it, with a finite value
    assert np.array_equal(interface, expected)
    assert np.array_equal(seeds, mask & dilate(expected))
    assert np.array_equal(_unknown(fixed, known), ~fixed & ~np.isfinite(known))
