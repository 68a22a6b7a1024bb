"""Compile FMU sources into a shared library with the machine's C compiler."""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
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


def compile_command(sources: list[str], output: str, flags: tuple[str, ...] = FLAGS) -> list[str]:
    """The compiler command (``$CC`` or ``cc``) for a position-independent shared library."""
    cc = shlex.split(os.environ.get("CC", "cc"))
    if not cc or shutil.which(cc[0]) is None:
        raise ExportError(f"C compiler {cc[0] if cc else os.environ.get('CC')!r} not found; "
                          "install gcc or clang or set CC")
    return [*cc, *flags, *sources, "-o", output, "-lm"]


LIBRARY_FLAGS = ("-shared", "-fPIC", "-O2")  # symbols stay visible: loaded with ctypes / casadi.external


def cache_dir(kind: str) -> Path:
    """A writable folder ``kind`` for compiled libraries: under ``$COSIM_CACHE``, else
    ``$XDG_CACHE_HOME/hpf-cosim`` (``~/.cache/hpf-cosim``), else ``<tempdir>/hpf-cosim``."""
    root = os.environ.get("COSIM_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "hpf-cosim")
    tried = []
    for base in (root, os.path.join(tempfile.gettempdir(), "hpf-cosim")):
        path = Path(base) / kind
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            tried.append(f"{path} ({err.strerror})")
            continue
        if os.access(path, os.W_OK | os.X_OK):
            return path
        tried.append(f"{path} (not writable)")
    raise ExportError(f"no writable cache folder for compiled libraries: tried {', '.join(tried)}; set COSIM_CACHE")


def cached_library(code: str, stem: str, kind: str) -> Path:
    """The shared library compiled from C ``code`` with ``$CC`` (cached by a hash of the code and
    the compiler command). The library is written under a temporary name in the cache folder and
    renamed, so concurrent processes never load a half-written file. Raises ExportError when the
    compiler is missing or fails."""
    compiler = [*shlex.split(os.environ.get("CC", "cc")), *LIBRARY_FLAGS]
    key = hashlib.sha256("\0".join([code, *compiler]).encode()).hexdigest()[:16]
    folder = cache_dir(kind)
    lib = folder / f"{stem}_{key}.so"
    if lib.exists():
        return lib
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / f"{stem}.c", Path(tmp) / f"{stem}.so"
        command = compile_command([str(src)], str(out), LIBRARY_FLAGS)
        src.write_text(code)
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise ExportError(f"compiling {stem} failed ({shlex.join(command)}):\n{done.stderr.strip()[-2000:]}")
        fd, part = tempfile.mkstemp(prefix=f".{lib.name}.", suffix=".part", dir=folder)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(out.read_bytes())
            os.chmod(part, 0o755 & ~_umask())
            os.replace(part, lib)
        except BaseException:
            Path(part).unlink(missing_ok=True)
            raise
    return lib


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def compile_shared(workdir: Path, sources: list[str], output: str) -> bytes:
    """Compile ``sources`` (paths relative to ``workdir``, so no temp paths leak into the binary)."""
    command = compile_command(sources, output)
    done = subprocess.run(command, cwd=workdir, capture_output=True, text=True)
    if done.returncode != 0:
        raise ExportError(f"compiling {output} failed ({shlex.join(command)}):\n{done.stderr.strip()}")
    return (workdir / output).read_bytes()
