"""Drawing a field on a matplotlib Axes: V contours, streamlines of the guidance,
obstacles, start, target and paths (like the paper's figures 4, 32 and 54)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from .block import Field


IMAGE_CELLS = 1024  # obstacle and cost-map images are pooled to at most this many cells per axis


def pooled(image: np.ndarray, reduce=np.max) -> np.ndarray:
    """``image`` reduced over k x k blocks (``reduce``: max keeps a one-cell wall visible) to at most
    ``IMAGE_CELLS`` per axis: a figure has about a thousand pixels across, and matplotlib resampling
    a 2048^2 image took 5 s of a 22 s ``cosim field``."""
    k = -(-max(image.shape) // IMAGE_CELLS)
    if k <= 1:
        return image
    ny, nx = image.shape
    pad = np.pad(image, ((0, -ny % k), (0, -nx % k)), mode="edge")
    return reduce(reduce(pad.reshape(pad.shape[0] // k, k, pad.shape[1] // k, k), axis=3), axis=1)


def plot_field(field: Field, ax: Axes | None = None, path: np.ndarray | None = None,
               extent: tuple[float, float, float, float] | None = None, levels: int = 25,
               density: float = 1.2, samples: int = 80, unit: str = "m") -> Axes:
    """Draw ``field`` on ``ax`` (a new figure if None) and return the Axes.

    For Dirichlet-type fields the contours are of log10(1 - V), since V is 1 to
    double precision over most of the workspace; contours are labelled with their
    value.  Axes carry ``unit``; the legend sits below the workspace, never on it.
    ``extent`` is needed for analytic fields (default: +-2 around the target or the origin).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    ws = field.workspace
    if extent is None:
        if ws is not None:
            extent = ws.extent
        else:
            c = np.zeros(2) if field.target is None else field.target
            extent = (c[0] - 2, c[0] + 2, c[1] - 2, c[1] + 2)
    x0, x1, y0, y1 = extent
    gx_, gy_ = np.linspace(x0, x1, samples), np.linspace(y0, y1, samples)
    xx, yy = np.meshgrid(gx_, gy_)
    pts = np.column_stack([xx.ravel(), yy.ravel()])
    blocked = np.zeros(len(pts), bool) if ws is None else ws.inside_obstacle(pts)
    if ws is not None and ws.gamma is not None:
        ax.imshow(pooled(ws.gamma, np.mean), extent=ws.extent, origin="lower", cmap="gray", alpha=0.6)
    if field.solution is not None and field.solution.log_u is not None:
        # 1 - V underflows in V's double precision; contour the solved log U at the cell centres
        L = field.solution.log_u / np.log(10.0)
        cs = ax.contour(ws.x, ws.y, np.where(np.isfinite(L), L, np.nan), levels=levels, cmap="viridis",
                        linewidths=0.7)
        label = "log10(1 - V)"
    else:
        V, _, _ = field.evaluate(pts)
        Z = np.where(blocked, np.nan, V).reshape(xx.shape)
        cs = ax.contour(xx, yy, Z, levels=levels, cmap="viridis", linewidths=0.7)
        label = "V"
    ax.clabel(cs, cs.levels[::3], inline=True, fontsize=6, fmt="%.3g")
    ax.figure.colorbar(cs, ax=ax, shrink=0.8, label=label)
    d = field.direction(pts)
    n = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.divide(d, n, out=np.zeros_like(d), where=n > 0)
    d[blocked] = np.nan
    ax.streamplot(xx, yy, d[:, 0].reshape(xx.shape), d[:, 1].reshape(xx.shape), density=density,
                  color="0.45", linewidth=0.6, arrowsize=0.7)
    if ws is not None:
        walls = pooled(ws.blocked)
        ax.imshow(np.ma.masked_where(~walls, walls.astype(float)), extent=ws.extent,
                  origin="lower", cmap="Greys", vmin=0, vmax=1.2, interpolation="nearest")
        if ws.start is not None:
            ax.plot(*ws.start, "o", color="tab:green", ms=8, label="start")
    if field.target is not None:
        ax.plot(*field.target, "*", color="tab:red", ms=12, label="target")
    if path is not None:
        ax.plot(path[:, 0], path[:, 1], "-", color="tab:blue", lw=1.8, label="gradient path (eq 2)")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.set_title(field.name)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=8, frameon=False)
    return ax
