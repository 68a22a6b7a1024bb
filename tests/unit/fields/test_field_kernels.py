"""First run: the numba kernels compile before (not inside) the timed solve, with a message when the
on-disk cache is missing; `cosim field` shows it and long solves' progress on stderr."""

import argparse
import logging
import time

from cosim.fields import kernels
from cosim.fields.command import run


def test_kernels_are_cached_on_disk_and_compiled_outside_the_solve(monkeypatch, caplog):
    monkeypatch.setattr(kernels, "_ready", False)
    seen = []
    with caplog.at_level(logging.INFO, logger="cosim.fields"):
        kernels.ensure_compiled(seen.append)
    assert kernels.cached()  # every kernel has its index file: a second process loads, not compiles
    assert seen == [] and kernels.MESSAGE not in caplog.text  # cached: no message
    t0 = time.perf_counter()
    assert kernels.ensure_compiled(seen.append) == 0.0 and time.perf_counter() - t0 < 1e-3  # once per process


def test_first_run_says_it_is_compiling(monkeypatch, studies, tmp_path, capsys):
    monkeypatch.setattr(kernels, "_ready", False)
    monkeypatch.setattr(kernels, "cached", lambda: False)  # as in a fresh install
    from cosim.cli import main

    assert main(["field", str(studies / "neumann.yaml"), "--out", str(tmp_path / "o"), "--no-plot"]) == 0
    assert "compiling solver kernels (first run only)" in capsys.readouterr().err  # the CLI shows library logs


def test_cosim_run_says_it_is_compiling_unless_quiet(monkeypatch, tmp_path, capsys):
    """A study with a grid field compiles the kernels inside `cosim run` too (not only `cosim field`)."""
    from cosim.cli import main

    study = tmp_path / "grid.yaml"
    study.write_text("""\
name: grid
field:
  workspace: {extent: [0, 10, 0, 10], resolution: 0.5, start: [2, 2], target: [8, 8]}
blocks:
  robot: {model: ddr_kinematic, start: {x: 2.0, y: 2.0, theta: 0.0}}
  controller: {model: sync_kinematic_ddr, parameters: {K1: 1.0, K2: 4.0}}
  guidance: {field: field}
connections:
  - robot.x -> guidance.x
  - robot.y -> guidance.y
  - robot.x -> controller.x
  - robot.y -> controller.y
  - robot.theta -> controller.theta
  - guidance.gx -> controller.gx
  - guidance.gy -> controller.gy
  - controller.omega_R -> robot.omega_R
  - controller.omega_L -> robot.omega_L
simulation: {stop_time: 0.1, step: 0.01}
outputs: {plots: []}
""")
    monkeypatch.setattr(kernels, "cached", lambda: False)  # as in a fresh install
    for quiet, shown in ((["-q"], False), ([], True)):
        monkeypatch.setattr(kernels, "_ready", False)
        assert main(["run", str(study), "--out", str(tmp_path / f"o{len(quiet)}"), "--no-progress", *quiet]) == 0
        assert (kernels.MESSAGE in capsys.readouterr().err) is shown


LAZY_PROBE = """
import json, sys
import numpy as np
from numba.core.registry import CPUDispatcher
from cosim.fields import SolverSpec, Workspace, WorkspaceSpec, kernels, multigrid, rescaled, replan, block, solve

def signatures():
    out = {}
    for mod in (multigrid, rescaled, replan, block):
        for name in dir(mod):
            obj = getattr(mod, name)
            for i, d in enumerate(obj if isinstance(obj, tuple) else (obj,)):
                if isinstance(d, CPUDispatcher):
                    out[f"{mod.__name__}.{name}[{i}]"] = len(d.signatures)
    return out

kernels.ensure_compiled()
before = signatures()
ws = Workspace(WorkspaceSpec(extent=[0, 49, 0, 49], resolution=0.25, start=[46.5, 46.5], target=[2.5, 2.5],
                             map={"file": sys.argv[1], "extent": [0, 49, 0, 49], "kind": "occupancy"}), source="maze")
sol = solve(ws, SolverSpec(backend="multigrid"))
after = signatures()
print(json.dumps({"stages": sol.info.note, "new": {k: v for k, v in after.items() if before.get(k) != v}}))
"""


def test_a_rescaled_maze_solve_compiles_nothing_after_the_warm_up(studies):
    """Every kernel signature a rescaled maze solve uses is compiled (or loaded) by ensure_compiled, so none
    is compiled inside the timed solve: a band's interface once compiled a second signature there (its log U
    is a view into the grid's: 0.3 s of a 0.45 s first solve at 980^2).  A fresh process: the dispatchers
    start empty."""
    import json
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", LAZY_PROBE, str(studies / "maze.png")], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert "rescaled stages" in out["stages"]  # bands were solved (the interface of a view ran)
    assert out["new"] == {}
