"""Signal expressions in a study: CasADi expressions in named result columns, nothing else.

    e = Expression.parse("hypot(robot.x - 1, robot.y)")
    e.names                      # ('robot.x', 'robot.y')
    e.evaluate(frame)            # numpy array, one value per row

The language (numbers, ``block.variable`` names, ``pi``, the arithmetic operators and the
functions in :data:`FUNCTIONS` with their argument counts) is the shared one of
:mod:`cosim.expressions`, also used by field formulas.  The text is parsed with
:mod:`ast` and built as a CasADi SX expression at parse time, so no Python code from a
study ever runs and a bad expression (wrong argument count, ``1/0``) fails at load time.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Iterable

import casadi as ca
import numpy as np

from cosim.expressions import CONSTANTS, FUNCTIONS, ExpressionError, build, parse_tree

__all__ = ["CONSTANTS", "FUNCTIONS", "Expression", "ExpressionError"]


@dataclass(frozen=True)
class Expression:
    """A parsed expression: its text and the ``block.variable`` names it uses."""

    text: str
    names: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> "Expression":
        """Check ``text`` (names, functions, argument counts, and that it builds); raise :class:`ExpressionError`."""
        _, names = parse_tree(text, dotted=True)
        return cls(text.strip(), names)

    def check_names(self, known: Iterable[str]) -> None:
        """Raise :class:`ExpressionError` naming the first unknown variable, with near misses."""
        known = list(known)
        for n in self.names:
            if n not in known:
                close = difflib.get_close_matches(n, known, n=3)
                hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
                raise ExpressionError(f"unknown variable {n!r} in {self.text!r}{hint}")

    def function(self) -> ca.Function:
        """The expression as a ``casadi.Function`` of its variables (scalars, in ``names`` order)."""
        tree, _ = parse_tree(self.text, dotted=True)
        syms = {n: ca.SX.sym(n) for n in self.names}
        expr = build(tree, syms, text=self.text, dotted=True)
        return ca.Function("expr", [syms[n] for n in self.names], [ca.SX(expr)])

    def evaluate(self, frame: Any) -> np.ndarray:
        """Values for every row of a DataFrame that has the named columns."""
        self.check_names(frame.columns)
        n = len(frame)
        if n == 0:
            return np.zeros(0)
        if not self.names:
            return np.full(n, float(self.function()()["o0"]))
        args = [frame[c].to_numpy(dtype=float)[None, :] for c in self.names]
        return np.asarray(_mapped(self, n)(*args)).ravel()


@lru_cache(maxsize=256)
def _mapped(expression: Expression, n: int) -> ca.Function:
    """The expression's function mapped over n rows (kept: sweeps evaluate it on many runs)."""
    return expression.function().map(n)
