"""A local process pool that survives its workers, and signals that stop it cleanly (``runs.map_runs``).

``run_chunks(fn, chunks, workers, ...)`` runs ``fn`` over chunks of ``(index, item)`` pairs on
``workers`` processes, each with its own pipe: the parent hands a worker one chunk at a time and the
worker sends back every item's value as soon as it has it, so the parent always knows which item a
worker was running. A :class:`Batched` ``fn`` runs a chunk of several items in one call (``many``) and
sends its values in one message; if its worker dies, the chunk's first unfinished item is the one
run again alone (then the rest as a chunk), so only an item that kills its worker alone is lost.

A worker that dies (a crash in C, the OOM killer, ``kill -KILL``)
    keeps the values it sent; the item it was running goes, alone, to a worker again (a fresh
    process replaces the dead one), and the rest of its chunk goes back to the queue. An item whose
    worker dies a second time is lost: ``lost(item, message)`` is its value (without ``lost``:
    ``RunsError``). Workers that die before they are ready (:data:`MAX_START_FAILURES` in a row)
    raise ``RunsError``: the environment, not a run.
An exception raised by ``fn``
    stops the pool and is raised here.
Stopping
    On any exception here (``KeyboardInterrupt``, :class:`Interrupted` from SIGTERM, an error) every
    worker is terminated (SIGTERM, then SIGKILL after :data:`STOP_GRACE_S`) and reaped before the
    exception goes on; no worker outlives the pool. Workers ignore SIGINT (Ctrl-C reaches the whole
    process group: the parent decides) and, on Linux, get SIGTERM when the parent dies
    (``PR_SET_PDEATHSIG``), so even a parent killed by SIGKILL leaves no orphan running.

``signals_as_interrupts()``: inside it, SIGTERM (and SIGHUP) raise :class:`Interrupted` (a
``KeyboardInterrupt``) in the main thread, so ``finally`` blocks run (workers stopped, temporary
files removed) instead of the process vanishing.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import threading
import warnings
from collections import deque
from dataclasses import dataclass, field
from multiprocessing import connection
from typing import Any, Callable, Iterator, Sequence

__all__ = ["Batched", "Interrupted", "MAX_START_FAILURES", "STOP_GRACE_S", "WorkerLostError", "run_chunks",
           "run_items", "signals_as_interrupts", "usable_cores"]

#: Workers dying before they are ready, in a row, that stop the pool (a broken environment).
MAX_START_FAILURES = 3
#: Seconds a terminated worker gets before SIGKILL.
STOP_GRACE_S = 2.0
#: How many times an item may kill its worker: the second death makes it lost.
MAX_DEATHS = 2
#: The environment a worker starts with, unless this process's already sets it: one BLAS thread (a
#: worker runs one stroke at a time and the pool is the parallelism; NumPy's OpenBLAS otherwise
#: starts a thread per core in every worker, spinning for ~0.1 s of CPU at import, taken from the
#: other workers: 2 % of a 10,000-stroke sweep's CPU on 2 cores)
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1"}
_env_lock = threading.Lock()


@contextlib.contextmanager
def _worker_env() -> Iterator[None]:
    """:data:`WORKER_ENV` in ``os.environ`` while a worker starts (a spawned one copies it), then as before."""
    with _env_lock:
        added = [k for k in WORKER_ENV if k not in os.environ]
        os.environ.update({k: WORKER_ENV[k] for k in added})
        try:
            yield
        finally:
            for k in added:
                os.environ.pop(k, None)


class Interrupted(KeyboardInterrupt):
    """A stop signal (SIGTERM, SIGHUP) received by the parent; ``signum`` is the signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@dataclass(frozen=True)
class Batched:
    """A task function that also takes a whole chunk at once: ``fn(item)`` is ``one(item)``, and
    ``many(items)`` gives ``[one(item) for item in items]`` (the same values) in fewer calls. Both
    must pickle (module-level functions, or ``functools.partial`` of them)."""

    one: Callable[[Any], Any]
    many: Callable[[list], list]

    def __call__(self, item: Any) -> Any:
        return self.one(item)


def run_items(fn: Callable[[Any], Any], items: Sequence[tuple[int, Any]]) -> Iterator[tuple[int, Any]]:
    """``(index, fn(item))`` for the ``(index, item)`` pairs, in order: a :class:`Batched` ``fn`` runs a
    chunk of several items in one ``many`` call (its values then come all at once)."""
    if isinstance(fn, Batched) and len(items) > 1:
        values = fn.many([item for _, item in items])
        if len(values) != len(items):
            raise RuntimeError(f"{fn.many!r} gave {len(values)} values for {len(items)} items")
        yield from zip((index for index, _ in items), values)
        return
    for index, item in items:
        yield index, fn(item)


class WorkerLostError(RuntimeError):
    """Raised by :func:`run_chunks` without ``lost``: an item killed its worker twice."""


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def signals_as_interrupts() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`Interrupted` inside (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise Interrupted(signum)

    names = [s for s in ("SIGTERM", "SIGHUP") if hasattr(signal, s)]
    old = {}
    for name in names:
        sig = getattr(signal, name)
        if signal.getsignal(sig) == signal.SIG_DFL:  # a handler of the caller's stays
            old[sig] = signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, previous in old.items():
            signal.signal(sig, previous)


# ----------------------------------------------------------------------------------------------
# The worker process
# ----------------------------------------------------------------------------------------------


def _die_with_parent(parent: int) -> None:
    """Linux: SIGTERM when the parent dies; then check it did not die already."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:
        os._exit(1)


def _picklable(exc: BaseException) -> BaseException:
    try:
        pickle.dumps(exc)
        return exc
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")


def _send_values(conn: Any, fn: Callable[[Any], Any], items: list[tuple[int, Any]]) -> bool:
    """Run a chunk and send its ``(index, value)`` pairs: one message per item as soon as it is done, or
    for a :class:`Batched` ``fn`` one message for the whole chunk. False after an exception (sent)."""
    groups = [items] if isinstance(fn, Batched) and len(items) > 1 else [[pair] for pair in items]
    for group in groups:
        try:
            data = pickle.dumps(("items", list(run_items(fn, group))), protocol=pickle.HIGHEST_PROTOCOL)
        except BaseException as exc:
            conn.send(("raise", group[0][0], _picklable(exc)))
            return False
        conn.send_bytes(data)
    return True


def _worker_main(conn: Any, fn: Callable[[Any], Any], initializer: Callable[[], None] | None, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the process group: the parent decides
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a forked worker inherits the parent's handler
    _die_with_parent(parent)
    if initializer is not None:
        initializer()
    try:
        conn.send(("ready", os.getpid()))
        while True:
            task = conn.recv()
            if task is None:
                return
            cid, items = task
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                if not _send_values(conn, fn, items):
                    return
            texts = list(dict.fromkeys((w.category.__name__, " ".join(str(w.message).split())) for w in caught))
            conn.send(("done", cid, texts))
    except (EOFError, BrokenPipeError, ConnectionResetError):  # the parent is gone
        return


# ----------------------------------------------------------------------------------------------
# The parent
# ----------------------------------------------------------------------------------------------


@dataclass
class _Worker:
    proc: Any
    conn: Any
    ready: bool = False
    task: tuple[int, list[tuple[int, Any]]] | None = None
    dead: bool = False
    seen: set[int] = field(default_factory=set)


def _death_cause(proc: Any) -> str:
    proc.join(1.0)
    code = proc.exitcode
    if code is None:
        return f"pid {proc.pid}, still running"
    if code < 0:
        try:
            return f"pid {proc.pid}, killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"pid {proc.pid}, killed by signal {-code}"
    return f"pid {proc.pid}, exit code {code}"


def _stop(pool: Sequence[_Worker], graceful: bool) -> None:
    """Stop every worker and reap it; nothing outlives this."""
    if graceful:
        for w in pool:
            with contextlib.suppress(OSError, ValueError):
                w.conn.send(None)
        for w in pool:
            w.proc.join(STOP_GRACE_S)
    for w in pool:
        if w.proc.is_alive():
            w.proc.terminate()
    for w in pool:
        w.proc.join(STOP_GRACE_S)
        if w.proc.is_alive():  # pragma: no cover - a worker that ignores SIGTERM
            w.proc.kill()
            w.proc.join()
        with contextlib.suppress(OSError):
            w.conn.close()


def run_chunks(fn: Callable[[Any], Any], chunks: Sequence[list[tuple[int, Any]]], workers: int, ctx: Any,
               initializer: Callable[[], None] | None = None, lost: Callable[[Any, str], Any] | None = None,
               on_item: Callable[[], None] | None = None) -> list[tuple[list[tuple[int, Any]], list[tuple[str, str]]]]:
    """Run ``fn`` over the chunks on ``workers`` processes of the multiprocessing context ``ctx``.

    Returns one ``(values, warnings)`` pair per chunk, in chunk order: ``values`` the ``(index,
    fn(item))`` pairs, ``warnings`` the distinct ``(category name, text)`` its items raised.
    ``on_item()`` is called in this process after every item (a progress bar).
    """
    n = sum(len(c) for c in chunks)
    values: dict[int, Any] = {}
    texts: dict[int, list[tuple[str, str]]] = {cid: [] for cid in range(len(chunks))}
    queue: deque[tuple[int, list[tuple[int, Any]]]] = deque(enumerate(chunks))
    deaths: dict[int, int] = {}
    pool: list[_Worker] = []
    start_failures = 0
    parent = os.getpid()

    def spawn() -> None:
        here, there = ctx.Pipe(duplex=True)
        proc = ctx.Process(target=_worker_main, args=(there, fn, initializer, parent), daemon=True,
                           name="vangogh-worker")
        with _worker_env():
            proc.start()
        there.close()
        pool.append(_Worker(proc, here))

    def record(index: int, value: Any) -> None:
        if index not in values:
            values[index] = value
            if on_item is not None:
                on_item()

    def died(w: _Worker) -> None:
        nonlocal start_failures
        w.dead = True
        pool.remove(w)
        cause = _death_cause(w.proc)
        with contextlib.suppress(OSError):
            w.conn.close()
        if not w.ready:
            start_failures += 1
            if start_failures >= MAX_START_FAILURES:
                raise WorkerLostError(f"{start_failures} worker processes in a row died before they could "
                                      f"run anything (last: {cause})")
        if w.task is not None:
            cid, items = w.task
            left = [(i, item) for i, item in items if i not in values]
            if left:
                (culprit, item), rest = left[0], left[1:]
                deaths[culprit] = deaths.get(culprit, 0) + 1
                if rest:
                    queue.appendleft((cid, rest))
                if deaths[culprit] >= MAX_DEATHS:
                    msg = (f"the worker process running this run died {deaths[culprit]} times ({cause}); "
                           "the run was given to a fresh worker once")
                    if lost is None:
                        raise WorkerLostError(msg)
                    record(culprit, lost(item, msg))
                else:
                    queue.appendleft((cid, [(culprit, item)]))  # alone, so a second death names it
        if len(values) < n and len(pool) < workers and (queue or not pool):
            spawn()

    def handle(w: _Worker, msg: Any) -> None:
        nonlocal start_failures
        kind = msg[0]
        if kind == "items":
            for index, value in msg[1]:
                record(index, value)
        elif kind == "done":
            texts[msg[1]].extend(msg[2])
            w.task = None
        elif kind == "ready":
            w.ready, start_failures = True, 0
        elif kind == "raise":
            raise msg[2]

    graceful = False
    try:
        for _ in range(max(1, min(workers, len(chunks)))):
            spawn()
        while len(values) < n:
            for w in pool:
                if w.ready and w.task is None and queue:
                    w.task = queue.popleft()
                    w.conn.send(w.task)
            waitables = {w.conn: w for w in pool}
            waitables.update({w.proc.sentinel: w for w in pool})
            for obj in connection.wait(list(waitables)):
                w = waitables[obj]
                if w.dead:
                    continue
                try:
                    while w.conn.poll():
                        handle(w, w.conn.recv())
                    if obj is w.proc.sentinel:
                        raise EOFError
                except (EOFError, OSError):
                    died(w)
            if not pool and len(values) < n:  # pragma: no cover - died() always respawns while work is left
                spawn()
        graceful = True
    finally:
        _stop(list(pool), graceful)
    done = []
    for cid, chunk in enumerate(chunks):
        done.append(([(i, values[i]) for i, _ in chunk], list(dict.fromkeys(texts[cid]))))
    return done
