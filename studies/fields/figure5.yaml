# Paper figure 5: a rectangle split by a line obstacle, opposite directional constraints
# (eq 4-5) in the two halves.  Start left, target right in the upper half: the straight
# route agrees with Lambda = +x.  figure5_swapped.yaml exchanges start and target.
name: figure5
workspace:
  extent: [0, 20, 0, 10]
  resolution: 0.1
  start: [5, 7.5]
  target: [15, 7.5]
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
