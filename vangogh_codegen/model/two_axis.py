"""The layout of the two-axis painting model: the painting model on the spatial arm (docs/MODEL.md 4).

It is the 2-link painting model's layout (``layout.py``) with the spatial arm's part (``q0..q2``,
``dq0..dq2``; ``spatial_arm_parameters``), three joint torques and limits where the 2-link model has
two, the path follower's parameters and the stroke's path, one more state (the path parameter ``u``)
and the observables of the third axis and of the path. Every entry is declared here once;
``symbolic/two_axis.py`` builds its symbols from it, the runtime packs P and y0 from it as for every
painting model.

The path (``stroke.path``): a chain of ``PATH_SEGMENTS`` cubic Bezier segments in canvas coordinates
(y, z), segment k running over u in [k, k + 1] with control points ``B[3k] .. B[3k + 3]`` (shared
ends), stored as ``path_y0 .. path_y{3N}``, ``path_z0 .. path_z{3N}``. The scenario's planner fills
them from a polyline (a C2 cubic spline through it, padded with straight segments past its end).
SymPy-free and NumPy-free.
"""

from __future__ import annotations

from functools import cache

from . import naming
from .layout import (
    MODES,
    OBSERVABLES,
    TERMINALS,
    WORLD_PARAMETERS,
    WORLD_STATES,
    PaintingLayout,
    Parameter,
    Quantity,
    State,
    arm_states,
    arm_parameters,
)

#: the number of Bezier segments of a stroke's path (a constant of the model: P holds 3N + 1 points)
PATH_SEGMENTS = 8
#: the number of control points of the path, per coordinate
PATH_POINTS = 3 * PATH_SEGMENTS + 1
#: the scenario key of the path (its SI value: y of every control point, then z of every control point)
PATH_KEY = "stroke.path"

_P = "control.path"

#: the states after the 2-link model's world states
PATH_STATES: tuple[State, ...] = (
    State("u", "", "path parameter: segment index + the segment's own parameter (0 at the path's start)"),
)

#: the 2-link world parameters the two-axis model replaces: one torque and one limit per joint
_PER_JOINT = {"tau1": "tau", "tau2": None, "tau_max1": "tau_max", "tau_max2": None}


def _joint_parameters(kind: str) -> tuple[Parameter, ...]:
    if kind == "tau":
        return tuple(Parameter(f"tau{i}", "N m", f"constant torque on joint {i}", f"robot.tau{i}") for i in range(3))
    return tuple(Parameter(f"tau_max{i}", "N m", f"torque limit of joint {i} (input + control)", f"robot.tau_max{i}")
                 for i in range(3))


def _world_parameters() -> tuple[Parameter, ...]:
    out: list[Parameter] = []
    for p in WORLD_PARAMETERS:
        if p.name not in _PER_JOINT:
            out.append(p)
        elif _PER_JOINT[p.name] is not None:
            out.extend(_joint_parameters(_PER_JOINT[p.name]))
    return tuple(out)


#: the path follower's parameters and the path (after the 2-link model's world parameters)
PATH_PARAMETERS: tuple[Parameter, ...] = (
    Parameter("path_on", "", "path follower on (0/1): in-plane computed torque, cross-track and along-track loops",
              f"{_P}.enabled"),
    Parameter("path_kp", "1/s^2", "path follower, cross-track (and approach hold) proportional gain", f"{_P}.kp"),
    Parameter("path_kd", "1/s", "path follower, cross-track (and approach hold) derivative gain", f"{_P}.kd"),
    Parameter("path_ku", "1/s", "path parameter's pull towards the tip's closest point", f"{_P}.ku"),
    *(Parameter(f"path_y{i}", "m", f"path control point {i}, height y", PATH_KEY, component=i)
      for i in range(PATH_POINTS)),
    *(Parameter(f"path_z{i}", "m", f"path control point {i}, position z along the canvas", PATH_KEY,
                component=PATH_POINTS + i) for i in range(PATH_POINTS)),
)

#: the observables after the 2-link model's (whose y, dy, F_tip_y keep their meaning; "z" stays the width
#: ratio of (3.28), the tip's third coordinate is z_tip)
PATH_OBSERVABLES: tuple[Quantity, ...] = (
    Quantity("z_tip", "m", "arm tip z, along the canvas"),
    Quantity("dz_tip", "m/s", "tip z velocity"),
    Quantity("speed", "m/s", "painting speed: the tip's speed in the canvas plane sqrt(dy^2 + dz_tip^2)"),
    Quantity("F_tip_z", "N", "tip force (3.19), z"),
    Quantity("tau0", "N m", "torque on the base joint (input + control)"),
    Quantity("path_y", "m", "the path's reference point p(u), y"),
    Quantity("path_z", "m", "the path's reference point p(u), z"),
    Quantity("e_t", "m", "along-track error: (tip - p(u)) . t"),
    Quantity("e_n", "m", "cross-track error: (tip - p(u)) . n, n the path's normal in the canvas plane"),
    Quantity("kappa", "1/m", "the path's signed curvature at u"),
)


@cache
def two_axis_layout(model: str = "centre_of_mass") -> PaintingLayout:
    """The layout of the two-axis painting model on the spatial arm of link model ``model``."""
    naming.check_model(model)
    return PaintingLayout(
        model=model,
        links=naming.SPATIAL,
        states=(*arm_states(naming.SPATIAL), *WORLD_STATES, *PATH_STATES),
        parameters=(*arm_parameters(naming.SPATIAL), *_world_parameters(), *PATH_PARAMETERS),
        observables=(*OBSERVABLES, *PATH_OBSERVABLES),
        modes=MODES,
        terminals=TERMINALS,
    )
