"""Errors of composition and simulation; each message names the block and variable."""

from __future__ import annotations

import difflib
from typing import Iterable

from cosim.blocks.base import RollbackError

__all__ = ["CompositionError", "AlgebraicLoopError", "DivergenceError", "RollbackError", "suggest"]


class CompositionError(ValueError):
    """A System's blocks or connections are inconsistent."""


class AlgebraicLoopError(RuntimeError):
    """An algebraic loop did not converge (names the blocks, the time and the residual)."""


class DivergenceError(RuntimeError):
    """A run produced NaN/inf or left a declared bound (carries block, variable, time)."""

    def __init__(self, message: str, block: str, variable: str, time: float) -> None:
        super().__init__(message)
        self.block, self.variable, self.time = block, variable, time


def suggest(name: str, known: Iterable[str]) -> str:
    """'; did you mean ...?' for near misses of ``name`` in ``known`` (or the known list)."""
    known = list(known)
    lower = {k.lower(): k for k in known}  # case-insensitive: 'R' suggests 'r'
    close = [lower[c] for c in difflib.get_close_matches(name.lower(), list(lower), n=3)]
    if close:
        return f"; did you mean {', '.join(map(repr, close))}?"
    return f"; known: {', '.join(known) if known else 'none'}"
