"""The platform wheel: ``pip wheel .`` compiles the runtime's libraries (the generated kernels with the
hybrid integrator, the CPython fast path, CasADi's C with its derivatives) with the project's own
compiler command (``vangogh_codegen.runtime.build.compile_library``) and ships them in
``vangogh_codegen/_lib``, named by the content hash the runtime looks up, so an installed wheel needs no
compiler. Editable installs skip this step: a source tree compiles at run time (and recompiles an edited
model). Everything else is in pyproject.toml.
"""

from __future__ import annotations

import sys
from pathlib import Path

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


def _source_library_module():
    """``vangogh_codegen.runtime.library`` of this source tree (not an installed copy)."""
    sys.path.insert(0, str(ROOT))
    try:
        from vangogh_codegen.runtime import build, library
    finally:
        sys.path.remove(str(ROOT))
    for module in (build, library):
        if not Path(module.__file__).resolve().is_relative_to(ROOT):
            raise RuntimeError(f"setup.py imported {module.__file__}, not this source tree's module")
    return build, library


class build_py_with_libraries(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        build, library = _source_library_module()
        out = Path(self.build_lib) / "vangogh_codegen" / "_lib"
        out.mkdir(parents=True, exist_ok=True)
        for name, (sources, flags) in library.prebuilt_libraries().items():
            if name == library.PYEXT and library._python_include() is None:
                print(f"warning: no Python.h here: the wheel goes without {name} (the kernels then load "
                      "through cffi, a little slower)", file=sys.stderr)
                continue
            target = out / build.prebuilt_path(name, sources, flags).name
            print(f"compiling {name} -> {target}")
            build.compile_library(name, sources, target, flags)


class PlatformDistribution(Distribution):
    """The wheel carries compiled libraries: a platform (and CPython-version) wheel."""

    def has_ext_modules(self):
        return True


setup(distclass=PlatformDistribution, cmdclass={"build_py": build_py_with_libraries})
