"""Compile FMU sources into a shared library with the machine's C compiler."""

from __future__ import annotations

import hashlib
import logging
import os
import shlex
import shutil
import stat
import subprocess
import tempfile
from functools import lru_cache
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
    return [*_checked_cc(), *flags, *sources, "-o", output, "-lm"]


LIBRARY_FLAGS = ("-shared", "-fPIC", "-O2")  # symbols stay visible: loaded with ctypes / casadi.external
_log = logging.getLogger(__name__)


def _uid() -> int | None:
    return os.getuid() if hasattr(os, "getuid") else None


def _unsafe(path: Path) -> str | None:
    """Why ``path`` is no place for libraries this process will load (None when it is): it must be
    owned by this user and writable by nobody else, and its parent must not let others rename it
    (world-writable without the sticky bit). POSIX only; elsewhere nothing is checked."""
    uid = _uid()
    if uid is None:
        return None
    st, parent = path.stat(), path.parent.stat()
    if st.st_uid != uid:
        return f"owned by uid {st.st_uid}, not by you (uid {uid})"
    if st.st_mode & 0o022:
        return f"writable by {'others' if st.st_mode & 0o002 else 'its group'} (mode {stat.S_IMODE(st.st_mode):o})"
    if parent.st_mode & 0o002 and not parent.st_mode & stat.S_ISVTX:
        return f"its parent {path.parent} is world-writable without the sticky bit"
    return None


def cache_dir(kind: str) -> Path:
    """A private folder ``kind`` for compiled libraries: under ``$COSIM_CACHE``, else
    ``$XDG_CACHE_HOME/hpf-cosim`` (``~/.cache/hpf-cosim``), else ``<tempdir>/hpf-cosim-<uid>``.
    A folder owned by someone else, writable by others, or in a folder where others may rename it
    is not used (the next one is, with a warning); created folders have mode 0700."""
    root = os.environ.get("COSIM_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "hpf-cosim")
    uid = _uid()
    tried = []
    for base in (root, os.path.join(tempfile.gettempdir(), "hpf-cosim" + (f"-{uid}" if uid is not None else ""))):
        path = Path(base) / kind
        try:
            path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
            path.mkdir(exist_ok=True, mode=0o700)
            problem = _unsafe(path)
        except OSError as err:
            tried.append(f"{path} ({err.strerror or err})")
            continue
        if problem is None and os.access(path, os.W_OK | os.X_OK):
            if tried:
                _log.warning("compiled-library cache %s not used; using %s", "; ".join(tried), path)
            return path
        tried.append(f"{path} ({problem or 'not writable'})")
    raise ExportError(f"no private writable cache folder for compiled libraries: tried {'; '.join(tried)}; "
                      "set COSIM_CACHE to a folder of your own (mode 0700)")


def _checked_cc() -> list[str]:
    """``$CC`` (or ``cc``) as a command, checked to exist."""
    cc = shlex.split(os.environ.get("CC", "cc"))
    if not cc or shutil.which(cc[0]) is None:
        raise ExportError(f"C compiler {cc[0] if cc else os.environ.get('CC')!r} not found; "
                          "install gcc or clang or set CC")
    return cc


@lru_cache(maxsize=8)
def compiler_version(cc: tuple[str, ...]) -> str:
    """What ``cc --version`` prints (part of the cache key: a new compiler rebuilds)."""
    try:
        done = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"unknown ({err})"
    return (done.stdout or done.stderr).strip()


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:32]


def cached_library(code: str, stem: str, kind: str) -> Path:
    """The shared library compiled from C ``code`` with ``$CC``, from the cache when it holds it.

    Entries are keyed by a SHA-256 of the code, the compiler command and the compiler's version
    (``<stem>_<key>.<content hash>.so``) and their content is verified against the hash in their
    name before the path is returned: a truncated or altered library is deleted and rebuilt, never
    loaded. A new library is written under a temporary name and renamed. The folder is private
    (:func:`cache_dir`). Raises ExportError when the compiler is missing or fails."""
    cc = _checked_cc()
    key = hashlib.sha256("\0".join([code, *cc, *LIBRARY_FLAGS, compiler_version(tuple(cc))]).encode()).hexdigest()[:32]
    folder = cache_dir(kind)
    prefix = f"{stem}_{key}."
    for lib in sorted(folder.glob(f"{prefix}*.so")):
        try:
            if lib.name == f"{prefix}{_digest(lib.read_bytes())}.so":
                return lib
        except OSError:
            continue
        _log.warning("cached library %s does not match its hash (truncated or altered); rebuilding it", lib)
        lib.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / f"{stem}.c", Path(tmp) / f"{stem}.so"
        command = [*cc, *LIBRARY_FLAGS, src.name, "-o", out.name, "-lm"]  # relative: the same bytes every build
        src.write_text(code)
        done = subprocess.run(command, capture_output=True, text=True, cwd=tmp)
        if done.returncode != 0:
            raise ExportError(f"compiling {stem} failed ({shlex.join(command)}):\n{done.stderr.strip()[-2000:]}")
        data = out.read_bytes()
    lib = folder / f"{prefix}{_digest(data)}.so"
    fd, part = tempfile.mkstemp(prefix=f".{lib.name}.", suffix=".part", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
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
