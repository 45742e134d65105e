"""The ``vangogh`` command.

    vangogh generate [--out DIR] [--check]        regenerate generated/ (or only compare: exit 1 if stale)
    vangogh presets [NAME] [--keys]               list presets, print one as TOML, or list every key
    vangogh simulate [SCENARIO.toml] [--preset NAME] [--set key=value]... [--out DIR] [--plot] [--json]
    vangogh sweep [SCENARIO.toml] [--preset NAME] --vary key=v1,v2 [--vary ...] [--workers N] [--scheduler ADDR]
    vangogh reproduce [--out DIR]                 the thesis's chapter-5 report (make demo)

Exit codes: 0 success; 1 a run or build that could not finish (a partial result is still written to
``--out``), an output that could not be written, or a sweep that lost runs to the infrastructure (a
worker process that died twice running them); 2 bad input (unknown preset or key, impossible value,
malformed TOML, bad options, an ``--out`` that cannot take files: checked before the work starts);
130 / 143 stopped by SIGINT / SIGTERM (every worker is stopped first; nothing half-written is left).
Files are written to temporary names and renamed, a run's folder as a whole (``results.atomic``).
Errors are one line ``vangogh: error: ...`` on stderr, warnings one line ``vangogh: warning: ...``
each; never a traceback (set VANGOGH_DEBUG=1 to see one for an internal error).

stdout carries what a command produces (tables, JSON, TOML, the report's summary); what it does on
the way (the files a sweep wrote; at debug level the scenario, solver statistics and files a run wrote)
goes to the ``vangogh_codegen`` logger, shown on stderr:
``-q`` silences it and the progress bars, ``-v`` adds debug lines. Progress bars show only on a
terminal.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import logging
import os
import signal
import sys
import warnings
from pathlib import Path
from typing import Any, Iterator, Sequence

from vangogh_codegen.paths import generated_dir
from vangogh_codegen.scenario import KEYS, Scenario, ScenarioError, key_rows

PROG = "vangogh"
log = logging.getLogger("vangogh_codegen")

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


class _UsageError(Exception):
    """Bad command-line usage (exit 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as one line instead of usage + message + exit."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{message} (see '{self.prog} --help')")


#: a word of a message longer than this is shortened (a long value is not echoed whole)
LONG_WORD = 200


class _SubParser(_Parser):
    """A subcommand's parser: it also takes -q/-v (not overriding the command's when absent)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        _verbosity_arguments(self, argparse.SUPPRESS)


@contextlib.contextmanager
def _logging_to_stderr(verbosity: int) -> Iterator[None]:
    """The ``vangogh_codegen`` logger's records as plain lines on stderr: INFO and up by default,
    WARNING and up with -q, DEBUG and up with -v."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    level = {-1: logging.WARNING, 0: logging.INFO, 1: logging.DEBUG}[verbosity]
    old_level, old_propagate = log.level, log.propagate
    log.addHandler(handler)
    log.setLevel(level)
    log.propagate = False
    try:
        yield
    finally:
        log.removeHandler(handler)
        log.setLevel(old_level)
        log.propagate = old_propagate


def _one_line(text: str) -> str:
    return " ".join(w if len(w) <= LONG_WORD else f"{w[:LONG_WORD - 40]}...({len(w)} characters)"
                    for w in str(text).split())


def _error(message: str) -> None:
    print(f"{PROG}: error: {_one_line(message)}", file=sys.stderr)


@contextlib.contextmanager
def _warnings_to_stderr() -> Iterator[None]:
    """Every warning raised inside becomes one ``vangogh: warning: ...`` line (each message once)."""
    seen: set[str] = set()

    def show(message: Any, category: type, filename: str, lineno: int, file: Any = None,
             line: Any = None) -> None:
        text = _one_line(str(message))
        if text not in seen:
            seen.add(text)
            print(f"{PROG}: warning: {text}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = show
        yield


# ----------------------------------------------------------------------------------------------
# generate
# ----------------------------------------------------------------------------------------------


def _load_pipeline() -> Any:
    try:
        return importlib.import_module("vangogh_codegen.codegen.pipeline")
    except ImportError as exc:
        raise _Unavailable(f"the code generator is not available ({exc})") from None


class _Unavailable(Exception):
    """A part of the package could not be imported (exit 1)."""


def _cmd_generate(args: argparse.Namespace) -> int:
    pipeline = _load_pipeline()
    out = Path(args.out) if args.out else generated_dir()  # the tree the runtime loads
    if args.check:
        diff = pipeline.check(out)
        if diff:
            sys.stdout.write(diff if diff.endswith("\n") else diff + "\n")
            _error(f"{out} is out of date; run '{PROG} generate"
                   f"{'' if args.out is None else ' --out ' + str(out)}' (make generate) to update it")
            return EXIT_FAILED
        print(f"{out} is up to date")
        return EXIT_OK
    written = pipeline.generate(out)
    count = f"{len(written)} files" if isinstance(written, (list, tuple)) else "the generated tree"
    print(f"wrote {count} to {out}")
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# presets
# ----------------------------------------------------------------------------------------------


def _table(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    out = []
    for r in [header, ["-" * w for w in widths], *rows]:
        out.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    return "\n".join(out)


def _cmd_presets(args: argparse.Namespace) -> int:
    if args.keys:
        rows = [[r["key"], r["unit"], r["default"], r["allowed"], r["studied"] or "-", r["doc"]]
                for r in key_rows()]
        print(_table(rows, ["key", "unit", "default", "allowed", "studied", "doc"]))
        print(f"\n{len(KEYS)} keys. Values are in the thesis's units; 'studied' is the range the thesis "
              "studied (outside it: a warning).")
        return EXIT_OK
    if args.name:
        sys.stdout.write(Scenario.preset(args.name).to_toml())
        return EXIT_OK
    presets = Scenario.presets()
    print(_table([[n, d] for n, d in presets.items()], ["preset", "description"]))
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# simulate
# ----------------------------------------------------------------------------------------------


def _parse_sets(items: Sequence[str]) -> dict[str, str]:
    """``--set key=value`` items -> {key: text}; a key given twice warns (one line): the last one wins."""
    from vangogh_codegen.scenario.text import shorten

    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise _UsageError(f"--set expects key=value, got {shorten(repr(item))} (see '{PROG} presets --keys')")
        name = name.strip()
        if name in out and out[name] != value.strip():
            warnings.warn(f"--set {shorten(name)} is given more than once: the last one wins "
                          f"({shorten(value.strip())} replaces {shorten(out[name])})", stacklevel=2)
        out[name] = value.strip()
    return out


def _scenario_from_args(args: argparse.Namespace) -> Scenario:
    overrides = _parse_sets(args.set or [])
    if args.scenario and args.preset:
        raise _UsageError("give either a scenario file or --preset NAME, not both")
    if args.scenario:
        scenario = Scenario.from_toml(args.scenario)
    elif args.preset:
        scenario = Scenario.preset(args.preset)
    else:
        raise _no_scenario(args)
    return scenario.with_overrides(overrides) if overrides else scenario


def _no_scenario(args: argparse.Namespace) -> _UsageError:
    return _UsageError(f"{args.command} needs a scenario: give SCENARIO.toml or --preset NAME (see '{PROG} presets')")


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _human(scenario: Scenario, result: Any) -> str:
    rows = [["scenario", scenario.name], ["status", str(getattr(result, "status", "?"))]]
    message = getattr(result, "report_message", None) or getattr(result, "message", "")
    if message:
        rows.append(["message", _one_line(message)])
    outputs = getattr(result, "outputs", {}) or {}
    rows += [[str(k), _fmt(v)] for k, v in outputs.items() if k != "events"]
    if outputs.get("events"):
        rows.append(["events", " > ".join(f"{e['phase']} {e['t']:.4f} s" for e in outputs["events"][1:])])
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def _progress(args: argparse.Namespace) -> bool:
    """Progress bars: not with --no-progress or -q, and only when stderr is a terminal."""
    return not args.no_progress and args.verbosity >= 0 and sys.stderr.isatty()


def _print_result(args: argparse.Namespace, scenario: Scenario, result: Any) -> None:
    if args.json:
        print(json.dumps(result.to_json_dict(), default=_json_default))
    else:
        print(_human(scenario, result))


def _plot(result: Any, out: Path) -> None:
    try:
        from vangogh_codegen.report import plot_run
    except ImportError as exc:
        warnings.warn(f"--plot: plotting is not available ({exc})", stacklevel=2)
        return
    try:
        plot_run(result, out)
    except OSError:
        raise
    except Exception as exc:  # the run's files are still written
        warnings.warn(f"--plot: the figures could not be drawn ({type(exc).__name__}: {_one_line(str(exc))})",
                      stacklevel=2)


def _cmd_simulate(args: argparse.Namespace) -> int:
    scenario = _scenario_from_args(args)
    if args.plot and args.out is None:
        raise _UsageError("--plot needs --out DIR (the figures are written there)")
    try:
        import vangogh_codegen

        simulate = vangogh_codegen.simulate
    except (ImportError, AttributeError) as exc:
        raise _Unavailable(f"the simulator is not available ({exc})") from None
    from vangogh_codegen.runtime.errors import SimulationError

    out = _checked_out(args.out) if args.out is not None else None  # before the run: a bad --out costs nothing
    log.debug("simulating %s", scenario.name)
    try:
        result = simulate(scenario)
    except SimulationError as exc:
        partial = getattr(exc, "result", None)
        where = ""
        if partial is not None:
            _print_result(args, scenario, partial)
            if out is not None:
                _write_run(partial, out, plot=False)
                where = f"; the partial result is in {out}"
        _error(f"{scenario.name}: the run could not finish: {exc}{where}")
        return EXIT_FAILED
    if log.isEnabledFor(logging.DEBUG):
        stats = ", ".join(f"{k}={v}" for k, v in getattr(result, "stats", {}).items())
        log.debug("%s: %s (%s)", scenario.name, result.status, stats)
    _print_result(args, scenario, result)  # first: what was computed is shown even if --out fails
    if out is not None:
        _write_run(result, out, plot=args.plot)
        log.debug("wrote timeseries.csv, outputs.json, events.csv, stats.json into %s", out)
    if not getattr(result, "ok", True):
        where = f"; the result is in {out}" if out is not None else ""
        _error(f"{scenario.name}: the run did not finish (status {result.status}): "
               f"{getattr(result, 'message', '')}{where}")
        return EXIT_FAILED
    return EXIT_OK


class _OutputFailed(Exception):
    """Writing the output failed (exit 1); the message names the path and the cause."""


def _checked_out(path: str, what: str = "--out") -> Path:
    """``path`` as a folder that takes files, checked before the work (bad --out: exit 2)."""
    from vangogh_codegen.results.atomic import OutputError, check_output_dir

    try:
        return check_output_dir(path, what)
    except OutputError as exc:
        raise _UsageError(str(exc)) from None


def _write_failed(out: Path, exc: OSError, kept: str = "") -> _OutputFailed:
    cause = exc.strerror or str(exc) or type(exc).__name__
    return _OutputFailed(f"cannot write into {out}: {cause}; its earlier files are unchanged{kept}")


#: The figures ``--plot`` writes beside a run's files (report.plots.FIGURES), as a pattern.
RUN_FIGURES = "fig_*.png"


def _write_run(result: Any, out: Path, plot: bool) -> None:
    """The run's files into ``out`` as a whole (``SimulationResult.write``), then its figures
    (``--plot``) as a whole; an earlier run's figures go when this run has none."""
    from vangogh_codegen.results.atomic import staged_folder

    try:
        result.write(out)
        with staged_folder(out, owned=(RUN_FIGURES,)) as staged:
            if plot:
                _plot(result, staged)
    except OSError as exc:
        raise _write_failed(out, exc) from None


# ----------------------------------------------------------------------------------------------
# sweep
# ----------------------------------------------------------------------------------------------

SWEEP_TABLE_ROWS = 30  # longer sweeps print a summary instead of the table


def _cmd_sweep(args: argparse.Namespace) -> int:
    from vangogh_codegen import sweep

    if not args.scenario and not args.preset:
        raise _no_scenario(args)
    if args.workers is not None and args.workers < 1:
        raise _UsageError(f"--workers {args.workers}: give a whole number >= 1")
    if args.workers is not None and args.scheduler:
        raise _UsageError("give --workers or --scheduler, not both (on Dask the cluster sets the workers)")
    vary = sweep.parse_varies(args.vary)  # ScenarioError (unknown key, bad value): exit 2
    scenario = _scenario_from_args(args)
    runs = sweep.grid(vary)  # a grid too large for memory: ScenarioError, exit 2
    out = _checked_out(args.out)  # before the runs, not after
    try:
        result = sweep.run_sweep(scenario, runs, workers=args.workers, scheduler=args.scheduler,
                                 progress=_progress(args))
    except sweep.SchedulerAddressError as exc:
        raise _UsageError(f"--scheduler: {exc}") from None
    csv_path, md_path = _write_sweep(result, out)
    where = f"on {result.scheduler}" if result.scheduler else f"{result.workers} worker(s)"
    if args.json:
        print(json.dumps(_sweep_json(result), default=_json_default, allow_nan=False))
    else:
        if len(result.rows) <= SWEEP_TABLE_ROWS:
            sys.stdout.write(result.markdown())
        else:
            print(result.summary())
        print(f"{result.n_failed} of {len(result.rows)} runs failed ({where}, {result.wall_time_s:.2f} s)")
    log.info("wrote %s and %s", csv_path, md_path)
    lost = result.lost
    if lost:
        _error(f"{len(lost)} of {len(result.rows)} runs were lost to the infrastructure (their worker process "
               f"died twice; first: run {lost[0]['run']}: {lost[0]['message']}); their rows in {csv_path} "
               "have status 'lost'")
        return EXIT_FAILED
    return EXIT_OK


def _sweep_json(result: Any) -> dict[str, Any]:
    """``sweep --json``: the sweep's facts and its rows (the CSV's columns; None where undefined)."""
    return {"scenario_name": result.scenario_name, "runs": len(result.rows), "failed": result.n_failed,
            "status_counts": result.status_counts(), "workers": result.workers, "scheduler": result.scheduler,
            "wall_time_s": result.wall_time_s, "columns": result.columns,
            "rows": [{c: r.get(c) for c in result.columns} for r in result.rows]}


SWEEP_FILES = ("sweep.csv", "sweep.md")


def _write_sweep(result: Any, out: Path) -> tuple[Path, Path]:
    """sweep.csv and sweep.md into ``out`` as a whole; if that fails, the rows go to a temporary folder."""
    import tempfile

    from vangogh_codegen.results.atomic import staged_folder

    def write(folder: Path) -> None:
        with staged_folder(folder, owned=SWEEP_FILES) as staged:
            result.to_csv(staged / SWEEP_FILES[0])
            result.to_markdown(staged / SWEEP_FILES[1])

    try:
        write(out)
    except OSError as exc:
        kept = ""
        try:  # what was computed is kept
            spare = Path(tempfile.mkdtemp(prefix="vangogh-sweep-"))
            write(spare / "sweep")
            kept = f"; the {len(result.rows)} rows are kept in {spare / 'sweep' / SWEEP_FILES[0]}"
        except OSError:
            pass
        raise _write_failed(out, exc, kept) from None
    return out / SWEEP_FILES[0], out / SWEEP_FILES[1]


# ----------------------------------------------------------------------------------------------
# reproduce
# ----------------------------------------------------------------------------------------------


def _cmd_reproduce(args: argparse.Namespace) -> int:
    try:
        from vangogh_codegen.studies import thesis
    except ImportError as exc:
        raise _Unavailable(f"the report is not available ({exc})") from None
    out = _checked_out(args.out)
    command = f"{PROG} reproduce --out {args.out}" + (" --no-progress" if args.no_progress else "")
    try:
        summary = thesis.reproduce(out, progress=_progress(args), command=command)
    except OSError as exc:  # the folder cannot be written (permissions, disk full, ...)
        _error(f"cannot write the report into {out}: {exc.strerror or exc}"
               + (f" ({exc.filename})" if getattr(exc, "filename", None) else ""))
        return EXIT_FAILED
    print(f"report: {summary.report}")
    print(summary.line())
    if summary.failed:
        names = ", ".join(summary.failed[:3]) + (", ..." if len(summary.failed) > 3 else "")
        _error(f"{len(summary.failed)} of {summary.runs} runs could not run ({names}; first: "
               f"{summary.first_failure}); the report notes each one: {summary.report}")
        return EXIT_FAILED
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# parser and main
# ----------------------------------------------------------------------------------------------


def _scenario_arguments(p: argparse.ArgumentParser, set_help: str) -> None:
    """The base scenario's arguments (what _scenario_from_args reads): a file, or --preset, and --set."""
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.toml", help="scenario file")
    p.add_argument("--preset", metavar="NAME", help="a bundled preset (see 'vangogh presets')")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help=set_help)


def _verbosity_arguments(p: argparse.ArgumentParser, default: Any) -> None:
    """-q/-v, on the command and on every subcommand (``vangogh -q sweep ...`` or ``vangogh sweep -q``)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=-1, default=default,
                   help="only the results, warnings and errors (no info lines, no progress bars)")
    g.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=1, default=default,
                   help="also debug lines (scenario, solver statistics, libraries)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Code generation and hybrid contact simulation for the "
                     "Van Gogh 2-DOF painting robot.")
    from vangogh_codegen import __version__

    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    _verbosity_arguments(parser, 0)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_SubParser)

    p = sub.add_parser("generate", help="regenerate the generated/ tree (or check it is fresh)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: the repository's generated/)")
    p.add_argument("--check", action="store_true",
                   help="only compare: print the unified diff and exit 1 when the tree is stale")
    p.set_defaults(func=_cmd_generate)

    p = sub.add_parser("presets", help="list the presets, print one, or list every scenario key")
    p.add_argument("name", nargs="?", metavar="NAME", help="print this preset as TOML")
    p.add_argument("--keys", action="store_true",
                   help="list every scenario key with its unit, default, allowed range and doc")
    p.set_defaults(func=_cmd_presets)

    p = sub.add_parser("simulate", help="simulate one brushstroke")
    _scenario_arguments(p, "override a key, in the thesis's units (repeatable), e.g. --set canvas.eta=0.3")
    p.add_argument("--out", metavar="DIR", help="write timeseries.csv, outputs.json, events.csv here")
    p.add_argument("--plot", action="store_true", help="also write the figures into --out")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("sweep", help="run a scenario over a list or grid of overrides, on all cores or on Dask")
    _scenario_arguments(p, "override a key of the base scenario, in the thesis's units (repeatable)")
    p.add_argument("--vary", action="append", required=True, metavar="KEY=V1,V2,...",
                   help="values of a key, thesis units: a list (canvas.eta=0.2,0.3,0.4) or a range "
                        "start:stop:count (canvas.eta=0.2:0.4:5, numpy.linspace, both ends included); "
                        "several --vary make a grid (the first varies slowest)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (default: all cores; 1 runs in this process)")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="run on a Dask cluster, e.g. tcp://host:8786 (pip install 'vangogh-codegen[distributed]')")
    p.add_argument("--out", default="out/sweep", metavar="DIR",
                   help="write sweep.csv and sweep.md here (default: out/sweep)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (the sweep and its rows) instead of the table")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("reproduce", help="simulate the thesis's chapter-5 runs and write the report "
                       "(REPORT.md, figures, outputs.csv, runs/)")
    p.add_argument("--out", metavar="DIR", default="out/report", help="output folder (default: out/report)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars on stderr")
    p.set_defaults(func=_cmd_reproduce)

    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``vangogh`` command; returns the exit code."""
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
    except _UsageError as exc:
        _error(str(exc))
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_BAD_INPUT
    from vangogh_codegen.runtime.errors import BuildError, SimulationError, VangoghError

    from vangogh_codegen.pool import signals_as_interrupts

    with _warnings_to_stderr(), _logging_to_stderr(args.verbosity), signals_as_interrupts():
        try:
            return int(args.func(args))
        except (ScenarioError, _UsageError) as exc:
            _error(str(exc))
            return EXIT_BAD_INPUT
        except (BuildError, SimulationError, VangoghError, _Unavailable, _OutputFailed) as exc:
            _error(str(exc))
            return EXIT_FAILED
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP (pool.Interrupted): workers are stopped
            signum = getattr(exc, "signum", signal.SIGINT)
            _error(f"interrupted ({signal.Signals(signum).name}); nothing more was written")
            return 128 + int(signum)
        except BrokenPipeError:  # e.g. `vangogh presets --keys | head`
            return EXIT_OK
        except Exception as exc:  # never a traceback for the user
            if os.environ.get("VANGOGH_DEBUG"):
                raise
            _error(f"internal error: {type(exc).__name__}: {exc} (set VANGOGH_DEBUG=1 for the traceback)")
            return EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
