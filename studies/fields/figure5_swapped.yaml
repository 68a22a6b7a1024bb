# Paper figure 5 with start and target exchanged: moving -x in the upper half is against
# Lambda, so the planner goes round through the lower half (eq 4-5).
name: figure5_swapped
workspace:
  extent: [0, 20, 0, 10]
  resolution: 0.1
  start: [15, 7.5]
  target: [5, 7.5]
  obstacles:
    - {type: segment, start: [3, 5], end: [17, 5], width: 0.3}
solver:
  method: directional
  directional:
    sigma_f: 1.0
    sigma_b: 0.01
    regions:
      - {region: {type: rectangle, min: [3, 5], max: [17, 10]}, direction: [1, 0]}
      - {region: {type: rectangle, min: [3, 0], max: [17, 5]}, direction: [-1, 0]}
