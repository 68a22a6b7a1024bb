"""The guidance field as a block: inputs the robot position (x, y), outputs the potential V
and the guidance (gx, gy) = -grad V (paper eq 13: the reference velocity).

    field = FieldBlock("field", cosim.fields.load_field("studies/paper/centerline.yaml"))

Accepts a Field (anything with a ``function`` attribute) or directly a
``casadi.Function`` ``(x, y) -> (V, gx, gy)``.
"""

from __future__ import annotations

from typing import Any, Mapping

import casadi as ca
import numpy as np

from cosim.blocks.base import Block, Port, RunInfo, SymbolicBlock
from cosim.blocks.fast_call import FastCall


class FieldBlock(Block):
    """Wraps a field function ``(x, y) -> (V, gx, gy)``; stateless, every output feeds through."""

    kind = "field"

    def __init__(self, name: str, field: Any) -> None:
        fun = field if isinstance(field, ca.Function) else getattr(field, "function", None)
        if not isinstance(fun, ca.Function) or fun.n_in() != 2 or fun.n_out() != 3:
            raise ValueError(f"block {name!r}: expected a Field or a casadi.Function (x, y) -> (V, gx, gy), "
                             f"got {type(field).__name__}")
        self.field, self.function = field, fun
        super().__init__(name, [Port("x", unit="m"), Port("y", unit="m")],
                         [Port("V", description="potential"),
                          Port("gx", unit="m/s", description="-dV/dx (eq 13)"),
                          Port("gy", unit="m/s", description="-dV/dy (eq 13)")])
        try:  # SX when the field allows it (grid interpolants may need MX)
            q = ca.SX.sym("q", 2)
            out = fun(q[0], q[1])
        except RuntimeError:
            q = ca.MX.sym("q", 2)
            out = fun(q[0], q[1])
        self._vector = ca.Function("field", [q], [ca.vertcat(*out)])
        self._fast = FastCall(self._vector)

    def initialize(self, info: RunInfo) -> tuple:
        return ()

    def outputs_at(self, t: float, state: Any, inputs: Mapping[str, Any]) -> dict[str, float]:
        out = self._fast((float(inputs["x"]), float(inputs["y"])))[0]
        return {"V": float(out[0]), "gx": float(out[1]), "gy": float(out[2])}

    @property
    def is_native(self) -> bool:
        return True

    def to_casadi(self) -> SymbolicBlock:
        sym = ca.SX if self._vector.is_a("SXFunction") else ca.MX
        t, x, u, p, w, d = sym.sym("t"), sym(0, 1), sym.sym("u", 2), sym(0, 1), sym(0, 1), sym(0, 1)
        args, names = [t, x, u, p, w, d], ["t", "x", "u", "p", "w", "d"]
        return SymbolicBlock(
            f=ca.Function("f", args, [sym(0, 1)], names, ["xdot"]),
            h=ca.Function("h", args, [self._vector(u)], names, ["y"]),
            g=ca.Function("g", args, [d], names, ["d_next"]),
            states=(), x0=np.zeros(0), params=(), p0=np.zeros(0))


class MovingTargetFieldBlock(Block):
    """A grid Dirichlet HPF whose target is an input: inputs x, y and the target xt, yt; outputs V, gx, gy.
    Re-solved (:class:`cosim.fields.moving.MovingTargetField`) when the target enters a new cell; runs in
    the block-by-block master (its field changes during the run, so it has no fixed symbolic form)."""

    kind = "field"

    def __init__(self, name: str, field: Any) -> None:
        from cosim.fields.moving import MovingTargetField

        self.field = field
        self.moving = MovingTargetField(field, wrap=self._caller)
        super().__init__(name, [Port("x", unit="m"), Port("y", unit="m"),
                                Port("xt", unit="m", description="target x"),
                                Port("yt", unit="m", description="target y")],
                         [Port("V", description="potential"),
                          Port("gx", unit="m/s", description="-dV/dx (eq 13)"),
                          Port("gy", unit="m/s", description="-dV/dy (eq 13)")])

    @staticmethod
    def _caller(fun: ca.Function) -> FastCall:
        q = ca.MX.sym("q", 4)
        return FastCall(ca.Function("field", [q], [ca.vertcat(*fun(q[0], q[1], q[2], q[3]))]))

    def initialize(self, info: RunInfo) -> tuple:
        return ()

    def outputs_at(self, t: float, state: Any, inputs: Mapping[str, Any]) -> dict[str, float]:
        xt, yt = float(inputs["xt"]), float(inputs["yt"])
        out = self.moving.function_for(xt, yt)((float(inputs["x"]), float(inputs["y"]), xt, yt))[0]
        return {"V": float(out[0]), "gx": float(out[1]), "gy": float(out[2])}
