"""Each FMU is built once per test session, into a temporary folder (never trusted from fmus/)."""

from __future__ import annotations

from pathlib import Path

import pytest

import cosim.models
from cosim.export.fmi2_cs import export_fmi2_cs
from cosim.export.fmi3_me import export_fmi3_me

EXPORTERS = {"fmi3_me": export_fmi3_me, "fmi2_cs": export_fmi2_cs}


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """``built(model_name, flavour) -> Path`` of the FMU, built on first use."""
    root = tmp_path_factory.mktemp("fmus")
    cache: dict[tuple[str, str], Path] = {}

    def get(name: str, flavour: str) -> Path:
        if (name, flavour) not in cache:
            cache[name, flavour] = EXPORTERS[flavour](cosim.models.get(name), root / flavour / f"{name}.fmu")
        return cache[name, flavour]

    return get
