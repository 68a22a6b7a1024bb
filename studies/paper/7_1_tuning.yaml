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

metrics:
  heading_excursion: {type: band, signal: robot.theta, center: 1.5707963267948966}
  x_overshoot: {type: overshoot, signal: robot.x, target: 1.0}
  y_overshoot: {type: overshoot, signal: robot.y, target: 0.0}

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
  - name: K1=4 reaches the target
    claim: "K1 = K2 = 4 still converges to the target"
    measure: {type: final_distance, position: robot, point: [1.0, 0.0], by: 8.0, variant: k1_4}
    max: 0.01
  - name: K1=4 heading turns more than a full turn
    claim: "K1 = K2 = 4: the robot spirals towards the target (figure 16)"
    measure: {type: band, signal: robot.theta, center: 1.5707963267948966, variant: k1_4}
    min: 6.283185307179586
  - name: K1=4 x overshoots
    claim: "K1 = K2 = 4: under-damped, x crosses its target value and comes back (figure 17)"
    measure: {type: overshoot, signal: robot.x, target: 1.0, variant: k1_4}
    min: 0.01
  - name: K1=4 y overshoots
    claim: "K1 = K2 = 4: y crosses its target value and comes back (figure 17)"
    measure: {type: overshoot, signal: robot.y, target: 0.0, variant: k1_4}
    min: 0.01
  - name: Xi non-increasing (eq 23), K1=1
    claim: "Prop 1: Xi = V + (delta theta)^2 / 2 does not increase"
    measure: {type: lyapunov_increase, function: "guidance.V + controller.delta_theta**2 / 2"}
    max: 1.0e-6
  - name: Xi non-increasing (eq 23), K1=4
    claim: "Prop 1 for K1 = K2 = 4"
    measure: {type: lyapunov_increase, function: "guidance.V + controller.delta_theta**2 / 2", variant: k1_4}
    max: 1.0e-6
