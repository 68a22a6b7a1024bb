"""The symbolic path: a System of native blocks as CasADi functions.

* :func:`symbolic_system` composes the blocks' CasADi forms into one
  :class:`~cosim.blocks.base.SymbolicBlock` (algebraic loops by a CasADi rootfinder).
* :func:`fused_step` / :func:`cosim_step` give one step ``(carry, t, u, w, wn, p) -> (carry', row)``:
  the fused closed loop integrated by one RK4 step, or the master's Jacobi /
  Gauss-Seidel communication step (inputs held, each model's own RK4 substeps).
* :class:`Runner` runs such a step over many steps with ``mapaccum`` in chunks,
  optionally code-generated and compiled with the system C compiler (cached);
  :class:`BatchRunner` runs many such runs at once (``map`` over the runs, for sweeps).
* :func:`flatten` gives the whole closed loop as one :class:`cosim.model.Model`.
"""

from __future__ import annotations

import os
import tempfile
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import casadi as ca
import numpy as np

from cosim.blocks.base import SymbolicBlock
from cosim.errors import CompositionError
from cosim.fields.neighbours import SlotOverflow

Ref = tuple[str, str]

ARGS = ["t", "x", "u", "p", "w", "d"]


@dataclass(frozen=True)
class _Part:
    """One block's symbolic form and its slices in the system vectors."""

    name: str
    sym: SymbolicBlock
    x: slice
    p: slice
    w: slice
    d: slice
    y: slice


def _parts(system, step: float) -> list[_Part]:
    parts, off = [], {"x": 0, "p": 0, "w": 0, "d": 0, "y": 0}
    for name, blk in system.blocks.items():
        if not blk.is_native:
            raise CompositionError(f"block {name!r} ({blk.kind}) is not native; the fused path needs every block "
                                   "to have a CasADi form (use fused=False)")
        sym = blk.symbolic(step)
        sizes = {"x": len(sym.states), "p": len(sym.params), "w": sym.nw, "d": len(sym.d0), "y": len(blk.outputs)}
        sl = {k: slice(off[k], off[k] + n) for k, n in sizes.items()}
        for k, n in sizes.items():
            off[k] += n
        parts.append(_Part(name, sym, **sl))
    return parts


class _Graph:
    """Symbolic evaluation of a system's outputs and block inputs, given MX vectors."""

    def __init__(self, system, parts: list[_Part]) -> None:
        self.system, self.parts = system, parts
        self.by_name = {p.name: p for p in parts}
        self.ext = list(system.inputs)

    def inputs_of(self, name: str, outs: dict[Ref, ca.MX], u: ca.MX) -> ca.MX:
        vals = []
        for i, how, src, fallback in self.system._plans[name]:
            if how == "block":
                vals.append(outs.get(src, ca.MX(0.0)))
            elif how == "ext":
                vals.append(u[self.ext.index(src)])
            else:
                vals.append(ca.MX(float(fallback)))
        return ca.vertcat(*vals) if vals else ca.MX(0, 1)

    def _call(self, name: str, t, x, u, p, w, d, outs) -> dict[Ref, ca.MX]:
        b = self.by_name[name]
        y = b.sym.h(t, x[b.x], self.inputs_of(name, outs, u), p[b.p], w[b.w], d[b.d])
        return {(name, o): y[k] for k, o in enumerate(self.system.blocks[name].outputs)}

    def outputs(self, t, x, u, p, w, d, previous: dict[Ref, ca.MX] | None = None) -> dict[Ref, ca.MX]:
        outs = dict(previous or {})
        for call in self.system.calls:
            if call.loop:
                outs.update(self._loop(call, t, x, u, p, w, d, outs))
                continue
            y = self._call(call.blocks[0], t, x, u, p, w, d, outs)
            outs.update({n: y[n] for n in call.nodes})
        return outs

    def _loop(self, call, t, x, u, p, w, d, outs) -> dict[Ref, ca.MX]:
        """Solve an algebraic loop with a CasADi Newton rootfinder on the coupling outputs."""
        sys = self.system
        coupling = list(call.nodes)
        z = ca.MX.sym("z", len(coupling))
        rest = ca.vertcat(t, x, u, p, w, d)
        args = ca.MX.sym("a", rest.shape[0])
        ta, xa, ua, pa, wa, da = _split(args, [1, x.shape[0], u.shape[0], p.shape[0], w.shape[0], d.shape[0]])
        known = {n: v for n, v in outs.items() if n not in coupling}
        free = ca.vertcat(*known.values()) if known else ca.MX(0, 1)
        fa = ca.MX.sym("f", free.shape[0])
        fixed = {n: fa[k] for k, n in enumerate(known)}

        def phi(zz, tt, xx, uu, pp, ww, dd, base):
            trial = {**base, **{n: zz[k] for k, n in enumerate(coupling)}}
            new = {}
            for b in call.blocks:
                new.update(self._call(b, tt, xx, uu, pp, ww, dd, trial))
            return ca.vertcat(*[new[n] for n in coupling])

        residual = ca.Function("residual", [z, ca.vertcat(args, fa)], [z - phi(z, ta, xa, ua, pa, wa, da, fixed)])
        solver = ca.rootfinder(f"loop_{'_'.join(call.blocks)}", "newton", residual,
                               {"abstol": sys.loop_tolerance, "max_iter": sys.loop_max_iterations,
                                "error_on_fail": True})
        zs = solver(ca.DM.zeros(len(coupling)), ca.vertcat(rest, free))
        return {n: zs[k] for k, n in enumerate(coupling)}

    def derivatives(self, t, x, u, p, w, d) -> tuple[ca.MX, dict[str, ca.MX]]:
        outs = self.outputs(t, x, u, p, w, d)
        xdot = [b.sym.f(t, x[b.x], self.inputs_of(b.name, outs, u), p[b.p], w[b.w], d[b.d]) for b in self.parts]
        return _cat(xdot), outs

    def discrete_next(self, t, x, u, p, w, d, outs) -> ca.MX:
        return _cat([b.sym.g(t, x[b.x], self.inputs_of(b.name, outs, u), p[b.p], w[b.w], d[b.d])
                     for b in self.parts])

    def flat_outputs(self, outs) -> ca.MX:
        return _cat([outs[(b, o)] for b, blk in self.system.blocks.items() for o in blk.outputs])


def _cat(items) -> ca.MX:
    items = [i for i in items if i.shape[0] > 0]
    return ca.vertcat(*items) if items else ca.MX(0, 1)


def _split(v: ca.MX, sizes: list[int]) -> list[ca.MX]:
    out, k = [], 0
    for n in sizes:
        out.append(v[k:k + n] if n else ca.MX(0, 1))
        k += n
    return out


def _sym_vectors(parts: list[_Part], nu: int):
    n = {k: sum(getattr(p, k).stop - getattr(p, k).start for p in parts) for k in ("x", "p", "w", "d")}
    return (ca.MX.sym("t"), ca.MX.sym("x", n["x"]), ca.MX.sym("u", nu), ca.MX.sym("p", n["p"]),
            ca.MX.sym("w", n["w"]), ca.MX.sym("d", n["d"]))


def _expand(fun: ca.Function) -> ca.Function:
    """SX form for speed when every part allows it (a rootfinder does not)."""
    try:
        return fun.expand()
    except RuntimeError:
        return fun


def symbolic_system(system, step: float) -> SymbolicBlock:
    """The System as one SymbolicBlock (nesting): states/params/discrete named ``block.name``."""
    parts = _parts(system, step)
    g = _Graph(system, parts)
    t, x, u, p, w, d = _sym_vectors(parts, len(system.inputs))
    xdot, outs = g.derivatives(t, x, u, p, w, d)
    args = [t, x, u, p, w, d]
    draws = [(b.sym, b.sym.nw) for b in parts if b.sym.nw]

    def draw(t0: float, h: float, n: int) -> np.ndarray:
        return np.hstack([s.samples(t0, h, n) for s, _ in draws]) if draws else np.zeros((n, 0))

    return SymbolicBlock(
        f=_expand(ca.Function("f", args, [xdot], ARGS, ["xdot"])),
        h=_expand(ca.Function("h", args, [g.flat_outputs(outs)], ARGS, ["y"])),
        g=_expand(ca.Function("g", args, [g.discrete_next(t, x, u, p, w, d, outs)], ARGS, ["d_next"])),
        states=tuple(f"{b.name}.{s}" for b in parts for s in b.sym.states),
        x0=np.concatenate([b.sym.x0 for b in parts] or [np.zeros(0)]),
        params=tuple(f"{b.name}.{s}" for b in parts for s in b.sym.params),
        p0=np.concatenate([b.sym.p0 for b in parts] or [np.zeros(0)]),
        discrete=tuple(f"{b.name}.{s}" for b in parts for s in b.sym.discrete),
        d0=np.concatenate([b.sym.d0 for b in parts] or [np.zeros(0)]),
        nw=sum(n for _, n in draws), draw=draw,
        bounds={f"{b.name}.{k}": v for b in parts for k, v in b.sym.bounds.items()})


def _rk4(f: Callable, t, x, h, n: int):
    """n classical RK4 steps of xdot = f(t, x) over h."""
    dt = h / n
    for i in range(n):
        ti = t + i * dt
        k1 = f(ti, x)
        k2 = f(ti + dt / 2, x + dt / 2 * k1)
        k3 = f(ti + dt / 2, x + dt / 2 * k2)
        k4 = f(ti + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@dataclass(frozen=True)
class StepFunction:
    """``step(carry, t, u, w, wn, p) -> (carry_next, row)``; carry = [x; d], row = [outputs(t); x(t)]."""

    function: ca.Function
    sym: SymbolicBlock
    nx: int
    h: float


def _step_symbols(system, sym: SymbolicBlock) -> tuple[ca.MX, ...]:
    """Arguments of a compiled step: carry (states then discrete states), t, u, w, wn, p."""
    nx, nd, nw = len(sym.x0), len(sym.d0), sym.nw
    return (ca.MX.sym("c", nx + nd), ca.MX.sym("t"), ca.MX.sym("u", len(system.inputs)), ca.MX.sym("w", nw),
            ca.MX.sym("wn", nw), ca.MX.sym("p", len(sym.p0)))


def fused_step(system, h: float, substeps: int = 1) -> StepFunction:
    """The whole closed loop as one ODE, ``substeps`` RK4 steps per communication step h; samples
    (noise) and discrete states are held over the step, discrete states updated at its start."""
    sym = symbolic_system(system, h)
    nx, (carry, t, u, w, wn, p) = len(sym.x0), _step_symbols(system, sym)
    x, d = carry[:nx], carry[nx:]
    y = sym.h(t, x, u, p, w, d)
    x_next = _rk4(lambda tt, xx: sym.f(tt, xx, u, p, w, d), t, x, h, substeps)
    d_next = sym.g(t, x, u, p, w, d)
    fun = ca.Function("fused_step", [carry, t, u, w, wn, p], [ca.vertcat(x_next, d_next), ca.vertcat(y, x)],
                      ["carry", "t", "u", "w", "wn", "p"], ["carry_next", "row"])
    return StepFunction(_expand(fun), sym, nx, h)


def cosim_step(system, h: float, algorithm: str) -> StepFunction:
    """The master's communication step (Jacobi or Gauss-Seidel) for an all-native system, compiled:
    each block's inputs are held over the step and each model integrates with its own RK4 substeps,
    exactly as :meth:`cosim.system.System.step` does block by block."""
    parts = _parts(system, h)
    gr = _Graph(system, parts)
    sym = symbolic_system(system, h)
    nx, (carry, t, u, w, wn, p) = len(sym.x0), _step_symbols(system, sym)
    x, d = carry[:nx], carry[nx:]
    outs = gr.outputs(t, x, u, p, w, d)
    y = gr.flat_outputs(outs)
    new_x, new_d = {}, {}

    def advance(b: _Part, ub):
        xb, pb, wb, db = x[b.x], p[b.p], w[b.w], d[b.d]
        blk = system.blocks[b.name]
        n = blk.substeps_for(h) if hasattr(blk, "substeps_for") else 1
        if hasattr(blk, "calls"):  # a nested System steps with its own algorithm
            inner = cosim_step(blk, h, blk.algorithm).function
            c_next, _ = inner(ca.vertcat(xb, db), t, ub, wb, wn[b.w], pb)
            new_x[b.name], new_d[b.name] = c_next[:xb.shape[0]], c_next[xb.shape[0]:]
            return
        new_x[b.name] = _rk4(lambda tt, xx: b.sym.f(tt, xx, ub, pb, wb, db), t, xb, h, n) if xb.shape[0] else xb
        new_d[b.name] = b.sym.g(t, xb, ub, pb, wb, db)

    if algorithm == "jacobi":
        for b in parts:
            advance(b, gr.inputs_of(b.name, outs, u))
    elif algorithm == "gauss_seidel":
        latest = dict(outs)
        for name in system.order:
            b = gr.by_name[name]
            advance(b, gr.inputs_of(name, latest, u))
            yb = b.sym.h(t + h, new_x[name], gr.inputs_of(name, latest, u), p[b.p], wn[b.w], new_d[name])
            latest.update({(name, o): yb[k] for k, o in enumerate(system.blocks[name].outputs)})
    else:
        raise ValueError(f"unknown algorithm {algorithm!r}; use 'jacobi' or 'gauss_seidel'")
    x_next = _cat([new_x[b.name] for b in parts])
    d_next = _cat([new_d[b.name] for b in parts])
    fun = ca.Function(f"cosim_{algorithm}", [carry, t, u, w, wn, p], [ca.vertcat(x_next, d_next), ca.vertcat(y, x)],
                      ["carry", "t", "u", "w", "wn", "p"], ["carry_next", "row"])
    return StepFunction(_expand(fun), sym, nx, h)


def compile_function(fun: ca.Function) -> ca.Function:
    """Code-generate ``fun`` to C, compile it to a shared library with ``$CC`` (cached by a hash of
    the generated source, see :func:`cosim.export.compiler.cached_library`) and load it back as an
    external casadi.Function."""
    from cosim.export.compiler import cached_library

    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator("fused.c", {"with_header": False})
        cg.add(fun)
        code = Path(cg.generate(tmp + os.sep)).read_text()
    return ca.external(fun.name(), str(cached_library(code, fun.name(), "fused")))


class Runner:
    """Runs a StepFunction over many steps by ``mapaccum`` chunks of ``chunk`` steps, through
    CasADi's zero-copy buffer interface (numpy arrays in and out, no per-step Python)."""

    def __init__(self, step: StepFunction, chunk: int = 5000, compile: bool = False) -> None:
        self.step, self.chunk = step, int(chunk)
        acc = step.function.mapaccum("run", self.chunk)
        self.function = compile_function(acc) if compile else acc

    def run(self, carry0: np.ndarray, t0: float, n: int, u: np.ndarray, p: np.ndarray, w: np.ndarray,
            on_chunk: Callable[[np.ndarray, np.ndarray], bool] | None = None,
            schedule=None) -> tuple[np.ndarray, np.ndarray]:
        """Rows (n, nrow) at t0 + k h for k < n and the final carry; ``w`` has n + 1 rows of samples.
        ``on_chunk(times, rows)`` may return False to stop early (divergence). ``schedule`` (a
        :class:`cosim.fields.neighbours.NeighbourSchedule`) sets the conflict blocks' slots before
        each chunk and computes a chunk again when its lists did not hold."""
        h, m, f = self.step.h, self.chunk, self.step.function
        buf, trigger = self.function.buffer()
        nw = w.shape[1]
        uu = np.ascontiguousarray(np.tile(np.asarray(u, dtype=float), (m, 1)))
        pp = np.ascontiguousarray(np.tile(np.asarray(p, dtype=float), (m, 1)))
        carry = np.ascontiguousarray(carry0, dtype=float)
        cs = np.zeros((m, f.size1_out(0)))
        rows = np.zeros((n, f.size1_out(1)))
        out = np.zeros((m, f.size1_out(1)))
        k = 0
        while k < n:
            idx = np.minimum(np.arange(k, k + m), n)
            times = np.ascontiguousarray(t0 + idx * h)
            wk = np.ascontiguousarray(w[np.minimum(idx, len(w) - 1)]) if nw else np.zeros((m, 0))
            wn = np.ascontiguousarray(w[np.minimum(idx + 1, len(w) - 1)]) if nw else np.zeros((m, 0))
            for i, arg in enumerate((carry, times, uu, wk, wn, pp)):
                buf.set_arg(i, memoryview(arg))
            buf.set_res(0, memoryview(cs))
            buf.set_res(1, memoryview(out))
            take = min(m, n - k)
            if schedule is None:
                trigger()
            else:
                try:
                    self._scheduled(schedule, trigger, pp, p, carry, float(times[0]), out[:take], cs[take - 1])
                except SlotOverflow as exc:  # the run stops here: the rows so far go with the message
                    exc.rows = rows[:k]
                    raise
            rows[k:k + take] = out[:take]
            carry = cs[take - 1].copy()  # not a view: the next call writes cs (and a retried chunk reads carry again)
            if on_chunk is not None and not on_chunk(times[:take], rows[k:k + take]):
                return rows[:k + take], carry
            k += take
        return rows, carry


    def _scheduled(self, schedule, trigger, pp: np.ndarray, p: np.ndarray, carry: np.ndarray, t: float,
                   out: np.ndarray, end: np.ndarray) -> None:
        """One chunk with the conflict blocks' slots set at its start, again while its lists did not hold."""
        nx = self.step.nx
        for _ in range(8):
            pp[:] = schedule.parameters(p, carry[:nx], t)
            trigger()
            if schedule.accept(np.vstack([out[:, -nx:], end[:nx]])):
                return
        raise RuntimeError(f"the neighbour lists did not hold at t={t:g} after 8 tries")


class BatchRunner:
    """Many runs of one StepFunction in one call: the ``chunk``-step ``mapaccum`` mapped over
    ``size`` runs (CasADi ``map``, serial), each run with its own initial carry, parameters and
    samples; time and external inputs are shared. ``compile=True`` runs it as compiled C."""

    def __init__(self, step: StepFunction, size: int, chunk: int = 1000, compile: bool = False) -> None:
        self.step, self.size, self.chunk = step, int(size), int(chunk)
        f = step.function
        acc = f.mapaccum("run", self.chunk)
        c = ca.MX.sym("c", f.size1_in(0))
        t = ca.MX.sym("t", 1, self.chunk)
        u = ca.MX.sym("u", f.size1_in(2))
        w, wn = ca.MX.sym("w", f.size1_in(3), self.chunk), ca.MX.sym("wn", f.size1_in(3), self.chunk)
        p = ca.MX.sym("p", f.size1_in(5))
        one = ca.Function("one_run", [c, t, u, w, wn, p],
                          acc(c, t, ca.repmat(u, 1, self.chunk), w, wn, ca.repmat(p, 1, self.chunk)))
        batch = one.map("batch", "serial", self.size, [1, 2], [])
        self.function = compile_function(batch) if compile else batch

    def run(self, carry0: np.ndarray, t0: float, n: int, u: np.ndarray, p: np.ndarray,
            w: np.ndarray, columns: list[int] | None = None, out: np.ndarray | None = None) -> np.ndarray:
        """Rows (runs, n, nrow) at t0 + k h for k < n, as :meth:`Runner.run` gives each run;
        ``carry0`` (runs, nc), ``p`` (runs, np), ``w`` (runs, >= n + 1, nw) samples; at most
        ``size`` runs (fewer are padded by repeating the last). ``columns``: only these row
        columns, written into ``out`` (runs, n, len(columns)) when given."""
        runs, (h, m, b, f) = len(carry0), (self.step.h, self.chunk, self.size, self.step.function)
        if not 1 <= runs <= b:
            raise ValueError(f"a batch of {runs} runs; this runner takes 1 to {b}")
        pad = np.r_[np.arange(runs), np.full(b - runs, runs - 1)]
        buf, trigger = self.function.buffer()
        carry = np.ascontiguousarray(np.asarray(carry0, dtype=float)[pad])
        pp = np.ascontiguousarray(np.asarray(p, dtype=float)[pad])
        ww = np.asarray(w, dtype=float)[pad]
        uu = np.ascontiguousarray(np.asarray(u, dtype=float))
        nw = ww.shape[2]
        cs = np.zeros((b, m, f.size1_out(0)))
        res = np.zeros((b, m, f.size1_out(1)))
        cols = slice(None) if columns is None else np.asarray(columns)
        rows = out if out is not None else np.empty((runs, n, f.size1_out(1) if columns is None else len(columns)))
        k = 0
        while k < n:
            idx = np.minimum(np.arange(k, k + m), n)
            times = np.ascontiguousarray(t0 + idx * h)
            wk = np.ascontiguousarray(ww[:, np.minimum(idx, ww.shape[1] - 1)]) if nw else np.zeros((b, m, 0))
            wn = np.ascontiguousarray(ww[:, np.minimum(idx + 1, ww.shape[1] - 1)]) if nw else np.zeros((b, m, 0))
            for i, arg in enumerate((carry, times, uu, wk, wn, pp)):
                buf.set_arg(i, memoryview(arg))
            buf.set_res(0, memoryview(cs))
            buf.set_res(1, memoryview(res))
            trigger()
            take = min(m, n - k)
            rows[:, k:k + take] = res[:runs, :take][:, :, cols]
            carry = np.ascontiguousarray(cs[:, take - 1])
            k += take
        return rows


_RUNNERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # system -> {key: Runner}


def runner_for(system, kind: str, h: float, chunk: int, compile: bool, option: int | str) -> Runner:
    """A cached Runner for ``system`` (systems are immutable, so built functions stay valid)."""
    cache = _RUNNERS.setdefault(system, {})
    key = (kind, h, chunk, compile, option)
    if key not in cache:
        step = fused_step(system, h, option) if kind == "fused" else cosim_step(system, h, option)
        cache[key] = Runner(step, chunk, compile)
    return cache[key]


def batch_runner_for(system, h: float, substeps: int, size: int, chunk: int, compile: bool) -> BatchRunner:
    """A cached BatchRunner of the fused step of ``system`` (see :func:`runner_for`)."""
    cache = _RUNNERS.setdefault(system, {})
    key = ("batch", h, substeps, size, chunk, compile)
    if key not in cache:
        cache[key] = BatchRunner(fused_step(system, h, substeps), size, chunk, compile)
    return cache[key]


def flatten(system, name: str | None = None):
    """The whole closed loop as one :class:`cosim.model.Model`: states are every block's states,
    inputs the system's inputs, parameters every block's parameters, all named ``block.variable``;
    outputs every block output. Blocks with time tables, noise or delays have no such form."""
    from cosim.model import Model, Variable

    sym = symbolic_system(system, 1.0)
    blockers = [b for b, blk in system.blocks.items() if _time_or_samples(blk.symbolic(1.0))]
    if blockers:
        raise CompositionError(f"system {system.name!r}: block(s) {', '.join(blockers)} depend on time, noise or "
                               "a delay; flatten() needs an autonomous closed loop")
    x, u, p = ca.MX.sym("x", len(sym.x0)), ca.MX.sym("u", len(system.inputs)), ca.MX.sym("p", len(sym.p0))
    z, t = ca.MX(0, 1), ca.MX(0.0)
    f = _expand(ca.Function("f", [x, u, p], [sym.f(t, x, u, p, z, z)], ["x", "u", "p"], ["xdot"]))
    h = _expand(ca.Function("h", [x, u, p], [sym.h(t, x, u, p, z, z)], ["x", "u", "p"], ["y"]))
    variables, equations = [], []
    for b, blk in system.blocks.items():
        model = getattr(blk, "model", None)
        equations += [e for e in getattr(model, "equations", ()) if e not in equations]
    for i, s in enumerate(sym.states):
        meta = _meta(system, s)
        lo, hi = sym.bounds.get(s, (None, None))
        variables.append(Variable(s, "state", float(sym.x0[i]), meta.get("unit", ""), meta.get("description", ""), lo, hi))
    for n, port in system.inputs.items():
        variables.append(Variable(n, "input", float(port.default or 0.0), port.unit, port.description, port.min, port.max))
    for i, s in enumerate(sym.params):
        meta = _meta(system, s)
        variables.append(Variable(s, "parameter", float(sym.p0[i]), meta.get("unit", ""), meta.get("description", "")))
    outputs = list(system.outputs)
    for n in outputs:
        if n not in sym.states:
            port = system.outputs[n]
            variables.append(Variable(n, "output", 0.0, port.unit, port.description, port.min, port.max))
    return Model.from_functions(name or system.name, f"closed loop of {', '.join(system.blocks)}", variables,
                                f, h, outputs, equations)


def _time_or_samples(sym: SymbolicBlock) -> bool:
    return bool(sym.nw or len(sym.d0) or sym.h.jac_sparsity(0, 0).nnz() or sym.f.jac_sparsity(0, 0).nnz())


def _meta(system, dotted: str) -> dict[str, str]:
    """Unit and description of a nested 'block.var' from the innermost model, when known."""
    block, var = dotted.split(".", 1)
    blk = system.blocks[block]
    if hasattr(blk, "blocks"):
        return _meta(blk, var)
    model = getattr(blk, "model", None)
    if model is not None and var in model.variables:
        v = model.variables[var]
        return {"unit": v.unit, "description": v.description}
    return {}
