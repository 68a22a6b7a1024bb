"""Inside cosim.heap.kept_heap a freed large array's pages serve the next one (no new page faults);
outside, glibc maps every array over 32 MB afresh, and the block returns the memory when it ends."""

import resource

import numpy as np
import pytest

from cosim import heap
from cosim.hugepages import no_huge_pages

SIZE = 48 << 20  # bytes: above glibc's largest mmap threshold (32 MB), so malloc would map it afresh


def faults_of_second_array() -> int:
    """Minor page faults while a second array of SIZE bytes is filled, after a first one was filled and freed
    (4 KB pages: numpy's huge-page advice off, as in a field solve)."""
    with no_huge_pages():
        return _faults_of_second_array()


def _faults_of_second_array() -> int:
    a = np.empty(SIZE // 8)
    a.fill(1.0)
    del a
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    b = np.empty(SIZE // 8)
    b.fill(2.0)
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    del b
    return faults


def resident() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize()


@pytest.fixture
def glibc(monkeypatch):
    monkeypatch.delenv("COSIM_KEEP_HEAP", raising=False)
    monkeypatch.delenv("COSIM_HUGE_PAGES", raising=False)
    assert heap._libc() is not None, "the test machine runs glibc (Debian): mallopt must be found"


def test_freed_pages_are_reused_inside_and_returned_after(glibc):
    pages = SIZE // resource.getpagesize()
    assert faults_of_second_array() > 0.9 * pages  # outside: every page of the new array faults in
    with heap.kept_heap():
        first = faults_of_second_array()
        with heap.kept_heap():  # nested: still kept
            nested = faults_of_second_array()
        inside = faults_of_second_array()  # the inner block's end did not restore the defaults
        held = resident()
    after = resident()
    assert first < 0.01 * pages and nested < 0.01 * pages and inside < 0.01 * pages
    assert held - after > 0.9 * SIZE  # malloc_trim gave the kept array's pages back
    assert faults_of_second_array() > 0.9 * pages  # the defaults are back


def test_turned_off_by_the_environment(glibc, monkeypatch):
    monkeypatch.setenv("COSIM_KEEP_HEAP", "off")
    assert not heap.enabled()
    with heap.kept_heap():
        assert faults_of_second_array() > 0.9 * SIZE // resource.getpagesize()
