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
from sympy.core.parameters import global_parameters
from sympy.core.sorting import ordered
from sympy.functions.elementary.miscellaneous import ShortCircuit


def tree_size(e: sp.Basic, memo: dict) -> float:
    """SymPy's ``sorting._node_count`` (the node count of the expression *tree*, a Float 0.5), over the
    DAG with a memo: the same number without walking every repeat of a shared subexpression."""
    got = memo.get(e)
    if got is None:
        got = memo[e] = 0.5 if e.is_Float else 1 + sum(tree_size(a, memo) for a in e.args)
    return got


class _Cheap:
    def __new__(cls, *args, **assumptions):
        # sympy's MinMaxBase.__new__, whose ``ordered(args)`` counts tree nodes without a memo (minutes
        # on the 3-link arm's nested solves); the same order, the count memoised
        evaluate = assumptions.pop("evaluate", global_parameters.evaluate)
        args = (sp.sympify(a) for a in args)
        if evaluate:
            try:
                args = frozenset(cls._new_args_filter(args))
            except ShortCircuit:
                return cls.zero
            args = cls._collapse_arguments(args, **assumptions)
            args = cls._find_localzeros(args, **assumptions)
        args = frozenset(args)
        if not args:
            return cls.identity
        if len(args) == 1:
            return next(iter(args))
        memo: dict = {}
        obj = sp.Expr.__new__(cls, *ordered(args, keys=[lambda e: tree_size(e, memo)]), **assumptions)
        obj._argset = args
        return obj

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
