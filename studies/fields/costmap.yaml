# Gamma-harmonic field (eq 6) on a smooth fitness map (bright = good support, paper 7.4)
# with one definite threat region (gamma = 0, forbidden).  costmap.png is the same map.
name: costmap
workspace:
  extent: [0, 50, 0, 50]
  resolution: 0.5
  start: [5, 5]
  target: [45, 45]
  map: {file: costmap.npy, extent: [0, 50, 0, 50], kind: gamma}
solver: {method: gamma}
guidance: {mode: normalized}
