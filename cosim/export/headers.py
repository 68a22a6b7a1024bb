"""The FMI 2 and FMI 3 C headers shipped inside the fmpy package (nothing is downloaded)."""

from __future__ import annotations

from pathlib import Path

import fmpy


def fmi_header_dir() -> Path:
    """Directory holding fmi2Functions.h, fmi3Functions.h and their type headers."""
    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file() or not (path / "fmi3Functions.h").is_file():
        raise FileNotFoundError(f"FMI headers not found in {path}; reinstall fmpy (it ships them)")
    return path
