"""The paper's robots as Modelica-style models (section 3), built from the separable stages."""

from __future__ import annotations

import math

import casadi as ca

from cosim.model import Model, ModelBuilder
from cosim.models import register
from hpf_models import stages


def _pose(b: ModelBuilder, theta0: float = 0.0) -> tuple[ca.SX, ca.SX, ca.SX]:
    x = b.state("x", 0.0, "m", "global x position")
    y = b.state("y", 0.0, "m", "global y position")
    th = b.state("theta", theta0, "rad", "heading, counter-clockwise from +x")
    return x, y, th


def _kinematic(b: ModelBuilder, theta: ca.SX, v: ca.SX, omega: ca.SX) -> Model:
    pdot = stages.local_to_global(theta) @ ca.vertcat(v, omega)  # eq 7
    for i, name in enumerate(("x", "y", "theta")):
        b.der(name, pdot[i])
    b.output("v", v, "m/s", "tangential speed")
    b.output("omega", omega, "rad/s", "angular speed")
    return b.build()


@register("ddr_kinematic", "robot")
def ddr_kinematic() -> Model:
    b = ModelBuilder("ddr_kinematic", "A kinematic differential-drive robot driven by its two wheel speeds.", ("7", "8"))
    _, _, th = _pose(b)
    wR = b.input("omega_R", 0.0, "rad/s", "right wheel angular speed")
    wL = b.input("omega_L", 0.0, "rad/s", "left wheel angular speed")
    r = b.parameter("r", 1.0, "m", "wheel radius", min=0.0)
    W = b.parameter("W", 1.0, "m", "wheel-to-wheel width", min=0.0)
    v, omega = stages.ddr_actuation(wR, wL, r, W)
    return _kinematic(b, th, v, omega)


@register("fsr_kinematic", "robot")
def fsr_kinematic() -> Model:
    b = ModelBuilder("fsr_kinematic", "A kinematic front-wheel-steered (car-like) robot driven by its rear wheel speed and steering angle.", ("7", "9"))
    _, _, th = _pose(b)
    wh = b.input("omega_h", 0.0, "rad/s", "rear wheel angular speed")
    phi = b.input("phi", 0.0, "rad", "front wheel steering angle", min=-math.pi / 2, max=math.pi / 2)
    r = b.parameter("r", 1.0, "m", "rear wheel radius", min=0.0)
    L = b.parameter("L", 1.0, "m", "steering wheel to driving axle distance", min=0.0)
    v, omega = stages.fsr_actuation(wh, phi, r, L)
    return _kinematic(b, th, v, omega)


@register("ddr_dynamic", "robot")
def ddr_dynamic() -> Model:
    b = ModelBuilder("ddr_dynamic", "A dynamic differential-drive robot (mass and inertia) driven by its two wheel torques.",
                     ("10", "11", "12"))
    _, _, th = _pose(b)
    v = b.state("v", 0.0, "m/s", "tangential speed")
    omega = b.state("omega", 0.0, "rad/s", "angular speed (theta dot)")
    TR = b.input("T_R", 0.0, "N.m", "right wheel torque")
    TL = b.input("T_L", 0.0, "N.m", "left wheel torque")
    M = b.parameter("M", 1.0, "kg", "mass", min=0.0)
    I = b.parameter("I", 0.125, "kg.m2", "yaw inertia; 0.125 = M W^4/(8 r^2) reproduces eq 12", min=0.0)
    r = b.parameter("r", 1.0, "m", "wheel radius", min=0.0)
    W = b.parameter("W", 1.0, "m", "wheel-to-wheel width", min=0.0)
    # Eq 11 says "differentiating the velocity equation in (9)"; the DDR's is eq 8
    # (both share F). We keep (v, omega) as states: Pdot = F(P) lambda (eq 8), whose
    # time derivative is eq 11, and lambda dot = Q_D(U) (eq 12).
    pdot = stages.local_to_global(th) @ ca.vertcat(v, omega)  # eq 8 / 11
    vdot, omegadot = stages.ddr_dynamic_actuation(TR, TL, M, I, r, W)  # eq 12
    for i, name in enumerate(("x", "y", "theta")):
        b.der(name, pdot[i])
    b.der("v", vdot)
    b.der("omega", omegadot)
    b.note("eq 12's omegadot sign flipped to match eq 8; I = M W^4/(8 r^2) gives eq 12's 4r/(M W^3)")
    return b.build()
