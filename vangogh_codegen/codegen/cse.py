"""Common-subexpression elimination shared by the emitters: one CSE pass over all outputs of a
kernel, numbered temporaries, canonical order, so output is small and identical from run to run."""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..symbolic.kernels import Kernel


@dataclass(frozen=True)
class CseKernel:
    kernel: Kernel
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[sp.Expr, ...]  # row-major


def cse_kernel(kernel: Kernel) -> CseKernel:
    flat = [kernel.output[i, j] for i in range(kernel.output.rows) for j in range(kernel.output.cols)]
    temps, reduced = sp.cse(flat, symbols=sp.numbered_symbols("t", real=True), order="canonical")
    return CseKernel(kernel, tuple(temps), tuple(reduced))
