"""A boundary for common-subexpression elimination: ``cse_group(expr)`` is ``expr``, whose parts the
emitters' CSE eliminates among themselves only (``codegen/cse.py``).

Adding a term to a kernel lets one CSE pass over the kernel find new common parts in the old ones: it
then regroups their products and sums, and their roundings change (a run's last bits). A term wrapped in
``cse_group`` is eliminated in its own pass, computed first, and enters the rest as one symbol, so the
kernel's other outputs are evaluated exactly as before. The approach controller uses it: with
``control.approach.enabled = false`` every preset's run stays bit for bit the same.

``cse_group(x, s)``, a *switched* group (``s`` a parameter's symbol), is ``x`` wherever it is used, as
``s * cse_group(x, s)``: the C backend computes it only when ``s != 0`` and takes 0 otherwise, which
gives the same product for a finite ``x``. A controller that is off then costs nothing (the approach
controller's torque, its start's sines and cosines, in every evaluation of the approach mode).
"""

from __future__ import annotations

import sympy as sp


class cse_group(sp.Function):  # noqa: N801 (a SymPy function's name, as sp.sin)
    """``cse_group(x) == x`` (a number stays a number); the emitters treat it as a CSE boundary.
    ``cse_group(x, s)``: the same, switched by the symbol ``s`` (used only as ``s * cse_group(x, s)``)."""

    nargs = (1, 2)

    @property
    def switch(self) -> sp.Symbol | None:
        """The symbol that switches the group (computed only where it is not 0), or None."""
        return self.args[1] if len(self.args) == 2 else None

    @classmethod
    def eval(cls, x, switch=None):
        if x.is_Number:
            return x
        return None

    def _eval_evalf(self, prec):
        return self.args[0].evalf(prec)

    def _eval_derivative(self, s):
        return sp.diff(self.args[0], s)


def ungroup(expr: sp.Expr) -> sp.Expr:
    """``expr`` without its boundaries (for evaluation by other routes), rebuilt bottom-up once per
    distinct subexpression (a walk of the expression's DAG: ``Expr.replace`` walks its tree, which
    repeats every shared part)."""
    memo: dict[sp.Basic, sp.Basic] = {}

    def go(e: sp.Basic) -> sp.Basic:
        out = memo.get(e)
        if out is None:
            if isinstance(e, cse_group):
                out = go(e.args[0])
            elif not e.args:
                out = e
            else:
                args = [go(a) for a in e.args]
                out = e.func(*args) if any(a is not b for a, b in zip(args, e.args)) else e
            memo[e] = out
        return out

    return go(expr)


__all__ = ["cse_group", "ungroup"]
