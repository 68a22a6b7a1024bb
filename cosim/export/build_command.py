"""``cosim build-fmus [--out fmus] [--studies studies]``: rebuild every FMU, deterministically.

Builds every registered model and the analytic centerline field (paper 7.2) as
``<out>/fmi3_me/<name>.fmu`` and ``<out>/fmi2_cs/<name>.fmu``, and each study's
closed loop under ``<studies>`` the same way; a loop with noise is built as FMI 2
CS only (its samples are a table held per step), one with delays or time tables
cannot be one FMU: those are listed as skipped, with the reason. Stale
.fmu files are removed and ``<out>/manifest.json`` records the SHA-256 of each
FMU's modelDescription.xml and sources, so a rebuild that changes an FMU shows
in ``git diff``. The .fmu files themselves are build products (not committed).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import zipfile
from pathlib import Path
from typing import Callable, Iterator

from cosim.errors import CompositionError
from cosim.export.description import Experiment, ExportError
from cosim.export.field import field_model
from cosim.export.fmi2_cs import export_fmi2_cs
from cosim.export.fmi3_me import export_fmi3_me
from cosim.export.targets import Target, is_study, resolve
from cosim.model import Model

FLAVOURS = {"fmi3_me": export_fmi3_me, "fmi2_cs": export_fmi2_cs}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("fmus"), help="output folder (default fmus/)")
    parser.add_argument("--studies", type=Path, default=Path("studies"),
                        help="folder searched for study files (default studies/)")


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
            yield str(path), lambda path=path: resolve(str(path))


def digest(fmu: Path) -> dict[str, str]:
    """SHA-256 of modelDescription.xml and of the sources (not the binary) of an FMU."""
    with zipfile.ZipFile(fmu) as zf:
        sources = hashlib.sha256()
        for name in sorted(n for n in zf.namelist() if n.startswith("sources/")):
            sources.update(name.encode() + b"\0" + zf.read(name))
        return {"modelDescription.xml": hashlib.sha256(zf.read("modelDescription.xml")).hexdigest(),
                "sources": sources.hexdigest()}


def build_all(out: Path, studies: Path, log: Callable[[str], None] = print) -> tuple[dict[str, dict], list[str]]:
    """Build everything into ``out``; returns (manifest, failures)."""
    manifest: dict[str, dict] = {}
    failures: list[str] = []
    for label, make in targets(studies):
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
                log(f"skipped {label} ({flavour}): its noise is a per-step sample table, only FMI 2 CS holds it")
                continue
            extra = target.fmi2_options() if flavour == "fmi2_cs" else {}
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
            if stale.relative_to(out).as_posix() not in manifest:
                stale.unlink()
                log(f"removed stale {stale}")
    text = json.dumps(manifest, indent=1, sort_keys=True) + "\n"
    tmp = out / ".manifest.json.part"
    tmp.write_text(text)
    os.replace(tmp, out / "manifest.json")
    return manifest, failures


def run(args: argparse.Namespace) -> int:
    manifest, failures = build_all(args.out, args.studies)
    summary = f"; {len(failures)} failed: {', '.join(failures)}" if failures else ""
    print(f"{len(manifest)} FMUs in {args.out}/{summary}")
    return 1 if failures else 0
