"""Linearization of a model or a composed system at an operating point.

    lin = linearize(loop, at={"robot.y": 0.0, "robot.v": 1.0})   # or at=5.0, trajectory=result
    lin.A, lin.state_labels, lin.methods                          # a control.StateSpace with names
    print(stability_report(lin, states=["robot.y", "robot.theta", "robot.v", "robot.omega"]))

A native system is flattened into one CasADi model (``cosim.fused.flatten``) and
linearized with exact Jacobians. A system with FMU or other non-native blocks is
linearized block by block and interconnected: CasADi Jacobians for native blocks,
the FMU's directional derivatives where it provides them, central finite
differences for stateless blocks otherwise; ``lin.methods`` says which, per block.
``inputs``/``outputs`` choose the analysis points: inputs and outputs
(or states) of the linearized model; for a System, any block input may be an
analysis input (a perturbation added to the signal it receives) and any block
output or state an analysis output.

Brockett's condition: no smooth static feedback asymptotically stabilizes a
nonholonomic robot at a point, so linearizing a closed loop about a point target
is degenerate (the linearization cannot be Hurwitz, and eq 15 is not even smooth
where grad V = 0). Linearizing about a motion along the field, e.g. the
centerline of paper 7.2 (y = 0, theta = 0, v constant), is meaningful: the loop
is then time-invariant in x, so x is a zero-eigenvalue state that no other state
depends on, and the stability report judges the remaining states.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Mapping, Sequence, TypeVar

import casadi as ca
import control
import numpy as np
import pandas as pd
from scipy.linalg import block_diag

from cosim.near_miss import suggest
from cosim.blocks.base import RunInfo
from cosim.model import Model

T = TypeVar("T")


class LinearizationError(ValueError):
    """A linearization request is inconsistent (names the variable and what was expected)."""


class Linearization(control.StateSpace):
    """A ``control.StateSpace`` with named states/inputs/outputs and how it was obtained.

    python-control forbids '.' in input and output names, so their labels spell
    ``robot.T_R`` as ``robot_T_R``; ``input_names``/``output_names`` keep the dotted
    names (state labels keep them too). Extra attributes: ``methods`` (block or model
    name -> "casadi", "fmu directional derivatives" or "finite differences"),
    ``operating_point`` (every state and input value used, by name), ``xdot`` (the
    state derivative there: zero at an equilibrium, nonzero along a motion), ``time``
    (the time along a trajectory, or None).
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, *,
                 states: Sequence[str], inputs: Sequence[str], outputs: Sequence[str], name: str,
                 methods: Mapping[str, str], operating_point: Mapping[str, float], xdot: np.ndarray,
                 time: float | None = None) -> None:
        super().__init__(A, B, C, D, states=list(states), inputs=_labels(inputs, "input"),
                         outputs=_labels(outputs, "output"), name=name.replace(".", "_"))
        self.input_names, self.output_names = tuple(inputs), tuple(outputs)
        self.methods = dict(methods)
        self.operating_point = dict(operating_point)
        self.xdot = np.asarray(xdot, dtype=float).ravel()
        self.time = time

    def report(self, states: Sequence[str] | str | None = None, tolerance: float = 1e-9) -> Any:
        """The :func:`cosim.stability.stability_report` of this linearization."""
        from cosim.stability import stability_report

        return stability_report(self, states=states, tolerance=tolerance)

    @property
    def is_equilibrium(self) -> bool:
        """Whether the operating point is an equilibrium (xdot = 0 within 1e-9)."""
        return bool(np.all(np.abs(self.xdot) <= 1e-9))


def symbolic(build: Callable[[Any], T]) -> T:
    """``build(ca.SX)``, or ``build(ca.MX)`` when the expressions need MX (a grid field's B-spline
    interpolant cannot be called on SX symbols)."""
    try:
        return build(ca.SX)
    except RuntimeError:
        return build(ca.MX)


def _labels(names: Sequence[str], what: str) -> list[str]:
    labels = [n.replace(".", "_") for n in names]
    if len(set(labels)) != len(labels):
        raise LinearizationError(f"{what} names {list(names)} collide once '.' is spelled '_' for python-control")
    return labels


def linearize(target: Any, at: Mapping[str, float] | float | None = None, *,
              trajectory: Any = None, inputs: Sequence[str] | None = None,
              outputs: Sequence[str] | None = None, params: Mapping[str, float] | None = None,
              assemble: str = "auto") -> Linearization:
    """Linearize ``target`` (a :class:`cosim.model.Model`, a System, or a study file: its base
    variant's System) about an operating point.

    ``at``: values of states and inputs by name (others keep their start values), or a
    time along ``trajectory`` (a Result or a DataFrame with ``time`` and one column per
    state). ``inputs``/``outputs``: the analysis points (default: every input of a
    model / every external input of a system; every output). For a System an analysis
    input may be any block input ``"block.input"``: a perturbation added to the signal
    it receives (the loop stays closed). ``params`` overrides parameter values by name.
    ``assemble``: for a System, ``"flat"`` (one CasADi model via ``cosim.fused.flatten``,
    native blocks only), ``"blocks"`` (each block's Jacobians interconnected: FMU
    directional derivatives or finite differences for non-native blocks), ``"auto"``
    (flat when every block is native).
    """
    if isinstance(target, (str, os.PathLike)):
        target = study_system(target)
    if isinstance(target, Model):
        starts = {n: target.variables[n].start for n in (*target.states, *target.inputs)}
        point, time = _operating_point(target.name, starts, target.states, at, trajectory)
        return _linearize_model(target, point, inputs, outputs, params, {target.name: "casadi"}, time)
    if not (hasattr(target, "blocks") and hasattr(target, "sources")):
        raise LinearizationError(f"linearize: expected a Model or a System, got {type(target).__name__}")
    if assemble not in ("auto", "flat", "blocks"):
        raise LinearizationError(f"assemble={assemble!r}: expected 'auto', 'flat' or 'blocks'")
    if assemble == "blocks" or (assemble == "auto" and not all(b.is_native for b in target.blocks.values())):
        return _linearize_blocks(target, at, trajectory, inputs, outputs, params)
    model, methods, names = _flatten_with_analysis_inputs(target, inputs)
    starts = {n: model.variables[n].start for n in (*model.states, *model.inputs)}
    point, time = _operating_point(target.name, starts, model.states, at, trajectory)
    outputs = list(target.outputs) if outputs is None else outputs
    lin = _linearize_model(model, point, list(names), outputs, params, methods, time)
    return Linearization(lin.A, lin.B, lin.C, lin.D, states=lin.state_labels, inputs=list(names.values()),
                         outputs=lin.output_names, name=target.name, methods=methods,
                         operating_point={k: v for k, v in point.items() if k in model.states or k in target.inputs},
                         xdot=lin.xdot, time=time)


def study_system(path: str | os.PathLike, variant: str = "base") -> Any:
    """The System of a study file's ``variant`` (fields solved, signals inserted, eq 58 relative
    saturation limits from the unsaturated reference run, as ``cosim run`` does)."""
    from cosim.study.build import build_fields, build_system, effective_config
    from cosim.study.run import with_relative_limits
    from cosim.study.schema import load_study

    loaded = load_study(path)
    effective_config(loaded, variant)  # an unknown variant is a StudyError with the file and line
    fields = build_fields(loaded, variant)
    built = build_system(loaded, variant, fields)
    if built.relative:
        built, _ = with_relative_limits(loaded, variant, fields, built)
    return built.system


def _flatten_with_analysis_inputs(system: Any, inputs: Sequence[str] | None
                                  ) -> tuple[Model, dict[str, str], dict[str, str]]:
    """Flatten a native System; each analysis input ``block.input`` becomes an input of the
    flat model: a system input if it is one (or unconnected), else the second input of a
    Sum block inserted into its connection. Returns (model, methods, flat input -> analysis name)."""
    from cosim.blocks.signals import Sum
    from cosim.fused import flatten
    from cosim.system import System

    non_native = [n for n, b in system.blocks.items() if not b.is_native]
    if non_native:
        raise LinearizationError(f"system {system.name!r}: block(s) {', '.join(non_native)} are not native "
                                 "(no CasADi form); use assemble='blocks' (or 'auto')")
    methods = {n: "casadi" for n in system.blocks}
    wanted = list(system.inputs if inputs is None else inputs)
    blocks, connections, external = list(system.blocks.values()), list(system.connections), list(system.external)
    names: dict[str, str] = {}
    for text in wanted:
        b, i = _input_ref(system, text)
        src = system.sources.get((b, i))
        if src is None:
            if text not in external:
                external.append(text)
            names[text] = text
            continue
        ap = f"ap_{b}_{i}"
        blocks.append(Sum(ap, "++"))
        connections = [c for c in connections if tuple(c) != (".".join(src), text)]
        connections += [(".".join(src), f"{ap}.u1"), (f"{ap}.y", text)]
        external.append(f"{ap}.u2")
        names[f"{ap}.u2"] = text
    if external != list(system.external):
        system = System(system.name, blocks, connections, inputs=external)
    return flatten(system), methods, names


def _input_ref(system: Any, text: str) -> tuple[str, str]:
    from cosim.system import parse_ref

    b, i = parse_ref(text, "analysis input")
    if b not in system.blocks or i not in system.blocks[b].inputs:
        known = [f"{n}.{p}" for n, blk in system.blocks.items() for p in blk.inputs]
        raise _unknown("analysis input", text, known)
    return b, i


# -- block by block: each block's Jacobians, then the linear interconnection ---------------------

FD_STEP = 1e-6  # relative central-difference step for blocks without derivatives


class _Part:
    """One block at the operating point: names, values, and its (A, B, C, D)."""

    def __init__(self, system: Any, name: str, params: Mapping[str, float]) -> None:
        self.name, self.block = name, system.blocks[name]
        self.fresh: Any = None
        blk = self.block
        self.inputs, self.outputs = list(blk.inputs), list(blk.outputs)
        own = {k.split(".", 1)[1]: v for k, v in params.items() if k.split(".", 1)[0] == name}
        if blk.is_native:
            self.sym = blk.to_casadi()
            if self.sym.nw or len(self.sym.d0) or self.sym.h.jac_sparsity(0, 0).nnz() or self.sym.f.jac_sparsity(0, 0).nnz():
                raise LinearizationError(f"block {name!r} depends on time, noise or a delay: no time-invariant "
                                         "linearization")
            self.states = list(self.sym.states)
            self.x0 = np.asarray(self.sym.x0, dtype=float)
            self.p = np.asarray(self.sym.p0, dtype=float).copy()
            for k, v in own.items():
                if k not in self.sym.params:
                    raise _unknown(f"parameter of block {name!r}", k, self.sym.params)
                self.p[list(self.sym.params).index(k)] = float(v)
            self.method = "casadi"
        elif getattr(blk, "archive", None) is None:  # any other block: stateless, by finite differences
            self.fresh = blk
            self.states, self.x0, self.method = [], np.zeros(0), "finite differences"
        else:
            md = blk.archive.model_description
            self.states = [d.variable.derivative.name for d in md.derivatives]
            if not self.states and blk.fmi_kind == "cs":
                hidden = [n for n, v in blk.variables.items() if v.causality in ("local", "output")
                          and v.variability == "continuous" and v.initial in ("exact", "approx")]
                if hidden:
                    raise LinearizationError(
                        f"FMU block {name!r} ({blk.fmu_name}): a co-simulation FMU exposes no state derivatives "
                        f"(its continuous variables {hidden} have start values: states it does not expose); "
                        f"use its model-exchange FMU (cosim export {md.modelName} --fmi 3 --kind me)")
            self.derivatives = [d.variable.name for d in md.derivatives]
            start = {k: v for k, v in blk.values.items() if blk.variables[k].causality != "parameter"}
            self.x0 = np.array([float(start.get(n, blk.variables[n].start or 0.0)) for n in self.states])
            self._params = {**{k: v for k, v in blk.values.items() if blk.variables[k].causality == "parameter"}, **own}
            self._start = start
            if self.states and not blk.provides_directional_derivatives:
                raise LinearizationError(f"FMU block {name!r} ({blk.fmu_name}) has continuous states "
                                         f"{self.states} but gives no directional derivatives: its state "
                                         "equations cannot be linearized")
            self.method = "fmu directional derivatives" if blk.provides_directional_derivatives else "finite differences"

    def at(self, x: np.ndarray, t: float) -> None:
        """Set the block's operating state (re-instantiating an FMU with those start values)."""
        self.x, self.t = np.asarray(x, dtype=float), t
        if self.fresh is self.block:
            self.run = self.block.initialize(RunInfo(t0=t, stop_time=t + 1.0))
            names = self.block.continuous_state_names(self.run)
            if names:
                raise LinearizationError(f"block {self.name!r} ({self.block.kind}) has continuous states {list(names)} "
                                         "and is neither native nor an FMU: its state equations cannot be linearized")
        elif not self.block.is_native:
            blk = self.block
            start = {**self._start, **dict(zip(self.states, self.x.tolist()))}
            fresh = type(blk)(blk.name, blk.archive, params=self._params, start=start, kind=blk.fmi_kind)
            self.fresh, self.run = fresh, fresh.initialize(RunInfo(t0=t, stop_time=t + 1.0))

    def close(self) -> None:
        """Release an FMU instance made for the operating point."""
        if self.fresh is not None and getattr(self, "run", None) is not None:
            self.fresh.terminate(self.run)

    def outputs_at(self, u: Mapping[str, float]) -> dict[str, float]:
        if self.block.is_native:
            y = self.sym.h(self.t, self.x, [u[n] for n in self.inputs], self.p, [], self.sym.d0)
            return dict(zip(self.outputs, np.asarray(y, dtype=float).ravel().tolist()))
        return {n: float(v) for n, v in self.fresh.outputs_at(self.t, self.run, u).items() if n in self.outputs}

    def xdot(self, u: Mapping[str, float]) -> np.ndarray:
        """State derivative at the operating point (an FMU's derivative variables, after jacobians())."""
        if not self.states:
            return np.zeros(0)
        if self.block.is_native:
            f = self.sym.f(self.t, self.x, [u[n] for n in self.inputs], self.p, [], self.sym.d0)
            return np.asarray(f, dtype=float).ravel()
        inst = self.run.instance
        vr, buf = inst.buffers("Real", [self.fresh.variables[d].valueReference for d in self.derivatives])
        inst.get("Real", vr, buf)
        return np.array(buf[:], dtype=float)

    def jacobians(self, u: Mapping[str, float]) -> tuple[np.ndarray, ...]:
        nx, nu, ny = len(self.states), len(self.inputs), len(self.outputs)
        uv = np.array([u[n] for n in self.inputs], dtype=float)
        if self.block.is_native:
            s = self.sym

            def build(sym: Any) -> ca.Function:
                t, x, uu = sym.sym("t"), sym.sym("x", nx), sym.sym("u", nu)
                f = s.f(t, x, uu, self.p, sym(0, 1), s.d0)
                h = s.h(t, x, uu, self.p, sym(0, 1), s.d0)
                return ca.Function("J", [t, x, uu], [ca.jacobian(f, x), ca.jacobian(f, uu), ca.jacobian(h, x),
                                                     ca.jacobian(h, uu)])

            J = symbolic(build)
            return tuple(np.array(ca.DM(m)).reshape(m.shape) for m in J(self.t, self.x, uv))
        if self.method == "fmu directional derivatives":
            of, wrt = self.derivatives + self.outputs, self.states + self.inputs
            jac = self.fresh.jacobian(self.run, of=of, wrt=wrt, inputs=dict(u))
            return jac[:nx, :nx], jac[:nx, nx:], jac[nx:, :nx], jac[nx:, nx:]
        D = np.zeros((ny, nu))  # a stateless block without derivatives: central differences of its outputs
        for j, n in enumerate(self.inputs):
            h = FD_STEP * (1.0 + abs(uv[j]))
            up = self.outputs_at({**u, n: uv[j] + h})
            dn = self.outputs_at({**u, n: uv[j] - h})
            D[:, j] = [(up[o] - dn[o]) / (2 * h) for o in self.outputs]
        return np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((ny, 0)), D


def _evaluate(system: Any, parts: Mapping[str, "_Part"], point: Mapping[str, float], t: float
              ) -> tuple[dict[str, tuple[np.ndarray, ...]], np.ndarray]:
    """Each block's Jacobians and state derivative at the operating point (outputs in schedule order)."""
    for n, p in parts.items():
        p.at(np.array([point[f"{n}.{s}"] for s in p.states]), t)
    outs: dict[str, dict[str, float]] = {}

    def inputs_of(b: str) -> dict[str, float]:  # inputs not known yet do not feed the outputs asked for
        u = {}
        for i, port in system.blocks[b].inputs.items():
            src = system.sources.get((b, i))
            fallback = point.get(f"{b}.{i}", port.default if port.default is not None else 0.0)
            u[i] = outs.get(src[0], {}).get(src[1], fallback) if src is not None else fallback
        return u

    for call in system.calls:  # evaluation order of the direct-feedthrough graph
        b = call.blocks[0]
        y = parts[b].outputs_at(inputs_of(b))
        outs[b] = {**outs.get(b, {}), **{o: y[o] for _, o in call.nodes}}
    values = {b: inputs_of(b) for b in system.blocks}
    mats = {n: p.jacobians(values[n]) for n, p in parts.items()}
    return mats, np.concatenate([p.xdot(values[n]) for n, p in parts.items()])


def _linearize_blocks(system: Any, at: Mapping[str, float] | float | None, trajectory: Any,
                      inputs: Sequence[str] | None, outputs: Sequence[str] | None,
                      params: Mapping[str, float] | None) -> Linearization:
    """Each block's Jacobians at the operating point, interconnected: u = K y + E w, y = C x + D u
    gives y = (I - D K)^-1 (C x + D E w) and xdot = A x + B (K y + E w)."""
    if system.loops:
        raise LinearizationError(f"system {system.name!r}: {'; '.join(system.describe_loops())}: "
                                 "assemble='blocks' does not solve algebraic loops")
    params = dict(params or {})
    parts = {n: _Part(system, n, params) for n in system.blocks}
    states = [f"{n}.{s}" for n, p in parts.items() for s in p.states]
    starts = {f"{n}.{s}": float(v) for n, p in parts.items() for s, v in zip(p.states, p.x0)}
    starts.update({e: float(system.inputs[e].default or 0.0) for e in system.external})
    point, time = _operating_point(system.name, starts, states, at, trajectory)
    t = 0.0 if time is None else time
    try:
        mats, xdot = _evaluate(system, parts, point, t)
    finally:
        for p in parts.values():
            p.close()
    A, B, C, D = (block_diag(*[mats[n][k] for n in parts]) for k in range(4))
    yref = [(n, o) for n in parts for o in parts[n].outputs]
    uref = [(n, i) for n in parts for i in parts[n].inputs]
    K = np.zeros((len(uref), len(yref)))
    for r, (b, i) in enumerate(uref):
        src = system.sources.get((b, i))
        if src is not None:
            K[r, yref.index(src)] = 1.0
    wanted = list(system.inputs if inputs is None else inputs)
    E = np.zeros((len(uref), len(wanted)))
    for c, text in enumerate(wanted):
        E[uref.index(_input_ref(system, text)), c] = 1.0
    L = np.linalg.solve(np.eye(len(yref)) - D @ K, np.hstack([C, D @ E]))
    Ly, Lw = L[:, :len(states)], L[:, len(states):]
    A_cl, B_cl = A + B @ K @ Ly, B @ E + B @ K @ Lw
    names_y = [f"{b}.{o}" for b, o in yref]
    outs_wanted = list(system.outputs) if outputs is None else list(outputs)
    rows_C, rows_D = [], []
    for text in outs_wanted:
        if text in names_y:
            rows_C.append(Ly[names_y.index(text)])
            rows_D.append(Lw[names_y.index(text)])
        elif text in states:
            rows_C.append(np.eye(len(states))[states.index(text)])
            rows_D.append(np.zeros(len(wanted)))
        else:
            raise _unknown("analysis output", text, names_y + states)
    return Linearization(A_cl, B_cl, np.array(rows_C).reshape(len(outs_wanted), len(states)),
                         np.array(rows_D).reshape(len(outs_wanted), len(wanted)), states=states, inputs=wanted,
                         outputs=outs_wanted, name=system.name, methods={n: p.method for n, p in parts.items()},
                         operating_point=point, xdot=xdot, time=time)


def operating_point(trajectory: Any, t: float) -> dict[str, float]:
    """Every column of a Result/DataFrame linearly interpolated at time ``t``."""
    frame = trajectory_frame(trajectory)
    times = frame["time"].to_numpy(dtype=float)
    if not times[0] <= t <= times[-1]:
        raise LinearizationError(f"time {t} is outside the trajectory ({times[0]} .. {times[-1]})")
    return {c: float(np.interp(t, times, frame[c].to_numpy(dtype=float)))
            for c in frame.columns if c != "time" and pd.api.types.is_numeric_dtype(frame[c])}


def trajectory_frame(trajectory: Any) -> pd.DataFrame:
    """The DataFrame of a Result (its ``frame``) or the DataFrame itself, checked for a ``time`` column."""
    if isinstance(trajectory, pd.DataFrame):
        frame = trajectory
    else:
        frame = next((getattr(trajectory, a) for a in ("frame", "data", "df")
                      if isinstance(getattr(trajectory, a, None), pd.DataFrame)), None)
        if frame is None:
            raise LinearizationError(f"trajectory: expected a Result or a pandas DataFrame, got {type(trajectory).__name__}")
    if "time" not in frame.columns or len(frame) == 0:
        raise LinearizationError("trajectory: expected a non-empty table with a 'time' column")
    return frame


def _unknown(what: str, name: str, known: Sequence[str]) -> LinearizationError:
    return LinearizationError(f"{what} {name!r} is not in the model{suggest(name, known)}")


def _operating_point(name: str, starts: Mapping[str, float], states: Sequence[str],
                     at: Mapping[str, float] | float | None, trajectory: Any) -> tuple[dict[str, float], float | None]:
    """Values of every variable in ``starts`` (states, then inputs) at ``at``; ``states`` must be in a trajectory."""
    time = None
    if isinstance(at, (int, float)) and not isinstance(at, bool):
        if trajectory is None:
            raise LinearizationError(f"at={at}: a time needs trajectory= (a Result)")
        time = float(at)
        row = operating_point(trajectory, time)
        missing = [n for n in states if n not in row]
        if missing:
            raise LinearizationError(f"trajectory has no column for state(s) {missing} of {name!r}")
        values = {n: row[n] for n in starts if n in row}
    else:
        if trajectory is not None:
            raise LinearizationError("trajectory= is used only with a time: at=<t>")
        values = dict(at or {})
    for key in values:
        if key not in starts:
            raise _unknown("operating-point variable", key, list(starts))
    return {n: float(values.get(n, v)) for n, v in starts.items()}, time


def _linearize_model(model: Model, point: Mapping[str, float], inputs: Sequence[str] | None,
                     outputs: Sequence[str] | None, params: Mapping[str, float] | None,
                     methods: Mapping[str, str], time: float | None) -> Linearization:
    ins = list(model.inputs if inputs is None else inputs)
    outs = list(model.outputs if outputs is None else outputs)
    for n in ins:
        if n not in model.inputs:
            raise _unknown("analysis input", n, model.inputs)
    for n in outs:
        if n not in model.outputs and n not in model.states:
            raise _unknown("analysis output", n, (*model.outputs, *model.states))
    try:
        p0 = model.param_vector(params)
    except ValueError as err:
        raise LinearizationError(str(err)) from None

    def build(sym: Any) -> ca.Function:
        x = sym.sym("x", len(model.states))
        u = sym.sym("u", len(model.inputs))
        p = sym.sym("p", len(model.params))
        xdot = model.f(x, u, p)
        y_all = model.h(x, u, p)
        y = ca.vertcat(*[y_all[model.outputs.index(n)] if n in model.outputs else x[model.states.index(n)]
                         for n in outs]) if outs else sym(0, 1)
        if sym is ca.MX:  # analysis inputs as MX symbols of their own (MX cannot differentiate by a slice)
            u_sel = [sym.sym(n) for n in ins]
            subs = ca.vertcat(*[u_sel[ins.index(n)] if n in ins else u[k] for k, n in enumerate(model.inputs)])
            (xdot, y) = ca.substitute([xdot, y], [u], [subs]) if len(model.inputs) else (xdot, y)
            args = [x, u, p, *u_sel]
            u_sel = ca.vertcat(*u_sel) if ins else sym(0, 1)
        else:
            u_sel = ca.vertcat(*[u[model.inputs.index(n)] for n in ins]) if ins else sym(0, 1)
            args = [x, u, p]
        return ca.Function("lin", args, [ca.jacobian(xdot, x), ca.jacobian(xdot, u_sel), ca.jacobian(y, x),
                                         ca.jacobian(y, u_sel), xdot])
    jac = symbolic(build)
    x0 = [point[n] for n in model.states]
    u0 = [point[n] for n in model.inputs]
    extra = [point[n] for n in ins] if jac.n_in() > 3 else []
    A, B, C, D, f0 = (np.array(ca.DM(m)).reshape(m.shape) for m in jac(x0, u0, p0, *extra))
    bad = [n for n, row in zip(model.states, np.hstack([A, B])) if not np.all(np.isfinite(row))]
    if bad:
        raise LinearizationError(f"{model.name!r}: the Jacobian is not finite in the rows of state(s) {bad} at "
                                 f"{dict(point)} (a singular point of the field or the controller?)")
    return Linearization(A, B, C, D, states=model.states, inputs=ins, outputs=outs, name=model.name,
                         methods=methods, operating_point=point, xdot=f0, time=time)
