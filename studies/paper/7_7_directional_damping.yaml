name: "7.7 dynamic DDR, directional damping"
description: >
  Paper 7.7: 7.6 repeated with directionally selective damping (eq 21 second choice,
  eta1 = 1 - cos(delta theta), eta2 = 1), all other parameters as in 7.6: K1 = 1, K2 = 4,
  KD1 = KD2 = 2, W = r = 1, M = 1 kg, I = 0.125 kg m^2 (our choice, as in 7.5), the
  centerline field V = -x + y^2/2, start (0, -1), theta = pi/2. Variant omni is 7.6.
  Claims: converges, clearly faster than 7.6; the paper reports the rate of convergence
  increased by almost a factor of three: checked as the ratio of the settling times of y
  (|y| <= 0.02) of the omni run to the directional run.
  Found: reproduced: y settles in 3.52 s against 10.37 s with omni damping, a ratio of
  2.95; the speed reaches the field's (1) within 3e-10.
  Xi of eq 51 rises by 1e-4 just after the start (converged in the step): the term
  K2 I delta theta d/dt arg(-grad V) that eq 53 drops (the field turns as y changes).

field:
  type: centerline
  speed: 1.0
  gain: 1.0

blocks:
  robot:
    model: ddr_dynamic
    parameters: {M: 1.0, I: 0.125, r: 1.0, W: 1.0}
    start: {x: 0.0, y: -1.0, theta: 1.5707963267948966, v: 0.0, omega: 0.0}
  controller:
    model: sync_dynamic_ddr
    parameters: {K1: 1.0, K2: 4.0, KD1: 2.0, KD2: 2.0, eta_mode: directional, M: 1.0, I: 0.125, r: 1.0, W: 1.0}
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

variants:
  omni:
    description: "omni-directional damping, eta1 = eta2 = 1 (paper 7.6)"
    parameters: {controller.eta_mode: omni}

metrics:
  y_settling: {type: settling_time, signal: robot.y, target: 0.0, tolerance: 0.02}

checks:
  - name: converges to the centerline
    claim: "directional damping: a well-behaved convergence (figures 40-41)"
    measure: {type: band, signal: robot.y, after: 25.0}
    max: 0.01
  - name: speed converges to the field's
    claim: "the robot's velocity synchronizes with the reference velocity (1 along x)"
    measure: {type: band, signal: "robot.v * cos(robot.theta)", center: 1.0, after: 25.0}
    max: 0.02
  - name: y settles
    claim: "a convergent (settling) response"
    measure: {type: settling_time, signal: robot.y, target: 0.0, tolerance: 0.02}
    max: 25.0
  - name: directional damping about 3x faster
    claim: "directional damping increases the rate of convergence by almost a factor of three"
    measure: {type: ratio, metric: y_settling, numerator: omni, denominator: base}
    min: 2.5
  - name: Xi non-increasing (eq 51)
    claim: "Prop 5 (KD1 > K1): Xi = K1 M V + K2 I dtheta^2/2 + I omega^2/2 + M v^2/2 does not increase (eq 55)"
    measure: {type: lyapunov_increase, function: "controller.K1 * robot.M * guidance.V + 0.5 * controller.K2 * robot.I * controller.delta_theta**2 + 0.5 * robot.I * robot.omega**2 + 0.5 * robot.M * robot.v**2"}
    max: 1.0e-6
