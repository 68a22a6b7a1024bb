"""The synchronizing controllers of paper section 5 as static models (no states).

Inputs: the robot's state and the guidance vector (gx, gy) = -grad V at the
robot's position; parameters: gains and the controller's own copy of the robot
parameters (which may differ from the plant's, paper 7.3).
"""

from __future__ import annotations

import casadi as ca

from cosim.model import Model, ModelBuilder
from cosim.models import register
from hpf_models import stages


def _inputs(b: ModelBuilder, dynamic: bool = False) -> dict[str, ca.SX]:
    u = {
        "x": b.input("x", 0.0, "m", "robot x position"),
        "y": b.input("y", 0.0, "m", "robot y position"),
        "theta": b.input("theta", 0.0, "rad", "robot heading"),
    }
    if dynamic:
        u["v"] = b.input("v", 0.0, "m/s", "robot tangential speed")
        u["omega"] = b.input("omega", 0.0, "rad/s", "robot angular speed")
    u["gx"] = b.input("gx", 0.0, "m/s", "guidance -dV/dx at the robot")
    u["gy"] = b.input("gy", 0.0, "m/s", "guidance -dV/dy at the robot")
    return u


def _gains(b: ModelBuilder, K1: float = 1.0, K2: float = 4.0) -> tuple[ca.SX, ca.SX]:
    return (b.parameter("K1", K1, "1/s", "tangential synchronizing gain", min=0.0),
            b.parameter("K2", K2, "1/s", "heading synchronizing gain", min=0.0))


def _arrival(b: ModelBuilder) -> tuple[ca.SX, ca.SX]:
    """The arrival option (``stages.arrival_gate``): 'vanishing' (default) or 'paper'."""
    arrival = b.parameter("arrival", 1.0, "", "heading command at the target: 'vanishing' (1, s2 = K2 sigma(|g|) "
                          "delta theta, ours) or 'paper' (0, eq 15/19 as printed)", min=0.0, max=1.0,
                          choices={"paper": 0.0, "vanishing": 1.0})
    g_arrive = b.parameter("g_arrive", 0.01, "m/s", "guidance speed below which the heading command fades, "
                           "off below half of it (arrival: vanishing)", min=0.0)
    return g_arrive, arrival


def _sync_outputs(b: ModelBuilder, s1: ca.SX, s2: ca.SX, dth: ca.SX, s1_unit: str, s2_unit: str) -> None:
    b.output("s1", s1, s1_unit, "synchronizing signal, tangential")
    b.output("s2", s2, s2_unit, "synchronizing signal, angular")
    b.output("delta_theta", dth, "rad", "arg(-grad V) - theta wrapped to (-pi, pi]")


@register("sync_kinematic_ddr", "controller")
def sync_kinematic_ddr() -> Model:
    b = ModelBuilder("sync_kinematic_ddr", "The kinematic synchronizing controller that aligns a differential-drive robot with the field.", ("15", "16", "17"))
    u = _inputs(b)
    K1, K2 = _gains(b)
    r = b.parameter("r", 1.0, "m", "wheel radius assumed by the controller", min=0.0)
    W = b.parameter("W", 1.0, "m", "width assumed by the controller", min=0.0)
    s1, s2, dth = stages.sync_kinematic(u["theta"], u["gx"], u["gy"], K1, K2, *_arrival(b))  # eq 15
    wR, wL = stages.ddr_actuation_inverse(s1, s2, r, W)  # eq 16-17
    b.output("omega_R", wR, "rad/s", "right wheel speed command")
    b.output("omega_L", wL, "rad/s", "left wheel speed command")
    _sync_outputs(b, s1, s2, dth, "m/s", "rad/s")
    return b.build()


@register("sync_kinematic_fsr", "controller")
def sync_kinematic_fsr() -> Model:
    b = ModelBuilder("sync_kinematic_fsr", "The kinematic synchronizing controller that aligns a car-like robot with the field.", ("15", "16", "18"))
    u = _inputs(b)
    K1, K2 = _gains(b)
    r = b.parameter("r", 1.0, "m", "wheel radius assumed by the controller", min=0.0)
    L = b.parameter("L", 1.0, "m", "wheelbase assumed by the controller", min=0.0)
    eps = b.parameter("eps", 1e-6, "m/s", "regularization of Q^-1 at s1 -> 0", min=0.0)
    s1, s2, dth = stages.sync_kinematic(u["theta"], u["gx"], u["gy"], K1, K2, *_arrival(b))  # eq 15
    wh, phi = stages.fsr_actuation_inverse(s1, s2, r, L, eps)  # eq 16, 18 (corrected to invert eq 9)
    b.output("omega_h", wh, "rad/s", "rear wheel speed command")
    b.output("phi", phi, "rad", "steering angle command")
    _sync_outputs(b, s1, s2, dth, "m/s", "rad/s")
    b.note("eq 18 corrected: omega_h = s1/r, phi = atan(L s2/s1) (regularized), the inverse of eq 9")
    return b.build()


@register("sync_dynamic_ddr", "controller")
def sync_dynamic_ddr() -> Model:
    b = ModelBuilder("sync_dynamic_ddr", "The dynamic synchronizing controller with damping for a dynamic differential-drive robot.",
                     ("19", "20", "21", "22"))
    u = _inputs(b, dynamic=True)
    K1, K2 = _gains(b)
    KD1 = b.parameter("KD1", 2.0, "1/s", "tangential damping gain", min=0.0)
    KD2 = b.parameter("KD2", 2.0, "1/s", "angular damping gain", min=0.0)
    eta_mode = b.parameter("eta_mode", 0.0, "", "eq 21 damping: 'omni' (0, eta1 = 1) or 'directional' "
                           "(1, eta1 = 1 - cos delta theta)", min=0.0, max=1.0,
                           choices={"omni": 0.0, "directional": 1.0})
    M = b.parameter("M", 1.0, "kg", "mass assumed by the controller", min=0.0)
    I = b.parameter("I", 0.125, "kg.m2", "inertia assumed by the controller", min=0.0)
    r = b.parameter("r", 1.0, "m", "wheel radius assumed by the controller", min=0.0)
    W = b.parameter("W", 1.0, "m", "width assumed by the controller", min=0.0)
    s1, s2, dth = stages.sync_dynamic(u["theta"], u["v"], u["gx"], u["gy"], K1, K2, *_arrival(b))  # eq 19
    d1, d2 = stages.damping(u["v"], u["omega"], dth, KD1, KD2, eta_mode)  # eq 20-21
    TR, TL = stages.ddr_dynamic_actuation_inverse(s1 - d1, s2 - d2, M, I, r, W)  # eq 22
    b.output("T_R", TR, "N.m", "right wheel torque command")
    b.output("T_L", TL, "N.m", "left wheel torque command")
    _sync_outputs(b, s1, s2, dth, "m/s2", "rad/s2")
    return b.build()
