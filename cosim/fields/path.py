"""Gradient-flow paths (eq 2): the kinematic planner path robots are compared against.

Eq 2, X' = -grad V, is integrated along arc length (X' = -grad V / |grad V|, which
has the same trajectories) by classical RK4, so flat HPFs do not stall it.
"""

from __future__ import annotations

import numpy as np

from .block import Field


def gradient_paths(field: Field, starts: np.ndarray, step: float | None = None, tol: float | None = None,
                   max_length: float | None = None) -> list[np.ndarray]:
    """Paths (N_i, 2) from several starts at once; each ends within ``tol`` of the target (if any)."""
    starts = np.atleast_2d(np.asarray(starts, float))
    ws = field.workspace
    span = 10.0 if ws is None else max(ws.extent[1] - ws.extent[0], ws.extent[3] - ws.extent[2])
    cell = span / 100 if ws is None else min(ws.hx, ws.hy)
    step = 0.5 * cell if step is None else step
    tol = 2.0 * cell if tol is None else tol
    max_length = 20.0 * span if max_length is None else max_length

    def direction(p):
        g = field.direction(p)
        n = np.linalg.norm(g, axis=1, keepdims=True)
        return np.divide(g, n, out=np.zeros_like(g), where=n > 0)

    p = starts.copy()
    history = [p.copy()]
    last = np.zeros(len(p), int)  # index into history of each path's final point
    arrived = np.zeros(len(p), bool)
    active = np.ones(len(p), bool)
    if field.target is not None:
        arrived = np.linalg.norm(p - field.target, axis=1) <= tol
        active &= ~arrived
    for n in range(1, int(max_length / step) + 1):
        if not active.any():
            break
        k1 = direction(p)
        k2 = direction(p + 0.5 * step * k1)
        k3 = direction(p + 0.5 * step * k2)
        k4 = direction(p + step * k3)
        moving = active & (np.linalg.norm(k1, axis=1) > 0)
        p = np.where(moving[:, None], p + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4), p)
        history.append(p.copy())
        last[moving] = n
        active = moving
        if field.target is not None:
            near = active & (np.linalg.norm(p - field.target, axis=1) <= tol)
            arrived |= near
            active &= ~near
    h = np.asarray(history)
    paths = [h[: last[i] + 1, i] for i in range(len(p))]
    return [np.vstack([q, field.target]) if arrived[i] else q for i, q in enumerate(paths)]


def gradient_path(field: Field, start: np.ndarray | None = None, step: float | None = None,
                  tol: float | None = None, max_length: float | None = None) -> np.ndarray:
    """The eq 2 path (N, 2) from ``start`` (default: the workspace start) to the target."""
    if start is None:
        if field.start is None:
            raise ValueError(f"field {field.name!r} has no start point; pass start=")
        start = field.start
    return gradient_paths(field, np.asarray(start, float)[None, :], step, tol, max_length)[0]
