"""``cosim build-fmus [--out fmus] [--studies studies]``: rebuild every FMU, deterministically.

Builds every registered model and the analytic centerline field (paper 7.2) as
``<out>/fmi3_me/<name>.fmu``, ``<out>/fmi3_cs/<name>.fmu`` and
``<out>/fmi2_cs/<name>.fmu``, and each study's closed loop under ``<studies>`` the
same way; a loop with noise is built as co-simulation only (its samples are a
table held per step), one with delays or time tables
cannot be one FMU: those are listed as skipped, with the reason. ``<out>`` must be missing,
empty or carry the marker of :mod:`cosim.outdir` (``--force`` claims another folder); stale
.fmu files are removed only when the previous manifest lists them (nothing else is ever
deleted), and ``<out>/manifest.json`` records the SHA-256 of each
FMU's modelDescription.xml and sources, so a rebuild that changes an FMU shows
in ``git diff``. The .fmu files themselves are build products (not committed). The command line re-runs
itself with OpenBLAS's reference kernel (:data:`REFERENCE_BLAS`), so the hashes do not depend on the CPU.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import zipfile
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterator

from tqdm import tqdm

from cosim.errors import CompositionError
from cosim.export.description import Experiment, ExportError
from cosim.export.field import field_model
from cosim.export.fmi2_cs import export_fmi2_cs
from cosim.export.fmi3 import export_fmi3_cs, export_fmi3_me
from cosim.export.targets import Target, is_study, resolve
from cosim.model import Model
from cosim.outdir import OutputError, claim_folder, write_file_atomic
from cosim.progress import bar as progress_bar

# Grid fields embed a sparse-LU solution whose last bits depend on the BLAS kernel OpenBLAS picks for the CPU, or
# is told by OPENBLAS_CORETYPE (Haswell, SkylakeX and Sandybridge kernels give three different 7.10 fields; Zen gives
# Haswell's): builds run with this one (AVX2, on every x86-64 CPU since 2013), so the manifest's hashes do not
# depend on the machine.
REFERENCE_BLAS = {"OPENBLAS_CORETYPE": "Haswell"}
FLAVOURS = {"fmi3_me": export_fmi3_me, "fmi3_cs": export_fmi3_cs, "fmi2_cs": export_fmi2_cs}
CS_FLAVOURS = ("fmi3_cs", "fmi2_cs")  # the ones taking rk4_step and a noise sample table


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("fmus"), help="output folder (default fmus/)")
    parser.add_argument("--studies", type=Path, default=Path("studies"),
                        help="folder searched for study files (default studies/)")
    parser.add_argument("--force", action="store_true",
                        help="build into --out even if that folder was not written by hpf-cosim")


def centerline_target() -> Target:
    from cosim.fields import load_field

    field = load_field({"type": "centerline", "name": "centerline_field"})
    return Target(field_model(field, "centerline_field", "paper 7.2 (figure 22): move along +x at speed 1, "
                              "keep y = 0; V = -x + y^2/2"), Experiment(), "field", "centerline")


def targets(studies: Path) -> Iterator[tuple[str, Callable[[], Target]]]:
    """(label, thunk) for everything to build, in a fixed order; thunks may raise."""
    import cosim.models

    for name in cosim.models.names():
        yield name, lambda name=name: resolve(name)
    yield "centerline_field", centerline_target
    for path in sorted(studies.rglob("*.y*ml")) if studies.is_dir() else ():
        if path.suffix in (".yaml", ".yml") and is_study(path):
            shown = (Path(studies.name) / path.relative_to(studies)).as_posix()  # the same from any folder
            yield shown, lambda path=path, shown=shown: replace(resolve(str(path)), source=shown)


def digest(fmu: Path) -> dict[str, str]:
    """SHA-256 of modelDescription.xml and of the sources (not the binary) of an FMU."""
    with zipfile.ZipFile(fmu) as zf:
        sources = hashlib.sha256()
        for name in sorted(n for n in zf.namelist() if n.startswith("sources/")):
            sources.update(name.encode() + b"\0" + zf.read(name))
        return {"modelDescription.xml": hashlib.sha256(zf.read("modelDescription.xml")).hexdigest(),
                "sources": sources.hexdigest()}


def _previous(out: Path) -> set[str]:
    """The FMUs (relative paths) the manifest in ``out`` lists: the ones a rebuild may remove."""
    try:
        old = json.loads((out / "manifest.json").read_text())
    except (OSError, ValueError):
        return set()
    return {k for k in old if isinstance(k, str) and k.endswith(".fmu") and "/" in k and ".." not in k} \
        if isinstance(old, dict) else set()


def _say(message: str) -> None:
    tqdm.write(message, file=sys.stdout)  # above the progress bar (on stderr), if one shows


def build_all(out: Path, studies: Path, log: Callable[[str], None] | None = None,
              force: bool = False) -> tuple[dict[str, dict], list[str]]:
    """Build everything into ``out``; returns (manifest, failures). Raises
    :class:`cosim.outdir.OutputError` when ``out`` may not be written (see the module docstring)."""
    log = log or _say
    claim_folder(out, force)
    previous = _previous(out)
    manifest: dict[str, dict] = {}
    failures: list[str] = []
    todo = list(targets(studies))
    for label, make in progress_bar(len(todo), "build-fmus", "target", iterable=todo):
        try:
            target = make()
        except CompositionError as exc:  # noise, delays, time tables: no single-FMU form
            log(f"skipped {label}: {exc}")
            continue
        except (ExportError, ValueError, ImportError) as exc:  # ImportError: a part not installed yet
            failures.append(label)
            log(f"FAILED {label}: {exc}")
            continue
        model: Model = target.model
        for flavour, export in FLAVOURS.items():
            path = out / flavour / f"{model.name}.fmu"
            if target.samples is not None and flavour == "fmi3_me":
                log(f"skipped {label} ({flavour}): its noise is a per-step sample table, only co-simulation holds it")
                continue
            extra = target.fmi2_options() if flavour in CS_FLAVOURS else {}
            try:
                export(model, path, target.experiment, **extra)
            except ExportError as exc:
                failures.append(f"{label} ({flavour})")
                log(f"FAILED {label} ({flavour}): {exc}")
                continue
            manifest[path.relative_to(out).as_posix()] = {"from": f"{target.kind} {target.source}", **digest(path)}
            log(f"built {path} ({target.kind} {target.source})")
    for flavour in FLAVOURS:
        for stale in sorted((out / flavour).glob("*.fmu")):
            rel = stale.relative_to(out).as_posix()
            if rel not in manifest and rel in previous:
                stale.unlink()
                log(f"removed stale {stale}")
            elif rel not in manifest:
                log(f"left {stale} alone: not in the previous manifest, so not known to be ours")
    write_file_atomic(out / "manifest.json", (json.dumps(manifest, indent=1, sort_keys=True) + "\n").encode())
    return manifest, failures


def reexec_with_reference_blas(argv: list[str]) -> None:
    """Replace this process by ``python -m cosim *argv`` with :data:`REFERENCE_BLAS` set, unless it is set: OpenBLAS
    chooses its kernel when it loads, so only a new process can change it.  Called by the command line only (an
    in-process ``cosim.cli.main([...])`` builds with the kernel it has)."""
    if any(os.environ.get(k) != v for k, v in REFERENCE_BLAS.items()):
        os.execve(sys.executable, [sys.executable, "-m", "cosim", *argv], {**os.environ, **REFERENCE_BLAS})


def run(args: argparse.Namespace) -> int:
    if not args.studies.is_dir():
        print(f"error: --studies {args.studies}: no such folder (the studies whose loops are built)", file=sys.stderr)
        return 2
    try:
        manifest, failures = build_all(args.out, args.studies, force=getattr(args, "force", False))
    except OutputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = f"; {len(failures)} failed: {', '.join(failures)}" if failures else ""
    print(f"{len(manifest)} FMUs in {args.out}/{summary}")
    return 1 if failures else 0
