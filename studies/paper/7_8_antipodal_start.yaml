name: "7.8 motion with antipodal guidance (dynamic DDR)"
description: >
  Paper 7.8: 7.7 repeated (directional damping, K1 = 1, K2 = 4, KD1 = KD2 = 2, W = r = 1,
  M = 1 kg, I = 0.125 kg m^2 our choice, centerline field V = -x + y^2/2, start (0, -1))
  with theta(0) = -pi/2, against the guidance (-grad V at (0, -1) is (1, 1), at
  45 degrees, so the heading starts 135 degrees away from it; the field's far-field
  direction +x is 90 degrees away).
  Claims: the robot backs (negative tangential velocity) while turning, then moves in
  accordance with the guidance field (on the centerline at the field's speed).
  Found: reproduced: v < 0 for 0.72 s, then |y| < 7e-5 and |delta theta| < 8e-5 after
  25 s at v = 1.
  Xi of eq 51 does not increase along this run.

field:
  type: centerline
  speed: 1.0
  gain: 1.0

blocks:
  robot:
    model: ddr_dynamic
    parameters: {M: 1.0, I: 0.125, r: 1.0, W: 1.0}
    start: {x: 0.0, y: -1.0, theta: -1.5707963267948966, v: 0.0, omega: 0.0}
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

checks:
  - name: the robot backs
    claim: "the natural maneuver of backing (negative tangential velocity, figure 46)"
    measure: {type: sign_time, signal: robot.v, sign: negative, tolerance: 0.01}
    min: 0.2
  - name: then tracks the centerline
    claim: "a steady state motion in accordance with the guidance field"
    measure: {type: band, signal: robot.y, after: 25.0}
    max: 0.01
  - name: heading in phase with the guidance
    claim: "the orientation becomes in phase with the guidance"
    measure: {type: band, signal: controller.delta_theta, after: 25.0}
    max: 0.01
  - name: moving forward at the field's speed
    claim: "steady motion along the field: v -> 1"
    measure: {type: band, signal: robot.v, center: 1.0, after: 25.0}
    max: 0.02
  - name: Xi non-increasing (eq 51)
    claim: "Prop 5 (KD1 > K1): Xi = K1 M V + K2 I dtheta^2/2 + I omega^2/2 + M v^2/2 does not increase (eq 55)"
    measure: {type: lyapunov_increase, function: "controller.K1 * robot.M * guidance.V + 0.5 * controller.K2 * robot.I * controller.delta_theta**2 + 0.5 * robot.I * robot.omega**2 + 0.5 * robot.M * robot.v**2"}
    max: 1.0e-6
