"""PNG plots of a study run in the spirit of the paper's figures (matplotlib, Agg).

``trajectory`` (xy over the field's guidance vectors, obstacles or cost map, with the
planner's gradient path, figures 16, 23, 33, 55), ``position`` (x and y against time,
figure 17), ``motion`` (v, omega and theta against time, figures 42, 46), ``controls``
(the signals reaching each robot's inputs, figures 18, 43), ``distance`` (between the
first two robots, figure 61).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def field_grid(field: Any, extent: Sequence[float], n: int = 25) -> tuple[np.ndarray, ...]:
    """(X, Y, gx, gy) of a field's guidance on an n x n grid over ``extent``."""
    x0, x1, y0, y1 = extent
    X, Y = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n))
    fun = field.function.map(X.size)
    _, gx, gy = fun(X.ravel()[None, :], Y.ravel()[None, :])
    return X, Y, np.asarray(gx).reshape(X.shape), np.asarray(gy).reshape(X.shape)


def _extent(field: Any, paths: Sequence[np.ndarray]) -> list[float]:
    ws = getattr(field, "workspace", None)
    if ws is not None:
        return list(ws.extent)
    pts = np.vstack(paths)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.15 * max(float(np.max(hi - lo)), 1.0)
    return [lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad]


def draw_field(ax: Any, field: Any, extent: Sequence[float]) -> None:
    """Obstacles or the cost map as an image, and the normalized guidance directions as arrows."""
    ws = getattr(field, "workspace", None)
    if ws is not None:
        img = ws.gamma if getattr(ws, "gamma", None) is not None else np.where(ws.blocked, 0.0, 1.0)
        ax.imshow(img, origin="lower", extent=ws.extent, cmap="gray", vmin=0, alpha=0.6, interpolation="nearest")
    X, Y, gx, gy = field_grid(field, extent)
    norm = np.hypot(gx, gy)
    norm[norm == 0] = 1.0
    ax.quiver(X, Y, gx / norm, gy / norm, color="tab:blue", alpha=0.35, width=0.002)


Planner = Callable[[str, np.ndarray, float], "np.ndarray | None"]  # (robot, start, length) -> path over its field


def trajectory(ax: Any, runs: Mapping[str, pd.DataFrame], robots: Sequence[str], field: Any | None,
               planner: Planner | None) -> list[np.ndarray]:
    """xy paths of ``robots`` in each run (label: run name) over ``field``, with each robot's
    planner path (``planner(robot, start, length)``: over that robot's own field; None: none).
    Returns the planner paths drawn."""
    paths = [f[[f"{r}.x", f"{r}.y"]].to_numpy() for f in runs.values() for r in robots]
    if field is not None:
        extent = _extent(field, paths)
        draw_field(ax, field, extent)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
    first = next(iter(runs.values()))
    drawn: list[np.ndarray] = []
    if planner is not None:
        for r in robots:
            p = first[[f"{r}.x", f"{r}.y"]].to_numpy()
            path = planner(r, p[0], float(np.sum(np.hypot(*np.diff(p, axis=0).T))))
            if path is None:
                continue
            drawn.append(path)
            ax.plot(path[:, 0], path[:, 1], ":", lw=2, label=f"planner (eq 2) from {r}, its own field")
    for name, frame in runs.items():
        for r in robots:
            p = frame[[f"{r}.x", f"{r}.y"]].to_numpy()
            label = f"{r}" if len(runs) == 1 else f"{r} ({name})"
            ax.plot(p[:, 0], p[:, 1], "-", lw=1.5, label=label)
            ax.plot(*p[0], "o", color="k", ms=4)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    ratio = (x1 - x0) / max(y1 - y0, 1e-12)
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal" if 0.25 < ratio < 4 else "auto")  # long runs: stretch y
    ax.legend(fontsize=7, loc="best")
    return drawn


def _time_plot(frame: pd.DataFrame, rows: Sequence[tuple[str, Sequence[str]]], title: str) -> Any:
    fig, axes = plt.subplots(len(rows), 1, figsize=(7, 2.2 * len(rows) + 0.6), sharex=True, squeeze=False)
    for ax, (ylabel, cols) in zip(axes[:, 0], rows):
        for c in cols:
            ax.plot(frame["time"], frame[c], label=c)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig


def write_plots(out: Path, frame: pd.DataFrame, which: Sequence[str], robots: Sequence[str], controls: Sequence[str],
                field: Any | None, planner: Planner | None, title: str,
                compare: Mapping[str, pd.DataFrame] | None = None) -> list[str]:
    """Write the requested plots of one run into ``out``; returns the file names."""
    written: list[str] = []

    def save(fig: Any, name: str) -> None:
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        written.append(name)

    if "trajectory" in which:
        fig, ax = plt.subplots(figsize=(7, 6))
        trajectory(ax, {"run": frame}, robots, field, planner)
        ax.set_title(f"{title}: xy trajectory")
        fig.tight_layout()
        save(fig, "trajectory.png")
    if "position" in which:
        save(_time_plot(frame, [("x [m]", [f"{r}.x" for r in robots]), ("y [m]", [f"{r}.y" for r in robots])],
                        f"{title}: x and y against time"), "position.png")
    if "motion" in which:
        rows = [(label, [f"{r}.{v}" for r in robots if f"{r}.{v}" in frame.columns])
                for label, v in (("v [m/s]", "v"), ("omega [rad/s]", "omega"), ("theta [rad]", "theta"))]
        save(_time_plot(frame, [r for r in rows if r[1]], f"{title}: v, omega, theta"), "motion.png")
    if "controls" in which and controls:
        save(_time_plot(frame, [(c, [c]) for c in controls], f"{title}: control signals"), "controls.png")
    if "distance" in which and len(robots) >= 2:
        d = np.hypot(frame[f"{robots[0]}.x"] - frame[f"{robots[1]}.x"], frame[f"{robots[0]}.y"] - frame[f"{robots[1]}.y"])
        fig, ax = plt.subplots(figsize=(7, 3))
        ax.plot(frame["time"], d)
        ax.set(xlabel="time [s]", ylabel="distance [m]", title=f"{title}: distance {robots[0]} - {robots[1]}")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        save(fig, "distance.png")
    if compare and len(compare) > 1:
        fig, ax = plt.subplots(figsize=(7, 6))
        trajectory(ax, compare, robots, field, None)
        ax.set_title(f"{title}: every variant")
        fig.tight_layout()
        save(fig, "variants_trajectory.png")
    return written
