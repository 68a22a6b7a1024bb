name: "7.9 robustness, dynamic DDR: noise and saturation"
description: >
  Paper 7.9, the setting of 7.7 (directional damping, K1 = 1, K2 = 4, KD1 = KD2 = 2,
  W = r = 1, M = 1 kg, I = 0.125 kg m^2 our choice, centerline field V = -x + y^2/2,
  start (0, -1), theta = pi/2). Base: no disturbance (the reference). Variants: noise,
  uniform noise in (-0.5, 0.5) added to both torques (a new sample every 0.01 s, seed 5);
  sat85, both torques saturated to (-0.5, 0.5); sat95, saturated to (-0.15, 0.15).
  The paper calls (-0.5, 0.5) 85 % saturation against an unsaturated peak of 2.8 and
  (-0.15, 0.15) 95 %; the metric peak_torque reports our unsaturated peak, which differs
  (our M and I are a choice), so variants sat85_relative and sat95_relative also apply
  the percentages themselves, as limits C * peak of the unsaturated run (eq 58, C = 0.15
  and 0.05).
  Claims: noise has minimal impact; 85 % saturation still converges, a little slower;
  at 95 % the quality of the response changes abruptly (we check that its settling time
  is at least twice the reference's).
  Found (full run): our unsaturated peak torque is 0.89 N m (paper 2.8), so (-0.5, 0.5)
  is 44 % saturation and (-0.15, 0.15) 83 %. Noise: |y| stays up to 0.094 m after 30 s
  (the 0.05 m "minimal impact" check fails). (-0.5, 0.5): converges, settling 1.07 times
  slower. (-0.15, 0.15): converges, 1.70 times slower (the "degrades" check asks 2x and
  fails). eq 58 C = 0.15 (85 %): converges, 2.2 times slower; C = 0.05 (95 %): never
  settles (|y| up to 3.2 m after 30 s), the abrupt change the paper reports.

field:
  type: centerline
  speed: 1.0
  gain: 1.0

blocks:
  robot:
    model: ddr_dynamic
    parameters: {M: 1.0, I: 0.125, r: 1.0, W: 1.0}
    start: {x: 0.0, y: -1.0, theta: 1.5707963267948966, v: 0.0, omega: 0.0}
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
  stop_time: 60.0
  step: 0.01
  fused: true
  quick: {stop_time: 40.0}

variants:
  noise:
    description: "uniform torque noise in (-0.5, 0.5)"
    signals:
      noise: {type: uniform_noise, low: -0.5, high: 0.5, seed: 5, at: [robot.T_R, robot.T_L]}
  sat85:
    description: "torques saturated to (-0.5, 0.5), the paper's 85 %"
    signals:
      saturation: {type: saturation, lower: -0.5, upper: 0.5, at: [robot.T_R, robot.T_L]}
  sat95:
    description: "torques saturated to (-0.15, 0.15), the paper's 95 %"
    signals:
      saturation: {type: saturation, lower: -0.15, upper: 0.15, at: [robot.T_R, robot.T_L]}
  sat85_relative:
    description: "eq 58 relative saturation, C = 0.15 of our unsaturated peak (85 % saturation)"
    signals:
      saturation: {type: saturation, relative: 0.15, at: [robot.T_R, robot.T_L]}
  sat95_relative:
    description: "eq 58 relative saturation, C = 0.05 of our unsaturated peak (95 % saturation)"
    signals:
      saturation: {type: saturation, relative: 0.05, at: [robot.T_R, robot.T_L]}

metrics:
  y_settling: {type: settling_time, signal: robot.y, target: 0.0, tolerance: 0.02}
  peak_torque: {type: extreme, kind: max, signal: "max(abs(controller.T_R), abs(controller.T_L))"}
  late_y: {type: band, signal: robot.y, after: 30.0}

checks:
  - name: reference converges
    claim: "7.7's response (the reference for the disturbed runs)"
    measure: {type: band, signal: robot.y, after: 30.0}
    max: 0.01
  - name: noise has minimal impact
    claim: "with actuator noise (-0.5, 0.5) the impact on the response is minimal (figure 48)"
    measure: {type: band, signal: robot.y, after: 30.0, variant: noise}
    max: 0.05
  - name: 85 % saturation converges
    claim: "85 % saturation: other than slowing the response a little, negligible impact (figure 50)"
    measure: {type: band, signal: robot.y, after: 30.0, variant: sat85}
    max: 0.01
  - name: 85 % saturation is slower
    claim: "85 % saturation slows the response a little"
    measure: {type: ratio, metric: y_settling, numerator: sat85, denominator: base}
    min: 1.01  # strictly slower (1 % or more): 1.0 would also pass if saturation had no effect
  - name: 95 % saturation degrades
    claim: "an abrupt change in the quality of the response at 95 % saturation (figure 52)"
    measure: {type: ratio, metric: y_settling, numerator: sat95, denominator: base}
    min: 2.0
  - name: 85 % relative saturation converges
    claim: "85 % saturation (eq 58, C = 0.15): still converges"
    measure: {type: band, signal: robot.y, after: 30.0, variant: sat85_relative}
    max: 0.01
  - name: 95 % relative saturation degrades
    claim: "an abrupt change in the quality of the response at 95 % saturation (eq 58, C = 0.05)"
    measure: {type: ratio, metric: y_settling, numerator: sat95_relative, denominator: base}
    min: 2.0
