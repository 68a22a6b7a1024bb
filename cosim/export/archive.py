"""Write an FMU (or SSP) archive deterministically and atomically.

Entries are written in sorted order with a fixed timestamp and permissions, so
the same content gives the same archive bytes; the archive is written to a
temporary file next to the target and renamed, so an interrupted export never
leaves a half-written file behind.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Mapping

_EPOCH = (1980, 1, 1, 0, 0, 0)  # earliest date a zip entry can carry


def write_archive(path: str | os.PathLike, entries: Mapping[str, bytes]) -> Path:
    """Write ``entries`` (archive path -> bytes) as a zip at ``path``; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as raw, zipfile.ZipFile(raw, "w", zipfile.ZIP_DEFLATED) as zf:
            for name in sorted(entries):
                info = zipfile.ZipInfo(name, date_time=_EPOCH)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                zf.writestr(info, entries[name])
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes the file private; give it normal permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def content_token(entries: Mapping[str, bytes]) -> str:
    """A stable 32-hex-digit token (md5 of the sorted entries) for GUIDs and instantiation tokens."""
    digest = hashlib.md5()
    for name in sorted(entries):
        digest.update(name.encode() + b"\0" + hashlib.sha256(entries[name]).digest())
    return digest.hexdigest()


def guid(token: str) -> str:
    """Format a 32-hex-digit token as an FMI 2 GUID ``{8-4-4-4-12}``."""
    return "{%s-%s-%s-%s-%s}" % (token[:8], token[8:12], token[12:16], token[16:20], token[20:32])
