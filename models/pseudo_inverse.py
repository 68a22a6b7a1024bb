"""Linear actuation lambda = A(U0) U with pseudo-inverse control (paper eq 41-42, Prop 3-4).

Two example robots: an over-actuated skid-steer (four driven wheels, A is 2x4)
and an under-actuated DDR with one working motor (A is 2x1, so A A^+ is only
positive semi-definite). Their controllers apply U = A^+(U0) S with S of eq 15.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca

from cosim.model import Model, ModelBuilder
from cosim.models import register
from hpf_models import stages
from hpf_models.controllers import _arrival, _gains, _inputs, _sync_outputs
from hpf_models.robots import _kinematic, _pose

Actuation = Callable[[Sequence[ca.SX], dict[str, ca.SX]], tuple[ca.SX, ca.SX]]


@dataclass(frozen=True)
class LinearActuation:
    """A robot's actuation stage: named controls, named parameters, and lambda = Q(U, p)."""

    name: str
    description: str
    controls: tuple[tuple[str, str], ...]  # (name, description), unit rad/s
    params: tuple[tuple[str, float, str, str], ...]  # (name, start, unit, description)
    Q: Actuation

    def declare_params(self, b: ModelBuilder, whose: str) -> dict[str, ca.SX]:
        return {n: b.parameter(n, s, unit, f"{d} ({whose})", min=0.0) for n, s, unit, d in self.params}

    def matrix(self, p: dict[str, ca.SX], U0: Sequence[ca.SX]) -> ca.SX:
        """A(U0) = dQ/dU at U0 (eq 41); exact for linear actuation."""
        U = ca.SX.sym("U", len(self.controls))
        v, omega = self.Q([U[i] for i in range(U.numel())], p)
        A = ca.jacobian(ca.vertcat(v, omega), U)
        return ca.substitute(A, U, ca.vertcat(*U0))


def _skid_Q(U: Sequence[ca.SX], p: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
    r, W = p["r"], p["W"]
    return r / 4 * (U[0] + U[1] + U[2] + U[3]), r / (2 * W) * (U[0] + U[1] - U[2] - U[3])


def _one_motor_Q(U: Sequence[ca.SX], p: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
    return stages.ddr_actuation(U[0], 0, p["r"], p["W"])  # eq 8 with omega_L = 0


_WHEEL = (("r", 1.0, "m", "wheel radius"), ("W", 1.0, "m", "track width"))

SKID_STEER = LinearActuation(
    "skid_steer_kinematic", "A kinematic skid-steer robot with four driven wheels (over-actuated: A is 2x4).",
    (("omega_FR", "front right wheel speed"), ("omega_RR", "rear right wheel speed"),
     ("omega_FL", "front left wheel speed"), ("omega_RL", "rear left wheel speed")),
    _WHEEL, _skid_Q)

ONE_MOTOR = LinearActuation(
    "ddr_one_motor_kinematic", "A kinematic differential-drive robot whose left motor has failed, so only omega_R drives it (under-actuated: A is 2x1).",
    (("omega_R", "right wheel speed"),), _WHEEL, _one_motor_Q)


def linear_robot(act: LinearActuation) -> Model:
    b = ModelBuilder(act.name, act.description, ("7", "41"))
    _, _, th = _pose(b)
    U = [b.input(n, 0.0, "rad/s", d) for n, d in act.controls]
    p = act.declare_params(b, "plant")
    v, omega = act.Q(U, p)  # eq 41: lambda = A U
    return _kinematic(b, th, v, omega)


def pinv_controller(act: LinearActuation) -> Model:
    name = "sync_kinematic_pinv_" + act.name.removesuffix("_kinematic")
    b = ModelBuilder(name, f"The kinematic synchronizing controller with pseudo-inverse actuation for {act.name}.",
                     ("15", "41", "42"))
    u = _inputs(b)
    K1, K2 = _gains(b)
    p = act.declare_params(b, "assumed by the controller")
    U0 = [b.parameter(f"{n}_0", 0.0, "rad/s", "operating point of the linearized actuation") for n, _ in act.controls]
    s1, s2, dth = stages.sync_kinematic(u["theta"], u["gx"], u["gy"], K1, K2, *_arrival(b))  # eq 15
    U = ca.pinv(act.matrix(p, U0)) @ ca.vertcat(s1, s2)  # eq 42
    for i, (n, d) in enumerate(act.controls):
        b.output(n, U[i], "rad/s", f"{d} command")
    _sync_outputs(b, s1, s2, dth, "m/s", "rad/s")
    return b.build()


for _act in (SKID_STEER, ONE_MOTOR):
    register(_act.name, "robot")(lambda a=_act: linear_robot(a))
    register("sync_kinematic_pinv_" + _act.name.removesuffix("_kinematic"), "controller")(
        lambda a=_act: pinv_controller(a))
