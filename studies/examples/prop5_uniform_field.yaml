name: "Prop 5 on a uniform field: 7.6's loop where eq 55 applies"
description: >
  The loop of paper 7.6 (dynamic DDR, controller of eq 22 with K1 = 1, K2 = 4,
  KD1 = KD2 = 2, omni-directional damping; M = pi, I = pi/8, W = r = 1; start (0, -1),
  theta = pi/2) on the uniform field V = -x, whose direction never turns. Eq 53 drops
  the rotation term d/dt arg(-grad V); here it is zero, so Prop 5 (KD1 > K1, eq 55)
  applies as printed and Xi of eq 51 must not rise. On 7.6's centerline field the
  direction turns with y and Xi rises just after the start (that study's check fails
  honestly); this one is the counterpart that passes for the right reason.

field:
  type: formula
  V: "-x"
  gx: "1"
  gy: "0"

blocks:
  robot:
    model: ddr_dynamic
    parameters: {M: 3.141592653589793, I: 0.39269908169872414, r: 1.0, W: 1.0}
    start: {x: 0.0, y: -1.0, theta: 1.5707963267948966, v: 0.0, omega: 0.0}
  controller:
    model: sync_dynamic_ddr
    parameters: {K1: 1.0, K2: 4.0, KD1: 2.0, KD2: 2.0, eta_mode: omni, M: 3.141592653589793, I: 0.39269908169872414, r: 1.0, W: 1.0}
  guidance:
    field: field

connections:
  - robot.x -> guidance.x
  - robot.y -> guidance.y
  - robot.x -> controller.x
  - robot.y -> controller.y
  - robot.theta -> controller.theta
  - robot.v -> controller.v
  - robot.omega -> controller.omega
  - guidance.gx -> controller.gx
  - guidance.gy -> controller.gy
  - controller.T_R -> robot.T_R
  - controller.T_L -> robot.T_L

simulation:
  stop_time: 40.0
  step: 0.01
  fused: true
  quick: {stop_time: 30.0}

checks:
  - name: Xi non-increasing (eq 51, eq 55)
    claim: "Prop 5 (KD1 > K1): Xi = K1 M V + K2 I dtheta^2/2 + I omega^2/2 + M v^2/2 does not increase when the guidance direction is constant"
    measure: {type: lyapunov_increase, function: "controller.K1 * robot.M * guidance.V + 0.5 * controller.K2 * robot.I * controller.delta_theta**2 + 0.5 * robot.I * robot.omega**2 + 0.5 * robot.M * robot.v**2"}
    max: 1.0e-9
  - name: aligns with the field
    claim: "the heading converges to the field's direction"
    measure: {type: band, signal: robot.theta, after: 15.0}
    max: 1.0e-3
