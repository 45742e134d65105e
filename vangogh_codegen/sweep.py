"""Parameter sweeps: one scenario run over a list (or grid) of overrides, on all cores or on Dask.

    from vangogh_codegen import Scenario
    from vangogh_codegen.sweep import grid, parse_vary, run_sweep

    base = Scenario.preset("s2")
    runs = grid(dict([parse_vary("canvas.eta=0.2,0.3,0.4"), parse_vary("canvas.mu=0.1:0.5:5")]))
    result = run_sweep(base, runs)                 # all cores; workers=1 runs in this process
    result.to_csv("out/sweep/sweep.csv"); result.to_markdown("out/sweep/sweep.md")

``vangogh sweep`` (cli.py) is the command-line front end.

Overrides and values
    Each run is ``base.with_overrides(overrides)``: keys and values in the thesis's units, exactly
    as ``--set``. :func:`parse_vary` reads ``key=v1,v2,...`` (each value parsed by the key's own
    parser, ``Key.coerce``: numbers, ``true``/``false``, choices) or, for a number key,
    ``key=start:stop:count``, meaning ``numpy.linspace(start, stop, count)`` (both ends included,
    ``count >= 1``; each value rounded to 15 significant digits, so ``0.1:0.5:3`` is 0.1, 0.3, 0.5).
    :func:`grid` makes the cartesian product, the first key varying slowest. A grid (or a range)
    of more than :data:`MAX_RUNS` runs is refused before anything is made, with its size.

Rows
    ``SweepResult.rows`` has one dict per run, in input order: ``run`` (index), the override values
    (as given), ``status``, ``message``, then the outputs (``SimulationResult.outputs``, keys
    ``results.OUTPUT_KEYS``). ``status`` is the simulator's (``dry`` is a finished stroke;
    ``t_max``, ``singular``, ``error``, ``os_error`` are failed runs and keep the outputs of what was
    computed), ``invalid`` for an override the scenario layer rejects (e.g. a value out of its
    allowed range), or ``lost`` for a run whose worker process died twice while running it (the
    infrastructure, not the run: ``SweepResult.lost``); ``message`` is the error text of a failed
    run (the output notes of a good one).
    Undefined outputs, and every output of a run that produced no result, are ``None`` (an empty
    CSV cell, ``-`` in Markdown): never NaN. A failed run never stops the sweep; only an
    environment problem does (no C compiler: ``BuildError``; Dask missing or unreachable:
    ``SweepError``).

Determinism
    Every run is a deterministic computation of the same compiled library, and rows are put back in
    input order, so a sweep gives bitwise the same floats whatever ``workers``/``chunksize``/
    ``scheduler`` (the CSV writes ``repr`` of each float, so it round-trips exactly). On Dask this
    holds when the workers run the same vangogh-codegen, compiler and platform as a local run.

Running
    Each run is ``runs.run_one`` (its one error policy gives the statuses above), and the runs go
    through ``runs.map_runs``: ``workers=1`` in this process, otherwise a ``spawn`` process pool (the
    parent builds or finds the compiled kernels first, so the workers only load them), in chunks
    (``chunksize``, default ``ceil(n / (4 workers))`` capped at 16) so the per-task cost stays small
    next to a few-ms stroke. A chunk runs at once (``runs.Batched``): its runs that only change model
    parameters are packed from the base scenario and run in one call into C (``batch.run_outputs_many``,
    the same outcomes as one by one). ``workers=None`` is the usable cores; ``workers`` is capped at the
    number of runs and at ``runs.OVERSUBSCRIBE`` times the cores (above the cores: a warning). A
    progress bar (tqdm, on stderr) shows when stderr is a terminal.

Faults
    A worker process that dies (a crash, the OOM killer, ``kill -KILL``): the runs it finished are
    kept and the run it was running is run again, alone, in a fresh worker; a run whose worker dies
    twice is a ``lost`` row (``SweepResult.lost``; the CLI then exits 1). SIGINT or SIGTERM stop
    every worker before the exception goes on, and no table is written. The CSV and Markdown are
    written to temporary names and renamed (``results.atomic``).

Dask (``scheduler="tcp://host:8786"``, the optional extra ``pip install vangogh-codegen[distributed]``)
    The chunks are ``client.map``-ed to the cluster. A task carries only plain data: the base
    scenario as TOML text (``Scenario.to_toml``, no ``extends``, no file paths) and the override
    dicts; the task function is referenced by name (``vangogh_codegen.sweep._sweep_run``), so vangogh-codegen
    must be installed on every worker. Each worker builds the kernels itself, from the generated C
    installed with the package (``paths.generated_dir()``: ``vangogh_codegen/_generated`` in a wheel)
    into its own cache (``VANGOGH_CACHE_DIR`` or ``~/.cache/vangogh-codegen`` *on the worker*), so no
    shared file system is needed; a worker therefore needs a C compiler. ``workers`` is ignored
    (the cluster decides).
"""

from __future__ import annotations

import csv
import itertools
import math
import re
import time
import warnings
from dataclasses import dataclass, field
from functools import lru_cache, partial
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .results import OUTPUT_COLUMN, OUTPUT_COLUMNS, OUTPUT_KEYS, STATUSES
from .results.atomic import atomic_open, atomic_write
from .runs import (ERROR, INVALID, LOST, MAX_AUTO_CHUNK, MAX_WARNINGS, OS_ERROR, Batched, RunOutcome,  # noqa: F401
                   RunsError, SchedulerAddressError, map_runs, reemit_warnings, run_one)
from .scenario import Scenario, ScenarioError, key
from .scenario.scenario import flatten_overrides

__all__ = ["SchedulerAddressError", "SweepError", "SweepResult", "grid", "parse_vary", "parse_varies", "run_sweep",
           "MAX_AUTO_CHUNK", "MAX_RUNS", "OUTPUT_HEADERS"]

#: Output key -> Markdown header (with its unit).
OUTPUT_HEADERS: dict[str, str] = {c.key: c.header for c in OUTPUT_COLUMNS}


#: Memory a sweep keeps per run (its row and its outcome, measured: ~9 kB on CPython 3.11, x86-64).
ROW_BYTES = 8_000
#: Most runs of one sweep: their rows stay in memory until the CSV is written, so 500,000 runs take
#: about 4 GB (ROW_BYTES each), and about 1,000 CPU-seconds at ~2 ms a stroke. Split larger studies.
MAX_RUNS = 500_000


def _check_size(n: int, what: str) -> None:
    if n > MAX_RUNS:
        raise ScenarioError(
            f"{what} has {n:,} runs; their rows would take about {_gb(n * ROW_BYTES)} in memory "
            f"({ROW_BYTES // 1000} kB a run): a sweep takes at most {MAX_RUNS:,} runs "
            f"({_gb(MAX_RUNS * ROW_BYTES)}); split it into several sweeps")


def _short(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[:n] + "..."


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:.3g} GB"


#: A sweep that could not run at all (Dask missing or unreachable, a worker that cannot run tasks).
SweepError = RunsError


# ----------------------------------------------------------------------------------------------
# Overrides: --vary parsing and grids
# ----------------------------------------------------------------------------------------------


def parse_vary(text: str) -> tuple[str, list[Any]]:
    """``"canvas.eta=0.2,0.3,0.4"`` -> ``("canvas.eta", [0.2, 0.3, 0.4])``.

    Values are parsed by the key's own parser (thesis units, as ``--set``). A number key also takes
    ``start:stop:count``, ``numpy.linspace(start, stop, count)`` with both ends included
    (``canvas.eta=0.2:0.4:5`` is 0.2, 0.25, 0.3, 0.35, 0.4; values rounded to 15 significant
    digits so decimal steps come out as typed). Unknown keys and unparsable values raise
    ``ScenarioError`` naming the key; allowed ranges are checked per run (a row error), since they
    may depend on other keys.
    """
    if not isinstance(text, str):
        raise ScenarioError(f"a --vary item must be a string 'key=v1,v2,...', not {type(text).__name__}")
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ScenarioError(f"--vary expects key=v1,v2,... or key=start:stop:count, got {text!r}")
    k = key(name)  # unknown keys: ScenarioError with a suggestion
    items = [item.strip() for item in rest.split(",")]
    if not rest.strip() or any(not item for item in items):
        raise ScenarioError(f"--vary {k.name}: empty value in {rest.strip()!r} "
                            "(expected v1,v2,... or start:stop:count)")
    if len(items) == 1 and ":" in items[0]:
        return k.name, _parse_range(k, items[0])
    return k.name, [k.coerce(item, from_text=True) for item in items]


def _parse_range(k: Any, text: str) -> list[Any]:
    import numpy as np

    parts = [p.strip() for p in text.split(":")]
    if len(parts) != 3 or not all(parts):
        raise ScenarioError(f"--vary {k.name}={text}: a range is start:stop:count (e.g. 0.2:0.4:5)")
    if k.kind != "float":
        raise ScenarioError(f"--vary {k.name}={text}: a range start:stop:count needs a number key; "
                            f"{k.name} takes {k.allowed_text()}: list the values instead")
    start, stop = (k.coerce(p, from_text=True) for p in parts[:2])
    digits = parts[2]
    if re.fullmatch("[0-9]{13,}", digits):  # more than any sweep takes; not worth converting
        raise ScenarioError(f"--vary {k.name}={_short(text)}: the count has {len(digits)} digits; "
                            f"a sweep takes at most {MAX_RUNS:,} runs: split it into several sweeps")
    count = int(digits) if re.fullmatch("[0-9]+", digits) else 0
    if count < 1:
        raise ScenarioError(f"--vary {k.name}={text}: the count {parts[2]!r} must be a whole number >= 1")
    _check_size(count, f"--vary {k.name}={text}")
    # 15 significant digits: decimal steps come out as typed (0.1:0.5:3 is 0.1, 0.3, 0.5, not
    # 0.30000000000000004), at most an ulp or so from numpy.linspace
    return [float(f"{v:.15g}") for v in np.linspace(start, stop, count)]


def parse_varies(items: Iterable[str]) -> dict[str, list[Any]]:
    """Several ``--vary`` items -> ``{key: values}`` (in order); a key given twice is an error."""
    out: dict[str, list[Any]] = {}
    for item in items:
        name, values = parse_vary(item)
        if name in out:
            raise ScenarioError(f"--vary {name} is given twice: give all its values in one --vary")
        out[name] = values
    return out


def grid(vary: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Cartesian product of ``{key: values}``, one override dict per run.

    Deterministic order: the first key varies slowest (``itertools.product``), values in the order
    given. ``grid({})`` is ``[{}]`` (one run of the base scenario).
    """
    names = list(vary)
    lists = []
    for name in names:
        values = vary[name]
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise ScenarioError(f"grid: the values of {name} must be a list, not {type(values).__name__}")
        values = list(values)
        if not values:
            raise ScenarioError(f"grid: {name} has no values")
        lists.append(values)
    sizes = " x ".join(f"{n} ({len(v)})" for n, v in zip(names, lists))
    _check_size(math.prod(len(v) for v in lists), f"the grid {sizes}")
    return [dict(zip(names, combo)) for combo in itertools.product(*lists)]


# ----------------------------------------------------------------------------------------------
# The result
# ----------------------------------------------------------------------------------------------


@dataclass
class SweepResult:
    """The rows of a sweep (see the module docstring), and how to write them."""

    rows: list[dict[str, Any]]
    override_keys: list[str]
    output_keys: list[str]
    scenario_name: str = ""
    warnings: list[str] = field(default_factory=list)
    workers: int = 1
    scheduler: str | None = None
    wall_time_s: float = 0.0

    def __repr__(self) -> str:
        where = f"scheduler={self.scheduler!r}" if self.scheduler else f"workers={self.workers}"
        return (f"SweepResult(scenario={self.scenario_name!r}, runs={len(self.rows)}, failed={self.n_failed}, "
                f"vary={self.override_keys}, {where})")

    @property
    def columns(self) -> list[str]:
        """``run``, the override keys, ``status``, ``message``, the output keys (the CSV header)."""
        return ["run", *self.override_keys, "status", "message", *self.output_keys]

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The rows of runs that did not end with a dry brush (status other than ``dry``)."""
        return [r for r in self.rows if r["status"] != "dry"]

    @property
    def n_failed(self) -> int:
        return len(self.failed)

    @property
    def lost(self) -> list[dict[str, Any]]:
        """The rows of runs lost to the infrastructure (status ``lost``: the worker died twice)."""
        return [r for r in self.rows if r["status"] == LOST]

    def __len__(self) -> int:
        return len(self.rows)

    def status_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for r in self.rows:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        return counts

    def to_pandas(self):
        """The rows as a pandas DataFrame, the CSV's columns (:attr:`columns`; the outputs carry their
        unit in their names), ``status`` categorical, None as NaN (pd.NA in ``reached_hard_point``),
        ``attrs["units"]`` the unit of every override key (the thesis's, as given) and output.
        pandas is the optional extra ``pandas``."""
        from .results.frames import require_pandas

        pd = require_pandas()
        df = pd.DataFrame([{c: r.get(c) for c in self.columns} for r in self.rows], columns=self.columns)
        df["status"] = pd.Categorical(df["status"], categories=list(dict.fromkeys(
            [*STATUSES, INVALID, OS_ERROR, ERROR, *df["status"]])))
        for c in self.output_keys:
            if df[c].dtype == object:
                df[c] = df[c].astype("boolean" if c == "reached_hard_point" else float)
        units = {c: key(c).unit for c in self.override_keys if _is_key(c)}
        units.update({c: OUTPUT_COLUMN[c].unit for c in self.output_keys if c in OUTPUT_COLUMN})
        df.attrs.update(units=units, scenario_name=self.scenario_name)
        return df

    # -- files ----------------------------------------------------------------------------------
    def to_csv(self, path: str | Path) -> Path:
        """One row per run, header :attr:`columns`; floats as ``repr`` (exact), None as an empty cell.

        Written to a temporary name and renamed (``results.atomic``): never a half-written file."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        with atomic_open(p, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(self.columns)
            for r in self.rows:
                w.writerow([_csv_cell(r.get(c)) for c in self.columns])
        return p

    def markdown(self) -> str:
        """The table as Markdown: units in the headers, 6 significant digits, the message last."""
        cols = ["run", *self.override_keys, "status", *self.output_keys, "message"]
        header = [self._header(c) for c in cols]
        lines = ["| " + " | ".join(header) + " |",
                 "|" + "|".join("---:" if c not in ("status", "message") else "---" for c in cols) + "|"]
        for r in self.rows:
            lines.append("| " + " | ".join(_md_cell(r.get(c)) for c in cols) + " |")
        return "\n".join(lines) + "\n"

    def to_markdown(self, path: str | Path) -> Path:
        """Write :meth:`markdown` (with a title line) to ``path``."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        title = f"# Sweep of {self.scenario_name}\n\n" if self.scenario_name else "# Sweep\n\n"
        counts = ", ".join(f"{n} {s}" for s, n in self.status_counts().items())
        atomic_write(p, f"{title}{len(self.rows)} runs: {counts}.\n\n{self.markdown()}")
        return p

    def summary(self) -> str:
        """A few lines for a long sweep: the status counts and each output's range over the dry runs."""
        counts = ", ".join(f"{n} {s}" for s, n in self.status_counts().items()) or "no runs"
        lines = [f"{len(self.rows)} runs of {self.scenario_name or 'the scenario'}: {counts}"]
        for k in self.override_keys:
            vals = [r[k] for r in self.rows if r.get(k) is not None]
            distinct = list(dict.fromkeys(map(_md_cell, vals)))
            shown = ", ".join(distinct) if len(distinct) <= 4 else f"{distinct[0]} .. {distinct[-1]}"
            lines.append(f"  {self._header(k)}: {len(distinct)} values ({shown})")
        ok = [r for r in self.rows if r["status"] == "dry"]
        if not ok:
            lines.append("  no run ended with a dry brush")
            return "\n".join(lines)
        width = max(len(self._header(k)) for k in self.output_keys)
        lines.append(f"  over the {len(ok)} dry runs (min .. max):")
        for k in self.output_keys:
            vals = [r[k] for r in ok if r.get(k) is not None]
            if not vals:
                text = "-"
            elif all(isinstance(v, bool) for v in vals):
                text = f"{sum(vals)} of {len(vals)} yes"
            else:
                text = f"{_md_cell(min(vals))} .. {_md_cell(max(vals))}"
            lines.append(f"    {self._header(k).ljust(width)}  {text}")
        return "\n".join(lines)

    @staticmethod
    def _header(column: str) -> str:
        if column in OUTPUT_HEADERS:
            return OUTPUT_HEADERS[column]
        try:
            unit = key(column).unit
        except ScenarioError:
            return column
        return f"{column} ({unit})" if unit else column


def _is_key(name: str) -> bool:
    try:
        key(name)
    except ScenarioError:
        return False
    return True


def _csv_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(float(value)) if math.isfinite(value) else ""  # float(): no "np.float64(...)"
    return str(value)


def _md_cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value).replace("|", "\\|")


def _plain(value: Any) -> Any:
    """NumPy scalars -> Python scalars (an override value as given, e.g. from numpy.linspace)."""
    item = getattr(value, "item", None)
    if item is not None and type(value).__module__ == "numpy" and getattr(value, "ndim", 1) == 0:
        return item()
    return value


# ----------------------------------------------------------------------------------------------
# The task (runs in a worker process, a Dask worker, or here) and run_sweep
# ----------------------------------------------------------------------------------------------


@lru_cache(maxsize=8)
def _base_scenario(toml_text: str) -> Scenario:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the caller saw the base scenario's own warnings already
        return Scenario.from_toml_text(toml_text, source="<sweep base scenario>")


def _sweep_run(base_toml: str, overrides: Mapping[str, Any]) -> RunOutcome:
    """One run of the sweep: only plain data goes in and out (no paths of the caller's machine, no
    series), so it runs anywhere the package is installed."""
    from .batch import run_outputs  # run_one(..., keep_result=False), outputs only, packed from the base

    return run_outputs(_base_scenario(base_toml), overrides)


def _sweep_runs(base_toml: str, many: Sequence[Mapping[str, Any]]) -> list[RunOutcome]:
    """A chunk of the sweep's runs at once (the same outcomes as ``_sweep_run`` one by one), its
    outputs-only runs in one call into C."""
    from .batch import run_outputs_many

    return run_outputs_many(_base_scenario(base_toml), many)


def _lost(overrides: Mapping[str, Any], message: str) -> RunOutcome:
    return RunOutcome(LOST, message)


def _flatten(overrides: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Nested or dotted overrides as canonical key names; unknown keys raise (the same for every run)."""
    try:
        flat = flatten_overrides(overrides)
    except ScenarioError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return {key(k).name: v for k, v in flat.items()}


def run_sweep(base: Scenario, overrides: Sequence[Mapping[str, Any]], workers: int | None = None,
              scheduler: Any = None, progress: bool = True, chunksize: int | None = None) -> SweepResult:
    """Run ``base.with_overrides(o)`` for every ``o`` in ``overrides``; rows in input order.

    ``workers``: processes (None: the usable cores, capped at the runs; 1: in this process).
    ``scheduler``: a Dask scheduler address (``"tcp://host:8786"``) or a ``dask.distributed.Client``;
    then the runs go to the cluster and ``workers`` is ignored. ``chunksize``: runs per task (None: automatic).
    Unknown override keys raise ``ScenarioError`` before anything runs; a bad value, or a run that
    fails, is a row with its error (see the module docstring).
    """
    if not isinstance(base, Scenario):
        raise TypeError(f"run_sweep: base must be a Scenario, not {type(base).__name__}")
    if isinstance(overrides, Mapping):
        raise ScenarioError("run_sweep: overrides is a list of override dicts (use grid({...}) for a grid)")
    _check_size(len(overrides), "run_sweep: overrides")
    flat = [_flatten(o, f"run {i}") for i, o in enumerate(overrides)]
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ScenarioError(f"run_sweep: workers = {workers!r} must be a whole number >= 1 (or None)")
    if chunksize is not None and (isinstance(chunksize, bool) or not isinstance(chunksize, int)
                                  or chunksize < 1):
        raise ScenarioError(f"run_sweep: chunksize = {chunksize!r} must be a whole number >= 1 (or None)")
    override_keys = list(dict.fromkeys(k for o in flat for k in o))
    t0 = time.perf_counter()
    toml = base.to_toml()
    task = Batched(partial(_sweep_run, toml), partial(_sweep_runs, toml))  # a chunk: one call into C
    mapped = map_runs(task, flat, workers=workers, scheduler=scheduler, progress=progress, chunksize=chunksize,
                      desc="sweep", lost=_lost, reemit=False)
    wall = time.perf_counter() - t0
    outcomes: list[RunOutcome] = mapped.values

    output_keys = list(OUTPUT_KEYS)
    for outcome in outcomes:
        for k in outcome.outputs:
            if k not in output_keys:
                output_keys.append(k)
    rows = []
    for index, (outcome, o) in enumerate(zip(outcomes, flat)):
        row: dict[str, Any] = {"run": index}
        row.update({k: _plain(o.get(k)) for k in override_keys})
        row["status"] = outcome.status
        row["message"] = outcome.message
        row.update({k: outcome.outputs.get(k) for k in output_keys})
        rows.append(row)
    texts = list(dict.fromkeys([*(w for outcome in outcomes for w in outcome.warnings), *mapped.warnings]))
    reemit_warnings(texts, stacklevel=3)
    return SweepResult(rows=rows, override_keys=override_keys, output_keys=output_keys,
                       scenario_name=base.name, warnings=[t for _, t in texts], workers=mapped.workers,
                       scheduler=mapped.scheduler, wall_time_s=wall)
