"""The native counterparts of the exported FMUs' step rules, to check an FMU against its model.

``rk4`` is exactly what the FMI 2 CS FMU does per ``doStep`` (equal RK4
sub-steps, inputs held); ``euler`` is FMPy's fixed-step rule for ME FMUs.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.model import Model


def substeps(step: float, substep: float) -> int:
    """Number of equal RK4 sub-steps the CS FMU takes for a communication step."""
    return max(1, math.ceil(step / substep - 1e-9))


def rk4(model: Model, x0, u, p, step: float, n_steps: int, substep: float) -> tuple[np.ndarray, np.ndarray]:
    """States (n_steps+1, nx) and outputs (n_steps+1, ny) at the communication points."""
    f = model.f
    n = substeps(step, substep)
    dt = step / n
    x = np.array(x0, dtype=float)
    xs = [x.copy()]
    for _ in range(n_steps):
        for _ in range(n):
            k1 = np.array(f(x, u, p)).ravel()
            k2 = np.array(f(x + dt / 2 * k1, u, p)).ravel()
            k3 = np.array(f(x + dt / 2 * k2, u, p)).ravel()
            k4 = np.array(f(x + dt * k3, u, p)).ravel()
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs.append(x.copy())
    return np.array(xs), _outputs(model, xs, u, p)


def euler(model: Model, x0, u, p, step: float, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Explicit Euler states and outputs at ``step`` spacing."""
    x = np.array(x0, dtype=float)
    xs = [x.copy()]
    for _ in range(n_steps):
        x = x + step * np.array(model.f(x, u, p)).ravel()
        xs.append(x.copy())
    return np.array(xs), _outputs(model, xs, u, p)


def _outputs(model: Model, xs, u, p) -> np.ndarray:
    return np.array([np.array(model.h(x, u, p)).ravel() for x in xs]).reshape(len(xs), len(model.outputs))
