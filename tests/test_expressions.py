"""The safe expression evaluator: numbers in, numbers out, nothing else."""

import math

import numpy as np
import pytest

from fuzzy_sm.sim.expressions import Expression, ExpressionError, evaluate_constant

VARS = ("t", "x1", "x2", "x3", "x4")


def test_paper_disturbances_evaluate():
    d1 = Expression("0.75*x1**2*sin(sin(t)*x1*x3)", VARS)
    d2 = Expression("0.75*x3*x4*sin(100*t)", VARS)
    env = {"t": 0.3, "x1": 0.2, "x2": 0.0, "x3": -0.5, "x4": 1.5}
    assert d1(env) == pytest.approx(0.75 * 0.04 * math.sin(math.sin(0.3) * 0.2 * -0.5), rel=1e-15)
    assert d2(env) == pytest.approx(0.75 * -0.5 * 1.5 * math.sin(30), rel=1e-15)
    assert d1.names == {"t", "x1", "x3"}


def test_expressions_are_vectorised():
    e = Expression("max(x1, 0) + (t > 1)*2", VARS)
    np.testing.assert_array_equal(e({"t": np.array([0.0, 2.0]), "x1": np.array([-1.0, 3.0])}), [0.0, 5.0])


@pytest.mark.parametrize("text, value", [("-pi/6", -math.pi / 6), ("5.5*pi/180", 5.5 * math.pi / 180),
                                         ("1/sqrt(2)", 1 / math.sqrt(2)), ("2**-1", 0.5), ("1e4", 1e4)])
def test_constants(text, value):
    assert evaluate_constant(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", [
    "__import__('os').system('echo pwned')",
    "().__class__.__bases__[0].__subclasses__()",
    "x1.real", "x1[0]", "lambda: 1", "[x1 for x1 in (1, 2)]", "'a' * 3", "open('/etc/passwd')",
    "eval('1')", "sin(x=1)", "sin(*x1)", "y + 1", "True + 1", "x1 if x1 else x2", "(x1 := 3)", "1 < x1 < 2",
    "sin(1, 2)", "x1 @ x2", "not x1", "x1 and x2", "", "1 +",
])
def test_anything_but_arithmetic_is_rejected(text):
    with pytest.raises(ExpressionError):
        Expression(text, VARS)


def test_errors_say_what_is_allowed():
    with pytest.raises(ExpressionError, match=r"unknown name 'y'.*allowed: e, pi, t, x1"):
        Expression("y", VARS)
    with pytest.raises(ExpressionError, match="unknown function 'system'"):
        Expression("system(1)", VARS)
    with pytest.raises(ExpressionError, match="not a finite number"):
        evaluate_constant("1/0")
