"""The approach controller's contact, measured on the compiled run's time series (docs/APPROACH.md).

``python -m vangogh_codegen.studies.approach [--preset NAME] [--speeds 1,2,5]`` prints, per contact
speed setpoint, what the run did at its first contact: the tip's normal speed and height in the rows the
integrator writes just before and after the event, the torque's jump across it, the largest |tau| of
the whole run and whether contact was lost afterwards (thesis 6.1, 6.2; docs/MODEL.md, Approach
controller). ``vangogh sweep --preset s7-approach --vary control.approach.speed_cm_s=...`` gives the
same runs' stroke outputs.
"""

from __future__ import annotations

import argparse
import warnings
from dataclasses import dataclass

import numpy as np

from vangogh_codegen.runtime.simulate import simulate
from vangogh_codegen.scenario import Scenario
from vangogh_codegen.units import from_si

_A = "control.approach"


@dataclass(frozen=True)
class Contact:
    """The first contact of a run, from its samples (SI)."""

    t: float  # s, the event's time
    speed: float  # m/s, the tip's x velocity in the row before the event
    height_error: float  # m, the tip's y there minus the target
    torque_jump: float  # N m, the largest |tau_i(after) - tau_i(before)|
    tau_max: tuple[float, float]  # N m, max |tau_i| over the run
    lost: int  # contacts lost after the first


def contact(scenario: Scenario, result) -> Contact:
    """The first contact of ``result`` (a run of ``scenario``): ValueError if the brush never touched."""
    s = result.series
    hits = [e.t for e in result.events if e.phase == "spring" and e.from_phase == "approach"]
    if not hits:
        raise ValueError(f"{scenario.name}: the brush never touched the canvas (status {result.status})")
    rows = np.flatnonzero(s["t"] == hits[0])
    pre, post = int(rows[0]), int(rows[-1])
    return Contact(
        t=float(hits[0]),
        speed=float(s["dx"][pre]),
        height_error=float(s["y"][pre]) - scenario.get_si(f"{_A}.y_cm"),
        torque_jump=max(abs(float(s[f"tau{j}"][post] - s[f"tau{j}"][pre])) for j in (1, 2)),
        tau_max=(float(np.abs(s["tau1"]).max()), float(np.abs(s["tau2"]).max())),
        lost=sum(1 for e in result.events if e.t > hits[0] and e.phase == "approach"),
    )


def table(preset: str, speeds: list[float]) -> str:
    """Markdown: one row per contact speed setpoint (cm/s)."""
    lines = ["| speed setpoint (cm/s) | t contact (s) | contact speed (cm/s) | error (%) | height error (mm) "
             "| torque jump (N m) | max abs tau1, tau2 (N m) | contacts lost |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    base = Scenario.preset(preset)
    for v in speeds:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sc = base.with_overrides({f"{_A}.speed_cm_s": v})
        c = contact(sc, simulate(sc))
        speed = from_si(c.speed, "cm/s")
        lines.append(f"| {v:g} | {c.t:.6f} | {speed:.4f} | {100 * (speed - v) / v:+.3f} | "
                     f"{1e3 * c.height_error:+.2e} | {c.torque_jump:.1e} | {c.tau_max[0]:.3f}, {c.tau_max[1]:.3f} "
                     f"| {c.lost} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m vangogh_codegen.studies.approach", description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="s7-approach")
    ap.add_argument("--speeds", default="1,2,5,10,20,30,50", help="contact speed setpoints, cm/s")
    args = ap.parse_args(argv)
    print(table(args.preset, [float(v) for v in args.speeds.split(",")]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
