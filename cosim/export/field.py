"""The guidance field as a static :class:`~cosim.model.Model` (inputs x, y; outputs V, gx, gy).

    model = field_model(cosim.fields.load_field("centerline.yaml"), "centerline_field")
    export_fmi2_cs(model, "fmus/fmi2_cs/centerline_field.fmu")
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from cosim.export.description import ExportError
from cosim.model import Model, Variable

VARIABLES = (
    Variable("x", "input", 0.0, "m", "robot x position"),
    Variable("y", "input", 0.0, "m", "robot y position"),
    Variable("V", "output", 0.0, "", "harmonic potential V(x, y)"),
    Variable("gx", "output", 0.0, "m/s", "guidance -dV/dx (paper eq 13)"),
    Variable("gy", "output", 0.0, "m/s", "guidance -dV/dy (paper eq 13)"),
)


def field_model(field: Any, name: str = "field", description: str = "") -> Model:
    """A Field (anything with ``.function``) or a ``casadi.Function (x, y) -> (V, gx, gy)`` as a Model."""
    fun = field if isinstance(field, ca.Function) else getattr(field, "function", None)
    if not isinstance(fun, ca.Function) or fun.n_in() != 2 or fun.n_out() != 3:
        raise ExportError(f"field {name!r}: expected a Field or a casadi.Function (x, y) -> (V, gx, gy), "
                          f"got {type(field).__name__}")
    for sym in (ca.SX, ca.MX):  # SX when the field allows it (grid interpolants may need MX)
        try:
            q = sym.sym("q", 2)
            y = ca.vertcat(*fun(q[0], q[1]))
            break
        except RuntimeError:
            if sym is ca.MX:
                raise
    empty = sym(0, 1)
    f = ca.Function("f", [empty, q, empty], [sym(0, 1)], ["x", "u", "p"], ["xdot"])
    h = ca.Function("h", [empty, q, empty], [y], ["x", "u", "p"], ["y"])
    return Model.from_functions(name, description or f"guidance field {name}: (x, y) -> (V, gx, gy)",
                                VARIABLES, f, h, ("V", "gx", "gy"), ("eq 13",))
