"""cosim.export.compiler.cached_library: $CC, the cache folder fallbacks, atomic writes, entries keyed
by content hash and verified before loading, private cache folders only (issue 10)."""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import stat
import subprocess
import sys
import threading

import pytest

from cosim.export import compiler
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
    private = tmp_path / "tmp" / f"hpf-cosim-{os.getuid()}" / "x"
    assert cache_dir("x") == private
    monkeypatch.delenv("COSIM_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    assert cache_dir("x") == private
    assert stat.S_IMODE(private.stat().st_mode) == stat.S_IMODE(private.parent.stat().st_mode) == 0o700


def test_a_truncated_cached_library_is_detected_and_rebuilt(monkeypatch, tmp_path, caplog):
    caplog.set_level(logging.WARNING, "cosim.export.compiler")
    """A cached library cut short (what made later runs die with SIGBUS) fails its content hash:
    it is deleted and rebuilt, never returned for loading."""
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    lib = cached_library(CODE, "answer", "test")
    good = lib.read_bytes()
    assert lib.name == f"answer_{lib.name.split('_')[1].split('.')[0]}.{hashlib.sha256(good).hexdigest()[:32]}.so"
    lib.write_bytes(good[: len(good) // 2])  # truncated in place (a full disk, a killed copy)
    again = cached_library(CODE, "answer", "test")
    assert again == lib and again.read_bytes() == good  # rebuilt, the same bytes
    assert "does not match its hash" in caplog.text
    loaded = tmp_path / "loaded.so"  # load a copy: the cached file is rewritten in place below, and a library
    shutil.copyfile(again, loaded)    # changed under its mapping crashes the process's exit (a forked child's exit(3))
    assert ctypes.CDLL(str(loaded)).answer() == 42
    altered = good.replace(b"\x2a\x00\x00\x00", b"\x2b\x00\x00\x00", 1)  # mov $42 -> $43: same size
    assert altered != good
    lib.write_bytes(altered)
    assert cached_library(CODE, "answer", "test").read_bytes() == good
    assert sorted(os.listdir(lib.parent)) == [lib.name]


def test_the_key_includes_the_compiler_version(monkeypatch, tmp_path):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    first = cached_library(CODE, "answer", "test")
    monkeypatch.setattr(compiler, "compiler_version", lambda cc: "cc 99.0 (a newer compiler)")
    second = cached_library(CODE, "answer", "test")
    assert second != first and second.name.split(".")[0] != first.name.split(".")[0]


@pytest.mark.parametrize("how", ["world-writable", "group-writable", "foreign-owned", "parent without sticky bit"])
def test_an_unsafe_cache_folder_is_avoided_for_a_private_one(monkeypatch, tmp_path, caplog, how):
    caplog.set_level(logging.WARNING, "cosim.export.compiler")
    shared = tmp_path / "shared"
    (shared / "test").mkdir(parents=True)
    if how == "world-writable":
        os.chmod(shared / "test", 0o777)
    elif how == "group-writable":
        os.chmod(shared / "test", 0o770)
    elif how == "foreign-owned":
        monkeypatch.setattr(compiler, "_uid", lambda: os.getuid() + 4242)  # as if another user owned it
    else:
        os.chmod(shared, 0o777)
    monkeypatch.setenv("COSIM_CACHE", str(shared))
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    if how == "foreign-owned":  # every folder is someone else's then: refused with the reasons
        with pytest.raises(ExportError, match=r"no private writable cache folder .*shared/test \(owned by uid \d+, "
                                              r"not by you .*set COSIM_CACHE to a folder of your own"):
            cache_dir("test")
        return
    private = cache_dir("test")
    assert private == tmp_path / "tmp" / f"hpf-cosim-{os.getuid()}" / "test"
    assert stat.S_IMODE(private.stat().st_mode) == 0o700
    assert f"{shared / 'test'} (" in caplog.text and "not used" in caplog.text
    assert cached_library(CODE, "answer", "test").parent == private
    assert sorted(os.listdir(shared / "test")) == []  # nothing written into the shared folder


FUSED_RUN = """
from cosim.blocks.model_block import ModelBlock
from cosim.blocks.signals import Constant
from cosim.simulate import Settings, simulate
from cosim.system import System
s = System("s", [ModelBlock("robot", "ddr_kinematic"), Constant("w", {"omega_R": 1.0, "omega_L": 0.5})],
           [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L")])
print(repr(float(simulate(s, Settings(stop_time=1.0, step=0.01, fused=True, compile_c=True))["robot.x"].iloc[-1])))
"""


def test_the_next_run_after_a_truncated_library_rebuilds_it_and_works(tmp_path):
    """Two processes running the compiled fused path: the first fills the cache, its library is
    cut to 4 kB (the first pages of an ELF), the second run rebuilds it and gives the same result."""
    env = {**os.environ, "COSIM_CACHE": str(tmp_path), "OMP_NUM_THREADS": "1"}
    first = subprocess.run([sys.executable, "-c", FUSED_RUN], env=env, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    (lib,) = (tmp_path / "fused").glob("*.so")
    good = lib.read_bytes()
    lib.write_bytes(good[:4096])
    second = subprocess.run([sys.executable, "-c", FUSED_RUN], env=env, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    assert second.stdout == first.stdout and float(first.stdout) > 0.1
    assert "does not match its hash" in second.stderr
    assert lib.read_bytes() == good
