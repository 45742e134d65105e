"""Compile generated C into shared libraries, cached by content hash.

The cache key is the SHA-256 of the sources, the compiler command and the platform, so a changed
kernel or flag rebuilds and an unchanged one loads at once. Builds are safe to race: each process
compiles into its own temporary file and publishes it with an atomic ``os.replace``; a lock file
(``fcntl.flock``) keeps concurrent builders from doing the same work twice.

A platform wheel carries the libraries already compiled (``setup.py`` compiles them with
``compile_library``, the same command), under ``paths.prebuilt_dir()`` and named by ``source_key``
(the sources, headers and flags, no compiler): ``build_shared_library`` returns one of those when its
key matches, so a wheel needs no compiler and an edited model still rebuilds.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ..paths import cache_dir, prebuilt_dir
from .errors import BuildError

#: the hand-written C runtime (vg_hybrid.{h,c}, the hybrid integrator): always on the include path,
#: since the generated painting units include vg_hybrid.h
RUNTIME_C_DIR = Path(__file__).resolve().parent / "c"

# -O3 rather than -O2: it vectorises the integrator's stage loops (7 % of an s6 stroke); the kernels
# and results are the same (no fast-math: IEEE semantics, no reassociation). -ffp-contract=off says
# what -std=c99 already means for GCC, for every compiler and target (clang contracts a * b + c into
# an FMA by default where the target has one), so the vectorised _batch kernels round like the scalar
# ones everywhere.
CFLAGS = ("-std=c99", "-O3", "-ffp-contract=off", "-fPIC", "-Wall", "-Wextra", "-Werror", "-pedantic")
SUFFIX = ".dylib" if sys.platform == "darwin" else ".so"


def find_compiler() -> str:
    """The C compiler: $CC, else cc, gcc or clang on PATH."""
    candidates = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for cc in candidates:
        path = shutil.which(shlex.split(cc)[0])
        if path:
            return cc
    raise BuildError(
        "no C compiler found (looked for $CC, cc, gcc, clang): install one (e.g. `apt-get install gcc`) "
        "to use the 'c' backend and the simulator; the 'casadi' and 'sympy' backends of load_dynamics "
        "still work without it"
    )


def include_dirs(sources: list[Path]) -> list[Path]:
    """The folders on the include path (-I): every source's folder and RUNTIME_C_DIR."""
    return sorted({Path(s).parent.resolve() for s in sources} | {RUNTIME_C_DIR})


def _hash_inputs(h, sources: list[Path], flags: tuple[str, ...]) -> None:
    for part in (*CFLAGS, *flags, platform.machine(), platform.system()):
        h.update(part.encode() + b"\0")
    for src in sorted(sources, key=lambda p: p.name):
        h.update(src.name.encode() + b"\0" + src.read_bytes() + b"\0")
    for hdr in sorted((h2 for d in include_dirs(sources) for h2 in d.glob("*.h")), key=lambda p: (p.name, str(p))):
        h.update(hdr.name.encode() + b"\0" + hdr.read_bytes() + b"\0")


def library_key(sources: list[Path], extra_flags: tuple[str, ...] = ()) -> str:
    """The sources, every header of the include folders, the compiler command and the platform."""
    h = hashlib.sha256()
    h.update(find_compiler().encode() + b"\0")
    _hash_inputs(h, sources, extra_flags)
    return h.hexdigest()[:20]


def source_key(sources: list[Path], extra_flags: tuple[str, ...] = ()) -> str:
    """``library_key`` without the compiler and the include folders' locations (``-I``): the name of a
    prebuilt library, the same where the wheel was built and where it is installed."""
    h = hashlib.sha256(b"prebuilt\0")
    _hash_inputs(h, sources, tuple(f for f in extra_flags if not f.startswith("-I")))
    return h.hexdigest()[:20]


def prebuilt_path(name: str, sources: list[Path], extra_flags: tuple[str, ...] = ()) -> Path:
    """Where a wheel keeps ``name`` compiled from exactly these sources and flags (it may not exist)."""
    return prebuilt_dir() / f"{name}-{source_key([Path(s) for s in sources], extra_flags)}{SUFFIX}"


def compile_library(name: str, sources: list[Path], target: Path, extra_flags: tuple[str, ...] = ()) -> None:
    """Compile ``sources`` into the shared library ``target`` (the one compiler command of the project)."""
    cc = find_compiler()
    include = [f"-I{d}" for d in include_dirs(sources)]
    cmd = [*shlex.split(cc), *CFLAGS, *extra_flags, "-shared", *include, *map(str, sources), "-o", str(target), "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as exc:
        raise BuildError(f"compiling {name} failed: {exc}") from exc
    if proc.returncode != 0:
        raise BuildError(f"compiling {name} failed ({' '.join(cmd[:3])} ...):\n{proc.stderr.strip()}")


def build_shared_library(name: str, sources: list[Path], extra_flags: tuple[str, ...] = ()) -> Path:
    """The library compiled from ``sources``: the wheel's prebuilt one when its content hash matches, else
    ``<cache>/<name>-<hash>.so``, compiled (saying so on stderr) unless it is already there."""
    sources = [Path(s) for s in sources]
    missing = [str(s) for s in sources if not s.is_file()]
    if missing:
        raise BuildError(f"generated sources are missing: {', '.join(missing)} (run `make generate`)")
    packaged = prebuilt_path(name, sources, extra_flags)
    if packaged.is_file():
        return packaged
    key = library_key(sources, extra_flags)
    out_dir = cache_dir()
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}-{key}{SUFFIX}"
    if target.is_file():
        return target
    lock_path = out_dir / f"{name}-{key}.lock"
    with open(lock_path, "w") as lock:
        try:
            import fcntl

            fcntl.flock(lock, fcntl.LOCK_EX)
        except ImportError:  # pragma: no cover - Windows: the atomic rename alone keeps it sound
            pass
        if target.is_file():  # another process built it while we waited
            return target
        sys.stderr.write(f"vangogh: compiling the kernels, once ({name}, cached in {out_dir})\n")
        sys.stderr.flush()
        fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=SUFFIX, dir=out_dir)
        os.close(fd)
        try:
            compile_library(name, sources, Path(tmp), extra_flags)
            os.replace(tmp, target)
        except OSError as exc:
            raise BuildError(f"compiling {name} failed: {exc}") from exc
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return target
