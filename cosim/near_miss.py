"""Near-miss suggestions for unknown names, shared by every error message that names one."""

from __future__ import annotations

import difflib
from typing import Iterable

_LISTED = 10  # names listed when nothing is close


def suggest(name: str, known: Iterable[str]) -> str:
    """'; did you mean ...?' for near misses of ``name`` in ``known`` (case-insensitive),
    otherwise '; known: ...' (the first few names)."""
    known = list(known)
    lower = {k.lower(): k for k in known}  # 'R' suggests 'r'
    close = [lower[c] for c in difflib.get_close_matches(name.lower(), list(lower), n=3, cutoff=0.5)]
    if close:
        return f"; did you mean {', '.join(map(repr, close))}?"
    listed = ", ".join(known[:_LISTED]) + (", ..." if len(known) > _LISTED else "")
    return f"; known: {listed or 'none'}"
