"""Safe parsing of YAML formulas into CasADi expressions (no Python eval).

Only numbers, the names given (x, y and the declared parameters), + - * / **,
unary minus and a fixed set of functions are accepted; anything else is an error
that quotes the formula.
"""

from __future__ import annotations

import ast

import casadi as ca

FUNCTIONS = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "exp": ca.exp, "log": ca.log, "sqrt": ca.sqrt,
    "tanh": ca.tanh, "atan": ca.atan, "atan2": ca.atan2, "fabs": ca.fabs, "abs": ca.fabs,
    "hypot": lambda a, b: ca.sqrt(a * a + b * b), "fmin": ca.fmin, "fmax": ca.fmax,
}
_BINARY = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
           ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a ** b}


def parse_expression(text: str, names: dict[str, object], where: str = "formula"):
    """The CasADi expression of ``text`` over ``names`` (name -> SX/MX/float)."""
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"{where}: cannot parse {text!r}: {exc.msg}") from None

    def build(node):
        if isinstance(node, ast.Expression):
            return build(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id in names:
                return names[node.id]
            raise ValueError(f"{where}: unknown name {node.id!r} in {text!r}; allowed: {', '.join(sorted(names))}")
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](build(node.left), build(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            value = build(node.operand)
            return -value if isinstance(node.op, ast.USub) else value
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            if node.func.id not in FUNCTIONS:
                raise ValueError(f"{where}: unknown function {node.func.id!r} in {text!r}; allowed: {', '.join(sorted(FUNCTIONS))}")
            return FUNCTIONS[node.func.id](*[build(a) for a in node.args])
        raise ValueError(f"{where}: {type(node).__name__} is not allowed in {text!r}")

    return build(tree)
