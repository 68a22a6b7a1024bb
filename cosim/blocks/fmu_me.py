"""Integration of a model-exchange FMU over communication steps, with its events.

Explicit RK4 with internal sub-steps, or scipy's ``solve_ivp`` (``"solve_ivp"``: RK45; the
implicit ``"bdf"`` and ``"radau"`` for stiff models); after every accepted step:
state events (a sign change of an event indicator, located by safeguarded secant/bisection on
the re-integrated step to ``event_tolerance``), time events (the FMU's next event time is hit
exactly) and step events (``completedIntegratorStep`` asks for event mode). Each event runs the
FMI event iteration and is recorded in :attr:`MEIntegrator.events` as ``(time, kind)``.
An FMU that requests termination (in completedIntegratorStep or an event update) stops the
integration where it asked: :attr:`MEIntegrator.terminated` is then True and ``t`` that time.
"""

from __future__ import annotations

import ctypes
import math
import os
from ctypes import POINTER, c_double, c_int, c_void_p
from pathlib import Path
from typing import Any, Callable

import numpy as np

from cosim.blocks.fmu_api import Instance, pointer


INTEGRATORS = {"rk4": None, "solve_ivp": "RK45", "bdf": "BDF", "radau": "Radau"}  # name -> scipy method

# The same integration in C (cosim/blocks/me_engine.c), one call per communication step
ENGINE_SOURCE = Path(__file__).with_name("me_engine.c")
EVENT_KINDS = (None, "time", "state", "step", "input", "parameter")  # me_engine.c's EV_* codes
# me_engine.c's ME_* function indices -> FMI 2 / FMI 3 function names
ENGINE_FUNCTIONS = {
    2: ("fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetContinuousStates", "fmi2GetDerivatives",
        "fmi2GetEventIndicators", "fmi2EnterEventMode", "fmi2EnterContinuousTimeMode", "fmi2NewDiscreteStates",
        "fmi2CompletedIntegratorStep", "fmi2SetReal"),
    3: ("fmi3SetTime", "fmi3SetContinuousStates", "fmi3GetContinuousStates", "fmi3GetContinuousStateDerivatives",
        "fmi3GetEventIndicators", "fmi3EnterEventMode", "fmi3EnterContinuousTimeMode", "fmi3UpdateDiscreteStates",
        "fmi3CompletedIntegratorStep", "fmi3SetFloat64")}
_EVENT_BUFFER = 4096  # events recorded per engine call (more are counted in MEIntegrator.dropped_events)


class MEState(ctypes.Structure):
    """me_engine.c's ``me_t``: one instance's integration state, shared with the C engine."""

    _fields_ = [("c", c_void_p), ("fn", c_void_p * len(ENGINE_FUNCTIONS[2])),
                *[(n, c_int) for n in ("version", "nx", "nz", "call_completed", "substeps", "no_set_prior",
                                        "terminated", "next_defined", "n_events", "max_events", "fail_fn",
                                        "fail_status")],
                *[(n, c_double) for n in ("max_step", "event_tol", "t", "next_event", "t_inst")],
                ("x", POINTER(c_double)), ("z", POINTER(c_double)), ("work", POINTER(c_double)),
                ("event_t", POINTER(c_double)), ("event_kind", POINTER(c_int))]


_ENGINE: dict[str, Any] = {}  # $CC -> the compiled engine (None when it cannot be compiled), once per process


def engine() -> Any:
    """The compiled me_engine.c (``me_advance``, ``me_input_event``), or None without a C compiler."""
    cc = os.environ.get("CC", "cc")
    if cc not in _ENGINE:
        from cosim.blocks.fmu_loop import LoopCompileError, _library

        try:
            lib = _library(ENGINE_SOURCE.read_text(), "fmu_me_engine")
            lib.me_advance.argtypes = [POINTER(MEState), c_double, c_double]
            lib.me_advance.restype = c_int
            _ENGINE[cc] = lib
        except LoopCompileError:
            _ENGINE[cc] = None
    return _ENGINE[cc]


class MEIntegrator:
    """Continuous-time integration of one model-exchange instance (created after initialization)."""

    def __init__(self, block: Any, inst: Instance, t0: float) -> None:
        md = block.archive.model_description
        self.block, self.inst = block, inst
        self.nx = len(md.derivatives)
        self.nz = int(md.numberOfEventIndicators or 0)
        self.state_names = [d.variable.derivative.name if d.variable.derivative is not None else d.variable.name
                            for d in md.derivatives]
        me = md.modelExchange
        self.call_completed = (not me.completedIntegratorStepNotNeeded if md.fmiVersion.startswith("2")
                               else me.needsCompletedIntegratorStep)
        self.x, self.dx = np.zeros(self.nx), np.zeros(self.nx)
        self.z, self._zt = np.zeros(self.nz), np.zeros(self.nz)
        self._xp, self._dxp, self._ztp = pointer(self.x), pointer(self.dx), pointer(self._zt)
        self._xt = np.zeros(self.nx)
        self._xtp = pointer(self._xt)
        self.t = t0
        self.next_event: float | None = None
        self.events: list[tuple[float, str]] = []
        self.dropped_events = 0  # events beyond the engine's per-call buffer (counted, not recorded)
        self.terminated = False
        self.native: MEState | None = None  # the C engine's state (RK4 with a C compiler)
        # the C engine calls the FMU's functions: not for an FMU in another process (isolation)
        lib = engine() if block.integrator == "rk4" and inst.fmu is not None else None
        if lib is not None:
            self._advance = lib.me_advance
            self._attach_engine(block, inst)
        self._event_iteration(first=True)

    def _attach_engine(self, block: Any, inst: Instance) -> None:
        """Set up :attr:`native` (the arrays it points into live on this object)."""
        st = MEState()
        st.c = inst.c
        for i, name in enumerate(ENGINE_FUNCTIONS[inst.version]):
            st.fn[i] = ctypes.cast(getattr(inst.fmu.dll, name), c_void_p).value
        st.version, st.nx, st.nz, st.call_completed = inst.version, self.nx, self.nz, int(bool(self.call_completed))
        st.substeps, st.max_step, st.event_tol = block.substeps, block.max_step or 0.0, block.event_tolerance
        self._work = np.zeros(9 * self.nx + 4 * self.nz + 1)
        st.x, st.z, st.work = self._xp, pointer(self.z), pointer(self._work)
        st.t_inst = inst.time
        self.native = st
        self.reserve_events(_EVENT_BUFFER)
        inst.clock = st  # the instance's time (in log messages) follows the engine's setTime calls

    def reserve_events(self, n: int) -> None:
        """Room for ``n`` events per engine call (the compiled loop makes one call per run)."""
        st = self.native
        self._event_t, self._event_kind = np.zeros(n), np.zeros(n, dtype=np.intc)
        st.event_t, st.event_kind = pointer(self._event_t), self._event_kind.ctypes.data_as(POINTER(c_int))
        st.max_events = n

    def push(self) -> MEState:
        """Copy the integration state into :attr:`native` (x and z are shared arrays)."""
        st = self.native
        st.t, st.terminated, st.no_set_prior = self.t, self.terminated, self.inst.no_set_prior
        st.next_defined, st.next_event = self.next_event is not None, self.next_event or 0.0
        st.n_events = 0
        return st

    def pull(self, status: int = 0) -> None:
        """Copy :attr:`native`'s state and events back; raise FMUError when the engine failed."""
        st = self.native
        self.t, self.terminated = st.t, bool(st.terminated)
        self.next_event = st.next_event if st.next_defined else None
        n = min(st.n_events, st.max_events)
        self.events += [(float(t), EVENT_KINDS[k]) for t, k in zip(self._event_t[:n], self._event_kind[:n])]
        self.dropped_events += st.n_events - n
        st.n_events = 0
        if status:
            self.inst.check(ENGINE_FUNCTIONS[self.inst.version][st.fail_fn], st.fail_status)

    # -- FMU evaluations ----------------------------------------------------------------
    def _f(self, t: float, x: np.ndarray) -> np.ndarray:
        self._xt[:] = x
        self.inst.set_time(t)
        self.inst.set_x(self._xtp, self.nx)
        self.inst.get_dx(self._dxp, self.nx)
        return self.dx.copy()

    def _indicators(self, t: float, x: np.ndarray) -> np.ndarray:
        self._xt[:] = x
        self.inst.set_time(t)
        self.inst.set_x(self._xtp, self.nx)
        self.inst.get_z(self._ztp, self.nz)
        return self._zt.copy()

    def _rk4(self, t: float, x: np.ndarray, h: float) -> np.ndarray:
        k1 = self._f(t, x)
        k2 = self._f(t + h / 2, x + h / 2 * k1)
        k3 = self._f(t + h / 2, x + h / 2 * k2)
        k4 = self._f(t + h, x + h * k3)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    # -- stepping -----------------------------------------------------------------------
    def advance(self, t: float, h: float) -> None:
        """Integrate from ``t`` (the instance's time) to ``t + h`` with the inputs already set."""
        if self.native is not None:
            self.pull(self._advance(ctypes.byref(self.push()), t, h))
            return
        b = self.block
        n = b.substeps if b.max_step is None else max(b.substeps, math.ceil(h / b.max_step - 1e-9))
        t_end = t + h
        tiny = 1e-12 * max(1.0, abs(t_end))
        k = 1
        while not self.terminated:
            target = t_end if k >= n else t + k * h / n
            if self.next_event is not None and self.next_event <= self.t + tiny:
                self._commit(self.t, self.x, "time")
                continue
            if self.t >= t_end - tiny:
                break
            stop, kind = target, None
            if self.next_event is not None and self.next_event <= target + tiny:
                stop, kind = min(self.next_event, target), "time"
            if b.integrator == "rk4":
                t_new, x_new, state_event = self._rk4_step(stop)
            else:
                t_new, x_new, state_event = self._ivp_step(stop)
            if state_event:
                kind = "state"
            elif kind == "time" and t_new < stop:
                kind = None
            self._commit(t_new, x_new, kind)
            if t_new >= target - tiny:
                k += 1

    def _rk4_step(self, stop: float) -> tuple[float, np.ndarray, bool]:
        t0, x0 = self.t, self.x.copy()
        x1 = self._rk4(t0, x0, stop - t0)
        if self.nz == 0:
            return stop, x1, False
        z1 = self._indicators(stop, x1)
        if not _crossed(self.z, z1).any():
            return stop, x1, False
        return (*self._locate(t0, x0, self.z.copy(), stop, x1, z1), True)

    def _locate(self, t0: float, x0: np.ndarray, za: np.ndarray, tb: float, xb: np.ndarray,
                zb: np.ndarray) -> tuple[float, np.ndarray]:
        """Earliest indicator crossing in ``(t0, tb]``: the right end of a bracket shorter than the
        tolerance (secant estimates, bisection when one end stalls)."""
        ta = t0
        tol = self.block.event_tolerance * max(1.0, abs(tb))
        last = ""
        while tb - ta > tol:
            crossed = np.flatnonzero(_crossed(za, zb))
            frac = min(za[i] / (za[i] - zb[i]) if za[i] != zb[i] else 0.5 for i in crossed)
            if last == "aa" or last == "bb" or not 0.0 < frac < 1.0:
                frac = 0.5
            tm = min(max(ta + frac * (tb - ta), ta + tol / 4), tb - tol / 4)
            xm = self._rk4(t0, x0, tm - t0)
            zm = self._indicators(tm, xm)
            if _crossed(za, zm).any():
                tb, xb, zb = tm, xm, zm
                last = (last + "b")[-2:]
            else:
                ta, za = tm, zm
                last = (last + "a")[-2:]
        return tb, xb

    def _ivp_step(self, stop: float) -> tuple[float, np.ndarray, bool]:
        """solve_ivp to ``stop`` or the first indicator crossing; indicators at zero at the start
        are disabled for this step (they trigger when leaving zero otherwise)."""
        from scipy.integrate import solve_ivp

        events = []
        for i in np.flatnonzero(self.z != 0):
            def event(t: float, x: np.ndarray, i: int = int(i)) -> float:
                return self._indicators(t, x)[i]
            event.terminal, event.direction = True, -1.0 if self.z[i] > 0 else 1.0
            events.append(event)
        sol = solve_ivp(self._f, (self.t, stop), self.x.copy(), method=INTEGRATORS[self.block.integrator],
                        rtol=self.block.rtol, atol=self.block.rtol * 1e-2, events=events or None,
                        dense_output=bool(events))
        if sol.status == -1:
            raise RuntimeError(f"FMU block {self.block.name!r}: solve_ivp failed at t={self.t:.9g}: {sol.message}")
        if sol.status == 1:  # step just past the root so the FMU sees the crossing
            t_ev = min(te[0] for te in sol.t_events if len(te))
            t_right = min(t_ev + self.block.event_tolerance * max(1.0, abs(t_ev)), stop)
            return float(t_right), np.asarray(sol.sol(t_right)), True
        return stop, sol.y[:, -1].copy(), False

    def _commit(self, t: float, x: np.ndarray, kind: str | None) -> None:
        """Accept ``(t, x)``: completed step, then the event iteration if an event is due."""
        self.t = t
        self.x[:] = x
        self.inst.set_time(t)
        self.inst.set_x(self._xp, self.nx)
        if not np.isfinite(x).all():  # no events from a diverged state: the master stops on this row
            return
        if self.call_completed:
            step_event, terminate = self.inst.completed_step()
            if terminate:
                self.terminated = True
                return
            if step_event and kind is None:
                kind = "step"
        if kind is not None:
            self.events.append((float(t), kind))
            self.inst.enter_event_mode()
            self._event_iteration()
        elif self.nz:
            self.inst.get_z(self._ztp, self.nz)
            self.z[:] = self._zt

    def event(self, kind: str, action: Callable[[], None]) -> None:
        """An event at the current time: enter event mode, ``action()`` (set discrete inputs or
        tunable parameters), event iteration, back to continuous time; recorded as ``(t, kind)``."""
        if self.terminated:
            return
        self.events.append((float(self.t), kind))
        self.inst.enter_event_mode()
        action()
        self._event_iteration()

    def _event_iteration(self, first: bool = False) -> None:
        """FMI event iteration in event mode, then back to continuous-time mode."""
        changed = False
        while True:
            again, terminate, values_changed, next_event = self.inst.update_discrete()
            changed |= values_changed
            if terminate:
                self.terminated = True
                return
            if not again:
                break
        self.next_event = next_event
        self.inst.enter_continuous_mode()
        if changed or first:
            self.inst.get_x(self._xp, self.nx)
        if self.nz:
            self.inst.get_z(self._ztp, self.nz)
            self.z[:] = self._zt

    # -- rollback -----------------------------------------------------------------------
    def save(self) -> tuple[float, np.ndarray, np.ndarray, float | None, int, bool]:
        return self.t, self.x.copy(), self.z.copy(), self.next_event, len(self.events), self.terminated

    def restore(self, saved: tuple[float, np.ndarray, np.ndarray, float | None, int, bool]) -> None:
        self.t, x, z, self.next_event, n_events, self.terminated = saved
        self.x[:] = x
        self.z[:] = z
        del self.events[n_events:]


def _crossed(za: np.ndarray, zb: np.ndarray) -> np.ndarray:
    """Indicators that changed sign from ``za`` to ``zb`` (reaching zero counts)."""
    return ((za > 0) & (zb <= 0)) | ((za < 0) & (zb >= 0))
