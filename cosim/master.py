"""Stepping algorithms for a System.

* ``jacobi`` / ``gauss_seidel``: fixed communication step; every block's inputs are held
  over a step (Gauss-Seidel: blocks in dependency order, each seeing the outputs already
  advanced). An all-native system runs the same algorithm as one compiled CasADi step
  function over chunks of steps (``Settings.compiled``), else block by block in Python.
* ``variable``: error-controlled communication step by step doubling (one step h against
  two steps h/2), rolled back through the blocks' get/set state.
* the fused path (:func:`run_fused`): the closed loop as one ODE, RK4 via mapaccum.

A row with NaN/inf, or a value outside its declared bound, stops the run: the Result keeps
every row before it and ``stopped`` names the block, the variable and the time. An FMU that
ends the simulation (FMI terminate request) ends the run normally: its last row is recorded at
the FMU's last successful time (the other blocks' values are those after the step).
"""

from __future__ import annotations

import math
from typing import Any, TYPE_CHECKING

import numpy as np
import pandas as pd

from cosim.blocks.fmu_api import FMUError
from cosim.blocks.fmu_block import ended_message, me_events, terminated_block
from cosim.blocks.fmu_loop import LoopCompileError, fmu_loop_unsupported, run_fmu_loop
from cosim.blocks.base import LogMessage, PortType, RunInfo
from cosim.errors import RollbackError
from cosim.fields.neighbours import SlotOverflow
from cosim.progress import bar as progress_bar
from cosim.results import Result
from cosim.system import System, SystemState

if TYPE_CHECKING:
    from cosim.simulate import Settings


class _Recorder:
    """Rows of (time, outputs, states) with the divergence check."""

    def __init__(self, system: System, state: SystemState, check_bounds: bool) -> None:
        self.system = system
        self.outputs = list(system.outputs)
        self.states = [s for s in system.continuous_state_names(state) if s not in system.outputs]
        self.columns = self.outputs + self.states
        self.state_index = [i for i, s in enumerate(system.continuous_state_names(state)) if s not in system.outputs]
        self.real = np.array([system.outputs[c].type == PortType.REAL for c in self.outputs] + [True] * len(self.states))
        self.lower = np.full(len(self.columns), -np.inf)
        self.upper = np.full(len(self.columns), np.inf)
        if check_bounds:
            for i, c in enumerate(self.columns):
                lo, hi = system.bounds.get(c, (None, None))
                self.lower[i] = -np.inf if lo is None else lo
                self.upper[i] = np.inf if hi is None else hi
        self.times: list[float] = []
        self.rows: list[list[Any]] = []
        self._real_index = [int(i) for i in np.flatnonzero(self.real)]
        self._lo, self._hi = self.lower.tolist(), self.upper.tolist()

    def values(self, state: SystemState) -> list[Any]:
        out = [state.outputs[b][o] for b, blk in self.system.blocks.items() for o in blk.outputs]
        if self.states:
            xs = self.system.continuous_state_values(state)
            out += [float(xs[i]) for i in self.state_index]
        return out

    def row_ok(self, row: list[Any]) -> bool:
        """Quick check of one row (finite and within bounds), without building arrays."""
        for i in self._real_index:
            v = row[i]
            if not (self._lo[i] <= v <= self._hi[i] and -math.inf < v < math.inf):
                return False
        return True

    def problem(self, times: np.ndarray, rows: np.ndarray) -> tuple[int, str] | None:
        """First (row index, message) of a non-finite or out-of-bound real value, or None."""
        real = rows[:, self.real].astype(float) if rows.dtype == object else rows[:, self.real]
        bad = ~np.isfinite(real) | (real < self.lower[self.real]) | (real > self.upper[self.real])
        if not bad.any():
            return None
        k = int(np.flatnonzero(bad.any(axis=1))[0])
        j = int(np.flatnonzero(bad[k])[0])
        column = np.array(self.columns)[self.real][j]
        block, var = column.rsplit(".", 1)
        value = real[k, j]
        lo, hi = self.lower[self.real][j], self.upper[self.real][j]
        why = "is not finite" if not np.isfinite(value) else f"left its declared bounds [{lo:g}, {hi:g}]"
        return k, f"block {block!r}, variable {var!r} = {float(value):g} {why} at t={float(times[k]):.10g}"

    def frame(self, times, rows) -> pd.DataFrame:
        data = {"time": np.asarray(times, dtype=float)}
        rows = np.asarray(rows, dtype=object if not self.real.all() else float).reshape(len(times), len(self.columns))
        for i, c in enumerate(self.columns):
            data[c] = rows[:, i].astype(float) if self.real[i] else rows[:, i]
        return pd.DataFrame(data)


def _run_info(settings: "Settings", messages: list[LogMessage]) -> RunInfo:
    return RunInfo(t0=settings.start_time, stop_time=settings.stop_time, step=settings.step,
                   tolerance=settings.rtol, log=messages.append)


def _external(system: System) -> dict[str, Any]:
    ext = {}
    for n, port in system.inputs.items():
        if port.default is None:
            raise ValueError(f"system {system.name!r}: input {n!r} has no default value; a simulated system "
                             "needs every system input to have one")
        ext[n] = port.default
    return ext


def _begin(system: System, settings: "Settings") -> tuple[list[LogMessage], dict[str, Any], SystemState, _Recorder]:
    """The set-up of a block-by-block run: messages, external inputs, every block initialized with
    consistent outputs at t0, and the recorder. The caller must ``system.terminate`` the state;
    a failure here frees what was opened."""
    messages: list[LogMessage] = []
    info = _run_info(settings, messages)
    ext = _external(system)
    state = system.start(info)
    try:
        state = SystemState(state.states, system.evaluate(info.t0, state.states, ext, {}))
        rec = _Recorder(system, state, settings.check_bounds)
    except BaseException:
        system.terminate(state)
        raise
    return messages, ext, state, rec


def _detached(err: FMUError) -> FMUError:
    """``err`` without its traceback and context (kept in ``Result.failure``, it must not keep the
    frames, and through them the blocks and their extracted FMUs, alive)."""
    err.__traceback__ = err.__context__ = err.__cause__ = None
    return err


def _ended(state: SystemState, times: list[float], messages: list[LogMessage]) -> bool:
    """True when an FMU block ended the simulation in the last step: the last row's time becomes
    the FMU's last successful time and an info message says so."""
    end = terminated_block(state.states)
    if end is None:
        return False
    times[-1] = end[1]
    messages.append(ended_message(*end))
    return True


def _finish(rec: _Recorder, times, rows, messages, stats, stopped=None, events=None, failure=None) -> Result:
    if stopped:
        messages.append(LogMessage(float(times[-1]) if len(times) else math.nan, stopped.split("'")[1],
                                   "error", stopped))
    return Result(rec.frame(times, rows), messages, stopped, stats, events or {}, failure)


def _slots_need_compiled(system: System) -> None:
    from cosim.fields.neighbours import has_slots

    if has_slots(system):
        raise ValueError(f"system {system.name!r}: conflict blocks with slots are filled by the neighbour search "
                         "between chunks of a compiled run; use fused=True (or the compiled Jacobi loop)")


def run_blocks(system: System, settings: "Settings") -> Result:
    """Fixed-step Jacobi or Gauss-Seidel, block by block (or compiled when all native)."""
    if system.is_native and settings.compiled:
        return _run_compiled(system, settings)
    _slots_need_compiled(system)
    notes: list[LogMessage] = []
    if settings.compiled and settings.algorithm == "jacobi":
        if fmu_loop_unsupported(system) is None:  # native blocks + FMUs: the loop in C
            try:
                result = run_fmu_loop(system, settings)
                if result is not None:
                    return result  # else: the isolated FMUs failed to start in the loop's process; the
                    # Python loop runs them each in its own and reports that failure as it does
            except LoopCompileError as err:  # no C compiler (or cache): the same algorithm in Python
                notes.append(LogMessage(settings.start_time, system.name, "warning",
                                        f"{err}; running the Python Jacobi loop instead"))
    messages, ext, state, rec = _begin(system, settings)
    messages[:0] = notes
    n, h, t0 = settings.steps, settings.step, settings.start_time
    try:
        times, rows = [t0], [rec.values(state)]
        stopped = failure = None
        with progress_bar(n, system.name, "step", settings.progress) as bar:
            for k in range(n):
                found = None if rec.row_ok(rows[-1]) else rec.problem(np.array(times[-1:]),
                                                                       np.array(rows[-1:], dtype=object))
                if found:
                    stopped = found[1]
                    times.pop(), rows.pop()
                    break
                try:
                    state = system.step(t0 + k * h, h, state, ext, settings.algorithm)
                except FMUError as err:
                    stopped, failure = err.stop_text(), _detached(err)
                    break
                times.append(t0 + (k + 1) * h)
                rows.append(rec.values(state))
                bar.update(1)
                if _ended(state, times, messages):
                    break
            if not stopped:
                found = rec.problem(np.array(times[-1:]), np.array(rows[-1:], dtype=object))
                if found:
                    stopped = found[1]
                    times.pop(), rows.pop()
    finally:
        events = me_events(state.states)
        system.terminate(state)
    return _finish(rec, times, rows, messages, {"steps": len(times) - 1}, stopped, events, failure)


def _compiled_setup(system: System, settings: "Settings") -> tuple[list[LogMessage], _Recorder, np.ndarray]:
    """Messages, recorder and external inputs of a run by a compiled step function."""
    messages: list[LogMessage] = []
    info = _run_info(settings, messages)
    ext = _external(system)
    state = system.start(info)
    try:
        rec = _Recorder(system, SystemState(state.states, {}), settings.check_bounds)
    finally:  # native blocks only: the compiled step function carries the run, not the blocks
        system.terminate(state)
    return messages, rec, np.array([float(ext[k]) for k in system.inputs])


class BatchResult:
    """Fused runs computed together (:func:`run_fused_batch`), kept as arrays: ``rows`` (runs, n,
    columns) at ``times`` (n,), run i valid up to ``lengths[i]`` rows (shorter when it stopped:
    ``stopped[i]`` names block, variable and time). ``result(i)`` is the Result :func:`run_fused`
    gives that run; the sweep measures the arrays directly (no DataFrame per run)."""

    def __init__(self, rec: _Recorder, times: np.ndarray, rows: np.ndarray, lengths: np.ndarray,
                 stopped: list[str | None], messages: list[LogMessage]) -> None:
        self.columns, self.times, self.rows, self.lengths, self.stopped = rec.columns, times, rows, lengths, stopped
        self._rec, self._messages = rec, messages

    def __len__(self) -> int:
        return len(self.rows)

    def result(self, i: int) -> Result:
        k = int(self.lengths[i])
        return _finish(self._rec, self.times[:k], self.rows[i, :k], list(self._messages),
                       {"steps": max(k - 1, 0)}, self.stopped[i])


def _batch_chunk(rows: int, largest: int = 1000) -> int:
    """Steps per mapaccum call: at most ``largest``, splitting ``rows`` into equal chunks (3001 rows
    take 4 calls of 751 steps, not 4 of 1000 of which the last computes 999 unused steps)."""
    calls = -(-rows // largest)
    return -(-rows // calls)


def run_fused_batch(system: System, settings: "Settings", x0: np.ndarray, p: np.ndarray, w: np.ndarray,
                    size: int = 64) -> BatchResult:
    """Fused runs of ``system`` that differ only in their initial states ``x0`` (runs, nx),
    parameters ``p`` (runs, np) and samples ``w`` (runs, steps + 2, nw), computed ``size`` runs
    per call (:class:`cosim.fused.BatchRunner`); run i's ``result(i)`` is the Result
    :func:`run_fused` gives with those values."""
    from cosim.fused import batch_runner_for

    n, t0 = settings.steps, settings.start_time
    runner = batch_runner_for(system, settings.step, settings.substeps, size, _batch_chunk(n + 1), settings.compile_c)
    sym = runner.step.sym
    messages, rec, u = _compiled_setup(system, settings)
    names = list(system.outputs) + list(sym.states)
    rec_cols = [names.index(c) for c in rec.columns]
    carry0 = np.hstack([np.asarray(x0, dtype=float), np.tile(sym.d0, (len(x0), 1))])
    times = t0 + np.arange(n + 1) * settings.step
    rows = np.empty((len(x0), n + 1, len(rec_cols)))
    for a in range(0, len(x0), size):
        runner.run(carry0[a:a + size], t0, n + 1, u, p[a:a + size], w[a:a + size], rec_cols, rows[a:a + size])
    lengths, stopped = np.full(len(x0), n + 1), [None] * len(x0)
    real = rows if rec.real.all() else rows[:, :, rec.real]
    with np.errstate(over="ignore", invalid="ignore"):
        suspect = ~np.isfinite(real.sum(axis=(1, 2)))  # a NaN or inf (or a sum that overflows)
    bounded = np.isfinite(rec.lower[rec.real]) | np.isfinite(rec.upper[rec.real])
    if bounded.any():
        b = real[:, :, bounded]
        suspect |= ((b < rec.lower[rec.real][bounded]) | (b > rec.upper[rec.real][bounded])).any(axis=(1, 2))
    for i in np.flatnonzero(suspect):  # where and why each such run stopped
        issue = rec.problem(times, rows[i])
        if issue:
            lengths[i], stopped[i] = issue
    return BatchResult(rec, times, rows, lengths, stopped, messages)


def _run_steps(system: System, settings: "Settings", kind: str, option: int | str) -> Result:
    """Run a compiled step function (fused or co-simulation step) over the whole horizon."""
    from cosim.export.description import ExportError
    from cosim.fields.neighbours import CHUNK_TIME, has_slots, schedule_for
    from cosim.fused import runner_for

    chunk, compile = min(settings.chunk, settings.steps + 1), settings.compile_c
    if has_slots(system):  # the conflict blocks' slots are refilled every CHUNK_TIME; their gathers make the
        chunk = min(chunk, max(1, int(round(CHUNK_TIME / settings.step))))  # step an MX function, which runs
        compile = True  # 4-8x faster as C than in CasADi's virtual machine (and compiles in seconds)
    note = None
    try:
        runner = runner_for(system, kind, settings.step, chunk, compile, option)
    except ExportError as exc:  # no C compiler (or cache): the virtual machine, same numbers
        if compile == settings.compile_c:
            raise
        note = f"conflict slots not compiled ({exc}); running CasADi's virtual machine"
        runner = runner_for(system, kind, settings.step, chunk, settings.compile_c, option)
    sym = runner.step.sym
    schedule = schedule_for(system, sym, settings.step)
    messages, rec, u = _compiled_setup(system, settings)
    if note:
        messages.append(LogMessage(settings.start_time, system.name, "warning", note))
    n, t0 = settings.steps, settings.start_time
    w = sym.samples(t0, settings.step, n + 2)
    carry0 = np.concatenate([sym.x0, sym.d0])
    found: list[tuple[int, str]] = []
    done = [0]
    with progress_bar(n, system.name, "step", settings.progress) as bar:
        def on_chunk(times: np.ndarray, rows: np.ndarray) -> bool:
            issue = rec.problem(times, rows[:, rec_cols])
            bar.update(len(times))
            if issue:
                found.append((done[0] + issue[0], issue[1]))
                return False
            done[0] += len(times)
            return True

        names = list(system.outputs) + list(sym.states)
        rec_cols = [names.index(c) for c in rec.columns]
        try:
            rows, _ = runner.run(carry0, t0, n + 1, u, sym.p0, w, on_chunk, schedule)
        except SlotOverflow as exc:  # a robot with more robots in range than slots: the run stops there
            found.append((done[0], str(exc)))
            rows = exc.rows
    rows = rows[:, rec_cols]
    times = t0 + np.arange(rows.shape[0]) * settings.step
    stopped = None
    if found:
        k, stopped = found[0]
        rows, times = rows[:k], times[:k]
    return _finish(rec, times, rows, messages, {"steps": max(len(times) - 1, 0)}, stopped)


def _run_compiled(system: System, settings: "Settings") -> Result:
    return _run_steps(system, settings, "cosim", settings.algorithm)


def run_fused(system: System, settings: "Settings") -> Result:
    """The closed loop as one CasADi ODE, ``settings.substeps`` RK4 steps per step, via mapaccum."""
    return _run_steps(system, settings, "fused", settings.substeps)


def run_variable(system: System, settings: "Settings") -> Result:
    """Error-controlled communication step (step doubling, first-order estimate) with rollback."""
    fixed = [n for n, b in system.blocks.items() if getattr(b, "requires_fixed_step", False)]
    if fixed:
        raise ValueError(f"algorithm 'variable' changes the communication step; block(s) {', '.join(map(repr, fixed))} "
                         "need a fixed step (use 'jacobi' or 'gauss_seidel')")
    blockers = [n for n, b in system.blocks.items() if not b.can_rollback]
    if blockers:
        raise RollbackError(f"algorithm 'variable' needs every block to save and restore its state; "
                            f"block(s) {', '.join(map(repr, blockers))} cannot (FMI canGetAndSetFMUstate is false)")
    _slots_need_compiled(system)
    messages, ext, state, rec = _begin(system, settings)
    try:
        return _variable_loop(system, settings, messages, ext, state, rec)
    finally:
        system.terminate(state)  # every block's run object is the one start() made


def _variable_loop(system: System, settings: "Settings", messages: list[LogMessage], ext: dict[str, Any],
                   state: SystemState, rec: _Recorder) -> Result:
    t, stop, h = settings.start_time, settings.stop_time, settings.step
    h_min, h_max = settings.min_step, settings.max_step or (stop - t)
    times, rows = [t], [rec.values(state)]
    stopped, rejected, failure = None, 0, None
    with progress_bar(stop - t, system.name, "s", settings.progress,
                      bar_format="{desc}: {n:.4g}/{total:.4g} s simulated [{elapsed}<{remaining}]") as bar:
        while t < stop - 1e-12 * max(1.0, abs(stop)):
            h = min(h, stop - t)
            snapshot = system.get_state(state)
            try:
                full = system.step(t, h, state, ext, "jacobi")
                state = system.set_state(full, snapshot)
                half = system.step(t, h / 2, state, ext, "jacobi")
                two = system.step(t + h / 2, h / 2, half, ext, "jacobi")
            except FMUError as err:
                stopped, failure = err.stop_text(), _detached(err)
                break
            a = np.array(rec.values(full), dtype=object)[rec.real].astype(float)
            b = np.array(rec.values(two), dtype=object)[rec.real].astype(float)
            if not np.all(np.isfinite(b)):
                err = np.inf
            else:
                err = float(np.max(np.abs(a - b) / (settings.atol + settings.rtol * np.abs(b)), initial=0.0))
            if err <= 1.0 or h <= h_min * (1 + 1e-9):
                if err > 1.0:
                    messages.append(LogMessage(t, system.name, "warning",
                                               f"step {h:g} at the minimum step does not meet the tolerance"))
                state, t = two, t + h
                times.append(t)
                rows.append(rec.values(state))
                bar.update(h)
                found = rec.problem(np.array(times[-1:]), np.array(rows[-1:], dtype=object))
                if found:
                    stopped = found[1]
                    times.pop(), rows.pop()
                    break
                if _ended(state, times, messages):
                    break
                grow = 2.0 if err == 0 else min(2.0, max(0.2, 0.9 / math.sqrt(err)))
                h = min(h * grow, h_max)
            else:
                rejected += 1
                state = system.set_state(two, snapshot)
                h = max(h * max(0.2, 0.9 / math.sqrt(err)) if np.isfinite(err) else h * 0.2, h_min)
    return _finish(rec, times, rows, messages, {"steps": len(times) - 1, "rejected": rejected}, stopped,
                   me_events(state.states), failure)
