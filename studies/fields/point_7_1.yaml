# Paper 7.1 (figure 15): free-space point attractor, V = gain/2 |X - X_T|^2.
name: point
type: point
target: [1, 0]
gain: 1.0
