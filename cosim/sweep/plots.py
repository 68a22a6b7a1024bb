"""Plots of a sweep: each measurement against each swept number, histograms over seeds, and
(``outputs.figure``) the trajectories of chosen runs on one plot (the paper's figure 57).

``outputs.figure``: ``{key: signals.saturation.relative, values: [1, 0.05, 0.002], variant:
saturated, robot: robot, label: C}`` draws, over the field, the robot's path in the run whose value
of ``key`` is nearest each of ``values`` (needs ``trajectories: true``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from cosim.sweep.spec import LogSpace, Sweep  # noqa: E402


def _measured(runs: pd.DataFrame) -> list[str]:
    return [c for c in runs.columns if c.startswith(("check:", "metric:"))]


def _grid(n: int) -> tuple[int, int]:
    cols = min(3, n)
    return (n + cols - 1) // cols, cols


def _tidy(fig: Any, rows: int) -> None:
    """Room for two-line titles and the tick labels (fixed margins: tight_layout measures every
    text of every panel, the slowest part of a 16-panel figure)."""
    height = fig.get_size_inches()[1]
    fig.subplots_adjust(left=0.07, right=0.98, top=1 - 0.45 / height, bottom=0.35 / height,
                        hspace=min(0.9, 0.75 * rows * 3.0 / height + 0.2), wspace=0.3)


def metric_vs_parameter(out: Path, runs: pd.DataFrame, key: str, log_x: bool, median: bool = True) -> Path | None:
    """Every measurement against swept value ``key`` (runs as dots, the median per value as a line)."""
    cols = [c for c in _measured(runs) if np.isfinite(runs[c].to_numpy(dtype=float)).any()]
    if not cols:
        return None
    nr, nc = _grid(len(cols))
    fig, axes = plt.subplots(nr, nc, figsize=(4.2 * nc, 3.2 * nr), squeeze=False)
    x = runs[key].to_numpy(dtype=float)
    for ax, c in zip(axes.flat, cols):
        y = runs[c].to_numpy(dtype=float)
        ok = runs["status"].to_numpy() == "ok"
        ax.plot(x[ok], y[ok], ".", alpha=0.4, color="tab:blue", label="runs")
        if (~ok).any():
            ax.plot(x[~ok], y[~ok], "x", color="tab:red", label="failed")
        if median:
            med = pd.Series(y).groupby(x).median()
            ax.plot(med.index, med.to_numpy(), "-", color="k", lw=1.2, label="median")
        if log_x:
            ax.set_xscale("log")
        if np.nanmin(np.abs(y)) > 0 and np.nanmax(np.abs(y)) / max(np.nanmin(np.abs(y)), 1e-300) > 1e3:
            ax.set_yscale("log")
        ax.set(xlabel=key, title=c.split(":", 1)[1])
        ax.title.set_fontsize(8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(cols):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    path = out / f"vs_{key.replace('.', '_')}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def histograms(out: Path, runs: pd.DataFrame, table: pd.DataFrame) -> Path | None:
    """A histogram over the runs (seeds) of every measurement, with its check's pass rate."""
    cols = [c for c in _measured(runs) if np.isfinite(runs[c].to_numpy(dtype=float)).sum() > 1]
    if not cols:
        return None
    nr, nc = _grid(len(cols))
    fig, axes = plt.subplots(nr, nc, figsize=(4.2 * nc, 3.0 * nr), squeeze=False)
    rates = {r["name"]: r for r in table.to_dict(orient="records") if r["kind"] == "check"}
    for ax, c in zip(axes.flat, cols):
        y = runs[c].to_numpy(dtype=float)
        y = y[np.isfinite(y)]
        counts, edges = np.histogram(y, bins=min(50, max(5, len(y) // 10)))
        ax.stairs(counts, edges, fill=True, color="tab:blue", alpha=0.8)  # one patch, not one per bin
        name = c.split(":", 1)[1]
        title = name
        if name in rates and c.startswith("check:"):
            title += f"\npass {100 * rates[name]['pass_rate']:.1f} % ({rates[name]['bound']})"
        ax.set(title=title, ylabel="runs")
        ax.title.set_fontsize(8)
    for ax in list(axes.flat)[len(cols):]:
        ax.set_visible(False)
    _tidy(fig, nr)
    path = out / "histograms.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def trajectories_figure(out: Path, runs: pd.DataFrame, sweep: Sweep, loaded: Any) -> Path | None:
    """The robot's paths of the runs nearest ``outputs.figure.values`` on one plot."""
    from cosim.study.build import build_fields
    from cosim.study.plots import trajectory

    spec = sweep.file.outputs.figure
    if not spec or not len(runs):
        return None
    key, variant, robot = spec["key"], spec.get("variant", "base"), spec.get("robot", "robot")
    frames = {}
    x = runs[key].to_numpy(dtype=float)
    for value in spec["values"]:
        i = int(np.argmin(np.abs(np.log(x / value)) if (x > 0).all() and value > 0 else np.abs(x - value)))
        path = out / "trajectories" / runs["run_id"].iloc[i] / f"{variant}.parquet"
        if path.exists():
            frames[f"{spec.get('label', key.rsplit('.', 1)[-1])} = {x[i]:.4g}"] = pd.read_parquet(path)
    if not frames:
        return None
    field = next(iter(build_fields(loaded, variant).values()), None)
    fig, ax = plt.subplots(figsize=(7, 6))
    trajectory(ax, frames, [robot], field, None)
    ax.set_title(spec.get("title", f"{loaded.config.name}: paths against {key}"), fontsize=9)
    fig.tight_layout()
    target = out / "trajectories.png"
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target


def write_plots(out: Path, runs: pd.DataFrame, table: pd.DataFrame, sweep: Sweep, loaded: Any) -> list[Path]:
    if not len(runs):
        return []
    written = []
    for key, values in sweep.file.sweep.grid.items():
        numeric = pd.to_numeric(runs[key], errors="coerce")
        if numeric.notna().all() and numeric.nunique() > 1:
            written.append(metric_vs_parameter(out, runs.assign(**{key: numeric}), key, isinstance(values, LogSpace)))
    for key in sweep.file.sweep.random:  # drawn values: the runs against them
        written.append(metric_vs_parameter(out, runs, key, False, median=False))
    if sweep.file.sweep.seeds is not None and sweep.file.sweep.seeds.count > 1:
        written.append(histograms(out, runs, table))
    written.append(trajectories_figure(out, runs, sweep, loaded))
    return [p for p in written if p is not None]
