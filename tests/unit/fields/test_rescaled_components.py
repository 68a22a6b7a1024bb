"""The rescaled solve's sub-domains: 4-connected components with their sizes and bounding boxes, as
scipy.ndimage (label, bincount, find_objects) numbers and bounds them, on random and maze-like masks."""

import numpy as np
from hypothesis import given, settings, strategies as st
from scipy import ndimage

from cosim.fields.rescaled import _components


def _check(todo: np.ndarray) -> None:
    labels, boxes = _components(todo)
    expected, count = ndimage.label(todo)  # default structure: 4-connectivity
    assert np.array_equal(labels, expected) and boxes.shape == (count + 1, 5)
    sizes = np.bincount(expected.ravel(), minlength=count + 1)
    for k, sl in enumerate(ndimage.find_objects(expected), start=1):
        assert boxes[k].tolist() == [sizes[k], sl[0].start, sl[0].stop, sl[1].start, sl[1].stop]


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.integers(1, 40), st.floats(0.0, 1.0), st.integers(0, 2**31 - 1))
def test_components_match_scipy_on_random_masks(ny, nx, density, seed):
    _check(np.random.default_rng(seed).random((ny, nx)) < density)


def test_components_match_scipy_on_corridors_and_many_pockets():
    todo = np.zeros((60, 90), bool)
    todo[::4, :] = True  # long corridors
    todo[:, ::7] |= np.arange(60)[:, None] % 8 < 4  # joined in places
    todo[2::4, 1::3] = True  # single-cell pockets: more labels than the initial table holds
    _check(todo)
    assert _components(todo)[1].shape[0] > 17
