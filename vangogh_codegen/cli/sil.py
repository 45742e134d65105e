"""``vangogh sil``: one stroke with the standalone C controller library in the loop (docs/CONTROLLER.md)."""

from __future__ import annotations

import argparse
from typing import Any

from .common import report_run, scenario_arguments, scenario_from_args


def _cmd_sil(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    if args.rate is not None:
        scenario = scenario.with_overrides({"control.rate_hz": args.rate}, name=scenario.name)
    from vangogh_codegen.sil import sil

    return report_run(args, scenario, lambda: sil(scenario), what="run in the loop",
                      doing="running in the loop")


def register(sub: Any) -> None:
    p = sub.add_parser("sil", help="one brushstroke with the C controller library in the loop (quantised, "
                                   "noisy angles; the compiled simulation as the plant)")
    scenario_arguments(p, "override a key, in the thesis's units (repeatable), e.g. --set robot.noise_deg=0.02")
    p.add_argument("--rate", metavar="HZ", help="the controller's rate (control.rate_hz; default 1000)")
    p.add_argument("--out", metavar="DIR", help="write timeseries.csv, outputs.json, events.csv here")
    p.add_argument("--plot", action="store_true", help="also write the figures into --out")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table (the keys "
                                                       "of `vangogh simulate --json`)")
    p.set_defaults(func=_cmd_sil)
