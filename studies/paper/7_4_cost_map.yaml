name: "7.4 navigating a cost map (kinematic FSR, gamma-harmonic field)"
description: >
  Paper 7.4: the FSR and controller of 7.2 (K1 = 1, K2 = 4, r = L = 1) navigate an
  environment described by a fitness (uncertainty) map with the gamma-harmonic field of
  eq 6. Figure 31's map is not given: we use the field helper's smooth fitness map
  studies/fields/costmap.yaml (50 x 50 m, start (5, 5), target (45, 45), one forbidden
  region gamma = 0; guidance = the normalized direction of -grad V at speed 1).
  The initial heading is aligned with the field: theta(0) = arg(-grad V(5, 5)) = -2.4823
  rad (computed from that field; the first check fails if the field changes and the
  heading is no longer aligned).
  Claims: the robot's path and the planner's path are almost identical; the path moves
  mainly through bright (better-than-average) cells rather than along the straight line.
  Found: the robot never enters the forbidden region, reaches the target (0.38 m at
  120 s) and its path's mean fitness beats the straight line's by 0.08; but its path is
  not almost identical to the planner's: delta_m = 3.2 m (bound 0.5 m), where the
  planner path turns sharply near the map's left edge and the robot (K2 = 4, speed 1)
  cuts the corner; the aligned start only makes delta theta(0) = 0 (Prop 2 assumes a
  uniform field direction, which this field is not).

field: ../fields/costmap.yaml

blocks:
  robot:
    model: fsr_kinematic
    parameters: {r: 1.0, L: 1.0}
    start: {x: 5.0, y: 5.0, theta: -2.4823}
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
  stop_time: 120.0
  step: 0.02
  fused: true
  quick: {stop_time: 110.0}

checks:
  - name: initial heading aligned with the field
    claim: "the initial orientation is aligned with the planner's trajectory"
    measure: {type: extreme, kind: max, signal: "abs(controller.delta_theta)", until: 0.0}
    max: 0.01
  - name: path close to the planner's path
    claim: "the robot's path and the GHPF planner path are almost identical (figure 33)"
    measure: {type: path_deviation, robot: robot}
    max: 0.5
  - name: path through better-than-average cells
    claim: "instead of the straight line, the trajectory moves mainly in bright areas"
    measure: {type: path_fitness_gain, robot: robot, target: [45.0, 45.0]}
    min: 0.0
  - name: reaches the target
    claim: "the robot reaches the target"
    measure: {type: final_distance, position: robot, point: [45.0, 45.0]}
    max: 0.5
  - name: never in a forbidden region
    claim: "definite threat regions (gamma = 0) are avoided"
    measure: {type: obstacle_samples, robot: robot}
    max: 0
