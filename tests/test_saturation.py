"""The models' cheap Min/Max (symbolic/saturation.py) against SymPy's own and against NumPy: the same
value everywhere, the same type to the printers, and the nesting SymPy's collapsing got wrong on a subclass."""

from __future__ import annotations

import numpy as np
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from vangogh_codegen.codegen.c_backend import KernelPrinter
from vangogh_codegen.symbolic.saturation import Max, Min, clip

a, b, c = sp.symbols("a b c", real=True)
s = sp.Symbol("s", positive=True)
LEAVES = [a, b, c, s, sp.Integer(1), sp.Integer(-1), sp.Float(0.5), 2 * a - b, a * b, sp.sin(c), 1e12 * s]


def _tree(draw, depth: int) -> tuple[sp.Expr, sp.Expr]:
    """A random nesting of Min/Max over LEAVES, as (ours, sympy's)."""
    if depth == 0 or draw(st.booleans()):
        leaf = draw(st.sampled_from(LEAVES))
        return leaf, leaf
    ours, theirs = (Min, sp.Min) if draw(st.booleans()) else (Max, sp.Max)
    kids = [_tree(draw, depth - 1) for _ in range(draw(st.integers(2, 3)))]
    return ours(*(k[0] for k in kids)), theirs(*(k[1] for k in kids))


@st.composite
def trees(draw):
    return _tree(draw, 3)


@settings(max_examples=300, deadline=None)
@given(trees(), st.lists(st.floats(-3, 3), min_size=4, max_size=4))
def test_the_cheap_min_max_take_sympys_values(pair, point):
    ours, theirs = pair
    at = dict(zip((a, b, c, s), [*point[:3], abs(point[3]) + 1e-13]))
    assert float(ours.xreplace(at)) == float(theirs.xreplace(at))


def test_nested_saturations_are_kept_and_print_as_min_max():
    inner = Min(1, 1e12 * s)
    nested = Min(1, Max(a, inner))
    assert nested != 1 and inner in nested.atoms(Min)  # sympy's collapse on a subclass made this 1
    assert isinstance(nested, sp.Min) and any(isinstance(x, sp.Max) for x in nested.args)
    for x in (-2.0, 0.3, 5.0):
        for sv in (1e-15, 1e-13, 1.0):
            want = min(1.0, max(x, min(1.0, 1e12 * sv)))
            assert float(nested.xreplace({a: x, s: sv})) == want
    assert KernelPrinter({a: "y[0]"}).doprint(clip(a, -1, 1)) == "vg_min(1, vg_max(-1, y[0]))"


def test_the_cheap_min_max_keep_the_decidable_simplifications():
    assert Min(1, 2, a) == Min(1, a) and Max(s, -1) == s and Min(a, a) == a
    assert Max(a, a + 1) == a + 1 and Min(Min(a, b), c) == Min(a, b, c)
    assert clip(sp.Float(7.0), -1, 1) == 1 and np.isclose(float(clip(sp.Float(-0.25), -1, 1)), -0.25)
    rebuilt = clip(a * b, -c**2 - 1, c**2 + 1).xreplace({a: 2 * b})
    assert isinstance(rebuilt, Min) and rebuilt.xreplace({b: 3, c: 0}) == 1
