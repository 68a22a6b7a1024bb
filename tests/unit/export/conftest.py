"""The FMUs are built once per test session by ``build_all`` (what ``cosim build-fmus`` runs) into a
temporary folder: tests rebuild them and never trust the files in fmus/."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosim.export.build_command import build_all


@pytest.fixture(scope="session")
def build(tmp_path_factory):
    """(out folder, manifest, failures, log lines) of one ``build_all`` with a stale file planted."""
    out = tmp_path_factory.mktemp("fmus")
    (out / "fmi2_cs").mkdir()
    (out / "fmi2_cs" / "stale.fmu").write_bytes(b"old")
    lines: list[str] = []
    manifest, failures = build_all(out, tmp_path_factory.mktemp("no_studies"), lines.append)
    return out, manifest, failures, lines


@pytest.fixture(scope="session")
def built(build):
    """``built(model_name, flavour) -> Path`` of that FMU in the session's build."""
    out = build[0]

    def get(name: str, flavour: str) -> Path:
        path = out / flavour / f"{name}.fmu"
        if not path.is_file():
            raise FileNotFoundError(f"{path} was not built; see the build log: {build[3]}")
        return path

    return get
