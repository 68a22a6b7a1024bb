"""A System's whole closed loop as one Model for export, with its noise as a sample table.

``cosim.fused.flatten`` gives autonomous loops. A loop with noise blocks is
flattened here with each noise sample as an extra input (``noise.w0``, ...) and
the pre-drawn samples (the same ``draw`` the native fused run uses) returned
as :class:`Samples`; the FMI 2 CS wrapper holds row ``floor((t - t0) / period)``
of that table over each step, exactly like the native master. Loops with
delays, time tables or other discrete states have no such form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from cosim.errors import CompositionError
from cosim.export.description import Experiment, ExportError
from cosim.model import Model, Variable


@dataclass(frozen=True, eq=False)
class Samples:
    """Pre-drawn samples driving the last ``len(names)`` inputs of a model: row k holds over
    ``[start_time + k period, start_time + (k + 1) period)`` (the last row beyond)."""

    names: tuple[str, ...]
    table: np.ndarray  # (rows, len(names))
    period: float
    start_time: float

    def __post_init__(self) -> None:
        if self.table.ndim != 2 or self.table.shape[1] != len(self.names) or not len(self.table):
            raise ExportError(f"samples: table of shape {self.table.shape} does not match {len(self.names)} channels")


def loop_model(system, name: str, experiment: Experiment) -> tuple[Model, Samples | None]:
    """``(model, samples)`` for ``system``: ``samples`` is None for an autonomous loop."""
    from cosim.fused import flatten, symbolic_system

    try:
        return flatten(system, name), None
    except CompositionError:
        sym = symbolic_system(system, experiment.step_size)
        if not sym.nw:
            raise
    if len(sym.d0) or sym.f.jac_sparsity(0, 0).nnz() or sym.h.jac_sparsity(0, 0).nnz():
        raise CompositionError(f"system {system.name!r}: delays, time tables or discrete states cannot be "
                               "exported as one FMU (only noise, as a sample table)")
    channels = tuple(f"{b}.w{i}" for b, blk in system.blocks.items() for i in range(blk.to_casadi().nw))
    if len(channels) != sym.nw:
        raise ExportError(f"system {system.name!r}: cannot name the {sym.nw} noise channels (nested noise)")
    nu = len(system.inputs)
    x, u, p = ca.MX.sym("x", len(sym.x0)), ca.MX.sym("u", nu + sym.nw), ca.MX.sym("p", len(sym.p0))
    t, d = ca.MX(experiment.start_time), ca.MX(0, 1)
    args = (t, x, u[:nu], p, u[nu:], d)
    f = _expand(ca.Function("f", [x, u, p], [sym.f(*args)], ["x", "u", "p"], ["xdot"]))
    h = _expand(ca.Function("h", [x, u, p], [sym.h(*args)], ["x", "u", "p"], ["y"]))
    rows = math.ceil((experiment.stop_time - experiment.start_time) / experiment.step_size - 1e-9) + 1
    table = np.asarray(sym.samples(experiment.start_time, experiment.step_size, rows), dtype=float)
    model = Model.from_functions(name, f"closed loop of {', '.join(system.blocks)} (noise as a sample table)",
                                 _variables(system, sym, channels), f, h, tuple(system.outputs),
                                 _equations(system))
    return model, Samples(channels, table, experiment.step_size, experiment.start_time)


def _expand(fun: ca.Function) -> ca.Function:
    try:
        return fun.expand()
    except RuntimeError:  # e.g. grid-field interpolants stay MX
        return fun


def _meta(system, dotted: str) -> dict:
    block, var = dotted.split(".", 1)
    v = getattr(getattr(system.blocks[block], "model", None), "variables", {}).get(var)
    return {"unit": v.unit, "description": v.description} if v else {}


def _variables(system, sym, channels: tuple[str, ...]) -> list[Variable]:
    out = [Variable(s, "state", float(x0), **_meta(system, s), min=sym.bounds.get(s, (None, None))[0],
                    max=sym.bounds.get(s, (None, None))[1]) for s, x0 in zip(sym.states, sym.x0)]
    out += [Variable(n, "input", float(port.default or 0.0), port.unit, port.description, port.min, port.max)
            for n, port in system.inputs.items()]
    out += [Variable(c, "input", 0.0, "", "noise sample (driven by the FMU's sample table)") for c in channels]
    out += [Variable(s, "parameter", float(v), **_meta(system, s)) for s, v in zip(sym.params, sym.p0)]
    out += [Variable(n, "output", 0.0, port.unit, port.description, port.min, port.max)
            for n, port in system.outputs.items() if n not in sym.states]
    return out


def _equations(system) -> list[str]:
    eqs: list[str] = []
    for blk in system.blocks.values():
        eqs += [e for e in getattr(getattr(blk, "model", None), "equations", ()) if e not in eqs]
    return eqs
