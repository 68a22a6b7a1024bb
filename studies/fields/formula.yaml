# A user formula in x, y and named parameters (parsed, never evaluated as Python).
name: vortex_sink
type: formula
V: "0.5 * k * ((x - x0)**2 + (y - y0)**2)"
gx: "-k * (x - x0) - w * (y - y0)"
gy: "-k * (y - y0) + w * (x - x0)"
parameters: {k: 1.0, w: 0.5, x0: 0.0, y0: 0.0}
target: [0, 0]
