# Eq 3: eq 1 plus V(X_T + eps h) = 1, so the gradient path arrives at the target heading along h.
name: oriented
workspace:
  extent: [0, 20, 0, 20]
  resolution: 0.1
  start: [3, 15]
  target: [12.05, 8.05]   # a cell centre
  target_direction: [0, 1]
  obstacles:
    - {type: circle, center: [8, 12], radius: 2}
solver: {method: oriented, epsilon: 0.5}
