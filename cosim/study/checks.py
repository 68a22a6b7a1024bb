"""The check vocabulary: measurements on a run's results and a verdict against a bound.

Each ``measure_*`` takes a :class:`Run` (the results DataFrame, ``time`` then
``block.variable`` columns, and the study's fields) and returns one number;
:func:`evaluate` compares it with the check's bound. Measurements are plain functions
so they are tested on synthetic data and usable outside studies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from cosim.study import schema as S
from cosim.study.expressions import Expression


@dataclass
class Run:
    """One simulated variant: its results and the fields it used (name -> Field).

    ``stopped`` is the master's reason when the run ended before its stop time (a value
    not finite or out of its bounds); every check of such a run fails (:func:`evaluate`),
    since a truncated run can satisfy a bound that the full run would not."""

    frame: pd.DataFrame
    fields: Mapping[str, Any] = field(default_factory=dict)
    planner: Callable[[Any, np.ndarray, float], np.ndarray] | None = None  # (field, start, length) -> (n, 2)
    stopped: str | None = None
    robot_fields: Mapping[str, Any] = field(default_factory=dict)  # robot block -> the field guiding it (plots)
    parameters: Mapping[str, float] = field(default_factory=dict)  # "block.parameter" -> value (expressions)

    def stop_reason(self) -> str:
        """"run stopped at t=...: why" ("" for a run that reached its stop time)."""
        if not self.stopped:
            return ""
        if not len(self.frame):  # not even the initial values were recorded
            return f"run stopped at its first sample: {self.stopped}"
        return f"run stopped at t={float(self.frame['time'].iloc[-1]):g}: {self.stopped}"


@dataclass(frozen=True)
class CheckResult:
    name: str
    measured: float
    bound: str
    passed: bool
    variant: str
    claim: str = ""
    error: str = ""  # why the value could not be measured (then measured is NaN, passed False)

    def as_dict(self) -> dict[str, Any]:
        value = self.measured if math.isfinite(self.measured) else str(self.measured)
        out = {"name": self.name, "variant": self.variant, "measured": value, "bound": self.bound,
               "passed": self.passed, "claim": self.claim}
        return {**out, "error": self.error} if self.error else out


def _signal(run: "Run | pd.DataFrame", text: str) -> np.ndarray:
    """An expression's values on a run's results; ``block.parameter`` names that are not
    result columns take the run's parameter values (constants), e.g. ``controller.K1``."""
    if isinstance(run, pd.DataFrame):
        return Expression.parse(text).evaluate(run)
    expr = Expression.parse(text)
    frame = run.frame
    consts = {n: float(run.parameters[n]) for n in expr.names if n not in frame.columns and n in run.parameters}
    return expr.evaluate(frame.assign(**consts) if consts else frame)


def _window(frame: pd.DataFrame, after: float = 0.0, until: float | None = None) -> np.ndarray:
    t = frame["time"].to_numpy()
    mask = t >= after - 1e-12
    if until is not None:
        mask &= t <= until + 1e-12
    if not mask.any():
        raise ValueError(f"no samples in the window [{after}, {until if until is not None else 'end'}] "
                         f"(the run ends at t = {t[-1]:g})")
    return mask


def xy(frame: pd.DataFrame, block: str) -> np.ndarray:
    """(n, 2) positions of ``block`` from its ``x`` and ``y`` columns."""
    return frame[[f"{block}.x", f"{block}.y"]].to_numpy(dtype=float)


def final_distance(frame: pd.DataFrame, position: str, point: tuple[float, float], by: float | None = None) -> float:
    """max over [by, end] of |X(t) - point| (by = None: the last sample)."""
    mask = _window(frame, by if by is not None else float(frame["time"].iloc[-1]))
    return float(np.max(np.hypot(*(xy(frame, position)[mask] - np.asarray(point)).T)))


def band(values: np.ndarray, mask: np.ndarray, center: float = 0.0) -> float:
    """max |values - center| where ``mask``."""
    return float(np.max(np.abs(values[mask] - center)))


def settling_time(time: np.ndarray, values: np.ndarray, target: float, tolerance: float) -> float:
    """The time of the first sample after the last one outside |values - target| <= tolerance
    (``time[0]`` if none is outside; inf if the last sample is outside). NaN counts as outside."""
    outside = ~(np.abs(values - target) <= tolerance)
    if outside[-1]:
        return math.inf
    idx = np.flatnonzero(outside)
    return float(time[0]) if idx.size == 0 else float(time[idx[-1] + 1])


def overshoot(values: np.ndarray, target: float) -> float:
    """Largest excursion past ``target`` on the side away from the start (0: never crosses).

    A position component that "crosses its target value and comes back" (figure 17) has a
    positive overshoot; an over-damped approach (figure 20) has none. A signal that starts
    exactly at ``target`` has no far side: then any excursion counts (max |values - target|)."""
    side = np.sign(target - values[0])
    if side == 0:
        return float(np.max(np.abs(values - target)))
    return float(max(0.0, np.max(side * (values - target))))


def sign_time(time: np.ndarray, values: np.ndarray, sign: str, tolerance: float = 1e-6) -> float:
    """Total time with values < -tolerance (``negative``) or > tolerance (``positive``)."""
    hit = values < -tolerance if sign == "negative" else values > tolerance
    dt = np.diff(time, append=time[-1])
    return float(np.sum(dt[hit]))


def polyline_distance(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from each point to the polyline ``path`` (exact, point to segment).

    The nearest vertex (k-d tree) bounds the distance from above; only segments with a
    vertex within that bound plus half the longest segment can be closer."""
    from scipy.spatial import cKDTree

    points, path = np.atleast_2d(points), np.atleast_2d(path)
    tree = cKDTree(path)
    d_vertex, _ = tree.query(points)
    if len(path) == 1:
        return d_vertex
    a, ab = path[:-1], np.diff(path, axis=0)
    len2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    reach = d_vertex + 0.5 * float(np.sqrt(len2.max())) + 1e-12
    out = d_vertex.copy()
    for i, near in enumerate(tree.query_ball_point(points, reach)):
        seg = np.unique(np.clip(np.concatenate([np.asarray(near) - 1, near]), 0, len(a) - 1))
        u = np.clip(np.sum((points[i] - a[seg]) * ab[seg], axis=1) / len2[seg], 0.0, 1.0)
        d = points[i] - (a[seg] + u[:, None] * ab[seg])
        out[i] = min(out[i], float(np.sqrt(np.min(np.sum(d * d, axis=1)))))
    return out


def arc_length(path: np.ndarray) -> float:
    """Length of a polyline (n, 2)."""
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T)))


def path_deviation(robot_path: np.ndarray, planner_path: np.ndarray, max_points: int = 2000) -> float:
    """delta_m (eq 14): max over the robot's path of its distance to the planner's path."""
    step = max(1, len(robot_path) // max_points)
    pts = np.vstack([robot_path[::step], robot_path[-1:]])
    return float(np.max(polyline_distance(pts, planner_path)))


def min_distance(frame: pd.DataFrame, a: str, b: str) -> float:
    """min over time of |X_a(t) - X_b(t)|."""
    return float(np.min(np.hypot(*(xy(frame, a) - xy(frame, b)).T)))


def obstacle_samples(points: np.ndarray, workspace: Any) -> int:
    """Samples inside an obstacle or outside the domain (``workspace.inside_obstacle``)."""
    return int(np.count_nonzero(workspace.inside_obstacle(points)))


def lyapunov_increase(values: np.ndarray) -> float:
    """max_t (Xi(t) - min_{s <= t} Xi(s)): 0 when Xi never rises (eq 24, 55: dXi/dt <= 0)."""
    return float(np.max(values - np.minimum.accumulate(values)))


def grid_sample(workspace: Any, grid: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Nearest-cell values of a (ny, nx) workspace grid at points."""
    x0, _, y0, _ = workspace.extent
    j = np.clip(((points[:, 0] - x0) / workspace.hx).astype(int), 0, workspace.nx - 1)
    i = np.clip(((points[:, 1] - y0) / workspace.hy).astype(int), 0, workspace.ny - 1)
    return grid[i, j]


def path_fitness_gain(points: np.ndarray, workspace: Any, target: tuple[float, float]) -> float:
    """Mean gamma along the path (equal arc length weights) minus mean gamma on the straight line
    from the path's start to ``target`` (7.4: > 0, the path passes better-than-average cells)."""
    gamma = workspace.gamma
    if gamma is None:
        raise ValueError("path_fitness_gain needs a field whose workspace has a gamma (cost) map")
    seg = np.hypot(*np.diff(points, axis=0).T)
    mids = (points[1:] + points[:-1]) / 2
    along = float(np.sum(grid_sample(workspace, gamma, mids) * seg) / max(np.sum(seg), 1e-300))
    s = np.linspace(0, 1, 2001)[:, None]
    line = points[0] + s * (np.asarray(target) - points[0])
    return along - float(np.mean(grid_sample(workspace, gamma, line)))


def sign_changes(values: np.ndarray, tolerance: float = 0.0) -> int:
    """Number of sign changes of ``values``, skipping samples with |value| <= tolerance (a dead
    band: a swing counts only when it goes from below -tolerance to above +tolerance or back)."""
    s = np.sign(values[np.abs(values) > tolerance])
    return int(np.count_nonzero(s[1:] != s[:-1]))


def rate(time: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Finite-difference time derivative between samples (length n - 1)."""
    return np.diff(values) / np.diff(time)


def total_variation(values: np.ndarray) -> float:
    """sum |values[k+1] - values[k]|."""
    return float(np.sum(np.abs(np.diff(values))))


def resample_path(points: np.ndarray, spacing: float) -> np.ndarray:
    """Points every ``spacing`` of arc length along a polyline (repeated points dropped)."""
    seg = np.hypot(*np.diff(points, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    keep = np.concatenate([[True], seg > 0])
    s, points = s[keep], points[keep]
    grid = np.arange(0.0, s[-1] + 1e-12, spacing)
    return np.column_stack([np.interp(grid, s, points[:, 0]), np.interp(grid, s, points[:, 1])])


def path_curvature(points: np.ndarray, spacing: float) -> np.ndarray:
    """Signed curvature [1/m] of a path resampled every ``spacing``: turning angle between
    consecutive chords / spacing (empty for paths shorter than two spacings)."""
    p = resample_path(points, spacing)
    if len(p) < 3:
        return np.zeros(0)
    d = np.diff(p, axis=0)
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return np.diff(heading) / spacing


def winding(points: np.ndarray, point: tuple[float, float], outside: float = 0.0) -> float:
    """|net swept angle| of the bearing of ``points`` from ``point``, on the samples farther than ``outside``."""
    d = points - np.asarray(point, float)
    far = np.hypot(*d.T) > outside
    if np.count_nonzero(far) < 2:
        return 0.0
    bearing = np.unwrap(np.arctan2(d[far, 1], d[far, 0]))
    return float(abs(bearing[-1] - bearing[0]))


def deviation_bound_ratio(delta_m: float, K1: float, K2: float, C_m: float, dtheta0: float) -> float:
    """delta_m over eq 40's bound K1/K2 C_m |delta theta(0)| (inf if the bound is 0 but delta_m is not)."""
    bound = K1 / K2 * C_m * abs(dtheta0)  # eq 40
    return ratio(delta_m, bound) if bound > 0 or delta_m > 0 else 0.0


def _field(run: Run, name: str | None) -> Any:
    if name is None:
        if len(run.fields) != 1:
            raise ValueError(f"name the field (one of {sorted(run.fields)})")
        return next(iter(run.fields.values()))
    return run.fields[name]


def measure(m: Any, run: Run) -> float:
    """The value of one measurement (any schema type but ``ratio``) on ``run``."""
    f = run.frame
    if not len(f):  # a run that stopped at its first sample: nothing to measure (NaN, failed)
        raise ValueError("no samples: the run stopped at its first sample")
    t = f["time"].to_numpy(dtype=float)
    if isinstance(m, S.FinalDistance):
        return final_distance(f, m.position, m.point, m.by)
    if isinstance(m, S.Band):
        return band(_signal(run, m.signal), _window(f, m.after), m.center)
    if isinstance(m, S.Extreme):
        v = _signal(run, m.signal)[_window(f, m.after, m.until)]
        return float(np.min(v) if m.kind == "min" else np.max(v))
    if isinstance(m, S.SettlingTime):
        return settling_time(t, _signal(run, m.signal), m.target, m.tolerance)
    if isinstance(m, S.Overshoot):
        return overshoot(_signal(run, m.signal), m.target)
    if isinstance(m, S.SignTime):
        return sign_time(t, _signal(run, m.signal), m.sign, m.tolerance)
    if isinstance(m, S.PathDeviation):
        if run.planner is None:
            raise ValueError("path_deviation needs the planner's path")
        path = xy(f, m.robot)
        mask = _window(f, m.after)
        planner = run.planner(_field(run, m.field), path[0], arc_length(path))
        return path_deviation(path[mask], planner)
    if isinstance(m, S.MinDistance):
        return min_distance(f, *m.between)
    if isinstance(m, S.ObstacleSamples):
        return float(obstacle_samples(xy(f, m.robot), _field(run, m.field).workspace))
    if isinstance(m, S.LyapunovIncrease):
        return lyapunov_increase(_signal(run, m.function)[_window(f, m.after)])
    if isinstance(m, S.PathFitness):
        return path_fitness_gain(xy(f, m.robot), _field(run, m.field).workspace, m.target)
    if isinstance(m, (S.SignChanges, S.TotalVariation, S.PeakRate)):
        mask = _window(f, m.after, m.until)
        values, tw = _signal(run, m.signal)[mask], t[mask]
        if isinstance(m, S.TotalVariation):
            return total_variation(values)
        if isinstance(m, S.PeakRate):
            return float(np.max(np.abs(rate(tw, values)))) if len(tw) > 1 else 0.0
        v = rate(tw, values) if m.rate else values - m.center
        return sign_changes(v, m.tolerance) / max(float(tw[-1] - tw[0]), 1e-300)
    if isinstance(m, S.PathCurvature):
        points = xy(f, m.robot)[_window(f, m.after)]
        if m.path == "planner":
            if run.planner is None:
                raise ValueError("path_curvature of the planner's path needs the planner")
            points = run.planner(_field(run, m.field), points[0], arc_length(points))
        kappa = path_curvature(points, m.spacing)
        if m.statistic == "max":
            return float(np.max(np.abs(kappa))) if kappa.size else 0.0
        return sign_changes(kappa, m.tolerance) / max(kappa.size * m.spacing, m.spacing)
    if isinstance(m, S.Winding):
        return winding(xy(f, m.robot), m.point, m.outside)
    if isinstance(m, S.DeviationBound):
        if run.planner is None:
            raise ValueError("deviation_bound needs the planner's path")
        path = xy(f, m.robot)
        delta_m = path_deviation(path, run.planner(_field(run, m.field), path[0], arc_length(path)))
        C_m = float(np.max(np.hypot(_signal(run, f"{m.guidance}.gx"), _signal(run, f"{m.guidance}.gy"))))  # eq 37
        K1, K2 = (float(run.parameters[f"{m.controller}.{k}"]) for k in ("K1", "K2"))
        return deviation_bound_ratio(delta_m, K1, K2, C_m, float(_signal(run, f"{m.controller}.delta_theta")[0]))
    raise TypeError(f"not a run measurement: {type(m).__name__}")


def passes(value: float, lo: float | None, hi: float | None) -> bool:
    """Within [lo, hi] (NaN never passes)."""
    if math.isnan(value):
        return False
    return (lo is None or value >= lo) and (hi is None or value <= hi)


def bound_text(lo: float | None, hi: float | None) -> str:
    if lo is not None and hi is not None:
        return f"[{lo:g}, {hi:g}]"
    return f">= {lo:g}" if lo is not None else f"<= {hi:g}"


def evaluate(check: S.CheckSpec, runs: Mapping[str, Run], metrics: Mapping[str, Mapping[str, float]]) -> CheckResult:
    """Measure ``check`` (on its variant's run, or as a ratio of metrics) and compare with its bound.

    ``metrics`` maps variant -> metric name -> value (for ``ratio``)."""
    m = check.measure
    bound = bound_text(check.min, check.max)
    variant = f"{m.numerator}/{m.denominator}" if isinstance(m, S.Ratio) else m.variant
    used = (m.numerator, m.denominator) if isinstance(m, S.Ratio) else (m.variant,)
    stopped = "; ".join(f"variant {v!r}: {runs[v].stop_reason()}" if isinstance(m, S.Ratio) else runs[v].stop_reason()
                        for v in dict.fromkeys(used) if v in runs and runs[v].stopped)
    try:
        if isinstance(m, S.Ratio):
            value = ratio(metrics[m.numerator][m.metric], metrics[m.denominator][m.metric])
        else:
            value = measure(m, runs[m.variant])
    except ValueError as exc:  # e.g. a run that stopped before the check's window
        return CheckResult(check.name, math.nan, bound, False, variant, check.claim, stopped or str(exc))
    if stopped:  # measured on a truncated run: reported, never passed
        return CheckResult(check.name, float(value), bound, False, variant, check.claim, stopped)
    return CheckResult(check.name, float(value), bound, passes(float(value), check.min, check.max), variant,
                       check.claim)


def ratio(num: float, den: float) -> float:
    """num / den; 0 / 0 (and NaN in either) is NaN, which fails every bound; x / 0 is a signed inf."""
    if math.isnan(num) or math.isnan(den) or (num == 0 and den == 0):
        return math.nan
    if den == 0:
        return math.copysign(math.inf, num) * math.copysign(1.0, den)
    return num / den


def safe_measure(m: Any, run: Run) -> float:
    """:func:`measure`, NaN when the run cannot be measured (a run that stopped early)."""
    try:
        return measure(m, run)
    except ValueError:
        return math.nan
