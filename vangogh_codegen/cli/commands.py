"""The core commands: ``generate``, ``presets``, ``simulate``, ``sweep``, ``reproduce``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from vangogh_codegen.paths import generated_dir
from vangogh_codegen.scenario import KEYS, Scenario, key_rows

from .common import (EXIT_FAILED, EXIT_OK, PROG, Unavailable, UsageError, checked_out, error, json_default,
                     load_pipeline, log, no_scenario, progress, report_run, scenario_arguments,
                     scenario_from_args, table, write_failed)

def _cmd_generate(args: argparse.Namespace) -> int:
    pipeline = load_pipeline()
    out = Path(args.out) if args.out else generated_dir()  # the tree the runtime loads
    if args.check:
        diff = pipeline.check(out)
        if diff:
            sys.stdout.write(diff if diff.endswith("\n") else diff + "\n")
            error(f"{out} is out of date; run '{PROG} generate"
                   f"{'' if args.out is None else ' --out ' + str(out)}' (make generate) to update it")
            return EXIT_FAILED
        print(f"{out} is up to date")
        return EXIT_OK
    written = pipeline.generate(out)
    count = f"{len(written)} files" if isinstance(written, (list, tuple)) else "the generated tree"
    print(f"wrote {count} to {out}")
    return EXIT_OK


def _cmd_presets(args: argparse.Namespace) -> int:
    if args.keys:
        rows = [[r["key"], r["unit"], r["default"], r["allowed"], r["studied"] or "-", r["doc"]]
                for r in key_rows()]
        print(table(rows, ["key", "unit", "default", "allowed", "studied", "doc"]))
        print(f"\n{len(KEYS)} keys. Values are in the thesis's units; 'studied' is the range the thesis "
              "studied (outside it: a warning).")
        return EXIT_OK
    if args.name:
        sys.stdout.write(Scenario.preset(args.name).to_toml())
        return EXIT_OK
    presets = Scenario.presets()
    print(table([[n, d] for n, d in presets.items()], ["preset", "description"]))
    return EXIT_OK



def _cmd_simulate(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    try:
        import vangogh_codegen

        simulate = vangogh_codegen.simulate
    except (ImportError, AttributeError) as exc:
        raise Unavailable(f"the simulator is not available ({exc})") from None
    return report_run(args, scenario, lambda: simulate(scenario))

# ----------------------------------------------------------------------------------------------
# sweep
# ----------------------------------------------------------------------------------------------

SWEEP_TABLE_ROWS = 30  # longer sweeps print a summary instead of the table


def _cmd_sweep(args: argparse.Namespace) -> int:
    from vangogh_codegen import sweep

    if not args.scenario and not args.preset:
        raise no_scenario(args)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers {args.workers}: give a whole number >= 1")
    if args.workers is not None and args.scheduler:
        raise UsageError("give --workers or --scheduler, not both (on Dask the cluster sets the workers)")
    vary = sweep.parse_varies(args.vary)  # ScenarioError (unknown key, bad value): exit 2
    scenario = scenario_from_args(args)
    runs = sweep.grid(vary)  # a grid too large for memory: ScenarioError, exit 2
    out = checked_out(args.out)  # before the runs, not after
    try:
        result = sweep.run_sweep(scenario, runs, workers=args.workers, scheduler=args.scheduler,
                                 progress=progress(args))
    except sweep.SchedulerAddressError as exc:
        raise UsageError(f"--scheduler: {exc}") from None
    csv_path, md_path = _write_sweep(result, out)
    where = f"on {result.scheduler}" if result.scheduler else f"{result.workers} worker(s)"
    if args.json:
        print(json.dumps(_sweep_json(result), default=json_default, allow_nan=False))
    else:
        if len(result.rows) <= SWEEP_TABLE_ROWS:
            sys.stdout.write(result.markdown())
        else:
            print(result.summary())
        print(f"{result.n_failed} of {len(result.rows)} runs failed ({where}, {result.wall_time_s:.2f} s)")
    log.info("wrote %s and %s", csv_path, md_path)
    lost = result.lost
    if lost:
        error(f"{len(lost)} of {len(result.rows)} runs were lost to the infrastructure (their worker process "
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
        raise write_failed(out, exc, kept) from None
    return out / SWEEP_FILES[0], out / SWEEP_FILES[1]


# ----------------------------------------------------------------------------------------------
# reproduce
# ----------------------------------------------------------------------------------------------


def _cmd_reproduce(args: argparse.Namespace) -> int:
    try:
        from vangogh_codegen.studies import thesis
    except ImportError as exc:
        raise Unavailable(f"the report is not available ({exc})") from None
    out = checked_out(args.out)
    command = f"{PROG} reproduce --out {args.out}" + (" --no-progress" if args.no_progress else "")
    try:
        summary = thesis.reproduce(out, progress=progress(args), command=command)
    except OSError as exc:  # the folder cannot be written (permissions, disk full, ...)
        error(f"cannot write the report into {out}: {exc.strerror or exc}"
               + (f" ({exc.filename})" if getattr(exc, "filename", None) else ""))
        return EXIT_FAILED
    print(f"report: {summary.report}")
    print(summary.line())
    if summary.failed:
        names = ", ".join(summary.failed[:3]) + (", ..." if len(summary.failed) > 3 else "")
        error(f"{len(summary.failed)} of {summary.runs} runs could not run ({names}; first: "
               f"{summary.first_failure}); the report notes each one: {summary.report}")
        return EXIT_FAILED
    return EXIT_OK


def register(sub: Any) -> None:
    """The core commands' parsers, on the subparsers ``sub`` of ``vangogh``."""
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
    scenario_arguments(p, "override a key, in the thesis's units (repeatable), e.g. --set canvas.eta=0.3")
    p.add_argument("--out", metavar="DIR", help="write timeseries.csv, outputs.json, events.csv here")
    p.add_argument("--plot", action="store_true", help="also write the figures into --out")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("sweep", help="run a scenario over a list or grid of overrides, on all cores or on Dask")
    scenario_arguments(p, "override a key of the base scenario, in the thesis's units (repeatable)")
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

