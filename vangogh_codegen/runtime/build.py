"""Compile generated C into shared libraries, cached by content hash.

The cache key is the SHA-256 of the sources, the compiler command and the platform, so a changed
kernel or flag rebuilds and an unchanged one loads at once. Builds are safe to race: each process
compiles into its own temporary file and publishes it with an atomic ``os.replace``; a lock file
(``fcntl.flock``) keeps concurrent builders from doing the same work twice.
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

from ..paths import cache_dir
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


def library_key(sources: list[Path], extra_flags: tuple[str, ...] = ()) -> str:
    """The sources, every header of the include folders, the compiler command and the platform."""
    h = hashlib.sha256()
    cc = find_compiler()
    for part in (cc, *CFLAGS, *extra_flags, platform.machine(), platform.system()):
        h.update(part.encode() + b"\0")
    for src in sorted(sources, key=lambda p: p.name):
        h.update(src.name.encode() + b"\0" + src.read_bytes() + b"\0")
    for hdr in sorted((h2 for d in include_dirs(sources) for h2 in d.glob("*.h")), key=lambda p: (p.name, str(p))):
        h.update(hdr.name.encode() + b"\0" + hdr.read_bytes() + b"\0")
    return h.hexdigest()[:20]


def build_shared_library(name: str, sources: list[Path], extra_flags: tuple[str, ...] = ()) -> Path:
    """Compile ``sources`` into ``<cache>/<name>-<hash>.so`` unless it is already there; return its path."""
    sources = [Path(s) for s in sources]
    missing = [str(s) for s in sources if not s.is_file()]
    if missing:
        raise BuildError(f"generated sources are missing: {', '.join(missing)} (run `make generate`)")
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
        cc = find_compiler()
        fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=SUFFIX, dir=out_dir)
        os.close(fd)
        include = [f"-I{d}" for d in include_dirs(sources)]
        cmd = [*shlex.split(cc), *CFLAGS, *extra_flags, "-shared", *include, *map(str, sources), "-o", tmp, "-lm"]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                raise BuildError(f"compiling {name} failed ({' '.join(cmd[:3])} ...):\n{proc.stderr.strip()}")
            os.replace(tmp, target)
        except OSError as exc:
            raise BuildError(f"compiling {name} failed: {exc}") from exc
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return target
