"""Compiled expressions against the numpy closures they are generated beside (docs/compiled_expressions.md).

Every function and operator of the whitelist is evaluated on random arguments and on
the awkward ones (±0, ±inf, NaN, domain edges), one sample at a time as a single run
evaluates it (numpy scalars). Everything but the C library's transcendental functions
is bit-identical, the sign of a zero included; those (``sin``, ``exp``, ``pow``, ...)
may differ from numpy's SIMD versions by an ulp: ≤ 1e-12 relative, and the same
infinities and NaNs.
"""

from __future__ import annotations

import ast
import math

import numpy as np
import pytest

from fuzzy_sm.fuzzy import kernels
from fuzzy_sm.sim import expression_kernels as ek
from fuzzy_sm.sim.expressions import FUNCTIONS, Expression, ExpressionError

pytestmark = pytest.mark.skipif(kernels.numba is None, reason="numba is not installed")

STATE = ("x1", "x2", "x3")
VARIABLES = ("t",) + STATE
SAMPLES = 400
SPECIAL = np.array([0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 1e-300, -1e-300, 1e300, -1e300,
                    np.inf, -np.inf, np.nan, 3.0, -3.0, 710.0, -745.5, math.pi, 1e-8])
#: Functions of the C library: the only ones allowed to differ from numpy (by an ulp).
LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log", "log10", "**"}


def arguments(arity: int, rng) -> np.ndarray:
    """``(n, arity)`` arguments: random ones over several scales, and every pair of special values."""
    scales = rng.choice([1e-3, 1.0, 10.0, 1e3], size=(SAMPLES, arity))
    random = rng.uniform(-1.0, 1.0, (SAMPLES, arity)) * scales
    grid = np.array(np.meshgrid(*[SPECIAL] * min(arity, 2), indexing="ij")).reshape(min(arity, 2), -1).T
    if arity == 3:
        grid = np.column_stack([grid, rng.choice(SPECIAL, len(grid))])
    return np.vstack([random, grid])


def evaluate(texts, samples: np.ndarray):
    """``(numpy closure values, compiled values)``, each ``(n_samples, n_texts)``, of ``texts`` over the rows of
    ``samples`` (as x1, x2, x3), the compiled ones from one kernel (one compilation for every case)."""
    expressions = [Expression(text, VARIABLES) for text in texts]
    compiled = ek.compile_expressions(expressions, STATE)
    t, expected, got = 0.25, [], []
    for row in samples:
        x = np.ascontiguousarray(row)
        with np.errstate(all="ignore"):
            expected.append([float(e({"t": t, **dict(zip(STATE, x))})) for e in expressions])
        out = np.empty(len(expressions))
        compiled(t, x, out)
        got.append(out)
    return np.array(expected), np.array(got)


def assert_agree(expected, got, exact: bool, what: str):
    assert np.array_equal(np.isnan(expected), np.isnan(got)), f"{what}: NaN where the other is not"
    finite = np.isfinite(expected)
    assert np.array_equal(expected[~finite & ~np.isnan(expected)], got[~finite & ~np.isnan(expected)]), (
        f"{what}: different infinities")
    if exact:
        same = (expected == got) | (np.isnan(expected) & np.isnan(got))
        assert same.all(), f"{what}: {expected[~same][:3]} != {got[~same][:3]}"
        zeros = expected == 0
        assert np.array_equal(np.signbit(expected[zeros]), np.signbit(got[zeros])), f"{what}: the sign of a zero"
    else:
        scale = np.maximum(np.abs(expected[finite]), 1e-300)
        assert np.all(np.abs(got[finite] - expected[finite]) <= 1e-12 * scale), what


CASES = [(f"{name}({', '.join(STATE[:arity])})", name) for name, (_, arity) in FUNCTIONS.items()] + [
    ("x1 + x2", "+"), ("x1 - x2", "-"), ("x1 * x2", "*"), ("x1 / x2", "/"), ("x1 ** x2", "**"), ("x1 % x2", "%"),
    ("-x1", "neg"), ("+x1", "pos"), ("x1 < x2", "<"), ("x1 <= x2", "<="), ("x1 > x2", ">"), ("x1 >= x2", ">="),
    ("x1 ** 2", "**"), ("x1 ** 0.5", "**"), ("x1 ** -3", "**"), ("2 ** x1", "**"),
]


def arity_of(text: str) -> int:
    return sum(name in text for name in STATE)


@pytest.fixture(scope="module")
def cases():
    """Every case's numpy and compiled values over its arity's samples: text -> (expected, got)."""
    rng, found = np.random.default_rng(11), {}
    for arity in (1, 2, 3):
        texts = [text for text, _ in CASES if arity_of(text) == arity]
        drawn = arguments(arity, rng)
        samples = np.column_stack([drawn] + [drawn[:, :1]] * (3 - arity))  # x2, x3 unused below the arity
        expected, got = evaluate(texts, samples)
        found.update({text: (expected[:, i], got[:, i]) for i, text in enumerate(texts)})
    return found


@pytest.mark.parametrize("text, name", CASES, ids=[c[0] for c in CASES])
def test_every_function_and_operator_agrees_with_numpy(cases, text, name):
    expected, got = cases[text]
    assert_agree(expected, got, exact=name not in LIBM, what=text)


def test_every_whitelisted_function_is_covered():
    assert set(FUNCTIONS) == set(ek.FUNCTIONS) <= {c[1] for c in CASES}


def test_a_paper_formula_agrees_over_time_and_state():
    rng = np.random.default_rng(3)
    text = "0.75*x1**2*sin(sin(t)*x1*x3) + 0.75*x3*x2*sin(100*t) - sat(x2/0.1) * step(t - 1) + x3 % 0.3"
    expression = Expression(text, VARIABLES)
    compiled = ek.compile_expression(expression, STATE)
    for _ in range(SAMPLES):
        t, x = float(round(rng.uniform(0, 20), 3)), rng.normal(size=3)
        expected = float(expression({"t": t, **dict(zip(STATE, x))}))
        assert compiled(t, x) == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_constants_and_time_only_expressions():
    assert ek.compile_expression(Expression("-pi/6"))(0.0, np.zeros(0)) == -math.pi / 6
    assert ek.compile_expression(Expression("e ** 1", ()))(0.0, np.zeros(0)) == pytest.approx(math.e, rel=1e-15)
    f = ek.compile_expression(Expression("2*t + 1", ("t",)))
    assert f(1.5, np.zeros(0)) == 4.0


def test_generated_code_holds_only_what_the_generator_writes():
    """The scenario's text never reaches the generated source: names become arguments, numbers float literals."""
    expression = Expression("1.5e0*x2 + sin(t)", VARIABLES)
    code = ek.expression_code(expression, ek.state_names_map(STATE))
    assert code == "(((1.5) * (x[1])) + np.sin((t)))"
    tree = ast.parse(code, mode="eval")
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert names <= {"x", "t", "np", "_e"}


def test_a_name_the_kernel_does_not_provide_is_refused():
    with pytest.raises(ExpressionError, match="x3"):
        ek.expression_code(Expression("x3 + t", VARIABLES), {"t": "t"})


def test_a_deeply_nested_expression_compiles():
    text = "sin(" * 45 + "x1" + ")" * 45
    expected, got = evaluate([text], np.array([[0.3, 0, 0], [-1.2, 0, 0], [2.0, 0, 0]]))
    assert_agree(expected[:, 0], got[:, 0], exact=False, what="nested sin")


def test_a_generated_module_names_the_sources_it_was_compiled_against():
    """numba's cache does not see a changed callee: the digest of every module called into is in the text."""
    from fuzzy_sm.sim.generated import KernelSource

    source = KernelSource("probe", ("t",), "import fuzzy_sm.sim.disturbance_kernels as _d\n").source()
    for module in ("fuzzy_sm.fuzzy.kernels", "fuzzy_sm.sim.expression_kernels", "fuzzy_sm.sim.disturbance_kernels"):
        assert f"# compiled against {module} " in source
