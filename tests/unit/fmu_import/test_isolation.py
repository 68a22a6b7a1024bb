"""Process isolation of FMU blocks (issue 10): an FMU that segfaults, aborts, raises SIGBUS, exits or
hangs inside doStep ends its run with an FMUError naming block, function and time; the rows
before are kept and this (the master's) process goes on. Isolated results equal in-process ones."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest

from cosim.blocks.base import RunInfo
from cosim.blocks.fmu_api import FMUError
from cosim.blocks.fmu_block import FMUBlock, default_isolation, load_fmu
from cosim.blocks.fmu_loop import fmu_loop_unsupported
from cosim.blocks.fmu_process import FMUCrashError
from cosim.blocks.signals import Constant
from cosim.cli import main
from cosim.simulate import Settings, simulate
from cosim.system import System

from test_import_system import loop

SETTINGS = Settings(stop_time=1.0, step=0.1)


def hazard(fmus, fmu: str = "hazard", mode: int = 0, at: float = 0.5, **options) -> System:
    block = FMUBlock("plant", fmus[fmu], params={"mode": mode, "at": at, "k": -2.0}, **options)
    return System("s", [block], [])


def expected_x(times: np.ndarray) -> np.ndarray:
    """x(t) of der(x) = -2 x, x(0) = 1, by the FMU's RK4 with one sub-step of 0.1 per step,
    computed here: x_{k+1} = x_k * R(-0.2), R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24."""
    z = -2.0 * 0.1
    return (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** np.round(times / 0.1)


CRASHES = {1: "crashed the FMU process (SIGSEGV: Segmentation fault)", 2: "crashed the FMU process (SIGABRT: Aborted)",
           4: "crashed the FMU process (SIGBUS: Bus error)", 8: "ended the FMU process (exit status 3)",
           3: "did not return within 0.5 s (call_timeout); the FMU process was killed"}


@pytest.mark.parametrize("compiled", [True, False], ids=["supervised-loop", "socket"])
@pytest.mark.parametrize("fmu", ["hazard", "hazard3"])
@pytest.mark.parametrize("mode", list(CRASHES))
def test_a_crash_or_hang_in_do_step_ends_the_run_and_keeps_the_rows(fmus, fmu, mode, compiled):
    """Compiled: the C loop in a forked child, watched (cosim.blocks.fmu_loop_process); else the Python
    loop with the FMU behind a socket (cosim.blocks.fmu_process). The same outcome either way."""
    settings = Settings(stop_time=1.0, step=0.1, compiled=compiled)
    result = simulate(hazard(fmus, fmu, mode, isolation="process", call_timeout=0.5), settings)
    fmi = "fmi3" if fmu.endswith("3") else "fmi2"
    assert result.stopped == (f"FMU block 'plant': {fmi}DoStep at t=0.5 {CRASHES[mode]} "
                              "(the run stopped; rows before t=0.5 are kept)")
    times = result.frame["time"].to_numpy()
    np.testing.assert_allclose(times, np.arange(6) * 0.1, rtol=0, atol=1e-15)  # 0 .. 0.5: the doStep from 0.5 failed
    np.testing.assert_allclose(result["plant.x"], expected_x(times), rtol=1e-14, atol=0)
    assert result.messages[-1].category == "error" and result.messages[-1].block == "plant"


def test_a_healthy_isolated_fmu_runs_to_the_end_as_in_process(fmus):
    ours = simulate(hazard(fmus, isolation="process"), SETTINGS)
    inside = simulate(hazard(fmus, isolation="none"), SETTINGS)
    assert ours.completed and inside.completed and len(ours.frame) == 11
    np.testing.assert_array_equal(ours.frame.to_numpy(), inside.frame.to_numpy())
    np.testing.assert_allclose(ours["plant.x"], expected_x(ours.frame["time"].to_numpy()), rtol=1e-14)


@pytest.mark.parametrize("algorithm", ["jacobi", "variable"])
@pytest.mark.parametrize("fmu", ["ddr", "ddr3"])
def test_an_isolated_plant_in_a_closed_loop_equals_in_process(fmus, algorithm, fmu):
    """Values both ways through the socket, and (variable step) FMU states saved and restored in the child."""
    settings = Settings(stop_time=1.0, step=0.2 if algorithm == "variable" else 0.05, algorithm=algorithm,
                        rtol=1e-4, atol=1e-6)
    robot = {"ddr": fmus["ddr"], "ddr3": fmus["ddr3"]}[fmu]
    runs = []
    for isolation in ("process", "none"):
        block = FMUBlock("robot", robot, params={"r": 1.0, "W": 1.0, "nsub": 1},
                         start={"x": 0.0, "y": -1.0, "theta": math.pi / 2}, isolation=isolation)
        runs.append(simulate(loop(block), settings))
    ours, inside = runs
    assert ours.completed and ours.statistics == inside.statistics
    if algorithm == "variable":
        assert ours.statistics["rejected"] > 0  # rolled back through fmi*SetFMUstate in the child
    np.testing.assert_array_equal(ours.frame.to_numpy(), inside.frame.to_numpy())


def test_model_exchange_through_the_process_equals_in_process(fmus):
    """A model-exchange FMU (derivatives, event iteration) stepped by the Python RK4 through the
    socket against the compiled RK4 in process: the same arithmetic."""
    runs = []
    for isolation in ("process", "none"):
        block = FMUBlock("osc", fmus["casadi_osc"], inputs={"F": 0.5}, substeps=4, isolation=isolation)
        runs.append(simulate(System("s", [block], []), Settings(stop_time=1.0, step=0.05)))
    assert runs[0].completed
    np.testing.assert_allclose(runs[0].frame.to_numpy(), runs[1].frame.to_numpy(), rtol=0, atol=1e-13)


def test_a_crash_at_initialization_names_the_file(fmus):
    """exit(3)-like deaths and errors before the first step are FMUErrors naming the FMU file."""
    block = FMUBlock("plant", fmus["hazard"], params={"mode": 7}, isolation="process")
    with pytest.raises(Exception) as info:
        block.initialize(RunInfo(0.0, 1.0, 0.1))
    assert str(info.value) == ("FMU block 'plant' (hazard.fmu): fmi2ExitInitializationMode returned Error at t=0: "
                               "ExitInitializationMode fails on purpose (mode 7)")


def test_a_call_after_the_crash_is_refused_and_terminate_is_safe(fmus):
    block = FMUBlock("plant", fmus["hazard"], params={"mode": 1, "at": 0.0}, isolation="process")
    state = block.initialize(RunInfo(0.0, 1.0, 0.1))
    with pytest.raises(FMUCrashError, match="SIGSEGV"):
        block.advance(0.0, 0.1, state, {})
    proc = state.instance._proc
    assert proc.returncode == -11  # reaped, no zombie
    with pytest.raises(FMUCrashError, match=r"fmi2GetReal at t=0 called after the FMU process ended"):
        block.outputs_at(0.0, state, {})
    block.terminate(state)  # idempotent, no error


def test_default_isolation_is_process_for_foreign_fmus(fmus, tmp_path):
    assert default_isolation(load_fmu(fmus["hazard"])) == "none"  # generationTool "hpf-cosim tests"
    assert FMUBlock("p", fmus["hazard"]).isolation == "none"
    foreign = tmp_path / "vendor.fmu"
    with zipfile.ZipFile(fmus["hazard"]) as zin, zipfile.ZipFile(foreign, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml":
                data = data.replace(b'generationTool="hpf-cosim tests"', b'generationTool="Vendor Tool 9"')
            zout.writestr(info, data)
    block = FMUBlock("p", foreign)
    assert block.isolation == "process"
    assert fmu_loop_unsupported(System("s", [block], [])) is None  # the compiled loop, in a supervised child
    assert FMUBlock("p", foreign, isolation="none").isolation == "none"
    assert FMUBlock("p", fmus["casadi_osc"]).isolation == "process"  # generated by CasADi
    with pytest.raises(ValueError, match=r"isolation must be one of 'auto', 'none', 'process', got 'thread'"):
        FMUBlock("p", foreign, isolation="thread")
    with pytest.raises(ValueError, match="call_timeout must be a positive number of seconds, got 0"):
        FMUBlock("p", foreign, call_timeout=0)


STUDY = """\
name: crash
blocks:
  plant:
    fmu: hazard.fmu
    parameters: {{mode: {mode}, at: 0.5, k: -2.0}}
    isolation: process
    call_timeout: 5
simulation: {{stop_time: 1.0, step: 0.1, fused: false}}
checks:
  - name: decays
    measure: {{type: band, signal: plant.x}}
    max: 1.0
"""


def test_a_study_with_a_crashing_isolated_fmu_keeps_its_rows_and_fails(fmus, tmp_path, capsys):
    (tmp_path / "hazard.fmu").write_bytes(fmus["hazard"].read_bytes())
    study = tmp_path / "crash.yaml"
    study.write_text(STUDY.format(mode=1))
    assert main(["run", str(study), "--out", str(tmp_path / "out")]) == 1  # the check is not passed on a cut run
    out = capsys.readouterr().out
    assert "variant base stopped early: FMU block 'plant': fmi2DoStep at t=0.5 crashed the FMU process (SIGSEGV" in out
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    csv = next(p for p in (tmp_path / "out").rglob("*.csv") if "plant.x" in p.read_text().splitlines()[0])
    lines = csv.read_text().splitlines()
    assert len(lines) == 1 + 6, files  # header and t = 0 .. 0.5


def test_isolation_keys_are_checked_in_a_study(fmus, tmp_path, capsys):
    (tmp_path / "hazard.fmu").write_bytes(fmus["hazard"].read_bytes())
    study = tmp_path / "bad.yaml"
    study.write_text(STUDY.format(mode=0).replace("isolation: process", "isolation: thread"))
    assert main(["run", str(study), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {study}:6: blocks.plant.isolation: "), err


def driven(fmus, fmu: str, mode: int, **options) -> System:
    """The hazard plant with its input u driven (u = 0.5), so every step sets it before doStep."""
    block = FMUBlock("plant", fmus[fmu], params={"mode": mode, "at": 0.5, "k": -2.0}, **options)
    return System("s", [block, Constant("drive", {"u": 0.5})], [("drive.u", "plant.u")])


@pytest.mark.parametrize("compiled", [True, False], ids=["supervised-loop", "socket"])
@pytest.mark.parametrize("fmu", ["hazard", "hazard3"])
def test_a_crash_in_a_set_sent_with_do_step_is_named_by_the_set(fmus, fmu, compiled):
    """Socket: the input's set travels in one message with doStep; the child acknowledges each call,
    so a segfault inside the set is still reported as the set's, at its time. Supervised loop: the
    monitor names it."""
    result = simulate(driven(fmus, fmu, 9, isolation="process"), Settings(stop_time=1.0, step=0.1, compiled=compiled))
    fmi, setter = ("fmi3", "SetFloat64") if fmu.endswith("3") else ("fmi2", "SetReal")
    assert result.stopped == (f"FMU block 'plant': {fmi}{setter} at t=0.5 {CRASHES[1]} "
                              "(the run stopped; rows before t=0.5 are kept)")
    np.testing.assert_allclose(result.frame["time"].to_numpy(), np.arange(6) * 0.1, rtol=0, atol=1e-15)


@pytest.mark.parametrize("compiled", [True, False], ids=["supervised-loop", "socket"])
@pytest.mark.parametrize("fmu", ["hazard", "hazard3"])
def test_an_error_status_of_a_deferred_set_stops_the_run_as_in_process(fmus, fmu, compiled):
    settings = Settings(stop_time=1.0, step=0.1, compiled=compiled)
    isolated = simulate(driven(fmus, fmu, 10, isolation="process"), settings)
    inside = simulate(driven(fmus, fmu, 10, isolation="none"), settings)
    fmi, setter = ("fmi3", "SetFloat64") if fmu.endswith("3") else ("fmi2", "SetReal")
    assert isolated.stopped == inside.stopped and f"{fmi}{setter}" in isolated.stopped and "t=0.5" in isolated.stopped
    np.testing.assert_array_equal(isolated.frame.to_numpy(), inside.frame.to_numpy())


def test_one_round_trip_per_step_and_the_same_rows(fmus, monkeypatch):
    """A driven co-simulation step (set u, doStep, get outputs) is one message to the child; the rows
    equal the in-process run's to the last bit."""
    from multiprocessing.connection import Connection

    sent = []
    original = Connection.send
    monkeypatch.setattr(Connection, "send", lambda self, obj: (sent.append(obj[0]), original(self, obj))[1])
    settings = Settings(stop_time=2.0, step=0.1, compiled=False)  # the Python loop: the socket path
    isolated = simulate(driven(fmus, "hazard", 0, isolation="process"), settings)
    inside = simulate(driven(fmus, "hazard", 0, isolation="none"), settings)
    np.testing.assert_array_equal(isolated.frame.to_numpy(), inside.frame.to_numpy())
    steps = sent.count("batch") + sent.count("do_step")
    assert steps == 20 and len(sent) <= steps + 12, sent  # 20 steps; the rest is set-up, the first gets, free


def test_the_compiled_loop_runs_isolated_fmus_in_a_supervised_child(fmus, monkeypatch):
    """No socket (ProcessInstance refuses to start), the FMU log arrives, the rows equal the in-process
    compiled loop's to the last bit, and this process never loads the FMU."""
    import cosim.blocks.fmu_block as fmu_block

    def refuse(*args, **kwargs):
        raise AssertionError("the socket path was taken")

    inside = simulate(driven(fmus, "hazard", 0, isolation="none"), Settings(stop_time=5.0, step=0.01))
    monkeypatch.setattr(fmu_block, "ProcessInstance", refuse)
    isolated = simulate(driven(fmus, "hazard", 0, isolation="process"), Settings(stop_time=5.0, step=0.01))
    assert isolated.completed and len(isolated.frame) == 501
    np.testing.assert_array_equal(isolated.frame.to_numpy(), inside.frame.to_numpy())
    assert [(m.block, m.category) for m in isolated.messages] == [(m.block, m.category) for m in inside.messages]


def test_a_hang_before_the_loop_falls_back_to_the_socket_path(fmus, monkeypatch):
    """A child that fails before the loop starts (here: initialization returns Error) is not the loop's
    to report: the Python loop runs the FMU behind its socket and reports it as it always does."""
    from cosim.blocks import fmu_loop_process

    calls = []
    original = fmu_loop_process.run_supervised
    monkeypatch.setattr(fmu_loop_process, "run_supervised", lambda *a: calls.append(1) or original(*a))
    with pytest.raises(FMUError, match="fmi2EnterInitializationMode"):
        simulate(hazard(fmus, "hazard", 6, isolation="process"), SETTINGS)
    assert calls == [1]


def test_an_fmu_calling_exit_in_the_supervised_child_skips_the_masters_exit_handlers(fmus, tmp_path):
    """The forked child is a copy of the master, exit handlers included: one that would crash there (a
    C exit handler pointing nowhere, registered in the master first) must not turn the FMU's exit(3)
    into a reported SIGSEGV."""
    import subprocess
    import sys

    script = tmp_path / "run.py"
    script.write_text(f"""
import ctypes, os
libc = ctypes.CDLL(None)
libc.on_exit.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
libc.on_exit(1, None)  # an exit handler at address 1: calling it crashes
from cosim.blocks.fmu_block import FMUBlock
from cosim.simulate import Settings, simulate
from cosim.system import System
block = FMUBlock("plant", {str(fmus["hazard"])!r}, params={{"mode": 8, "at": 0.5, "k": -2.0}}, isolation="process")
print(simulate(System("s", [block], []), Settings(stop_time=1.0, step=0.1)).stopped, flush=True)
os._exit(0)  # this process has the bad handler too
""")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ("FMU block 'plant': fmi2DoStep at t=0.5 ended the FMU process (exit status 3) "
                                   "(the run stopped; rows before t=0.5 are kept)")
