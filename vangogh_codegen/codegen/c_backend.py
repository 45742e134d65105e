"""Standalone C99 backend: renders the kernels through the Jinja templates in ``templates/c/``.

Each kernel becomes ``void name(const double *in1, ..., double *out)``, row-major, with its argument
order documented in a comment, one CSE per kernel, nothing beyond libm. A ``name_checked`` twin
returns 1 + the index of the first argument holding a non-finite value (0 when all are finite), so
the Python loader checks inputs at no cost.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import sympy as sp
from sympy.printing.c import C99CodePrinter

from ..symbolic.kernels import Kernel
from .cse import cse_kernel
from .templates import environment


class KernelPrinter(C99CodePrinter):
    """C99 printer that prints input symbols as array accesses (``q[0]``)."""

    def __init__(self, symbol_map: dict[sp.Symbol, str]):
        super().__init__()
        self._symbol_map = symbol_map

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        name = self._symbol_map.get(expr)
        return name if name is not None else super()._print_Symbol(expr)


@dataclass(frozen=True)
class CKernelView:
    """What the templates need of one kernel."""

    name: str
    doc: str
    args: tuple[tuple[str, int, str, tuple[str, ...]], ...]  # (name, length, doc, symbol names)
    out_len: int
    out_shape: tuple[int, int]
    temporaries: tuple[tuple[str, str], ...]
    outputs: tuple[str, ...]


def view(kernel: Kernel) -> CKernelView:
    ck = cse_kernel(kernel)
    symbol_map = {s: f"{a.name}[{i}]" for a in kernel.inputs for i, s in enumerate(a.symbols)}
    printer = KernelPrinter(symbol_map)
    return CKernelView(
        name=kernel.name,
        doc=kernel.doc,
        args=tuple((a.name, len(a.symbols), a.doc, tuple(str(s) for s in a.symbols)) for a in kernel.inputs),
        out_len=kernel.size,
        out_shape=kernel.shape,
        temporaries=tuple((str(t), printer.doprint(e)) for t, e in ck.temporaries),
        outputs=tuple(printer.doprint(e) for e in ck.outputs),
    )


def render_unit(unit: str, title: str, kernels: list[Kernel], out_dir: Path, system: dict | None = None) -> list[Path]:
    """Render ``<unit>.h`` and ``<unit>.c`` (and the automaton's mode table when ``system`` is given)."""
    env = environment()
    views = [view(k) for k in kernels]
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
        args=tuple((a.name, len(a.symbols), a.doc, ()) for a in kernel.inputs),
        out_len=kernel.size,
        out_shape=kernel.shape,
        temporaries=(),
        outputs=(),
    )
