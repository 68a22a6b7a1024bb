"""The committed fmus/manifest.json is what ``cosim build-fmus`` builds on this checkout: every entry
(models, the centerline field, every study loop, in every flavour) is rebuilt and its hashes compared.

Only modelDescription.xml and sources/ enter the hashes, so the binaries are not compiled here (compiling
is 86 % of a full build's CPU time: 46 s of 54 s measured); the CasADi and fmpy versions that write those
files are pinned in pyproject.toml."""

from __future__ import annotations

import json
from importlib.metadata import version
from pathlib import Path

import cosim.export.c_fmu as c_fmu
from cosim.export.build_command import build_all

ROOT = Path(__file__).parents[3]


def test_the_committed_manifest_is_what_a_full_build_writes(tmp_path, monkeypatch):
    monkeypatch.setattr(c_fmu, "compile_shared", lambda workdir, sources, output: b"")  # not hashed
    lines: list[str] = []
    manifest, failures = build_all(tmp_path / "fmus", ROOT / "studies", lines.append)
    committed = json.loads((ROOT / "fmus" / "manifest.json").read_text())
    assert failures == []
    differ = sorted(k for k in set(manifest) | set(committed) if manifest.get(k) != committed.get(k))
    assert differ == [], (f"{len(differ)} of {len(committed)} entries differ from fmus/manifest.json: {differ}; "
                          f"rebuild with `cosim build-fmus` (casadi {version('casadi')}, fmpy {version('fmpy')})")
    assert len(manifest) == 67 and "fmi2_cs/tour.fmu" in manifest and "fmi3_me/prop5_uniform_field.fmu" in manifest
