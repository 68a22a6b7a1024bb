"""Modelica-style model declarations on CasADi.

A model declares named variables (parameters, inputs, states, outputs) with a
start value, unit and description, and its equations as CasADi expressions:

    b = ModelBuilder("integrator", "x' = k u", equations=("-",))
    k = b.parameter("k", 2.0, unit="1/s", description="gain")
    u = b.input("u", 0.0)
    x = b.state("x", 0.0, unit="m", output=True)
    b.der("x", k * u)
    model = b.build()
    model.f(model.x0, [1.0], model.p0)   # -> DM(2)

From one declaration you get ``model.f`` = ``(x, u, p) -> xdot`` and
``model.h`` = ``(x, u, p) -> y`` as ``casadi.Function`` (SX, differentiable),
the metadata (``model.variables``), and ``model.dae``, an equivalent
``casadi.DaeBuilder`` for FMU export. Static maps (controllers) have no states.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Literal, Mapping, Sequence

import casadi as ca
import numpy as np

from cosim.near_miss import suggest

Causality = Literal["parameter", "input", "state", "output"]


class ModelError(ValueError):
    """A model declaration is inconsistent (names the model and the variable)."""


@dataclass(frozen=True)
class Variable:
    """One declared variable of a model."""

    name: str
    causality: Causality
    start: float
    unit: str = ""
    description: str = ""
    min: float | None = None
    max: float | None = None
    choices: tuple[tuple[str, float], ...] = ()  # named values a parameter may be given by, e.g. ("omni", 0.0)


@dataclass(frozen=True, eq=False)
class Model:
    """An immutable model declaration: variables, equations, and their CasADi functions.

    ``states``, ``inputs``, ``params`` and ``outputs`` fix the vector order of
    ``f(x, u, p) -> xdot`` and ``h(x, u, p) -> y``. A state that is also an
    output keeps causality ``"state"`` and is listed in ``outputs``.
    """

    name: str
    description: str
    equations: tuple[str, ...]
    variables: Mapping[str, Variable]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    params: tuple[str, ...]
    outputs: tuple[str, ...]
    f: ca.Function
    h: ca.Function
    notes: tuple[str, ...] = field(default=())

    @property
    def x0(self) -> np.ndarray:
        return np.array([self.variables[n].start for n in self.states], dtype=float)

    @property
    def u0(self) -> np.ndarray:
        return np.array([self.variables[n].start for n in self.inputs], dtype=float)

    @property
    def p0(self) -> np.ndarray:
        return np.array([self.variables[n].start for n in self.params], dtype=float)

    @property
    def is_static(self) -> bool:
        return not self.states

    @cached_property
    def feedthrough(self) -> np.ndarray:
        """Boolean (ny, nu): output i depends structurally on input j (works for SX and MX models)."""
        dense = np.zeros((len(self.outputs), len(self.inputs)), dtype=bool)
        if self.inputs and self.outputs:
            for i, j in zip(*self.h.jac_sparsity(0, 1).get_triplet()):
                dense[i, j] = True
        return dense

    def index(self, name: str) -> tuple[str, int]:
        """Return (vector, position) of a variable, e.g. ("u", 1)."""
        for kind, names in (("x", self.states), ("u", self.inputs), ("p", self.params), ("y", self.outputs)):
            if name in names:
                return kind, names.index(name)
        raise ModelError(_unknown(self.name, name, self.variables))

    def param_vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Parameter vector from the declared starts overridden by ``values`` (by name)."""
        return _vector(self, self.params, values, "parameter")

    def state_vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Initial state vector from declared starts overridden by ``values`` (by name)."""
        return _vector(self, self.states, values, "state")

    @cached_property
    def dae(self) -> ca.DaeBuilder:
        """An equivalent ``casadi.DaeBuilder`` (MX), with units, starts and descriptions."""
        dae = ca.DaeBuilder(self.name)
        sym: dict[str, ca.MX] = {}
        for n in self.params:
            sym[n] = dae.add(n, "parameter", "tunable", {})
        for n in self.inputs:
            sym[n] = dae.add(n, "input", {})
        for n in self.states:
            sym[n] = dae.add(n, "output" if n in self.outputs else "local", "continuous", {"initial": "exact"})
        x = ca.vertcat(*[sym[n] for n in self.states]) if self.states else ca.MX(0, 1)
        u = ca.vertcat(*[sym[n] for n in self.inputs]) if self.inputs else ca.MX(0, 1)
        p = ca.vertcat(*[sym[n] for n in self.params]) if self.params else ca.MX(0, 1)
        xdot = self.f(x, u, p)
        for i, n in enumerate(self.states):
            dae.eq(dae.der(sym[n]), xdot[i])
        y = self.h(x, u, p)
        for i, n in enumerate(self.outputs):
            if n in self.states:
                continue
            sym[n] = dae.add(n, "output", {})
            dae.eq(sym[n], y[i])
        for n, var in self.variables.items():
            if var.unit:
                dae.set_unit(n, var.unit)
            if var.description:
                dae.set_description(n, var.description)
            if var.causality != "output":
                dae.set_start(n, float(var.start))
            if var.min is not None:
                dae.set_min(n, float(var.min))
            if var.max is not None:
                dae.set_max(n, float(var.max))
        return dae

    @classmethod
    def from_functions(cls, name: str, description: str, variables: Sequence[Variable],
                       f: ca.Function, h: ca.Function, outputs: Sequence[str],
                       equations: Sequence[str] = ()) -> "Model":
        """A model from ready CasADi functions ``f(x, u, p)``, ``h(x, u, p)`` (e.g. a flattened
        system); state/input/parameter order is the order of ``variables``."""
        table = {v.name: v for v in variables}
        order = {c: tuple(v.name for v in variables if v.causality == c) for c in ("state", "input", "parameter")}
        sizes = (len(order["state"]), len(order["input"]), len(order["parameter"]))
        for fun in (f, h):
            got = tuple(fun.size1_in(i) for i in range(3))
            if fun.n_in() != 3 or got != sizes:
                raise ModelError(f"model {name!r}: {fun.name()} takes {got}, declaration needs (x, u, p) = {sizes}")
        if h.size1_out(0) != len(outputs):
            raise ModelError(f"model {name!r}: h returns {h.size1_out(0)} values for {len(outputs)} outputs")
        return cls(name, description, tuple(equations), table, order["state"], order["input"],
                   order["parameter"], tuple(outputs), f, h)

    def __repr__(self) -> str:
        return (f"Model({self.name!r}, states={list(self.states)}, inputs={list(self.inputs)}, "
                f"params={list(self.params)}, outputs={list(self.outputs)})")


def _unknown(model: str, name: str, known: Mapping[str, object] | Sequence[str], what: str = "variable") -> str:
    return f"model {model!r} has no {what} {name!r}{suggest(name, known)}"


def _vector(model: Model, names: Sequence[str], values: Mapping[str, float | str] | None, what: str) -> np.ndarray:
    vec = np.array([model.variables[n].start for n in names], dtype=float)
    for key, val in (values or {}).items():
        if key not in names:
            raise ModelError(_unknown(model.name, key, names, what))
        vec[list(names).index(key)] = _value(model, model.variables[key], val)
    return vec


def _value(model: Model, var: Variable, val: float | str) -> float:
    """A number, or one of the variable's named choices."""
    if isinstance(val, str):
        choices = dict(var.choices)
        if val not in choices:
            hint = suggest(val, choices) if choices else "; it takes a number"
            raise ModelError(f"model {model.name!r}: {var.name} = {val!r} is not a choice{hint}")
        return choices[val]
    if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
        raise ModelError(f"model {model.name!r}: {var.name} expects a number, got {val!r}")
    return float(val)


class ModelBuilder:
    """Declare variables and equations, then ``build()`` an immutable :class:`Model`."""

    def __init__(self, name: str, description: str, equations: Sequence[str] = ()) -> None:
        self.name = name
        self.description = description
        self.equations = tuple(equations)
        self._vars: dict[str, Variable] = {}
        self._sym: dict[str, ca.SX] = {}
        self._der: dict[str, ca.SX] = {}
        self._out: dict[str, ca.SX] = {}
        self._notes: list[str] = []

    def _declare(self, name: str, causality: Causality, start: float, unit: str, description: str,
                 min: float | None, max: float | None) -> ca.SX:
        if name in self._vars:
            raise ModelError(f"model {self.name!r}: variable {name!r} declared twice")
        self._vars[name] = Variable(name, causality, float(start), unit, description, min, max)
        if causality == "output":
            return ca.SX.nan()
        self._sym[name] = ca.SX.sym(name)
        return self._sym[name]

    def parameter(self, name: str, start: float, unit: str = "", description: str = "",
                  min: float | None = None, max: float | None = None,
                  choices: Mapping[str, float] | None = None) -> ca.SX:
        sym = self._declare(name, "parameter", start, unit, description, min, max)
        if choices:
            self._vars[name] = replace(self._vars[name], choices=tuple(choices.items()))
        return sym

    def input(self, name: str, start: float = 0.0, unit: str = "", description: str = "",
              min: float | None = None, max: float | None = None) -> ca.SX:
        return self._declare(name, "input", start, unit, description, min, max)

    def state(self, name: str, start: float = 0.0, unit: str = "", description: str = "",
              min: float | None = None, max: float | None = None, output: bool = True) -> ca.SX:
        sym = self._declare(name, "state", start, unit, description, min, max)
        if output:
            self._out[name] = sym
        return sym

    def der(self, state: str, rhs: ca.SX) -> None:
        """Declare ``d state / dt = rhs``."""
        if self._vars.get(state) is None or self._vars[state].causality != "state":
            raise ModelError(f"model {self.name!r}: der({state}) of a variable that is not a state")
        self._der[state] = rhs

    def output(self, name: str, expr: ca.SX, unit: str = "", description: str = "",
               min: float | None = None, max: float | None = None) -> None:
        """Declare an output ``name = expr``."""
        self._declare(name, "output", 0.0, unit, description, min, max)
        self._out[name] = expr

    def note(self, text: str) -> None:
        """Record a modelling decision (shown in the registry and the docs)."""
        self._notes.append(text)

    def build(self) -> Model:
        states = tuple(n for n, v in self._vars.items() if v.causality == "state")
        missing = [n for n in states if n not in self._der]
        if missing:
            raise ModelError(f"model {self.name!r}: no der() equation for state(s) {missing}")
        inputs = tuple(n for n, v in self._vars.items() if v.causality == "input")
        params = tuple(n for n, v in self._vars.items() if v.causality == "parameter")
        outputs = tuple(self._out)
        x = ca.vertcat(*[self._sym[n] for n in states]) if states else ca.SX(0, 1)
        u = ca.vertcat(*[self._sym[n] for n in inputs]) if inputs else ca.SX(0, 1)
        p = ca.vertcat(*[self._sym[n] for n in params]) if params else ca.SX(0, 1)
        xdot = ca.vertcat(*[self._der[n] for n in states]) if states else ca.SX(0, 1)
        y = ca.vertcat(*[self._out[n] for n in outputs]) if outputs else ca.SX(0, 1)
        stray = sorted({s.name() for s in ca.symvar(ca.vertcat(xdot, y))} - set(self._sym))
        if stray:
            raise ModelError(f"model {self.name!r}: equations use undeclared symbols {stray}")
        f = ca.Function("f", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        h = ca.Function("h", [x, u, p], [y], ["x", "u", "p"], ["y"])
        return Model(self.name, self.description, self.equations, dict(self._vars), states, inputs,
                     params, outputs, f, h, tuple(self._notes))
