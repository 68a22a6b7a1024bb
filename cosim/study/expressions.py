"""Signal expressions in a study: CasADi expressions in named result columns, nothing else.

    e = Expression.parse("hypot(robot.x - 1, robot.y)")
    e.names                      # ('robot.x', 'robot.y')
    e.evaluate(frame)            # numpy array, one value per row

The text is parsed with :mod:`ast` and only numbers, ``block.variable`` names, the
arithmetic operators and the functions in :data:`FUNCTIONS` are accepted; it is then
built as a CasADi SX expression, so no Python code from a study ever runs.
"""

from __future__ import annotations

import ast
import difflib
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import casadi as ca
import numpy as np

FUNCTIONS: dict[str, Callable[..., Any]] = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "atan": ca.atan, "atan2": ca.atan2, "sqrt": ca.sqrt,
    "exp": ca.exp, "log": ca.log, "abs": ca.fabs, "hypot": lambda a, b: ca.sqrt(a**2 + b**2),
    "min": ca.fmin, "max": ca.fmax, "sign": ca.sign,
}
CONSTANTS = {"pi": np.pi}
_BINARY = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
           ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a**b}


class ExpressionError(ValueError):
    """An expression is not valid (the message says which part)."""


def _name(node: ast.AST) -> str | None:
    """``robot.x`` (ast.Attribute on ast.Name) or a bare name -> its dotted text."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _name(node.value)
        return f"{base}.{node.attr}" if base else None
    return None


@dataclass(frozen=True)
class Expression:
    """A parsed expression: its text and the ``block.variable`` names it uses."""

    text: str
    names: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> "Expression":
        if not isinstance(text, str) or not text.strip():
            raise ExpressionError("expected a non-empty expression string")
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ExpressionError(f"cannot parse {text!r}: {exc.msg}") from None
        names: list[str] = []
        _walk(tree.body, names, text)
        return cls(text.strip(), tuple(dict.fromkeys(names)))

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
        syms = {n: ca.SX.sym(n) for n in self.names}
        expr = _build(ast.parse(self.text, mode="eval").body, syms)
        return ca.Function("expr", [syms[n] for n in self.names], [ca.SX(expr)])

    def evaluate(self, frame: Any) -> np.ndarray:
        """Values for every row of a DataFrame that has the named columns."""
        self.check_names(frame.columns)
        n = len(frame)
        fun = self.function()
        if not self.names:
            return np.full(n, float(fun()["o0"]))
        args = [frame[c].to_numpy(dtype=float)[None, :] for c in self.names]
        return np.asarray(fun.map(n)(*args)).ravel()


def _walk(node: ast.AST, names: list[str], text: str) -> None:
    name = _name(node)
    if name is not None:
        if "." not in name and name not in CONSTANTS:
            raise ExpressionError(f"{name!r} in {text!r}: variables are written 'block.variable'; "
                                  f"constants: {', '.join(CONSTANTS)}")
        if "." in name:
            names.append(name)
        return
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        _walk(node.left, names, text)
        _walk(node.right, names, text)
        return
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        _walk(node.operand, names, text)
        return
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        if node.func.id not in FUNCTIONS:
            close = difflib.get_close_matches(node.func.id, list(FUNCTIONS), n=3)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else f"; known: {', '.join(FUNCTIONS)}"
            raise ExpressionError(f"unknown function {node.func.id!r} in {text!r}{hint}")
        for arg in node.args:
            _walk(arg, names, text)
        return
    raise ExpressionError(f"{ast.unparse(node)!r} in {text!r} is not allowed (numbers, block.variable names, "
                          "+ - * / **, and the functions " + ", ".join(FUNCTIONS) + " only)")


def _build(node: ast.AST, syms: dict[str, ca.SX]) -> Any:
    name = _name(node)
    if name is not None:
        return syms[name] if "." in name else CONSTANTS[name]
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_build(node.left, syms), _build(node.right, syms))
    if isinstance(node, ast.UnaryOp):
        value = _build(node.operand, syms)
        return -value if isinstance(node.op, ast.USub) else value
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    return FUNCTIONS[node.func.id](*[_build(a, syms) for a in node.args])
