"""What the brush's tilt does to the stroke (issue 15.1; docs/MODEL.md, The angle sweep).

``python -m vangogh_codegen.studies.tilt [--preset s8-tilted-brush] [--angles 0,15,30,45,60]`` runs the
tilted-brush preset at each brush angle, the wrist started at the angle, with the preset's quality loop
and without it, and prints one row per run: the stroke's length, time, area, mean width (area / length),
quality and its spread, the hard point's time, and how far the brush left its angle.
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

from vangogh_codegen.runtime.simulate import simulate
from vangogh_codegen.scenario import Scenario

HEADER = ("| brush.angle (deg) | status | stroke length (cm) | total time (s) | paint area (cm^2) | mean width (cm) "
          "| quality (mL/cm) | quality CV | t hard point (s) | max abs(theta - setpoint) (deg) |")


def _cell(v: float | None, digits: int) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def run(base: Scenario, angle: float, quality: bool):
    """``base`` at ``angle`` (deg), its wrist started there (q1 + q2 + q3 = angle), the quality loop on/off."""
    q3 = angle - base.get("robot.q1") - base.get("robot.q2")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = base.with_overrides({"brush.angle": angle, "robot.q3": q3, "control.quality.enabled": quality})
    return simulate(sc, check=False)


def table(preset: str, angles: list[float]) -> str:
    base = Scenario.preset(preset)
    lines = [HEADER, "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for a in angles:
        for quality in (True, False):
            r = run(base, a, quality)
            o = r.outputs
            err = float(np.abs(np.degrees(r.series["theta"]) - a).max())
            width = o["paint_area_cm2"] / o["stroke_length_cm"] if o["stroke_length_cm"] else None
            lines.append(f"| {a:g}{'' if quality else ' (quality off)'} | {r.status} | "
                         f"{_cell(o['stroke_length_cm'], 2)} | {_cell(o['total_time_s'], 3)} | "
                         f"{_cell(o['paint_area_cm2'], 2)} | {_cell(width, 3)} | "
                         f"{_cell(o['paint_quality_mL_per_cm'], 4)} | {_cell(o['paint_quality_cv'], 4)} | "
                         f"{_cell(o['t_hard_point_s'], 3)} | {err:.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m vangogh_codegen.studies.tilt", description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="s8-tilted-brush")
    ap.add_argument("--angles", default="0,15,30,45,60", help="brush angles, deg")
    args = ap.parse_args(argv)
    print(table(args.preset, [float(v) for v in args.angles.split(",")]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
