"""The wheel a `pip install` user gets: the paper's studies, fields and examples as package data
(`cosim examples`), `cosim run` of a shipped study from any folder, py.typed, python -m cosim."""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _source_copy(dest: pathlib.Path) -> pathlib.Path:
    """The checkout's tracked files copied to ``dest``: setuptools builds in the source tree (``build/``,
    ``*.egg-info``), so two xdist workers building from the checkout itself race each other."""
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in filter(None, listed.decode().split("\0")):
        if (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    return dest


def _check(args: list[str]) -> None:
    done = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{' '.join(args)} exited {done.returncode}:\n{done.stdout}\n{done.stderr}"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel built from a copy of this checkout and unpacked (``pip install --target``) into a folder."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = _source_copy(tmp / "src")
    _check([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp), str(source)])
    wheel = next(tmp.glob("hpf_cosim-*.whl"))
    target = tmp / "site"
    _check([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(wheel)])
    return wheel, target


def _run(target: pathlib.Path, cwd: pathlib.Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(target)}  # ahead of the checkout's editable install
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_the_wheel_ships_studies_fields_examples_and_markers(installed):
    wheel, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {f"cosim/studies/{p.relative_to(ROOT / 'studies').as_posix()}" for p in (ROOT / "studies").rglob("*")
               if p.is_file()}
    assert shipped and shipped <= names, sorted(shipped - names)
    assert {"cosim/py.typed", "cosim/__main__.py", "hpf_models/__init__.py", "cosim/blocks/me_engine.c"} <= names
    assert not [n for n in names if n.startswith(("models/", "tests/"))]


def test_a_pip_user_lists_copies_and_runs_shipped_studies_from_any_folder(installed, tmp_path):
    _, target = installed
    where = _run(target, tmp_path, "-c", "import cosim, cosim.examples as e; print(cosim.__file__); print(e.root())")
    module, root = where.stdout.split()
    assert module.startswith(str(target)) and root.startswith(str(target)), where.stderr
    listing = _run(target, tmp_path, "-m", "cosim", "examples", "list")
    line = next(x for x in listing.stdout.splitlines() if x.startswith("paper/7_2_guidance_tracking.yaml "))
    assert listing.returncode == 0 and line.split(None, 1)[1].startswith("study: Paper 7.2: a kinematic FSR tracks")
    copied = _run(target, tmp_path, "-m", "cosim", "examples", "copy", "mine")
    assert copied.returncode == 0, copied.stderr
    assert (tmp_path / "mine" / "paper" / "7_10_cluttered.yaml").is_file() and (tmp_path / "mine" / "fields" / "maze.png").is_file()
    again = _run(target, tmp_path, "-m", "cosim", "examples", "copy", "mine")
    assert again.returncode == 2 and again.stderr.startswith("error: ") and "exist already" in again.stderr
    run = _run(target, tmp_path, "-m", "cosim", "run", "studies/paper/7_2_guidance_tracking.yaml", "--quick")
    assert run.returncode == 0, run.stderr
    summary = json.loads((tmp_path / "out" / "7_2_guidance_tracking" / "summary.json").read_text())
    assert summary["passed"] is True and summary["quick"] is True
