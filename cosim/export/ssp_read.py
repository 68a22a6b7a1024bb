"""Read an SSP 1.0 archive (or a SystemStructure.ssd in a folder) as a System of FMU blocks.

    system, experiment = read_ssp("loop.ssp")
    result = simulate(system, Settings(start_time=experiment.start_time, stop_time=experiment.stop_time,
                                       step=experiment.step_size))

What is read: the components (``ssd:Component`` with an FMU ``source``), their
connectors, the connections between components (``ssc:LinearTransformation``
included), the parameter bindings (inline ``ssd:ParameterValues`` or a ``source``
.ssv file in the archive, with the binding's ``prefix``; values bound to an FMU
parameter set it, values bound to an input or an exact-start variable set its
start) and the DefaultExperiment (start and stop time; the step from the OSP
``FixedStepAlgorithm baseStepSize`` annotation). What is refused, naming the file
and the element: nested systems, parameter mappings, connections to the
system's own connectors, a missing step.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path, PurePosixPath
from typing import Callable, Iterator, Mapping

from cosim.export.description import Experiment, ExportError

SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSC = "{http://ssp-standard.org/SSP1/SystemStructureCommon}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
OSP = "{http://opensimulationplatform.com/SSP/OSPAnnotations}"
_TYPES = {"Real": float, "Integer": int, "Boolean": lambda v: v.strip().lower() in ("true", "1"), "String": str}


class SSPError(ExportError):
    """An SSP archive cannot be read (names the file, the element and what was expected)."""


@dataclass(frozen=True)
class Component:
    """One ``ssd:Component``: its FMU (path inside the archive) and bound values."""

    name: str
    source: str
    values: dict[str, object]


@dataclass(frozen=True)
class Structure:
    """What an .ssd says, before any FMU is loaded."""

    name: str
    components: tuple[Component, ...]
    connections: tuple[tuple[str, str, float, float], ...]  # (src, dst, factor, offset)
    experiment: Experiment


def _step(experiment: ET.Element | None) -> float | None:
    if experiment is None:
        return None
    for algorithm in experiment.iter(f"{OSP}FixedStepAlgorithm"):
        return float(algorithm.get("baseStepSize"))
    return None


def _parameter_set(node: ET.Element, where: str, prefix: str) -> dict[str, object]:
    values: dict[str, object] = {}
    for param in node.iter(f"{SSV}Parameter"):
        name = param.get("name")
        typed = [child for child in param if child.tag.startswith(SSV) and child.tag[len(SSV):] in _TYPES]
        if not name or len(typed) != 1 or typed[0].get("value") is None:
            raise SSPError(f"{where}: ssv:Parameter {name!r} needs a name and one ssv:Real, Integer, Boolean or "
                           "String with a value")
        kind = typed[0].tag[len(SSV):]
        try:
            values[prefix + name] = _TYPES[kind](typed[0].get("value"))
        except ValueError:
            raise SSPError(f"{where}: parameter {name!r}: {typed[0].get('value')!r} is not a {kind}") from None
    return values


def parse_ssd(text: bytes, where: str, read: "callable") -> Structure:
    """The structure of an .ssd (``read(relative path) -> bytes`` reads .ssv files beside it)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise SSPError(f"{where}: not valid XML: {exc}") from None
    if root.tag != f"{SSD}SystemStructureDescription":
        raise SSPError(f"{where}: the root element is {root.tag!r}, expected ssd:SystemStructureDescription (SSP 1.0)")
    system = root.find(f"{SSD}System")
    if system is None:
        raise SSPError(f"{where}: no ssd:System")
    components = []
    for element in system.find(f"{SSD}Elements") if system.find(f"{SSD}Elements") is not None else ():
        if element.tag == f"{SSD}System":
            raise SSPError(f"{where}: nested system {element.get('name')!r}: only flat systems are supported")
        if element.tag != f"{SSD}Component":
            raise SSPError(f"{where}: element {element.get('name')!r} ({element.tag}) is not an ssd:Component")
        name, source = element.get("name"), element.get("source")
        if not name or not source:
            raise SSPError(f"{where}: every ssd:Component needs a name and a source")
        values: dict[str, object] = {}
        for binding in element.iter(f"{SSD}ParameterBinding"):
            label = f"{where}: component {name!r} parameter binding"
            if binding.find(f"{SSD}ParameterMapping") is not None:
                raise SSPError(f"{label}: ssd:ParameterMapping is not supported; bind the names directly")
            prefix = binding.get("prefix", "")
            if binding.get("source"):
                try:
                    node = ET.fromstring(read(binding.get("source")))
                except (KeyError, OSError):
                    raise SSPError(f"{label}: source {binding.get('source')!r} not found") from None
                values |= _parameter_set(node, f"{label} ({binding.get('source')})", prefix)
            for inline in binding.iter(f"{SSD}ParameterValues"):
                values |= _parameter_set(inline, label, prefix)
        components.append(Component(name, source, values))
    if not components:
        raise SSPError(f"{where}: the system has no components")
    names = {c.name for c in components}
    connections = []
    for i, c in enumerate(system.iter(f"{SSD}Connection")):
        start, end = c.get("startElement"), c.get("endElement")
        if not start or not end:
            raise SSPError(f"{where}: connection {i + 1} ({c.get('startConnector')} -> {c.get('endConnector')}) "
                           "involves the system's own connectors; only connections between components are supported")
        for element in (start, end):
            if element not in names:
                raise SSPError(f"{where}: connection {i + 1} names component {element!r}, which is not in the system")
        transform = c.find(f"{SSC}LinearTransformation")
        factor = float(transform.get("factor", 1.0)) if transform is not None else 1.0
        offset = float(transform.get("offset", 0.0)) if transform is not None else 0.0
        connections.append((f"{start}.{c.get('startConnector')}", f"{end}.{c.get('endConnector')}", factor, offset))
    default = root.find(f"{SSD}DefaultExperiment")
    step = _step(default)
    if default is None or default.get("stopTime") is None or step is None:
        raise SSPError(f"{where}: the ssd:DefaultExperiment must give stopTime and the step (an OSP annotation "
                       "<osp:FixedStepAlgorithm baseStepSize=...>), so the run is defined by the file")
    experiment = Experiment(float(default.get("startTime", 0.0)), float(default.get("stopTime")), step)
    return Structure(root.get("name") or system.get("name", "ssp"), tuple(components), tuple(connections), experiment)


@contextmanager
def _opened(path: str | os.PathLike) -> Iterator[tuple[Path, Structure, Callable[[Component, Path], Path]]]:
    """``(path, structure, fmu)`` of an .ssp archive, a folder holding SystemStructure.ssd, or an
    .ssd file, while it is open: ``fmu(component, folder)`` is the component's FMU file (taken out
    of an archive into ``folder``)."""
    path = Path(path)
    if path.is_dir():
        path = path / "SystemStructure.ssd"
    if not path.is_file():
        raise SSPError(f"{path}: no such file")
    if path.suffix == ".ssd":
        base = path.parent
        structure = parse_ssd(path.read_bytes(), str(path), lambda rel: (base / PurePosixPath(rel)).read_bytes())
        yield path, structure, lambda c, _: base / PurePosixPath(c.source)
        return
    try:
        zf = zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise SSPError(f"{path}: not an SSP archive (a zip with SystemStructure.ssd)") from None

    def extract(c: Component, folder: Path) -> Path:
        member = str(PurePosixPath(c.source))
        if member not in zf.namelist():
            raise SSPError(f"{path}: component {c.name!r}: {c.source!r} is not in the archive")
        (folder / f"{c.name}.fmu").write_bytes(zf.read(member))
        return folder / f"{c.name}.fmu"

    with zf:
        if "SystemStructure.ssd" not in zf.namelist():
            raise SSPError(f"{path}: the archive has no SystemStructure.ssd")
        yield path, parse_ssd(zf.read("SystemStructure.ssd"), f"{path} (SystemStructure.ssd)",
                              lambda rel: zf.read(str(PurePosixPath(rel)))), extract


def ssp_experiment(path: str | os.PathLike) -> Experiment:
    """The DefaultExperiment of an .ssp archive, a folder holding SystemStructure.ssd, or an .ssd
    file (no FMU is loaded)."""
    with _opened(path) as (_, structure, _):
        return structure.experiment


def read_ssp(path: str | os.PathLike, values: Mapping[str, Mapping[str, object]] | None = None):
    """``(System, Experiment)`` of an .ssp archive, a folder holding SystemStructure.ssd, or an .ssd file.
    ``values`` (component -> variable -> value) overrides or adds to the bound values."""
    from cosim.blocks.fmu_block import FMUBlock, load_fmu
    from cosim.blocks.signals import Gain
    from cosim.system import System

    with _opened(path) as (path, structure, fmu), tempfile.TemporaryDirectory(prefix="cosim-ssp-") as tmp:
        names = [c.name for c in structure.components]
        for name in values or {}:
            if name not in names:
                raise SSPError(f"{path}: no component {name!r} to set values of; components: {', '.join(names)}")
        structure = replace(structure, components=tuple(replace(c, values={**c.values, **(values or {}).get(c.name, {})})
                                                        for c in structure.components))
        fmus = {c.name: fmu(c, Path(tmp)) for c in structure.components}
        return _system(structure, fmus, str(path), FMUBlock, Gain, System, load_fmu)  # FMUs extracted on load


def _system(structure: Structure, fmus: dict[str, Path], where: str, FMUBlock, Gain, System, load_fmu):
    blocks = []
    for c in structure.components:
        if not fmus[c.name].is_file():
            raise SSPError(f"{where}: component {c.name!r}: FMU {c.source!r} not found")
        md = load_fmu(fmus[c.name]).model_description
        causality = {v.name: v.causality for v in md.modelVariables}
        unknown = sorted(set(c.values) - set(causality))
        if unknown:
            raise SSPError(f"{where}: component {c.name!r} binds {unknown}, which its FMU does not have")
        params = {n: v for n, v in c.values.items() if causality[n] in ("parameter", "structuralParameter")}
        start = {n: v for n, v in c.values.items() if n not in params}
        blocks.append(FMUBlock(c.name, fmus[c.name], params=params, start=start))
    connections = []
    for i, (src, dst, factor, offset) in enumerate(structure.connections):
        if factor == 1.0 and offset == 0.0:
            connections.append((src, dst))
            continue
        if offset != 0.0:
            raise SSPError(f"{where}: connection {src} -> {dst}: a LinearTransformation offset is not supported")
        gain = f"{dst.replace('.', '_')}_transform"  # a Gain block carries the LinearTransformation
        blocks.append(Gain(gain, factor))
        connections += [(src, f"{gain}.u"), (f"{gain}.y", dst)]
    return System(structure.name, blocks, connections), structure.experiment


def run_ssp(path: str | os.PathLike, out: str | os.PathLike, force: bool = False) -> str:
    """``cosim run system.ssp``: read, simulate over the DefaultExperiment with the master, write
    ``<out>/results.csv`` (a folder of ours, see :mod:`cosim.outdir`); returns a one-line summary."""
    from cosim.outdir import output_folder
    from cosim.simulate import Settings, simulate

    system, experiment = read_ssp(path)
    try:
        settings = Settings(start_time=experiment.start_time, stop_time=experiment.stop_time,
                            step=experiment.step_size)
    except ValueError as exc:
        raise SSPError(f"{path}: DefaultExperiment: {exc}") from None
    result = simulate(system, settings)
    with output_folder(out, force) as tmp:
        result.save_csv(Path(tmp) / "results.csv")
    stopped = f"; stopped early: {result.stopped}" if result.stopped else ""
    return (f"{system.name}: {len(result.frame)} rows ({len(system.blocks)} FMUs, step {experiment.step_size:g} s, "
            f"until {experiment.stop_time:g} s) in {out}/results.csv{stopped}")
