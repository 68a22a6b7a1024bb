"""The check vocabulary of :mod:`cosim.study.checks`, measured on many runs at once.

A sweep's batched runs share their sample times, so each measurement is one numpy reduction
over a (runs, samples) array instead of one DataFrame and one pandas lookup per run:

    batch = RunBatch(times, rows, columns, parameters)       # rows: (runs, n, columns)
    values = measure_batch(spec, batch)                      # (runs,), as checks.measure per run

:func:`measure_batch` gives exactly what :func:`cosim.study.checks.measure` gives each run (the
tests compare them on random data), raises ValueError where ``measure`` would for every run
(an empty window), and :class:`NotBatched` for the measurements it has no array form for
(planner paths, obstacles, fields): those are measured run by run.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from cosim.study import checks as C
from cosim.study import schema as S
from cosim.study.expressions import Expression


class NotBatched(Exception):
    """This measurement has no array form here: measure each run with checks.measure."""


class RunBatch:
    """Runs of one variant sampled at the same ``times`` (n,): ``rows`` (runs, n, len(columns)),
    and each run's parameter values (``block.parameter`` -> value, for expressions)."""

    def __init__(self, times: np.ndarray, rows: np.ndarray, columns: Sequence[str],
                 parameters: Sequence[Mapping[str, float]]) -> None:
        self.times, self.rows, self.parameters = np.asarray(times, dtype=float), rows, parameters
        self.index = {c: i for i, c in enumerate(columns)}
        self._memo: dict[tuple, Any] = {}  # signals and path curvatures, shared by the measurements

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, :, self.index[name]]

    def signal(self, text: str) -> np.ndarray:
        """An expression's values (runs, n); ``block.parameter`` names that are not columns take
        each run's parameter value, as :func:`cosim.study.checks._signal` does."""
        if text in self.index:
            return self.column(text)
        if ("signal", text) not in self._memo:
            self._memo["signal", text] = self._evaluate(_parsed(text))
        return self._memo["signal", text]

    def _evaluate(self, expr: Expression) -> np.ndarray:
        runs, n = self.rows.shape[:2]
        args = []
        for name in expr.names:
            if name in self.index:
                args.append(self.column(name))
            elif all(name in p for p in self.parameters):
                args.append(np.repeat(np.array([float(p[name]) for p in self.parameters])[:, None], n, axis=1))
            else:
                raise NotBatched(f"{name!r} is neither a result column nor a parameter of every run")
        if not args:
            raise NotBatched("a constant expression")
        flat = [np.ascontiguousarray(a, dtype=float).ravel() for a in args]
        buf, trigger = _mapped(expr).buffer()  # numpy in and out, no DM conversions
        block = [np.zeros(MAPPED) for _ in flat]
        res, out, k = np.zeros(MAPPED), np.empty(runs * n), 0
        for i, b in enumerate(block):
            buf.set_arg(i, memoryview(b))
        buf.set_res(0, memoryview(res))
        while k < runs * n:  # blocks of MAPPED values (the last padded with zeros)
            got = min(MAPPED, runs * n - k)
            for a, b in zip(flat, block):
                b[:got] = a[k:k + got]
                b[got:] = 0.0
            trigger()
            out[k:k + got] = res[:got]
            k += got
        return out.reshape(runs, n)

    def curvatures(self, robot: str, after: float, spacing: float) -> list[np.ndarray]:
        """Each run's :func:`cosim.study.checks.path_curvature` of its path after ``after``."""
        key = ("curvature", robot, after, spacing)
        if key not in self._memo:
            x, y = self.xy(robot)
            mask = _window(self.times, after)
            self._memo[key] = [C.path_curvature(np.column_stack([px, py]), spacing)
                               for px, py in zip(x[:, mask], y[:, mask])]
        return self._memo[key]

    def xy(self, block: str) -> tuple[np.ndarray, np.ndarray]:
        return self.column(f"{block}.x"), self.column(f"{block}.y")


@lru_cache(maxsize=256)
def _parsed(text: str) -> Expression:
    return Expression.parse(text)


MAPPED = 1 << 15  # values per call of an expression's mapped function


@lru_cache(maxsize=64)
def _mapped(expr: Expression) -> Any:
    return expr.function().map(MAPPED)


def _window(t: np.ndarray, after: float = 0.0, until: float | None = None) -> np.ndarray:
    mask = t >= after - 1e-12
    if until is not None:
        mask &= t <= until + 1e-12
    if not mask.any():  # the words of checks._window
        raise ValueError(f"no samples in the window [{after}, {until if until is not None else 'end'}] "
                         f"(the run ends at t = {t[-1]:g})")
    return mask


def sign_changes(values: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
    """:func:`cosim.study.checks.sign_changes` of each row: a sample beyond the dead band counts when
    its sign differs from the last earlier sample beyond it."""
    s = np.where(np.abs(values) > tolerance, np.sign(values), 0.0)
    pos = np.where(s != 0, np.arange(s.shape[1]), 0)
    last = np.maximum.accumulate(pos, axis=1)  # index of the latest kept sample (0 before any)
    held = np.take_along_axis(s, last, axis=1)
    prev = np.concatenate([np.zeros((len(s), 1)), held[:, :-1]], axis=1)
    return np.count_nonzero((s != 0) & (prev != 0) & (s != prev), axis=1)


def _rate(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.diff(v, axis=1) / np.diff(t)


def _row_sums(rows) -> np.ndarray:
    """np.sum of each row as a 1-D array (the pairwise summation of checks' sums, to the last bit:
    a 2-D sum along axis 1 may group the terms differently)."""
    return np.array([np.sum(r) for r in rows], dtype=float)


def _per_run(fn, *arrays: np.ndarray) -> np.ndarray:
    return np.array([fn(*(a[i] for a in arrays)) for i in range(len(arrays[0]))], dtype=float)


def measure_batch(m: Any, batch: RunBatch) -> np.ndarray:
    """The value of measurement ``m`` on every run of ``batch`` (runs,): :func:`checks.measure`'s."""
    t = batch.times
    if isinstance(m, S.Band):
        return np.max(np.abs(batch.signal(m.signal)[:, _window(t, m.after)] - m.center), axis=1)
    if isinstance(m, S.Extreme):
        v = batch.signal(m.signal)[:, _window(t, m.after, m.until)]
        return np.min(v, axis=1) if m.kind == "min" else np.max(v, axis=1)
    if isinstance(m, S.SettlingTime):
        outside = ~(np.abs(batch.signal(m.signal) - m.target) <= m.tolerance)
        last = outside.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1)  # last sample outside
        out = np.where(outside.any(axis=1), t[np.minimum(last + 1, len(t) - 1)], t[0])
        return np.where(outside[:, -1], np.inf, out)
    if isinstance(m, S.Overshoot):
        v = batch.signal(m.signal)
        side = np.sign(m.target - v[:, 0])
        far = np.max(side[:, None] * (v - m.target), axis=1)
        far = np.where(far > 0.0, far, 0.0)  # max(0.0, far) as Python takes it (0 for NaN)
        return np.where(side == 0, np.max(np.abs(v - m.target), axis=1), far)
    if isinstance(m, S.SignTime):
        v = batch.signal(m.signal)
        hit = v < -m.tolerance if m.sign == "negative" else v > m.tolerance
        dt = np.diff(t, append=t[-1])
        return _row_sums([dt[h] for h in hit])
    if isinstance(m, (S.SignChanges, S.TotalVariation, S.PeakRate)):
        mask = _window(t, m.after, m.until)
        v, tw = batch.signal(m.signal)[:, mask], t[mask]
        if isinstance(m, S.TotalVariation):
            return _row_sums(np.abs(np.diff(v, axis=1)))
        if isinstance(m, S.PeakRate):
            return np.max(np.abs(_rate(tw, v)), axis=1) if len(tw) > 1 else np.zeros(len(v))
        d = _rate(tw, v) if m.rate else v - m.center
        return sign_changes(d, m.tolerance) / max(float(tw[-1] - tw[0]), 1e-300)
    if isinstance(m, S.FinalDistance):
        x, y = batch.xy(m.position)
        mask = _window(t, m.by if m.by is not None else float(t[-1]))
        return np.max(np.hypot(x[:, mask] - m.point[0], y[:, mask] - m.point[1]), axis=1)
    if isinstance(m, S.MinDistance):
        (xa, ya), (xb, yb) = batch.xy(m.between[0]), batch.xy(m.between[1])
        return np.min(np.hypot(xa - xb, ya - yb), axis=1)
    if isinstance(m, S.LyapunovIncrease):
        v = batch.signal(m.function)[:, _window(t, m.after)]
        return np.max(v - np.minimum.accumulate(v, axis=1), axis=1)
    if isinstance(m, S.PathCurvature) and m.path == "robot":
        def one(kappa: np.ndarray) -> float:
            if m.statistic == "max":
                return float(np.max(np.abs(kappa))) if kappa.size else 0.0
            return C.sign_changes(kappa, m.tolerance) / max(kappa.size * m.spacing, m.spacing)

        return np.array([one(k) for k in batch.curvatures(m.robot, m.after, m.spacing)], dtype=float)
    if isinstance(m, S.Winding):
        x, y = batch.xy(m.robot)
        return _per_run(lambda px, py: C.winding(np.column_stack([px, py]), m.point, m.outside), x, y)
    raise NotBatched(type(m).__name__)


def judge_batch(cfg: S.StudyConfig, batches: Mapping[str, RunBatch], run_of: Callable[[int, str], C.Run]
                ) -> list[tuple[dict[str, dict[str, float]], list[C.CheckResult]]]:
    """:func:`cosim.study.run.judge` of every run of ``batches`` (variant -> its runs, all of them
    complete: none stopped), in run order. ``run_of(i, variant)`` gives run i as a
    :class:`~cosim.study.checks.Run`, for the measurements without an array form."""
    runs = len(next(iter(batches.values())))
    metrics: list[dict[str, dict[str, float]]] = [{v: {} for v in batches} for _ in range(runs)]
    for v, batch in batches.items():
        for name, spec in cfg.metrics.items():
            m = spec.model_copy(update={"variant": v})
            try:
                values = measure_batch(m, batch)
            except ValueError:  # safe_measure: NaN for every run
                values = np.full(runs, np.nan)
            except NotBatched:
                values = np.array([C.safe_measure(m, run_of(i, v)) for i in range(runs)])
            for i in range(runs):
                metrics[i][v][name] = float(values[i])
    checks: list[list[C.CheckResult]] = [[] for _ in range(runs)]
    for c in cfg.checks:
        m = c.measure
        bound, error = C.bound_text(c.min, c.max), ""
        if isinstance(m, S.Ratio):  # of two metrics (KeyError for a variant not run, as evaluate)
            values = np.array([C.ratio(mi[m.numerator][m.metric], mi[m.denominator][m.metric]) for mi in metrics])
            ok = passes(values, c.min, c.max)
            for i in range(runs):
                checks[i].append(C.CheckResult(c.name, float(values[i]), bound, bool(ok[i]),
                                               f"{m.numerator}/{m.denominator}", c.claim))
            continue
        try:
            values = measure_batch(m, batches[m.variant])
        except ValueError as exc:  # evaluate: NaN, failed, with the reason
            values, error = np.full(runs, np.nan), str(exc)
        except NotBatched:
            for i in range(runs):
                checks[i].append(C.evaluate(c, {m.variant: run_of(i, m.variant)}, metrics[i]))
            continue
        ok = passes(values, c.min, c.max)
        for i in range(runs):
            checks[i].append(C.CheckResult(c.name, float(values[i]), bound, bool(ok[i]), m.variant, c.claim, error))
    return list(zip(metrics, checks))


def passes(values: np.ndarray, lo: float | None, hi: float | None) -> np.ndarray:
    """:func:`cosim.study.checks.passes` of each value (NaN never passes)."""
    ok = ~np.isnan(values)
    if lo is not None:
        ok &= values >= lo
    if hi is not None:
        ok &= values <= hi
    return ok
