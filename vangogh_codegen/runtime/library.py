"""Load the generated artefacts: the compiled C library, the CPython fast path and CasADi's functions.

Every library is built through ``build.build_shared_library`` (the wheel's prebuilt one when its
content hash matches, else compiled into the cache) and loaded through ``build.load_built`` (a library
that does not load is rebuilt once, then the error is one line)."""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path

from ..paths import generated_dir
from .build import RUNTIME_C_DIR, build_shared_library, load_built, prebuilt_path
from .errors import BuildError
from .index import arm_kernels, arm_units

C_LIBRARY = "vangogh_kernels"
PYEXT = "vangogh_pyext"
CASADI = "vangogh_casadi"
# CasADi's generated C is not -pedantic clean (it is not ours to fix): relax warnings only. -O0 (after
# the project's -O3): its 3 MB of derivatives compile in 5 s instead of 30 s, and a call from Python
# costs the same (about 45 us, CasADi's own call overhead)
CASADI_FLAGS = ("-Wno-error", "-w", "-O0")


@cache
def c_library() -> ctypes.CDLL:
    """All generated C (arm kernels, painting automata) and the hybrid integrator in one shared library
    (rebuilt once if it does not load)."""
    return load_built(c_library_path(), _rebuild_c_library, lambda path: ctypes.CDLL(str(path)),
                      "the compiled kernels")


def _python_include() -> str | None:
    import sysconfig

    include = sysconfig.get_paths().get("include")
    return include if include and (Path(include) / "Python.h").is_file() else None


def python_extension_spec() -> tuple[list[Path], tuple[str, ...]]:
    """(sources, extra flags) of the CPython extension over the arm kernels (generated/pyext)."""
    import sysconfig

    import numpy as np

    src = generated_dir() / "pyext" / "_vangogh_pyext.c"
    units = [generated_dir() / "c" / f"{unit}.c" for unit in arm_units()]
    flags = (f"-I{_python_include() or ''}", f"-I{np.get_include()}", "-Wno-error", "-Wno-pedantic",
             f"-DVG_PY_TAG={sysconfig.get_config_var('SOABI') or 'py'}")
    return [src, *units], flags


@cache
def python_extension():
    """The generated CPython extension over the arm kernels (generated/pyext), compiled with them (or
    the wheel's prebuilt one); None when it cannot be built here (no Python or NumPy headers): the
    loader then uses cffi."""
    import importlib.machinery
    import importlib.util

    sources, flags = python_extension_spec()
    if _python_include() is None and not prebuilt_path(PYEXT, sources, flags).is_file():
        return None

    def load(path: Path):
        loader = importlib.machinery.ExtensionFileLoader("_vangogh_pyext", str(path))
        spec = importlib.util.spec_from_file_location("_vangogh_pyext", str(path), loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        return module

    try:
        path = build_shared_library(PYEXT, sources, extra_flags=flags)
        return load_built(path, lambda: build_shared_library(PYEXT, sources, extra_flags=flags, rebuild=True),
                          load, "the Python extension")
    except BuildError:
        return None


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
    lib = load_built(c_library_path(), _rebuild_c_library, lambda path: ffi.dlopen(str(path)),
                     "the compiled kernels")
    return ffi, lib


def c_library_sources() -> list[Path]:
    """The C of the simulator's library: the generated units (generated/c) and the hand-written hybrid
    integrator (runtime/c/vg_hybrid.c)."""
    return [*sorted((generated_dir() / "c").glob("*.c")), *sorted(RUNTIME_C_DIR.glob("*.c"))]


@cache
def c_library_path() -> Path:
    return build_shared_library(C_LIBRARY, c_library_sources())


def _rebuild_c_library() -> Path:
    return build_shared_library(C_LIBRARY, c_library_sources(), rebuild=True)


def casadi_library_sources() -> list[Path]:
    return [generated_dir() / "casadi" / "vangogh_casadi.c"]


@cache
def casadi_library_path() -> Path:
    """CasADi's C code generation of the arm kernels and their derivatives, compiled (for
    ``casadi.external``)."""
    return build_shared_library(CASADI, casadi_library_sources(), extra_flags=CASADI_FLAGS)


def prebuilt_libraries() -> dict[str, tuple[list[Path], tuple[str, ...]]]:
    """Every library the runtime compiles, name -> (sources, extra flags): what a platform wheel carries
    already compiled (``setup.py``)."""
    return {C_LIBRARY: (c_library_sources(), ()), PYEXT: python_extension_spec(),
            CASADI: (casadi_library_sources(), CASADI_FLAGS)}


@cache
def casadi_function(name: str, compiled: bool = True):
    """The kernel as a CasADi Function: ``casadi.external`` of the compiled library (with its
    derivatives) when ``compiled`` and a C compiler exists, else ``Function.load`` of the saved SX
    function (also the painting automata's kernels, which are saved only)."""
    import casadi as ca

    if compiled:
        try:
            def rebuild() -> Path:
                return build_shared_library(CASADI, casadi_library_sources(), extra_flags=CASADI_FLAGS, rebuild=True)

            return load_built(casadi_library_path(), rebuild, lambda path: ca.external(name, str(path)),
                              f"CasADi's compiled {name}")
        except BuildError:
            pass
    return ca.Function.load(str(generated_dir() / "casadi" / f"{name}.casadi"))
