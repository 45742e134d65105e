"""The approach controller's scenario checks: its start and target in the arm's reach, its path too.

With ``control.approach.enabled`` the arm tip follows the minimum-jerk path of ``model/approach.py``
from the start configuration (``robot.q1``, ``robot.q2``, ``robot.dq1``, ``robot.dq2``) to the target
(``canvas.x - brush.length``, ``control.approach.y_cm``), where the brush tip touches the canvas, in
``control.approach.time_s``. The controller inverts the arm's Jacobian, so every point of that path must
be a configuration with ``|sin q2| >= sim.sing_eps`` on the start's elbow side, with the elbow short of
the canvas, and the path must not touch the canvas before its end. Each violation is one
:class:`ScenarioError` line naming the keys and values (docs/MODEL.md, Approach controller).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from vangogh_codegen.model.approach import min_jerk
from vangogh_codegen.model.layout import kind_keys
from vangogh_codegen.units import from_si

from .text import ScenarioError, num_text

_A = "control.approach"
#: points of the path checked (s = t / T at k / N)
PATH_SAMPLES = 400


def _cm(v: float) -> str:
    return num_text(round(from_si(v, "cm"), 2))


def start_state(si: Mapping[str, Any]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The arm tip's position (m) and velocity (m/s) at the start configuration (SI values by key)."""
    L1, L2 = float(si["arm.L1"]), float(si["arm.L2"])
    q1, q2 = float(si["robot.q1"]), float(si["robot.q2"])
    dq1, dq2 = float(si["robot.dq1"]), float(si["robot.dq2"])
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    pos = (L1 * c1 + L2 * c12, L1 * s1 + L2 * s12)
    vel = (-(L1 * s1 + L2 * s12) * dq1 - L2 * s12 * dq2, (L1 * c1 + L2 * c12) * dq1 + L2 * c12 * dq2)
    return pos, vel


def target_point(si: Mapping[str, Any]) -> tuple[float, float]:
    """The arm tip's target (m): the brush (along +x) then touches the canvas at the stroke's start height."""
    return float(si["canvas.x"]) - float(si["brush.length"]), float(si[f"{_A}.y_cm"])


def path(si: Mapping[str, Any], s: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The reference's (position, velocity) at normalised time ``s`` in [0, 1] (the model's own formula)."""
    (p0, v0), pT = start_state(si), target_point(si)
    vT = (float(si[f"{_A}.speed_cm_s"]), 0.0)
    T = float(si[f"{_A}.time_s"])
    axes = [min_jerk(p0[i], v0[i], pT[i], vT[i], T, s) for i in range(2)]
    return (axes[0][0], axes[1][0]), (axes[0][1], axes[1][1])


def _elbow(si: Mapping[str, Any], x: float, y: float, side: float) -> tuple[float, float | None]:
    """(|sin q2|, the elbow's x) of the configuration on the start's elbow side reaching (x, y); the
    elbow's x is None when the point is beyond the arm's reach (|cos q2| > 1)."""
    L1, L2 = float(si["arm.L1"]), float(si["arm.L2"])
    c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    if abs(c2) > 1:
        return 0.0, None
    q2 = math.copysign(math.acos(c2), side)
    q1 = math.atan2(y, x) - math.atan2(L2 * math.sin(q2), L1 + L2 * math.cos(q2))
    return abs(math.sin(q2)), L1 * math.cos(q1)


def reach_text(si: Mapping[str, Any]) -> str:
    """The arm tip's reach from the base (cm), for the messages."""
    L1, L2, eps = float(si["arm.L1"]), float(si["arm.L2"]), float(si["sim.sing_eps"])
    c = math.sqrt(max(0.0, 1 - eps * eps))
    lo, hi = math.sqrt(L1 * L1 + L2 * L2 - 2 * L1 * L2 * c), math.sqrt(L1 * L1 + L2 * L2 + 2 * L1 * L2 * c)
    return f"the arm tip reaches {_cm(lo)} to {_cm(hi)} cm from the base with |sin q2| >= sim.sing_eps = {num_text(eps)}"


def check(si: Mapping[str, Any], values: Mapping[str, Any]) -> None:
    """Raise :class:`ScenarioError` when the approach's start, target or path is out of reach (SI values
    ``si`` and thesis-unit ``values`` by key); nothing when the approach controller is off."""
    if not si[f"{_A}.enabled"] or f"{_A}.enabled" not in kind_keys()[values["arm.kind"]]:
        return  # off, or an arm kind without it (the scenario warns that the key has no effect)
    eps, x_c = float(si["sim.sing_eps"]), float(si["canvas.x"])
    q2 = float(si["robot.q2"])
    side = 1.0 if math.sin(q2) >= 0 else -1.0
    if abs(math.sin(q2)) < eps:
        raise ScenarioError(
            f"robot.q2 = {num_text(values['robot.q2'])} deg: the approach's start is out of the task-space "
            f"controller's reach: |sin q2| = {num_text(round(abs(math.sin(q2)), 4))} < sim.sing_eps = "
            f"{num_text(eps)} (the arm is stretched or folded, its Jacobian singular)")
    xT, yT = target_point(si)
    sin_T, elbow_T = _elbow(si, xT, yT, side)
    y_text = f"{_A}.y_cm = {num_text(values[f'{_A}.y_cm'])} cm"
    if elbow_T is None or sin_T < eps:
        raise ScenarioError(
            f"{y_text} is out of reach: the arm tip's target (canvas.x - brush.length, y) = ({_cm(xT)}, "
            f"{_cm(yT)}) cm is {_cm(math.hypot(xT, yT))} cm from the base; {reach_text(si)}")
    if elbow_T >= x_c:
        raise ScenarioError(
            f"{y_text} is out of reach: at the target the elbow would be at x = {_cm(elbow_T)} cm, on or past "
            f"the canvas (canvas.x = {_cm(x_c)} cm)")
    T = float(si[f"{_A}.time_s"])
    if T >= float(si["sim.t_max"]):
        raise ScenarioError(f"{_A}.time_s = {num_text(values[f'{_A}.time_s'])} s is not allowed: with the approach "
                            f"controller on it must be below sim.t_max = {num_text(values['sim.t_max'])} s (the "
                            "first contact is planned at t = time_s, inside the run)")
    where = (f"the approach path from the start (robot.q1, robot.q2) = ({num_text(values['robot.q1'])}, "
             f"{num_text(values['robot.q2'])}) deg to {y_text} in {_A}.time_s = {num_text(T)} s")
    for k in range(PATH_SAMPLES + 1):
        s = k / PATH_SAMPLES
        (x, y), _ = path(si, s)
        sin_q2, elbow = _elbow(si, x, y, side)
        at = f"at t = {num_text(round(s * T, 3))} s, tip ({_cm(x)}, {_cm(y)}) cm"
        if elbow is None or sin_q2 < eps:
            raise ScenarioError(f"{where} leaves the arm's reach {at}; {reach_text(si)}")
        if elbow >= x_c:
            raise ScenarioError(f"{where} takes the elbow to the canvas {at} (canvas.x = {_cm(x_c)} cm)")
        if k < PATH_SAMPLES and x >= xT:
            raise ScenarioError(f"{where} touches the canvas before its end, {at}: change {_A}.time_s, "
                                f"{_A}.speed_cm_s = {num_text(values[f'{_A}.speed_cm_s'])} cm/s or the start's "
                                "rates (robot.dq1, robot.dq2)")


def handover_warnings(values: Mapping[str, Any]) -> list[str]:
    """Why the torque would jump at first contact: a loop that cannot take over the approach torque."""
    if not values[f"{_A}.enabled"]:
        return []
    out = []
    for loop, what in (("deformation", "deformation-rate"), ("speed", "painting-speed")):
        on, ki = values[f"control.{loop}.enabled"], values[f"control.{loop}.ki"]
        if not on or ki <= 0:
            cause = f"control.{loop}.enabled = false" if not on else f"control.{loop}.ki = {num_text(ki)}"
            out.append(f"{_A}.enabled = true with {cause}: the {what} loop's integrator cannot take over its "
                       "share of the approach torque at first contact, so the torque jumps there")
    return out


__all__ = ["PATH_SAMPLES", "check", "handover_warnings", "path", "reach_text", "start_state", "target_point"]
