"""Errors of composition and simulation; each message names the block and variable."""

from __future__ import annotations

from cosim.blocks.base import RollbackError
from cosim.near_miss import suggest

__all__ = ["CompositionError", "AlgebraicLoopError", "RollbackError", "suggest"]


class CompositionError(ValueError):
    """A System's blocks or connections are inconsistent."""


class AlgebraicLoopError(RuntimeError):
    """An algebraic loop did not converge (names the blocks, the time and the residual)."""
