"""Standalone C99 backend: renders the kernels through the Jinja templates in ``templates/c/``.

Each kernel becomes ``void name(const double *in1, ..., double *out)``, row-major, with its argument
order documented in a comment, one CSE per kernel, nothing beyond libm. A ``name_checked`` twin
returns 1 + the index of the first argument holding a non-finite value (0 when all are finite), so
the Python loader checks inputs at no cost. A kernel marked ``batch`` also gets ``name_batch``, the
same values on n points in two loops: the libm calls, then the rest, which the compiler vectorises.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import sympy as sp
from sympy.printing.c import C99CodePrinter

from ..symbolic.kernels import HybridSpec, Kernel
from .cse import CseKernel, atoms_of, cse_kernel, substitute
from .templates import environment


class KernelPrinter(C99CodePrinter):
    """C99 printer that prints input symbols as array accesses (``q[0]``)."""

    def __init__(self, symbol_map: dict[sp.Symbol, str]):
        super().__init__()
        self._symbol_map = symbol_map

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        name = self._symbol_map.get(expr)
        return name if name is not None else super()._print_Symbol(expr)

    # Min/Max as the template's inline vg_min/vg_max (a compare and a select) instead of libm's
    # fmin/fmax, which are real calls that cost as much as a sin (the controllers' saturations
    # put a dozen in one flow evaluation).
    def _print_Min(self, expr: sp.Min) -> str:
        return self._nested("vg_min", expr.args)

    def _print_Max(self, expr: sp.Max) -> str:
        return self._nested("vg_max", expr.args)

    # small integer powers other than 2 as products, and half-integer ones through sqrt: libm's pow is a
    # real call (pow(x, 2) the compiler turns into x*x itself, with the same result, so it is printed as
    # it was; sympy prints x^(1/2) as sqrt already)
    def _print_Pow(self, expr: sp.Pow) -> str:
        n = expr.exp
        whole = n.is_Integer and (3 <= abs(int(n)) <= 5 or int(n) == -2)
        half = n.is_Rational and n.q == 2 and abs(n.p) in (1, 3) and n != sp.Rational(1, 2)
        if whole or half:
            b = self._print(expr.base)
            if not expr.base.is_Atom:
                b = f"({b})"
            if whole:
                prod = "*".join([b] * abs(int(n)))
            else:  # x^(+-1/2), x^(+-3/2) through sqrt (an instruction, not a libm pow)
                prod = f"sqrt({b})" if abs(n.p) == 1 else f"{b}*sqrt({b})"
            return f"({prod})" if n > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(expr)

    def _nested(self, fn: str, args) -> str:
        out = self._print(args[0])
        for a in args[1:]:
            out = f"{fn}({out}, {self._print(a)})"
        return out


@dataclass(frozen=True)
class CArg:
    """A pointer argument of a kernel, as the templates print it."""

    name: str
    length: int
    doc: str
    symbols: tuple[str, ...]  # the symbol of each entry, in order (empty for a signature only)


@dataclass(frozen=True)
class CTemp:
    """A temporary of a kernel's body: ``const double name = expr;``."""

    name: str
    expr: str


@dataclass(frozen=True)
class CGuard:
    """A block of a kernel's body computed only where ``cond != 0`` (a switched ``cse_group``): its own
    temporaries, then ``results`` assigned, each declared 0 before the block."""

    cond: str
    temporaries: tuple[CTemp, ...]
    results: tuple[CTemp, ...]


@dataclass(frozen=True)
class CKernelView:
    """What the templates need of one kernel."""

    name: str
    doc: str
    args: tuple[CArg, ...]
    out_len: int
    out_shape: tuple[int, int]
    temporaries: tuple[CTemp, ...]
    outputs: tuple[str, ...]
    batch: bool = False  # emit the ``_batch`` twin too
    n_calls: int = 0  # the first n_calls temporaries are libm calls (the batch twin's scalar loop)
    guards: tuple[CGuard, ...] = ()
    n_head: int | None = None  # the temporaries before the guards (None: all of them)

    @property
    def head(self) -> tuple[CTemp, ...]:
        """The temporaries before the guards."""
        return self.temporaries if self.n_head is None else self.temporaries[: self.n_head]

    @property
    def tail(self) -> tuple[CTemp, ...]:
        """The temporaries after the guards."""
        return () if self.n_head is None else self.temporaries[self.n_head :]

    @property
    def rows(self) -> int:
        return self.out_shape[0]

    @property
    def cols(self) -> int:
        return self.out_shape[1]


def trig_prelude(outputs: list[sp.Expr]) -> tuple[list[sp.Expr], list[tuple[sp.Symbol, sp.Expr]]]:
    """Name every sin and cos of a symbol or of a sum of symbols (the absolute link angles
    q1 + q2 + ...): those atoms become symbols ``s_q1``, ``c_q1_q2``..., defined by a prelude that calls
    sincos once per joint angle and builds the sums with the angle-sum identities (libm's sincos is a
    third of a flow evaluation; one per link angle would be twice as many calls on two links). The
    substitution only renames atoms, so CSE runs on smaller expressions; the results differ from
    sin(q1 + q2) by a few ulp. Returns the rewritten outputs and the prelude, in dependency order."""
    prelude: dict[sp.Symbol, sp.Expr] = {}
    n_angles: dict[sp.Symbol, int] = {}

    def angles(arg: sp.Expr) -> tuple[sp.Symbol, ...] | None:
        if arg.is_Symbol:
            return (arg,)
        if isinstance(arg, sp.Add) and all(t.is_Symbol for t in arg.args):
            return tuple(sorted(arg.args, key=str))
        return None

    def name(kind: str, qs: tuple[sp.Symbol, ...]) -> sp.Symbol:
        sym = sp.Symbol(f"{kind}_{'_'.join(map(str, qs))}", real=True)
        if sym not in prelude:
            n_angles[sym] = len(qs)
            if len(qs) == 1:
                prelude[sym] = (sp.sin if kind == "s" else sp.cos)(qs[0])
            else:
                sa, ca, sb, cb = name("s", qs[:1]), name("c", qs[:1]), name("s", qs[1:]), name("c", qs[1:])
                prelude[sym] = sa * cb + ca * sb if kind == "s" else ca * cb - sa * sb
        return sym

    subs = {}
    for f in sorted(set().union(*(atoms_of(e, sp.sin, sp.cos) for e in outputs)), key=sp.default_sort_key):
        qs = angles(f.args[0])
        if qs is not None:
            subs[f] = name("s" if isinstance(f, sp.sin) else "c", qs)
    renamed = substitute(outputs, subs, evaluate_min_max=False)
    # dependency order, canonical: single angles, then sums of two, three... angles (counted, not read
    # from the name: a parameter's name may hold an underscore, as the approach's start angle ap_q1)
    order = sorted(prelude, key=lambda sym: (n_angles[sym], str(sym)))
    return renamed, [(sym, prelude[sym]) for sym in order]


def _guarded_prelude(prelude: list[tuple[sp.Symbol, sp.Expr]], ck: CseKernel) -> tuple[list, list]:
    """(the prelude's entries the kernel reads outside its guard, those only its guard reads): a kernel
    with one guard computes the sines and cosines only the guard needs inside it (the approach's start)."""
    if len(ck.guards) != 1:
        return prelude, []
    need = set().union(*(e.free_symbols for _, e in ck.temporaries), *(e.free_symbols for e in ck.outputs))
    keep = set()
    for sym, e in reversed(prelude):  # dependency order reversed: a kept entry's arguments are kept too
        if sym in need:
            keep.add(sym)
            need |= e.free_symbols
    return [t for t in prelude if t[0] in keep], [t for t in prelude if t[0] not in keep]


def view(kernel: Kernel) -> CKernelView:
    renamed, prelude = trig_prelude(list(kernel.output))
    ck = cse_kernel(dataclasses.replace(kernel, output=sp.Matrix(*kernel.shape, renamed)))
    symbol_map = {s: f"{a.name}[{i}]" for a in kernel.inputs for i, s in enumerate(a.symbols)}
    printer = KernelPrinter(symbol_map)
    head, inside = _guarded_prelude(prelude, ck)
    n_calls = sum(1 for _, e in head if isinstance(e, (sp.sin, sp.cos)))
    assert all(isinstance(e, (sp.sin, sp.cos)) for _, e in head[:n_calls]), "the prelude's calls lead"

    def temps(pairs) -> tuple[CTemp, ...]:
        return tuple(CTemp(str(t), printer.doprint(e)) for t, e in pairs)

    guards = tuple(CGuard(printer.doprint(g.switch), temps([*(inside if k == 0 else ()), *g.temporaries]),
                          temps(g.results)) for k, g in enumerate(ck.guards))
    return CKernelView(
        name=kernel.name,
        doc=kernel.doc,
        args=tuple(CArg(a.name, len(a.symbols), a.doc, tuple(str(s) for s in a.symbols)) for a in kernel.inputs),
        out_len=kernel.size,
        out_shape=kernel.shape,
        temporaries=temps([*head, *ck.temporaries]),
        outputs=tuple(printer.doprint(e) for e in ck.outputs),
        batch=kernel.batch,
        n_calls=n_calls,
        guards=guards,
        n_head=len(head) + ck.n_pre if guards else None,
    )


def render_unit(unit: str, title: str, kernels: list[Kernel], out_dir: Path,
                system: HybridSpec | None = None) -> list[Path]:
    """Render ``<unit>.h`` and ``<unit>.c`` (and the automaton's mode table when ``system`` is given)."""
    return render_views(unit, title, [view(k) for k in kernels], out_dir, system)


def render_views(unit: str, title: str, views: list[CKernelView], out_dir: Path,
                 system: HybridSpec | None = None) -> list[Path]:
    """:func:`render_unit` from the kernels' views (computed once, shared with the controller library)."""
    env = environment()
    ctx = dict(unit=unit, title=title, kernels=views, system=system)
    paths = []
    for template, suffix in (("kernels.h.jinja", ".h"), ("kernels.c.jinja", ".c")):
        path = out_dir / f"{unit}{suffix}"
        path.write_text(env.get_template(f"c/{template}").render(template=f"c/{template}", **ctx))
        paths.append(path)
    return paths


def render_python_extension(units: list[tuple[str, list[Kernel]]], out_dir: Path) -> Path:
    """Render the CPython extension module over the arm kernels (``_vangogh_pyext.c``)."""
    env = environment()
    kernels = [view_signature(k) for _, ks in units for k in ks]
    template = "pyext/vangogh_pyext.c.jinja"
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "_vangogh_pyext.c"
    path.write_text(env.get_template(template).render(
        template=template, title="CPython extension over the arm kernels", units=[u for u, _ in units],
        kernels=kernels))
    return path


def view_signature(kernel: Kernel) -> CKernelView:
    """A kernel's view without its body (no CSE): what a wrapper needs."""
    return CKernelView(
        name=kernel.name,
        doc=kernel.doc,
        args=tuple(CArg(a.name, len(a.symbols), a.doc, ()) for a in kernel.inputs),
        out_len=kernel.size,
        out_shape=kernel.shape,
        temporaries=(),
        outputs=(),
    )
