name: "moving target: a grid HPF re-solved in the loop"
description: >
  A kinematic DDR (sync_kinematic_ddr, K1 = 1, K2 = 4) chases a target that moves: a second
  kinematic DDR with constant wheel speeds (omega_R = 0.425, omega_L = 0.375 rad/s, r = W = 1 m)
  drives a circle of radius 8 m about (30, 25) at 0.4 m/s. The guidance is the Dirichlet HPF of
  the 50 x 50 m workspace at 1 m cells (the paper's 50 x 50 real-time grid) with the target as an
  input (`target: input`): the field block re-solves it from one factorization
  (cosim.fields.Replanner, a normalized Green's column) whenever the target enters a new cell,
  normalized guidance at 1 m/s slowed within 2 m of the moving target.
  Claims: the robot closes in on the moving target (it is 2.5 times faster) and then stays
  close behind it, and never enters an obstacle.

field:
  workspace:
    extent: [0, 50, 0, 50]
    resolution: 1.0
    start: [5.0, 5.0]
    target: [38.0, 25.0]          # the target's first position; the block's xt, yt inputs move it
    obstacles:
      - {type: rectangle, min: [15, 10], max: [18, 30]}
      - {type: circle, center: [25, 38], radius: 4}
      - {type: circle, center: [30, 12], radius: 3}
  solver: {method: dirichlet}
  guidance: {mode: normalized, scale: 1.0, radius: 2.0}

blocks:
  robot:
    model: ddr_kinematic
    parameters: {r: 1.0, W: 1.0}
    start: {x: 5.0, y: 5.0, theta: 0.0}
  controller:
    model: sync_kinematic_ddr
    parameters: {K1: 1.0, K2: 4.0, r: 1.0, W: 1.0}
  target:
    model: ddr_kinematic
    parameters: {r: 1.0, W: 1.0}
    start: {x: 38.0, y: 25.0, theta: 1.5707963267948966}
    inputs: {omega_R: 0.425, omega_L: 0.375}   # v = 0.4 m/s, omega = 0.05 rad/s: a circle of radius 8 m
  guidance:
    field: field
    target: input                 # inputs xt, yt: the field is re-solved as the target moves

connections:
  - robot.x -> guidance.x
  - robot.y -> guidance.y
  - target.x -> guidance.xt
  - target.y -> guidance.yt
  - robot.x -> controller.x
  - robot.y -> controller.y
  - robot.theta -> controller.theta
  - guidance.gx -> controller.gx
  - guidance.gy -> controller.gy
  - controller.omega_R -> robot.omega_R
  - controller.omega_L -> robot.omega_L

simulation:
  stop_time: 150.0
  step: 0.02
  fused: false                    # the moving-target field block runs in the block-by-block master
  quick: {stop_time: 100.0}

outputs:
  plots: [trajectory, position]

metrics:
  distance_start: {type: extreme, kind: max, signal: "sqrt((robot.x - target.x)**2 + (robot.y - target.y)**2)", until: 0.1}
  distance_after_80s: {type: extreme, kind: max, signal: "sqrt((robot.x - target.x)**2 + (robot.y - target.y)**2)", after: 80.0}
  closest: {type: min_distance, between: [robot, target]}

checks:
  - name: closes in on the moving target
    claim: "the robot, 2.5 times faster, catches up with the target: within 3 m of it over [80 s, end] (it starts 38.6 m away)"
    measure: {type: extreme, kind: max, signal: "sqrt((robot.x - target.x)**2 + (robot.y - target.y)**2)", after: 80.0}
    max: 3.0
  - name: does not run into the target
    claim: "the guidance slows within 2 m of the moving target: the robot stays at least 0.3 m away"
    measure: {type: min_distance, between: [robot, target]}
    min: 0.3
  - name: never inside an obstacle
    claim: "obstacle-free motion while the field changes"
    measure: {type: obstacle_samples, robot: robot}
    max: 0
