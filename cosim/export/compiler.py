"""Compile FMU sources into a shared library with the machine's C compiler."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path

import fmpy

from cosim.export.description import ExportError

FLAGS = ("-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-I", "sources")
_EXTENSIONS = {"linux64": ".so", "darwin64": ".dylib", "win64": ".dll"}


def platform_binary(platform: str, identifier: str) -> str:
    """Archive path of the binary, e.g. ``binaries/linux64/ddr.so`` (FMI 2 platform names)."""
    return f"binaries/{platform}/{identifier}{_EXTENSIONS[platform]}"


def fmi2_platform() -> str:
    """This machine's FMI 2 platform name; only POSIX compilers (cc/gcc/clang) are driven here."""
    if fmpy.platform not in ("linux64", "darwin64"):
        raise ExportError(f"building FMI 2 binaries on {fmpy.platform} is not supported; "
                          "rebuild from the FMU's sources/ with your compiler (see documentation/build.txt)")
    return fmpy.platform


def compile_command(sources: list[str], output: str) -> list[str]:
    """The compiler command (``$CC`` or ``cc``) for a position-independent shared library."""
    cc = shlex.split(os.environ.get("CC", "cc"))
    if shutil.which(cc[0]) is None:
        raise ExportError(f"C compiler {cc[0]!r} not found; install gcc or clang or set CC")
    return [*cc, *FLAGS, *sources, "-o", output, "-lm"]


def compile_shared(workdir: Path, sources: list[str], output: str) -> bytes:
    """Compile ``sources`` (paths relative to ``workdir``, so no temp paths leak into the binary)."""
    command = compile_command(sources, output)
    done = subprocess.run(command, cwd=workdir, capture_output=True, text=True)
    if done.returncode != 0:
        raise ExportError(f"compiling {output} failed ({shlex.join(command)}):\n{done.stderr.strip()}")
    return (workdir / output).read_bytes()
