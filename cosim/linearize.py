"""Linearization of a model or a composed system at an operating point.

    lin = linearize(loop, at={"robot.y": 0.0, "robot.v": 1.0})   # or at=5.0, trajectory=result
    lin.A, lin.state_labels, lin.methods                          # a control.StateSpace with names
    print(stability_report(lin, states=["robot.y", "robot.theta", "robot.v", "robot.omega"]))

Native parts are linearized with exact CasADi Jacobians (``methods`` says "casadi"
per block). ``inputs``/``outputs`` choose the analysis points: inputs and outputs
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

import difflib
from typing import Any, Mapping, Sequence

import casadi as ca
import control
import numpy as np
import pandas as pd

from cosim.model import Model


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

    @property
    def is_equilibrium(self) -> bool:
        """Whether the operating point is an equilibrium (xdot = 0 within 1e-9)."""
        return bool(np.all(np.abs(self.xdot) <= 1e-9))


def _labels(names: Sequence[str], what: str) -> list[str]:
    labels = [n.replace(".", "_") for n in names]
    if len(set(labels)) != len(labels):
        raise LinearizationError(f"{what} names {list(names)} collide once '.' is spelled '_' for python-control")
    return labels


def linearize(target: Any, at: Mapping[str, float] | float | None = None, *,
              trajectory: Any = None, inputs: Sequence[str] | None = None,
              outputs: Sequence[str] | None = None, params: Mapping[str, float] | None = None) -> Linearization:
    """Linearize ``target`` (a :class:`cosim.model.Model` or a native System) about an operating point.

    ``at``: values of states and inputs by name (others keep their start values), or a
    time along ``trajectory`` (a Result or a DataFrame with ``time`` and one column per
    state). ``inputs``/``outputs``: the analysis points (default: every input of a
    model / every external input of a system; every output). For a System an analysis
    input may be any block input ``"block.input"``: a perturbation added to the signal
    it receives (the loop stays closed). ``params`` overrides parameter values by name.
    """
    if isinstance(target, Model):
        model, methods, names = target, {target.name: "casadi"}, None
    elif hasattr(target, "blocks") and hasattr(target, "sources"):
        model, methods, names = _flatten_with_analysis_inputs(target, inputs)
    else:
        raise LinearizationError(f"linearize: expected a Model or a System, got {type(target).__name__}")
    point, time = _operating_point(model, at, trajectory)
    if names is not None:  # analysis inputs of a system: the perturbation inputs added for them
        inputs = list(names)
        if outputs is None:
            outputs = [n for n in target.outputs]
    lin = _linearize_model(model, point, inputs, outputs, params, methods, time)
    if names is None:
        return lin
    return Linearization(lin.A, lin.B, lin.C, lin.D, states=lin.state_labels, inputs=list(names.values()),
                         outputs=lin.output_names, name=target.name, methods=methods,
                         operating_point={k: v for k, v in point.items() if k in model.states or k in target.inputs},
                         xdot=lin.xdot,
                         time=time)


def _flatten_with_analysis_inputs(system: Any, inputs: Sequence[str] | None
                                  ) -> tuple[Model, dict[str, str], dict[str, str]]:
    """Flatten a native System; each analysis input ``block.input`` becomes an input of the
    flat model: a system input if it is one (or unconnected), else the second input of a
    Sum block inserted into its connection. Returns (model, methods, flat input -> analysis name)."""
    from cosim.blocks.signals import Sum
    from cosim.fused import flatten
    from cosim.system import System, parse_ref

    non_native = [n for n, b in system.blocks.items() if not b.is_native]
    if non_native:
        raise LinearizationError(f"system {system.name!r}: block(s) {', '.join(non_native)} are not native "
                                 "(no CasADi form); linearize() handles native systems only so far")
    methods = {n: "casadi" for n in system.blocks}
    wanted = list(system.inputs if inputs is None else inputs)
    blocks, connections, external = list(system.blocks.values()), list(system.connections), list(system.external)
    names: dict[str, str] = {}
    for text in wanted:
        b, i = parse_ref(text, "analysis input")
        if b not in system.blocks or i not in system.blocks[b].inputs:
            known = [f"{n}.{p}" for n, blk in system.blocks.items() for p in blk.inputs]
            raise _unknown("analysis input", text, known)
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


def operating_point(trajectory: Any, t: float) -> dict[str, float]:
    """Every column of a Result/DataFrame linearly interpolated at time ``t``."""
    frame = _frame(trajectory)
    times = frame["time"].to_numpy(dtype=float)
    if not times[0] <= t <= times[-1]:
        raise LinearizationError(f"time {t} is outside the trajectory ({times[0]} .. {times[-1]})")
    return {c: float(np.interp(t, times, frame[c].to_numpy(dtype=float)))
            for c in frame.columns if c != "time" and pd.api.types.is_numeric_dtype(frame[c])}


def _frame(trajectory: Any) -> pd.DataFrame:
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
    close = difflib.get_close_matches(name, list(known), n=3)
    hint = f"; did you mean {', '.join(map(repr, close))}?" if close else f"; known: {', '.join(known) or 'none'}"
    return LinearizationError(f"{what} {name!r} is not in the model{hint}")


def _operating_point(model: Model, at: Mapping[str, float] | float | None,
                     trajectory: Any) -> tuple[dict[str, float], float | None]:
    time = None
    if isinstance(at, (int, float)) and not isinstance(at, bool):
        if trajectory is None:
            raise LinearizationError(f"at={at}: a time needs trajectory= (a Result)")
        time = float(at)
        row = operating_point(trajectory, time)
        missing = [n for n in model.states if n not in row]
        if missing:
            raise LinearizationError(f"trajectory has no column for state(s) {missing} of {model.name!r}")
        values = {n: row[n] for n in (*model.states, *model.inputs) if n in row}
    else:
        if trajectory is not None:
            raise LinearizationError("trajectory= is used only with a time: at=<t>")
        values = dict(at or {})
    known = (*model.states, *model.inputs)
    for key in values:
        if key not in known:
            raise _unknown("operating-point variable", key, known)
    point = {n: float(values.get(n, model.variables[n].start)) for n in known}
    return point, time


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
    x = ca.SX.sym("x", len(model.states))
    u = ca.SX.sym("u", len(model.inputs))
    p = ca.SX.sym("p", len(model.params))
    xdot = model.f(x, u, p)
    y_all = model.h(x, u, p)
    y = ca.vertcat(*[y_all[model.outputs.index(n)] if n in model.outputs else x[model.states.index(n)]
                     for n in outs]) if outs else ca.SX(0, 1)
    u_sel = ca.vertcat(*[u[model.inputs.index(n)] for n in ins]) if ins else ca.SX(0, 1)
    jac = ca.Function("lin", [x, u, p], [ca.jacobian(xdot, x), ca.jacobian(xdot, u_sel), ca.jacobian(y, x),
                                         ca.jacobian(y, u_sel), xdot])
    x0 = [point[n] for n in model.states]
    u0 = [point[n] for n in model.inputs]
    A, B, C, D, f0 = (np.array(ca.DM(m)).reshape(m.shape) for m in jac(x0, u0, p0))
    bad = [n for n, row in zip(model.states, np.hstack([A, B])) if not np.all(np.isfinite(row))]
    if bad:
        raise LinearizationError(f"{model.name!r}: the Jacobian is not finite in the rows of state(s) {bad} at "
                                 f"{dict(point)} (a singular point of the field or the controller?)")
    return Linearization(A, B, C, D, states=model.states, inputs=ins, outputs=outs, name=model.name,
                         methods=methods, operating_point=point, xdot=f0, time=time)
