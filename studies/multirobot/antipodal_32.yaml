name: antipodal swap, 32 kinematic DDRs, fixed sensing radius and 8 slots
description: >
  The antipodal swap of 32 kinematic DDRs on a circle of radius 19.1 m, each to its antipode
  (normalized guidance, 1 m/s, slowed within 1 m of the target). Each robot senses the
  others within a fixed 6 m and evaluates at most the 8 nearest (a neighbour search refilled
  every 0.5 s: cost per step linear in N). The yield factor (eq C5) brakes a robot's stream
  as the gap to a robot ahead closes, while source and circulation keep their strength, so
  the crowd at the centre turns into a roundabout instead of piling up. Safety radius 0.5 m.
robots:
  model: ddr_kinematic
  parameters: {r: 1.0, W: 1.0}
  controller: sync_kinematic_ddr
  controller_parameters: {K1: 1.0, K2: 4.0, r: 1.0, W: 1.0}
  target_field: {type: point, guidance: {mode: normalized, scale: 1.0, radius: 1.0}}
  conflict: {R: 0.5, margin: 0.25, sensing: 6.0, circulation: 1.0, source: 1.0, max_speed: 1.0,
             brake: 1.0, brake_range: 1.5, slots: 8, crowd: nearest}
  ring: {count: 32, radius: 19.098593171027442}
  arrive: {tolerance: 0.1, by: 90.0}
simulation:
  stop_time: 90.0
  step: 0.05
  fused: true
outputs:
  plots: [trajectory]
