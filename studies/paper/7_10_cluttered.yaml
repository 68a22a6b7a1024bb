name: "7.10 dynamic DDR in a cluttered environment"
description: >
  Paper 7.10: the dynamic DDR with the controller of 7.7 (directional damping, K1 = 1,
  K2 = 4, KD1 = KD2 = 2, W = r = 1; M = 1 kg, I = 0.125 kg m^2 our choice) moves from
  (10, 10), theta = 0, to (40, 40) through an HPF. Figures 54 and 58 are not given
  numerically: we use the field helper's workspaces studies/fields/cluttered_7_10.yaml
  and cluttered_7_10_complex.yaml (50 x 50 m, Dirichlet HPF, guidance the normalized
  direction of -grad V at speed 1, slowed within 2 m of the target).
  Variants: saturated, torques limited to +-T_m = C max(max_t |T_R|, max_t |T_L|) of the
  unsaturated run with C = 0.002 (eq 58, the paper's 99.8 %); complex, the second
  environment.
  Claims: the robot's path almost coincides with the HPF path and never enters an
  obstacle; with C = 0.002 it still reaches the target along nearly the same path; the
  second environment also works (its path is longer: that run lasts 140 s). "Almost identical" is checked as delta_m <= 0.5 m (1 %
  of the workspace).
  Found (full run): base and complex environments reproduced (6 mm from the target,
  delta_m 0.24 and 0.34 m, never in an obstacle). Arrival (ours, README "a sound
  arrival"): the heading command is off once |g| <= g_arrive / 2, so the robot comes to
  rest 6 mm from the target (|omega| <= 3e-10 rad/s and |v| <= 4e-5 m/s over [75 s, end],
  eq 57); with eq 19 as printed (variant paper_arrival) it spins at up to 3.2 rad/s at the
  target. The unsaturated peak torque is 0.80 N m (paper 0.103 N m), so C = 0.002 limits
  the torques to 0.0016 N m, at most 0.003 m/s^2 for the 1 kg robot: it cannot turn in
  time, is 44 m from the target after 75 s (delta_m 2.9 m) and drifts into an obstacle (150
  samples inside). Other C: C = 0.2 leaves the run unaffected (0.012 m after 75 s,
  delta_m 0.27 m), C = 0.05 degrades it (4.2 m from the target after 75 s, delta_m 4.2 m),
  so in our model the breakdown comes between 80 % and 95 % saturation (the sweep: 82-87 %), not beyond 99.8 %
  (studies/paper/7_10_saturation_sweep.yaml maps it).
  Prop 5's Xi is not checked here: the guidance is the normalized direction of -grad V,
  not -grad V, so V is not the potential of the guidance the controller follows.

field: ../fields/cluttered_7_10.yaml

blocks:
  robot:
    model: ddr_dynamic
    parameters: {M: 1.0, I: 0.125, r: 1.0, W: 1.0}
    start: {x: 10.0, y: 10.0, theta: 0.0, v: 0.0, omega: 0.0}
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
  stop_time: 100.0
  step: 0.02
  fused: true
  quick: {stop_time: 80.0}

variants:
  saturated:
    description: "eq 58 torque saturation, C = 0.002"
    signals:
      saturation: {type: saturation, relative: 0.002, at: [robot.T_R, robot.T_L]}
  saturated_c0.2:
    description: "eq 58 torque saturation, C = 0.2 (80 %)"
    signals:
      saturation: {type: saturation, relative: 0.2, at: [robot.T_R, robot.T_L]}
  saturated_c0.05:
    description: "eq 58 torque saturation, C = 0.05 (95 %)"
    signals:
      saturation: {type: saturation, relative: 0.05, at: [robot.T_R, robot.T_L]}
  paper_arrival:
    description: "eq 19 as printed at the target (arrival: paper)"
    parameters: {controller.arrival: paper}
  complex:
    description: "the second, more complex environment (figure 58)"
    fields:
      field: ../fields/cluttered_7_10_complex.yaml
    simulation: {stop_time: 140.0, quick: {stop_time: 130.0}}

outputs:
  plots: [trajectory, position, motion, controls]
  figures:
    figure_55: {plot: trajectory, caption: "trajectory of the dynamic DDR (HPF planner dotted)"}
    figure_56: {plot: controls, caption: "control torques of figure 55"}
    figure_57: {plot: variants, variants: [base, saturated_c0.2, saturated_c0.05, saturated], caption: "xy trajectories with eq 58 actuator saturation C = 1, 0.2, 0.05, 0.002"}
    figure_59: {plot: trajectory, variant: complex, caption: "trajectory in the second environment (figure 58)"}

metrics:
  T_R_sign_changes: {type: sign_changes, signal: controller.T_R, tolerance: 1.0e-3}
  T_R_rate_sign_changes: {type: sign_changes, signal: controller.T_R, rate: true, tolerance: 1.0e-3}
  T_R_total_variation: {type: total_variation, signal: controller.T_R}
  T_R_peak_rate: {type: peak_rate, signal: controller.T_R}
  T_L_sign_changes: {type: sign_changes, signal: controller.T_L, tolerance: 1.0e-3}
  T_L_rate_sign_changes: {type: sign_changes, signal: controller.T_L, rate: true, tolerance: 1.0e-3}
  T_L_total_variation: {type: total_variation, signal: controller.T_L}
  T_L_peak_rate: {type: peak_rate, signal: controller.T_L}
  curvature_max: {type: path_curvature, robot: robot}
  curvature_sign_changes: {type: path_curvature, robot: robot, statistic: sign_changes, tolerance: 0.1}
  distance_after_75s: {type: final_distance, position: robot, point: [40.0, 40.0], by: 75.0}
  omega_after_75s: {type: band, signal: robot.omega, after: 75.0}
  v_after_75s: {type: band, signal: robot.v, after: 75.0}
  peak_torque_before_60s: {type: extreme, kind: max, signal: "max(abs(controller.T_R), abs(controller.T_L))", until: 60.0}
  peak_torque: {type: extreme, kind: max, signal: "max(abs(controller.T_R), abs(controller.T_L))"}
  delta_m: {type: path_deviation, robot: robot}

checks:
  - name: reaches the target
    claim: "point-to-point motion to (40, 40)"
    measure: {type: final_distance, position: robot, point: [40.0, 40.0]}
    max: 0.5
  - name: path almost coincides with the HPF path
    claim: "the HPF trajectory and the robot's trajectory are almost identical (figure 55)"
    measure: {type: path_deviation, robot: robot}
    max: 0.5
  - name: never inside an obstacle
    claim: "obstacle-free motion"
    measure: {type: obstacle_samples, robot: robot}
    max: 0
  - name: saturated (C = 0.002) reaches the target
    claim: "the trajectory is virtually unaffected up to 99.8 % saturation (figure 57)"
    measure: {type: final_distance, position: robot, point: [40.0, 40.0], variant: saturated}
    max: 0.5
  - name: saturated path almost coincides with the HPF path
    claim: "virtually unaffected trajectory at C = 0.002"
    measure: {type: path_deviation, robot: robot, variant: saturated}
    max: 0.5
  - name: saturated never inside an obstacle
    claim: "obstacle-free motion under saturation"
    measure: {type: obstacle_samples, robot: robot, variant: saturated}
    max: 0
  - name: complex environment reaches the target
    claim: "a well-behaved response in the second environment (figure 59)"
    measure: {type: final_distance, position: robot, point: [40.0, 40.0], variant: complex}
    max: 0.5
  - name: complex environment follows the HPF path
    claim: "the robot follows the guidance in the second environment"
    measure: {type: path_deviation, robot: robot, variant: complex}
    max: 0.5
  - name: complex environment never inside an obstacle
    claim: "obstacle-free motion in the second environment"
    measure: {type: obstacle_samples, robot: robot, variant: complex}
    max: 0
  - name: T_R rate without chatter
    claim: "well-behaved control signals (figure 56): the rate of T_R changes sign at most once a second"
    measure: {type: sign_changes, signal: controller.T_R, rate: true, tolerance: 1.0e-3}
    max: 1.0
  - name: T_L rate without chatter
    claim: "well-behaved control signals (figure 56): the rate of T_L changes sign at most once a second"
    measure: {type: sign_changes, signal: controller.T_L, rate: true, tolerance: 1.0e-3}
    max: 1.0
  - name: arrives and stays
    claim: "arrival (ours): within 0.05 m of the target (40, 40) over [75 s, end]"
    measure: {type: final_distance, position: robot, point: [40.0, 40.0], by: 75.0}
    max: 0.05
  - name: comes to rest (eq 57)
    claim: "eq 57: omega -> 0 at the target; |omega| <= 0.01 rad/s over [75 s, end]"
    measure: {type: band, signal: robot.omega, after: 75.0}
    max: 0.01
  - name: stops at the target (eq 57)
    claim: "eq 57: v -> 0 at the target; |v| <= 0.01 m/s over [75 s, end]"
    measure: {type: band, signal: robot.v, after: 75.0}
    max: 0.01
  - name: eq 19 as printed comes to rest (eq 57)
    claim: "eq 57 with the paper's eq 19 at the target (variant paper_arrival): |omega| <= 0.01 rad/s over [75 s, end]"
    measure: {type: band, signal: robot.omega, after: 75.0, variant: paper_arrival}
    max: 0.01
