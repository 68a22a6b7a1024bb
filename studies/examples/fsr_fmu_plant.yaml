name: "FSR plant as an FMI 2 co-simulation FMU (paper 7.2 loop)"
description: >
  The loop of paper 7.2 with the robot exported as an FMI 2 co-simulation FMU
  (fmus/fmi2_cs/fsr_kinematic.fmu, made by `cosim build-fmus`) and the controller and
  field native: the master steps it block by block (Gauss-Seidel), so fused is off.
  The same checks as 7.2 apply.

field:
  type: centerline
  speed: 1.0
  gain: 1.0

blocks:
  robot:
    fmu: ../../fmus/fmi2_cs/fsr_kinematic.fmu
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
  master: gauss_seidel
  fused: false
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
