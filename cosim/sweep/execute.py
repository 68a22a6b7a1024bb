"""Running a sweep's runs, one at a time or batched, into rows (one dict per run).

A row holds the run's id, swept values and seed, ``metric:<variant>:<name>`` for every
metric, ``check:<name>`` (measured) and ``passed:<name>`` for every check, ``passed`` (all
checks), ``status`` (``ok``, or ``failed`` when the run raised or a simulation stopped
early), ``error``, ``wall_time`` and ``batched``. A run never raises: its error is its row.

Batched runs: when every swept value of a variant is a number in the fused loop's
parameter vector, initial states or noise samples (block parameters and starts, noise seeds
and ranges, fixed saturation limits, the values of parameter_error signals), the variant is built once and the runs differ only in
those vectors (:func:`cosim.master.run_fused_batch`); anything else runs one at a time.
"""

from __future__ import annotations

import copy
import logging
import math
import time
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

log = logging.getLogger(__name__)

from cosim.study import schema as S
from cosim.sweep.overrides import full_path, loaded_study, run_study_data, run_values
from cosim.sweep.spec import RunPoint, Sweep

NOISE_FIELDS = ("seed", "low", "high", "mean", "std")


def _number(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def base_row(sweep: Sweep, point: RunPoint) -> dict[str, Any]:
    row: dict[str, Any] = {"run_id": point.run_id, "seed": point.seed}
    row.update({k: v for k, v in point.values})
    return row


def outcome_row(sweep: Sweep, point: RunPoint, metrics: dict, checks: list, stopped: dict[str, str], wall: float,
                batched: bool) -> dict[str, Any]:
    """The row of a run that simulated (its checks judged; a stopped simulation is a failure)."""
    row = base_row(sweep, point)
    for v, m in metrics.items():
        row.update({f"metric:{v}:{k}": _number(x) for k, x in m.items()})
    for c in checks:
        row[f"check:{c.name}"] = _number(c.measured)
        row[f"passed:{c.name}"] = bool(c.passed)
    row["passed"] = all(c.passed for c in checks)
    row["status"] = "failed" if stopped else "ok"
    row["error"] = "; ".join(f"variant {v!r} stopped: {why}" for v, why in stopped.items())
    row["wall_time"], row["batched"] = wall, batched
    return row


def failed_row(sweep: Sweep, point: RunPoint, error: str, wall: float, batched: bool = False) -> dict[str, Any]:
    row = base_row(sweep, point)
    row.update({"passed": False, "status": "failed", "error": error, "wall_time": wall, "batched": batched})
    return row


def _describe(exc: BaseException) -> str:
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    text = f"{type(exc).__name__}: {exc}"
    return text if where is None else f"{text} (at {where.filename.rsplit('/', 1)[-1]}:{where.lineno})"


def run_single(sweep: Sweep, point: RunPoint, trajectories: bool = False) -> tuple[dict[str, Any], dict]:
    """One run through :func:`cosim.study.run.run_study`: (row, {variant: frame} if ``trajectories``)."""
    from cosim.study.run import run_study

    start = time.perf_counter()
    try:
        loaded = loaded_study(sweep, run_study_data(sweep, point))
        outcome = run_study(loaded, None, quick=sweep.file.quick, variants=sweep.variants)
    except Exception as exc:  # recorded, the sweep goes on
        return failed_row(sweep, point, _describe(exc), time.perf_counter() - start), {}
    stopped = {v: r.stop_reason() for v, r in outcome.runs.items() if r.stopped}
    row = outcome_row(sweep, point, outcome.metrics, outcome.checks, stopped, time.perf_counter() - start, False)
    return row, ({v: r.frame for v, r in outcome.runs.items()} if trajectories else {})


# -- batched -------------------------------------------------------------------------------
@dataclass
class _VariantPlan:
    """A variant built once, and where each swept value goes in the fused loop's vectors."""

    built: Any
    fields: dict
    settings: Any
    sym: Any
    p: dict[str, int]        # sweep key -> index in the parameter vector
    x: dict[str, int]        # sweep key -> index in the initial states
    noise: dict[str, str]    # sweep key -> noise signal name
    samples: dict[str, np.ndarray] | None = None  # the noise blocks' samples as built


@dataclass
class _Plan:
    loaded: Any
    variants: dict[str, _VariantPlan]


_PLANS: dict[tuple, _Plan | None] = {}  # per worker process: built once per sweep and set of keys


def _variant_plan(loaded: Any, built: Any, fields: dict, keys: list[str], data: dict, quick: bool) -> _VariantPlan | None:
    from cosim.fused import symbolic_system
    from cosim.study.run import _settings

    from cosim.fields.neighbours import has_slots

    cfg = built.config
    if not cfg.simulation.fused or built.relative or has_slots(built.system):  # slots: refilled during a run
        return None
    sym = symbolic_system(built.system, cfg.simulation.step)
    errors = {(s.block, k) for s in cfg.signals.values() if isinstance(s, S.ParameterErrorSpec) for k in s.parameters}
    plan = _VariantPlan(built, fields, _settings(cfg, quick), sym, {}, {}, {})
    for key in keys:
        path = full_path(key, data)
        if path[0] == "blocks" and len(path) == 4 and path[2] == "parameters":
            name = f"{path[1]}.{path[3]}"
            if name not in sym.params or (path[1], path[3]) in errors:
                return None
            plan.p[key] = sym.params.index(name)
        elif path[0] == "blocks" and len(path) == 4 and path[2] == "start":
            if f"{path[1]}.{path[3]}" not in sym.states:
                return None
            plan.x[key] = sym.states.index(f"{path[1]}.{path[3]}")
        elif path[0] == "signals" and len(path) == 3 and path[1] in cfg.signals:
            spec = cfg.signals[path[1]]
            if isinstance(spec, (S.UniformNoiseSpec, S.GaussianNoiseSpec)) and path[2] in NOISE_FIELDS:
                plan.noise[key] = path[1]
            elif isinstance(spec, S.SaturationSpec) and spec.relative is None and path[2] in ("lower", "upper") \
                    and f"{path[1]}.{path[2]}" in sym.params:
                plan.p[key] = sym.params.index(f"{path[1]}.{path[2]}")
            else:
                return None
        elif path[0] == "signals" and len(path) == 4 and path[2] == "parameters" and path[1] in cfg.signals \
                and isinstance(cfg.signals[path[1]], S.ParameterErrorSpec):
            name = f"{cfg.signals[path[1]].block}.{path[3]}"  # the parameter the erring block uses
            if name not in sym.params:
                return None
            plan.p[key] = sym.params.index(name)
        elif path[0] == "signals" and len(path) in (3, 4) and path[1] not in cfg.signals:
            continue  # a signal the variant removed: the value has no effect on it
        else:
            return None
    return plan


def batch_plan(sweep: Sweep, point: RunPoint) -> _Plan | None:
    """The batch plan for runs like ``point`` (None when some value cannot be batched)."""
    from cosim.study.run import prepare

    keys = [k for k, _ in run_values(sweep, point)]
    cache_key = (sweep.source, sweep.study_text_hash(), tuple(keys), tuple(sweep.variants or ()), sweep.file.quick)
    if cache_key not in _PLANS:
        data = run_study_data(sweep, point)
        loaded = loaded_study(sweep, data)
        built, fields = prepare(loaded, sweep.file.quick)
        names = sweep.variants or list(built)
        plans = {v: _variant_plan(loaded, built[v], fields[v], keys, data, sweep.file.quick) for v in names}
        _PLANS[cache_key] = None if any(p is None for p in plans.values()) else _Plan(loaded, plans)
    return _PLANS[cache_key]


def _noise_samples(plan: _VariantPlan, changes: dict[str, dict[str, Any]], n: int) -> np.ndarray:
    """The (n, nw) samples of the variant's noise blocks, with the run's seeds and ranges: a
    changed seed re-draws the block's table; other changes build the block from its spec."""
    from cosim.study.build import _channels, _signal_block

    cfg, h, t0 = plan.built.config, plan.settings.step, plan.settings.start_time
    if plan.samples is None:
        plan.samples = {name: blk.symbolic(h).samples(t0, h, n) for name, blk in plan.built.system.blocks.items()
                        if blk.symbolic(h).nw}
    cols = []
    for name, samples in plan.samples.items():
        change = changes.get(name)
        if not change:
            cols.append(samples)
        elif set(change) == {"seed"}:
            blk = copy.copy(plan.built.system.blocks[name])
            blk.seed = int(change["seed"])
            cols.append(blk.draw(t0, h, n))
        else:
            spec = type(cfg.signals[name]).model_validate({**cfg.signals[name].model_dump(), **change})
            cols.append(_signal_block(name, spec, _channels(spec.at), None).symbolic(h).samples(t0, h, n))
    return np.hstack(cols) if cols else np.zeros((n, 0))


def _vectors(plan: _VariantPlan, values: list[tuple[str, Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """(x0, p, w, parameters) of one run of a batched variant."""
    x0, p = plan.sym.x0.copy(), plan.sym.p0.copy()
    params = dict(plan.built.parameters)
    changes: dict[str, dict[str, Any]] = {}
    for key, value in values:
        if key in plan.p:
            p[plan.p[key]] = float(value)
            name = plan.sym.params[plan.p[key]]
            if name in params:
                params[name] = float(value)
        elif key in plan.x:
            x0[plan.x[key]] = float(value)
        elif key in plan.noise:
            changes.setdefault(plan.noise[key], {})[key.rsplit(".", 1)[1]] = value
    return x0, p, _noise_samples(plan, changes, plan.settings.steps + 2), params


def _same_as_built(sweep: Sweep, plan: _Plan, point: RunPoint, vectors: dict[str, tuple]) -> bool:
    """Whether the run's vectors equal those of its own fully built system (a guard)."""
    from cosim.fused import symbolic_system
    from cosim.study.run import prepare

    built, _ = prepare(loaded_study(sweep, run_study_data(sweep, point)), sweep.file.quick)
    for v, vp in plan.variants.items():
        sym = symbolic_system(built[v].system, vp.settings.step)
        x0, p, w, _ = vectors[v]
        if not (np.array_equal(sym.x0, x0) and np.array_equal(sym.p0, p)
                and np.array_equal(sym.samples(vp.settings.start_time, vp.settings.step, len(w)), w)):
            return False
    return True


def _simulate_batch(vp: _VariantPlan, x0: np.ndarray, p: np.ndarray, w: np.ndarray, size: int,
                    compile: bool) -> Any:
    """The batch's :class:`cosim.master.BatchResult`; compiled C unless ``compile`` is False or no C
    compiler works."""
    from cosim.master import run_fused_batch

    if compile:
        try:
            return run_fused_batch(vp.built.system, vp.settings.model_copy(update={"compile_c": True}), x0, p, w, size)
        except Exception as exc:  # no compiler (or cache): CasADi's virtual machine, same numbers
            log.warning("batched runs not compiled (%s); running them in CasADi's virtual machine", exc)
    return run_fused_batch(vp.built.system, vp.settings, x0, p, w, size)


def _judged(plan: _Plan, results: dict[str, Any], vectors: list[dict], complete: list[int],
            run_of) -> dict[int, tuple[dict, list]]:
    """The metrics and checks of the ``complete`` runs (none stopped), measured over the batch at
    once (:mod:`cosim.study.batch_measures`); {} when that fails (each run is then judged alone)."""
    from cosim.study.batch_measures import RunBatch, judge_batch

    if not complete:
        return {}
    try:
        every = len(complete) == len(vectors)  # then no copy of the rows
        batches = {v: RunBatch(r.times, r.rows if every else r.rows[complete], r.columns,
                               [vectors[i][v][3] for i in complete]) for v, r in results.items()}
        judged = judge_batch(plan.loaded.config, batches, lambda k, v: run_of(complete[k], v))
    except Exception as exc:  # noqa: BLE001 - the runs are judged one by one instead, errors as rows
        log.debug("batch judging failed (%s); judging run by run", exc)
        return {}
    return dict(zip(complete, judged))


def run_batch(sweep: Sweep, points: list[RunPoint], trajectories: bool = False,
              size: int = 64, compile: bool = True) -> list[tuple[dict[str, Any], dict]]:
    """Rows of ``points`` (and frames if ``trajectories``): batched when the plan allows, else
    one at a time (also when a batch fails as a whole). ``size`` runs per call (a smaller batch
    is padded: the same compiled function serves every task); ``compile``: as compiled C. Each
    group of ``size`` runs is simulated, then the runs of it that reached their stop time are
    measured together, on the group's arrays (memory: one group's results at a time)."""
    try:
        plan = batch_plan(sweep, points[0])
    except Exception:
        plan = None  # the single runs record the error
    if plan is None:
        return [run_single(sweep, pt, trajectories) for pt in points]
    good, bad = [], []
    for pt in points:  # values a batch cannot take (a name instead of a number) run alone
        (good if all(isinstance(v, (int, float)) for _, v in pt.values) else bad).append(pt)
    try:
        last = {v: _vectors(vp, run_values(sweep, good[-1])) for v, vp in plan.variants.items()} if good else {}
        if good and not _same_as_built(sweep, plan, good[-1], last):
            raise RuntimeError("batched vectors differ from the built system's")
    except Exception:
        return [run_single(sweep, pt, trajectories) for pt in points]
    out = []
    for a in range(0, len(good), size):
        out += _group(sweep, plan, good[a:a + size], trajectories, size, compile)
    return out + [run_single(sweep, pt, trajectories) for pt in bad]


def _group(sweep: Sweep, plan: _Plan, points: list[RunPoint], trajectories: bool, size: int,
           compile: bool) -> list[tuple[dict[str, Any], dict]]:
    """Rows of at most ``size`` runs simulated in one batch (one at a time if the batch fails)."""
    from cosim.study.run import PlannerPaths, judge, make_run

    start = time.perf_counter()
    try:
        vectors = [{v: _vectors(vp, run_values(sweep, pt)) for v, vp in plan.variants.items()} for pt in points]
        results = {}
        for v, vp in plan.variants.items():
            x0 = np.array([vec[v][0] for vec in vectors])
            p = np.array([vec[v][1] for vec in vectors])
            w = np.array([vec[v][2] for vec in vectors])
            results[v] = _simulate_batch(vp, x0, p, w, size, compile)
    except Exception:
        return [run_single(sweep, pt, trajectories) for pt in points]
    planner = PlannerPaths()
    made: dict[tuple[int, str], Any] = {}

    def run_of(i: int, v: str):
        if (i, v) not in made:
            vp, res = plan.variants[v], results[v].result(i)
            made[i, v] = make_run(vp.built, res.frame, res.stopped, vp.fields, planner, vectors[i][v][3])
        return made[i, v]

    complete = [i for i in range(len(points)) if all(r.stopped[i] is None for r in results.values())]
    judged = _judged(plan, results, vectors, complete, run_of)
    share = (time.perf_counter() - start) / len(points)  # the group's time, shared equally
    out = []
    for i, pt in enumerate(points):
        t = time.perf_counter()
        try:
            metrics, checks = judged[i] if i in judged else judge(plan.loaded.config,
                                                                  {v: run_of(i, v) for v in plan.variants})
        except Exception as exc:
            out.append((failed_row(sweep, pt, _describe(exc), share + time.perf_counter() - t, True), {}))
            continue
        stopped = {v: run_of(i, v).stop_reason() for v, r in results.items() if r.stopped[i]}
        row = outcome_row(sweep, pt, metrics, checks, stopped, share + time.perf_counter() - t, True)
        out.append((row, {v: run_of(i, v).frame for v in plan.variants} if trajectories else {}))
    return out


def rows_frame(rows: list[dict[str, Any]], columns: list[str], numeric: set[str] = frozenset()) -> pd.DataFrame:
    """Rows as a DataFrame with the sweep's columns in order and stable types (NaN for a
    failed run's measurements, False for its verdicts); swept values are floats for the keys in
    ``numeric``, else text, so every part of the dataset has the same schema."""
    frame = pd.DataFrame(rows).reindex(columns=columns)
    for c in columns:
        if c.startswith(("metric:", "check:")) or c == "wall_time" or c in numeric:
            frame[c] = frame[c].astype(float)
        elif c.startswith("passed") or c == "batched":
            frame[c] = frame[c].eq(True)
        elif c == "seed":
            frame[c] = frame[c].astype("Int64")
        else:
            frame[c] = frame[c].map(lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v))
    return frame
