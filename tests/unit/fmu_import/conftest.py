"""Session fixtures: the C test FMUs and a CasADi FMI 3 ME FMU, compiled once per session; a private
temporary-files folder per test (private_tmp)."""

from __future__ import annotations

import importlib.util
import tempfile
from pathlib import Path

import pytest

_BUILD = Path(__file__).resolve().parents[2] / "fmus_src" / "build.py"


def _builder():
    spec = importlib.util.spec_from_file_location("fmus_src_build", _BUILD)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """name -> path of each test FMU (dahlquist, bouncing_ball, staircase, feedthrough, ddr, casadi_osc)."""
    build = _builder()
    out = tmp_path_factory.mktemp("fmus")
    paths = {name: build.build_fmu(name, out) for name in build.C_FMUS}
    paths["casadi_osc"] = build.build_casadi_fmu(out)
    return paths


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """A temporary-files folder of the test's own, to see what is left in it."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setenv("TMPDIR", str(folder))
    monkeypatch.setattr(tempfile, "tempdir", None)
    yield folder
    tempfile.tempdir = None
