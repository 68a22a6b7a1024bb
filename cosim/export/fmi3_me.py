"""FMI 3.0 model exchange FMUs from CasADi's ``DaeBuilder.export_fmu`` and ``compile_fmu``.

CasADi 3.8 writes the C sources and modelDescription.xml; this module fixes
what it gets wrong and packs the archive itself:

* ``variableNamingConvention="structured"`` with names like ``__assign__der(x)__``
  (invalid for structured naming): rewritten to ``flat``.
* ``fmi3GetEventIndicators`` returns ``fmi3Fatal`` when there are no event
  indicators (fixed-step importers call it anyway): patched to return ``fmi3OK``.
* start values kept to 6 significant digits in the XML (min/max in %.16e):
  rewritten with the shortest round-trip repr from the model declaration
  (the C code is exact).
* states default to ``initial="calculated"`` so their start values vanish:
  every state is declared ``initial="exact"`` with its start, and CasADi's
  InitialUnknowns (which still list those states) are pruned to match.
* array (``dimension``) variables are exported wrongly: every variable is a scalar.
* units are referenced but not defined, the generation time and a random
  instantiation token make builds differ: UnitDefinitions are added, the
  timestamp dropped and the token derived from the content.
* ``pack_fmu`` zips with file times and removes inputs in place: the archive is
  written by :func:`cosim.export.archive.write_archive` (fixed times, atomic).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import casadi as ca

from cosim.export.archive import content_token, write_archive
from cosim.export.description import (Experiment, ExportError, check_exportable, check_generated_c, default_experiment,
                                      identifier, real, to_bytes, unit_definitions)
from cosim.export.headers import fmi_header_dir
from cosim.model import Model

_NO_INDICATORS = "  // No zero crossings\n  return fmi3Fatal;"
_XML_ORDER = ("ModelExchange", "CoSimulation", "ScheduledExecution", "UnitDefinitions", "TypeDefinitions",
              "LogCategories", "DefaultExperiment", "ModelVariables", "ModelStructure", "Annotations")


def dae_builder(model: Model) -> ca.DaeBuilder:
    """A scalar-only DaeBuilder for ``model`` with exact state starts (see the module notes)."""
    dae = ca.DaeBuilder(identifier(model.name))
    sym: dict[str, ca.MX] = {}

    def opts(name: str, **extra: object) -> dict:
        var = model.variables[name]
        out: dict = dict(extra)
        if var.causality != "output":
            out["start"] = float(var.start)
        if var.unit:
            out["unit"] = var.unit
        if var.description:
            out["description"] = var.description
        if var.min is not None:
            out["min"] = float(var.min)
        if var.max is not None:
            out["max"] = float(var.max)
        return out

    for n in model.params:
        sym[n] = dae.add(n, "parameter", "tunable", opts(n))
    for n in model.inputs:
        sym[n] = dae.add(n, "input", opts(n))
    for n in model.states:
        sym[n] = dae.add(n, "output" if n in model.outputs else "local", "continuous", opts(n, initial="exact"))
    x, u, p = (ca.vertcat(*[sym[n] for n in names]) if names else ca.MX(0, 1)
               for names in (model.states, model.inputs, model.params))
    xdot = model.f(x, u, p)
    for i, n in enumerate(model.states):
        dae.eq(dae.der(sym[n]), xdot[i])
    y = model.h(x, u, p)
    for i, n in enumerate(model.outputs):
        if n not in model.states:
            dae.eq(dae.add(n, "output", opts(n)), y[i])
    return dae


def patch_event_indicators(wrapper: str, model_name: str) -> str:
    """Make ``fmi3GetEventIndicators`` return ``fmi3OK`` (not fatal) when there are none."""
    start = wrapper.find("fmi3Status fmi3GetEventIndicators(")
    end = wrapper.find("FMI3_Export", start)
    body = wrapper[start:end]
    if start < 0 or body.count(_NO_INDICATORS) != 1:
        raise ExportError(f"model {model_name!r}: CasADi's fmi3GetEventIndicators no longer has the expected "
                          f"'no zero crossings' branch; update cosim.export.fmi3_me.patch_event_indicators")
    fixed = body.replace(_NO_INDICATORS, "  // No zero crossings: nothing to report\n  return fmi3OK;")
    return wrapper[:start] + fixed + wrapper[end:]


def fix_description(xml: bytes, model: Model, experiment: Experiment) -> ET.Element:
    """Rewrite CasADi's modelDescription.xml (see the module notes); the token is set later."""
    root = ET.fromstring(xml)
    root.attrib.pop("generationDateAndTime", None)
    root.set("variableNamingConvention", "flat")
    root.set("generationTool", f"hpf-cosim (CasADi {ca.__version__} DaeBuilder.export_fmu)")
    if model.description:
        root.set("description", model.description)
    for var in root.find("ModelVariables"):
        if "dimension" in var.attrib or var.find("Dimension") is not None:
            raise ExportError(f"model {model.name!r}: CasADi exported array variable {var.get('name')!r}")
        declared = model.variables.get(var.get("name", ""))
        if declared is not None and declared.causality != "output":
            var.set("start", real(declared.start))
        for bound in ("min", "max"):
            if declared is not None and getattr(declared, bound) is not None:
                var.set(bound, real(getattr(declared, bound)))
    exact = {v.get("valueReference") for v in root.find("ModelVariables") if v.get("initial") == "exact"}
    structure = root.find("ModelStructure")
    for unknown in structure.findall("InitialUnknown"):
        if unknown.get("valueReference") in exact:
            structure.remove(unknown)
    extra = [e for e in (unit_definitions(model), default_experiment(experiment)) if e is not None]
    children = sorted([*root, *extra], key=lambda e: _XML_ORDER.index(e.tag))
    for child in list(root):
        root.remove(child)
    root.extend(children)
    return root


def export_fmi3_me(model: Model, path: str | os.PathLike, experiment: Experiment = Experiment()) -> Path:
    """Write ``model`` as an FMI 3.0 model-exchange FMU at ``path`` and return the path."""
    check_exportable(model)
    dae = dae_builder(model)
    ident = dae.name()
    with tempfile.TemporaryDirectory(prefix="cosim-fmi3-") as tmp, contextlib.chdir(tmp):
        files = dae.export_fmu({"no_warning": True, "with_serialization": False})
        check_generated_c(Path(f"{ident}.c").read_text(), model.name)
        wrapper = Path(f"{ident}_wrap.c")
        wrapper.write_text(patch_event_indicators(wrapper.read_text(), model.name))
        root = fix_description(Path("modelDescription.xml").read_bytes(), model, experiment)
        files = dae.compile_fmu(files, {"include_dirs": [str(fmi_header_dir())],
                                        "compiler_options": {"flags": ["-O2", "-w"]}})
        entries = {arc.removeprefix("./"): Path(local).read_bytes()
                   for local, arc in files.items() if local != "modelDescription.xml"}
    root.set("instantiationToken", "")
    token = content_token({k: v for k, v in entries.items() if not k.startswith("binaries/")}
                          | {"modelDescription.xml": to_bytes(root)})
    root.set("instantiationToken", "{%s}" % token)
    entries["modelDescription.xml"] = to_bytes(root)
    return write_archive(path, entries)
