"""Scenario expressions as numba code: the same whitelisted tree, turned into source text by us.

An :class:`~fuzzy_sm.sim.expressions.Expression` keeps the tree it validated. The
generator here walks that tree and writes one Python expression in numba's subset
for it (:func:`expression_code`); the kernels that need expressions (the
disturbances' signals, the references: :mod:`fuzzy_sm.sim.generated`) paste such
texts into a module of their own, which is written to a cache folder and imported so
that numba can cache its machine code on disk (docs/compiled_expressions.md).

Why the generated code executes nothing a scenario wrote: the scenario's text is
never copied into it. Only the validated tree is read, and every node it can hold
(the whitelist of :mod:`~fuzzy_sm.sim.expressions`: numbers, names, ``+ - * / ** %``,
unary signs, single comparisons, calls of listed functions) is written by a fixed
rule of this module: a number as ``repr`` of a finite float (digits, a point, an
exponent), a name as the argument it stands for (``t``, ``x[i]``; a name the caller
did not map is refused), an operator from a fixed table, a function as one of the
fixed helper names below. Anything else in the tree (which validation already
rejects) raises here too.

Semantics are numpy's, as the numpy closures compute them for one float:
``np.mod`` for ``%`` (sign of the divisor, NaN for a zero divisor), ``np.power``
for ``**`` (with numpy's shortcuts for a scalar exponent of 2, 0.5 and -1: ``x*x``,
``sqrt``, ``1/x``), ``np.sign`` (0 at ±0, NaN stays NaN), ``np.minimum/np.maximum`` and
``np.clip`` propagating NaN, ``sat = clip(z, -1, 1)``, ``step = heaviside(z, 1)``,
comparisons giving 1.0 or 0.0 (0.0 with a NaN). Division by zero gives ±inf or NaN,
as numpy's does (``error_model="numpy"``). The transcendental functions are the C
library's (``sin``, ``exp``, ``pow`` ...): numpy's own SIMD versions of some of them
may differ from those by an ulp (≈ 1e-16 relative); everything else is bit for bit.
"""

from __future__ import annotations

import ast
import math

import numpy as np

from ..fuzzy.kernels import njit
from .expressions import CONSTANTS, Expression, ExpressionError


@njit
def mod(a, b):
    """``np.mod(a, b)`` for floats: C's ``fmod`` moved to the divisor's sign (numpy's ``npy_remainder``)."""
    remainder = np.fmod(a, b)
    if b == 0.0:
        return remainder
    if remainder != 0.0:  # NaN included: it stays NaN below
        if (b < 0.0) != (remainder < 0.0):
            remainder += b
    else:
        remainder = math.copysign(0.0, b)
    return remainder


@njit
def power(a, b):
    """``np.power(a, b)`` for a scalar exponent: numpy's exact shortcuts for 2, 0.5 and -1, else C's ``pow``."""
    if b == 2.0:
        return a * a
    if b == 0.5:
        return math.sqrt(a) if a >= 0.0 or a != a else math.nan  # sqrt(-0.0) is -0.0, as numpy's
    if b == -1.0:
        return 1.0 / a
    return a**b


@njit
def sign(z):
    """``np.sign(z)``: -1, 0 or 1, NaN for NaN (0.0 for -0.0)."""
    if z > 0.0:
        return 1.0
    if z < 0.0:
        return -1.0
    if z == 0.0:
        return 0.0
    return z


@njit
def minimum(a, b):
    """``np.minimum(a, b)``: NaN if either is NaN, else the smaller (``b`` on a tie: ``min(0, -0) = -0``)."""
    return a if (a < b or math.isnan(a)) else b


@njit
def maximum(a, b):
    """``np.maximum(a, b)``: NaN if either is NaN, else the larger (``b`` on a tie)."""
    return a if (a > b or math.isnan(a)) else b


@njit
def clip(z, low, high):
    """``np.clip(z, low, high)``: ``min(max(z, low), high)``, NaN from any argument, ``z`` kept on a tie,
    ``high`` for a crossed range."""
    above = z if (math.isnan(z) or z >= low) else low
    return above if (math.isnan(above) or above <= high) else high


@njit
def sat(z):
    """``clip(z, -1, 1)``: the saturation of sliding-mode laws."""
    return clip(z, -1.0, 1.0)


@njit
def step(z):
    """``np.heaviside(z, 1)``: 0 below zero, 1 from zero on, NaN for NaN."""
    if z < 0.0:
        return 0.0
    if z >= 0.0:
        return 1.0
    return z


#: Function name of the whitelist -> the numba function that computes it, as written in generated code.
FUNCTIONS = {
    "sin": "np.sin", "cos": "np.cos", "tan": "np.tan", "asin": "np.arcsin", "acos": "np.arccos",
    "atan": "np.arctan", "atan2": "np.arctan2", "sinh": "np.sinh", "cosh": "np.cosh", "tanh": "np.tanh",
    "exp": "np.exp", "log": "np.log", "log10": "np.log10", "sqrt": "np.sqrt", "abs": "np.abs",
    "floor": "np.floor", "ceil": "np.ceil",
    "sign": "_e.sign", "min": "_e.minimum", "max": "_e.maximum", "clip": "_e.clip", "sat": "_e.sat",
    "step": "_e.step",
}
#: The imports a module using :func:`expression_code` needs (``np`` and this module as ``_e``).
IMPORTS = "import numpy as np\nimport fuzzy_sm.sim.expression_kernels as _e\n"

_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_UNARY = {ast.USub: "-", ast.UAdd: "+"}
_COMPARE = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}


def expression_code(expression: Expression, names: dict[str, str]) -> str:
    """The numba source of ``expression``, with each variable written as ``names[variable]``.

    ``names`` maps the variables the expression may use to argument texts of the
    generated function (``{"t": "t", "x1": "x[0]"}``); a variable missing from it is an
    :class:`~fuzzy_sm.sim.expressions.ExpressionError`. The text is a float expression.
    """
    missing = sorted(expression.names - set(names))
    if missing:
        raise ExpressionError(f"{expression.text!r} uses {', '.join(missing)}, "
                              "which the compiled form does not provide")
    return _code(expression.tree, names)


def _number(value: float) -> str:
    text = repr(float(value))
    if not math.isfinite(float(value)):  # validation refuses these; never written as a name (inf, nan)
        raise ExpressionError(f"cannot write the number {text} into compiled code")
    return f"({text})"


def _code(node: ast.AST, names: dict[str, str]) -> str:
    """One node of a validated tree as numba source (recursive: the tree is at most MAX_DEPTH deep)."""
    if isinstance(node, ast.Constant):
        return _number(node.value)
    if isinstance(node, ast.Name):
        if node.id in CONSTANTS:
            return _number(CONSTANTS[node.id])
        return f"({names[node.id]})"
    if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
        return f"({_code(node.left, names)} {_OPERATORS[type(node.op)]} {_code(node.right, names)})"
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
        return f"_e.power({_code(node.left, names)}, {_code(node.right, names)})"
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mod):
        return f"_e.mod({_code(node.left, names)}, {_code(node.right, names)})"
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return f"({_UNARY[type(node.op)]}{_code(node.operand, names)})"
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _COMPARE:
        left, right = _code(node.left, names), _code(node.comparators[0], names)
        return f"(1.0 if {left} {_COMPARE[type(node.ops[0])]} {right} else 0.0)"
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS:
        return f"{FUNCTIONS[node.func.id]}({', '.join(_code(a, names) for a in node.args)})"
    raise ExpressionError(f"not allowed in compiled code: {type(node).__name__}")  # validation refuses it first


def state_names_map(state_names, array: str = "x") -> dict[str, str]:
    """``{"t": "t", state_i: "x[i]"}``: the variables of a signal's expression as a kernel's arguments."""
    return {"t": "t", **{name: f"{array}[{i}]" for i, name in enumerate(state_names)}}




def compile_expression(expression: Expression, state_names=()):
    """``f(t, x (n_states,)) -> float``: ``expression`` as a numba function (variables ``t`` and the state names)."""
    from .generated import KernelSource

    source = KernelSource("expression", ("t", "x"), IMPORTS)
    source.line(f"return {expression_code(expression, state_names_map(state_names))}")
    return source.function()


def compile_expressions(expressions, state_names=()):
    """``f(t, x (n_states,), out (n,) OUT)``: ``out[i]`` = expression ``i``, all in one numba function."""
    from .generated import KernelSource

    source = KernelSource("expressions", ("t", "x", "out"), IMPORTS)
    names = state_names_map(state_names)
    for i, expression in enumerate(expressions):
        source.line(f"out[{i}] = {expression_code(expression, names)}")
    return source.function()


__all__ = ["FUNCTIONS", "IMPORTS", "clip", "compile_expression", "compile_expressions",
           "expression_code", "maximum", "minimum", "mod",
           "power", "sat", "sign", "state_names_map", "step"]
