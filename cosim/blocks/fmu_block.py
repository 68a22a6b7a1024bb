"""Any FMI 2.0 or 3.0 FMU, co-simulation or model exchange, as a block.

    plant = FMUBlock("robot", "ddr.fmu", params={"r": 0.05}, start={"theta": 0.3})
    state = plant.initialize(RunInfo(t0=0.0, stop_time=10.0, step=1e-3))
    state = plant.advance(0.0, 1e-3, state, {"wR": 1.0, "wL": 0.5})
    plant.outputs_at(1e-3, state, {"wR": 1.0, "wL": 0.5})      # {"x": ..., "y": ..., "theta": ...}

The archive is extracted once (:func:`load_fmu`) and instantiated once per run under the
block's name, so several blocks (and runs) of one FMU coexist. Ports come from the variables'
causality, per-output feedthrough from the ModelStructure, ``can_rollback`` from
canGetAndSetFMUstate. A co-simulation FMU's :meth:`~FMUBlock.advance` is doStep; a
model-exchange FMU is integrated by :mod:`cosim.blocks.fmu_me` with its events.
"""

from __future__ import annotations

import itertools
import os
import shutil
import weakref
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from cosim.near_miss import suggest
from cosim.blocks.base import Block, LogMessage, Parameter, Port, PortType, RunInfo
from cosim.blocks.fmu_api import FMUError, Instance, open_instance
from cosim.blocks.fmu_me import INTEGRATORS, MEIntegrator
from cosim.blocks.fmu_process import CALL_TIMEOUT, ProcessInstance

_PORT_TYPE = {"Real": PortType.REAL, "Float64": PortType.REAL, "Float32": PortType.REAL,
              "Integer": PortType.INTEGER, "Enumeration": PortType.INTEGER, "Int32": PortType.INTEGER,
              "Int8": PortType.INTEGER, "UInt8": PortType.INTEGER, "Int16": PortType.INTEGER,
              "UInt16": PortType.INTEGER, "UInt32": PortType.INTEGER, "Int64": PortType.INTEGER,
              "UInt64": PortType.INTEGER, "Boolean": PortType.BOOLEAN, "String": PortType.STRING,
              "Binary": PortType.BINARY}
# the get/set functions (fmi2Get<T> / fmi3Get<T>) in the order values are exchanged
_API_ORDER = ("Real", "Integer", "Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
              "Int64", "UInt64", "Boolean", "String", "Binary")
_FMI2_API = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"}


@dataclass(frozen=True)
class FMUArchive:
    """An extracted FMU: its parsed model description and the folder it was unpacked into."""

    path: Path
    model_description: Any
    unzip_dir: str
    provides_directional_derivatives: dict[str, bool]  # per interface ("cs", "me")

    @property
    def name(self) -> str:
        return self.model_description.modelName

    @property
    def kinds(self) -> tuple[str, ...]:
        """Interfaces the FMU implements, ``"cs"`` first."""
        md = self.model_description
        return tuple(k for k, i in (("cs", md.coSimulation), ("me", md.modelExchange)) if i is not None)


def load_fmu(path: str | os.PathLike) -> FMUArchive:
    """Read and extract an ``.fmu`` once (cached by path, size and modification time)."""
    path = Path(path).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"FMU file {str(path)!r} not found")
    st = path.stat()
    return _load(path, st.st_size, st.st_mtime_ns)


@lru_cache(maxsize=32)
def _load(path: Path, size: int, mtime: int) -> FMUArchive:
    from fmpy import read_model_description

    from cosim.blocks.untrusted_fmu import FMUArchiveError, extract_archive

    unzip_dir = extract_archive(path)  # checked first: paths, links, sizes, the XML, FMI version, binary
    try:
        md = read_model_description(os.path.join(unzip_dir, "modelDescription.xml"), validate=False)
        # fmpy does not read FMI 3's providesDirectionalDerivatives
        root = ET.parse(os.path.join(unzip_dir, "modelDescription.xml")).getroot()
    except Exception as exc:  # fmpy's own errors for a description that is XML but not valid FMI
        shutil.rmtree(unzip_dir, ignore_errors=True)
        raise FMUArchiveError(path, f"invalid modelDescription.xml: {exc}") from None
    attribute = "providesDirectionalDerivative" + ("" if md.fmiVersion.startswith("2") else "s")
    dirder = {k: (root.find(tag) is not None and root.find(tag).get(attribute) in {"true", "1"})
              for k, tag in (("cs", "CoSimulation"), ("me", "ModelExchange"))}
    archive = FMUArchive(path, md, unzip_dir, dirder)
    weakref.finalize(archive, shutil.rmtree, unzip_dir, True)
    return archive


class FMUUnsupportedError(FMUError):
    """An FMU the master cannot run (names the file and what the FMU offers)."""

    def __init__(self, text: str) -> None:
        RuntimeError.__init__(self, text)
        self.block, self.function, self.status, self.time = None, None, None, None


ISOLATIONS = ("auto", "none", "process")


def default_isolation(archive: FMUArchive) -> str:
    """``"none"`` for FMUs this toolkit generated (generationTool hpf-cosim...), ``"process"`` for
    every other: an FMU from elsewhere that crashes or hangs then ends its run, not the master."""
    tool = archive.model_description.generationTool or ""
    return "none" if tool.startswith("hpf-cosim") else "process"


def _check_runnable(archive: FMUArchive) -> None:
    """Refuse FMUs with neither co-simulation nor model exchange, and FMUs with clocks (the master
    drives no clocks)."""
    md, label = archive.model_description, archive.path.name
    offers = [k for k, i in (("co-simulation", md.coSimulation), ("model exchange", md.modelExchange),
                             ("scheduled execution", md.scheduledExecution)) if i is not None]
    if not archive.kinds:
        raise FMUUnsupportedError(f"FMU {label!r} offers {' and '.join(offers) or 'no interface'}; the master runs "
                                  "co-simulation and model-exchange FMUs only")
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if clocks:
        raise FMUUnsupportedError(f"FMU {label!r} ({', '.join(offers)}) has clock(s) {', '.join(clocks)}; the master "
                                  "does not drive clocks (scheduled or clocked co-simulation is not supported)")


def _near_miss(block: str, fmu: str, what: str, name: str, known: Sequence[str]) -> ValueError:
    return ValueError(f"FMU block {block!r} ({fmu}): no {what} {name!r}{suggest(name, known)}")


def _group(variable: Any) -> str:
    port = _PORT_TYPE.get(variable.type)
    if port is None:
        raise ValueError(f"variable {variable.name!r} has unsupported type {variable.type}")
    return port.value


def _api(variable: Any, version: int) -> str:
    """The get/set function suffix of ``variable`` (FMI 3 Enumerations use the Int64 functions)."""
    if version == 2:
        return _FMI2_API[variable.type]
    return "Int64" if variable.type == "Enumeration" else variable.type


def _size(variable: Any) -> int | None:
    """Number of elements of an array variable (dimensions from their start or structural
    parameter), None for a scalar."""
    return int(np.prod(variable.shape)) if variable.shape else None


def _elements(variable: Any) -> list[str]:
    """Port / column names: the variable's name, or one ``name[i]`` / ``name[i,j]`` per element
    of an array (1-based, row-major as FMI 3 serializes arrays)."""
    if not variable.shape:
        return [variable.name]
    return [f"{variable.name}[{','.join(map(str, idx))}]"
            for idx in itertools.product(*(range(1, d + 1) for d in variable.shape))]


def _scalar(variable: Any, text: str) -> Any:
    """One start value as written in the model description."""
    port = _PORT_TYPE[variable.type]
    if port is PortType.BOOLEAN:
        return text.strip().lower() in {"true", "1"}
    if port is PortType.BINARY:
        return bytes.fromhex(text)
    if port is PortType.INTEGER:
        return int(text)
    return port.coerce(text)


def _start(variable: Any) -> Any:
    """The start value: a scalar, or a list per element of an array ("1 2 3")."""
    start = variable.start
    if start is None:
        return None
    if not isinstance(start, str):
        return start
    if variable.shape:
        tokens = start.split()
        n = _size(variable)
        if len(tokens) == 1:
            tokens = tokens * n
        if len(tokens) != n:
            raise ValueError(f"variable {variable.name!r}: start {start!r} has {len(tokens)} values for "
                             f"{n} elements")
        return [_scalar(variable, t) for t in tokens]
    return _scalar(variable, start)


@dataclass
class _Group:
    """Preallocated ctypes buffers for the variables of one base type, in port order."""

    type: str
    names: tuple[str, ...]
    vr: Any
    values: Any


@dataclass
class FMURun:
    """The run-time state of one FMU block: the FMU instance and what the block keeps beside it."""

    instance: Instance
    inputs: tuple[_Group, ...]
    outputs: tuple[_Group, ...]
    messages: list[LogMessage] = field(default_factory=list)
    me: MEIntegrator | None = None
    cached: dict[str, Any] | None = None  # outputs since the last step (no-feedthrough FMUs)
    terminated: float | None = None  # the time the FMU ended the simulation at, once it did
    discrete: tuple[_Group, ...] = ()  # model exchange: discrete inputs, set in event mode
    last_discrete: tuple[Any, ...] | None = None  # the discrete inputs' values last set
    next_change: int = 0  # the block's schedule entries applied so far

    @property
    def time(self) -> float:
        return self.instance.time


@dataclass
class FMUSnapshot:
    """A saved FMU state (freed with the snapshot) and the block-side data beside it."""

    fmu_state: Any
    time: float
    me: Any = None
    terminated: float | None = None
    last_discrete: tuple[Any, ...] | None = None
    next_change: int = 0


class FMUBlock(Block):
    """An FMU as a block; see the module docstring.

    ``params`` sets parameters and ``start`` start values (states, inputs, any variable with
    an exact or approximate start) by name before initialization; ``inputs`` gives defaults
    for unconnected inputs. ``kind`` picks ``"cs"`` or ``"me"`` when the FMU has both (default
    co-simulation). Model exchange: RK4 with ``substeps`` internal steps per communication
    step (at most ``max_step`` long), or scipy's ``solve_ivp`` to ``rtol``: ``integrator="solve_ivp"``
    (RK45), ``"bdf"`` or ``"radau"`` (implicit, for stiff models); state events located to
    ``event_tolerance`` in time. ``logging`` turns on the FMU's debug log. ``schedule``: changes
    of tunable parameters during the run, ``[(time, {"k": 2.0}), ...]``, each applied at the first
    communication point at or after its time (within 1e-9 of a step), before that step: in an
    event with its event iteration (model exchange) or before doStep (co-simulation).

    ``isolation="process"`` runs the FMU in a child process (:mod:`cosim.blocks.fmu_process`): a
    crash or a call longer than ``call_timeout`` seconds ends the run with an :class:`FMUError`
    (rows so far kept) instead of killing or hanging the master; ``"none"`` runs it in this
    process; ``"auto"`` (default) is ``"process"`` for FMUs not generated by hpf-cosim
    (``generationTool``), ``"none"`` for the toolkit's own (:func:`default_isolation`).
    """

    kind = "fmu"

    def __init__(self, name: str, fmu: str | os.PathLike | FMUArchive, params: Mapping[str, Any] | None = None,
                 start: Mapping[str, Any] | None = None, inputs: Mapping[str, Any] | None = None,
                 kind: str | None = None, substeps: int = 1, max_step: float | None = None,
                 integrator: str = "rk4", rtol: float = 1e-8, event_tolerance: float = 1e-12,
                 logging: bool = False, isolation: str = "auto", call_timeout: float = CALL_TIMEOUT,
                 schedule: Sequence[tuple[float, Mapping[str, Any]]] = ()) -> None:
        archive = fmu if isinstance(fmu, FMUArchive) else load_fmu(fmu)
        md = archive.model_description
        self.archive, self.fmu_name = archive, archive.path.name
        label = self.fmu_name
        _check_runnable(archive)
        if kind is None:
            kind = archive.kinds[0]
        if kind not in archive.kinds:
            raise ValueError(f"FMU block {name!r} ({label}): kind {kind!r} not provided; "
                             f"the FMU implements {', '.join(archive.kinds)}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"FMU block {name!r}: integrator must be one of {', '.join(map(repr, INTEGRATORS))}, "
                             f"got {integrator!r}")
        if substeps < 1 or (max_step is not None and not max_step > 0):
            raise ValueError(f"FMU block {name!r}: expected substeps >= 1 and max_step > 0, "
                             f"got {substeps} and {max_step}")
        if isolation not in ISOLATIONS:
            raise ValueError(f"FMU block {name!r}: isolation must be one of {', '.join(map(repr, ISOLATIONS))}, "
                             f"got {isolation!r}")
        if not (isinstance(call_timeout, (int, float)) and 0 < call_timeout < float("inf")):
            raise ValueError(f"FMU block {name!r}: call_timeout must be a positive number of seconds, got {call_timeout!r}")
        self.isolation = default_isolation(archive) if isolation == "auto" else isolation
        self.call_timeout = float(call_timeout)
        self.fmi_kind = kind
        self.substeps, self.max_step, self.integrator = int(substeps), max_step, integrator
        self.rtol, self.event_tolerance, self.logging = rtol, event_tolerance, logging
        variables = [v for v in md.modelVariables if v.causality != "independent"]
        self.variables: dict[str, Any] = {v.name: v for v in variables}
        self._version = int(md.fmiVersion[0])
        # port / parameter name -> (variable name, element index or None for a scalar)
        self._element = {e: (v.name, i if v.shape else None) for v in variables for i, e in enumerate(_elements(v))}
        self._starts = {v.name: self._start_of(name, label, v) for v in variables}
        self.values = self._checked_values(name, label, params or {}, start or {})
        in_vars = [v for v in variables if v.causality == "input"]
        defaults = {v.name: self.values.get(v.name, self._starts[v.name]) for v in in_vars}
        defaults.update(self._checked_values(name, label, {}, {}, inputs or {}, defaults))
        in_ports = [Port(e, _PORT_TYPE[v.type], v.unit or "", _element_of(defaults[v.name], i, v),
                         v.description or "") for v in in_vars for i, e in enumerate(_elements(v))]
        out_vars = [v for v in variables if v.causality == "output"]
        out_ports = [Port(e, _PORT_TYPE[v.type], v.unit or "", None, v.description or "")
                     for v in out_vars for e in _elements(v)]
        pars = [Parameter(e, _element_of(self.values.get(v.name, self._starts[v.name]), i, v), _PORT_TYPE[v.type],
                          v.unit or "", v.description or "")
                for v in variables if v.causality == "parameter" for i, e in enumerate(_elements(v))]
        input_names = {v.name for v in in_vars}
        by_var = {v.name: _elements(v) for v in variables}
        feed = {e: {i for d in deps for i in by_var[d]}
                for u in md.outputs
                for deps in [input_names if u.dependencies is None
                             else {d.name for d in u.dependencies if d.name in input_names}]
                for e in by_var[u.variable.name]}
        iface = md.coSimulation if kind == "cs" else md.modelExchange
        super().__init__(name, in_ports, out_ports, pars, feed, can_rollback=bool(iface.canGetAndSetFMUstate))
        self._dirder = archive.provides_directional_derivatives[kind]
        self._feeds = any(self.feedthrough.values())
        # model exchange sets these in event mode only (FMI 2 3.2.3, FMI 3 3.2.2): non-Real and
        # discrete Real inputs
        self._discrete = {e for v in in_vars if kind == "me"
                          and (v.variability != "continuous" or _group(v) != "Real") for e in _elements(v)}
        # tunable parameter changes [(time, values by variable)], in time order (names checked here)
        self.schedule = tuple(sorted(((float(t), self.tunable_values(changes)) for t, changes in schedule),
                                     key=lambda entry: entry[0]))

    # -- declarations -------------------------------------------------------------------
    @staticmethod
    def _start_of(name: str, label: str, variable: Any) -> Any:
        try:
            return _start(variable)
        except ValueError as err:
            raise ValueError(f"FMU block {name!r} ({label}): {err}") from None

    def _checked_values(self, name: str, label: str, params: Mapping[str, Any], start: Mapping[str, Any],
                        inputs: Mapping[str, Any] | None = None, base: Mapping[str, Any] | None = None
                        ) -> dict[str, Any]:
        """Values by variable name (arrays: a list per element, from the whole array or from
        ``name[i]`` elements over ``base`` or the start values), checked and coerced."""
        values: dict[str, Any] = {}
        parameters = [e for e, (n, _) in self._element.items() if self.variables[n].causality == "parameter"]
        settable = [e for e, (n, _) in self._element.items()
                    if (v := self.variables[n]).causality not in ("parameter", "calculatedParameter",
                                                                    "structuralParameter")
                    and (v.causality == "input" or v.initial in ("exact", "approx"))]
        input_names = [e for e, (n, _) in self._element.items() if self.variables[n].causality == "input"]
        for given, known, what in ((params, parameters, "parameter"), (start, settable, "variable with a start value"),
                                   (inputs or {}, input_names, "input")):
            allowed = {self._element[k][0] for k in known}
            for key, value in given.items():
                var, index = self._element.get(key, (key, None))
                if var not in allowed:
                    raise self._unsettable(name, label, key, what, known)
                v = self.variables[var]
                if v.variability == "constant":
                    raise ValueError(f"FMU block {name!r} ({label}): variable {key!r} is constant")
                if index is not None:  # one element of an array: the others keep their values
                    whole = list(values.get(var, (base or {}).get(var, self._starts[var])))
                    whole[index] = value
                    value = whole
                try:
                    values[var] = _coerce(v, value)
                except (TypeError, ValueError):
                    shape = f" array of {_size(v)} elements" if v.shape else " value"
                    raise ValueError(f"FMU block {name!r} ({label}): variable {key!r} expects a "
                                     f"{_PORT_TYPE[v.type].value}{shape}, got {value!r}") from None
        return values

    def _unsettable(self, name: str, label: str, key: str, what: str, known: list[str]) -> ValueError:
        if key in self.variables:
            v = self.variables[key]
            if v.causality == "structuralParameter":
                return ValueError(f"FMU block {name!r} ({label}): structural parameter {key!r} sets array sizes "
                                  "and keeps its start value")
            if what != "parameter":
                return ValueError(f"FMU block {name!r} ({label}): variable {key!r} (causality "
                                  f"{v.causality}, initial {v.initial}) has no settable start value"
                                  + ("; set parameters with params=" if v.causality == "parameter" else ""))
        return _near_miss(name, label, what, key, known)

    @property
    def provides_directional_derivatives(self) -> bool:
        return self._dirder

    # -- run ----------------------------------------------------------------------------
    def initialize(self, info: RunInfo) -> FMURun:
        messages: list[LogMessage] = []
        created: list[Instance] = []  # the instance, once open_instance returns (logs may come earlier)

        def on_message(category: str, text: str, status: int) -> None:
            message = LogMessage(float(created[0].time if created else info.t0), self.name, category, text)
            info.log(message)
            messages.append(message)

        from cosim.blocks.untrusted_fmu import FMUArchiveError, check_binary

        try:
            check_binary(self.archive.path, self.archive.unzip_dir)
            if self.isolation == "process":
                inst = ProcessInstance(self.archive, self.name, self.fmi_kind, on_message, self.logging,
                                       self.call_timeout)
            else:
                inst = open_instance(self.archive, self.name, self.fmi_kind, on_message, self.logging)
        except FMUArchiveError as err:
            err.block = self.name
            raise
        except FMUError as err:
            raise err.with_file(self.fmu_name) from None
        except Exception as exc:  # fmpy: library not loadable, instantiate returned NULL (a GUID mismatch...)
            said = "; ".join(m.text for m in messages if m.text)
            err = FMUArchiveError(self.archive.path, f"block {self.name!r}: cannot instantiate: {exc}"
                                  + (f" (the FMU said: {said})" if said else ""))
            err.block = self.name
            raise err from None
        created.append(inst)
        run = FMURun(inst, self._groups(inst, [n for n in self.inputs if n not in self._discrete]),
                     self._groups(inst, list(self.outputs)), messages,
                     discrete=self._groups(inst, [n for n in self.inputs if n in self._discrete]))
        try:
            inst.setup(info.t0, info.stop_time, info.tolerance)
            self._set_values(inst, {k: v for k, v in self.values.items() if self.variables[k].causality != "input"})
            inst.enter_initialization()
            defaults = self.input_defaults()
            self._set_values(inst, self._by_variable({k: v for k, v in defaults.items() if v is not None}))
            run.last_discrete = tuple(defaults[n] for g in run.discrete for n in g.names)
            inst.exit_initialization()
            if self.fmi_kind == "me":
                run.me = MEIntegrator(self, inst, info.t0)
                run.terminated = info.t0 if run.me.terminated else None
        except FMUError as err:  # an error at t0 names the FMU file too
            inst.free()
            raise (err.with_file(self.fmu_name) if err.function else err) from None
        except Exception:
            inst.free()
            raise
        return run

    def _groups(self, inst: Instance, names: list[str]) -> tuple[_Group, ...]:
        """Buffers per get/set function for the ports ``names`` (every element of an array port)."""
        groups = []
        for type_ in _API_ORDER:
            members = [n for n in names if _api(self.variables[self._element[n][0]], self._version) == type_]
            if members:
                owners = list(dict.fromkeys(self._element[n][0] for n in members))
                vr, values = inst.buffers(type_, [self.variables[v].valueReference for v in owners], len(members))
                groups.append(_Group(type_, tuple(members), vr, values))
        return tuple(groups)

    def _by_variable(self, ports: Mapping[str, Any]) -> dict[str, Any]:
        """Port values by variable (an array's elements as one list, when all are given)."""
        out: dict[str, Any] = {}
        for port, value in ports.items():
            var, index = self._element[port]
            if index is None:
                out[var] = value
            else:
                out.setdefault(var, [None] * _size(self.variables[var]))[index] = value
        return {k: v for k, v in out.items() if not isinstance(v, list) or None not in v}

    def _set_values(self, inst: Instance, values: Mapping[str, Any]) -> None:
        """Set variables by name (arrays: a list of every element)."""
        by_type: dict[str, list[str]] = {}
        for key in values:
            by_type.setdefault(_api(self.variables[key], self._version), []).append(key)
        for type_, keys in by_type.items():
            flat = [x for k in keys for x in (values[k] if self.variables[k].shape else [values[k]])]
            vr, buf = inst.buffers(type_, [self.variables[k].valueReference for k in keys], len(flat))
            for i, x in enumerate(flat):
                buf[i] = x.encode("utf-8") if type_ == "String" else x
            inst.set(type_, vr, buf)

    @staticmethod
    def _set_groups(inst: Instance, groups: tuple[_Group, ...], inputs: Mapping[str, Any]) -> None:
        for g in groups:
            values = g.values
            if g.type == "String":
                for i, n in enumerate(g.names):
                    values[i] = str(inputs[n]).encode("utf-8")
            else:
                for i, n in enumerate(g.names):
                    values[i] = inputs[n]
            inst.set(g.type, g.vr, values)

    def _set_inputs(self, run: FMURun, inputs: Mapping[str, Any]) -> None:
        """Set the inputs; a model-exchange FMU's discrete inputs, when they changed, in an input event
        (enter event mode, set, event iteration, back to continuous time)."""
        inst = run.instance
        try:
            self._set_groups(inst, run.inputs, inputs)
            if run.discrete:
                values = tuple(inputs[n] for g in run.discrete for n in g.names)
                if values != run.last_discrete:
                    run.me.event("input", lambda: self._set_groups(inst, run.discrete, inputs))
                    run.last_discrete = values
        except KeyError:  # fill in defaults, then insist on the rest
            full = {**self.input_defaults(), **inputs}
            missing = [n for n, v in full.items() if v is None]
            if missing:
                raise ValueError(f"FMU block {self.name!r}: input(s) {', '.join(missing)} not given "
                                 f"and without default") from None
            self._set_inputs(run, full)

    def outputs_at(self, t: float, state: FMURun, inputs: Mapping[str, Any]) -> dict[str, Any]:
        if state.cached is not None:
            return dict(state.cached)
        inst = state.instance
        if self._feeds:
            self._set_inputs(state, inputs)
        out: dict[str, Any] = {}
        for g in state.outputs:
            inst.get(g.type, g.vr, g.values)
            if g.type in ("Real", "Float64"):
                values = g.values[:]  # a non-finite value is returned: the master stops the run on its row
            elif g.type == "String":
                values = [v.decode("utf-8") for v in g.values]
            elif g.type == "Boolean":
                values = [bool(v) for v in g.values]
            else:
                values = g.values[:]
            out.update(zip(g.names, values))
        if not self._feeds:
            state.cached = out
            return dict(out)
        return out

    def advance(self, t: float, h: float, state: FMURun, inputs: Mapping[str, Any]) -> FMURun:
        if state.terminated is not None:  # the FMU ended the simulation: it stays where it stopped
            return state
        self._set_inputs(state, inputs)
        state.cached = None
        while state.next_change < len(self.schedule) and self.schedule[state.next_change][0] <= t + 1e-9 * h:
            self._apply(state, self.schedule[state.next_change][1])
            state.next_change += 1
        if state.terminated is not None:
            return state
        if state.me is None:
            if state.instance.do_step(t, h):
                state.terminated = state.instance.time
        else:
            state.me.advance(t, h)
            if state.me.terminated:
                state.terminated = state.me.t
        return state

    def set_parameters(self, state: FMURun, values: Mapping[str, Any]) -> FMURun:
        """Change tunable parameters between communication steps (model exchange: in an event at the
        current time, with its event iteration; co-simulation: before the next doStep)."""
        self._apply(state, self.tunable_values(values))
        return state

    def _apply(self, state: FMURun, checked: Mapping[str, Any]) -> None:
        if state.me is None:
            self._set_values(state.instance, checked)
        else:
            state.me.event("parameter", lambda: self._set_values(state.instance, checked))
            if state.me.terminated:
                state.terminated = state.me.t
        state.cached = None

    def tunable_values(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """``values`` of tunable parameters (by parameter or element name), checked and coerced (by variable
        name, arrays as whole lists): what set_parameters and ``schedule`` entries set."""
        tunable = [e for e, (n, _) in self._element.items()
                   if self.variables[n].causality == "parameter" and self.variables[n].variability == "tunable"]
        for key in values:
            var = self._element.get(key, (key, None))[0]
            if var in self.variables and self.variables[var].causality == "parameter":
                if self.variables[var].variability != "tunable":
                    raise ValueError(f"FMU block {self.name!r} ({self.fmu_name}): parameter {key!r} is "
                                     f"{self.variables[var].variability}, not tunable; set it with params=")
            else:
                raise _near_miss(self.name, self.fmu_name, "tunable parameter", key, tunable)
        return self._checked_values(self.name, self.fmu_name, values, {}, base=self.values)

    def get_state(self, state: FMURun) -> FMUSnapshot:
        super().get_state(state)
        inst = state.instance
        fmu_state = inst.get_fmu_state()
        snap = FMUSnapshot(fmu_state, inst.time, state.me.save() if state.me else None, state.terminated,
                           state.last_discrete, state.next_change)
        weakref.finalize(snap, inst.free_fmu_state, fmu_state)
        return snap

    def set_state(self, state: FMURun, snapshot: FMUSnapshot) -> FMURun:
        super().set_state(state, snapshot)
        state.instance.set_fmu_state(snapshot.fmu_state)
        state.instance.time = snapshot.time
        state.terminated, state.last_discrete = snapshot.terminated, snapshot.last_discrete
        state.next_change = snapshot.next_change
        state.cached = None
        if state.me is not None:
            state.me.restore(snapshot.me)
        return state

    def terminate(self, state: FMURun) -> None:
        state.instance.free()

    # -- derivatives --------------------------------------------------------------------
    def jacobian(self, state: FMURun, of: Sequence[str] | None = None, wrt: Sequence[str] | None = None,
                 inputs: Mapping[str, Any] | None = None) -> np.ndarray:
        """d ``of`` / d ``wrt`` (default: Real outputs by Real inputs) at the FMU's current point,
        after setting ``inputs``, from fmiGetDirectionalDerivative (one column per ``wrt``)."""
        if not self._dirder:
            raise ValueError(f"FMU block {self.name!r} ({self.fmu_name}) does not provide directional derivatives")
        reals = {n for n, p in {**self.inputs, **self.outputs}.items() if p.type is PortType.REAL}
        of = list(of if of is not None else [n for n in self.outputs if n in reals])
        wrt = list(wrt if wrt is not None else [n for n in self.inputs if n in reals])
        for names in (of, wrt):
            for n in names:
                if n not in self.variables or _group(self.variables[n]) != "Real":
                    raise _near_miss(self.name, self.fmu_name, "Real variable", n, sorted(reals))
        if inputs:
            self._set_inputs(state, {**self.input_defaults(), **inputs})
            state.cached = None
        unknowns = [self.variables[n].valueReference for n in of]
        knowns = [self.variables[n].valueReference for n in wrt]
        jac = np.empty((len(of), len(wrt)))
        for j in range(len(wrt)):
            seed = np.zeros(len(wrt))
            seed[j] = 1.0
            jac[:, j] = state.instance.directional(unknowns, knowns, seed)
        return jac

    def directional_derivative(self, t: float, state: FMURun, inputs: Mapping[str, Any],
                               seed: Mapping[str, float]) -> dict[str, float]:
        wrt = [n for n in seed]
        of = [n for n, p in self.outputs.items() if p.type is PortType.REAL]
        jac = self.jacobian(state, of, wrt, inputs)
        return dict(zip(of, (jac @ np.array([float(seed[n]) for n in wrt])).tolist()))


def terminated_block(states: Mapping[str, Any]) -> tuple[str, float] | None:
    """``(block, time)`` of the first FMU block in a system's ``states`` that ended the simulation."""
    for name, state in states.items():
        if isinstance(state, FMURun) and state.terminated is not None:
            return name, state.terminated
    return None


def me_events(states: Mapping[str, Any]) -> dict[str, list[tuple[float, str]]]:
    """The ``(time, kind)`` events of each model-exchange FMU block in a system's ``states``."""
    return {name: list(s.me.events) for name, s in states.items() if isinstance(s, FMURun) and s.me is not None}


def ended_message(block: str, time: float) -> LogMessage:
    """The info message of a run that an FMU block ended (FMI terminate request) at ``time``."""
    return LogMessage(time, block, "info", f"FMU block {block!r} ended the simulation at t={time:.10g}")


def _coerce(variable: Any, value: Any) -> Any:
    """``value`` as the variable's Python type (arrays: a list of ``size`` elements)."""
    if value is None:
        return None
    if variable.shape:
        items = np.asarray(value, dtype=object).reshape(-1).tolist() if not isinstance(value, (str, bytes)) else [value]
        if len(items) != _size(variable):
            raise ValueError(value)
        return [_coerce_scalar(variable, x) for x in items]
    return _coerce_scalar(variable, value)


def _coerce_scalar(variable: Any, value: Any) -> Any:
    port = _PORT_TYPE[variable.type]
    if port is PortType.REAL and isinstance(value, str):
        raise ValueError(value)
    if port is PortType.BOOLEAN and not isinstance(value, (bool, int, np.bool_)):
        raise ValueError(value)
    if port is PortType.BINARY:
        if isinstance(value, str):
            return bytes.fromhex(value)
        if not isinstance(value, (bytes, bytearray)):
            raise ValueError(value)
    return port.coerce(value)


def _element_of(value: Any, index: int, variable: Any) -> Any:
    """Element ``index`` of an array value (the value itself for a scalar)."""
    if value is None or not variable.shape:
        return value
    return value[index]


__all__ = ["FMUArchive", "FMUBlock", "FMUError", "FMUUnsupportedError", "FMURun", "FMUSnapshot", "ISOLATIONS",
           "default_isolation", "ended_message", "load_fmu", "me_events", "terminated_block"]
