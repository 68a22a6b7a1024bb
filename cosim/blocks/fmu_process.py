"""Process isolation of an FMU block (``FMUBlock(..., isolation="process")``, issue 10).

The FMU is loaded and instantiated in a child Python process (``python -m
cosim.blocks.fmu_process``); :class:`ProcessInstance` stands in for the in-process
:class:`~cosim.blocks.fmu_api.Instance` and sends every FMI call over a socket pair, waiting at
most ``call_timeout`` seconds for the answer. A child that dies inside a call (segfault, abort,
SIGBUS, ``exit``) or does not answer in time (it is then killed) raises :class:`FMUCrashError`,
an :class:`FMUError` naming the block, the FMI function and the simulation time: the master
stops the run there and keeps every row computed before, and its own process goes on.

Round trips are what isolation costs (one is some tens of microseconds), so once the instance is
initialized a ``set`` (of values, of the time, of the continuous states) is not sent by itself: it
travels with the next call that needs an answer, and the child runs the calls in their order (it
acknowledges each, so a crash is still named by the function it happened in; an error status of a
set is raised at that next call, naming the set). After a ``doStep`` the child also runs the ``get`` calls that followed the previous
``doStep`` and sends their values along; a ``get`` with the same arguments and no other call in
between is then answered from them. One step of a co-simulation FMU (set inputs, doStep, get
outputs) is one round trip.

Isolation protects the master from an FMU's crashes and hangs; it is no sandbox: the child
runs as the same user, with the same rights to files and network.
"""

from __future__ import annotations

import ctypes
import os
import signal
import socket
import subprocess
import sys
import time as clock
import weakref
from ctypes import POINTER, c_double
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Callable

import numpy as np

from cosim.blocks.fmu_api import BinaryValues, FMUError, LogSink, buffers

CALL_TIMEOUT = 60.0  # s, default per FMI call (FMUBlock call_timeout, a study's call_timeout)
START_TIMEOUT = 60.0  # s, for the child's Python to start, on top of the instantiation's call_timeout
_FREE_TIMEOUT = 5.0  # s, for fmiTerminate / fmiFreeInstance when the run ends


class FMUCrashError(FMUError):
    """The FMU's process died inside an FMI call, or the call exceeded its time limit."""

    def __init__(self, block: str, function: str, time: float, what: str) -> None:
        RuntimeError.__init__(self, f"FMU block {block!r}: {function} at t={time:.9g} {what}")
        self.block, self.function, self.status, self.time = block, function, 4, time
        self.detail, self.fmu = what, None

    def with_file(self, fmu: str) -> "FMUCrashError":
        err = FMUCrashError(self.block, self.function, self.time, self.detail)
        err.args = (str(self).replace(f"FMU block {self.block!r}:", f"FMU block {self.block!r} ({fmu}):", 1),)
        err.fmu = fmu
        return err


def _died(returncode: int | None) -> str:
    if returncode is None:
        return "lost the connection to the FMU process"
    if returncode < 0:
        try:
            sig = signal.Signals(-returncode)
            return f"crashed the FMU process ({sig.name}: {signal.strsignal(sig) or sig.name})"
        except ValueError:
            return f"crashed the FMU process (signal {-returncode})"
    return f"ended the FMU process (exit status {returncode})"


def _reap(proc: subprocess.Popen, conn: Connection) -> None:
    """Close the connection and make sure the child is gone (it exits on end of file)."""
    conn.close()
    try:
        proc.wait(timeout=_FREE_TIMEOUT)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


class ProcessInstance:
    """An FMU instance in a child process, with the interface of :class:`~cosim.blocks.fmu_api.Instance`
    (values are copied through the socket; buffers are local ctypes arrays as in-process)."""

    fmu = None  # no library in this process (the compiled loops and the C ME engine need one)
    clock = None
    c = None

    def __init__(self, archive: Any, block: str, kind: str, log: LogSink, logging_on: bool = False,
                 call_timeout: float = CALL_TIMEOUT) -> None:
        self.block, self.kind = block, kind
        self.version = int(archive.model_description.fmiVersion[0])
        self.time, self.last_error = 0.0, ""
        self.alive, self.initialized, self.no_set_prior = False, False, True
        self.call_timeout = float(call_timeout)
        self._log = log
        self._pending: list[tuple[str, float, tuple, str]] = []  # deferred sets: (method, time, args, function)
        self._after_step: list[tuple[str, tuple[int, ...], int]] = []  # the gets seen after the last doStep
        self._learning = False  # recording gets into _after_step
        self._prefetched: dict[tuple[str, tuple[int, ...], int], Any] = {}  # their values after this doStep
        ours, theirs = socket.socketpair()
        root = str(Path(__file__).resolve().parents[2])  # the folder holding the cosim package
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)}
        try:
            self._proc = subprocess.Popen([sys.executable, "-m", "cosim.blocks.fmu_process", str(theirs.fileno())],
                                          pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL, env=env,
                                          start_new_session=True)  # Ctrl-C reaches the master only
        finally:
            theirs.close()
        self._conn = Connection(ours.detach())
        self._finalizer = weakref.finalize(self, _reap, self._proc, self._conn)
        self.alive = True
        self._call("open", archive.unzip_dir, block, kind, logging_on,
                   function=f"fmi{self.version}Instantiate", timeout=START_TIMEOUT + self.call_timeout)

    # -- the call ----------------------------------------------------------------------
    def _call(self, method: str, *args: Any, function: str, timeout: float | None = None,
              prefetch: list[tuple[str, tuple[int, ...], int]] | None = None) -> Any:
        """Send the deferred sets and this call in one message; return this call's result."""
        if not self.alive:
            raise FMUCrashError(self.block, function, self.time, "called after the FMU process ended")
        if method != "get":  # any other call may change what a get returns
            self._prefetched, self._learning = {}, False
        at = self.time
        batch, self._pending = self._pending + [(method, at, args, function)], []
        limit = self.call_timeout if timeout is None else timeout
        done = 0  # calls of the batch the child acknowledged (a crash is named by the next one)
        try:
            if len(batch) == 1 and not prefetch:
                self._conn.send((method, at, args))
            else:
                self._conn.send(("batch", at, ([item[:3] for item in batch], prefetch or [])))
            deadline = clock.monotonic() + limit
            while True:
                left = deadline - clock.monotonic()
                if left <= 0 or not self._conn.poll(left):
                    self._end(kill=True)
                    _, when, _, name = batch[min(done, len(batch) - 1)]
                    raise FMUCrashError(self.block, name, when, f"did not return within {limit:g} s "
                                        "(call_timeout); the FMU process was killed")
                reply = self._conn.recv()
                if reply[0] == "ack":
                    done += 1
                    continue
                if reply[0] != "log":
                    break
                if reply[3] > 1:
                    self.last_error = reply[2]
                self._log(*reply[1:])
        except (EOFError, OSError):
            self._end(kill=False)
            _, when, _, name = batch[min(done, len(batch) - 1)]
            raise FMUCrashError(self.block, name, when, _died(self._proc.returncode)) from None
        if reply[0] == "ok":
            self.time = reply[2]
            if prefetch and len(reply) > 3:
                self._prefetched = {key: got for key, got in zip(prefetch, reply[3]) if got is not None}
            return reply[1]
        if reply[0] == "fmu_error":
            self.time = reply[1][3]
            raise FMUError(*reply[1])
        raise RuntimeError(reply[1])  # e.g. fmpy's "Failed to instantiate model" (FMUBlock says which FMU)

    def _end(self, kill: bool) -> None:
        """The child is dead or is killed now: reap it, close the connection."""
        self.alive = False
        if kill:
            self._proc.kill()
        try:
            self._proc.wait(timeout=_FREE_TIMEOUT)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._finalizer()

    def check(self, function: str, status: int) -> None:
        if status > 1:
            raise FMUError(self.block, function, status, self.time, self.last_error)

    def free(self) -> None:
        """Terminate and free the instance in the child, which then exits; idempotent."""
        self._pending = []  # sets just before freeing change nothing
        if self.alive:
            try:
                self._call("free", function=f"fmi{self.version}FreeInstance", timeout=_FREE_TIMEOUT)
            except FMUError:
                pass  # a crash or hang while freeing: the child is gone either way
            if self.alive:
                self.alive = False
                self._finalizer()

    # -- FMI calls ---------------------------------------------------------------------
    def _fn(self, name: str) -> str:
        return f"fmi{self.version}{name}"

    def setup(self, t0: float, stop_time: float | None, tolerance: float | None) -> None:
        self.time = t0
        self._call("setup", t0, stop_time, tolerance, function=self._fn("SetupExperiment"))

    def enter_initialization(self) -> None:
        self._call("enter_initialization", function=self._fn("EnterInitializationMode"))

    def exit_initialization(self) -> None:
        self._call("exit_initialization", function=self._fn("ExitInitializationMode"))
        self.initialized = True

    def buffers(self, type_: str, vrs: list[int], n: int | None = None) -> tuple[Any, Any]:
        return buffers(self.version, type_, vrs, n)

    def _type(self, type_: str) -> str:
        return {"Real": "Float64", "Integer": "Int32"}.get(type_, type_) if self.version == 3 else type_

    def get(self, type_: str, vr: Any, values: Any) -> None:
        key = (type_, tuple(vr), len(values))
        if self._learning:
            self._after_step.append(key)
        got = self._prefetched.pop(key, None)
        if got is None:
            got = self._call("get", type_, list(vr), len(values), function=self._fn(f"Get{self._type(type_)}"))
        if isinstance(values, BinaryValues):
            values.data = got
        else:
            values[:] = got

    def set(self, type_: str, vr: Any, values: Any) -> None:
        data = values.data if isinstance(values, BinaryValues) else values[:]
        self._defer("set", (type_, list(vr), data), self._fn(f"Set{self._type(type_)}"))

    def _defer(self, method: str, args: tuple, function: str) -> None:
        """A call answered by a status only: sent with the next call that needs an answer once the
        instance is initialized (before that, at once: start values and initialization fail there)."""
        self._learning, self._prefetched = False, {}
        if not self.initialized:
            self._call(method, *args, function=function)
        elif self.alive:
            self._pending.append((method, self.time, args, function))
        else:
            raise FMUCrashError(self.block, function, self.time, "called after the FMU process ended")

    def do_step(self, t: float, h: float) -> bool:
        self.time = t
        prefetch, self._after_step = self._after_step, []
        self._learning = False
        ended = self._call("do_step", t, h, function=self._fn("DoStep"), prefetch=prefetch)
        self._learning = True
        return ended

    def set_time(self, t: float) -> None:
        self.time = t
        self._defer("set_time", (t,), self._fn("SetTime"))

    def set_x(self, x_ptr: Any, nx: int) -> None:
        self._defer("set_x", (np.ctypeslib.as_array(x_ptr, (nx,)).tolist() if nx else [],),
                    self._fn("SetContinuousStates"))

    def _into(self, ptr: Any, values: list[float]) -> None:
        if values:
            np.ctypeslib.as_array(ptr, (len(values),))[:] = values

    def get_x(self, x_ptr: Any, nx: int) -> None:
        self._into(x_ptr, self._call("get_x", nx, function=self._fn("GetContinuousStates")))

    def get_dx(self, dx_ptr: Any, nx: int) -> None:
        name = "GetDerivatives" if self.version == 2 else "GetContinuousStateDerivatives"
        self._into(dx_ptr, self._call("get_dx", nx, function=self._fn(name)))

    def get_z(self, z_ptr: Any, nz: int) -> None:
        self._into(z_ptr, self._call("get_z", nz, function=self._fn("GetEventIndicators")))

    def enter_event_mode(self) -> None:
        self._call("enter_event_mode", function=self._fn("EnterEventMode"))

    def enter_continuous_mode(self) -> None:
        self._call("enter_continuous_mode", function=self._fn("EnterContinuousTimeMode"))

    def update_discrete(self) -> tuple[bool, bool, bool, float | None]:
        name = "NewDiscreteStates" if self.version == 2 else "UpdateDiscreteStates"
        return tuple(self._call("update_discrete", function=self._fn(name)))

    def completed_step(self) -> tuple[bool, bool]:
        return tuple(self._call("completed_step", function=self._fn("CompletedIntegratorStep")))

    def get_fmu_state(self) -> int:
        self.no_set_prior = False
        return self._call("get_fmu_state", function=self._fn("GetFMUstate" if self.version == 2 else "GetFMUState"))

    def set_fmu_state(self, state: int) -> None:
        self._call("set_fmu_state", state, function=self._fn("SetFMUstate" if self.version == 2 else "SetFMUState"))

    def free_fmu_state(self, state: int) -> None:
        if self.alive:
            self._call("free_fmu_state", state,
                       function=self._fn("FreeFMUstate" if self.version == 2 else "FreeFMUState"))

    def directional(self, unknowns: list[int], knowns: list[int], seed: np.ndarray) -> np.ndarray:
        return np.array(self._call("directional", list(unknowns), list(knowns), [float(x) for x in seed],
                                   function=self._fn("GetDirectionalDerivative")))


# -- the child ---------------------------------------------------------------------------
def _doubles(n: int) -> Any:
    return (c_double * max(n, 1))()


def _handlers(inst: Any, states: dict[int, Any]) -> dict[str, Callable[..., Any]]:
    def get(type_: str, vrs: list[int], n: int) -> list[Any]:
        vr, values = inst.buffers(type_, vrs, n)
        inst.get(type_, vr, values)
        return values.data if isinstance(values, BinaryValues) else values[:]

    def set_(type_: str, vrs: list[int], data: list[Any]) -> None:
        vr, values = inst.buffers(type_, vrs, len(data))
        for i, x in enumerate(data):
            values[i] = x
        inst.set(type_, vr, values)

    def set_x(x: list[float]) -> None:
        buf = (c_double * max(len(x), 1))(*x)
        inst.set_x(ctypes.cast(buf, POINTER(c_double)), len(x))

    def reader(method: Callable[[Any, int], None]) -> Callable[[int], list[float]]:
        def read(n: int) -> list[float]:
            buf = _doubles(n)
            method(ctypes.cast(buf, POINTER(c_double)), n)
            return buf[:n]
        return read

    def get_state() -> int:
        state = inst.get_fmu_state()
        states[state.value] = state
        return state.value

    def free_state(handle: int) -> None:
        inst.free_fmu_state(states.pop(handle))

    return {"setup": inst.setup, "enter_initialization": inst.enter_initialization,
            "exit_initialization": inst.exit_initialization, "get": get, "set": set_, "do_step": inst.do_step,
            "set_time": inst.set_time, "set_x": set_x, "get_x": reader(inst.get_x), "get_dx": reader(inst.get_dx),
            "get_z": reader(inst.get_z), "enter_event_mode": inst.enter_event_mode,
            "enter_continuous_mode": inst.enter_continuous_mode, "update_discrete": inst.update_discrete,
            "completed_step": inst.completed_step, "get_fmu_state": get_state,
            "set_fmu_state": lambda handle: inst.set_fmu_state(states[handle]), "free_fmu_state": free_state,
            "directional": lambda u, k, seed: inst.directional(u, k, np.array(seed)).tolist()}


def _die_with_parent() -> None:
    """Linux: the kernel kills this process when the master dies (an FMU stuck in a loop would
    otherwise outlive it)."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


def serve(conn: Connection) -> None:
    """The child's loop: open the instance, then answer calls until ``free`` or end of file."""
    from types import SimpleNamespace

    from fmpy import read_model_description

    from cosim.blocks.fmu_api import open_instance

    def reply_error(exc: BaseException) -> None:
        if isinstance(exc, FMUError):
            conn.send(("fmu_error", (exc.block, exc.function, exc.status, exc.time, getattr(exc, "detail", ""))))
        else:
            conn.send(("error", str(exc)))

    method, _, (unzip_dir, block, kind, logging_on) = conn.recv()
    try:
        md = read_model_description(os.path.join(unzip_dir, "modelDescription.xml"), validate=False)
        inst = open_instance(SimpleNamespace(model_description=md, unzip_dir=unzip_dir), block, kind,
                             lambda category, text, status: conn.send(("log", category, text, status)), logging_on)
    except Exception as exc:  # noqa: BLE001 - reported to the master, which names the FMU
        reply_error(exc)
        return
    states: dict[int, Any] = {}
    handlers = _handlers(inst, states)
    conn.send(("ok", None, inst.time))
    while True:
        try:
            method, at, args = conn.recv()
        except (EOFError, OSError):  # the master went away
            inst.free()
            return
        if method == "free":
            inst.free()
            conn.send(("ok", None, inst.time))
            return
        calls, prefetch = args if method == "batch" else ([(method, at, args)], [])  # a lone call: a batch of one
        try:
            for k, (name, when, call_args) in enumerate(calls):
                inst.time = when
                result = handlers[name](*call_args)
                if k < len(calls) - 1:
                    conn.send(("ack",))
        except Exception as exc:  # noqa: BLE001 - every error goes back to the master
            reply_error(exc)
            continue
        conn.send(("ok", result, inst.time, _prefetch(handlers["get"], prefetch) if prefetch and not result else None))


def _prefetch(get: Callable[..., list[Any]], keys: list[tuple[str, tuple[int, ...], int]]) -> list[Any]:
    """The values of ``get`` for each key, None where the FMU refused (the master then asks itself)."""
    out: list[Any] = []
    for type_, vrs, n in keys:
        try:
            out.append(get(type_, list(vrs), n))
        except Exception:  # noqa: BLE001 - the master's own get reports it
            out.append(None)
    return out


def main(argv: list[str]) -> None:
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sock = socket.socket(fileno=int(argv[0]))
    serve(Connection(sock.detach()))


if __name__ == "__main__":
    main(sys.argv[1:])


__all__ = ["CALL_TIMEOUT", "FMUCrashError", "ProcessInstance"]
