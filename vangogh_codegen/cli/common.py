"""What every ``vangogh`` command shares: the one-line error parser, logging and warnings on stderr, the
exit codes, the scenario arguments (a file, ``--preset``, ``--set``), printing a run (a table or JSON) and
writing it (``--out`` checked before the work, a run's folder written as a whole).

A command module (``cli/commands.py``, ``cli/<name>.py``) imports this one and has ``register(sub)``; the
list of command modules is ``cli.COMMANDS``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import logging
import sys
import warnings
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from vangogh_codegen.scenario import Scenario

PROG = "vangogh"
log = logging.getLogger("vangogh_codegen")

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """Bad command-line usage (exit 2)."""


class Parser(argparse.ArgumentParser):
    """argparse that reports errors as one line instead of usage + message + exit."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{message} (see '{self.prog} --help')")


#: a word of a message longer than this is shortened (a long value is not echoed whole)
LONG_WORD = 200


class SubParser(Parser):
    """A subcommand's parser: it also takes -q/-v (not overriding the command's when absent)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        verbosity_arguments(self, argparse.SUPPRESS)


@contextlib.contextmanager
def logging_to_stderr(verbosity: int) -> Iterator[None]:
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


def one_line(text: str) -> str:
    return " ".join(w if len(w) <= LONG_WORD else f"{w[:LONG_WORD - 40]}...({len(w)} characters)"
                    for w in str(text).split())


def error(message: str) -> None:
    print(f"{PROG}: error: {one_line(message)}", file=sys.stderr)


@contextlib.contextmanager
def warnings_to_stderr() -> Iterator[None]:
    """Every warning raised inside becomes one ``vangogh: warning: ...`` line (each message once)."""
    seen: set[str] = set()

    def show(message: Any, category: type, filename: str, lineno: int, file: Any = None,
             line: Any = None) -> None:
        text = one_line(str(message))
        if text not in seen:
            seen.add(text)
            print(f"{PROG}: warning: {text}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = show
        yield


def load_pipeline() -> Any:
    try:
        return importlib.import_module("vangogh_codegen.codegen.pipeline")
    except ImportError as exc:
        raise Unavailable(f"the code generator is not available ({exc})") from None


class Unavailable(Exception):
    """A part of the package could not be imported (exit 1)."""


def table(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    out = []
    for r in [header, ["-" * w for w in widths], *rows]:
        out.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    return "\n".join(out)



def parse_sets(items: Sequence[str]) -> dict[str, str]:
    """``--set key=value`` items -> {key: text}; a key given twice warns (one line): the last one wins."""
    from vangogh_codegen.scenario.text import shorten

    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--set expects key=value, got {shorten(repr(item))} (see '{PROG} presets --keys')")
        name = name.strip()
        if name in out and out[name] != value.strip():
            warnings.warn(f"--set {shorten(name)} is given more than once: the last one wins "
                          f"({shorten(value.strip())} replaces {shorten(out[name])})", stacklevel=2)
        out[name] = value.strip()
    return out


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    overrides = parse_sets(args.set or [])
    if args.scenario and args.preset:
        raise UsageError("give either a scenario file or --preset NAME, not both")
    if args.scenario:
        scenario = Scenario.from_toml(args.scenario)
    elif args.preset:
        scenario = Scenario.preset(args.preset)
    else:
        raise no_scenario(args)
    return scenario.with_overrides(overrides) if overrides else scenario


def no_scenario(args: argparse.Namespace) -> UsageError:
    return UsageError(f"{args.command} needs a scenario: give SCENARIO.toml or --preset NAME (see '{PROG} presets')")


def fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def human(scenario: Scenario, result: Any) -> str:
    rows = [["scenario", scenario.name], ["status", str(getattr(result, "status", "?"))]]
    message = getattr(result, "report_message", None) or getattr(result, "message", "")
    if message:
        rows.append(["message", one_line(message)])
    outputs = getattr(result, "outputs", {}) or {}
    rows += [[str(k), fmt(v)] for k, v in outputs.items() if k != "events"]
    if outputs.get("events"):
        rows.append(["events", " > ".join(f"{e['phase']} {e['t']:.4f} s" for e in outputs["events"][1:])])
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


def json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def progress(args: argparse.Namespace) -> bool:
    """Progress bars: not with --no-progress or -q, and only when stderr is a terminal."""
    return not args.no_progress and args.verbosity >= 0 and sys.stderr.isatty()


def print_result(args: argparse.Namespace, scenario: Scenario, result: Any) -> None:
    if args.json:
        print(json.dumps(result.to_json_dict(), default=json_default))
    else:
        print(human(scenario, result))


def plot_figures(result: Any, out: Path) -> None:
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
        warnings.warn(f"--plot: the figures could not be drawn ({type(exc).__name__}: {one_line(str(exc))})",
                      stacklevel=2)


class OutputFailed(Exception):
    """Writing the output failed (exit 1); the message names the path and the cause."""


def checked_out(path: str, what: str = "--out") -> Path:
    """``path`` as a folder that takes files, checked before the work (bad --out: exit 2)."""
    from vangogh_codegen.results.atomic import OutputError, check_output_dir

    try:
        return check_output_dir(path, what)
    except OutputError as exc:
        raise UsageError(str(exc)) from None


def write_failed(out: Path, exc: OSError, kept: str = "") -> OutputFailed:
    cause = exc.strerror or str(exc) or type(exc).__name__
    return OutputFailed(f"cannot write into {out}: {cause}; its earlier files are unchanged{kept}")


#: The figures ``--plot`` writes beside a run's files (report.plots.FIGURES), as a pattern.
RUN_FIGURES = "fig_*.png"


def write_run(result: Any, out: Path, plot: bool) -> None:
    """The run's files into ``out`` as a whole (``SimulationResult.write``), then its figures
    (``--plot``) as a whole; an earlier run's figures go when this run has none."""
    from vangogh_codegen.results.atomic import staged_folder

    try:
        result.write(out)
        with staged_folder(out, owned=(RUN_FIGURES,)) as staged:
            if plot:
                plot_figures(result, staged)
    except OSError as exc:
        raise write_failed(out, exc) from None


def scenario_arguments(p: argparse.ArgumentParser, set_help: str) -> None:
    """The base scenario's arguments (what scenario_from_args reads): a file, or --preset, and --set."""
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.toml", help="scenario file")
    p.add_argument("--preset", metavar="NAME", help="a bundled preset (see 'vangogh presets')")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help=set_help)


def verbosity_arguments(p: argparse.ArgumentParser, default: Any) -> None:
    """-q/-v, on the command and on every subcommand (``vangogh -q sweep ...`` or ``vangogh sweep -q``)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=-1, default=default,
                   help="only the results, warnings and errors (no info lines, no progress bars)")
    g.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=1, default=default,
                   help="also debug lines (scenario, solver statistics, libraries)")




def report_run(args: argparse.Namespace, scenario: Scenario, produce: Callable[[], Any], what: str = "run",
               doing: str = "simulating") -> int:
    """Run ``produce()`` (a ``SimulationResult``, or ``SimulationError`` with the partial result), print it
    (``--json`` or a table), write it into ``--out`` (checked before the work; ``--plot``'s figures too)
    and return the exit code: 0 for a finished run, 1 for one that could not finish (its partial result
    is still printed and written)."""
    from vangogh_codegen.runtime.errors import SimulationError

    plot_it = bool(getattr(args, "plot", False))
    if plot_it and args.out is None:
        raise UsageError("--plot needs --out DIR (the figures are written there)")
    out = checked_out(args.out) if args.out is not None else None  # before the run: a bad --out costs nothing
    log.debug("%s %s", doing, scenario.name)
    try:
        result = produce()
    except SimulationError as exc:
        partial = getattr(exc, "result", None)
        where = ""
        if partial is not None:
            print_result(args, scenario, partial)
            if out is not None:
                write_run(partial, out, plot=False)
                where = f"; the partial result is in {out}"
        error(f"{scenario.name}: the {what} could not finish: {exc}{where}")
        return EXIT_FAILED
    if log.isEnabledFor(logging.DEBUG):
        stats = ", ".join(f"{k}={v}" for k, v in getattr(result, "stats", {}).items())
        log.debug("%s: %s (%s)", scenario.name, result.status, stats)
    print_result(args, scenario, result)  # first: what was computed is shown even if --out fails
    if out is not None:
        write_run(result, out, plot=plot_it)
        log.debug("wrote timeseries.csv, outputs.json, events.csv, stats.json into %s", out)
    if not getattr(result, "ok", True):
        where = f"; the result is in {out}" if out is not None else ""
        error(f"{scenario.name}: the {what} did not finish (status {result.status}): "
              f"{getattr(result, 'message', '')}{where}")
        return EXIT_FAILED
    return EXIT_OK
