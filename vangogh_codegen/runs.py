"""Running many scenarios: one run with one error policy (:func:`run_one`), and many calls in this
process, on all cores or on Dask (:func:`map_runs`). ``sweep.run_sweep`` and the thesis study use them.

One run (:func:`run_one`, a :class:`RunOutcome`)
    ``base.with_overrides(overrides)`` then ``simulate(scenario, check=False)``. Whatever happens the
    outcome has a ``status`` and a one-line ``message``:

    - a dry brush, ``t_max``, ``singular``: the simulator's status; ``message`` is the simulator's
      (for a dry brush, the notes on undefined outputs), ``result`` what was simulated;
    - ``invalid``: a user error, an override (or a scenario) the scenario layer rejects; no result;
    - a simulation that cannot finish (``SimulationError``): the status of what was simulated (or
      ``error``) and the error's message, with that partial result;
    - ``os_error``: the operating system refused something (a file, memory, a process); the message
      names it;
    - ``error``: anything else (the message starts with the exception's type).

    Only a ``BuildError`` (no C compiler, a compile error: the environment, not the run) is raised.
    ``outputs`` are the result's outputs as Python builtins, NaN/inf as None (every output None without
    a result); ``warnings`` the distinct warnings the run raised, as (category name, text).

Many calls (:func:`map_runs`)
    ``map_runs(fn, items)`` returns ``[fn(item) for item in items]`` in input order, computed in this
    process (``workers=1``), in a local process pool (``pool.run_chunks``: workers that die are replaced,
    ``spawn`` by default; the parent builds or finds the compiled kernels first, so the workers only
    load them) or on a Dask cluster (``scheduler``). Items travel in chunks (``chunksize``, default
    ``ceil(n / (4 slots))`` capped at :data:`MAX_AUTO_CHUNK`, at :data:`MAX_AUTO_BATCH` for a
    ``Batched`` ``fn``) so the per-task cost stays small next to a few-ms stroke. ``fn`` and the items must pickle (a module-level function, or a
    ``functools.partial`` of one, with plain data); for Dask, the function is referenced by name, so
    vangogh-codegen must be installed on every worker. Warnings raised by ``fn`` in a worker are
    re-emitted here (the first :data:`MAX_WARNINGS` distinct ones). An exception raised by ``fn``
    propagates (the pending tasks are cancelled). A progress bar (tqdm, on stderr) shows when
    stderr is a terminal.

Faults (the local pool is ``pool.run_chunks``)
    A worker process that dies: the runs it finished are kept, the run it was running goes to a
    worker again, alone (a fresh process replaces the dead one), and only a run whose worker dies
    twice gives ``lost(item, message)`` (without ``lost``: ``RunsError``). SIGINT or SIGTERM to
    this process stop and reap every worker before ``KeyboardInterrupt`` (``pool.Interrupted`` for
    SIGTERM) goes on. ``workers`` is capped at the number of items and at :data:`OVERSUBSCRIBE`
    times the usable cores; more than the cores warns.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from .pool import Batched, Interrupted, WorkerLostError, run_chunks, run_items, signals_as_interrupts, usable_cores
from .results import OUTPUT_KEYS
from .runtime.errors import BuildError, SimulationError, VangoghError
from .scenario import Scenario, ScenarioError

__all__ = ["Batched", "INVALID", "OS_ERROR", "ERROR", "LOST", "MAX_AUTO_BATCH", "MAX_AUTO_CHUNK", "MAX_WARNINGS",
           "OVERSUBSCRIBE", "Interrupted", "RunOutcome", "RunsError", "SchedulerAddressError", "map_runs", "one_line",
           "reemit_warnings", "run_one"]

#: Status of a run whose scenario the scenario layer rejected (a user error).
INVALID = "invalid"
#: Status of a run the operating system stopped (a file, memory, a process).
OS_ERROR = "os_error"
#: Status of a run that failed in any other way.
ERROR = "error"
#: Status of a run lost to the infrastructure: its worker process died twice while running it.
LOST = "lost"
#: Largest automatic chunk (items per task).
MAX_AUTO_CHUNK = 16
#: ... for a ``Batched`` function (a chunk is one call: a sweep's batch into C). Larger chunks spare the
#: per-task round trip through the parent: a 10,000-stroke s6 sweep on 2 workers took 2.3 % less wall
#: time (the parent 0.25 -> 0.17 s of CPU) in chunks of 64 than of 16; the ceil(n / (4 slots)) rule
#: still gives every worker at least four chunks
MAX_AUTO_BATCH = 64
#: How many distinct warnings of the runs are re-emitted (the rest are counted in one more warning).
MAX_WARNINGS = 10
#: Most worker processes per usable core. A stroke is CPU-bound: a process beyond the cores only adds its
#: start-up (~0.3 s, the imports) and its memory (~60 MB); twice the cores still covers a worker that waits.
OVERSUBSCRIBE = 2


class RunsError(VangoghError):
    """Runs that could not run at all (Dask missing or unreachable, a worker that cannot run tasks)."""


class SchedulerAddressError(RunsError, ValueError):
    """``scheduler`` is not a Dask address (bad input, not a failed connection)."""


def one_line(text: Any) -> str:
    return " ".join(str(text).split())


# ----------------------------------------------------------------------------------------------
# One run
# ----------------------------------------------------------------------------------------------


@dataclass
class RunOutcome:
    """What one run gave (see the module docstring): status, message, result (or None), outputs, warnings."""

    status: str
    message: str = ""
    result: Any = None  # the SimulationResult, or None (no result, or keep_result=False)
    outputs: dict[str, Any] = field(default_factory=lambda: dict.fromkeys(OUTPUT_KEYS))
    warnings: list[tuple[str, str]] = field(default_factory=list)
    scenario: Scenario | None = None  # the resolved scenario (None when it could not be made)

    @property
    def ok(self) -> bool:
        return self.status == "dry"


def _clean(value: Any) -> Any:
    """Python builtins only, and no NaN/inf (they become None)."""
    if type(value) is float:  # (the common case, first)
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, (bool, str, int)):
        return value
    try:
        import numpy as np

        if isinstance(value, np.bool_):
            return bool(value)
        if isinstance(value, np.integer):
            return int(value)
    except ImportError:  # pragma: no cover
        pass
    if isinstance(value, float) or hasattr(value, "__float__"):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


def _resolved_key(scenario: Scenario) -> tuple:
    return (scenario.model, tuple(sorted((k, repr(v)) for k, v in scenario.values().items())))


def _with_result(outcome: RunOutcome, result: Any, keep_result: bool) -> bool:
    """Take ``result``'s outputs (and the result); False (an error outcome) if they cannot be computed."""
    try:
        outputs = result.outputs
        outcome.outputs = {k: _clean(outputs[k]) for k in OUTPUT_KEYS}  # the table (a sweep row's columns)
    except Exception as exc:
        outcome.status, outcome.message = ERROR, one_line(f"computing the outputs failed: {type(exc).__name__}: {exc}")
        return False
    outcome.result = result if keep_result else None
    return True


def apply_policy(outcome: RunOutcome, run: Callable[[], Any], keep_result: bool) -> RunOutcome:
    """THE error policy of one run, filling ``outcome`` from ``run()`` (a ``SimulationResult``): a
    finished or stopped run gives its status, message and outputs; a rejected scenario is ``invalid``; a
    run that cannot finish keeps what was simulated; an OS error is ``os_error`` naming the file; any other
    failure is an ``error`` outcome. Only a BuildError (the environment, not this run) is raised."""
    try:
        result = run()
    except BuildError:
        raise
    except ScenarioError as exc:
        outcome.status, outcome.message = INVALID, one_line(exc)
    except SimulationError as exc:  # could not finish: keep what was simulated
        outcome.message = one_line(exc)
        if exc.result is not None:
            outcome.status = str(exc.result.status)
            _with_result(outcome, exc.result, keep_result)
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        outcome.status, outcome.message = OS_ERROR, one_line(f"{type(exc).__name__}: {exc.strerror or exc}{where}")
    except Exception as exc:  # a failed run is an outcome, whatever went wrong
        outcome.message = one_line(f"{type(exc).__name__}: {exc}")
    else:
        outcome.status = str(result.status)
        if _with_result(outcome, result, keep_result):
            outcome.message = one_line(result.report_message if result.ok
                                       else (result.message or result.report_message))
    return outcome


def _run(base: Scenario, overrides: Mapping[str, Any] | None, name: str | None, keep_result: bool,
         known: dict[tuple, RunOutcome] | None) -> RunOutcome:
    from .runtime.simulate import simulate

    try:
        scenario = base.with_overrides(overrides, name=name) if overrides else base
    except ScenarioError as exc:
        return RunOutcome(INVALID, one_line(exc))
    key = None
    if known is not None:
        key = _resolved_key(scenario)
        if key in known:
            return known[key]
    outcome = RunOutcome(ERROR, scenario=scenario if keep_result else None)
    apply_policy(outcome, lambda: simulate(scenario, check=False), keep_result)
    if known is not None and outcome.result is not None:
        known[key] = outcome  # type: ignore[index]
    return outcome


def run_one(base: Scenario, overrides: Mapping[str, Any] | None = None, *, name: str | None = None,
            keep_result: bool = True, known: dict[tuple, RunOutcome] | None = None) -> RunOutcome:
    """Run ``base.with_overrides(overrides, name=name)`` (see the module docstring for the outcomes).

    ``keep_result=False`` drops the ``SimulationResult`` and the scenario (only the outputs travel back
    from a worker).
    ``known``: a dict shared by several calls; a run whose resolved scenario is already in it is not
    simulated again, and the earlier outcome (the same object) is returned.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        outcome = _run(base, overrides, name, keep_result, known)
    if caught:
        outcome.warnings = list(dict.fromkeys((w.category.__name__, one_line(w.message)) for w in caught))
    return outcome


# ----------------------------------------------------------------------------------------------
# Many calls: the task (runs in a worker process, a Dask worker, or here)
# ----------------------------------------------------------------------------------------------


def _run_chunk(fn: Callable[[Any], Any], items: list[tuple[int, Any]]) -> tuple[list[tuple[int, Any]],
                                                                                list[tuple[str, str]]]:
    """``[(index, fn(item)), ...]`` and the distinct warnings raised, as (category name, text)."""
    out = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out.extend(run_items(fn, items))
    texts = list(dict.fromkeys((w.category.__name__, one_line(w.message)) for w in caught))
    return out, texts


def _init_worker() -> None:
    """Load the compiled library once per worker process (found in the cache the parent filled)."""
    try:
        from .runtime.library import c_library

        c_library()
    except Exception:  # the first task reports it
        pass


def reemit_warnings(texts: Sequence[tuple[str, str]], stacklevel: int = 3) -> None:
    """Warn the first :data:`MAX_WARNINGS` (category name, text) pairs again here, and count the rest."""
    import builtins

    from .scenario import ScenarioWarning

    for name, text in texts[:MAX_WARNINGS]:
        category = ScenarioWarning if name == "ScenarioWarning" else getattr(builtins, name, UserWarning)
        if not (isinstance(category, type) and issubclass(category, Warning)):
            category = UserWarning
        warnings.warn(text, category, stacklevel=stacklevel)
    if len(texts) > MAX_WARNINGS:
        warnings.warn(f"... and {len(texts) - MAX_WARNINGS} more distinct warnings from the runs "
                      "(SweepResult.warnings lists them all)", stacklevel=stacklevel)


def _auto_chunksize(n: int, slots: int, fn: Any = None) -> int:
    cap = MAX_AUTO_BATCH if isinstance(fn, Batched) else MAX_AUTO_CHUNK
    return max(1, min(cap, math.ceil(n / (4 * max(1, slots)))))


def _chunks(items: list[tuple[int, Any]], size: int) -> list[list[tuple[int, Any]]]:
    return [items[i:i + size] for i in range(0, len(items), size)]


def _progress_bar(total: int, enabled: bool, desc: str, unit: str) -> Any:
    from tqdm import tqdm

    disable = not enabled or not getattr(sys.stderr, "isatty", lambda: False)()
    return tqdm(total=total, unit=unit, desc=desc, disable=disable, file=sys.stderr, dynamic_ncols=True)


def _collect(done: list[tuple[list[tuple[int, Any]], list[tuple[str, str]]]],
             n: int) -> tuple[list[Any], list[tuple[str, str]]]:
    """Chunk outputs (in chunk order) -> values in item order, distinct warnings in item order."""
    values: list[Any] = [None] * n
    seen = [False] * n
    texts: list[tuple[str, str]] = []
    for chunk_values, chunk_texts in done:
        for index, value in chunk_values:
            values[index], seen[index] = value, True
        texts.extend(chunk_texts)
    missing = [i for i, s in enumerate(seen) if not s]
    if missing:  # pragma: no cover - every chunk reports every item
        raise RunsError(f"{len(missing)} runs were lost (first: run {missing[0]})")
    return values, list(dict.fromkeys(texts))


# ----------------------------------------------------------------------------------------------
# map_runs
# ----------------------------------------------------------------------------------------------


@dataclass
class Mapped:
    """What :func:`map_runs` computed: the values in input order, and how."""

    values: list[Any]
    warnings: list[tuple[str, str]]  # distinct (category name, text), in item order
    workers: int  # processes (or Dask worker threads) used
    scheduler: str | None = None  # the Dask scheduler's address, or None


def map_runs(fn: Callable[[Any], Any], items: Sequence[Any], *, workers: int | None = None,
             scheduler: Any = None, progress: bool = True, chunksize: int | None = None,
             desc: str = "runs", unit: str = "run", start_method: str = "spawn",
             lost: Callable[[Any, str], Any] | None = None, reemit: bool = True) -> Mapped:
    """``[fn(item) for item in items]``, in this process, on ``workers`` processes or on Dask.

    ``workers``: processes (None: the usable cores; 1: in this process). ``scheduler``: a Dask
    scheduler address (``"tcp://host:8786"``) or a ``dask.distributed.Client`` (then ``workers`` is
    ignored). ``chunksize``: items per task (None: automatic). ``start_method``: of the local pool
    (``"fork"`` shares the parent's imports; it falls back to ``spawn`` where there is none).
    ``lost(item, message)``: the value for an item whose worker process died. ``reemit``: warn the
    workers' warnings again here (see :func:`reemit_warnings`).
    """
    _refuse_in_bootstrapping_worker()
    indexed = list(enumerate(items))
    with signals_as_interrupts():  # SIGTERM: the workers are stopped, as for Ctrl-C
        if scheduler is not None:
            done, slots, sched_text = _run_dask(fn, scheduler, indexed, chunksize, progress, desc, unit)
        else:
            done, slots = _run_local(fn, indexed, _local_workers(workers, len(indexed)), chunksize, progress,
                                     desc, unit, start_method, lost)
            sched_text = None
    values, texts = _collect(done, len(indexed))
    if reemit:
        reemit_warnings(texts, stacklevel=3)
    return Mapped(values, texts, slots, sched_text)


#: a spawned worker that finds itself re-running the parent's script writes GUARD_MESSAGE to this file
_GUARD_ENV = "VANGOGH_SPAWN_GUARD_FILE"
GUARD_MESSAGE = ('the worker processes re-ran this script from the top and started sweeps of their own: the '
                 'local process pool starts its workers with "spawn", which imports the main script, so put '
                 'the code that calls run_sweep/map_runs under `if __name__ == "__main__":` (or pass workers=1)')


def _refuse_in_bootstrapping_worker() -> None:
    """In a spawned worker still importing the parent's script (no ``__main__`` guard around the sweep),
    tell the parent why and leave at once, instead of dying in multiprocessing with a traceback."""
    if not getattr(multiprocessing.current_process(), "_inheriting", False):
        return
    marker = os.environ.get(_GUARD_ENV)
    if marker:  # written aside and renamed: a reader never sees the file half-written or truncated by a sibling
        mine = f"{marker}.{os.getpid()}"
        try:
            with open(mine, "w") as f:
                f.write(GUARD_MESSAGE)
            os.replace(mine, marker)
        except OSError:
            pass
    os._exit(3)


def _guard_error(marker: str) -> RunsError | None:
    try:
        with open(marker) as f:
            text = f.read()
    except OSError:
        return None
    return RunsError(text) if text else None


def _local_workers(workers: int | None, n: int) -> int:
    """``workers`` (None: the usable cores) capped at ``n`` items and OVERSUBSCRIBE x the cores (warned)."""
    cores = usable_cores()
    if workers is None:
        return max(1, min(cores, n))
    limit = OVERSUBSCRIBE * cores
    wanted = max(1, min(workers, n))
    if wanted > cores:
        use = min(wanted, limit)
        extra = f"; using {use} ({OVERSUBSCRIBE} per core at most)" if use < wanted else ""
        warnings.warn(f"workers = {workers} is more than the {cores} usable cores{extra}: the runs are CPU-bound, "
                      "so processes beyond the cores only cost start-up time and memory", RuntimeWarning,
                      stacklevel=4)
        return use
    return wanted


def _run_local(fn: Callable[[Any], Any], items: list[tuple[int, Any]], workers: int, chunksize: int | None,
               progress: bool, desc: str, unit: str, start_method: str,
               lost: Callable[[Any, str], Any] | None) -> tuple[list, int]:
    from .runtime.library import c_library_path

    c_library_path()  # build (or find) the kernels once, here: the workers only load them
    n = len(items)
    size = chunksize or _auto_chunksize(n, workers, fn)
    chunks = _chunks(items, size)
    workers = max(1, min(workers, len(chunks)))
    if start_method not in multiprocessing.get_all_start_methods():
        start_method = "spawn"
    with _progress_bar(n, progress, desc, unit) as bar:
        if workers == 1:
            done: list[Any] = []
            for chunk in chunks:
                done.append(_run_chunk(fn, chunk))
                bar.update(len(chunk))
            return done, workers
        import tempfile

        fd, marker = tempfile.mkstemp(prefix="vangogh-spawn-guard-")
        os.close(fd)
        previous = os.environ.get(_GUARD_ENV)
        os.environ[_GUARD_ENV] = marker  # the workers inherit it
        try:
            done = run_chunks(fn, chunks, workers, multiprocessing.get_context(start_method),
                              initializer=_init_worker, lost=lost, on_item=lambda: bar.update(1))
        except WorkerLostError as exc:  # the workers died before they could run anything
            raise (_guard_error(marker) or RunsError(str(exc))) from None
        finally:
            if previous is None:
                os.environ.pop(_GUARD_ENV, None)
            else:
                os.environ[_GUARD_ENV] = previous
            os.unlink(marker)
    return done, workers


def _dask() -> Any:
    try:
        import dask.distributed as dd
    except ImportError as exc:
        raise RunsError(f"sweeps on a Dask scheduler need dask.distributed, the optional extra: "
                        f"pip install 'vangogh-codegen[distributed]' ({exc})") from None
    return dd


def _connect(dd: Any, scheduler: str) -> Any:
    try:  # a malformed address would leave a half-made Client that hangs at exit: check it first
        from distributed.comm import parse_address
        from distributed.comm.registry import get_backend

        get_backend(parse_address(scheduler)[0])
    except (ValueError, TypeError) as exc:
        raise SchedulerAddressError(f"{scheduler!r} is not a Dask scheduler address (e.g. tcp://host:8786): "
                                    f"{one_line(exc)}") from None
    except ImportError:  # pragma: no cover - internals moved: let Client check it
        pass
    try:
        return dd.Client(scheduler, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise RunsError(f"cannot connect to the Dask scheduler at {scheduler}: "
                        f"{one_line(exc) or type(exc).__name__}") from None


def _run_dask(fn: Callable[[Any], Any], scheduler: Any, items: list[tuple[int, Any]], chunksize: int | None,
              progress: bool, desc: str, unit: str) -> tuple[list, int, str | None]:
    dd = _dask()
    own = isinstance(scheduler, str)
    client = _connect(dd, scheduler) if own else scheduler
    sched = scheduler if own else getattr(scheduler, "scheduler", None)
    sched_text = str(getattr(sched, "address", sched)) if sched is not None else None
    try:
        slots = sum(client.nthreads().values()) or 1
        n = len(items)
        size = chunksize or _auto_chunksize(n, slots, fn)
        chunks = _chunks(items, size)
        done: list[Any] = [None] * len(chunks)
        futures = client.map(_run_chunk, [fn] * len(chunks), chunks, pure=False)
        index = {f.key: ci for ci, f in enumerate(futures)}
        with _progress_bar(n, progress, f"{desc} (dask)", unit) as bar:
            try:
                for fut in dd.as_completed(futures, loop=client.loop):
                    ci = index[fut.key]
                    try:
                        done[ci] = fut.result()
                    except BuildError:
                        raise
                    except Exception as exc:
                        raise RunsError(
                            f"a sweep task failed on the Dask cluster: {type(exc).__name__}: {one_line(exc)} "
                            "(is the same vangogh-codegen, with a C compiler, installed on every worker?)"
                        ) from exc
                    bar.update(len(chunks[ci]))
            except BaseException:
                client.cancel(futures)
                raise
        return done, slots, sched_text
    finally:
        if own:
            client.close()
