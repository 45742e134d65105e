"""Files never half-written: every file goes to a temporary name in its folder and is renamed; a
folder of files that belong together (a run's files, a sweep's tables) is staged and put in place as
a whole; an output folder is checked before the work starts.

``atomic_open(path, mode)``
    A file object on a temporary name beside ``path`` (``.<name>.tmp-<pid>-<random>``); on a clean
    exit it is closed and renamed onto ``path`` (``os.replace``, atomic on POSIX); on an
    exception (a full disk, Ctrl-C) the temporary file is removed and ``path`` keeps its old content.
``atomic_write(path, data)``
    The same for a whole ``str`` or ``bytes``.
``staged_folder(target, owned)``
    A context manager yielding a fresh sibling folder (``.<name>.partial-<pid>-<random>``) to write
    into. On a clean exit: when ``target`` does not exist the staged folder is renamed onto it (one
    atomic rename); otherwise its files replace theirs in ``target``, and the files of ``target``
    that match ``owned`` (the names, or glob patterns, the writer owns: a run's files) but were not
    written this time are removed, all with SIGINT and SIGTERM held back, so no signal leaves
    ``target`` with files of two runs. Files of ``target`` the writer does not own stay. On an
    exception the staged folder is removed and ``target`` is untouched.
``check_output_dir(path)``
    Before the work: ``path`` is, or can be made, a writable folder; otherwise ``OutputError``
    (an ``OSError``) whose message names the path and the cause (exists and is a file, below a file,
    read-only, no space left on the device).
``os_error_text(exc)``
    One line for an ``OSError``: the cause and the file it names.

This guards against the process dying (a signal, a full disk, an error) at any point: a reader sees
the old files or the new ones. It does not fsync (a power cut may still lose the newest files).
"""

from __future__ import annotations

import contextlib
import errno
import fnmatch
import os
import secrets
import shutil
import signal
from pathlib import Path
from typing import IO, Any, Iterable, Iterator

__all__ = ["OutputError", "atomic_open", "atomic_write", "check_output_dir", "os_error_text", "staged_folder"]

#: Bytes written and synced by ``check_output_dir`` to see that the folder takes data (a full disk).
PROBE_BYTES = 4096


class OutputError(OSError):
    """An output path that cannot be written; ``str()`` is one line naming the path and the cause."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "cannot write the output"


def os_error_text(exc: BaseException) -> str:
    """One line: the cause (``strerror``) and the file(s) an ``OSError`` names."""
    if isinstance(exc, OutputError):
        return str(exc)
    if not isinstance(exc, OSError):
        return " ".join(f"{type(exc).__name__}: {exc}".split())
    cause = exc.strerror or (os.strerror(exc.errno) if exc.errno else "") or str(exc) or type(exc).__name__
    where = [str(f) for f in (exc.filename, getattr(exc, "filename2", None)) if f]
    text = f"{' -> '.join(where)}: {cause}" if where else cause
    return " ".join(text.split())


def _tmp_name(path: Path, kind: str) -> Path:
    return path.with_name(f".{path.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}")


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """``open(path, mode)`` on a temporary name beside ``path``, renamed onto it on a clean exit."""
    if mode not in ("w", "wb", "wt"):
        raise ValueError(f"atomic_open writes whole files: mode 'w' or 'wb', not {mode!r}")
    target = Path(path)
    tmp = _tmp_name(target, "tmp")
    fh = open(tmp, "x" + mode[1:], **kwargs)
    try:
        with fh:
            yield fh
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write(path: str | os.PathLike, data: str | bytes, encoding: str = "utf-8") -> Path:
    """Write ``data`` (text or bytes) to ``path`` atomically; returns ``Path(path)``."""
    if isinstance(data, bytes):
        with atomic_open(path, "wb") as fh:
            fh.write(data)
    else:
        with atomic_open(path, "w", encoding=encoding, newline="") as fh:
            fh.write(data)
    return Path(path)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM wait (are delivered after the block) where the platform allows it."""
    block = getattr(signal, "pthread_sigmask", None)
    if block is None:  # pragma: no cover - not POSIX
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    old = block(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, old)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process: alive
        return True
    return True


def _remove_leftovers(target: Path) -> None:
    """Temporary files and staged folders beside ``target`` of processes that no longer run (SIGKILL)."""
    prefix = f".{target.name}."
    try:
        siblings = list(target.parent.iterdir()) if target.parent.is_dir() else []
    except OSError:
        return
    for p in siblings:
        kind, _, rest = p.name[len(prefix):].partition("-") if p.name.startswith(prefix) else ("", "", "")
        pid = rest.partition("-")[0]
        if kind in ("tmp", "partial") and pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
            with contextlib.suppress(OSError):
                if p.is_dir():
                    shutil.rmtree(p)
                else:
                    p.unlink()


def _owned(name: str, owned: Iterable[str]) -> bool:
    return any(fnmatch.fnmatchcase(name, pattern) for pattern in owned)


def _commit(staged: Path, target: Path, owned: tuple[str, ...]) -> None:
    with _signals_held():
        if not target.exists():
            os.rename(staged, target)
            return
        if not target.is_dir():
            raise OutputError(f"{target} exists and is not a folder")
        new = {p.name for p in staged.iterdir()}
        for name in new:  # every rename below can succeed: none half-done
            if (target / name).is_dir() and not (staged / name).is_dir():
                raise OutputError(f"{target / name} is a folder: cannot replace it with a file")
        for p in staged.iterdir():
            if p.is_dir() and (target / p.name).is_dir():
                shutil.rmtree(target / p.name)
            os.replace(p, target / p.name)
        for p in target.iterdir():
            if p.name not in new and _owned(p.name, owned) and not p.is_dir():
                p.unlink()
        staged.rmdir()


@contextlib.contextmanager
def staged_folder(target: str | os.PathLike, owned: Iterable[str] = ()) -> Iterator[Path]:
    """Write into the yielded sibling folder; ``target`` gets its files as a whole (module docstring)."""
    target = Path(target)
    if target.exists() and not target.is_dir():
        raise OutputError(f"{target} exists and is not a folder")
    target.parent.mkdir(parents=True, exist_ok=True)
    _remove_leftovers(target)
    staged = _tmp_name(target, "partial")
    staged.mkdir()
    try:
        yield staged
        _commit(staged, target, tuple(owned))
    finally:
        if staged.exists():
            shutil.rmtree(staged, ignore_errors=True)


def _first_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """``path`` as a folder that exists and takes files (created if missing), else ``OutputError``."""
    p = Path(path)
    label = f"{what} {p}" if what else str(p)
    if not os.fspath(path).strip():
        raise OutputError(f"{what or 'the output folder'}: the path is empty")
    try:
        if p.exists() and not p.is_dir():
            raise OutputError(f"{label}: exists and is not a folder")
        base = _first_existing(p.absolute())
        if not base.is_dir():
            raise OutputError(f"{label}: cannot make the folder: {base} is a file, not a folder")
        p.mkdir(parents=True, exist_ok=True)
        probe = _tmp_name(p / "probe", "tmp")
        try:
            with open(probe, "xb") as fh:
                fh.write(b"\0" * PROBE_BYTES)
                fh.flush()
                os.fsync(fh.fileno())
        finally:
            with contextlib.suppress(OSError):
                os.unlink(probe)
    except OutputError:
        raise
    except OSError as exc:
        cause = exc.strerror or os.strerror(exc.errno or errno.EIO)
        raise OutputError(f"{label}: cannot write there: {cause}") from None
    return p
