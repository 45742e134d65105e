"""Common-subexpression elimination shared by the emitters: one CSE pass over all outputs of a
kernel, numbered temporaries, canonical order, so output is small and identical from run to run."""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..symbolic.cse_group import cse_group
from ..symbolic.kernels import Kernel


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


@dataclass(frozen=True)
class CseKernel:
    kernel: Kernel
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[sp.Expr, ...]  # row-major


def cse_kernel(kernel: Kernel) -> CseKernel:
    """One CSE pass over the kernel's outputs; the contents of its ``cse_group`` boundaries first, in a
    pass of their own (temporaries ``tb0, tb1, ...``, each group's value ``tg0, tg1, ...``), so the
    outputs' other parts are eliminated (and rounded) as without them (``symbolic/cse_group.py``)."""
    flat = [kernel.output[i, j] for i in range(kernel.output.rows) for j in range(kernel.output.cols)]
    groups = sorted(set().union(*(atoms_of(e, cse_group) for e in flat)), key=sp.default_sort_key)
    pre: list[tuple[sp.Symbol, sp.Expr]] = []
    if groups:
        inner = [g.args[0] for g in groups]
        if any(atoms_of(e, cse_group) for e in inner):
            raise ValueError(f"{kernel.name}: a cse_group inside a cse_group")
        g_temps, g_reduced = sp.cse(inner, symbols=sp.numbered_symbols("tb", real=True), order="canonical")
        names = [sp.Symbol(f"tg{k}", real=True) for k in range(len(groups))]
        pre = [*g_temps, *zip(names, g_reduced)]
        flat = [e.xreplace(dict(zip(groups, names))) for e in flat]
    temps, reduced = sp.cse(flat, symbols=sp.numbered_symbols("t", real=True), order="canonical")
    return CseKernel(kernel, (*pre, *temps), tuple(reduced))
