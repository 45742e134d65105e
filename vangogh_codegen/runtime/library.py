"""Load the generated artefacts: the kernel index, the compiled C library and CasADi's functions."""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path

from ..paths import generated_dir
from .build import RUNTIME_C_DIR, build_shared_library
from .errors import BuildError
from .index import arm_kernels, arm_units


@cache
def c_library() -> ctypes.CDLL:
    """All generated C (arm kernels, painting automata) and the hybrid integrator in one shared library."""
    path = c_library_path()
    try:
        return ctypes.CDLL(str(path))
    except OSError as exc:  # pragma: no cover
        raise BuildError(f"cannot load {path}: {exc}") from exc


@cache
def python_extension():
    """The generated CPython extension over the arm kernels (generated/pyext), compiled with them; None
    when it cannot be built here (no Python or NumPy headers): the loader then uses cffi."""
    import importlib.machinery
    import importlib.util
    import sysconfig

    import numpy as np

    include = sysconfig.get_paths().get("include")
    if not include or not (Path(include) / "Python.h").is_file():
        return None
    src = generated_dir() / "pyext" / "_vangogh_pyext.c"
    units = [generated_dir() / "c" / f"{unit}.c" for unit in arm_units()]
    flags = (f"-I{include}", f"-I{np.get_include()}", "-Wno-error", "-Wno-pedantic",
             f"-DVG_PY_TAG={sysconfig.get_config_var('SOABI') or 'py'}")
    try:
        path = build_shared_library("vangogh_pyext", [src, *units], extra_flags=flags)
    except BuildError:
        return None
    loader = importlib.machinery.ExtensionFileLoader("_vangogh_pyext", str(path))
    spec = importlib.util.spec_from_file_location("_vangogh_pyext", str(path), loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


@cache
def c_kernels_ffi():
    """(ffi, lib): the arm kernels through cffi, whose calls cost a fraction of ctypes' (buffers are
    passed without copies through ``ffi.from_buffer``)."""
    import cffi

    ffi = cffi.FFI()
    decls = []
    for name, meta in arm_kernels().items():
        args = ", ".join(f"void *{a}" for a, _ in meta["inputs"])
        decls.append(f"int {name}_checked({args}, void *out);")
    ffi.cdef("\n".join(decls))
    lib = ffi.dlopen(str(c_library_path()))
    return ffi, lib


def c_library_sources() -> list[Path]:
    """The C of the simulator's library: the generated units (generated/c) and the hand-written hybrid
    integrator (runtime/c/vg_hybrid.c)."""
    return [*sorted((generated_dir() / "c").glob("*.c")), *sorted(RUNTIME_C_DIR.glob("*.c"))]


@cache
def c_library_path() -> Path:
    return build_shared_library("vangogh_kernels", c_library_sources())


@cache
def casadi_library_path() -> Path:
    """CasADi's C code generation of the arm kernels and their derivatives, compiled (for
    ``casadi.external``)."""
    src = generated_dir() / "casadi" / "vangogh_casadi.c"
    # CasADi's generated C is not -pedantic clean (it is not ours to fix): relax warnings only. -O0
    # (after the project's -O3): its 3 MB of derivatives compile in 5 s instead of 30 s, and a call
    # from Python costs the same (about 45 us, CasADi's own call overhead)
    return build_shared_library("vangogh_casadi", [src], extra_flags=("-Wno-error", "-w", "-O0"))


@cache
def casadi_function(name: str, compiled: bool = True):
    """The kernel as a CasADi Function: ``casadi.external`` of the compiled library (with its
    derivatives) when ``compiled`` and a C compiler exists, else ``Function.load`` of the saved SX
    function (also the painting automata's kernels, which are saved only)."""
    import casadi as ca

    if compiled:
        try:
            return ca.external(name, str(casadi_library_path()))
        except BuildError:
            pass
    return ca.Function.load(str(generated_dir() / "casadi" / f"{name}.casadi"))
