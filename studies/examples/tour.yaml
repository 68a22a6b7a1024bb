name: "tour of the study format"
description: >
  The loop of paper 7.2 (kinematic FSR, centerline field) with actuator noise and
  saturation, a variant with a smaller K1, a metric compared between the two runs, and
  a few checks.

field:                          # one field named "field" (or `fields:` with several names)
  type: centerline              # cosim.fields: point, centerline, formula or a grid workspace
  speed: 1.0
  gain: 1.0

blocks:
  robot:
    model: fsr_kinematic        # a registered model (`cosim models`), or `fmu: path.fmu`
    parameters: {r: 1.0, L: 1.0}
    start: {x: 0.0, y: -1.0, theta: 1.5707963267948966}
  controller:
    model: sync_kinematic_fsr
    parameters: {K1: 1.0, K2: 4.0}
  guidance:
    field: field                # a field block: inputs x, y; outputs V, gx, gy = -grad V

connections:                    # source output -> destination input
  - robot.x -> guidance.x
  - robot.y -> guidance.y
  - robot.x -> controller.x
  - robot.y -> controller.y
  - robot.theta -> controller.theta
  - guidance.gx -> controller.gx
  - guidance.gy -> controller.gy
  - controller.omega_h -> robot.omega_h
  - controller.phi -> robot.phi

signals:                        # inserted in front of the inputs in `at`, in this order
  noise: {type: uniform_noise, low: -0.1, high: 0.1, seed: 1, at: [robot.omega_h, robot.phi]}
  saturation: {type: saturation, relative: 0.9, at: [robot.omega_h]}   # +-0.9 max|u| of the run without it (eq 58)

simulation:
  stop_time: 20.0
  step: 0.01                    # communication step
  master: jacobi                # jacobi | gauss_seidel | variable
  fused: true                   # the whole loop as one CasADi function (native blocks only)
  quick: {stop_time: 15.0}      # `cosim run --quick`

outputs:
  plots: [trajectory, position, motion, controls]

variants:                       # the same study with changes; the study itself is "base"
  slow:
    parameters: {controller.K1: 0.5}
    signals: {noise: null}      # remove a signal (or give a new spec to replace it)

metrics:                        # measured on every run, reported in summary.json
  settling: {type: settling_time, signal: robot.y, target: 0.0, tolerance: 0.05}

checks:
  - name: tracks the centerline
    claim: "y -> 0 (paper 7.2)"
    measure: {type: band, signal: robot.y, after: 10.0}
    max: 0.05
  - name: x speed near the field's
    measure: {type: band, signal: "robot.v * cos(robot.theta)", center: 1.0, after: 10.0}
    max: 0.15
  - name: smaller K1 settles slower
    measure: {type: ratio, metric: settling, numerator: slow, denominator: base}
    min: 1.0
