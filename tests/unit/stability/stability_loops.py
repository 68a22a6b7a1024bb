"""Closed loops composed by hand in CasADi (robot + controller + field), independent of cosim.fused,
and the analytic fields the tests use: centerline (paper 7.2), uniform direction, point attractor."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pandas as pd

import cosim.models
from cosim.model import Model, Variable


def centerline() -> ca.Function:
    """V = -x + y^2/2: move along +x at unit speed and stay on y = 0 (figure 22)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    return ca.Function("centerline", [x, y], [-x + y**2 / 2, ca.SX(1.0), -y])


def uniform_direction(angle: float) -> ca.Function:
    """-grad V = phi(s) d with d = (cos a, sin a), s = d . X, phi = 1 + sin(s)/2: fixed direction, varying size."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    d = np.array([np.cos(angle), np.sin(angle)])
    s = d[0] * x + d[1] * y
    phi = 1 + ca.sin(s) / 2
    return ca.Function("uniform", [x, y], [-(s - ca.cos(s) / 2), phi * d[0], phi * d[1]])


def point_attractor(target: tuple[float, float], eps: float = 0.05) -> ca.Function:
    """V = ln(r^2 + eps^2)/2 about ``target`` (harmonic ln r away from the target, smoothed at it)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    dx, dy = x - target[0], y - target[1]
    r2 = dx**2 + dy**2 + eps**2
    return ca.Function("point", [x, y], [ca.log(r2) / 2, -dx / r2, -dy / r2])


def closed_loop(robot: str, controller: str, field: ca.Function, robot_params: dict | None = None,
                ctrl_params: dict | None = None, start: dict | None = None) -> Model:
    """robot + controller + field as one Model; names 'robot.<var>', 'ctrl.<param>'."""
    mr, mc = cosim.models.get(robot), cosim.models.get(controller)
    pr_val, pc_val = mr.param_vector(robot_params), mc.param_vector(ctrl_params)
    x0 = mr.state_vector(start)
    X = ca.SX.sym("x", len(mr.states))
    pr, pc = ca.SX.sym("pr", len(mr.params)), ca.SX.sym("pc", len(mc.params))
    st = dict(zip(mr.states, ca.vertsplit(X)))
    V, gx, gy = field(st["x"], st["y"])
    sig = {**st, "gx": gx, "gy": gy}
    yc = mc.h(ca.SX(0, 1), ca.vertcat(*[sig[n] for n in mc.inputs]), pc)
    cmd = dict(zip(mc.outputs, ca.vertsplit(yc)))
    xdot = mr.f(X, ca.vertcat(*[cmd[n] for n in mr.inputs]), pr)
    p = ca.vertcat(pr, pc)
    out = ca.vertcat(V, gx, gy, yc)
    outputs = ["field.V", "field.gx", "field.gy"] + [f"ctrl.{n}" for n in mc.outputs]
    variables = ([Variable(f"robot.{n}", "state", v) for n, v in zip(mr.states, x0)]
                 + [Variable(f"robot.{n}", "parameter", v) for n, v in zip(mr.params, pr_val)]
                 + [Variable(f"ctrl.{n}", "parameter", v) for n, v in zip(mc.params, pc_val)]
                 + [Variable(n, "output", 0.0) for n in outputs])
    u = ca.SX(0, 1)
    return Model.from_functions(f"{robot}+{controller}", "hand-composed closed loop", variables,
                                ca.Function("f", [X, u, p], [xdot]), ca.Function("h", [X, u, p], [out]), outputs)


def simulate(model: Model, stop: float, samples: int = 801, params: dict | None = None) -> pd.DataFrame:
    """CVODES run of an input-free closed loop; a DataFrame with 'time' and one column per state."""
    x = ca.SX.sym("x", len(model.states))
    p = model.param_vector(params)
    grid = np.linspace(0.0, stop, samples)
    F = ca.integrator("sim", "cvodes", {"x": x, "ode": model.f(x, ca.DM(0, 1), p)}, 0.0, grid[1:],
                      {"abstol": 1e-10, "reltol": 1e-10})
    xs = np.vstack([model.x0, np.asarray(F(x0=model.x0)["xf"]).T])
    return pd.DataFrame({"time": grid, **{n: xs[:, i] for i, n in enumerate(model.states)}})
