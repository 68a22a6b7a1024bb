"""A registered CasADi :class:`~cosim.model.Model` as a block.

    robot = ModelBlock("robot", "ddr_kinematic", params={"r": 1.0}, start={"theta": 1.57})

Parameters and start values are set by name. Over a communication step the
inputs are held and the states are integrated by fixed-step RK4 with
``substeps`` internal steps (the internal step is separate from the
communication step).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, Mapping

import casadi as ca
import numpy as np

from cosim.blocks.base import Block, Parameter, Port, RunInfo, SymbolicBlock
from cosim.blocks.fast_call import FastCall
from cosim.model import Model


def _unknown(block: str, what: str, name: str, known: list[str]) -> ValueError:
    from cosim.errors import suggest

    return ValueError(f"block {block!r} has no {what} {name!r}{suggest(name, known)}")


def rk4_steps(f: ca.Function, n: int) -> ca.Function:
    """``(x, u, p, h) -> x(h)`` by ``n`` RK4 steps of ``xdot = f(x, u, p)`` with u held."""
    x = ca.SX.sym("x", f.size1_in(0))
    u = ca.SX.sym("u", f.size1_in(1))
    p = ca.SX.sym("p", f.size1_in(2))
    h = ca.SX.sym("h")
    dt = h / n
    xk = x
    for _ in range(n):  # classical RK4
        k1 = f(xk, u, p)
        k2 = f(xk + dt / 2 * k1, u, p)
        k3 = f(xk + dt / 2 * k2, u, p)
        k4 = f(xk + dt * k3, u, p)
        xk = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rk4", [x, u, p, h], [xk], ["x", "u", "p", "h"], ["xf"])


class ModelBlock(Block):
    """A :class:`Model` (or its registered name) as a block with its own parameters and starts.

    ``inputs`` gives defaults for inputs left unconnected (by name); ``max_step`` bounds the
    internal RK4 step (``None``: ``substeps`` steps per communication step).
    """

    kind = "model"

    def __init__(self, name: str, model: Model | str, params: Mapping[str, float] | None = None,
                 start: Mapping[str, float] | None = None, inputs: Mapping[str, float] | None = None,
                 substeps: int = 1, max_step: float | None = None) -> None:
        if isinstance(model, str):
            import cosim.models

            model = cosim.models.get(model)
        self.model = model
        for what, given, known in (("parameter", params, model.params), ("state", start, model.states),
                                   ("input", inputs, model.inputs)):
            for key in given or {}:
                if key not in known:
                    raise _unknown(name, what, key, list(known))
        if substeps < 1:
            raise ValueError(f"block {name!r}: substeps must be >= 1, got {substeps}")
        if max_step is not None and not max_step > 0:
            raise ValueError(f"block {name!r}: max_step must be > 0, got {max_step}")
        self.substeps, self.max_step = int(substeps), max_step
        self.p = model.param_vector(params)
        self.x0 = model.state_vector(start)
        var = model.variables
        in_ports = [Port(n, unit=var[n].unit, description=var[n].description,
                         default=None if n not in (inputs or {}) else float(inputs[n]),
                         min=var[n].min, max=var[n].max) for n in model.inputs]
        out_ports = [Port(n, unit=var[n].unit, description=var[n].description, min=var[n].min, max=var[n].max)
                     for n in model.outputs]
        pars = [Parameter(n, float(v), unit=var[n].unit, description=var[n].description)
                for n, v in zip(model.params, self.p)]
        ft = model.feedthrough
        feed = {o: frozenset(model.inputs[j] for j in np.flatnonzero(ft[i])) for i, o in enumerate(model.outputs)}
        super().__init__(name, in_ports, out_ports, pars, feed)
        self.bounds.update({n: (var[n].min, var[n].max) for n in model.states
                            if var[n].min is not None or var[n].max is not None})
        self._h = FastCall(model.h)
        self._steps: dict[int, FastCall] = {}

    def substeps_for(self, h: float) -> int:
        """Internal RK4 steps used for a communication step ``h``."""
        if self.max_step is None:
            return self.substeps
        return max(self.substeps, math.ceil(h / self.max_step - 1e-12))

    def initialize(self, info: RunInfo) -> np.ndarray:
        return self.x0.copy()

    def _u(self, inputs: Mapping[str, Any]) -> np.ndarray:
        return np.array([inputs[n] for n in self.model.inputs], dtype=float)

    def outputs_at(self, t: float, state: np.ndarray, inputs: Mapping[str, Any]) -> dict[str, float]:
        y = self._h(state, self._u(inputs), self.p)[0]
        return dict(zip(self.model.outputs, y.tolist()))

    def advance(self, t: float, h: float, state: np.ndarray, inputs: Mapping[str, Any]) -> np.ndarray:
        if not self.model.states:  # a static map (controller) has nothing to integrate
            return state
        n = self.substeps_for(h)
        if n not in self._steps:  # a per-instance memo of compiled step calls
            self._steps[n] = FastCall(_rk4_cached(self.model, n))
        return self._steps[n](state, self._u(inputs), self.p, h)[0]

    @property
    def provides_directional_derivatives(self) -> bool:
        return True

    def directional_derivative(self, t: float, state: np.ndarray, inputs: Mapping[str, Any],
                               seed: Mapping[str, float]) -> dict[str, float]:
        jac = np.asarray(_output_jacobian(self.model)(state, self._u(inputs), self.p))
        v = np.array([seed.get(n, 0.0) for n in self.model.inputs])
        return dict(zip(self.model.outputs, (jac @ v).tolist()))

    @property
    def is_native(self) -> bool:
        return True

    def to_casadi(self) -> SymbolicBlock:
        m = self.model
        sx = _symbols(m)  # SX, or MX for a model whose functions need it (a gather: conflict slots)
        t = sx.sym("t")
        x = sx.sym("x", len(m.states))
        u = sx.sym("u", len(m.inputs))
        p = sx.sym("p", len(m.params))
        w, d = sx(0, 1), sx(0, 1)
        args = [t, x, u, p, w, d]
        names = ["t", "x", "u", "p", "w", "d"]
        return SymbolicBlock(
            f=ca.Function("f", args, [m.f(x, u, p)], names, ["xdot"]),
            h=ca.Function("h", args, [m.h(x, u, p)], names, ["y"]),
            g=ca.Function("g", args, [d], names, ["d_next"]),
            states=m.states, x0=self.x0.copy(), params=m.params, p0=self.p.copy(), bounds=dict(self.bounds))

    def continuous_state_names(self, state: Any) -> tuple[str, ...]:
        return self.model.states

    def continuous_state_values(self, state: np.ndarray) -> np.ndarray:
        return np.asarray(state)


@lru_cache(maxsize=64)
def _rk4_cached(model: Model, n: int) -> ca.Function:
    return rk4_steps(model.f, n)


def _symbols(model: Model) -> type:
    """ca.SX for models of SX functions, ca.MX for the others (an MX function takes no SX arguments)."""
    return ca.MX if model.h.is_a("MXFunction") or model.f.is_a("MXFunction") else ca.SX


@lru_cache(maxsize=64)
def _output_jacobian(model: Model) -> ca.Function:
    sx = _symbols(model)
    x = sx.sym("x", len(model.states))
    u = sx.sym("u", len(model.inputs))
    p = sx.sym("p", len(model.params))
    return ca.Function("dy_du", [x, u, p], [ca.jacobian(model.h(x, u, p), u)])
