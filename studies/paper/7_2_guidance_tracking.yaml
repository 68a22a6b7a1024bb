name: "7.2 guidance tracking (kinematic FSR)"
description: >
  Paper 7.2: a kinematic FSR tracks the centerline field of figure 22 ("move along the
  x-axis at a constant speed and maintain the centerline"), K1 = 1, K2 = 4, start (0, -1),
  theta = pi/2 (as in 7.1). The figure's field is not given numerically: we use
  V = -x + y^2/2, i.e. -grad V = (1, -y) (speed 1 along +x, unit pull to y = 0).
  Claims: y -> 0, the x speed becomes constant (1, the field's speed), the y speed -> 0.
  Found: all claims reproduced (|y| < 3e-8 after 10 s, x speed 1, y speed < 5e-8).

field:
  type: centerline
  speed: 1.0
  gain: 1.0

blocks:
  robot:
    model: fsr_kinematic
    parameters: {r: 1.0, L: 1.0}
    start: {x: 0.0, y: -1.0, theta: 1.5707963267948966}
  controller:
    model: sync_kinematic_fsr
    parameters: {K1: 1.0, K2: 4.0, r: 1.0, L: 1.0}
  guidance:
    field: field

connections:
  - robot.x -> guidance.x
  - robot.y -> guidance.y
  - robot.x -> controller.x
  - robot.y -> controller.y
  - robot.theta -> controller.theta
  - guidance.gx -> controller.gx
  - guidance.gy -> controller.gy
  - controller.omega_h -> robot.omega_h
  - controller.phi -> robot.phi

simulation:
  stop_time: 20.0
  step: 0.01
  fused: true
  quick: {stop_time: 12.0}

outputs:
  plots: [trajectory, position, motion, controls]

checks:
  - name: y tracks the centerline
    claim: "the trajectory converges to the desired trajectory (y -> 0)"
    measure: {type: band, signal: robot.y, after: 10.0}
    max: 0.01
  - name: x speed constant
    claim: "constant x-velocity (the field's speed, 1)"
    measure: {type: band, signal: "robot.v * cos(robot.theta)", center: 1.0, after: 10.0}
    max: 0.01
  - name: y speed vanishes
    claim: "zero y-velocity"
    measure: {type: band, signal: "robot.v * sin(robot.theta)", after: 10.0}
    max: 0.01
  - name: Xi non-increasing (eq 23)
    claim: "Prop 1: Xi = V + (delta theta)^2 / 2 does not increase along the run"
    measure: {type: lyapunov_increase, function: "guidance.V + controller.delta_theta**2 / 2"}
    max: 1.0e-6
