"""The compiled FMU loop with isolated co-simulation FMUs: the loop runs in a forked child process.

Process isolation (:mod:`cosim.blocks.fmu_process`) sends each FMI call over a socket, some tens of
microseconds a step; the compiled loop (:mod:`cosim.blocks.fmu_loop`) needs the FMUs in its own
process. Here both hold: the master forks a child that loads the FMUs in process and runs the same
C loop, which writes its rows into memory shared with the master (an anonymous shared mapping)
together with a monitor: the rows complete, the FMU, function and row of the FMI call under way, and
a count of calls begun. The master supervises the child:

- it finishes: the master reads its rows from the shared memory (the FMU log arrives over a pipe);
- it dies (segfault, abort, SIGBUS, ``exit``): the rows complete are kept, and the run stops with an
  :class:`~cosim.blocks.fmu_process.FMUCrashError` naming the block, the function and the time the
  monitor shows, the same text as the socket path's;
- a call runs longer than the block's ``call_timeout`` (the call count does not move): the child is
  killed and the run stops the same way.

If the child fails before the loop starts (instantiation, initialization), :func:`run_supervised`
returns None and the master runs the Python loop, each isolated FMU in its own process, which
reports that failure as it always does. Model-exchange FMUs (the engine calls many functions) and
platforms without ``fork`` keep the Python loop.

The child is a fork of a process that may have threads (numba, BLAS, Dask): only the forking thread
exists in it, so it must not need a lock another thread held. It uses none of those libraries: it
loads and calls the FMUs (``dlopen``, fmpy), runs the C loop, pickles its outcome to the pipe and
leaves with ``_exit``; a child that hangs anyway is killed by the start-up or call time limit.
"""

from __future__ import annotations

import ctypes
import faulthandler
import logging
import mmap
import os
import signal
import time as clock
import warnings
from multiprocessing.connection import Connection, wait
from typing import Any, Callable

import numpy as np

from cosim.blocks.fmu_api import FMUError
from cosim.blocks.fmu_loop import _FUNCTIONS  # the names of the loop's function codes (mon[2])
from cosim.blocks.fmu_process import START_TIMEOUT, FMUCrashError, _died

log = logging.getLogger(__name__)

_HEADER = 64  # bytes before the rows: the monitor (8 int32) and padding
_POLL = 0.05  # s between looks at the monitor
_NOT_STARTED, _LOOPING, _FINISHING = 0, 1, 2  # the child's phase (monitor word 5)


def run_supervised(execute: Callable[..., tuple], fmus: list[Any], shape: tuple[int, int],
                   settings: Any) -> tuple | None:
    """Run ``execute(rows, mon, log, started)`` (see :func:`cosim.blocks.fmu_loop.run_fmu_loop`) in a
    forked child with every FMU in process; return ``(done, failure, error, ended, events, messages,
    rows)`` or None when the child failed before the loop started."""
    from cosim.blocks.base import LogMessage

    size = _HEADER + 8 * shape[0] * max(shape[1], 1)
    shared = mmap.mmap(-1, size)  # MAP_SHARED | MAP_ANONYMOUS: the child's writes are the master's
    mon = np.frombuffer(shared, dtype=np.int32, count=8)
    rows = np.frombuffer(shared, dtype=float, count=shape[0] * shape[1], offset=_HEADER).reshape(shape)
    reader, writer = os.pipe()
    with warnings.catch_warnings():  # Python 3.12+ warns on fork in a threaded process (numba, BLAS, Dask):
        warnings.filterwarnings("ignore", "This process .* is multi-threaded", DeprecationWarning)
        pid = os.fork()  # the child runs only the FMUs, the C loop and the pipe, then _exit; see the docstring
    if pid == 0:  # the child: never returns
        os.close(reader)
        _child(execute, fmus, rows, mon, Connection(writer, readable=False))
    os.close(writer)
    conn = Connection(reader, writable=False)
    messages: list[LogMessage] = []
    outcome: tuple | None = None
    status = None
    calls, since = -1, clock.monotonic()
    try:
        while True:
            if wait([conn], _POLL):
                try:
                    kind, payload = conn.recv()
                except (EOFError, OSError):  # the child is gone (OSError: in the middle of a message)
                    status = _reap(pid)
                    break
                if kind == "log":
                    messages.append(payload)
                    continue
                outcome = (kind, payload)
                status = _reap(pid)
                break
            if mon[3] != calls:
                calls, since = int(mon[3]), clock.monotonic()
                continue
            phase = int(mon[5])
            limit = _limit(fmus, mon, phase)
            if limit is not None and clock.monotonic() - since > limit:
                _kill(pid)
                if phase == _NOT_STARTED:
                    return None
                return _crash(fmus, mon, settings, f"did not return within {limit:g} s (call_timeout); "
                              "the FMU process was killed", messages, rows)
    except BaseException:  # Ctrl-C or an error here: the child must not run on alone
        _kill(pid)
        raise
    finally:
        conn.close()
    if outcome is not None and outcome[0] == "done":
        done, failure, error, ended, events = outcome[1]
        return done, failure, _error(error), ended, events, messages, rows
    if outcome is not None and outcome[0] == "raise":
        if int(mon[5]) == _NOT_STARTED:
            log.debug("the supervised FMU loop could not start: %s", outcome[1])
            return None
        raise RuntimeError(f"the supervised FMU loop failed: {outcome[1]}")
    if int(mon[5]) == _NOT_STARTED:
        return None
    return _crash(fmus, mon, settings, _died(-os.WTERMSIG(status) if status is not None and os.WIFSIGNALED(status)
                                             else (os.WEXITSTATUS(status) if status is not None else None)),
                  messages, rows)


def _child(execute: Callable[..., tuple], fmus: list[Any], rows: np.ndarray, mon: np.ndarray,
           conn: Connection) -> None:
    """The forked child: the FMUs in this process, the loop, its outcome to the master; then exit."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the master's
        faulthandler.disable()  # a crash here is the master's to report, without a Python dump
        _exit_without_cleanup()
        for b in fmus:
            b.isolation = "none"  # this process is the isolation
        mon[5] = _NOT_STARTED

        def started() -> None:
            mon[5] = _LOOPING

        done, failure, error, ended, events = execute(rows, mon, lambda m: conn.send(("log", m)), started)
        mon[5] = _FINISHING
        conn.send(("done", (done, failure, _error_args(error), ended, events)))
    except BaseException as exc:  # noqa: BLE001 - everything goes to the master
        code = 1
        try:
            conn.send(("raise", f"{type(exc).__name__}: {exc}"))
        except BaseException:  # noqa: BLE001
            pass
    finally:
        os._exit(code)  # no atexit handlers, no test-runner teardown: this is a copy of the master


def _exit_without_cleanup() -> None:
    """An FMU that calls exit(n) in this forked copy of the master must end it with status n: without
    this the C exit handlers and library destructors of the master's libraries run here too (for
    threads and state this copy does not have) and may crash it, which would be reported as a crash.
    glibc's on_exit(3) hands the status to the handler registered last, which runs first: _exit."""
    try:
        libc = ctypes.CDLL(None)
        libc.on_exit.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        libc.on_exit(ctypes.cast(libc._exit, ctypes.c_void_p), None)
    except (AttributeError, OSError):  # not glibc: exit handlers run as they do
        pass


def _error_args(error: FMUError | None) -> tuple | None:
    if error is None:
        return None
    return error.block, error.function, error.status, error.time, getattr(error, "detail", "")


def _error(args: tuple | None) -> FMUError | None:
    return None if args is None else FMUError(*args)


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    _reap(pid)


def _reap(pid: int) -> int | None:
    """Wait for the child; its wait status (None if it was reaped already)."""
    try:
        return os.waitpid(pid, 0)[1]
    except ChildProcessError:
        return None


def _limit(fmus: list[Any], mon: np.ndarray, phase: int) -> float | None:
    """Seconds the current call may take: the FMU's call_timeout in the loop, with the child's start
    on top before it (instantiation and initialization of every FMU); None once the loop is over."""
    if phase == _LOOPING:
        return float(fmus[int(mon[1])].call_timeout)
    if phase == _NOT_STARTED:
        return START_TIMEOUT + sum(float(b.call_timeout) for b in fmus)
    return None


def _crash(fmus: list[Any], mon: np.ndarray, settings: Any, what: str, messages: list, rows: np.ndarray) -> tuple:
    """The outcome of a child that died in the loop: the rows it completed and the call it was in
    (the master's stop message and log entry are made from it as for any failed FMI call)."""
    block = fmus[int(mon[1])]
    function = _FUNCTIONS[block._version][int(mon[2])]
    at = settings.start_time + int(mon[4]) * settings.step
    error = FMUCrashError(block.name, function, at, what)
    return int(mon[0]), error.stop_text(), error, None, {}, messages, rows


__all__ = ["run_supervised"]
