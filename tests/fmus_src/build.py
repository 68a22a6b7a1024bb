"""Compile the C test FMUs in this folder with gcc and pack them into ``.fmu`` files.

``build_fmu("dahlquist", out_dir)`` compiles ``dahlquist.c`` against fmpy's bundled FMI 2
headers and zips it with ``dahlquist.xml`` as its modelDescription.xml; the names in
``FMI3_FMUS`` (``"dahlquist3"``) compile the same model with ``-DFMI3`` as FMI 3.0. ``build_casadi_fmu``
exports a small CasADi DaeBuilder model as an FMI 3 ME FMU, working around CasADi 3.8 traps.
"""

from __future__ import annotations

import contextlib
import subprocess
import zipfile
from pathlib import Path

import fmpy

SRC = Path(__file__).resolve().parent
FMI_HEADERS = Path(fmpy.__file__).resolve().parent / "c-code"
C_FMUS = ("dahlquist", "bouncing_ball", "staircase", "feedthrough", "ddr", "terminator", "sampler", "stiff",
          "dahlquist3", "bouncing_ball3", "terminator3", "sampler3", "stiff3", "types3", "ddr3", "hazard", "hazard3")
FMI3_FMUS = {"dahlquist3": "dahlquist", "bouncing_ball3": "bouncing_ball", "terminator3": "terminator",
             "sampler3": "sampler", "stiff3": "stiff", "types3": "types3",
             "ddr3": "ddr", "hazard3": "hazard"}  # FMU name -> model source


def build_fmu(name: str, out_dir: Path) -> Path:
    """Compile ``name`` into ``out_dir/<name>.fmu`` (this platform only)."""
    out_dir = Path(out_dir)
    source = FMI3_FMUS.get(name, name)
    fmi3 = name in FMI3_FMUS
    platform = fmpy.platform_tuple if fmi3 else fmpy.platform
    lib = out_dir / f"{name}_build" / "binaries" / platform / f"{name}{fmpy.sharedLibraryExtension}"
    lib.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(
        ["gcc", "-shared", "-fPIC", "-O2", "-Wall", "-Wno-unused-function", "-Wno-unused-parameter",
         *(["-DFMI3"] if fmi3 else []), f"-I{FMI_HEADERS}", f"-I{SRC}", str(SRC / f"{source}.c"),
         "-o", str(lib), "-lm"],
        check=True, capture_output=True, text=True,
    )
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        zf.write(SRC / f"{name}.xml", "modelDescription.xml")
        zf.write(lib, f"binaries/{platform}/{lib.name}")
        for header in ("template.h", "fmi3_template.h" if fmi3 else "fmi2_template.h", f"{source}.c"):
            zf.write(SRC / header, f"sources/{header}")
    return fmu


def build_casadi_fmu(out_dir: Path, name: str = "casadi_osc") -> Path:
    """Export a damped oscillator with an input as an FMI 3 ME FMU from CasADi's DaeBuilder.

    der(p) = v, der(v) = -k*p - c*v + F, outputs p and y = p + d*F (feedthrough from F).
    CasADi 3.8 writes ``variableNamingConvention="structured"`` with flat names such as
    ``__assign__y__``; it is rewritten to ``flat``. Its ``fmi3GetEventIndicators`` returns fatal
    with no indicators and ``fmi3CompletedIntegratorStep`` leaves its outputs unset; the importer
    copes with both, so the generated C code is compiled unchanged.
    """
    import casadi as ca

    work = Path(out_dir) / f"{name}_build"
    work.mkdir(parents=True, exist_ok=True)
    dae = ca.DaeBuilder(name)
    p = dae.add("p", "output", "continuous", {"start": 1.0})
    v = dae.add("v", "local", "continuous", {"start": 0.0})
    k = dae.add("k", "parameter", "tunable", {"start": 4.0})
    c = dae.add("c", "parameter", "tunable", {"start": 0.5})
    d = dae.add("d", "parameter", "tunable", {"start": 0.25})
    F = dae.add("F", "input", "continuous", {"start": 0.0})
    y = dae.add("y", "output", "continuous", {})
    dae.eq(dae.der(p), v)
    dae.eq(dae.der(v), -k * p - c * v + F)
    dae.eq(y, p + d * F)
    with contextlib.chdir(work):
        files = dae.export_fmu({"no_warning": True, "with_serialization": False})
    xml = work / "modelDescription.xml"
    xml.write_text(xml.read_text().replace('variableNamingConvention="structured"',
                                           'variableNamingConvention="flat"'))
    sources = [str(work / f) for f in files if f.endswith(".c")]
    lib = work / "binaries" / fmpy.platform_tuple / f"{name}{fmpy.sharedLibraryExtension}"
    lib.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{FMI_HEADERS}", *sources, "-o", str(lib), "-lm"],
                   check=True, capture_output=True, text=True)
    fmu = Path(out_dir) / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        zf.write(xml, "modelDescription.xml")
        zf.write(lib, f"binaries/{fmpy.platform_tuple}/{lib.name}")
        for local, archive in files.items():
            if archive.startswith("sources/"):
                zf.write(work / local, archive)
    return fmu
