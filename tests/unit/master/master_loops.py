"""Shared builders for the master tests: the paper's kinematic loops on the centerline field
(paper 7.2: move along x at unit speed, stay on y = 0) and independent numpy versions."""

import casadi as ca
import numpy as np

from cosim.blocks.field_block import FieldBlock
from cosim.blocks.model_block import ModelBlock
from cosim.system import System

K1, K2 = 1.0, 4.0  # paper 7.2
START = {"x": 0.0, "y": -1.0, "theta": np.pi / 2}  # paper 7.1 / 7.2


def centerline() -> ca.Function:
    """V = x... with -grad V = (1, -y): the guidance of figure 22."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    return ca.Function("centerline", [x, y], [-x + 0.5 * y**2, 1.0 + 0 * x, -y])


def kinematic_loop(robot_model: str = "ddr_kinematic", name: str = "loop", substeps: int = 1) -> System:
    ctrl_model, u = {"ddr_kinematic": ("sync_kinematic_ddr", ("omega_R", "omega_L")),
                     "fsr_kinematic": ("sync_kinematic_fsr", ("omega_h", "phi"))}[robot_model]
    robot = ModelBlock("robot", robot_model, start=START, substeps=substeps)
    field = FieldBlock("field", centerline())
    ctrl = ModelBlock("ctrl", ctrl_model, params={"K1": K1, "K2": K2})
    conns = [("robot.x", "field.x"), ("robot.y", "field.y"), ("robot.x", "ctrl.x"), ("robot.y", "ctrl.y"),
             ("robot.theta", "ctrl.theta"), ("field.gx", "ctrl.gx"), ("field.gy", "ctrl.gy")]
    conns += [(f"ctrl.{v}", f"robot.{v}") for v in u]
    return System(name, [robot, field, ctrl], conns)


def wrap(a):
    return np.mod(a + np.pi, 2 * np.pi) - np.pi


def ddr_numpy_velocity(state, r=1.0, W=1.0):
    """(v, omega) commanded by eq 15 + 17 and realised by eq 8 on the centerline field."""
    x, y, th = state
    gx, gy = 1.0, -y
    dth = wrap(np.arctan2(gy, gx) - th)
    s1, s2 = K1 * np.hypot(gx, gy) * np.cos(dth), K2 * dth  # eq 15
    wR, wL = s1 / r + W * s2 / (2 * r), s1 / r - W * s2 / (2 * r)  # eq 17
    return r / 2 * (wR + wL), r / W * (wR - wL)  # eq 8


def ddr_numpy_rhs(t, state):
    v, w = ddr_numpy_velocity(state)
    return [v * np.cos(state[2]), v * np.sin(state[2]), w]  # eq 8
