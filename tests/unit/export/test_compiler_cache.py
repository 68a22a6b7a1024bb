"""cosim.export.compiler.cached_library: $CC, the cache folder fallbacks, atomic writes."""

from __future__ import annotations

import ctypes
import os
import stat
import threading

import pytest

from cosim.export.compiler import cache_dir, cached_library
from cosim.export.description import ExportError

CODE = "int answer(void) { return 42; }\n"


def test_library_is_cached_by_code_and_compiler_and_written_atomically(monkeypatch, tmp_path):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    results, errors = [], []

    def build():
        try:
            results.append(cached_library(CODE, "answer", "test"))
        except Exception as err:  # pragma: no cover - reported below
            errors.append(err)

    threads = [threading.Thread(target=build) for _ in range(4)]  # concurrent builds of one library
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(set(results)) == 1
    lib = results[0]
    assert lib.parent == tmp_path / "test" and sorted(os.listdir(lib.parent)) == [lib.name]  # no partial files
    assert ctypes.CDLL(str(lib)).answer() == 42
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(lib.stat().st_mode) == 0o755 & ~mask
    assert cached_library(CODE, "answer", "test") == lib


def test_cc_is_honoured_and_a_missing_compiler_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(ExportError, match="C compiler .*no-such-cc.* not found"):
        cached_library(CODE, "answer", "test")


def test_an_unwritable_cache_falls_back_to_the_temp_folder(monkeypatch, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("COSIM_CACHE", str(blocker))
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    assert cache_dir("x") == tmp_path / "tmp" / "hpf-cosim" / "x"
    monkeypatch.delenv("COSIM_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    assert cache_dir("x") == tmp_path / "tmp" / "hpf-cosim" / "x"
