"""Common-subexpression elimination shared by the emitters: one CSE pass over all outputs of a
kernel, numbered temporaries, canonical order, so output is small and identical from run to run."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import sympy as sp
from sympy.core import sorting
from sympy.simplify import cse_main

from ..symbolic.cse_group import cse_group
from ..symbolic.kernels import Kernel
from ..symbolic.saturation import tree_size


def atoms_of(expr: sp.Basic, *types: type) -> set[sp.Basic]:
    """``expr.atoms(*types)`` over the expression's DAG, each distinct subexpression visited once: SymPy's
    walks the tree, whose size grows as the product of the repeats (a 3-link arm's nested solves made it
    767 million visits for one flow)."""
    found: set[sp.Basic] = set()
    seen: set[sp.Basic] = set()
    stack = [expr]
    while stack:
        e = stack.pop()
        if e in seen:
            continue
        seen.add(e)
        if isinstance(e, types):
            found.add(e)
        stack.extend(e.args)
    return found


@contextmanager
def _memoised_order() -> Iterator[None]:
    """``sympy.cse``'s canonical order with the node counts memoised: its ``_rebuild`` sorts every Add's
    and Mul's arguments with ``sorting.ordered``, whose first key counts each argument's *tree* afresh
    (minutes on the 3-link arm's nested solves). The same order (the count first, then sympy's own keys
    for ties), the count kept per subexpression for the pass."""
    memo: dict = {}

    def count(e):
        return tree_size(e, memo) if isinstance(e, sp.Basic) and not isinstance(e, sp.Derivative) \
            else sorting._nodes(e)

    def ordered(seq, keys=None, default=True, warn=False):
        return sorting.ordered(seq, keys if keys is not None else [count], default, warn)

    plain = cse_main.ordered
    cse_main.ordered = ordered
    try:
        yield
    finally:
        cse_main.ordered = plain


def substitute(exprs: list[sp.Expr], subs: dict, *, evaluate_min_max: bool = True) -> list[sp.Expr]:
    """``[e.xreplace(subs) for e in exprs]`` over the expressions' DAG, each distinct subexpression
    rebuilt once (``xreplace`` walks the tree: millions of visits on a flow with nested solves).
    ``evaluate_min_max=False`` rebuilds Min and Max unevaluated (re-evaluating one compares its
    arguments against each other, which a renaming of atoms cannot change)."""
    done: dict = {}

    def go(e):
        if e in subs:
            return subs[e]
        if not e.args:
            return e
        new = done.get(e)
        if new is None:
            args = tuple(go(a) for a in e.args)
            if all(a is b for a, b in zip(args, e.args)):
                new = e
            elif not evaluate_min_max and isinstance(e, (sp.Min, sp.Max)):
                new = e.func(*args, evaluate=False)
            else:
                new = e.func(*args)
            done[e] = new
        return new

    return [go(e) for e in exprs]


def _cse(exprs: list, prefix: str, start: int = 0) -> tuple[list, list]:
    with _memoised_order():
        return sp.cse(exprs, symbols=sp.numbered_symbols(prefix, start=start, real=True), order="canonical")


@dataclass(frozen=True)
class CseGuard:
    """The switched groups of one switch: computed only where ``switch != 0`` (their ``results``, each
    group's value ``tg<k>``, are 0 otherwise), from their own ``temporaries``."""

    switch: sp.Symbol
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    results: tuple[tuple[sp.Symbol, sp.Expr], ...]


@dataclass(frozen=True)
class CseKernel:
    kernel: Kernel
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]  # the first n_pre before the guards
    outputs: tuple[sp.Expr, ...]  # row-major
    guards: tuple[CseGuard, ...] = ()
    n_pre: int = 0


def cse_kernel(kernel: Kernel) -> CseKernel:
    """One CSE pass over the kernel's outputs; the contents of its ``cse_group`` boundaries first, in a
    pass of their own (temporaries ``tb0, tb1, ...``, each group's value ``tg0, tg1, ...``), so the
    outputs' other parts are eliminated (and rounded) as without them (``symbolic/cse_group.py``); the
    switched groups in a pass per switch, each a :class:`CseGuard`."""
    flat = [kernel.output[i, j] for i in range(kernel.output.rows) for j in range(kernel.output.cols)]
    groups = sorted(set().union(*(atoms_of(e, cse_group) for e in flat)), key=sp.default_sort_key)
    pre: list[tuple[sp.Symbol, sp.Expr]] = []
    guards: list[CseGuard] = []
    if groups:
        if any(atoms_of(g.args[0], cse_group) for g in groups):
            raise ValueError(f"{kernel.name}: a cse_group inside a cse_group")
        names = {g: sp.Symbol(f"tg{k}", real=True) for k, g in enumerate(groups)}
        passes: dict = {}
        for g in groups:  # the plain groups' pass first, then one per switch
            passes.setdefault(g.switch, []).append(g)
        start = 0
        for switch in sorted(passes, key=lambda s: (s is not None, str(s))):
            members = passes[switch]
            g_temps, g_reduced = _cse([g.args[0] for g in members], "tb", start)
            start += len(g_temps)
            results = tuple(zip((names[g] for g in members), g_reduced))
            if switch is None:
                pre = [*g_temps, *results]
            else:
                guards.append(CseGuard(switch, tuple(g_temps), results))
        flat = substitute(flat, names)
    temps, reduced = _cse(flat, "t")
    return CseKernel(kernel, (*pre, *temps), tuple(reduced), tuple(guards), len(pre))
