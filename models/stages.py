"""The separable two-stage form of paper eq 7: lambda = Q(U), Pdot = F(P) lambda.

Each stage is a plain function on CasADi expressions (SX, MX or DM), so robots
and controllers compose the same pieces and tests can evaluate them numerically.
Paper typos and the decisions taken are noted at each equation.
"""

from __future__ import annotations

import casadi as ca

Expr = ca.SX | ca.MX | ca.DM


def local_to_global(theta: Expr) -> Expr:
    """F(P) of eq 7-9: the 3x2 map from lambda = (v, omega) to Pdot = (xdot, ydot, thetadot)."""
    return ca.vertcat(ca.horzcat(ca.cos(theta), 0), ca.horzcat(ca.sin(theta), 0), ca.horzcat(0, 1))  # eq 8


def ddr_actuation(omega_R: Expr, omega_L: Expr, r: Expr, W: Expr) -> tuple[Expr, Expr]:
    """Q of the DDR: wheel speeds -> (v, omega)."""
    return r / 2 * (omega_R + omega_L), r / W * (omega_R - omega_L)  # eq 8


def ddr_actuation_inverse(v: Expr, omega: Expr, r: Expr, W: Expr) -> tuple[Expr, Expr]:
    """Q^-1 of the DDR: (v, omega) -> (omega_R, omega_L)."""
    return v / r + W / (2 * r) * omega, v / r - W / (2 * r) * omega  # eq 8, 17


def fsr_actuation(omega_h: Expr, phi: Expr, r: Expr, L: Expr) -> tuple[Expr, Expr]:
    """Q of the FSR: (rear wheel speed, steering angle) -> (v, omega)."""
    return r * omega_h, r * omega_h * ca.tan(phi) / L  # eq 9


def fsr_actuation_inverse(v: Expr, omega: Expr, r: Expr, L: Expr, eps: Expr) -> tuple[Expr, Expr]:
    """Q^-1 of the FSR: (v, omega) -> (omega_h, phi), |phi| < pi/2.

    Eq 9 gives phi = atan(omega L / v); eq 18 prints atan(s2 / (L s1)) and
    omega_h = s1, which is not the inverse of eq 9 (L misplaced, r dropped).
    We use the true inverse (so paper 7.3's error in r matters). The singular
    v -> 0 is regularized as atan(L omega v / (v^2 + eps^2)): equal to eq 9 for
    |v| >> eps, smooth, and phi -> 0 (no steering) when the robot has no speed.
    Backing (v < 0) keeps |phi| < pi/2 and still gives Q(Q^-1(lambda)) = lambda.
    """
    return v / r, ca.atan(L * omega * v / (v**2 + eps**2))  # eq 9 inverse (eq 18 corrected)


def ddr_dynamic_actuation(T_R: Expr, T_L: Expr, M: Expr, I: Expr, r: Expr, W: Expr) -> tuple[Expr, Expr]:
    """Q_D of the dynamic DDR: wheel torques -> (vdot, omegadot).

    Eq 12 prints omegadot = (4 r / (M W^3)) (T_L - T_R): its sign contradicts
    eq 8's convention omega = r/W (omega_R - omega_L) (a stronger right wheel
    must turn the robot left), and it hides the inertia I that eq 51 uses.
    Newton-Euler for wheel forces T/r at +-W/2 gives I omegadot = W/(2r)(T_R - T_L);
    we use that, which equals eq 12's magnitude for I = M W^4 / (8 r^2).
    """
    return (T_R + T_L) / (M * r), W / (2 * r * I) * (T_R - T_L)  # eq 12 (sign and I corrected)


def ddr_dynamic_actuation_inverse(a_v: Expr, a_omega: Expr, M: Expr, I: Expr, r: Expr, W: Expr) -> tuple[Expr, Expr]:
    """Q_D^-1: desired (vdot, omegadot) -> (T_R, T_L)."""
    total, diff = M * r * a_v, 2 * r * I / W * a_omega  # eq 12 inverted
    return (total + diff) / 2, (total - diff) / 2


def heading_error(theta: Expr, gx: Expr, gy: Expr) -> Expr:
    """delta theta = arg(-grad V) - theta wrapped to (-pi, pi] (eq 15, 23).

    Computed as atan2(h x g, h . g) with h = (cos theta, sin theta), which is
    the wrapped difference without forming arg(g); for a vanishing guidance
    vector (at the target) it is 0: the robot keeps its heading.
    """
    return ca.atan2(gy * ca.cos(theta) - gx * ca.sin(theta), gx * ca.cos(theta) + gy * ca.sin(theta))


def arrival_gate(speed: Expr, g_arrive: Expr, arrival: Expr) -> Expr:
    """sigma(|g|), the weight of the heading command near the target (our addition to eq 15, 19).

    arg(-grad V) is meaningless where |grad V| -> 0, yet eq 15's s2 = K2 delta theta keeps
    its full size there: the robot spins or chatters at the target. With ``arrival`` = 1,
    s2 = K2 sigma delta theta with sigma = smoothstep(rho) = rho^2 (3 - 2 rho),
    rho = clip(2 |g| / g_arrive - 1, 0, 1): exactly 1 wherever |g| >= g_arrive (the paper's
    law), C1, and exactly 0 wherever |g| <= g_arrive / 2, so inside that arrival zone the
    heading command is off and a dynamic robot keeps only its damping (omega -> 0
    exponentially, eq 57). (A weight that only tends to 0 with |g|, as rho = |g| / g_arrive
    gives, leaves a residual heading gain that keeps the robot creeping round the sink:
    7.10 turned at 0.05 rad/s 75 s in.) ``arrival`` = 0 is the paper's eq 15 / 19 (sigma = 1).
    """
    rho = ca.fmin(ca.fmax(2 * speed / ca.fmax(g_arrive, 1e-300) - 1, 0.0), 1.0)
    return 1 - arrival * (1 - rho**2 * (3 - 2 * rho))


def sync_kinematic(theta: Expr, gx: Expr, gy: Expr, K1: Expr, K2: Expr, g_arrive: Expr = 0.01,
                   arrival: Expr = 0.0) -> tuple[Expr, Expr, Expr]:
    """Synchronizing signal S = (s1, s2) of the kinematic controller; returns (s1, s2, delta theta).

    ``arrival`` = 1: s2 = K2 sigma(|g|) delta theta (:func:`arrival_gate`); 0: eq 15 as printed."""
    dth = heading_error(theta, gx, gy)
    speed = ca.sqrt(gx**2 + gy**2)
    sigma = arrival_gate(speed, g_arrive, arrival)
    return K1 * speed * ca.cos(dth), K2 * sigma * dth, dth  # eq 15 (s2 weighted by sigma, ours)


def sync_dynamic(theta: Expr, v: Expr, gx: Expr, gy: Expr, K1: Expr, K2: Expr, g_arrive: Expr = 0.01,
                 arrival: Expr = 0.0) -> tuple[Expr, Expr, Expr]:
    """Synchronizing force S = (s1, s2) of the dynamic controller; returns (s1, s2, delta theta).

    ``arrival`` = 1: s2 = K2 sigma(|g|) delta theta, so that at the target the damping
    -KD2 omega alone remains and omega -> 0 (eq 57); 0: eq 19 as printed."""
    dth = heading_error(theta, gx, gy)
    speed = ca.sqrt(gx**2 + gy**2)
    sigma = arrival_gate(speed, g_arrive, arrival)
    return K1 * (speed - v) * ca.cos(dth), K2 * sigma * dth, dth  # eq 19 (s2 weighted by sigma, ours)


def damping(v: Expr, omega: Expr, dth: Expr, KD1: Expr, KD2: Expr, eta_mode: Expr) -> tuple[Expr, Expr]:
    """Damping force S_D (eq 20) with eta of eq 21.

    eta_mode = 0: omni-directional, eta1 = eta2 = 1; eta_mode = 1: directional,
    eta1 = 1 - cos(delta theta), eta2 = 1 (eq 21 writes eta1 with Xdot/|Xdot|,
    which equals 1 - cos(delta theta) only for v > 0; we use the cos form it states).
    """
    eta1 = 1 - eta_mode * ca.cos(dth)  # eq 21
    eta2 = 1  # eq 21
    return KD1 * eta1 * v, KD2 * eta2 * omega  # eq 20
