"""A thin, low-overhead layer over one FMI 2.0 or 3.0 instance loaded with fmpy.

fmpy loads the library and instantiates; the per-step calls go straight to the ctypes
functions fmpy bound (``fmu.dll.fmi2DoStep`` ...) with preallocated arguments, and every
status is checked here so an error names the block, the FMI function and the time.

    api = open_instance(archive, "robot", kind="cs", log=on_message)
    api.set_real(vr_array, n, value_array); api.do_step(t, h); api.get_real(...)
"""

from __future__ import annotations

import ctypes
import itertools
from ctypes import (POINTER, byref, c_bool, c_double, c_float, c_int, c_int8, c_int16, c_int32, c_int64,
                    c_size_t, c_uint, c_uint8, c_uint16, c_uint32, c_uint64, c_void_p)
from typing import Any, Callable

import numpy as np

_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
_MAX_EARLY_RETURNS = 1000  # doSteps to complete one communication step of an FMI 3 FMU returning early


class FMUError(RuntimeError):
    """An FMI call returned a bad status (names the block, the function and the time)."""

    def __init__(self, block: str, function: str, status: int, time: float, detail: str = "",
                 fmu: str | None = None) -> None:
        label = _STATUS[status] if 0 <= status < len(_STATUS) else f"illegal status {status}"
        text = f"FMU block {block!r}{f' ({fmu})' if fmu else ''}: {function} returned {label} at t={time:.9g}"
        super().__init__(text + (f": {detail}" if detail else ""))
        self.block, self.function, self.status, self.time = block, function, status, time
        self.detail, self.fmu = detail, fmu

    def stop_text(self) -> str:
        """The ``Result.stopped`` text of a run this error ended: block, function and time."""
        return f"{self} (the run stopped; rows before t={self.time:.10g} are kept)"

    def with_file(self, fmu: str) -> "FMUError":
        """The same error naming the FMU file too (errors at initialization)."""
        return FMUError(self.block, self.function, self.status, self.time, self.detail, fmu)


LogSink = Callable[[str, str, int], None]  # (category, message, status)

# fmpy's native logger proxy (it formats the FMU's variadic messages) keeps ONE global
# pointer to the Python logger registered last, shared by every FMI 2 instance of the
# process, fmpy's own included. So every instance registers the same module-level
# callback, which lives as long as the process, and dispatches on the instance's
# componentEnvironment; messages of instances not ours go to fmpy's default printer.
_FMI2_SINKS: dict[int, Callable[[Any, Any, int], None]] = {}
_FMI2_KEYS = itertools.count(1)


def _fmi2_dispatch(env: int | None, name: bytes, status: int, category: bytes, message: bytes) -> None:
    sink = _FMI2_SINKS.get(env or 0)
    if sink is None:
        from fmpy.fmi1 import printLogMessage

        printLogMessage(env, name, status, category, message)
    else:
        sink(category, message, status)


_FMI2_LOGGER: Any = None  # the ctypes callback object, created on first use (fmpy imported lazily)


def _fmi2_logger() -> Any:
    global _FMI2_LOGGER
    if _FMI2_LOGGER is None:
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE

        _FMI2_LOGGER = fmi2CallbackLoggerTYPE(_fmi2_dispatch)
    return _FMI2_LOGGER


class Instance:
    """One instantiated FMU. ``time`` is the instance's current time (used in messages)."""

    def __init__(self, fmu: Any, block: str, version: int, kind: str) -> None:
        self.fmu, self.block, self.version, self.kind = fmu, block, version, kind
        self.c = fmu.component
        self.clock: Any = None  # a model-exchange engine's state whose t_inst is the time (see time)
        self._time = 0.0
        self.last_error = ""
        self.alive = True
        self.initialized = False
        # noSetFMUStatePriorToCurrentPoint: true until a state is saved (it may then be restored,
        # as the variable-step master's rollback does)
        self.no_set_prior = True

    @property
    def time(self) -> float:
        """The instance's current time (the last time set; a C engine's own while it integrates)."""
        return self._time if self.clock is None else self.clock.t_inst

    @time.setter
    def time(self, value: float) -> None:
        self._time = value
        if self.clock is not None:
            self.clock.t_inst = value

    def check(self, function: str, status: int) -> None:
        """Raise :class:`FMUError` when ``status`` is worse than Warning."""
        if status > 1:
            raise FMUError(self.block, function, status, self.time, self.last_error)

    def free(self) -> None:
        """Terminate (when initialized) and free the instance; idempotent, statuses ignored."""
        if self.alive:
            self.alive = False
            if self.initialized:
                getattr(self._dll, f"fmi{self.version}Terminate")(self.c)
            self.fmu.freeInstance()


# FMI 3 get/set function suffix -> C value type (Enumeration variables use the Int64 functions)
_FMI3_CTYPES = {"Float64": c_double, "Float32": c_float, "Int8": c_int8, "UInt8": c_uint8, "Int16": c_int16,
                "UInt16": c_uint16, "Int32": c_int32, "UInt32": c_uint32, "Int64": c_int64, "UInt64": c_uint64,
                "Boolean": c_bool, "String": ctypes.c_char_p}
_FMI3_ALIASES = {"Real": "Float64", "Integer": "Int32"}  # the FMI 2 group names, accepted by Fmi3 too


class BinaryValues:
    """Values of FMI 3 Binary variables (``bytes`` per entry) with the size and pointer arrays
    fmi3Get/SetBinary exchange."""

    def __init__(self, n: int) -> None:
        self.data: list[bytes] = [b""] * n
        self.sizes = (c_size_t * max(n, 1))()
        self.pointers = (POINTER(c_uint8) * max(n, 1))()
        self._keep: list[Any] = [None] * n  # the buffers the pointers point into

    def __len__(self) -> int:
        return len(self.data)

    def __getitem__(self, i: Any) -> Any:
        return self.data[i]

    def __setitem__(self, i: int, value: bytes) -> None:
        self.data[i] = bytes(value)

    def pull(self) -> None:
        """Copy what the FMU returned (its buffers are only valid until the next call)."""
        self.data = [ctypes.string_at(p, n) if p else b"" for p, n in zip(self.pointers, self.sizes)][:len(self.data)]

    def push(self) -> None:
        for i, value in enumerate(self.data):
            self._keep[i] = (c_uint8 * max(len(value), 1)).from_buffer_copy(value or b"\0")
            self.pointers[i] = ctypes.cast(self._keep[i], POINTER(c_uint8))
            self.sizes[i] = len(value)


def _array(ctype: Any, values: Any) -> Any:
    values = list(values)
    return (ctype * len(values))(*values)


_FMI2_CTYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int, "String": ctypes.c_char_p}


def buffers(version: int, type_: str, vrs: list[int], n: int | None = None) -> tuple[Any, Any]:
    """Preallocated ``(value references, values)`` ctypes arrays for the get/set functions of
    ``type_`` (FMI ``version`` 2 or 3; ``n`` values, default one per reference; FMI 3 Binary:
    :class:`BinaryValues`)."""
    n = len(vrs) if n is None else n
    if version == 2:
        return _array(c_uint, vrs), (_FMI2_CTYPES[type_] * n)()
    type_ = _FMI3_ALIASES.get(type_, type_)
    return _array(c_uint, vrs), BinaryValues(n) if type_ == "Binary" else (_FMI3_CTYPES[type_] * n)()


class Fmi2(Instance):
    """FMI 2.0 instance: ``kind`` is ``"cs"`` or ``"me"``."""

    def __init__(self, archive: Any, block: str, kind: str, log: LogSink, logging_on: bool) -> None:
        from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2CallbackFunctions
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy import calloc, free
        from fmpy.logging import addLoggerProxy

        md = archive.model_description
        iface = md.coSimulation if kind == "cs" else md.modelExchange
        cls = FMU2Slave if kind == "cs" else FMU2Model
        fmu = cls(guid=md.guid, unzipDirectory=archive.unzip_dir, modelIdentifier=iface.modelIdentifier,
                  instanceName=block)

        def sink(category: bytes | None, message: bytes | None, status: int) -> None:
            text = (message or b"").decode("utf-8", "replace")
            if status > 1:
                self.last_error = text
            log((category or b"").decode("utf-8", "replace"), text, status)

        self._log_key = next(_FMI2_KEYS)
        _FMI2_SINKS[self._log_key] = sink
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = _fmi2_logger()
        self._callbacks.componentEnvironment = self._log_key
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self._callbacks))
        try:
            fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        except BaseException:  # the sink (and through it the block) must not stay in the global table
            _FMI2_SINKS.pop(self._log_key, None)
            raise
        super().__init__(fmu, block, 2, kind)
        d = fmu.dll
        self._get = {"Real": d.fmi2GetReal, "Integer": d.fmi2GetInteger, "Boolean": d.fmi2GetBoolean,
                     "String": d.fmi2GetString}
        self._set = {"Real": d.fmi2SetReal, "Integer": d.fmi2SetInteger, "Boolean": d.fmi2SetBoolean,
                     "String": d.fmi2SetString}
        self._do_step = d.fmi2DoStep if kind == "cs" else None
        self._dll = d
        self._bool = c_int
        self._event_info = None
        if kind == "me":
            from fmpy.fmi2 import fmi2EventInfo

            self._event_info = fmi2EventInfo()
            self._enter, self._term = c_int(0), c_int(0)

    # -- setup --------------------------------------------------------------------------
    def setup(self, t0: float, stop_time: float | None, tolerance: float | None) -> None:
        self.time = t0
        self.check("fmi2SetupExperiment", self._dll.fmi2SetupExperiment(
            self.c, tolerance is not None, tolerance or 0.0, t0, stop_time is not None, stop_time or 0.0))

    def enter_initialization(self) -> None:
        self.check("fmi2EnterInitializationMode", self._dll.fmi2EnterInitializationMode(self.c))

    def exit_initialization(self) -> None:
        self.check("fmi2ExitInitializationMode", self._dll.fmi2ExitInitializationMode(self.c))
        self.initialized = True

    # -- values -------------------------------------------------------------------------
    def buffers(self, type_: str, vrs: list[int], n: int | None = None) -> tuple[Any, Any]:
        return buffers(2, type_, vrs, n)

    def get(self, type_: str, vr: Any, values: Any) -> None:
        status = self._get[type_](self.c, vr, len(vr), values)
        if status > 1:
            self.check(f"fmi2Get{type_}", status)

    def set(self, type_: str, vr: Any, values: Any) -> None:
        status = self._set[type_](self.c, vr, len(vr), values)
        if status > 1:
            self.check(f"fmi2Set{type_}", status)

    # -- co-simulation ------------------------------------------------------------------
    def do_step(self, t: float, h: float) -> bool:
        """doStep ``t -> t + h``; True when the FMU ended the simulation (Discard or Error with
        fmi2Terminated true, as fmpy reads it): ``time`` is then its fmi2LastSuccessfulTime."""
        status = self._do_step(self.c, t, h, int(self.no_set_prior))
        if status:
            self.time = t
            if status in (2, 3) and self._terminated():
                return True
            self.check("fmi2DoStep", status)
        self.time = t + h
        return False

    def _terminated(self) -> bool:
        flag, last = c_int(0), c_double(self.time)
        if self._dll.fmi2GetBooleanStatus(self.c, 3, byref(flag)) > 1 or not flag.value:  # fmi2Terminated
            return False
        if self._dll.fmi2GetRealStatus(self.c, 2, byref(last)) <= 1:  # fmi2LastSuccessfulTime
            self.time = last.value
        return True

    # -- model exchange -----------------------------------------------------------------
    def set_time(self, t: float) -> None:
        self.time = t
        self.check("fmi2SetTime", self._dll.fmi2SetTime(self.c, t))

    def set_x(self, x_ptr: Any, nx: int) -> None:
        self.check("fmi2SetContinuousStates", self._dll.fmi2SetContinuousStates(self.c, x_ptr, nx))

    def get_x(self, x_ptr: Any, nx: int) -> None:
        self.check("fmi2GetContinuousStates", self._dll.fmi2GetContinuousStates(self.c, x_ptr, nx))

    def get_dx(self, dx_ptr: Any, nx: int) -> None:
        self.check("fmi2GetDerivatives", self._dll.fmi2GetDerivatives(self.c, dx_ptr, nx))

    def get_z(self, z_ptr: Any, nz: int) -> None:
        self.check("fmi2GetEventIndicators", self._dll.fmi2GetEventIndicators(self.c, z_ptr, nz))

    def enter_event_mode(self) -> None:
        self.check("fmi2EnterEventMode", self._dll.fmi2EnterEventMode(self.c))

    def enter_continuous_mode(self) -> None:
        self.check("fmi2EnterContinuousTimeMode", self._dll.fmi2EnterContinuousTimeMode(self.c))

    def update_discrete(self) -> tuple[bool, bool, bool, float | None]:
        """One event iteration: ``(again, terminate, states_changed, next_event_time)``."""
        info = self._event_info
        info.nextEventTimeDefined = 0
        self.check("fmi2NewDiscreteStates", self._dll.fmi2NewDiscreteStates(self.c, byref(info)))
        return (bool(info.newDiscreteStatesNeeded), bool(info.terminateSimulation),
                bool(info.valuesOfContinuousStatesChanged),
                info.nextEventTime if info.nextEventTimeDefined else None)

    def completed_step(self) -> tuple[bool, bool]:
        """``(enter_event_mode, terminate)`` after an accepted integrator step."""
        self._enter.value = self._term.value = 0
        self.check("fmi2CompletedIntegratorStep", self._dll.fmi2CompletedIntegratorStep(
            self.c, int(self.no_set_prior), byref(self._enter), byref(self._term)))
        return bool(self._enter.value), bool(self._term.value)

    # -- state and derivatives ----------------------------------------------------------
    def get_fmu_state(self) -> c_void_p:
        state = c_void_p()
        self.no_set_prior = False
        self.check("fmi2GetFMUstate", self._dll.fmi2GetFMUstate(self.c, byref(state)))
        return state

    def set_fmu_state(self, state: c_void_p) -> None:
        self.check("fmi2SetFMUstate", self._dll.fmi2SetFMUstate(self.c, state))

    def free_fmu_state(self, state: c_void_p) -> None:
        if self.alive:
            self.check("fmi2FreeFMUstate", self._dll.fmi2FreeFMUstate(self.c, byref(state)))

    def directional(self, unknowns: list[int], knowns: list[int], seed: np.ndarray) -> np.ndarray:
        out = (c_double * len(unknowns))()
        self.check("fmi2GetDirectionalDerivative", self._dll.fmi2GetDirectionalDerivative(
            self.c, _array(c_uint, unknowns), len(unknowns), _array(c_uint, knowns), len(knowns),
            _array(c_double, seed), out))
        return np.array(out)

    def free(self) -> None:
        """Free the instance, then stop routing log messages to this block."""
        super().free()
        _FMI2_SINKS.pop(self._log_key, None)


class Fmi3(Instance):
    """FMI 3.0 instance: ``kind`` is ``"cs"`` or ``"me"``."""

    def __init__(self, archive: Any, block: str, kind: str, log: LogSink, logging_on: bool) -> None:
        from fmpy.fmi3 import FMU3Model, FMU3Slave

        md = archive.model_description
        iface = md.coSimulation if kind == "cs" else md.modelExchange
        cls = FMU3Slave if kind == "cs" else FMU3Model
        fmu = cls(guid=md.guid, unzipDirectory=archive.unzip_dir, modelIdentifier=iface.modelIdentifier,
                  instanceName=block)

        def logger(env, status, category, message):  # noqa: ANN001 - ctypes callback
            text = (message or b"").decode("utf-8", "replace")
            if status > 1:
                self.last_error = text
            log((category or b"").decode("utf-8", "replace"), text, status)

        fmu.instantiate(loggingOn=logging_on, logMessage=logger)
        super().__init__(fmu, block, 3, kind)
        d = fmu.dll
        self._dll = d
        self._get = {k: getattr(d, f"fmi3Get{k}") for k in (*_FMI3_CTYPES, "Binary")}
        self._set = {k: getattr(d, f"fmi3Set{k}") for k in (*_FMI3_CTYPES, "Binary")}
        self._flags = [c_bool(False) for _ in range(5)]
        self._t_out = c_double(0.0)
        self._t0, self._stop, self._tol = 0.0, None, None

    def setup(self, t0: float, stop_time: float | None, tolerance: float | None) -> None:
        self.time, self._t0, self._stop, self._tol = t0, t0, stop_time, tolerance

    def enter_initialization(self) -> None:
        self.check("fmi3EnterInitializationMode", self._dll.fmi3EnterInitializationMode(
            self.c, self._tol is not None, self._tol or 0.0, self._t0, self._stop is not None, self._stop or 0.0))

    def exit_initialization(self) -> None:
        self.check("fmi3ExitInitializationMode", self._dll.fmi3ExitInitializationMode(self.c))
        self.initialized = True

    def buffers(self, type_: str, vrs: list[int], n: int | None = None) -> tuple[Any, Any]:
        return buffers(3, type_, vrs, n)

    def get(self, type_: str, vr: Any, values: Any) -> None:
        type_ = _FMI3_ALIASES.get(type_, type_)
        if type_ == "Binary":
            status = self._get[type_](self.c, vr, len(vr), values.sizes, values.pointers, len(values))
            values.pull()
        else:
            status = self._get[type_](self.c, vr, len(vr), values, len(values))
        if status > 1:
            self.check(f"fmi3Get{type_}", status)

    def set(self, type_: str, vr: Any, values: Any) -> None:
        type_ = _FMI3_ALIASES.get(type_, type_)
        if type_ == "Binary":
            values.push()
            status = self._set[type_](self.c, vr, len(vr), values.sizes, values.pointers, len(values))
        else:
            status = self._set[type_](self.c, vr, len(vr), values, len(values))
        if status > 1:
            self.check(f"fmi3Set{type_}", status)

    def do_step(self, t: float, h: float) -> bool:
        """doStep ``t -> t + h``; True when the FMU asked to terminate (``time`` is then its
        lastSuccessfulTime if it returned early). An early return without termination is
        completed by further doSteps from lastSuccessfulTime to ``t + h``."""
        f, end = self._flags, t + h
        for _ in range(_MAX_EARLY_RETURNS):
            f[1].value = f[2].value = False
            status = self._dll.fmi3DoStep(self.c, t, end - t, self.no_set_prior, byref(f[0]), byref(f[1]),
                                          byref(f[2]), byref(self._t_out))
            self.time = self._t_out.value if f[2].value else end
            if status > 1 and not f[1].value:
                self.time = t
                self.check("fmi3DoStep", status)
            if f[1].value:
                return True
            if not f[2].value or self.time >= end:
                self.time = end
                return False
            t = self.time  # returned early: the step is completed from where it stopped
        raise FMUError(self.block, "fmi3DoStep", 3, self.time,
                       f"returned early {_MAX_EARLY_RETURNS} times before t={end:.9g}")

    def set_time(self, t: float) -> None:
        self.time = t
        self.check("fmi3SetTime", self._dll.fmi3SetTime(self.c, t))

    def set_x(self, x_ptr: Any, nx: int) -> None:
        self.check("fmi3SetContinuousStates", self._dll.fmi3SetContinuousStates(self.c, x_ptr, nx))

    def get_x(self, x_ptr: Any, nx: int) -> None:
        self.check("fmi3GetContinuousStates", self._dll.fmi3GetContinuousStates(self.c, x_ptr, nx))

    def get_dx(self, dx_ptr: Any, nx: int) -> None:
        self.check("fmi3GetContinuousStateDerivatives",
                   self._dll.fmi3GetContinuousStateDerivatives(self.c, dx_ptr, nx))

    def get_z(self, z_ptr: Any, nz: int) -> None:
        self.check("fmi3GetEventIndicators", self._dll.fmi3GetEventIndicators(self.c, z_ptr, nz))

    def enter_event_mode(self) -> None:
        self.check("fmi3EnterEventMode", self._dll.fmi3EnterEventMode(self.c))

    def enter_continuous_mode(self) -> None:
        self.check("fmi3EnterContinuousTimeMode", self._dll.fmi3EnterContinuousTimeMode(self.c))

    def update_discrete(self) -> tuple[bool, bool, bool, float | None]:
        f = self._flags
        for flag in f:
            flag.value = False
        self.check("fmi3UpdateDiscreteStates", self._dll.fmi3UpdateDiscreteStates(
            self.c, byref(f[0]), byref(f[1]), byref(f[2]), byref(f[3]), byref(f[4]), byref(self._t_out)))
        return f[0].value, f[1].value, f[3].value, self._t_out.value if f[4].value else None

    def completed_step(self) -> tuple[bool, bool]:
        # CasADi 3.8 leaves both outputs unset, so they are cleared before the call
        f = self._flags
        f[0].value = f[1].value = False
        self.check("fmi3CompletedIntegratorStep", self._dll.fmi3CompletedIntegratorStep(
            self.c, self.no_set_prior, byref(f[0]), byref(f[1])))
        return f[0].value, f[1].value

    def get_fmu_state(self) -> c_void_p:
        state = c_void_p()
        self.no_set_prior = False
        self.check("fmi3GetFMUState", self._dll.fmi3GetFMUState(self.c, byref(state)))
        return state

    def set_fmu_state(self, state: c_void_p) -> None:
        self.check("fmi3SetFMUState", self._dll.fmi3SetFMUState(self.c, state))

    def free_fmu_state(self, state: c_void_p) -> None:
        if self.alive:
            self.check("fmi3FreeFMUState", self._dll.fmi3FreeFMUState(self.c, byref(state)))

    def directional(self, unknowns: list[int], knowns: list[int], seed: np.ndarray) -> np.ndarray:
        out = (c_double * len(unknowns))()
        self.check("fmi3GetDirectionalDerivative", self._dll.fmi3GetDirectionalDerivative(
            self.c, _array(c_uint, unknowns), len(unknowns), _array(c_uint, knowns), len(knowns),
            _array(c_double, seed), len(seed), out, len(unknowns)))
        return np.array(out)


def open_instance(archive: Any, block: str, kind: str, log: LogSink, logging_on: bool = False) -> Fmi2 | Fmi3:
    """Instantiate ``archive``'s FMU as ``kind`` (``"cs"``/``"me"``) under the name ``block``."""
    cls = Fmi2 if archive.model_description.fmiVersion.startswith("2") else Fmi3
    return cls(archive, block, kind, log, logging_on)


def pointer(array: np.ndarray) -> Any:
    """A ctypes ``double*`` to a contiguous float64 numpy array (kept valid by the array)."""
    return array.ctypes.data_as(POINTER(c_double))


__all__ = ["BinaryValues", "FMUError", "Fmi2", "Fmi3", "Instance", "buffers", "open_instance", "pointer"]
