"""Safe arithmetic expressions from scenario files, such as ``0.75*x3*x4*sin(100*t)``.

The text is parsed with :mod:`ast` and accepted only if every node is on a short
whitelist: numbers, the allowed variable names, ``+ - * / ** %``, unary signs,
comparisons, and calls of whitelisted math functions by name. Attribute access,
subscripts, keywords, strings, lambdas and every other construct are rejected,
so an expression can compute numbers and nothing else. The accepted tree is then
turned into a tree of small Python closures over numpy functions (no ``eval``,
no ``compile``), which evaluate element-wise: a variable may be a float or an
array of batch values. The validated tree is kept (``Expression.tree``): the compiled
closed loop's kernels are generated from it (:mod:`.expression_kernels`).
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Iterable, Mapping

import numpy as np


class ExpressionError(ValueError):
    """An expression is malformed or uses something not on the whitelist."""


FUNCTIONS: dict[str, tuple[Callable, int | tuple[int, ...]]] = {
    # name: (function, number of arguments)
    "sin": (np.sin, 1), "cos": (np.cos, 1), "tan": (np.tan, 1),
    "asin": (np.arcsin, 1), "acos": (np.arccos, 1), "atan": (np.arctan, 1), "atan2": (np.arctan2, 2),
    "sinh": (np.sinh, 1), "cosh": (np.cosh, 1), "tanh": (np.tanh, 1),
    "exp": (np.exp, 1), "log": (np.log, 1), "log10": (np.log10, 1), "sqrt": (np.sqrt, 1),
    "abs": (np.abs, 1), "sign": (np.sign, 1), "floor": (np.floor, 1), "ceil": (np.ceil, 1),
    "min": (np.minimum, 2), "max": (np.maximum, 2), "clip": (np.clip, 3),
    "sat": (lambda z: np.clip(z, -1.0, 1.0), 1),
    "step": (lambda z: np.heaviside(z, 1.0), 1),
}
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}

_BINARY = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: np.divide, ast.Pow: np.power, ast.Mod: np.mod,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_COMPARE = {ast.Lt: np.less, ast.LtE: np.less_equal, ast.Gt: np.greater, ast.GtE: np.greater_equal}
_MAX_LENGTH = 2000
#: Deepest accepted nesting of the parsed tree: far beyond any formula of a paper, and
#: well inside Python's recursion limit, which a 2000-character text can otherwise exceed
#: (``"-" * 995 + "x1"`` is 996 levels deep).
MAX_DEPTH = 100


def _depth(tree: ast.AST) -> int:
    """The nesting depth of ``tree``, walked without recursion (so a deep tree cannot overflow the stack)."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return deepest


class Expression:
    """A compiled, whitelisted expression; call it with a mapping of variable values."""

    def __init__(self, text: str, variables: Iterable[str] = ()):
        if not isinstance(text, str):
            raise ExpressionError(f"expected an expression string, got {type(text).__name__}")
        if len(text) > _MAX_LENGTH:
            raise ExpressionError(f"expression longer than {_MAX_LENGTH} characters")
        self.text = text
        self.allowed = variables if isinstance(variables, frozenset) else frozenset(variables)
        self.names: set[str] = set()
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as err:
            raise ExpressionError(f"cannot parse {_shown(text)}: {err.msg}") from None
        except (RecursionError, MemoryError, ValueError):  # the parser's own limits (nesting, huge literals)
            raise ExpressionError(f"cannot parse {_shown(text)}: too deeply nested or too large") from None
        if _depth(tree) > MAX_DEPTH:
            raise ExpressionError(f"expression nested deeper than {MAX_DEPTH} levels")
        self._evaluate = self._build(tree.body)
        #: The validated tree (only whitelisted nodes): what compiled forms are generated from.
        self.tree = tree.body
        self.is_constant = not self.names

    def __call__(self, values: Mapping[str, object] | None = None):
        return self._evaluate(values or {})

    def __repr__(self) -> str:
        return f"Expression({self.text!r})"

    def _build(self, node: ast.AST) -> Callable[[Mapping], object]:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise ExpressionError(f"only numbers are allowed as literals, found {_shown(repr(node.value), quote=False)}")
            try:
                value = float(node.value)
            except OverflowError:  # an integer of 309 digits or more
                value = math.inf
            if not math.isfinite(value):  # that, or 1e999
                written = ast.get_source_segment(self.text.strip(), node) or ""
                raise ExpressionError(f"number too large: {_shown(written)}")
            return lambda env: value
        if isinstance(node, ast.Name):
            name = node.id
            if name in CONSTANTS:
                value = CONSTANTS[name]
                return lambda env: value
            if name not in self.allowed:
                allowed = ", ".join(sorted(self.allowed | set(CONSTANTS))) or "none"
                raise ExpressionError(f"unknown name {name!r} (allowed: {allowed})")
            self.names.add(name)
            return lambda env: env[name]
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            op, left, right = _BINARY[type(node.op)], self._build(node.left), self._build(node.right)
            return lambda env: op(left(env), right(env))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            op, operand = _UNARY[type(node.op)], self._build(node.operand)
            return lambda env: op(operand(env))
        if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _COMPARE:
            op, left, right = _COMPARE[type(node.ops[0])], self._build(node.left), self._build(node.comparators[0])
            return lambda env: op(left(env), right(env)) * 1.0
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                what = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                raise ExpressionError(f"unknown function {_shown(what)} (allowed: {', '.join(sorted(FUNCTIONS))})")
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise ExpressionError(f"{node.func.id}() takes positional arguments only")
            function, arity = FUNCTIONS[node.func.id]
            if len(node.args) != arity:
                raise ExpressionError(f"{node.func.id}() takes {arity} argument(s), got {len(node.args)}")
            args = [self._build(a) for a in node.args]
            if arity == 1:
                (a,) = args
                return lambda env: function(a(env))
            return lambda env: function(*(a(env) for a in args))
        raise ExpressionError(f"not allowed in an expression: {_shown(ast.unparse(node))}")


def _shown(text: str, limit: int = 60, quote: bool = True) -> str:
    """``text`` for a message (quoted unless ``quote`` is false), cut to ``limit`` characters: one short line."""
    shown = repr(text[:limit]) if quote else text[:limit]
    return shown if len(text) <= limit else shown + f"... ({len(text)} characters)"


def evaluate_constant(text: str) -> float:
    """The value of a constant expression such as ``-pi/6`` or ``5.5*pi/180``."""
    with np.errstate(all="ignore"):
        value = Expression(text)()
    if not math.isfinite(value):
        raise ExpressionError(f"{_shown(text)} is not a finite number")
    return float(value)
