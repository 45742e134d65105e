"""Min and Max for the models' saturations, without SymPy's expensive argument comparison.

``sympy.Min``/``Max`` compare every pair of arguments on construction, and when the first comparison is
undecided they try again on ``factor_terms(x - y)``. On the controllers' nested saturations (a clip of a
gain times an error, itself inside a clip) every rebuild repeats that factoring over the whole argument
tree: it was nine tenths of ``make generate``. These subclasses keep the cheap comparisons (equal
arguments, numbers, what SymPy's assumptions decide at once), skip the factoring and leave nested
saturations as written (no collapsing of redundant inner Min/Max), so a Min/Max is
built once and rebuilt by ``xreplace``/``subs`` at the cost of any other node. They are ``sympy.Min`` and
``sympy.Max`` to every printer and ``isinstance`` check.
"""

from __future__ import annotations

import sympy as sp


class _Cheap:
    @classmethod
    def _collapse_arguments(cls, args, **assumptions):
        # sympy's compares ``cls`` with its own Min/Max by equality, so on a subclass it takes the wrong
        # branch (it turned Min(1, Max(a, Min(1, b))) into 1): nested saturations are kept as written
        return args

    @classmethod
    def _is_connected(cls, x, y):  # sympy's first pass (miscellaneous.MinMaxBase), without factor_terms
        if x == y:
            return True
        t, f = Max, Min  # this module's: _find_localzeros compares the answer with cls
        for op in "><":
            for _ in range(2):
                try:
                    v = x >= y if op == ">" else x <= y
                except TypeError:
                    return False  # a non-real argument
                if not v.is_Relational:
                    return t if v else f
                t, f = f, t
                x, y = y, x
            x, y = y, x
        return False


class Min(_Cheap, sp.Min):
    """``sympy.Min`` without the factoring of argument differences."""


class Max(_Cheap, sp.Max):
    """``sympy.Max`` without the factoring of argument differences."""


def clip(x: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """``x`` saturated to ``[lo, hi]``."""
    return Min(Max(x, lo), hi)
