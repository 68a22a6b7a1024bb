"""Inside cosim.heap.kept_heap a freed large array's pages serve the next one (no new resident pages);
outside, glibc maps every array over 32 MB afresh, and the block returns the memory when it ends.

Each measurement runs in a fresh interpreter: what malloc does with a large request depends on the
process's heap history.  After a kept block that left a large free chunk below a live allocation,
a later array is served from that chunk and reuses a freed one's pages outside any block too -- seen
in CI, where earlier tests on the same worker had run field solves, and pinned below.
"""

import json
import os
import resource
import subprocess
import sys

import pytest

SIZE = 48 << 20  # bytes: above glibc's largest mmap threshold (32 MB), so malloc would map it afresh
PAGES = SIZE // resource.getpagesize()

PROBE = f"""
import json, resource, sys
import numpy as np
from cosim import heap
from cosim.hugepages import no_huge_pages

SIZE = {SIZE}

def resident():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize()

def second():
    # pages brought in while a second array of SIZE bytes is filled after a first was filled and freed
    # (4 KB pages: numpy's huge-page advice off, as in a field solve), counted as the growth of the resident
    # set, which does not depend on the kernel's minor-fault accounting (ru_minflt)
    with no_huge_pages():
        a = np.empty(SIZE // 8)
        a.fill(1.0)
        del a
        before = resident()
        b = np.empty(SIZE // 8)
        b.fill(2.0)
        grown = resident() - before
        del b
    return grown // resource.getpagesize()

out = {{"libc": heap._libc() is not None, "enabled": heap.enabled()}}
scenario = sys.argv[1]
if scenario == "kept":
    out["outside"] = second()
    with heap.kept_heap():
        out["first"] = second()
        with heap.kept_heap():  # nested: still kept
            out["nested"] = second()
        out["inside"] = second()  # the inner block's end did not restore the defaults
        out["held"] = resident()
    out["after"] = resident()
    out["restored"] = second()
elif scenario == "off":
    with heap.kept_heap():
        out["inside"] = second()
elif scenario == "pinned_chunk":
    out["before"] = second()
    with heap.kept_heap():
        big = [np.ones(20 << 20) for _ in range(3)]  # 480 MB from the heap
        top = np.ones(1 << 16)  # a live 512 KB array above them: the heap cannot shrink below it
        del big
    out["after"] = second()
print(json.dumps(out))
"""


def probe(scenario: str, **env: str) -> dict:
    environ = {k: v for k, v in os.environ.items() if k not in ("COSIM_KEEP_HEAP", "COSIM_HUGE_PAGES")}
    done = subprocess.run(
        [sys.executable, "-c", PROBE, scenario], env={**environ, **env}, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["libc"], "the test machine runs glibc (Debian): mallopt must be found"
    return out


@pytest.fixture(scope="module")
def kept() -> dict:
    return probe("kept")


def test_outside_every_page_of_a_new_large_array_is_brought_in(kept):
    assert kept["outside"] > 0.9 * PAGES


def test_freed_pages_are_reused_inside_nested_blocks_too(kept):
    assert kept["first"] < 0.01 * PAGES and kept["nested"] < 0.01 * PAGES and kept["inside"] < 0.01 * PAGES


def test_the_memory_is_returned_and_the_defaults_restored_after(kept):
    assert kept["held"] - kept["after"] > 0.9 * SIZE  # malloc_trim gave the kept array's pages back
    assert kept["restored"] > 0.9 * PAGES


def test_turned_off_by_the_environment():
    out = probe("off", COSIM_KEEP_HEAP="off")
    assert not out["enabled"]
    assert out["inside"] > 0.9 * PAGES


def test_a_free_chunk_left_below_a_live_array_serves_later_arrays():
    """The history dependence the module docstring names: after the block, the 480 MB free chunk under the
    live array is no longer mapped (malloc_trim), but malloc takes the next 48 MB arrays from it, not from
    mmap, so the second one reuses the first one's pages although no block is active."""
    out = probe("pinned_chunk")
    assert out["before"] > 0.9 * PAGES
    assert out["after"] < 0.01 * PAGES
