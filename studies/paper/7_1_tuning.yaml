name: "7.1 intuitive parameter tuning (kinematic FSR)"
description: >
  Paper 7.1: a kinematic FSR moves in free space from (0, -1), theta = pi/2, to a point
  target. The text says the target is (1, 0), figure 15's caption says (0, 1). We use
  (1, 0): from (0, -1) with heading pi/2 the target (0, 1) lies straight ahead
  (delta theta(0) = 0), and then, by Prop 2, the path is the straight planner path for
  any gains, so figure 16's spiral could not appear; (1, 0) gives delta theta(0) = -pi/4.
  Figure 15's field is not given. An HPF in free space around a point target is the
  harmonic point sink V = log|X - X_T|; we regularize it over a target disc of radius
  eps = 0.1 m (a tenth of the problem's unit length, like the target cell of a 0.1 m
  grid): V = log(|X - X_T|^2 + eps^2) / 2, so -grad V = (X_T - X) / (|X - X_T|^2 + eps^2).
  (The quadratic attractor V = |X - X_T|^2 / 2 is not harmonic; with it K1 = K2 = 4 only
  overshoots in y (0.087) and the heading turns through 5.8 rad, less than a full turn.)
  Found: Xi of eq 23 rises in both runs (by about 1.0 and 0.3) when the robot passes
  near the target, where the guidance direction arg(-grad V) turns fast: eq 24 drops the
  term d/dt arg(-grad V), so Prop 1's dXi/dt <= 0 does not hold for a point target.
  Base run K1 = 1, K2 = 4 (figures 19-21): converges without overshoot. Variant
  k1_4, K1 = K2 = 4 (figures 16-18): spirals in, the heading turning through more than a
  full turn and x and y crossing their target values and coming back.
  Found (full run): K1 = 1 reaches the target (0.001 m at 8 s) but passes it by about
  1 cm in x and y (0.0105 and 0.0115 m, so the 1 cm "no overshoot" checks fail by a
  hair); K1 = K2 = 4 spirals in (the heading turns through 91 rad, x and y overshoot by
  0.21 and 0.25 m) but still circles 5 cm from the target at 8 s (the check asks 1 cm).
  These depend on eps: with eps = 0.3 the K1 = 1 overshoot is 1 mm and K1 = 4 is within
  0.6 mm at 8 s (both pass); we keep the eps chosen before running, 0.1.
  Both point-target fields run: the sink (base, k1_4) and the quadratic attractor
  V = |X - X_T|^2 / 2 (variants quadratic, quadratic_k1_4). "Spirals" is checked without the
  field's speed profile: the net angle the robot's bearing from the target sweeps while
  farther than 5 cm from it (2 pi: one full turn around the target). Found: with the sink
  K1 = 4 winds 49.5 rad around the target (a spiral, figure 16), with the quadratic field
  1.8 rad (no spiral; it only overshoots in y by 0.087); K1 = 1 winds 0.37 and 0.22 rad
  (over-damped, figure 19) with either. So the paper's figures 16-21 resemble the sink, whose
  speed peaks (1/(2 eps) = 5 m/s) at 0.1 m from the target.
  Arrival (ours; see README "a sound arrival"): the controller's default arrival: vanishing
  weights s2 by sigma(|g|), which fades the heading command below |g| = g_arrive = 0.01 m/s;
  variants paper_arrival and quadratic_paper_arrival run eq 15 as printed. Checks over
  [8 s, end]: the robot stays within 0.05 m (a twentieth of L = 1 m), its heading turns
  less than pi (no spinning), and the controls' rates change sign at most once a second
  (no chatter). Found: with the quadratic field the vanishing law comes to rest
  (heading still within 1e-7 rad) while eq 15 as printed chatters at the target (the steering
  rate changes sign 23 times a second after 8 s, where |g| ~ 1e-6 meets the eps of the FSR
  inverse). With the sink neither law stops the spin: the robot overshoots by 1 cm and
  orbits the target at about 6 rad/s on a circle that shrinks at 0.36 /s. Near the sink
  -grad V ~ (X_T - X)/eps^2, a linear attractor of gain k = 1/eps^2; in polar coordinates
  about the target the heading error obeys psi' = -K2 psi + K1 k sin psi cos psi (README
  "Arrival needs a gentle sink"), so alignment is stable only if K2 > K1 k. Here K1 k = 100
  > K2 = 4: the heading loop settles at delta theta = -1.51 (50 sin(2 dtheta) = 4 dtheta)
  and the guidance is still strong (|g| ~ 1 at 1 cm), so a command that fades with |g|
  acts only once the orbit is below 0.1 mm (heading turns 41.5 rad after 8 s, 42.3 with
  eq 15 as printed). Variant gentle_sink (eps = 0.6, K1 k = 2.8 < 4) checks the criterion:
  it comes to rest 2e-6 m from the target with no heading turn after 8 s.
  Well-behaved controls (figures 18, 21): the rates of omega_h and phi change sign at most
  once a second. Prop 2 (eq 40): delta_m <= K1/K2 C_m |delta theta(0)| with C_m = max |grad V|
  along the path (eq 37): measured as the ratio delta_m / bound.

field:
  type: formula
  V: "0.5 * log((x - 1)**2 + y**2 + 0.1**2)"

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
  stop_time: 15.0
  step: 0.005
  fused: true
  quick: {stop_time: 10.0}

variants:
  k1_4:
    description: "K1 = K2 = 4 (figures 16-18)"
    parameters: {controller.K1: 4.0}
  quadratic:
    description: "the quadratic attractor V = |X - X_T|^2 / 2 (studies/fields/point_7_1.yaml), K1 = 1"
    fields: {field: ../fields/point_7_1.yaml}
  quadratic_k1_4:
    description: "the quadratic attractor, K1 = K2 = 4"
    fields: {field: ../fields/point_7_1.yaml}
    parameters: {controller.K1: 4.0}
  gentle_sink:
    description: "the sink with a core eps = 0.6 m (K1 / eps^2 = 2.8 < K2 = 4), K1 = 1"
    fields: {field: {type: formula, V: "0.5 * log((x - 1)**2 + y**2 + 0.6**2)"}}
  paper_arrival:
    description: "the sink, K1 = 1, eq 15 as printed at the target (arrival: paper)"
    parameters: {controller.arrival: paper}
  quadratic_paper_arrival:
    description: "the quadratic attractor, K1 = 1, eq 15 as printed at the target (arrival: paper)"
    fields: {field: ../fields/point_7_1.yaml}
    parameters: {controller.arrival: paper}

outputs:
  plots: [trajectory, position, motion, controls]
  figures:
    figure_16: {plot: trajectory, variant: k1_4, caption: "point-to-point trajectory, K1 = K2 = 4"}
    figure_17: {plot: position, variant: k1_4, caption: "x and y of figure 16"}
    figure_18: {plot: controls, variant: k1_4, caption: "control signals, K1 = K2 = 4"}
    figure_19: {plot: trajectory, caption: "trajectory, K1 = 1, K2 = 4"}
    figure_20: {plot: position, caption: "x and y of figure 19"}
    figure_21: {plot: controls, caption: "control signals of figure 19"}

metrics:
  heading_excursion: {type: band, signal: robot.theta, center: 1.5707963267948966}
  winding: {type: winding, robot: robot, point: [1.0, 0.0], outside: 0.05}
  x_overshoot: {type: overshoot, signal: robot.x, target: 1.0}
  y_overshoot: {type: overshoot, signal: robot.y, target: 0.0}
  distance_after_8s: {type: final_distance, position: robot, point: [1.0, 0.0], by: 8.0}
  heading_turn_after_8s: {type: total_variation, signal: robot.theta, after: 8.0}
  omega_after_8s: {type: band, signal: robot.omega, after: 8.0}
  omega_h_rate_sign_changes: {type: sign_changes, signal: controller.omega_h, rate: true, tolerance: 1.0e-3}
  phi_rate_sign_changes: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3}
  phi_rate_sign_changes_after_8s: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, after: 8.0}
  omega_h_total_variation: {type: total_variation, signal: controller.omega_h}
  phi_total_variation: {type: total_variation, signal: controller.phi}
  omega_h_peak_rate: {type: peak_rate, signal: controller.omega_h}
  phi_peak_rate: {type: peak_rate, signal: controller.phi}
  curvature_max: {type: path_curvature, robot: robot}
  eq40_ratio: {type: deviation_bound, robot: robot, controller: controller, guidance: guidance}

checks:
  - name: K1=1 reaches the target
    claim: "point-to-point motion: the robot converges to the target"
    measure: {type: final_distance, position: robot, point: [1.0, 0.0], by: 8.0}
    max: 0.01
  - name: K1=1 x without overshoot
    claim: "K1 = 1, K2 = 4: the oscillations disappear, an over-damped approach (figure 20)"
    measure: {type: overshoot, signal: robot.x, target: 1.0}
    max: 0.01
  - name: K1=1 y without overshoot
    claim: "K1 = 1, K2 = 4: over-damped (figure 20)"
    measure: {type: overshoot, signal: robot.y, target: 0.0}
    max: 0.01
  - name: K1=1 does not circle the target
    claim: "K1 = 1: the robot converges in a steady over-damped manner (figure 19): its bearing from the target sweeps less than pi"
    measure: {type: winding, robot: robot, point: [1.0, 0.0], outside: 0.05}
    max: 3.141592653589793
  - name: K1=4 reaches the target
    claim: "K1 = K2 = 4 still converges to the target"
    measure: {type: final_distance, position: robot, point: [1.0, 0.0], by: 8.0, variant: k1_4}
    max: 0.01
  - name: K1=4 spirals around the target
    claim: "K1 = K2 = 4: the robot spirals towards the target (figure 16): its bearing from the target sweeps a full turn (outside 5 cm)"
    measure: {type: winding, robot: robot, point: [1.0, 0.0], outside: 0.05, variant: k1_4}
    min: 6.283185307179586
  - name: K1=4 x overshoots
    claim: "K1 = K2 = 4: under-damped, x crosses its target value and comes back (figure 17)"
    measure: {type: overshoot, signal: robot.x, target: 1.0, variant: k1_4}
    min: 0.01
  - name: K1=4 y overshoots
    claim: "K1 = K2 = 4: y crosses its target value and comes back (figure 17)"
    measure: {type: overshoot, signal: robot.y, target: 0.0, variant: k1_4}
    min: 0.01
  - name: quadratic field, K1=4 spirals around the target
    claim: "the spiral of figure 16 with the quadratic attractor instead of the sink"
    measure: {type: winding, robot: robot, point: [1.0, 0.0], outside: 0.05, variant: quadratic_k1_4}
    min: 6.283185307179586
  - name: quadratic field, K1=1 does not circle the target
    claim: "the over-damped approach of figure 19 with the quadratic attractor"
    measure: {type: winding, robot: robot, point: [1.0, 0.0], outside: 0.05, variant: quadratic}
    max: 3.141592653589793
  - name: K1=1 control rates without chatter
    claim: "the well-behaved control signals of figure 21: each rate changes sign at most once a second"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3}
    max: 1.0
  - name: K1=1 wheel-speed rate without chatter
    claim: "the well-behaved control signals of figure 21 (omega_h)"
    measure: {type: sign_changes, signal: controller.omega_h, rate: true, tolerance: 1.0e-3}
    max: 1.0
  - name: K1=4 control rates without chatter
    claim: "the well-behaved control signal of figure 18 (phi)"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, variant: k1_4}
    max: 1.0
  - name: K1=4 wheel-speed rate without chatter
    claim: "the well-behaved control signal of figure 18 (omega_h)"
    measure: {type: sign_changes, signal: controller.omega_h, rate: true, tolerance: 1.0e-3, variant: k1_4}
    max: 1.0
  - name: K1=1 within Prop 2's bound (eq 40)
    claim: "eq 40: delta <= K1/K2 C_m |delta theta(0)| (ratio <= 1)"
    measure: {type: deviation_bound, robot: robot, controller: controller, guidance: guidance}
    max: 1.0
  - name: K1=4 within Prop 2's bound (eq 40)
    claim: "eq 40 for K1 = K2 = 4"
    measure: {type: deviation_bound, robot: robot, controller: controller, guidance: guidance, variant: k1_4}
    max: 1.0
  - name: K1=1 arrives and stays
    claim: "arrival (ours): within 0.05 m of the target over [8 s, end]"
    measure: {type: final_distance, position: robot, point: [1.0, 0.0], by: 8.0}
    max: 0.05
  - name: K1=1 does not spin at the target
    claim: "arrival (ours): the heading turns less than pi over [8 s, end]"
    measure: {type: total_variation, signal: robot.theta, after: 8.0}
    max: 3.141592653589793
  - name: K1=1 does not chatter at the target
    claim: "arrival (ours): the steering rate changes sign at most once a second over [8 s, end]"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, after: 8.0}
    max: 1.0
  - name: eq 15 as printed does not spin at the target
    claim: "arrival with the paper's eq 15 (variant paper_arrival): heading turn over [8 s, end] below pi"
    measure: {type: total_variation, signal: robot.theta, after: 8.0, variant: paper_arrival}
    max: 3.141592653589793
  - name: gentle sink (K2 > K1 / eps^2) arrives and stays
    claim: "arrival (ours), sink core eps = 0.6 m: within 0.01 m over [8 s, end] (README: arrival needs K2 > K1 k)"
    measure: {type: final_distance, position: robot, point: [1.0, 0.0], by: 8.0, variant: gentle_sink}
    max: 0.01
  - name: gentle sink comes to rest without spinning
    claim: "arrival (ours), sink core eps = 0.6 m: the heading turns less than 0.01 rad over [8 s, end]"
    measure: {type: total_variation, signal: robot.theta, after: 8.0, variant: gentle_sink}
    max: 0.01
  - name: quadratic field arrives and stays
    claim: "arrival (ours), quadratic attractor: within 0.05 m over [8 s, end]"
    measure: {type: final_distance, position: robot, point: [1.0, 0.0], by: 8.0, variant: quadratic}
    max: 0.05
  - name: quadratic field does not spin at the target
    claim: "arrival (ours), quadratic attractor: heading turn over [8 s, end] below pi"
    measure: {type: total_variation, signal: robot.theta, after: 8.0, variant: quadratic}
    max: 3.141592653589793
  - name: quadratic field does not chatter at the target
    claim: "arrival (ours), quadratic attractor: steering rate sign changes at most once a second over [8 s, end]"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, after: 8.0, variant: quadratic}
    max: 1.0
  - name: quadratic field, eq 15 as printed does not chatter at the target
    claim: "arrival with the paper's eq 15, quadratic attractor: steering rate sign changes at most once a second over [8 s, end]"
    measure: {type: sign_changes, signal: controller.phi, rate: true, tolerance: 1.0e-3, after: 8.0, variant: quadratic_paper_arrival}
    max: 1.0
  - name: Xi non-increasing (eq 23), K1=1
    claim: "Prop 1: Xi = V + (delta theta)^2 / 2 does not increase"
    measure: {type: lyapunov_increase, function: "guidance.V + controller.delta_theta**2 / 2"}
    max: 1.0e-6
  - name: Xi non-increasing (eq 23), K1=4
    claim: "Prop 1 for K1 = K2 = 4"
    measure: {type: lyapunov_increase, function: "guidance.V + controller.delta_theta**2 / 2", variant: k1_4}
    max: 1.0e-6
