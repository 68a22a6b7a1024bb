"""The conflict-resolving field (paper 7.11): a robot's own guidance combined with a harmonic
term that makes every other robot a moving disk the guidance flows around.

The paper uses the vector-harmonic field of its reference [69], whose equations we do not
have; this is a construction in its spirit (README "Many robots"). Complex notation,
z = x + i y. Robot i at z, its own field's guidance U = gx0 + i gy0 at z (eq 13), a
neighbour j at z_j with velocity V_j (0 unless velocities are sensed), zeta = z - z_j,
r = |zeta|, the disk radius a = 2 R + margin (R: each robot's safety radius, so a robot
centre outside a keeps the two safety disks apart), U_rel = U - V_j and its smoothed size
s = sqrt(|U_rel|^2 + eps^2). The relative stream U_rel flowing past a cylinder of radius a
(Milne-Thomson circle theorem) with a circulation and a source at the centre:

    w_j(z) = conj(U_rel) zeta + U_rel a^2 / zeta - i Gamma/(2 pi) log zeta + m/(2 pi) log zeta
    Gamma/(2 pi) = gamma a s,   m/(2 pi) = mu a s

The velocity conj(dw/dz) minus the stream is the conflict term of neighbour j (eq C1):

    p_j = -a^2 conj(U_rel) / conj(zeta)^2 + (mu + i gamma) a s / conj(zeta)

and the guidance is g = U + sum_j b(r_j) p_j (eq C2), b a C2 blend that is 1 for
r <= r_in = (a + r_s)/2 and 0 beyond the sensing radius r_s (b = 1 - S((r - r_in)/(r_s - r_in)),
S the quintic smoothstep 6t^5 - 15t^4 + 10t^3).

Why the reference never points into the disk (one neighbour in range): on r = a write
zeta = a e^{i phi}, n = e^{i phi}. The stream's normal part Re(U_rel conj n) is cancelled by
the doublet, Re(-conj(U_rel) e^{2 i phi} conj n) = -Re(conj(U_rel conj n)) = -Re(U_rel conj n);
the circulation i gamma s n is tangential; the source gives mu s. So
n . (g - V_j) = mu s >= 0 on the circle (eq C3): relative to the neighbour the reference
points out of its disk, and with mu = 0 the circle is a streamline (no reference trajectory
crosses it). Inside r_in the term is exactly harmonic in z (the velocity of a potential
flow: its Jacobian is symmetric and traceless, see :func:`hand_jacobian`). With several
neighbours in range the terms are superposed; eq C3 then holds up to the other neighbours'
terms at that circle, which decay as 1/r (circulation, source) and 1/r^2 (doublet); this is
checked in simulation, not proved.

Crowds (README "Crowds: the yield factor"): a neighbour at the side speeds the stream up (its
doublet adds a^2 U / r^2 along U), so converging robots side by side squeeze together. The yield
factor (eq C5) brakes the stream, not the source and circulation:

    f = prod_j [1 - beta b(r_j) S((1 + cos phi_j)/2) (1 - S((r_j - a)/L))]
    g = f U + sum_j b(r_j) p_j,  p_j of eq C1 with U_rel = f U - V_j and s = sqrt(|U - V_j|^2 + eps^2)

phi_j the angle between U and z_j - z: a neighbour ahead within L of its disk brakes, one at the
side half, one behind not. Eq C3 is unchanged (the doublet cancels the normal part of any uniform
stream, f U too); beta = 0 (the default) gives C1-C4 to the last bit. f depends on the positions,
so where it varies the field is smooth but no longer exactly a potential flow.

The circulation gives every robot the same passing rule: gamma > 0 turns the flow
counter-clockwise around each neighbour, so two robots meeting head on both swerve to their
own right. Exactly symmetric meetings do not stall: on the axis of a head-on meeting the
circulation term is perpendicular to the axis (i gamma a s / conj(zeta)), so the robot leaves
the axis; a stall needs the robot on the dividing streamline, which the circulation moves
off the axis.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from cosim.model import Model, ModelBuilder, Variable

DEFAULTS = {"R": 0.5, "margin": 0.25, "sensing": 6.0, "circulation": 1.0, "source": 0.3, "eps": 1e-3,
            "max_speed": 1e6, "brake": 0.0, "brake_range": 1.5}


def smoothstep(t: ca.SX) -> ca.SX:
    """C2 quintic 6t^5 - 15t^4 + 10t^3 of t clipped to [0, 1]."""
    t = ca.fmin(ca.fmax(t, 0), 1)
    return t ** 3 * (10 - 15 * t + 6 * t ** 2)


def blend(r: ca.SX, a: ca.SX, sensing: ca.SX) -> ca.SX:
    """b(r): 1 for r <= (a + r_s)/2, 0 for r >= r_s (eq C2)."""
    r_in = (a + sensing) / 2
    return 1 - smoothstep((r - r_in) / (sensing - r_in))


def conflict_term(dx, dy, ux, uy, a, gamma, mu, eps, s=None):
    """(px, py) of eq C1 for zeta = dx + i dy and relative stream U_rel = ux + i uy (``s``: the
    strength of source and circulation, default sqrt(|U_rel|^2 + eps^2))."""
    r2 = dx ** 2 + dy ** 2
    s = ca.sqrt(ux ** 2 + uy ** 2 + eps ** 2) if s is None else s
    # conj(zeta)^2 = (dx^2 - dy^2) - 2i dx dy; 1/conj(zeta)^2 = zeta^2 / r^4 = ((dx^2-dy^2) + 2i dx dy)/r^4
    qr, qi = (dx ** 2 - dy ** 2) / r2 ** 2, 2 * dx * dy / r2 ** 2
    # -a^2 conj(U) zeta^2 / r^4 with conj(U) = ux - i uy
    px = -a ** 2 * (ux * qr + uy * qi)
    py = -a ** 2 * (ux * qi - uy * qr)
    # (mu + i gamma) a s / conj(zeta) = (mu + i gamma) a s zeta / r^2
    k = a * s / r2
    px += k * (mu * dx - gamma * dy)
    py += k * (mu * dy + gamma * dx)
    return px, py


def yield_factor(ux, uy, near, a, brake, brake_range, eps):
    """f of eq C5: the product over the sensed neighbours (dx, dy, r, b(r)) of
    1 - beta b(r) S((1 + cos phi)/2) (1 - S((r - a)/L)), phi the angle between the stream U and
    the direction z_j - z to the neighbour: 1 with nobody ahead within L of its disk, 0 with one
    straight ahead on its disk (beta = 1); a neighbour to the side counts half, one behind not."""
    s0 = ca.sqrt(ux ** 2 + uy ** 2 + eps ** 2)
    f = 1
    for dx, dy, r, w in near:
        ahead = smoothstep((1 - (ux * dx + uy * dy) / (s0 * r)) / 2)
        f = f * (1 - brake * w * ahead * (1 - smoothstep((r - a) / brake_range)))
    return f


def neighbour_inputs(k: int, velocities: bool) -> tuple[str, ...]:
    """Input names of neighbour k (1-based)."""
    return (f"x_{k}", f"y_{k}", f"theta_{k}", f"v_{k}") if velocities else (f"x_{k}", f"y_{k}")


@lru_cache(maxsize=None)
def conflict_model(neighbours: int, velocities: bool = False) -> Model:
    """The conflict field of one robot with ``neighbours`` others as a static model.

    Inputs x, y (the robot), gx0, gy0 (its own field's guidance), and per neighbour
    k = 1..n x_k, y_k (with ``velocities`` also theta_k, v_k: V_k = v_k (cos, sin) theta_k);
    outputs gx, gy (eq C2) and ``nearest``, the distance to the closest neighbour."""
    if neighbours < 1:
        raise ValueError(f"a conflict field needs at least one neighbour, got {neighbours}")
    name = f"conflict_{neighbours}" + ("_v" if velocities else "")
    b = ModelBuilder(name, f"Conflict-resolving field over {neighbours} sensed robot(s) (paper 7.11).",
                     ("13", "C1", "C2", "C5"))
    x = b.input("x", 0.0, "m", "robot x")
    y = b.input("y", 0.0, "m", "robot y")
    gx0 = b.input("gx0", 0.0, "m/s", "own field's guidance -dV/dx (eq 13)")
    gy0 = b.input("gy0", 0.0, "m/s", "own field's guidance -dV/dy (eq 13)")
    others = []
    for k in range(1, neighbours + 1):
        xk = b.input(f"x_{k}", 1e3 * k, "m", f"neighbour {k} x")
        yk = b.input(f"y_{k}", 0.0, "m", f"neighbour {k} y")
        vx = vy = 0.0
        if velocities:
            th = b.input(f"theta_{k}", 0.0, "rad", f"neighbour {k} heading")
            v = b.input(f"v_{k}", 0.0, "m/s", f"neighbour {k} tangential speed")
            vx, vy = v * ca.cos(th), v * ca.sin(th)
        others.append((xk, yk, vx, vy))
    R = b.parameter("R", DEFAULTS["R"], "m", "safety radius of every robot (disks of radius R never overlap)", min=0.0)
    margin = b.parameter("margin", DEFAULTS["margin"], "m", "clearance added to 2R: disk radius a = 2R + margin",
                         min=0.0)
    sensing = b.parameter("sensing", DEFAULTS["sensing"], "m", "sensing radius r_s (> 2R + margin)", min=0.0)
    gamma = b.parameter("circulation", DEFAULTS["circulation"], "", "circulation gamma: tangential speed at "
                        "the disk / s (> 0: pass on the right)")
    mu = b.parameter("source", DEFAULTS["source"], "", "source mu: outward speed at the disk / s (eq C3)", min=0.0)
    eps = b.parameter("eps", DEFAULTS["eps"], "m/s", "smoothing of |U_rel| in s", min=0.0)
    vmax = b.parameter("max_speed", DEFAULTS["max_speed"], "m/s", "cap on |g| (eq C4; the default 1e6: none)", min=0.0)
    brake = b.parameter("brake", DEFAULTS["brake"], "", "yield strength beta in [0, 1] (eq C5; 0: off)",
                        min=0.0, max=1.0)
    brake_range = b.parameter("brake_range", DEFAULTS["brake_range"], "m",
                              "gap L to a neighbour ahead below which the stream is braked (eq C5)", min=0.0)
    a = 2 * R + margin
    near = []
    for xk, yk, vx, vy in others:
        dx, dy = x - xk, y - yk
        r = ca.sqrt(dx ** 2 + dy ** 2)
        near.append((dx, dy, r, blend(r, a, sensing), vx, vy))
    f = yield_factor(gx0, gy0, [(dx, dy, r, w) for dx, dy, r, w, _, _ in near], a, brake, brake_range, eps)  # eq C5
    gx, gy, nearest = f * gx0, f * gy0, ca.inf
    for dx, dy, r, w, vx, vy in near:
        s = ca.sqrt((gx0 - vx) ** 2 + (gy0 - vy) ** 2 + eps ** 2)  # source and circulation: the unbraked |U_rel|
        px, py = conflict_term(dx, dy, f * gx0 - vx, f * gy0 - vy, a, gamma, mu, eps, s)  # eq C1, braked stream
        gx, gy = gx + w * px, gy + w * py  # eq C2
        nearest = ca.fmin(nearest, r)
    cap = vmax / ca.fmax(vmax, ca.sqrt(gx ** 2 + gy ** 2))  # eq C4: g * min(1, v_max / |g|)
    gx, gy = cap * gx, cap * gy
    b.output("gx", gx, "m/s", "guidance with the conflict term (eq C2)")
    b.output("gy", gy, "m/s", "guidance with the conflict term (eq C2)")
    b.output("nearest", nearest, "m", "distance to the nearest other robot")
    b.note("the equations of ref [69] are not available: potential flow around each neighbour's disk (eq C1-C3)")
    return b.build()


CROWD = "crowd"  # the slots model's parameter: 0 = stop the run when more robots are in range than slots, 1 = keep the nearest
FAR = 1.0e6  # an empty slot's neighbour position [m]: beyond any sensing radius, so its term is exactly 0


def slot_parameter(k: int) -> str:
    """The parameter naming the neighbour in slot k (1-based): an index 0..n-1 into the block's
    neighbour inputs x_1..x_n, or n for an empty slot."""
    return f"slot_{k}"


@lru_cache(maxsize=None)
def conflict_slots_model(neighbours: int, slots: int) -> Model:
    """The conflict field of one robot with ``neighbours`` others wired in, of which only those in
    its ``slots`` are evaluated (eq C1-C4 over the slots): cost O(slots), not O(neighbours).

    Same inputs, outputs and field parameters as :func:`conflict_model`, plus one index parameter
    per slot (:func:`slot_parameter`), set by the neighbour search (:mod:`cosim.fields.neighbours`)
    to the neighbours within the sensing radius, in input order, the rest empty. The slots'
    positions are gathered from the inputs (a CasADi MX gather, differentiable in the positions),
    then :func:`conflict_model` of ``slots`` neighbours is applied: an empty slot (a neighbour at
    :data:`FAR`) and a neighbour beyond the sensing radius both add exactly 0 (the blend b is 0),
    so when the slots hold every neighbour in range the guidance equals the all-pairs field's to
    the last bit; ``nearest`` is then exact below the sensing radius (beyond it, the nearest
    robot in a slot, or FAR)."""
    if not 1 <= slots <= neighbours:
        raise ValueError(f"a conflict field with {neighbours} neighbour(s) takes 1 to {neighbours} slots, got {slots}")
    full, kernel = conflict_model(neighbours), conflict_model(slots)
    nfield = len(kernel.params)
    x = ca.MX.sym("x", 0)
    u = ca.MX.sym("u", len(full.inputs))
    p = ca.MX.sym("p", nfield + slots + 1)
    index = p[nfield:nfield + slots]
    xs = ca.vertcat(u[4::2], FAR)  # x_1..x_n, then the empty slot's
    ys = ca.vertcat(u[5::2], FAR)
    slot_u = ca.vertcat(u[:4], ca.vec(ca.horzcat(xs[index], ys[index]).T))  # x_1, y_1, x_2, y_2, ...
    y = kernel.h(ca.MX(0, 1), slot_u, p[:nfield])
    variables = [full.variables[n] for n in full.inputs] + [full.variables[n] for n in full.params]
    variables += [Variable(slot_parameter(k), "parameter", float(neighbours), "",
                           f"neighbour in slot {k}: index into x_1..x_{neighbours} ({neighbours}: empty)")
                  for k in range(1, slots + 1)]
    variables.append(Variable(CROWD, "parameter", 0.0, "", "more robots in range than slots: 0 stops the run, "
                              "1 keeps the nearest (cosim.fields.neighbours)"))
    variables += [full.variables[n] for n in full.outputs]
    f = ca.Function("f", [x, u, p], [ca.MX(0, 1)], ["x", "u", "p"], ["xdot"])
    h = ca.Function("h", [x, u, p], [y], ["x", "u", "p"], ["y"])
    return Model.from_functions(f"conflict_{neighbours}_slots_{slots}",
                                f"Conflict-resolving field over {slots} of {neighbours} robot(s) (paper 7.11).",
                                variables, f, h, full.outputs, ("13", "C1", "C2", "C5"))


def hand_jacobian(dx: float, dy: float, ux: float, uy: float, a: float, gamma: float, mu: float,
                  eps: float) -> np.ndarray:
    """d(gx, gy)/d(x, y) of one neighbour inside r_in, derived by hand (U held fixed).

    p = -a^2 conj(U)/conj(zeta)^2 + c/conj(zeta), c = (mu + i gamma) a s, depends on conj(zeta)
    only, so with D = dp/dx = 2 a^2 conj(U)/conj(zeta)^3 - c/conj(zeta)^2 and dp/dy = -i D:
    J = [[Re D, Im D], [Im D, -Re D]] (symmetric and traceless: a potential flow)."""
    zb = complex(dx, -dy)
    s = np.sqrt(ux ** 2 + uy ** 2 + eps ** 2)
    D = 2 * a ** 2 * complex(ux, -uy) / zb ** 3 - complex(mu, gamma) * a * s / zb ** 2
    return np.array([[D.real, D.imag], [D.imag, -D.real]])


_FACTORIES: dict[tuple, object] = {}


def register_conflict(neighbours: int, velocities: bool = False, slots: int | None = None) -> str:
    """Register :func:`conflict_model` for ``neighbours`` (with ``slots``: :func:`conflict_slots_model`)
    in :mod:`cosim.models` (once); returns its name."""
    import cosim.models

    key = (neighbours, velocities, slots)
    if key not in _FACTORIES:
        _FACTORIES[key] = (lambda: conflict_model(neighbours, velocities)) if slots is None else \
            (lambda: conflict_slots_model(neighbours, slots))
    name = _FACTORIES[key]().name
    cosim.models.register(name, "field")(_FACTORIES[key])
    return name
