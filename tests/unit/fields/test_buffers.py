"""The work-array pool: arrays taken inside one block never share memory, a later block reuses what an
earlier one gave back, and nothing is pooled outside a block (large arrays there are fresh zeroed mappings)."""

import numpy as np

from cosim.fields import buffers

BIG = (600, 600)  # 2.9 MB of float64: pooled


def test_live_arrays_do_not_overlap_and_come_back_zeroed():
    with buffers.reuse():
        a, b = buffers.zeros(BIG), buffers.empty(BIG)
        b.fill(7.0)
        assert not np.shares_memory(a, b) and (a == 0).all()
        with buffers.reuse():
            c = buffers.zeros(BIG)
            c.fill(3.0)
            address = c.ctypes.data
        d = buffers.zeros(BIG)  # the inner block gave c's memory back: reused, zeroed
        assert d.ctypes.data == address and (d == 0).all() and (b == 7.0).all()
        e = buffers.empty((300, 300, 2), np.uint8)  # too small for the free buffers (no fit within 2x): fresh
        assert not any(np.shares_memory(e, x) for x in (a, b, d))


def test_small_arrays_and_arrays_outside_a_block_are_numpys():
    with buffers.reuse():
        assert buffers.empty((10, 10)).base is None  # not a view of a pooled buffer
    outside, mine = buffers.zeros(BIG), buffers.fresh(BIG, np.int32)
    assert buffers._pool.taken == [] and buffers._pool.free == []  # not pooled
    assert outside.dtype == np.float64 and (outside == 0).all() and mine.dtype == np.int32 and (mine == 0).all()
    outside[3, 4], mine[-1, -1] = 2.5, 7  # writable mappings of their own
    assert outside.sum() == 2.5 and mine.sum() == 7 and not np.shares_memory(outside, mine)


def test_the_outermost_block_frees_the_pool():
    with buffers.reuse():
        with buffers.reuse():
            buffers.empty(BIG)
        assert len(buffers._pool.free) == 1
    assert buffers._pool.free == [] and buffers._pool.taken == [] and buffers._pool.depth == 0
