"""Load the generated artefacts: the kernel index, the compiled C library and CasADi's functions."""

from __future__ import annotations

import ctypes
import json
from functools import cache
from pathlib import Path

from ..paths import generated_dir
from .build import build_shared_library
from .errors import BuildError


@cache
def kernel_index() -> dict:
    path = generated_dir() / "kernels.json"
    if not path.is_file():
        raise BuildError(f"{path} is missing: run `make generate`")
    return json.loads(path.read_text())


@cache
def c_library() -> ctypes.CDLL:
    """All generated C (arm kernels, painting automata, the hybrid integrator) in one shared library."""
    path = c_library_path()
    try:
        return ctypes.CDLL(str(path))
    except OSError as exc:  # pragma: no cover
        raise BuildError(f"cannot load {path}: {exc}") from exc


@cache
def c_kernels_ffi():
    """(ffi, lib): the arm kernels through cffi, whose calls cost a fraction of ctypes' (buffers are
    passed without copies through ``ffi.from_buffer``)."""
    import cffi

    ffi = cffi.FFI()
    decls = []
    for unit in kernel_index()["arms"].values():
        for name, meta in unit.items():
            args = ", ".join(f"void *{a}" for a, _ in meta["inputs"])
            decls.append(f"int {name}_checked({args}, void *out);")
    ffi.cdef("\n".join(decls))
    lib = ffi.dlopen(str(c_library_path()))
    return ffi, lib


@cache
def c_library_path() -> Path:
    return build_shared_library("vangogh_kernels", sorted((generated_dir() / "c").glob("*.c")))


@cache
def casadi_library_path() -> Path:
    """CasADi's C code generation of the arm kernels, compiled (for ``casadi.external``)."""
    src = generated_dir() / "casadi" / "vangogh_casadi.c"
    # CasADi's generated C is not -pedantic clean (it is not ours to fix): relax warnings only
    return build_shared_library("vangogh_casadi", [src], extra_flags=("-Wno-error", "-w"))


@cache
def casadi_function(name: str, compiled: bool = True):
    """The kernel as a CasADi Function: ``casadi.external`` of the compiled library when a C compiler
    exists, else ``Function.load`` of the saved SX function."""
    import casadi as ca

    if compiled:
        try:
            return ca.external(name, str(casadi_library_path()))
        except BuildError:
            pass
    return ca.Function.load(str(generated_dir() / "casadi" / f"{name}.casadi"))
