"""Run a study: validate, build every variant's System, simulate, measure, check, write.

    outcome = run_study("studies/paper/7_2_guidance_tracking.yaml", "out/7_2")
    outcome.passed, [c.as_dict() for c in outcome.checks]

DIR receives ``results.csv`` and ``results.parquet`` (the base run: ``time``, then
``block.variable`` columns), ``summary.json`` (study name, metrics per variant, each
check's name, measured value, bound and verdict), the PNG plots, and one folder per
variant with its own results and plots. Everything is written into a temporary folder
next to DIR and renamed at the end (:func:`cosim.outdir.output_folder`), so an interrupted run
leaves no half-written DIR; DIR is replaced only if an earlier run wrote it (its marker file).
``quick=True`` uses the study's ``simulation.quick.stop_time`` (the test suite).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cosim.limits import LimitError, check_run
from cosim.outdir import check_folder, output_folder
from cosim.progress import bar as progress_bar
from cosim.provenance import provenance
from cosim.study import schema as S
from cosim.study.build import Built, build_fields, build_system, effective_config, stop_time, validate_references
from cosim.study.checks import CheckResult, Run, evaluate, safe_measure
from cosim.study import plots as P
from cosim.study.plots import write_plots
from cosim.study.schema import LoadedStudy, load_study


@dataclass
class StudyOutcome:
    """What a run produced: the checks, metrics (variant -> name -> value), the runs and files."""

    name: str
    checks: list[CheckResult]
    metrics: dict[str, dict[str, float]]
    runs: dict[str, Run]
    out_dir: Path | None
    notes: dict[str, Any] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


class PlannerPaths:
    """The HPF planner's path (eq 2) from a start, by ``cosim.fields.gradient_path``, at least
    1.5 times ``length`` (the robot's path length) long unless it reaches the field's target
    first. Kept per (field, start) so that the checks and plots of a study share it."""

    MAX_POINTS = 5_000  # a runaway robot's long path gets a coarser step, not an endless planner

    def __init__(self) -> None:
        self._paths: dict[tuple, tuple[Any, float, np.ndarray]] = {}

    def __call__(self, fld: Any, start: np.ndarray, length: float) -> np.ndarray:
        from cosim.fields.path import gradient_path

        if not np.isfinite(length):
            raise ValueError(f"the robot's path length is not finite ({length}): no planner path to compare")
        key = (id(fld), *np.round(np.asarray(start, float), 12))
        if key not in self._paths or self._paths[key][1] < 1.5 * length:  # the field is kept: its id stays unique
            step = max(min(0.05, max(length, 1e-3) / 2000), 1.5 * length / self.MAX_POINTS)
            path = gradient_path(fld, np.asarray(start, float), step=step, tol=step, max_length=1.5 * length + 10 * step)
            self._paths[key] = (fld, 1.5 * length, path)
        return self._paths[key][2]


def _settings(config: S.StudyConfig, quick: bool) -> Any:
    from cosim.simulate import Settings

    sim = config.simulation
    return Settings(stop_time=stop_time(config, quick), step=sim.step, algorithm=sim.master, fused=sim.fused, substeps=sim.substeps,
                    rtol=sim.tolerance, progress=sim.progress)


def _simulate(built: Built, quick: bool, loaded: LoadedStudy | None = None) -> tuple[pd.DataFrame, str | None]:
    """Simulate one built variant. An FMU failing before or in the first step (instantiation, an
    error returned at t = 0, by the first doStep too) is a StudyError at its block naming the FMU
    file (failures later stop the run, rows kept)."""
    from cosim.blocks.fmu_api import FMUError
    from cosim.simulate import simulate

    try:
        result = simulate(built.system, _settings(built.config, quick))
        if result.failure is not None and not result.statistics.get("steps") and loaded is not None:
            failure = result.failure
            fmu = getattr(built.system.blocks.get(failure.block), "fmu_name", None)
            raise failure.with_file(fmu) if fmu and failure.function else failure
    except FMUError as exc:
        if loaded is None:
            raise
        block = getattr(exc, "block", None)
        raise loaded.error(("blocks", block) if block in built.config.blocks else ("blocks",), str(exc)) from None
    return result.frame, result.stopped


def with_relative_limits(loaded: LoadedStudy, variant: str, fields: dict[str, Any], built: Built,
                         quick: bool = False) -> tuple[Built, dict[str, Any]]:
    """``built`` rebuilt with each relative saturation's limits C * max_t |u| taken from a
    reference run without those saturations (eq 58); also returns the peaks and limits."""
    ref = build_system(loaded, variant, fields, without=tuple(built.relative))
    frame, _ = _simulate(ref, quick, loaded)
    limits, notes = {}, {}
    for name, s in built.relative.items():
        peak = float(np.abs(frame[[ref.sources[t] for t in s.at]].to_numpy()).max())
        limits[name] = s.relative * peak  # eq 58: T_m = C * max(max_t |T_R|, max_t |T_L|)
        notes[name] = {"unsaturated_peak": peak, "C": s.relative, "limit": limits[name]}
    return build_system(loaded, variant, fields, limits=limits), notes


def _robots(cfg: S.StudyConfig, columns: list[str]) -> list[str]:
    if cfg.outputs.robots is not None:
        return list(cfg.outputs.robots)
    names = list(cfg.blocks) if cfg.system is None else list(dict.fromkeys(c.split(".", 1)[0] for c in columns if "." in c))
    return [b for b in names if (b not in cfg.blocks or cfg.blocks[b].field is None)
            and {f"{b}.x", f"{b}.y", f"{b}.theta"} <= set(columns)]


def _robot_field(cfg: S.StudyConfig, built: Built, robot: str, fields: dict[str, Any]) -> Any | None:
    """The field whose block reads this robot's x (None if there is none)."""
    for name, spec in cfg.blocks.items():
        if spec.field is not None and built.sources.get(f"{name}.x") == f"{robot}.x":
            return fields[spec.field]
    return next(iter(fields.values()), None)


def prepare(loaded: LoadedStudy, quick: bool = False) -> tuple[dict[str, Built], dict[str, dict[str, Any]]]:
    """Load the fields and build (so validate) every variant, with placeholder limits for
    relative saturations; returns the built variants and each variant's fields."""
    built, fields, cache = {}, {}, {}
    for v in loaded.config.variant_names():
        fields[v] = build_fields(loaded, v, cache)
        cfg = effective_config(loaded, v)
        rel = {n: 1.0 for n, s in cfg.signals.items() if isinstance(s, S.SaturationSpec) and s.relative is not None}
        built[v] = build_system(loaded, v, fields[v], limits=rel)
    validate_references(loaded, built, fields["base"], quick, variant_fields=fields)
    for v, b in built.items():
        _check_size(loaded, v, b, quick)
    return built, fields


def _check_size(loaded: LoadedStudy, variant: str, built: Built, quick: bool) -> None:
    """The run's steps and result memory are within :mod:`cosim.limits` (else a StudyError at the
    variant's simulation, or the study's stop_time)."""
    try:
        check_run(built.system, _settings(built.config, quick))
    except LimitError as exc:
        over = loaded.config.variants[variant].simulation if variant != "base" else None
        key = "substeps" if "substeps" in str(exc) else "stop_time"
        keys = ("quick", "stop_time") if quick and key == "stop_time" else (key,)
        mine = over is not None and getattr(over, keys[0]) is not None
        raise loaded.error(("variants", variant, "simulation", *keys) if mine else ("simulation", *keys), str(exc)) from None


def make_run(b: Built, frame: pd.DataFrame, stopped: str | None, fields: dict[str, Any], planner: PlannerPaths,
             parameters: dict[str, float] | None = None) -> Run:
    """A simulated variant as the checks see it (``parameters`` replaces the built ones)."""
    robots = _robots(b.config, list(frame.columns))
    return Run(frame, fields, planner, stopped,
               {r: f for r in robots if (f := _robot_field(b.config, b, r, fields)) is not None},
               b.parameters if parameters is None else parameters)


def judge(cfg: S.StudyConfig, runs: dict[str, Run]) -> tuple[dict[str, dict[str, float]], list[CheckResult]]:
    """Every metric on every run (variant -> name -> value) and every check of the study."""
    metrics = {v: {name: safe_measure(m.model_copy(update={"variant": v}), runs[v])
                   for name, m in cfg.metrics.items()} for v in runs}
    return metrics, [evaluate(c, runs, metrics) for c in cfg.checks]


def run_study(study: str | Path | LoadedStudy, out_dir: str | Path | None, quick: bool = False,
              force: bool = False, variants: list[str] | None = None) -> StudyOutcome:
    """Run every variant of ``study`` (or only ``variants``, with ``out_dir`` None: a sweep's run),
    evaluate its checks and (if ``out_dir``) write the outputs.

    ``out_dir`` must be missing, empty or a folder an earlier run wrote (``force=True`` replaces
    any other folder): see :mod:`cosim.outdir`. Raises :class:`cosim.study.loader.StudyError` on
    invalid input and :class:`cosim.outdir.OutputError` on an unusable ``out_dir``, before
    anything is simulated or written."""
    if out_dir is not None:
        check_folder(out_dir, force)
    loaded = study if isinstance(study, LoadedStudy) else load_study(study)
    cfg = loaded.config
    built, fields = prepare(loaded, quick)
    if variants is not None:
        built = {v: b for v, b in built.items() if v in variants}
    planner = PlannerPaths()
    runs: dict[str, Run] = {}
    notes: dict[str, Any] = {}
    with progress_bar(len(built), cfg.name, "run", False if variants is not None else cfg.simulation.progress,
                      delay=1.0) as bar:
        for v, b in built.items():
            if b.relative:
                b, notes[v] = with_relative_limits(loaded, v, fields[v], b, quick)
                built[v] = b
            frame, stopped = _simulate(b, quick, loaded)
            bar.update(1)
            if stopped:
                notes.setdefault(v, {})["stopped"] = stopped
            runs[v] = make_run(b, frame, stopped, fields[v], planner)
    metrics, checks = judge(cfg, runs)
    outcome = StudyOutcome(cfg.name, checks, metrics, runs, None, notes)
    if out_dir is not None:
        outcome.out_dir = _write(loaded, built, outcome, Path(out_dir), quick, force)
    return outcome


def decor(cfg: S.StudyConfig, b: Built, variant: str, fld: Any | None) -> P.Decor:
    """What the plots of ``variant`` draw beyond its results: units, the command feeding each
    applied input, targets (final-distance points, the field's target) and check bounds."""
    units = {f"{n}.{p.name}": p.unit for n, blk in b.system.blocks.items()
             for p in (*blk.inputs.values(), *blk.outputs.values()) if p.unit}
    wired = {dst.strip(): src.strip() for src, dst in (c.split("->") for c in cfg.connections)}
    commanded = {b.sources[dst]: src for dst, src in wired.items() if dst in b.sources and b.sources[dst] != src}
    for applied, cmd in commanded.items():
        units.setdefault(applied, units.get(cmd, ""))
    targets: list[tuple[float, float]] = []
    bounds: list[P.Bound] = []
    for c in cfg.checks:
        m = c.measure
        if getattr(m, "variant", None) != variant:
            continue
        if isinstance(m, S.FinalDistance):
            targets.append(tuple(m.point))
            bounds.append(P.Bound("distance_to", None, c.max, m.by or 0.0, f"{c.name}: {c.max:g} m", tuple(m.point)))
        elif isinstance(m, S.Band):
            lim = c.max if c.max is not None else c.min
            bounds.append(P.Bound(m.signal, m.center - lim, m.center + lim, m.after, f"{c.name} (+-{lim:g})"))
        elif isinstance(m, S.MinDistance) and c.min is not None:
            bounds.append(P.Bound("distance", c.min, None, 0.0, f"{c.name}: {c.min:g} m"))
    ws = getattr(fld, "workspace", None)
    if ws is not None and getattr(ws, "target", None) is not None:
        targets.append(tuple(float(x) for x in ws.target))
    return P.Decor(units, commanded, list(dict.fromkeys(targets)), bounds)


def _controls(cfg: S.StudyConfig, b: Built, robots: list[str]) -> list[str]:
    return cfg.outputs.controls or [b.sources[f"{r}.{i}"] for r in robots
                                    for i in b.system.blocks[r].inputs if f"{r}.{i}" in b.sources]


def _planner(run: Run) -> P.Planner | None:
    if run.planner is None or not run.robot_fields:
        return None
    return partial(_planner_or_none, run.robot_fields, run.planner)  # each robot over its own field


def write_figures(cfg: S.StudyConfig, built: dict[str, Built], runs: dict[str, Run], out: Path) -> list[str]:
    """``figure_<n>.png`` for each of ``outputs.figures`` (the paper's numbering)."""
    written = []
    for name, spec in sorted(cfg.outputs.figures.items(), key=lambda kv: int(kv[0].split("_")[1])):
        number = name.split("_")[1]
        run, b = runs[spec.variant], built[spec.variant]
        robots = spec.robots or _robots(b.config, list(run.frame.columns))
        fld = run.robot_fields.get(robots[0]) if robots else None
        d = decor(cfg, b, spec.variant, fld)
        title = f"figure {number}" + (f": {spec.caption}" if spec.caption else "") + \
            ("" if spec.variant == "base" or spec.plot == "variants" else f" ({spec.variant})")
        if spec.plot == "trajectory":
            fig = P.trajectory_figure({spec.variant: run.frame}, robots, fld, _planner(run), title, d)
        elif spec.plot == "variants":
            names = spec.variants or list(runs)
            fig = P.trajectory_figure({v: runs[v].frame for v in names}, robots, fld, _planner(run), title,
                                      P.Decor(d.units, d.commanded, d.targets, ()))
        elif spec.plot == "position":
            fig = P.position_figure(run.frame, robots, title, d)
        elif spec.plot == "motion":
            fig = P.motion_figure(run.frame, robots, title, d)
        elif spec.plot == "controls":
            controls = [c for c in _controls(cfg, b, robots)]
            fig = P.controls_figure(run.frame, controls, title, d)
        else:
            fig = P.distance_figure(run.frame, robots, title, d)
        written.append(P.save(fig, out / f"{name}.png"))
    return written


def _write(loaded: LoadedStudy, built: dict[str, Built], outcome: StudyOutcome, out: Path, quick: bool,
           force: bool) -> Path:
    cfg = loaded.config
    with output_folder(out, force) as tmp:
        base_fields = outcome.runs["base"].fields
        frames = {v: r.frame for v, r in outcome.runs.items()  # variants over the same fields
                  if all(r.fields.get(k) is f for k, f in base_fields.items())}
        for v, run in outcome.runs.items():
            where = tmp if v == "base" else tmp / v
            where.mkdir(exist_ok=True)
            run.frame.to_csv(where / "results.csv", index=False)
            run.frame.to_parquet(where / "results.parquet", index=False)
            b = built[v]
            robots = _robots(b.config, list(run.frame.columns))
            fld = run.robot_fields.get(robots[0]) if robots else None  # the background: the first robot's field
            title = cfg.name if v == "base" else f"{cfg.name} ({v})"
            write_plots(where, run.frame, cfg.outputs.plots if robots else [], robots, _controls(cfg, b, robots), fld,
                        _planner(run), title, compare=frames if v == "base" else None, decor=decor(cfg, b, v, fld))
            if cfg.robots is not None:  # the multi-robot figures, table and animation (cosim.study.fleet_plots)
                from cosim.study.fleet_plots import write_fleet
                from cosim.study.robots import robots_of

                write_fleet(where, run.frame, robots_of(cfg), {r: [b.sources[f"{r}.{i}"] for i in b.system.blocks[r].inputs]
                            for r in robots_of(cfg).all_members()}, title, animate=v == "base")
        figures = write_figures(cfg, built, outcome.runs, tmp)
        summary = {
            "study": cfg.name, "description": cfg.description.strip(), "quick": quick,
            "stop_time": {v: float(r.frame["time"].iloc[-1]) if len(r.frame) else None for v, r in outcome.runs.items()},
            "metrics": {v: {k: _json(x) for k, x in m.items()} for v, m in outcome.metrics.items()},
            "checks": [c.as_dict() for c in outcome.checks], "passed": outcome.passed, "notes": outcome.notes,
            "figures": figures,
            "provenance": provenance(loaded.source),
        }
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return out


def _planner_or_none(own: dict[str, Any], paths: PlannerPaths, robot: str, p0: np.ndarray,
                     length: float) -> np.ndarray | None:
    """For the plots: the robot's planner path over its own field; None without one (no field,
    or a path of infinite length)."""
    try:
        return paths(own[robot], p0, length) if robot in own else None
    except ValueError:
        return None


def _json(x: float) -> float | str:
    return x if math.isfinite(x) else str(x)
