name: "7.4 navigating a cost map (kinematic FSR, gamma-harmonic field)"
description: >
  Paper 7.4: the FSR and controller of 7.2 (K1 = 1, K2 = 4, r = L = 1) navigate an
  environment described by a fitness (uncertainty) map with the gamma-harmonic field of
  eq 6. Figure 31's map is not given, but the paper says it is not smooth: we use
  studies/fields/costmap_regions.yaml, the field helper's fitness map quantized to four
  piecewise-constant levels with sharp edges and 20 % cell noise (50 x 50 m, source X_S =
  (5, 5), target (45, 45), one forbidden region gamma = 0; guidance = the normalized
  direction of -grad V at speed 1); variant smooth_map runs the smooth map costmap.yaml.
  Start: X_S is the source point of eq 6, where -grad V has no defined direction (the
  interpolated gradient there depends on X_S's offset from its cell centre (5.25, 5.25):
  arg(-grad V) = -2.48 rad at (5, 5), -0.63 at (5.5, 5), 2.23 at (5, 5.5)). Started at
  X_S with theta(0) = -2.4823, the "aligned" robot pointed away from the target and the
  planner's path (which starts from the robot) first ran back to x = 1.4 before turning;
  the robot cut that corner and delta_m was 3.2 m. So the robot (and with it the
  planner's path) starts two cells from X_S along the field's flow, at (6, 6), where the
  field is well defined, with theta(0) = arg(-grad V(6, 6)) = 0.8829 rad (0.8930 on the smooth
  map; computed from that field; the first check fails if the field changes and the heading is no longer
  aligned).
  Claims: the robot's path and the planner's path are almost identical; the path moves
  mainly through bright (better-than-average) cells rather than along the straight line.
  Found (120 s): delta_m = 0.33 m (bound 0.5 m), the path's mean fitness beats the
  straight line's by 0.34, both the robot's and the planner's paths are smooth (0.08
  curvature sign changes per metre, bound 0.5) despite the sharp edges, the controls'
  rates change sign at most 0.54 times a second, the robot never enters the forbidden
  region, and it arrives at the exact target and stays (6.5e-10 m over [100 s, end]; 2.3e-13
  m with eq 15 as printed) without spinning or chattering.

field: ../fields/costmap_regions.yaml

blocks:
  robot:
    model: fsr_kinematic
    parameters: {r: 1.0, L: 1.0}
    start: {x: 6.0, y: 6.0, theta: 0.8829}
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

variants:
  smooth_map:
    description: "the smooth fitness map studies/fields/costmap.yaml (theta(0) = arg(-grad V(6, 6)) there)"
    fields: {field: ../fields/costmap.yaml}
    start: {robot.theta: 0.8930}
  paper_arrival:
    description: "eq 15 as printed at the target (arrival: paper)"
    parameters: {controller.arrival: paper}

outputs:
  plots: [trajectory, position, motion, controls]
  figures:
    figure_33: {plot: trajectory, caption: "FSR robot navigating the non-smooth fitness map (GHPF planner dotted)"}

metrics:
  omega_h_sign_changes: {type: sign_changes, signal: controller.omega_h, tolerance: 1.0e-3}
  omega_h_rate_sign_changes: {type: sign_changes, signal: controller.omega_h, rate: true, tolerance: 1.0e-3}
  omega_h_total_variation: {type: total_variation, signal: controller.omega_h}
  omega_h_peak_rate: {type: peak_rate, signal: controller.omega_h}
  phi_sign_changes: {type: sign_changes, signal: controller.phi, tolerance: 1.0e-3}
  phi_rate_sign_changes: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3}
  phi_total_variation: {type: total_variation, signal: controller.phi}
  phi_peak_rate: {type: peak_rate, signal: controller.phi}
  curvature_max: {type: path_curvature, robot: robot}
  curvature_sign_changes: {type: path_curvature, robot: robot, statistic: sign_changes, tolerance: 0.1}
  planner_curvature_max: {type: path_curvature, robot: robot, path: planner}
  planner_curvature_sign_changes: {type: path_curvature, robot: robot, path: planner, statistic: sign_changes, tolerance: 0.1}
  distance_after_100s: {type: final_distance, position: robot, point: [45.0, 45.0], by: 100.0}
  heading_turn_after_100s: {type: total_variation, signal: robot.theta, after: 100.0}
  phi_rate_sign_changes_after_100s: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, after: 100.0}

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
  - name: robot path smooth
    claim: "despite the non-smooth fitness map the robot's path is smooth (figure 33): the path's curvature (every 0.1 m) changes sign at most once per 2 m (dead band 0.1 1/m)"
    measure: {type: path_curvature, robot: robot, statistic: sign_changes, tolerance: 0.1}
    max: 0.5
  - name: planner path smooth
    claim: "despite the non-smooth fitness map the GHPF planner's path is smooth (figure 33): its curvature (every 0.1 m) changes sign at most once per 2 m (dead band 0.1 1/m)"
    measure: {type: path_curvature, robot: robot, path: planner, statistic: sign_changes, tolerance: 0.1}
    max: 0.5
  - name: omega_h rate without chatter
    claim: "well-behaved control signals (figure 33): the rate of omega_h changes sign at most once a second"
    measure: {type: sign_changes, signal: controller.omega_h, rate: true, tolerance: 1.0e-3}
    max: 1.0
  - name: phi rate without chatter
    claim: "well-behaved control signals (figure 33): the rate of phi changes sign at most once a second"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3}
    max: 1.0
  - name: arrives and stays
    claim: "arrival (ours): within 0.05 m of the target over [100 s, end]"
    measure: {type: final_distance, position: robot, point: [45.0, 45.0], by: 100.0}
    max: 0.05
  - name: does not spin at the target
    claim: "arrival (ours): the heading turns less than pi over [100 s, end]"
    measure: {type: total_variation, signal: robot.theta, after: 100.0}
    max: 3.141592653589793
  - name: does not chatter at the target
    claim: "arrival (ours): the steering rate changes sign at most once a second over [100 s, end]"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, after: 100.0}
    max: 1.0
  - name: eq 15 as printed arrives and stays
    claim: "arrival with the paper's eq 15 (variant paper_arrival): within 0.05 m over [100 s, end]"
    measure: {type: final_distance, position: robot, point: [45.0, 45.0], by: 100.0, variant: paper_arrival}
    max: 0.05
  - name: eq 15 as printed does not chatter at the target
    claim: "arrival with the paper's eq 15: steering rate sign changes at most once a second over [100 s, end]"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, after: 100.0, variant: paper_arrival}
    max: 1.0
