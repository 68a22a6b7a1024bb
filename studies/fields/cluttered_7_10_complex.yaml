# Paper 7.10 second environment (figure 58): the same start and target in a more complex
# workspace with walls, narrow passages and scattered obstacles.
name: cluttered_7_10_complex
workspace:
  extent: [0, 50, 0, 50]
  resolution: 0.25
  start: [10, 10]
  target: [40, 40]
  obstacles:
    - {type: rectangle, min: [0, 18], max: [34, 20]}
    - {type: rectangle, min: [16, 30], max: [50, 32]}
    - {type: rectangle, min: [24, 0], max: [26, 12]}
    - {type: segment, start: [36, 4], end: [44, 14], width: 1.0}
    - {type: circle, center: [8, 26], radius: 2.5}
    - {type: circle, center: [20, 25], radius: 3}
    - {type: circle, center: [40, 24], radius: 2.5}
    - {type: circle, center: [28, 40], radius: 3}
    - {type: polygon, points: [[4, 38], [12, 36], [10, 46]]}
    - {type: rectangle, min: [14, 4], max: [17, 14]}
solver: {method: dirichlet}
guidance: {mode: normalized, scale: 1.0, radius: 2.0}
