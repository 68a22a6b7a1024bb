name: "7.11 two FSR robots with opposite centerline fields"
description: >
  Paper 7.11: two kinematic FSRs with the controller of 7.2 (K1 = 1, K2 = 4). Robot 1
  follows the centerline field of figure 22 (V = -x + y^2/2, along +x), robot 2 the
  same field driving motion along -x (V = x + y^2/2). Starts (-8, -1, pi/2) and
  (8, 1, -pi/2). The paper resolves the conflict with the vector-harmonic field of its
  reference [69]; that multi-robot field does not exist in this toolkit yet, so each robot
  here sees only its own guidance field and the two centerlines coincide: both robots
  converge to y = 0 heading at each other. The conflict-free check (the robots stay at
  least 1 m apart, the robots' width W = 1) is expected to fail until the conflict
  resolving field lands; each robot's own tracking is checked too.
  Found: as expected the robots meet head on (minimum distance 0.006 m); each tracks its
  own centerline (|y| < 1e-9 after 12 s).

fields:
  east: {type: centerline, speed: 1.0, gain: 1.0, direction: 1}
  west: {type: centerline, speed: 1.0, gain: 1.0, direction: -1}

blocks:
  robot1:
    model: fsr_kinematic
    parameters: {r: 1.0, L: 1.0}
    start: {x: -8.0, y: -1.0, theta: 1.5707963267948966}
  controller1:
    model: sync_kinematic_fsr
    parameters: {K1: 1.0, K2: 4.0, r: 1.0, L: 1.0}
  guidance1:
    field: east
  robot2:
    model: fsr_kinematic
    parameters: {r: 1.0, L: 1.0}
    start: {x: 8.0, y: 1.0, theta: -1.5707963267948966}
  controller2:
    model: sync_kinematic_fsr
    parameters: {K1: 1.0, K2: 4.0, r: 1.0, L: 1.0}
  guidance2:
    field: west

connections:
  - robot1.x -> guidance1.x
  - robot1.y -> guidance1.y
  - robot1.x -> controller1.x
  - robot1.y -> controller1.y
  - robot1.theta -> controller1.theta
  - guidance1.gx -> controller1.gx
  - guidance1.gy -> controller1.gy
  - controller1.omega_h -> robot1.omega_h
  - controller1.phi -> robot1.phi
  - robot2.x -> guidance2.x
  - robot2.y -> guidance2.y
  - robot2.x -> controller2.x
  - robot2.y -> controller2.y
  - robot2.theta -> controller2.theta
  - guidance2.gx -> controller2.gx
  - guidance2.gy -> controller2.gy
  - controller2.omega_h -> robot2.omega_h
  - controller2.phi -> robot2.phi

simulation:
  stop_time: 20.0
  step: 0.01
  fused: true
  quick: {stop_time: 16.0}

outputs:
  plots: [trajectory, position, motion, controls, distance]

checks:
  - name: conflict-free
    claim: "the robots share the space in a conflict-free manner (figures 60-61)"
    measure: {type: min_distance, between: [robot1, robot2]}
    min: 1.0
  - name: robot 1 tracks its field
    claim: "each robot enforces the behavior encoded in its guidance field"
    measure: {type: band, signal: robot1.y, after: 12.0}
    max: 0.01
  - name: robot 2 tracks its field
    claim: "each robot enforces the behavior encoded in its guidance field"
    measure: {type: band, signal: robot2.y, after: 12.0}
    max: 0.01
