"""Common-subexpression elimination shared by the emitters: one CSE pass over all outputs of a
kernel, numbered temporaries, canonical order, so output is small and identical from run to run."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import sympy as sp
import sympy.core.sorting as _sorting

from ..symbolic.cse_group import cse_group
from ..symbolic.kernels import Kernel


@dataclass(frozen=True)
class CseKernel:
    kernel: Kernel
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[sp.Expr, ...]  # row-major


def dag_atoms(exprs, *types: type) -> set:
    """The subexpressions of ``exprs`` that are instances of ``types``, as ``expr.atoms(*types)`` finds
    them, but visiting every distinct node once: SymPy's preorder traversal walks a shared subtree as
    often as it is referenced, which on the spatial arm's hard-mode kernels (the multiplier inside
    M^-1 inside the computed torque) is billions of steps for a few thousand nodes."""
    seen: set = set()
    found: set = set()
    stack = list(exprs)
    while stack:
        e = stack.pop()
        if e in seen:
            continue
        seen.add(e)
        if isinstance(e, types):
            found.add(e)
        stack.extend(e.args)
    return found


_SYMPY_NODE_COUNT = _sorting._node_count


@contextlib.contextmanager
def counted_nodes():
    """Within it, SymPy's node count (``sympy.core.sorting._node_count``, the first key by which
    ``ordered`` sorts the arguments of a sum in ``cse`` and of a Min/Max on construction) is memoized
    per node. SymPy's own recounts every shared subtree at each reference and was nine tenths of the
    spatial arm's generation; the memo gives the same numbers (the same recursion, summed in the same
    order), so the generated code is unchanged. Nodes are keyed by identity (``Float(1.0) == 1`` in
    SymPy, but they count 0.5 and 1) and held until the context ends; re-entrant."""
    if _sorting._node_count is not _SYMPY_NODE_COUNT:  # already inside one
        yield
        return
    memo: dict[int, tuple[sp.Basic, float]] = {}

    def count(e):
        hit = memo.get(id(e))
        if hit is not None:
            return hit[1]
        n = 0.5 if e.is_Float else 1 + sum(map(count, e.args))
        memo[id(e)] = (e, n)
        return n

    _sorting._node_count = count
    try:
        yield
    finally:
        _sorting._node_count = _SYMPY_NODE_COUNT


def cse_kernel(kernel: Kernel) -> CseKernel:
    """One CSE pass over the kernel's outputs; the contents of its ``cse_group`` boundaries first, in a
    pass of their own (temporaries ``tb0, tb1, ...``, each group's value ``tg0, tg1, ...``), so the
    outputs' other parts are eliminated (and rounded) as without them (``symbolic/cse_group.py``)."""
    with counted_nodes():
        return _cse_kernel(kernel)


def _cse_kernel(kernel: Kernel) -> CseKernel:
    flat = [kernel.output[i, j] for i in range(kernel.output.rows) for j in range(kernel.output.cols)]
    groups = sorted(dag_atoms(flat, cse_group), key=sp.default_sort_key)
    pre: list[tuple[sp.Symbol, sp.Expr]] = []
    if groups:
        inner = [g.args[0] for g in groups]
        if dag_atoms(inner, cse_group):
            raise ValueError(f"{kernel.name}: a cse_group inside a cse_group")
        g_temps, g_reduced = sp.cse(inner, symbols=sp.numbered_symbols("tb", real=True), order="canonical")
        names = [sp.Symbol(f"tg{k}", real=True) for k in range(len(groups))]
        pre = [*g_temps, *zip(names, g_reduced)]
        flat = [e.xreplace(dict(zip(groups, names))) for e in flat]
    temps, reduced = sp.cse(flat, symbols=sp.numbered_symbols("t", real=True), order="canonical")
    return CseKernel(kernel, (*pre, *temps), tuple(reduced))
