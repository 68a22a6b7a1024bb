# Paper 7.10 (figure 54): a 50 x 50 m cluttered workspace, start (10, 10), target (40, 40).
name: cluttered_7_10
workspace:
  extent: [0, 50, 0, 50]
  resolution: 0.25
  start: [10, 10]
  target: [40, 40]
  obstacles:
    - {type: rectangle, min: [18, 6], max: [22, 26]}
    - {type: rectangle, min: [28, 24], max: [32, 44]}
    - {type: circle, center: [14, 34], radius: 5}
    - {type: circle, center: [38, 14], radius: 6}
    - {type: polygon, points: [[22, 36], [26, 30], [30, 38]]}
solver: {method: dirichlet}
guidance: {mode: normalized, scale: 1.0, radius: 2.0}
