"""The arm's reach in a scenario: where the arm and its brush start, against the canvas plane.

The bound ``canvas.x`` must stay above (the whole arm starts off the canvas, on its side of it),
computed over the joints of the scenario's arm kind (``arm.kind``): the planar arms' links in the x-y
plane, the spatial arm's (``spatial3``) in the plane its base turned to (x scaled by cos q0).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from vangogh_codegen.model.layout import link_lengths
from vangogh_codegen.model.naming import DEFAULT_KIND, SPATIAL
from vangogh_codegen.units import to_si

from .ranges import Bound, Interval


def arm_x_max(values: Mapping[str, Any]) -> float:
    """The largest x of the arm and brush at the initial joint angles (m): the base (x = 0), every
    joint (the elbow ...) and the tip + brush length (each link is a segment between them, so no point
    of it is farther), over the links of the arm kind (``arm.kind``)."""
    kind = values.get("arm.kind", DEFAULT_KIND)
    x, angle, joints = 0.0, 0.0, [0.0]
    # the spatial arm (spatial3): its two links in the plane the base turned to, x scaled by cos(q0)
    turn = math.cos(to_si(float(values["robot.q0"]), "deg")) if kind == SPATIAL else 1.0
    for i in range(1, len(link_lengths(kind)) + 1):
        angle += to_si(float(values[f"robot.q{i}"]), "deg")
        x += turn * float(values[f"arm.L{i}"]) * math.cos(angle)
        joints.append(x)
    return max(*joints[:-1], x + to_si(float(values["brush.length"]), "mm"))


CANVAS_OFF_START = Interval(
    Bound(label="largest x of the arm at (robot.q1, robot.q2) with arm.L1, arm.L2: base, elbow, tip + brush.length",
          fn=arm_x_max),
    Bound(const=math.inf),
    True,
    True,
    "the whole arm and the brush must start off the canvas, on their side of it",
)
