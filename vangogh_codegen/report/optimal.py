"""The optimal stroke beside another (``vangogh optimize --out``): phi along the stroke's length.

Drawn from ``SimulationResult``s only (the compiled runs: the replayed plan and the scenario's own
loops), never from the optimiser's prediction.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from matplotlib.figure import Figure

from vangogh_codegen.units import M_PER_CM, ML_PER_CM_PER_M3_PER_M

from ..results import SimulationResult
from .plots import _new_figure


def phi_along_stroke_figure(runs: Mapping[str, SimulationResult], phi_d: float,
                            bands: tuple[float, ...] = (0.01, 0.05)) -> Figure:
    """phi (mL/cm) and its deviation from ``phi_d`` (%) over the painted length (cm) of each run
    (label -> result), the ``bands`` (relative) drawn as dashed lines around the setpoint."""
    fig, (top, bottom) = _new_figure(2, height=2.6)
    for label, r in runs.items():
        s = r.series
        c = s["phase"] > 0
        length = np.asarray(s["s_len"][c]) / M_PER_CM
        phi = np.asarray(s["phi"][c])
        top.plot(length, phi * ML_PER_CM_PER_M3_PER_M, lw=1.2, label=label)
        bottom.plot(length, 100 * (phi / phi_d - 1), lw=1.2, label=label)
    top.axhline(phi_d * ML_PER_CM_PER_M3_PER_M, color="k", ls="--", lw=1.0, label="setpoint")
    for b in bands:
        for sign in (1, -1):
            bottom.axhline(100 * sign * b, color="0.4", ls=":", lw=0.9)
    widest = 100 * max(bands) if bands else 5.0
    bottom.set_ylim(-2 * widest, 2 * widest)
    top.set_ylim(0, 2 * phi_d * ML_PER_CM_PER_M3_PER_M)  # a run's spike at first touch goes off scale
    top.set_ylabel("phi [mL/cm]")
    bottom.set_ylabel("phi / setpoint - 1 [%]")
    bottom.set_xlabel("painted length s [cm]")
    top.legend(fontsize=8, loc="best", framealpha=0.85)
    fig.suptitle("paint quality phi along the stroke (compiled runs)", fontsize=11)
    return fig
