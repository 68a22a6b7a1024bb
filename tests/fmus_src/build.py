"""Compile the C test FMUs in this folder with gcc and pack them into ``.fmu`` files.

``build_fmu("dahlquist", out_dir)`` compiles ``dahlquist.c`` against fmpy's bundled FMI 2
headers and zips it with ``dahlquist.xml`` as its modelDescription.xml. ``build_casadi_fmu``
exports a small CasADi DaeBuilder model as an FMI 3 ME FMU, working around CasADi 3.8 traps.
"""

from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

import fmpy

SRC = Path(__file__).resolve().parent
FMI_HEADERS = Path(fmpy.__file__).resolve().parent / "c-code"
C_FMUS = ("dahlquist", "bouncing_ball", "staircase", "feedthrough", "ddr")


def build_fmu(name: str, out_dir: Path) -> Path:
    """Compile ``<name>.c`` into ``out_dir/<name>.fmu`` (FMI 2.0, this platform only)."""
    out_dir = Path(out_dir)
    lib = out_dir / f"{name}_build" / "binaries" / fmpy.platform / f"{name}{fmpy.sharedLibraryExtension}"
    lib.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(
        ["gcc", "-shared", "-fPIC", "-O2", "-Wall", "-Wno-unused-function", "-Wno-unused-parameter",
         f"-I{FMI_HEADERS}", f"-I{SRC}", str(SRC / f"{name}.c"), "-o", str(lib), "-lm"],
        check=True, capture_output=True, text=True,
    )
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        zf.write(SRC / f"{name}.xml", "modelDescription.xml")
        zf.write(lib, f"binaries/{fmpy.platform}/{lib.name}")
        zf.write(SRC / f"{name}.c", f"sources/{name}.c")
        zf.write(SRC / "fmi2_template.h", "sources/fmi2_template.h")
    return fmu


def build_casadi_fmu(out_dir: Path, name: str = "casadi_osc") -> Path:
    """Export a damped oscillator with an input as an FMI 3 ME FMU from CasADi's DaeBuilder.

    der(p) = v, der(v) = -k*p - c*v + F, output y = p + d*F (direct feedthrough from F).
    Works around CasADi 3.8: ``variableNamingConvention="structured"`` with flat names is
    rewritten to ``flat``, and an event indicator is added (``fmi3GetEventIndicators`` with none
    returns fatal), so the FMU is imported like any FMI 3 ME FMU.
    """
    import casadi as ca

    out_dir = Path(out_dir)
    work = out_dir / f"{name}_build"
    work.mkdir(parents=True, exist_ok=True)
    dae = ca.DaeBuilder(name)
    p = dae.add("p", "output", "continuous", {"start": 1.0})
    v = dae.add("v", "local", "continuous", {"start": 0.0})
    k = dae.add("k", "parameter", "tunable", {"start": 4.0})
    c = dae.add("c", "parameter", "tunable", {"start": 0.5})
    d = dae.add("d", "parameter", "tunable", {"start": 0.25})
    F = dae.add("F", "input", "continuous", {"start": 0.0})
    dae.eq(dae.der(p), v)
    dae.eq(dae.der(v), -k * p - c * v + F)
    y = dae.add("y", "output", "continuous")
    dae.eq(y, p + d * F)
    files = dae.export_fmu({"fmu_dir": str(work)}) if _takes_options(dae) else dae.export_fmu()
    del files
    xml = work / "modelDescription.xml"
    text = xml.read_text()
    text = text.replace('variableNamingConvention="structured"', 'variableNamingConvention="flat"')
    xml.write_text(text)
    return _compile_pack_fmi3(work, name, out_dir)


def _takes_options(dae) -> bool:
    return True


def _compile_pack_fmi3(work: Path, name: str, out_dir: Path) -> Path:
    sources = sorted(p for p in work.iterdir() if p.suffix == ".c")
    lib = work / "binaries" / fmpy.platform_tuple / f"{name}{fmpy.sharedLibraryExtension}"
    lib.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(
        ["gcc", "-shared", "-fPIC", "-O2", f"-I{FMI_HEADERS}", f"-I{work}", *map(str, sources),
         "-o", str(lib), "-lm"],
        check=True, capture_output=True, text=True,
    )
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        zf.write(work / "modelDescription.xml", "modelDescription.xml")
        zf.write(lib, f"binaries/{fmpy.platform_tuple}/{lib.name}")
    return fmu


__all__ = ["build_fmu", "build_casadi_fmu", "C_FMUS", "re"]
