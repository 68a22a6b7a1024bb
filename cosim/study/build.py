"""StudyConfig -> System, one to one: each entry of ``blocks`` and ``signals`` becomes a
block, each connection a connection. Signals are inserted in front of the inputs they act
on, in the order they are listed (noise then saturation: ``src -> noise -> sat -> input``).

    loaded = load_study("studies/paper/7_2_guidance_tracking.yaml")
    fields = build_fields(loaded)
    built = build_system(loaded, "base", fields)      # Built(system, config, sources, ...)

Every name is checked here with the line it came from (unknown blocks, variables,
parameters, fields, variants, metrics), so a bad study fails before anything runs.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any, Mapping

from pydantic import ValidationError

from cosim.study import schema as S
from cosim.study.expressions import Expression, ExpressionError
from cosim.study.schema import LoadedStudy, StudyConfig


def _hint(name: str, known: list[str]) -> str:
    close = difflib.get_close_matches(name, known, n=3)
    return f"; did you mean {', '.join(map(repr, close))}?" if close else f"; known: {', '.join(known) or 'none'}"


@dataclass
class Built:
    """A variant's System with the effective config and where each input gets its value."""

    system: Any
    config: StudyConfig
    sources: dict[str, str]  # input "block.var" -> source "block.var" (after signals are inserted)
    relative: dict[str, S.SaturationSpec]  # relative saturations (limits from a reference run)
    columns: list[str]
    parameters: dict[str, float] = dc_field(default_factory=dict)  # "block.parameter" -> value, for expressions


def build_fields(loaded: LoadedStudy, variant: str = "base", cache: dict | None = None) -> dict[str, Any]:
    """Load each field of ``variant`` (a file relative to the study, or an inline spec) with
    ``cosim.fields.load_field``; ``cache`` (spec text -> Field) shares fields between variants."""
    from cosim.fields.block import load_field
    from cosim.fields.errors import FieldError

    cfg = loaded.config
    specs = cfg.field_specs()
    changed = cfg.variants[variant].fields if variant != "base" else {}
    for name in changed:
        if name not in specs:
            raise loaded.error(("variants", variant, "fields", name), f"unknown field {name!r}{_hint(name, list(specs))}")
    out = {}
    cache = {} if cache is None else cache
    for name, spec in {**specs, **changed}.items():
        if name in changed:
            path: tuple = ("variants", variant, "fields", name)
        else:
            path = ("field",) if cfg.field is not None else ("fields", name)
        key = repr(spec)
        if key not in cache:
            try:
                cache[key] = load_field(loaded.base / spec) if isinstance(spec, str) else load_field(spec, base=loaded.base)
            except FieldError as exc:  # an inline spec's error at the study's own line; a file's names its file
                if isinstance(spec, str) or exc.source is None:
                    raise loaded.error(path, f"field {name!r}: {exc}") from None
                raise loaded.error(path + exc.path, exc.message) from None
            except (ValueError, OSError) as exc:
                raise loaded.error(path, f"field {name!r}: {exc}") from None
        out[name] = cache[key]
    return out


def effective_config(loaded: LoadedStudy, variant: str) -> StudyConfig:
    """The study with ``variant``'s changes applied (``"base"``: the study itself)."""
    cfg = loaded.config
    if variant == "base":
        return cfg
    if variant not in cfg.variants:
        raise loaded.error(("variants",), f"unknown variant {variant!r}{_hint(variant, cfg.variant_names())}")
    v = cfg.variants[variant]
    blocks = {n: b.model_copy(deep=True) for n, b in cfg.blocks.items()}
    for what, changes in (("parameters", v.parameters), ("start", v.start)):
        for ref, value in changes.items():
            block, var = ref.split(".", 1)
            if block not in blocks and cfg.system is not None:
                continue  # an SSP component: set when the SSP is read (_ssp_blocks checks the name)
            if block not in blocks:
                raise loaded.error(("variants", variant, what, ref),
                                   f"unknown block {block!r}{_hint(block, list(blocks))}")
            if blocks[block].field is not None:
                raise loaded.error(("variants", variant, what, ref),
                                   f"block {block!r} is a field block (field {blocks[block].field!r}): field blocks "
                                   f"take no {what}; change the field with the variant's 'fields' key instead")
            merged = {**getattr(blocks[block], what), var: value}
            blocks[block] = blocks[block].model_copy(update={what: merged})
    signals = dict(cfg.signals)
    for name, spec in v.signals.items():
        if spec is None:
            if name not in signals:
                raise loaded.error(("variants", variant, "signals", name),
                                   f"cannot remove unknown signal {name!r}{_hint(name, list(signals))}")
            signals.pop(name)
        else:
            signals[name] = spec
    sim = cfg.simulation
    if v.simulation is not None:
        merged = {**sim.model_dump(), **v.simulation.model_dump(exclude_none=True)}
        try:
            sim = S.SimulationSpec.model_validate(merged)
        except ValidationError as exc:
            raise loaded.error(("variants", variant, "simulation"), exc.errors()[0]["msg"].removeprefix("Value error, ")) \
                from None
    return cfg.model_copy(update={"blocks": blocks, "signals": signals, "simulation": sim})


def _variant_path(loaded: LoadedStudy, variant: str, *path: Any) -> tuple:
    """Key path of a value that a variant may have changed (for error lines)."""
    if variant != "base" and len(path) >= 2 and path[0] == "blocks":
        for what in ("parameters", "start"):
            ref = f"{path[1]}.{path[-1]}"
            if len(path) == 4 and path[2] == what and ref in getattr(loaded.config.variants[variant], what):
                return ("variants", variant, what, ref)
    if variant != "base" and path[:1] == ("signals",) and path[1] in loaded.config.variants[variant].signals:
        return ("variants", variant, *path)
    return tuple(path)


def _model_block(loaded: LoadedStudy, variant: str, name: str, spec: S.BlockSpec,
                 errors: Mapping[str, tuple[str, float]]) -> Any:
    """A ModelBlock; ``errors`` maps parameter -> (parameter_error signal, value)."""
    import cosim.models
    from cosim.blocks.model_block import ModelBlock

    try:
        model = cosim.models.get(spec.model)
    except KeyError as exc:
        raise loaded.error(("blocks", name, "model"), str(exc)) from None
    for what, given, known in (("parameters", spec.parameters, model.params), ("start", spec.start, model.states),
                               ("inputs", spec.inputs, model.inputs)):
        for key in given:
            if key not in known:
                raise loaded.error(_variant_path(loaded, variant, "blocks", name, what, key),
                                   f"model {spec.model!r} has no {what[:-1] if what != 'start' else 'state'} "
                                   f"{key!r}{_hint(key, list(known))}")
    for key, value in spec.parameters.items():
        try:
            model.param_vector({key: value})  # a number, or one of the parameter's named choices
        except ValueError as exc:
            raise loaded.error(_variant_path(loaded, variant, "blocks", name, "parameters", key), str(exc)) from None
    for key, (signal, _) in errors.items():
        if key not in model.params:
            raise loaded.error(_variant_path(loaded, variant, "signals", signal, "parameters", key),
                               f"model {spec.model!r} has no parameter {key!r}{_hint(key, list(model.params))}")
    params = {**spec.parameters, **{k: v for k, (_, v) in errors.items()}}
    return ModelBlock(name, model, params=params, start=spec.start, inputs=spec.inputs, substeps=spec.substeps)


def _fmu_block(loaded: LoadedStudy, name: str, spec: S.BlockSpec, errors: Mapping[str, tuple[str, float]]) -> Any:
    """An FMUBlock (the FMU checks the names of parameters, starts and inputs)."""
    from cosim.blocks.fmu_api import FMUError
    from cosim.blocks.fmu_block import FMUBlock

    path = loaded.base / spec.fmu
    if not path.is_file():
        raise loaded.error(("blocks", name, "fmu"), f"no FMU file {str(path)!r}")
    try:
        solver = {k: v for k, v in (("integrator", spec.integrator), ("rtol", spec.rtol), ("isolation", spec.isolation),
                                    ("call_timeout", spec.call_timeout)) if v is not None}
        block = FMUBlock(name, path, params={**spec.parameters, **{k: v for k, (_, v) in errors.items()}},
                         start=spec.start, inputs=spec.inputs, substeps=spec.substeps, **solver)
    except (ValueError, KeyError, FMUError) as exc:  # FMUError: unsupported or unsafe archives, load failures
        raise loaded.error(("blocks", name), str(exc)) from None
    for i, change in enumerate(spec.schedule):
        try:
            block.schedule = tuple(sorted((*block.schedule, (change.at, block.tunable_values(change.parameters))),
                                          key=lambda entry: entry[0]))
        except ValueError as exc:
            raise loaded.error(("blocks", name, "schedule", i, "parameters"), str(exc)) from None
    return block


def _channels(at: list[str]) -> list[str]:
    """Channel names of a signal from the inputs it acts on: the variable, or block_variable on clashes."""
    vars_ = [ref.split(".", 1)[1] for ref in at]
    if len(set(vars_)) == len(vars_):
        return vars_
    return [ref.replace(".", "_") for ref in at]


def _signal_block(name: str, spec: Any, channels: list[str], limit: float | None) -> Any:
    from cosim.blocks import signals as sig

    if isinstance(spec, S.UniformNoiseSpec):
        return sig.UniformNoise(name, spec.low, spec.high, seed=spec.seed, sample_time=spec.sample_time,
                                channels=channels)
    if isinstance(spec, S.GaussianNoiseSpec):
        return sig.GaussianNoise(name, spec.std, mean=spec.mean, seed=spec.seed, sample_time=spec.sample_time,
                                 channels=channels)
    if isinstance(spec, S.SaturationSpec):
        if spec.relative is not None:
            return sig.Saturation(name, -limit, limit, channels=channels)  # eq 58: T_m = C max|T|
        return sig.Saturation(name, spec.lower, spec.upper, channels=channels)
    if isinstance(spec, S.GainSpec):
        return sig.Gain(name, spec.k, channels=channels)
    if isinstance(spec, S.DelaySpec):
        return sig.Delay(name, spec.delay, initial=spec.initial, channels=channels)
    raise TypeError(type(spec).__name__)


def _ssp_blocks(loaded: LoadedStudy, variant: str, cfg: StudyConfig) -> tuple[dict[str, Any], list[list[str]]]:
    """The blocks and connections of the study's ``system`` (an SSP, read by
    :func:`cosim.export.ssp_read.read_ssp`), with the variant's parameters and starts of its components."""
    from cosim.blocks.fmu_api import FMUError
    from cosim.export.ssp_read import SSPError, read_ssp

    values: dict[str, dict[str, Any]] = {}
    where: dict[str, tuple] = {}  # component -> the variant key that first sets one of its values
    if variant != "base":
        for what in ("parameters", "start"):
            for ref, value in getattr(loaded.config.variants[variant], what).items():
                block, var = ref.split(".", 1)
                if block not in cfg.blocks:
                    values.setdefault(block, {})[var] = value
                    where.setdefault(block, ("variants", variant, what, ref))
    path = loaded.base / cfg.system
    try:
        system, _ = read_ssp(path, values)
    except SSPError as exc:
        missing = next((b for b in where if f"no component {b!r}" in str(exc) or f"component {b!r} binds" in str(exc)),
                       None)
        raise loaded.error(where[missing] if missing else ("system",), str(exc)) from None
    except (ValueError, KeyError, FMUError) as exc:
        raise loaded.error(next(iter(where.values()), ("system",)) if values else ("system",), f"{path}: {exc}") \
            from None
    clash = sorted(set(system.blocks) & set(cfg.blocks))
    if clash:
        raise loaded.error(("blocks", clash[0]), f"block {clash[0]!r} is also a component of the system {cfg.system!r}")
    pairs = [[".".join(src), ".".join(dst)] for dst, src in system.sources.items()]
    return dict(system.blocks), pairs


def _blocks(loaded: LoadedStudy, variant: str, cfg: StudyConfig, signals: Mapping[str, Any],
            fields: Mapping[str, Any]) -> dict[str, Any]:
    """The model, FMU and field blocks, with the parameter errors applied."""
    from cosim.blocks.field_block import FieldBlock

    errors: dict[str, dict[str, tuple[str, float]]] = {}
    for sname, s in signals.items():
        if isinstance(s, S.ParameterErrorSpec):
            if s.block not in cfg.blocks or cfg.blocks[s.block].field is not None:
                models = [n for n, b in cfg.blocks.items() if b.field is None]
                raise loaded.error(_variant_path(loaded, variant, "signals", sname, "block"),
                                   f"unknown model or FMU block {s.block!r}{_hint(s.block, models)}")
            errors.setdefault(s.block, {}).update({k: (sname, v) for k, v in s.parameters.items()})
    blocks: dict[str, Any] = {}
    for name, spec in cfg.blocks.items():
        if "." in name:
            raise loaded.error(("blocks", name), "block names cannot contain '.'")
        if spec.model is not None:
            blocks[name] = _model_block(loaded, variant, name, spec, errors.get(name, {}))
        elif spec.fmu is not None:
            blocks[name] = _fmu_block(loaded, name, spec, errors.get(name, {}))
        elif spec.field not in fields:
            raise loaded.error(("blocks", name, "field"), f"unknown field {spec.field!r}{_hint(spec.field, list(fields))}")
        elif spec.target == "input":
            from cosim.blocks.field_block import MovingTargetFieldBlock
            from cosim.fields.errors import FieldError

            try:
                blocks[name] = MovingTargetFieldBlock(name, fields[spec.field])
            except FieldError as exc:
                raise loaded.error(("blocks", name, "target"), str(exc)) from None
        else:
            blocks[name] = FieldBlock(name, fields[spec.field])
    return blocks


def build_system(loaded: LoadedStudy, variant: str, fields: Mapping[str, Any],
                 limits: Mapping[str, float] | None = None, without: tuple[str, ...] = ()) -> Built:
    """The System of ``variant``. ``limits`` gives each relative saturation's limit C * peak
    (eq 58; without it those saturations are left out); ``without`` drops signals by name."""
    from cosim.errors import CompositionError
    from cosim.system import System

    cfg = effective_config(loaded, variant)
    signals = {n: s for n, s in cfg.signals.items() if n not in without}
    blocks = _blocks(loaded, variant, cfg, signals, fields)
    composed: list[list[str]] = []  # the SSP system's own connections
    if cfg.system is not None:
        ssp, composed = _ssp_blocks(loaded, variant, cfg)
        blocks = {**ssp, **blocks}

    def ref(text: str, role: str, path: tuple) -> str:
        block, var = text.split(".", 1)
        if block not in blocks:
            raise loaded.error(path, f"unknown block {block!r}{_hint(block, list(blocks))}")
        ports = blocks[block].outputs if role == "output" else blocks[block].inputs
        if var not in ports:
            raise loaded.error(path, f"block {block!r} has no {role} {var!r}{_hint(var, list(ports))}")
        return text

    sources: dict[str, str] = {dst: src for src, dst in composed}  # input -> its source, in connection order
    for i, c in enumerate(cfg.connections):
        src, dst = (s.strip() for s in c.split("->"))
        ref(src, "output", ("connections", i))
        ref(dst, "input", ("connections", i))
        if dst in sources:
            raise loaded.error(("connections", i), f"input {dst!r} is already connected to {sources[dst]!r}")
        sources[dst] = src
    pairs = [[src, dst] for dst, src in sources.items()]
    relative: dict[str, S.SaturationSpec] = {}
    for sname, s in signals.items():
        if isinstance(s, S.ParameterErrorSpec):
            continue
        if sname in blocks:
            raise loaded.error(_variant_path(loaded, variant, "signals", sname), f"signal {sname!r} has the name of a block")
        for j, target in enumerate(s.at):
            ref(target, "input", _variant_path(loaded, variant, "signals", sname, "at", j))
            if target not in sources:
                raise loaded.error(_variant_path(loaded, variant, "signals", sname, "at", j),
                                   f"input {target!r} is not connected; a signal acts on a connection")
        if isinstance(s, S.SaturationSpec) and s.relative is not None:
            relative[sname] = s
            if limits is None or sname not in limits:
                continue  # the unsaturated reference run
        chans = _channels(s.at)
        blocks[sname] = _signal_block(sname, s, chans, (limits or {}).get(sname))
        for target, ch in zip(s.at, chans):  # src -> target becomes src -> signal -> target
            pair = next(p for p in pairs if p[1] == target)
            pair[1] = f"{sname}.u_{ch}"
            pairs.append([f"{sname}.y_{ch}", target])
            sources[target] = f"{sname}.y_{ch}"
    if cfg.simulation.fused:
        foreign = [n for n, b in blocks.items() if not b.is_native]
        if foreign:
            raise loaded.error(("simulation", "fused"), f"block(s) {', '.join(foreign)} have no symbolic form (FMUs): "
                               "set fused: false")
    targets = {b for _, b in pairs}
    loose = [f"{b}.{i}" for b, blk in blocks.items() for i, p in blk.inputs.items()
             if f"{b}.{i}" not in targets and p.default is None]
    if loose:
        raise loaded.error(("connections",), f"input(s) {', '.join(loose)} are not connected and have no default; "
                           f"add a line such as '- SOURCE -> {loose[0]}' under connections:")
    try:
        system = System(cfg.name.replace(".", "_") or "study", list(blocks.values()), [f"{a} -> {b}" for a, b in pairs])
    except (CompositionError, ValueError) as exc:
        raise loaded.error(("connections",), str(exc)) from None
    columns = ["time"] + [f"{b}.{o}" for b, blk in blocks.items() for o in blk.outputs]
    columns += [f"{b}.{s}" for b, blk in blocks.items() for s in getattr(getattr(blk, "model", None), "states", ())
                if f"{b}.{s}" not in columns]
    parameters = {f"{b}.{p.name}": float(p.value) for b, blk in blocks.items() for p in blk.parameters.values()
                  if isinstance(p.value, (int, float)) and f"{b}.{p.name}" not in columns}
    return Built(system, cfg, sources, relative, columns, parameters)


def stop_time(config: StudyConfig, quick: bool) -> float:
    """The stop time of a run of ``config`` (``quick``: ``simulation.quick.stop_time`` if given)."""
    sim = config.simulation
    return sim.quick.stop_time if quick and sim.quick is not None else sim.stop_time


def validate_references(loaded: LoadedStudy, built: Mapping[str, Built], fields: Mapping[str, Any],
                        quick: bool = False, variant_fields: Mapping[str, Mapping[str, Any]] | None = None) -> None:
    """Check the names and times used by metrics, checks and outputs against the built systems.

    ``fields`` are the base run's fields; ``variant_fields`` (variant -> name -> Field, as
    :func:`build_fields` gives) lets the checks on a variant see that variant's fields."""
    cfg = loaded.config
    variants = cfg.variant_names()

    def measurement(m: Any, path: tuple) -> None:
        if isinstance(m, S.Ratio):
            for key in ("numerator", "denominator"):
                if getattr(m, key) not in variants:
                    raise loaded.error(path + (key,), f"unknown variant {getattr(m, key)!r}{_hint(getattr(m, key), variants)}")
            if m.metric not in cfg.metrics:
                raise loaded.error(path + ("metric",), f"unknown metric {m.metric!r}{_hint(m.metric, list(cfg.metrics))}")
            return
        if m.variant not in variants:
            raise loaded.error(path + ("variant",), f"unknown variant {m.variant!r}{_hint(m.variant, variants)}")
        cols = built[m.variant].columns
        end = stop_time(built[m.variant].config, quick)
        for key in ("after", "by", "until"):
            when = getattr(m, key, None)
            if when is not None and when > end:
                raise loaded.error(path + (key,), f"{key} = {when:g} is after the run's end ({end:g} s"
                                   f"{', quick' if quick else ''}, variant {m.variant!r})")
        blocks = sorted({c.split(".", 1)[0] for c in cols if "." in c})
        for key in ("signal", "function"):
            if hasattr(m, key):
                try:
                    Expression.parse(getattr(m, key)).check_names([*cols, *built[m.variant].parameters])
                except ExpressionError as exc:
                    raise loaded.error(path + (key,), str(exc)) from None
        for key in ("position", "robot"):
            if hasattr(m, key):
                b = getattr(m, key)
                if f"{b}.x" not in cols or f"{b}.y" not in cols:
                    raise loaded.error(path + (key,), f"block {b!r} has no x, y outputs{_hint(b, blocks)}")
        if isinstance(m, S.MinDistance):
            for b in m.between:
                if f"{b}.x" not in cols:
                    raise loaded.error(path + ("between",), f"block {b!r} has no x, y outputs{_hint(b, blocks)}")
        name = getattr(m, "field", None)
        if isinstance(m, (S.PathDeviation, S.ObstacleSamples, S.PathFitness, S.PathCurvature, S.DeviationBound)):
            if name is None and len(fields) != 1:
                raise loaded.error(path, f"name the field: one of {sorted(fields)}")
            if name is not None and name not in fields:
                raise loaded.error(path + ("field",), f"unknown field {name!r}{_hint(name, list(fields))}")
        if isinstance(m, (S.ObstacleSamples, S.PathFitness)):
            own = (variant_fields or {}).get(m.variant, fields)
            fld = own[name] if name is not None else next(iter(own.values()), None)
            ws = getattr(fld, "workspace", None)
            where = path + (("field",) if name is not None else ("type",))
            label = f"field {name if name is not None else next(iter(own), '?')!r}"
            if ws is None:
                raise loaded.error(where, f"{m.type} needs a field with a workspace (a grid with obstacles or a "
                                   f"cost map); {label} is analytic (variant {m.variant!r})")
            if isinstance(m, S.PathFitness) and getattr(ws, "gamma", None) is None:
                raise loaded.error(where, f"path_fitness_gain needs a field with a gamma (cost) map; {label} has "
                                   f"none (variant {m.variant!r})")

    for mname, m in cfg.metrics.items():
        if isinstance(m, S.Ratio):
            raise loaded.error(("metrics", mname), "a metric cannot be a ratio; use a check")
        for v in variants:
            measurement(m.model_copy(update={"variant": v}), ("metrics", mname))
    for i, check in enumerate(cfg.checks):
        measurement(check.measure, ("checks", i, "measure"))
    names = [c.name for c in cfg.checks]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise loaded.error(("checks", i, "name"), f"two checks are named {n!r}")
    cols = built["base"].columns
    for key in ("robots",):
        for j, b in enumerate(getattr(cfg.outputs, key) or []):
            if f"{b}.x" not in cols:
                raise loaded.error(("outputs", key, j), f"block {b!r} has no x, y outputs")
    for number, fig in cfg.outputs.figures.items():  # number: "figure_<n>"
        for j, v in enumerate([fig.variant, *(fig.variants or [])]):
            if v not in variants:
                where = ("outputs", "figures", number) + (("variant",) if j == 0 else ("variants", j - 1))
                raise loaded.error(where, f"unknown variant {v!r}{_hint(v, variants)}")
        for j, b in enumerate(fig.robots or []):
            if f"{b}.x" not in built[fig.variant].columns:
                raise loaded.error(("outputs", "figures", number, "robots", j), f"block {b!r} has no x, y outputs")
    for j, c in enumerate(cfg.outputs.controls or []):
        if c not in cols:
            raise loaded.error(("outputs", "controls", j), f"unknown column {c!r}{_hint(c, cols)}")
