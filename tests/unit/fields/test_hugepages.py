"""Field solves run with numpy's transparent-huge-page advice off (first touch of fresh arrays compacts
memory where THP defrag is "madvise": 7.9 s against 2.45 s for a first 2048^2 solve), restored after."""

import numpy as np

from cosim.fields import SolverSpec, Workspace, WorkspaceSpec, solve, solvers
from cosim.hugepages import _setter, no_huge_pages


def state() -> bool:
    switch = _setter()
    previous = switch(False)
    switch(previous)
    return previous


def test_the_advice_is_off_inside_and_restored_after(monkeypatch):
    monkeypatch.delenv("COSIM_HUGE_PAGES", raising=False)
    switch = _setter()
    original = switch(True)
    try:
        with no_huge_pages():
            assert state() is False
        assert state() is True
        switch(False)
        with no_huge_pages():
            assert state() is False
        assert state() is False
        monkeypatch.setenv("COSIM_HUGE_PAGES", "on")
        switch(True)
        with no_huge_pages():
            assert state() is True
    finally:
        switch(original)


def test_solve_runs_without_the_advice(monkeypatch):
    monkeypatch.delenv("COSIM_HUGE_PAGES", raising=False)
    seen = []
    inner = solvers._solve
    monkeypatch.setattr(solvers, "_solve", lambda ws, spec: seen.append(state()) or inner(ws, spec))
    switch = _setter()
    original = switch(True)
    try:
        ws = Workspace(WorkspaceSpec(extent=[0, 1, 0, 1], resolution=0.1, target=[0.5, 0.5]))
        sol = solve(ws, SolverSpec())
        assert seen == [False] and state() is True
        assert np.isfinite(sol.log_u[~sol.problem.fixed]).all()
    finally:
        switch(original)


def test_cli_commands_run_without_the_advice(monkeypatch):
    import cosim.fields.command as command
    from cosim.cli import main

    monkeypatch.delenv("COSIM_HUGE_PAGES", raising=False)
    seen = []
    monkeypatch.setattr(command, "run", lambda args: seen.append(state()) or 0)
    switch = _setter()
    original = switch(True)
    try:
        assert main(["field", "anything.yaml"]) == 0
        assert seen == [False] and state() is True
    finally:
        switch(original)
