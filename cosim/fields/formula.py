"""Safe parsing of YAML field formulas into CasADi expressions (no Python eval).

The language is the shared one of :mod:`cosim.expressions` (also used by study signal
expressions): numbers, the names given (x, y and the declared parameters), ``pi``,
``+ - * / **``, unary minus and the functions of :data:`cosim.expressions.FUNCTIONS`
with their argument counts.  Anything else, and any arithmetic error of the formula,
is an :class:`~cosim.expressions.ExpressionError` (a ``ValueError``) quoting the formula.
"""

from __future__ import annotations

from cosim.expressions import FUNCTIONS, ExpressionError, parse_formula

__all__ = ["FUNCTIONS", "ExpressionError", "parse_expression"]


def parse_expression(text: str, names: dict[str, object], where: str = "formula"):
    """The CasADi expression of ``text`` over ``names`` (name -> SX/MX/float)."""
    return parse_formula(text, names, where)
