"""The Jacobi master for a System of native blocks and FMI 2 / FMI 3 FMUs (co-simulation and
model exchange), stepped in C.

The native blocks become one CasADi communication-step function (:func:`cosim.fused.cosim_step`
of the native sub-system, whose inputs are the FMU outputs); it is code-generated together
with a small C loop that calls each FMU's fmi2GetReal / fmi2SetReal / fmi2DoStep (FMI 3:
fmi3GetFloat64 / fmi3SetFloat64 / fmi3DoStep) through the function pointers fmpy loaded, and
integrates model-exchange FMUs with :file:`me_engine.c` (RK4 with state, time and step events,
termination, discrete Real inputs set in input events; the same algorithm as
:class:`cosim.blocks.fmu_me.MEIntegrator`). Per step, as :meth:`cosim.system.System.step` does in
Python: FMU outputs at t -> native outputs at t -> FMU inputs, doStep(t, h) or the integration
over [t, t + h], native step with inputs held.

    result = run_fmu_loop(loop, Settings(stop_time=100.0, step=1e-3))   # same Result as simulate()

Applies when every non-native block is an :class:`FMUBlock` (model exchange: integrated with
RK4) whose outputs are scalar Real (Float64), Integer (Int32) or Boolean, whose connected inputs
are scalar Real, whose outputs with feedthrough from a connected input close no algebraic loop
(they may feed other FMUs and native blocks: each row sets an FMU's inputs after the FMUs whose
feedthrough outputs it reads, and evaluates the native blocks again once the FMU outputs they read
are in), no native block draws samples, and the system has no external inputs
(:func:`fmu_loop_unsupported` says why not otherwise).
"""

from __future__ import annotations

import ctypes
import os
from ctypes import POINTER, c_double, c_int, c_uint, c_void_p
from typing import Any

import casadi as ca
import numpy as np
import pandas as pd

from cosim.blocks.base import LogMessage, RunInfo
from cosim.blocks.fmu_api import FMUError
from cosim.blocks.fmu_block import FMUBlock, ended_message
from cosim.blocks.fmu_me import ENGINE_FUNCTIONS, ENGINE_SOURCE, MEState
from cosim.results import Result

_DRIVER = r"""
typedef int (*get_real_t)(void *, const unsigned *, size_t, double *);
typedef int (*get_int_t)(void *, const unsigned *, size_t, int *);
typedef int (*set_real_t)(void *, const unsigned *, size_t, const double *);
typedef int (*do_step_t)(void *, double, double, int);
typedef int (*get_f64_t)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*get_i32_t)(void *, const unsigned *, size_t, int *, size_t);
typedef int (*get_bool3_t)(void *, const unsigned *, size_t, bool *, size_t);
typedef int (*set_f64_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*do_step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
#define SET(f, vr_, n_, y_) (version[f] == 3 ? ((set_f64_t)set[f])(comp[f], vr_, n_, y_, n_) \
                                            : ((set_real_t)set[f])(comp[f], vr_, n_, y_))

/* n outputs of one type (0 Real / Float64, 1 Integer / Int32, 2 Boolean) into y as doubles */
static int get_typed(int version, void *fn, void *c, int type, const unsigned *vr, size_t n, double *y) {
    if (type == 0) return version == 3 ? ((get_f64_t)fn)(c, vr, n, y, n) : ((get_real_t)fn)(c, vr, n, y);
    int s, iv[n];
    bool bv[n];
    if (type == 2 && version == 3) {
        s = ((get_bool3_t)fn)(c, vr, n, bv, n);
        for (size_t j = 0; j < n; j++) y[j] = bv[j];
        return s;
    }
    s = version == 3 ? ((get_i32_t)fn)(c, vr, n, iv, n) : ((get_int_t)fn)(c, vr, n, iv);
    for (size_t j = 0; j < n; j++) y[j] = iv[j];
    return s;
}

/* the monitor a supervising process reads when this one dies (cosim.blocks.fmu_loop_process): mon[0]
 * rows complete, mon[1] the FMU and mon[2] the function (the fail codes below) of the call under way,
 * mon[3] calls begun, mon[4] the row (time index) of that call */
#define MARK(f_, fn_) (mon[1] = (f_), mon[2] = (fn_), mon[3]++)

/* every output group of FMU f (counts n[3f + type], value references from *vr) into *y */
#define GET_ALL(f, n_, vr, y, fail_ret) \
    for (int ty = 0; ty < 3; ty++) { \
        int cnt = n_[3 * (f) + ty]; \
        if (cnt) MARK(f, ty == 0 ? 0 : 2 + ty); \
        if (cnt && (s = get_typed(version[f], get[3 * (f) + ty], comp[f], ty, vr, cnt, y)) > 1) \
            FAIL(f, ty == 0 ? 0 : 2 + ty, s, fail_ret); \
        vr += cnt; y += cnt; \
    }

/* fmi3DoStep t -> t + h, completing early returns from lastSuccessfulTime; *term set (with the
 * time it stopped at) when the FMU asks to terminate. */
static int do_step3(void *fn, void *comp, double t, double h, int *term, double *t_last) {
    double end = t + h, last = t;
    for (int i = 0; i < 1000; i++) {
        bool event = false, stop = false, early = false;
        int s = ((do_step3_t)fn)(comp, t, end - t, true, &event, &stop, &early, &last);
        if (stop) { *term = 1; *t_last = early ? last : end; return 0; }
        if (s > 1 || !early || last >= end) return s;
        t = last;
    }
    return 3;
}
typedef int (*bool_status_t)(void *, int, int *);
typedef int (*real_status_t)(void *, int, double *);

#define FAIL(f_, fn_, s_, ret_) { *fail_fmu = f_; *fail_fn = fn_; *fail_status = s_; STEP_release(mem); return ret_; }
#define FEEDS(f_) (n_post[3 * (f_)] + n_post[3 * (f_) + 1] + n_post[3 * (f_) + 2])
#define SET_FAIL(f_, s_, ret_) { *fail_time = t; FAIL(f_, 1, s_, ret_) }
#define ME_FAIL(f_, ret_) { *fail_time = me[f_]->t_inst; FAIL(f_, 10 + me[f_]->fail_fn, me[f_]->fail_status, ret_) }

/* Jacobi loop over n steps; returns the number of rows written (n + 1 when done). Per FMU f:
 * n_pre[3f + type] outputs without feedthrough (read first), n_in[f] inputs (model exchange: the
 * continuous ones), n_din[f] discrete Real inputs of a model-exchange FMU (me[f] its engine
 * state; set in an input event when they changed from din_last; reread[f]: read its
 * no-feedthrough outputs again after such an event), n_post[3f + type] feedthrough outputs
 * (read after the inputs are set). On an FMI error, *fail_fmu / *fail_fn (0 get Real, 1 set,
 * 2 doStep, 3 get Integer, 4 get Boolean, 10 + i the engine's function i) / *fail_status name it.
 * Before FMU f's step, its parameter schedule entries e (from sched_cur[f] to sched_end[f]) due by
 * t are set (sched_n[e] Real values at sched_off[e]; model exchange: in a parameter event);
 * a non-finite value stops after its row. An FMU that ends the simulation (a CS doStep returning
 * Discard or Error with fmi2Terminated true, FMI 3 terminateSimulation, a model-exchange
 * termination request) ends the run: the next row is written, *term_fmu names the FMU and
 * *term_time is the time it stopped at. */
static int terminated(void *comp, void *bool_status, void *real_status, double *t_last) {
    int flag = 0;
    if (((bool_status_t)bool_status)(comp, 3, &flag) > 1 || !flag) return 0;   /* fmi2Terminated */
    ((real_status_t)real_status)(comp, 2, t_last);                              /* fmi2LastSuccessfulTime */
    return 1;
}

int fmu_loop(int n, double t0, double h, int nf, const int *version, void **comp, void **get, void **set,
             void **step, void **bool_status, void **real_status, me_t **me, const int *reread,
             int *term_fmu, double *term_time, const int *n_pre, const unsigned *pre_vr, const int *n_in,
             const unsigned *in_vr, const int *n_din, const unsigned *din_vr, const int *din_src,
             double *din_last, const int *n_post, const unsigned *post_vr, const int *in_src, int nu,
             const int *u_src, int nc, double *carry, const double *p, double *rows, int *fail_fmu,
             int *fail_fn, int *fail_status, double *fail_time, int *sched_cur, const int *sched_end,
             const double *sched_t, const int *sched_n, const int *sched_off, const unsigned *sched_vr,
             const double *sched_v, int norder, const int *order, const int *u_late, volatile int *mon) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    STEP_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    const casadi_real *arg[sz_arg > 6 ? sz_arg : 6];
    casadi_real *res[sz_res > 2 ? sz_res : 2];
    casadi_int iw[sz_iw + 1];
    casadi_real w[sz_w + 1];
    int npre = 0, nin = 0, npost = 0, ndin = 0;
    for (int f = 0; f < nf; f++) {
        nin += n_in[f];
        ndin += n_din[f];
        for (int ty = 0; ty < 3; ty++) { npre += n_pre[3 * f + ty]; npost += n_post[3 * f + ty]; }
    }
    int nrow = npre + npost + NROW;
    int in_off[nf + 1], din_off[nf + 1], pre_off[nf + 1], post_off[nf + 1];  /* per FMU, where its values start */
    in_off[0] = din_off[0] = pre_off[0] = post_off[0] = 0;
    for (int f = 0; f < nf; f++) {
        in_off[f + 1] = in_off[f] + n_in[f];
        din_off[f + 1] = din_off[f] + n_din[f];
        pre_off[f + 1] = pre_off[f] + n_pre[3 * f] + n_pre[3 * f + 1] + n_pre[3 * f + 2];
        post_off[f + 1] = post_off[f] + FEEDS(f);
    }
    double u[nu + 1], t, carry_next[nc + 1], in_val[nin + 1], din_val[ndin + 1];
    int mem = STEP_checkout(), s;
    for (int k = 0; k <= n; k++) {
        double *row = rows + (size_t)k * nrow, *y = row;
        const unsigned *vr = pre_vr;
        t = t0 + k * h;
        mon[4] = k;
        for (int f = 0; f < nf; f++) GET_ALL(f, n_pre, vr, y, k)
        /* the native blocks; inputs from FMU feedthrough outputs (u_late) are not read yet: the outputs
         * that depend on them are evaluated again at the order's entry nf (and only those FMUs that
         * read none of them come before it) */
        for (int j = 0; j < nu; j++) u[j] = u_late[j] ? 0.0 : row[u_src[j]];
        arg[0] = carry; arg[1] = &t; arg[2] = u; arg[3] = 0; arg[4] = 0; arg[5] = p;
        res[0] = carry_next; res[1] = row + npre + npost;
        STEP(arg, res, iw, w, mem);
        for (int oi = 0; oi < norder; oi++) {  /* in ``order``: an FMU's inputs after the FMUs whose */
            int f = order[oi];                   /* feedthrough outputs they read */
            if (f == nf) {  /* the native blocks again, with every input */
                for (int j = 0; j < nu; j++) u[j] = row[u_src[j]];
                STEP(arg, res, iw, w, mem);
                continue;
            }
            for (int j = in_off[f]; j < in_off[f + 1]; j++) in_val[j] = row[in_src[j]];
            for (int j = din_off[f]; j < din_off[f + 1]; j++) din_val[j] = row[din_src[j]];
            const unsigned *ivr = in_vr + in_off[f], *dvr = din_vr + din_off[f];
            const double *iv = in_val + in_off[f], *dv = din_val + din_off[f];
            double *dlast = din_last + din_off[f];
            /* a co-simulation FMU's inputs are set before its step unless the row reads its feedthrough
             * outputs (as in Python) */
            if (n_in[f] && (me[f] || FEEDS(f))) {
                MARK(f, 1);
                if ((s = SET(f, ivr, n_in[f], iv)) > 1) SET_FAIL(f, s, k);
            }
            int changed = 0;
            for (int j = 0; j < n_din[f]; j++) changed |= dv[j] != dlast[j];
            if (changed) {
                if (me_input_event(me[f], EV_INPUT, dvr, n_din[f], dv)) ME_FAIL(f, k);
                for (int j = 0; j < n_din[f]; j++) dlast[j] = dv[j];
                if (reread[f]) {
                    const unsigned *rvr = pre_vr + pre_off[f];
                    double *ry = row + pre_off[f];
                    GET_ALL(f, n_pre, rvr, ry, k)
                }
            }
            const unsigned *ovr = post_vr + post_off[f];
            y = row + npre + post_off[f];
            GET_ALL(f, n_post, ovr, y, k)
        }
        for (int j = 0; j < nrow; j++)
            if (!isfinite(row[j])) { STEP_release(mem); return k + 1; }
        mon[0] = k + 1;
        if (k == n || *term_fmu >= 0) { STEP_release(mem); return k + 1; }
        for (int f = 0; f < nf; f++) {
            if (n_in[f] && !me[f] && !FEEDS(f)) {
                MARK(f, 1);
                if ((s = SET(f, in_vr + in_off[f], n_in[f], in_val + in_off[f])) > 1) SET_FAIL(f, s, k + 1);
            }
            while (sched_cur[f] < sched_end[f] && sched_t[sched_cur[f]] <= t + 1e-9 * h) {
                int e = sched_cur[f]++;
                const unsigned *svr = sched_vr + sched_off[e];
                const double *sv = sched_v + sched_off[e];
                if (me[f]) {
                    if (me_input_event(me[f], EV_PARAMETER, svr, sched_n[e], sv)) ME_FAIL(f, k + 1);
                } else if ((MARK(f, 1), s = SET(f, svr, sched_n[e], sv)) > 1)
                    SET_FAIL(f, s, k + 1);
            }
            if (me[f]) {
                MARK(f, 9);  /* the model-exchange engine (not run in a supervised process) */
                if (!me[f]->terminated && me_advance(me[f], t, h)) ME_FAIL(f, k + 1);
                if (me[f]->terminated && *term_fmu < 0) { *term_fmu = f; *term_time = me[f]->t; }
            } else if (version[f] == 3) {
                int term = 0;
                double t_last = t;
                MARK(f, 2);
                if ((s = do_step3(step[f], comp[f], t, h, &term, &t_last)) > 1) FAIL(f, 2, s, k + 1);
                if (term && *term_fmu < 0) { *term_fmu = f; *term_time = t_last; }
            } else if ((MARK(f, 2), s = ((do_step_t)step[f])(comp[f], t, h, 1)) > 1) {
                *term_time = t;
                if ((s == 2 || s == 3) && *term_fmu < 0 && terminated(comp[f], bool_status[f], real_status[f], term_time))
                    *term_fmu = f;
                else
                    FAIL(f, 2, s, k + 1);
            }
        }
        for (int j = 0; j < nc; j++) carry[j] = carry_next[j];
    }
    STEP_release(mem);
    return n + 1;
}
"""


# per FMI version: the functions of the loop's fail codes 0 to 4 (get Real, set, doStep, get
# Integer, get Boolean); FMI 2's status functions read when doStep fails
_FUNCTIONS = {2: ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep", "fmi2GetInteger", "fmi2GetBoolean"),
              3: ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep", "fmi3GetInt32", "fmi3GetBoolean")}
_STATUS_FUNCTIONS = {2: ("fmi2GetBooleanStatus", "fmi2GetRealStatus"), 3: (None, None)}
_OUTPUT_TYPES = {"Real": 0, "Float64": 0, "Integer": 1, "Int32": 1, "Boolean": 2}  # get_typed's type codes
_GETTERS = {2: ("fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean"), 3: ("fmi3GetFloat64", "fmi3GetInt32", "fmi3GetBoolean")}


SUPERVISED = hasattr(os, "fork")  # isolated co-simulation FMUs run the loop in a forked, supervised child
_MAX_LOOP_EVENTS = 1_000_000  # model-exchange events recorded per FMU in one run (more are counted)


def _connected_inputs(system: Any, b: FMUBlock) -> list[str]:
    return [i for i in b.inputs if (b.name, i) in system.sources]


def _fed(system: Any, b: FMUBlock) -> set[str]:
    """Outputs of ``b`` with direct feedthrough from a connected input (read after the inputs are set)."""
    connected = set(_connected_inputs(system, b))
    return {o for o, deps in b.feedthrough.items() if deps & connected}


def _input_event_order(system: Any, b: FMUBlock) -> bool | None:
    """For a model-exchange FMU with connected discrete inputs: True when the Python master's first
    evaluation of ``b`` comes after every one of their sources (it reads all outputs after the
    input event, so the compiled loop reads them again after it), False when before all of them (or
    there are none), None when in between (the compiled loop does not mirror that)."""
    discrete = [i for i in _connected_inputs(system, b) if b.fmi_kind == "me" and i in b._discrete]
    if not discrete:
        return False
    call_of = {node: k for k, call in enumerate(system.calls) for node in call.nodes}
    first = min(k for k, call in enumerate(system.calls) if b.name in call.blocks)
    after = {call_of[system.sources[(b.name, i)]] < first for i in discrete}
    return after.pop() if len(after) == 1 else None


def fmu_loop_unsupported(system: Any) -> str | None:
    """Why :func:`run_fmu_loop` cannot run ``system`` (None when it can)."""
    if system.inputs:
        return "the system has external inputs"
    fmus = [b for b in system.blocks.values() if not b.is_native]
    if not fmus:
        return "the system has no FMU block (use the compiled native path)"
    for b in fmus:
        if not isinstance(b, FMUBlock):
            return f"block {b.name!r} is neither native nor an FMU block"
        if b.isolation == "process" and (b.fmi_kind == "me" or not SUPERVISED):
            return (f"FMU block {b.name!r} runs in its own process (isolation: process)"
                    + (" and is a model-exchange FMU" if SUPERVISED else ""))
        if b.fmi_kind == "me" and b.integrator != "rk4":
            return (f"model-exchange FMU block {b.name!r} integrates with {b.integrator!r} "
                    "(the compiled loop integrates with RK4)")
        used = {o for (blk, o) in system.sources.values() if blk == b.name}
        if any(o not in b.variables or b.variables[o].type not in _OUTPUT_TYPES for o in b.outputs):
            return f"FMU block {b.name!r} has outputs other than scalar Real (Float64), Integer (Int32) and Boolean ones"
        if any(i not in b.variables or b.variables[i].type not in ("Real", "Float64")
               for i in _connected_inputs(system, b)):
            return f"FMU block {b.name!r} has connected inputs other than scalar Real (Float64) ones"
        if any(b.variables[k].type not in ("Real", "Float64") or b.variables[k].shape
               for _, changes in b.schedule for k in changes):
            return f"FMU block {b.name!r} schedules parameters other than scalar Real (Float64) ones"
        order = _input_event_order(system, b)
        if order is None or (order and used):
            return (f"model-exchange FMU block {b.name!r}: its discrete inputs' sources and the outputs other "
                    "blocks read are evaluated around its input events in an order the compiled loop does not mirror")
    if _row_order(system, fmus, _native_part(system)) is None:
        return "the FMUs' direct-feedthrough outputs and inputs form an algebraic loop"
    return None


def _row_order(system: Any, fmus: list[FMUBlock], sub: Any) -> list[int] | None:
    """The order within a row of the FMUs (their index) and, as ``len(fmus)``, the native blocks'
    second evaluation (present when a native input reads an FMU's feedthrough output): each FMU after
    the FMUs whose feedthrough outputs it reads and, if it reads a native output depending on such an
    input, after that evaluation. ``sub``: :func:`_native_part` of ``system`` (its feedthrough says
    which native outputs depend on which native inputs). None when the constraints are circular (an
    algebraic loop)."""
    nf = len(fmus)
    index = {b.name: f for f, b in enumerate(fmus)}
    fed = {b.name: _fed(system, b) for b in fmus}
    late_inputs = {d for d, (src, out) in system.sources.items()
                   if system.blocks[d[0]].is_native and src in index and out in fed[src]}
    late = {f"{b}.{i}" for b, i in late_inputs}
    late_outputs = {tuple(o.split(".", 1)) for o, deps in sub.feedthrough.items() if deps & late}
    after: dict[int, set[int]] = {f: set() for f in range(nf + 1 if late_inputs else nf)}
    for (dst, _), (src, out) in system.sources.items():
        if src in index and out in fed[src]:
            if dst in index:
                after[index[dst]].add(index[src])
            elif late_inputs:
                after[nf].add(index[src])
        elif dst in index and (src, out) in late_outputs:
            after[index[dst]].add(nf)
    order: list[int] = []
    while len(order) < len(after):
        ready = [f for f in sorted(after) if f not in order and after[f] <= set(order)]
        if not ready:
            return None
        order.append(ready[0])
    return order


def _native_part(system: Any) -> Any:
    """The native blocks as a System whose inputs are the native inputs that FMU outputs feed."""
    from cosim.system import System

    native = [b for b in system.blocks.values() if b.is_native]
    fed = [f"{d[0]}.{d[1]}" for d, s in system.sources.items()
           if system.blocks[d[0]].is_native and not system.blocks[s[0]].is_native]
    inner = [(f"{s[0]}.{s[1]}", f"{d[0]}.{d[1]}") for d, s in system.sources.items()
             if system.blocks[d[0]].is_native and system.blocks[s[0]].is_native]
    return System(f"{system.name}_native", native, inner, inputs=fed)


class LoopCompileError(RuntimeError):
    """The C loop could not be compiled or loaded (no compiler, a failed build, no writable cache)."""


def _library(code: str, stem: str = "fmu_loop") -> ctypes.CDLL:
    from cosim.export.compiler import cached_library
    from cosim.export.description import ExportError

    try:
        return ctypes.CDLL(str(cached_library(code, stem, "fmu_loop")))
    except (ExportError, OSError) as err:
        raise LoopCompileError(f"the compiled FMU loop is unavailable: {err}") from err


def _ints(values: list[int], ctype: Any = c_int) -> Any:
    return (ctype * max(len(values), 1))(*values)


def run_fmu_loop(system: Any, settings: Any) -> Result | None:
    """Run ``system`` (Jacobi, fixed step) with the loop in C; see the module docstring. With isolated
    FMUs the loop runs in a supervised child (:mod:`cosim.blocks.fmu_loop_process`); None when it
    could not start there (the caller then runs the Python loop, each isolated FMU in its process)."""
    from cosim.fused import cosim_step

    why = fmu_loop_unsupported(system)
    if why:
        raise ValueError(f"system {system.name!r} cannot run in the compiled FMU loop: {why}")
    if settings.algorithm != "jacobi":
        raise ValueError(f"the compiled FMU loop runs the Jacobi algorithm, not {settings.algorithm!r}")
    fmus = [b for b in system.blocks.values() if not b.is_native]
    sub = _native_part(system)
    step = cosim_step(sub, settings.step, "jacobi")
    if step.sym.nw:
        raise ValueError(f"system {system.name!r}: the compiled FMU loop does not pre-draw noise samples")
    fun = step.function
    cg = ca.CodeGenerator("fmu_loop_step.c", {"with_header": False})
    cg.add(fun)
    code = cg.dump()  # the generated C as a string (no header comment), without a temporary folder
    nrow = fun.size1_out(1)
    code += ENGINE_SOURCE.read_text() + _DRIVER.replace("STEP", fun.name()).replace("NROW", str(nrow))
    driver = _library(code).fmu_loop
    driver.restype = c_int

    # row layout: [FMU outputs without feedthrough, FMU feedthrough outputs, native outputs, native
    # states]; each FMU's outputs grouped by type (Real, Integer, Boolean)
    def typed(b: FMUBlock, names: list[str]) -> list[list[str]]:
        return [[o for o in names if _OUTPUT_TYPES[b.variables[o].type] == ty] for ty in range(3)]

    fed_outputs = [_fed(system, b) for b in fmus]
    pre = [g for b, fed in zip(fmus, fed_outputs) for g in typed(b, [o for o in b.outputs if o not in fed])]
    post = [g for b, fed in zip(fmus, fed_outputs) for g in typed(b, [o for o in b.outputs if o in fed])]
    owner = [b for b in fmus for _ in range(3)]
    cols = ([f"{b.name}.{o}" for b, names in zip(owner, pre) for o in names]
            + [f"{b.name}.{o}" for b, names in zip(owner, post) for o in names]
            + list(sub.outputs) + list(step.sym.states))
    index = {c: i for i, c in enumerate(cols)}
    connected = [_connected_inputs(system, b) for b in fmus]
    in_names = [[i for i in names if b.fmi_kind == "cs" or i not in b._discrete] for b, names in zip(fmus, connected)]
    din_names = [[i for i in names if b.fmi_kind == "me" and i in b._discrete] for b, names in zip(fmus, connected)]

    def src(names: list[list[str]]) -> Any:
        return _ints([index[".".join(system.sources[(b.name, i)])] for b, g in zip(fmus, names) for i in g])

    u_from = [".".join(system.sources[tuple(e.split(".", 1))]) for e in sub.inputs]  # each native input's source
    u_src = [index[s] for s in u_from]
    posts = {f"{b.name}.{o}" for b, fed in zip(fmus, fed_outputs) for o in fed}
    u_late = [int(s in posts) for s in u_from]
    row_order = _row_order(system, fmus, sub)

    def vrs(groups: list[list[str]], blocks: list[FMUBlock] = fmus) -> tuple[Any, Any]:
        return (_ints([len(g) for g in groups]),
                _ints([b.variables[v].valueReference for b, g in zip(blocks, groups) for v in g], c_uint))

    n = settings.steps
    types = {f"{b.name}.{o}": b.variables[o].type for b in fmus for o in b.outputs}
    dbl = POINTER(c_double)

    def pointers(names: list[str | None], insts: list[Any]) -> Any:
        return (c_void_p * max(len(insts), 1))(*[ctypes.cast(getattr(i.fmu.dll, f), c_void_p).value if f else None
                                                 for f, i in zip(names, insts)])

    def loop(runs: list[Any], rows: np.ndarray, mon: np.ndarray) -> tuple:
        """The C loop over initialized ``runs`` into ``rows``: (rows done, failure text, FMUError, ended)."""
        engines = [r.me for r in runs if r.me is not None]
        if any(me.native is None for me in engines):
            raise LoopCompileError("the model-exchange engine (cosim/blocks/me_engine.c) could not be compiled")
        for me in engines:
            me.reserve_events(min(4 * n + 1024, _MAX_LOOP_EVENTS))
        carry = np.concatenate([step.sym.x0, step.sym.d0]).astype(float)
        fail = [c_int(-1), c_int(-1), c_int(0)]
        fail_time = c_double(0.0)
        versions = [r.instance.version for r in runs]
        insts = [r.instance for r in runs]
        getters = pointers([_GETTERS[i.version][ty] for i in insts for ty in range(3)], [i for i in insts for _ in range(3)])
        setters = pointers([_FUNCTIONS[i.version][1] for i in insts], insts)
        steppers = pointers([None if i.kind == "me" else _FUNCTIONS[i.version][2] for i in insts], insts)
        status = [pointers([_STATUS_FUNCTIONS[i.version][j] for i in insts], insts) for j in range(2)]
        states = [r.me.push() if r.me is not None else None for r in runs]
        me_ptrs = (POINTER(MEState) * len(runs))(*[ctypes.pointer(st) if st is not None else POINTER(MEState)()
                                                     for st in states])
        din_last = np.array([v for r, b, names in zip(runs, fmus, din_names) for v in _last_discrete(r, b, names)],
                            dtype=float)
        term_fmu, term_time = c_int(-1), c_double(0.0)
        done = driver(
            c_int(n), c_double(settings.start_time), c_double(settings.step), c_int(len(fmus)), _ints(versions),
            (c_void_p * len(runs))(*[i.c for i in insts]), getters, setters, steppers, *status, me_ptrs,
            _ints([int(bool(_input_event_order(system, b))) for b in fmus]), ctypes.byref(term_fmu), ctypes.byref(term_time),
            *vrs(pre, owner), *vrs(in_names), *vrs(din_names), src(din_names),
            din_last.ctypes.data_as(dbl) if din_last.size else (c_double * 1)(), *vrs(post, owner), src(in_names),
            c_int(len(u_src)), _ints(u_src), c_int(len(carry)),
            carry.ctypes.data_as(dbl), np.ascontiguousarray(step.sym.p0, dtype=float).ctypes.data_as(dbl),
            rows.ctypes.data_as(dbl), *[ctypes.byref(f) for f in fail], ctypes.byref(fail_time), *_schedules(fmus),
            c_int(len(row_order)), _ints(row_order), _ints(u_late), mon.ctypes.data_as(POINTER(c_int)))
        for r in runs:
            if r.me is not None:
                r.me.pull()
        failure, err = None, None
        if fail[0].value >= 0:
            inst = insts[fail[0].value]
            code = fail[1].value
            if code >= 10:
                err = FMUError(inst.block, ENGINE_FUNCTIONS[inst.version][code - 10], fail[2].value, fail_time.value,
                               inst.last_error)
            else:
                t_fail = fail_time.value if code == 1 else settings.start_time + (done - (1 if code == 2 else 0)) * settings.step
                err = FMUError(inst.block, _FUNCTIONS[inst.version][code], fail[2].value, t_fail, inst.last_error)
            failure = err.stop_text()
        ended = (fmus[term_fmu.value].name, term_time.value) if term_fmu.value >= 0 else None
        return done, failure, err, ended

    def execute(rows: np.ndarray, mon: np.ndarray, log: Any, started: Any = lambda: None) -> tuple:
        """Initialize the FMUs, call ``started()``, run the loop into ``rows`` (``mon``: its monitor, 8
        int32), terminate: (rows done, failure text, FMUError, (block, time) of an ended simulation, events)."""
        info = RunInfo(t0=settings.start_time, stop_time=settings.stop_time, step=settings.step,
                       tolerance=settings.rtol, log=log)
        runs: list[Any] = []
        try:
            for b in fmus:
                runs.append(b.initialize(info))
            started()
            out = loop(runs, rows, mon)
            return out + ({b.name: list(r.me.events) for b, r in zip(fmus, runs) if r.me is not None},)
        finally:
            for b, r in zip(fmus, runs):
                b.terminate(r)

    if any(b.isolation == "process" for b in fmus):  # the same loop in a supervised child process
        from cosim.blocks.fmu_loop_process import run_supervised

        supervised = run_supervised(execute, fmus, (n + 1, len(cols)), settings)
        if supervised is not None:
            done, failure, err, ended, events, messages, rows = supervised
            return _result(system, cols, rows[:done], settings, messages, failure, ended, types, events, err)
        return None  # it could not start there: the caller runs the Python loop with isolated FMUs
    messages: list[LogMessage] = []
    rows = np.empty((n + 1, len(cols)))
    done, failure, err, ended, events = execute(rows, np.zeros(8, np.int32), messages.append)
    return _result(system, cols, rows[:done], settings, messages, failure, ended, types, events, err)


def _schedules(fmus: list[FMUBlock]) -> list[Any]:
    """The driver's schedule arguments: per FMU the first and end entry, per entry its time, count
    and offset into the value references and values."""
    begin, end, times, counts, offsets, vrs, values = [], [], [], [], [], [], []
    for b in fmus:
        begin.append(len(times))
        for t, changes in b.schedule:
            times.append(t)
            counts.append(len(changes))
            offsets.append(len(vrs))
            vrs += [b.variables[k].valueReference for k in changes]
            values += [float(v) for v in changes.values()]
        end.append(len(times))
    return [_ints(begin), _ints(end), (c_double * max(len(times), 1))(*times), _ints(counts), _ints(offsets),
            _ints(vrs, c_uint), (c_double * max(len(values), 1))(*values)]


def _last_discrete(run: Any, block: FMUBlock, names: list[str]) -> list[float]:
    """The values the discrete inputs ``names`` were last set to (at initialization)."""
    last = dict(zip([n for g in run.discrete for n in g.names], run.last_discrete or ()))
    return [float(last[n]) for n in names]


def _result(system: Any, cols: list[str], rows: np.ndarray, settings: Any, messages: list[LogMessage],
            failure: str | None = None, ended: tuple[str, float] | None = None,
            types: dict[str, str] | None = None, events: dict[str, list] | None = None,
            error: FMUError | None = None) -> Result:
    """The Result in the master's column order, cut before the first non-finite or out-of-bound value;
    ``failure`` (an FMI call that failed after the last row) is the stop reason otherwise; ``ended``:
    ``(block, time)`` of an FMU that ended the simulation (its last row is at that time); ``error``: the
    FMUError behind ``failure`` (``Result.failure`` when it is the stop reason)."""
    order = list(system.outputs) + [c for c in dict.fromkeys(cols) if c not in system.outputs]
    frame = pd.DataFrame(rows, columns=cols)
    frame = frame.loc[:, ~frame.columns.duplicated()][order]  # a native state that is also an output: once
    times = settings.start_time + np.arange(len(frame)) * settings.step
    if ended is not None:
        times[-1] = ended[1]
        messages.append(ended_message(*ended))
    lower = np.array([(system.bounds.get(c, (None, None))[0] if settings.check_bounds else None) for c in order],
                     dtype=float)
    upper = np.array([(system.bounds.get(c, (None, None))[1] if settings.check_bounds else None) for c in order],
                     dtype=float)
    values = frame.to_numpy()
    bad = ~np.isfinite(values) | (values < np.nan_to_num(lower, nan=-np.inf)) | (values > np.nan_to_num(upper, nan=np.inf))
    stopped = None
    if bad.any():
        k = int(np.flatnonzero(bad.any(axis=1))[0])
        j = int(np.flatnonzero(bad[k])[0])
        block, var = order[j].rsplit(".", 1)
        value = values[k, j]
        why = "is not finite" if not np.isfinite(value) else "left its declared bounds"
        stopped = f"block {block!r}, variable {var!r} = {float(value):g} {why} at t={float(times[k]):.10g}"
        messages.append(LogMessage(float(times[k]), block, "error", stopped))
        frame, times = frame.iloc[:k], times[:k]
    elif failure is not None:
        stopped = failure
        messages.append(LogMessage(float(times[-1]) if len(times) else settings.start_time,
                                   failure.split("'")[1], "error", failure))
    for c, type_ in (types or {}).items():  # Integer and Boolean outputs were carried as doubles
        if type_ in ("Integer", "Int32"):
            frame[c] = frame[c].astype(np.int64)
        elif type_ == "Boolean":
            frame[c] = frame[c].astype(bool)
    frame.insert(0, "time", times)
    return Result(frame.reset_index(drop=True), messages, stopped, {"steps": max(len(frame) - 1, 0)}, events or {},
                  error if failure is not None and stopped == failure else None)


__all__ = ["LoopCompileError", "fmu_loop_unsupported", "run_fmu_loop"]
