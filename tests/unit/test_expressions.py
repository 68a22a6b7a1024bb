"""The shared expression language (cosim.expressions) behind study signal expressions and
field formulas: one vocabulary, argument counts checked and arithmetic built at parse time."""

import math
import re

import casadi as ca
import numpy as np
import pandas as pd
import pytest

from cosim import expressions as E
from cosim.fields.formula import parse_expression
from cosim.study.expressions import Expression, ExpressionError

X = np.array([0.3, -1.2, 2.5])
Y = np.array([0.7, 0.4, -0.9])
# every function of the vocabulary, as a study expression and as the same numpy formula
CASES = {
    "sin(a)": np.sin(X), "cos(a)": np.cos(X), "tan(a)": np.tan(X), "atan(a)": np.arctan(X),
    "atan2(a, b)": np.arctan2(X, Y), "tanh(a)": np.tanh(X), "sqrt(abs(a))": np.sqrt(np.abs(X)),
    "exp(a)": np.exp(X), "log(fabs(a))": np.log(np.abs(X)), "sign(a)": np.sign(X),
    "hypot(a, b)": np.hypot(X, Y), "min(a, b)": np.minimum(X, Y), "max(a, b)": np.maximum(X, Y),
    "fmin(a, b)": np.minimum(X, Y), "fmax(a, b)": np.maximum(X, Y), "a ** 2 / b - pi": X ** 2 / Y - np.pi,
}


def test_the_cases_cover_the_whole_vocabulary():
    used = {name for text in CASES for name in E.FUNCTIONS if f"{name}(" in text}
    assert used == set(E.FUNCTIONS)


@pytest.mark.parametrize("text", list(CASES))
def test_one_vocabulary_in_study_expressions_and_field_formulas(text):
    frame = pd.DataFrame({"robot.a": X, "robot.b": Y})
    study = Expression.parse(re.sub(r"\b([ab])\b", r"robot.\1", text))
    np.testing.assert_allclose(study.evaluate(frame), CASES[text], rtol=1e-13)
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [ca.SX(parse_expression(text, {"a": x, "b": y}))])
    np.testing.assert_allclose(np.asarray(f.map(3)(X[None], Y[None])).ravel(), CASES[text], rtol=1e-13)


@pytest.mark.parametrize("text,pattern", [
    ("atan2(robot.y)", r"atan2\(\) takes 2 arguments, got 1: 'atan2\(robot.y\)'"),
    ("sin(robot.x, robot.y)", r"sin\(\) takes 1 argument, got 2"),
    ("1 + min(robot.x)", r"min\(\) takes 2 arguments, got 1: 'min\(robot.x\)' in '1 \+ min\(robot.x\)'"),
    ("hypot(robot.x, robot.y, robot.z)", r"hypot\(\) takes 2 arguments, got 3"),
    ("sin(*robot.x)", "plain positional arguments"),
    ("robot.x / 0", "ZeroDivisionError"),
    ("10**10**10 * robot.x", "OverflowError"),
    ("robot.x + log(0)", r"'log\(0\)' in 'robot.x \+ log\(0\)' is -inf, not a finite number"),
    ("(-1) ** 0.5", "math domain error"),
])
def test_study_expression_errors_are_found_at_parse_time(text, pattern):
    with pytest.raises(ExpressionError, match=pattern):
        Expression.parse(text)


@pytest.mark.parametrize("text,pattern", [
    ("sin(x, y)", r"V: sin\(\) takes 1 argument, got 2: 'sin\(x, y\)'"),
    ("1/0", "V: cannot evaluate '1/0': ZeroDivisionError"),
    ("10**10**10", "V: cannot evaluate '10\\*\\*10\\*\\*10': OverflowError"),
    ("x / (k - 1)", "ZeroDivisionError"),  # a parameter value makes it divide by zero
    ("robot.x", "Attribute is not allowed"),
    ("q", "unknown name 'q'.*allowed: k, pi, x, y"),
])
def test_formula_errors_are_expression_errors_naming_the_key(text, pattern):
    with pytest.raises(ExpressionError, match=pattern):
        parse_expression(text, {"x": ca.SX.sym("x"), "y": ca.SX.sym("y"), "k": 1.0}, "f.yaml: V")


def test_study_names_and_constants_are_unchanged():
    e = Expression.parse(" hypot(robot.x - 1, ctrl.u) * pi + robot.x ")
    assert e.names == ("robot.x", "ctrl.u") and e.text == "hypot(robot.x - 1, ctrl.u) * pi + robot.x"
    with pytest.raises(ExpressionError, match="variables are written 'block.variable'"):
        Expression.parse("x + 1")
    assert parse_expression("pi", {}) == pytest.approx(math.pi)
    assert float(parse_expression("pi", {"pi": 3.0})) == 3.0  # a declared parameter shadows the constant
