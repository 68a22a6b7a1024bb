# Eq 1: homogeneous Neumann walls and obstacle boundaries, V(X_S) = 1, V(X_T) = 0.
name: neumann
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
solver: {method: neumann}
