"""The ``vangogh`` command.

    vangogh generate [--out DIR] [--check]        regenerate generated/ (or only compare: exit 1 if stale)
    vangogh presets [NAME] [--keys]               list presets, print one as TOML, or list every key
    vangogh simulate [SCENARIO.toml] [--preset NAME] [--set key=value]... [--out DIR] [--plot] [--json]
    vangogh sweep [SCENARIO.toml] [--preset NAME] --vary key=v1,v2 [--vary ...] [--workers N] [--scheduler ADDR]
    vangogh reproduce [--out DIR]                 the thesis's chapter-5 report (make demo)
    vangogh optimize [SCENARIO.toml] [--preset NAME] [--set ...] [--out DIR] [--json]   the most uniform stroke (IPOPT), replayed
    vangogh paint DRAWING [--out DIR] [--workers N]   paint a drawing: canvas.png, strokes.csv, painting.gif
    vangogh sil [SCENARIO.toml] [--preset NAME] [--set ...] [--rate HZ] [--out DIR] [--json]
                                                  one stroke with the C controller library in the loop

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

Every command is a module with ``register(sub)``, listed in ``COMMANDS`` (``cli/commands.py`` holds the
core ones); what they share is ``cli/common.py``.
"""

from __future__ import annotations

import os
import signal
import sys
from typing import Sequence

from vangogh_codegen.scenario import ScenarioError

from . import commands, optimize, paint, sil
from .common import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, PROG, OutputFailed, Parser, SubParser, Unavailable,
                     UsageError, error, logging_to_stderr, progress, scenario_from_args, verbosity_arguments,
                     warnings_to_stderr)

#: THE command modules, in the order ``vangogh --help`` lists them
COMMANDS = (commands, optimize, paint, sil)

__all__ = ["COMMANDS", "build_parser", "main", "progress", "scenario_from_args", "UsageError"]


def build_parser() -> Parser:
    parser = Parser(prog=PROG, description="Code generation and hybrid contact simulation for the "
                    "Van Gogh 2-DOF painting robot.")
    from vangogh_codegen import __version__

    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    verbosity_arguments(parser, 0)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=SubParser)
    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``vangogh`` command; returns the exit code."""
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
    except UsageError as exc:
        error(str(exc))
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_BAD_INPUT
    from vangogh_codegen.runtime.errors import BuildError, SimulationError, VangoghError

    from vangogh_codegen.pool import signals_as_interrupts

    with warnings_to_stderr(), logging_to_stderr(args.verbosity), signals_as_interrupts():
        try:
            return int(args.func(args))
        except (ScenarioError, UsageError) as exc:
            error(str(exc))
            return EXIT_BAD_INPUT
        except (BuildError, SimulationError, VangoghError, Unavailable, OutputFailed) as exc:
            error(str(exc))
            return EXIT_FAILED
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP (pool.Interrupted): workers are stopped
            signum = getattr(exc, "signum", signal.SIGINT)
            error(f"interrupted ({signal.Signals(signum).name}); nothing more was written")
            return 128 + int(signum)
        except BrokenPipeError:  # e.g. `vangogh presets --keys | head`
            return EXIT_OK
        except Exception as exc:  # never a traceback for the user
            if os.environ.get("VANGOGH_DEBUG"):
                raise
            error(f"internal error: {type(exc).__name__}: {exc} (set VANGOGH_DEBUG=1 for the traceback)")
            return EXIT_FAILED
