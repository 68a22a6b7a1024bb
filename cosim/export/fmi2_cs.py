"""Self-contained FMI 2.0 co-simulation FMUs: CasADi-generated C plus a small C wrapper.

The archive holds the CasADi C code of ``f``, ``h`` and their forward derivative
(for ``fmi2GetDirectionalDerivative``), the wrapper rendered from
``templates/fmi2_cs.c`` (RK4 with the sub-step ``rk4_step`` as a tunable
parameter, the FMI state machine, get/set/serialize FMU state), the FMI 2
headers, a ``buildDescription.xml`` and ``documentation/build.txt``; the binary
is compiled with the machine's C compiler (see :mod:`cosim.export.c_fmu`). No
Python is needed at run time.

Value references: states, inputs, parameters, (with ``start_parameters``) ``x0_<state>`` for each
state, the other outputs, ``rk4_step``.
With :class:`~cosim.export.loop.Samples` (a closed loop's noise), the last inputs
of the model are local variables driven from the embedded sample table.
"""

from __future__ import annotations

import os
import string
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from cosim.export.c_fmu import package
from cosim.export.description import (Experiment, ExportError, c_strings, check_exportable, default_experiment,
                                      feedthrough, identifier, real, unit_definitions)
from cosim.export.loop import Samples
from cosim.model import Model

STEP_NAME = "rk4_step"


@dataclass(frozen=True)
class Layout:
    """Value references of a model's variables in the CS FMU (see the module notes)."""

    names: tuple[str, ...]  # index == value reference
    model: Model
    sampled: tuple[str, ...] = ()  # inputs driven by the sample table (the last ones)
    starts: tuple[str, ...] = ()  # start parameters, one per state (``start_parameters=True``)

    @classmethod
    def of(cls, model: Model, samples: Samples | None = None, start_parameters: bool = False) -> "Layout":
        sampled = samples.names if samples is not None else ()
        if tuple(model.inputs[len(model.inputs) - len(sampled):]) != sampled:
            raise ExportError(f"model {model.name!r}: the sampled channels {list(sampled)} must be its last inputs")
        starts = tuple(start_parameter(s) for s in model.states) if start_parameters else ()
        clash = sorted(set(starts) & set(model.variables))
        if clash:
            raise ExportError(f"model {model.name!r}: variable name(s) {clash} clash with the states' start parameters")
        extra = tuple(n for n in model.outputs if n not in model.states)
        return cls((*model.states, *model.inputs, *model.params, *starts, *extra, STEP_NAME), model, sampled, starts)

    def state_of(self, name: str) -> int:
        """The state index a start parameter sets, else -1."""
        return self.starts.index(name) if name in self.starts else -1

    @property
    def free_inputs(self) -> tuple[str, ...]:
        return self.model.inputs[:len(self.model.inputs) - len(self.sampled)]

    @property
    def step_vr(self) -> int:
        return len(self.names) - 1

    def vr(self, name: str) -> int:
        return self.names.index(name)

    def calculated(self, name: str) -> bool:
        return name in self.model.outputs and name not in self.model.states


def start_parameter(state: str) -> str:
    """The name of the fixed parameter that sets ``state``'s start value (``x0_<state>``)."""
    return f"x0_{state}"


def casadi_functions(model: Model, ident: str) -> tuple[ca.Function, ca.Function, ca.Function]:
    """``f``, ``h`` and ``fwd(x, u, p, dx, du) -> (dxdot, dy)`` named for C, in SX when the model allows."""
    nx, nu, np_ = len(model.states), len(model.inputs), len(model.params)
    for sym in (ca.SX, ca.MX):
        try:
            x, u, p, dx, du = (sym.sym(n, k) for n, k in (("x", nx), ("u", nu), ("p", np_), ("dx", nx), ("du", nu)))
            xdot, y = model.f(x, u, p), model.h(x, u, p)
            dxdot, dy = (ca.jtimes(e, ca.vertcat(x, u), ca.vertcat(dx, du)) for e in (xdot, y))
        except RuntimeError:
            if sym is ca.MX:
                raise
            continue
        return (ca.Function(f"{ident}_f", [x, u, p], [xdot]), ca.Function(f"{ident}_h", [x, u, p], [y]),
                ca.Function(f"{ident}_fwd", [x, u, p, dx, du], [dxdot, dy]))
    raise AssertionError("unreachable")


def common_substitutions(model: Model, ident: str, funs: tuple[ca.Function, ...],
                         samples: Samples | None) -> dict[str, object]:
    """The template values the FMI 2 and FMI 3 wrappers share (sizes, sample table, CasADi names)."""
    f, h, fwd = funs
    table = samples.table if samples is not None else np.zeros((1, 0))
    templates = resources.files("cosim.export").joinpath("templates")
    sizes = dict(NX=len(model.states), NU=len(model.inputs), NP=len(model.params), NY=len(model.outputs),
                 NW=table.shape[1], N_ROWS=table.shape[0], SAMPLE_PERIOD=real(samples.period if samples else 1.0),
                 SAMPLE_T0=real(samples.start_time if samples else 0.0),
                 SZ_ARG=max(g.sz_arg() for g in funs), SZ_RES=max(g.sz_res() for g in funs),
                 SZ_IW=max(g.sz_iw() for g in funs), SZ_W=max(g.sz_w() for g in funs))
    return dict(
        sizes,
        SIZES=string.Template(templates.joinpath("sizes.h").read_text()).substitute(sizes),
        RK4_STEP=string.Template(templates.joinpath("rk4_step.c").read_text()).substitute(F_NAME=f.name(),
                                                                                         H_NAME=h.name()),
        MODEL_NAME=model.name, MODEL_IDENTIFIER=ident, MODEL_SOURCE=f"{ident}_model.c",
        MODEL_HEADER=f"{ident}_model.h", WRAPPER_SOURCE=f"{ident}.c", STEP_NAME=STEP_NAME,
        SAMPLES=", ".join(map(real, table.ravel())) or "0.0",
        F_NAME=f.name(), H_NAME=h.name(), FWD_NAME=fwd.name())


def _render_wrapper(model: Model, layout: Layout, ident: str, funs: tuple[ca.Function, ...], token: str,
                    substep: float, samples: Samples | None) -> str:
    starts = [_start(model, layout, n, substep, samples) for n in layout.names]
    y_of_vr = [model.outputs.index(n) if n in model.outputs else -1 for n in layout.names]
    template = resources.files("cosim.export").joinpath("templates/fmi2_cs.c").read_text()
    return string.Template(template).substitute(
        common_substitutions(model, ident, funs, samples), GUID=token, NV=len(layout.names), VR_STEP=layout.step_vr,
        START=", ".join(real(s) for s in starts), Y_OF_VR=", ".join(map(str, y_of_vr)),
        CALCULATED=", ".join(str(int(layout.calculated(n))) for n in layout.names), NAMES=c_strings(layout.names),
        STATE_OF=", ".join(str(layout.state_of(n)) for n in layout.names))


def _start(model: Model, layout: Layout, name: str, substep: float, samples: Samples | None) -> float:
    if name == STEP_NAME:
        return substep
    if name in layout.sampled:
        return float(samples.table[0, samples.names.index(name)])
    if name in layout.starts:
        return model.variables[model.states[layout.state_of(name)]].start
    return 0.0 if layout.calculated(name) else model.variables[name].start


def _scalar_variable(model: Model, layout: Layout, name: str, substep: float, samples: Samples | None) -> ET.Element:
    if name == STEP_NAME:
        sv = ET.Element("ScalarVariable", name=name, valueReference=str(layout.step_vr),
                        description="internal RK4 sub-step: each doStep takes ceil(h / rk4_step) equal sub-steps",
                        causality="parameter", variability="tunable", initial="exact")
        ET.SubElement(sv, "Real", start=real(substep), min="0.0")
        return sv
    if name in layout.starts:
        state = model.variables[model.states[layout.state_of(name)]]
        sv = ET.Element("ScalarVariable", name=name, valueReference=str(layout.vr(name)),
                        description=f"start value of the state {state.name}", causality="parameter",
                        variability="fixed", initial="exact")
        ET.SubElement(sv, "Real", {"unit": state.unit} if state.unit else {}, start=real(state.start))
        return sv
    var = model.variables[name]
    attrs = {"name": name, "valueReference": str(layout.vr(name))}
    if var.description:
        attrs["description"] = var.description
    if name in layout.sampled:
        attrs |= {"causality": "local", "variability": "discrete", "initial": "exact"}
    elif var.causality == "state":
        attrs |= {"causality": "output" if name in model.outputs else "local", "variability": "continuous",
                  "initial": "exact"}
    elif var.causality == "parameter":
        attrs |= {"causality": "parameter", "variability": "tunable", "initial": "exact"}
    elif var.causality == "input":
        attrs |= {"causality": "input", "variability": "continuous"}
    else:
        attrs |= {"causality": "output", "variability": "continuous", "initial": "calculated"}
    sv = ET.Element("ScalarVariable", attrs)
    real_attrs = {}
    if var.unit:
        real_attrs["unit"] = var.unit
    if var.causality != "output":
        real_attrs["start"] = real(_start(model, layout, name, substep, samples))
    if var.min is not None:
        real_attrs["min"] = real(var.min)
    if var.max is not None:
        real_attrs["max"] = real(var.max)
    ET.SubElement(sv, "Real", real_attrs)
    return sv


def model_description(model: Model, ident: str, sources: list[str], token: str, experiment: Experiment,
                      substep: float, samples: Samples | None = None, start_parameters: bool = False) -> ET.Element:
    """The FMI 2.0 modelDescription.xml of the CS FMU."""
    layout = Layout.of(model, samples, start_parameters)
    root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName=model.name, guid=token,
                      description=model.description, generationTool="hpf-cosim (cosim.export.fmi2_cs)",
                      variableNamingConvention="flat", numberOfEventIndicators="0")
    cs = ET.SubElement(root, "CoSimulation", modelIdentifier=ident, needsExecutionTool="false",
                       canHandleVariableCommunicationStepSize="true", canInterpolateInputs="false",
                       maxOutputDerivativeOrder="0", canRunAsynchronuously="false",
                       canBeInstantiatedOnlyOncePerProcess="false", canNotUseMemoryManagementFunctions="false",
                       canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                       providesDirectionalDerivative="true")
    files = ET.SubElement(cs, "SourceFiles")
    for name in sources:
        ET.SubElement(files, "File", name=name)
    units = unit_definitions(model)
    if units is not None:
        root.append(units)
    categories = ET.SubElement(root, "LogCategories")
    ET.SubElement(categories, "Category", name="logStatusError", description="errors (bad arguments, failed steps)")
    root.append(default_experiment(experiment))
    variables = ET.SubElement(root, "ModelVariables")
    for name in layout.names:
        variables.append(_scalar_variable(model, layout, name, substep, samples))
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    direct = feedthrough(model)
    for i, name in sorted(enumerate(model.outputs), key=lambda item: layout.vr(item[1])):  # FMI 2: index order
        deps = [layout.vr(u) + 1 for j, u in enumerate(layout.free_inputs) if direct[i, j]]
        ET.SubElement(outputs, "Unknown", index=str(layout.vr(name) + 1), dependencies=" ".join(map(str, deps)))
    calculated = [n for n in model.outputs if layout.calculated(n)]
    if calculated:
        initial = ET.SubElement(structure, "InitialUnknowns")
        for name in calculated:
            ET.SubElement(initial, "Unknown", index=str(layout.vr(name) + 1))
    return root


def export_fmi2_cs(model: Model, path: str | os.PathLike, experiment: Experiment = Experiment(),
                   substep: float | None = None, samples: Samples | None = None,
                   start_parameters: bool = False) -> Path:
    """Write ``model`` as a self-contained FMI 2.0 co-simulation FMU at ``path`` and return the path.

    ``substep`` is the default of the ``rk4_step`` parameter (``experiment.step_size`` if None);
    ``samples`` drives the model's last inputs from a table (a closed loop's noise);
    ``start_parameters`` adds a fixed parameter ``x0_<state>`` per state that sets its start value
    (what an SSP binds: importers such as libcosim bind parameters and inputs only).
    """
    check_exportable(model, reserved=(STEP_NAME,))
    substep = experiment.step_size if substep is None else float(substep)
    ident = identifier(model.name)
    funs = casadi_functions(model, ident)
    layout = Layout.of(model, samples, start_parameters)

    def render(token: str, sources: list[str]) -> tuple[str, ET.Element]:
        return (_render_wrapper(model, layout, ident, funs, token, substep, samples),
                model_description(model, ident, sources, token, experiment, substep, samples, start_parameters))

    return package(path, model.name, ident, funs, "2", render)
