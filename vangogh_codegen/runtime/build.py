"""Compile generated C into shared libraries, cached by content hash.

The cache key is the SHA-256 of the sources, the compiler command and the platform, so a changed
kernel or flag rebuilds and an unchanged one loads at once. Builds are safe to race: each process
compiles into its own temporary file and publishes it with an atomic ``os.replace``; a lock file
(``fcntl.flock``) keeps concurrent builders from doing the same work twice.

A platform wheel carries the libraries already compiled (``setup.py`` compiles them with
``compile_library``, the same command), under ``paths.prebuilt_dir()`` and named by ``source_key``
(the sources, headers and flags, no compiler): ``build_shared_library`` returns one of those when its
key matches, so a wheel needs no compiler and an edited model still rebuilds.

The cache heals itself: each library has a sidecar ``<library>.sha256`` (its size and SHA-256,
written atomically when it is built); a library that fails that check (truncated, empty, replaced)
is rebuilt under the lock before anything loads it, since a truncated library can pass ``dlopen``
and die later of SIGBUS. A library that fails to load is rebuilt once (:func:`load_built`), then the
error is one line. A cache folder that cannot be used (read-only, a file, below a file) is replaced
by a private temporary folder with one warning naming ``VANGOGH_CACHE_DIR``.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Callable, TypeVar

from ..paths import cache_dir, prebuilt_dir
from .errors import BuildError, CacheWarning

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


#: the folder used instead of an unusable cache folder, one per process tree (see _fallback_dir)
_FALLBACK: list[Path] = []
T = TypeVar("T")


def _digest(path: Path) -> tuple[int, str]:
    """(size, SHA-256 hex) of a file."""
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
            size += len(block)
    return size, h.hexdigest()


def sidecar(target: Path) -> Path:
    """The file recording ``target``'s size and SHA-256: ``<target>.sha256``."""
    return target.with_name(target.name + ".sha256")


def verified(target: Path) -> bool:
    """True when ``target`` is a regular file whose size and SHA-256 are those its sidecar recorded
    when it was built (a missing, truncated, empty or replaced library, or a bad sidecar: False)."""
    try:
        if not target.is_file():
            return False
        record = json.loads(sidecar(target).read_text())
        if target.stat().st_size != record["size"]:  # cheap first: a truncated file fails here
            return False
        return _digest(target) == (record["size"], record["sha256"])
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _unusable(folder: Path) -> str | None:
    """Why ``folder`` cannot hold the cache (None: it can), creating it if needed."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        return "it is a file"
    except OSError as exc:
        return exc.strerror or str(exc)
    if not folder.is_dir():
        return "it is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return "it is not writable"
    return None


def _fallback_dir(configured: Path, reason: str) -> Path:
    """A private temporary cache folder for this process (and its workers, through the environment),
    announced by one warning; removed when the process ends."""
    if not _FALLBACK:
        try:
            tmp = Path(tempfile.mkdtemp(prefix="vangogh-cache-"))
        except OSError as exc:
            raise BuildError(f"the compile cache folder {configured} cannot be used ({reason}), nor a temporary "
                             f"folder ({exc.strerror or exc}): set VANGOGH_CACHE_DIR to a writable folder") from None
        _FALLBACK.append(tmp)
        atexit.register(shutil.rmtree, tmp, True)
        os.environ["VANGOGH_CACHE_DIR"] = str(tmp)  # worker processes share it instead of rebuilding
        warnings.warn(f"the compile cache folder {configured} cannot be used ({reason}): compiling into "
                      f"the private temporary folder {tmp} instead, removed at exit; set VANGOGH_CACHE_DIR "
                      "to a writable folder to keep the compiled libraries", CacheWarning, stacklevel=3)
    return _FALLBACK[0]


def build_shared_library(name: str, sources: list[Path], extra_flags: tuple[str, ...] = (), *,
                         rebuild: bool = False) -> Path:
    """The library compiled from ``sources``: the wheel's prebuilt one when its content hash matches, else
    ``<cache>/<name>-<hash>.so``, compiled (saying so on stderr) unless a verified one is already there.
    ``rebuild``: compile again even if it verifies (a library that failed to load)."""
    sources = [Path(s) for s in sources]
    missing = [str(s) for s in sources if not s.is_file()]
    if missing:
        raise BuildError(f"generated sources are missing: {', '.join(missing)} (run `make generate`)")
    packaged = prebuilt_path(name, sources, extra_flags)
    if not rebuild and packaged.is_file():  # a platform wheel's library (installed, so not rebuilt here)
        return packaged
    key = library_key(sources, extra_flags)
    configured = cache_dir()
    filename = f"{name}-{key}{SUFFIX}"
    if not rebuild and verified(configured / filename):  # a read-only cache with the library is fine
        return configured / filename
    reason = _unusable(configured)
    if reason is None:
        try:
            return _build_locked(name, sources, extra_flags, configured / filename, rebuild)
        except OSError as exc:  # the folder's files: a lock or a library that cannot be written
            reason = f"{exc.strerror or exc}" + (f": {exc.filename}" if getattr(exc, "filename", None) else "")
    fallback = _fallback_dir(configured, reason)
    if not rebuild and verified(fallback / filename):
        return fallback / filename
    try:
        return _build_locked(name, sources, extra_flags, fallback / filename, rebuild)
    except OSError as exc:
        raise BuildError(f"cannot compile {name} into {fallback}: {exc.strerror or exc}") from None


def _build_locked(name: str, sources: list[Path], extra_flags: tuple[str, ...], target: Path,
                  rebuild: bool) -> Path:
    """Compile into ``target`` under its lock file; OSError: the folder's files are unusable."""
    out_dir = target.parent
    lock_path = target.with_suffix(".lock")
    with open(lock_path, "w") as lock:
        try:
            import fcntl

            fcntl.flock(lock, fcntl.LOCK_EX)
        except ImportError:  # pragma: no cover - Windows: the atomic rename alone keeps it sound
            pass
        if not rebuild and verified(target):  # another process built it while we waited
            return target
        sys.stderr.write(f"vangogh: compiling the kernels, once ({name}, cached in {out_dir})\n")
        sys.stderr.flush()
        fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=SUFFIX, dir=out_dir)
        os.close(fd)
        side_tmp = f"{tmp}.sha256"
        try:
            compile_library(name, sources, Path(tmp), extra_flags)
            size, sha = _digest(Path(tmp))
            with open(side_tmp, "w") as f:
                json.dump({"size": size, "sha256": sha}, f)
            os.replace(tmp, target)
            os.replace(side_tmp, sidecar(target))
        finally:
            for leftover in (tmp, side_tmp):
                if os.path.exists(leftover):
                    os.unlink(leftover)
    return target


def load_built(path: Path, rebuild: Callable[[], Path], loader: Callable[[Path], T], what: str) -> T:
    """``loader(path)`` of a built library; one that fails to load (OSError, ImportError,
    RuntimeError) is rebuilt once (``rebuild()``, under the lock), and if it still fails the error is
    one BuildError line naming the file."""
    try:
        return loader(path)
    except (OSError, ImportError, RuntimeError):
        path = rebuild()
    try:
        return loader(path)
    except (OSError, ImportError, RuntimeError) as exc:
        raise BuildError(f"cannot load {what} from {path} even after rebuilding it: {_first_line(exc)}") from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
