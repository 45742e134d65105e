"""The approach controller's scenario checks: its start and target in the arm's reach, its path too.

With ``control.approach.enabled`` the arm tip follows the minimum-jerk path of ``model/approach.py``
from the start configuration (``robot.q1``, ``robot.q2``, ``robot.dq1``, ``robot.dq2``; on the spatial
arm ``robot.q0`` and ``robot.dq0`` too) to the target where the brush tip touches the canvas, in
``control.approach.time_s``: (``canvas.x - brush.length``, ``control.approach.y_cm``) on the 2-link arm,
(``canvas.x - brush.length``, the path's start ``stroke.path[0]``) on the spatial arm (``arm.kind =
"spatial3"``, whose arm's plane turns about the vertical by q0). The controller inverts the arm's
Jacobian, so every point of that path must be a configuration with ``|sin q2| >= sim.sing_eps`` on the
start's elbow side (on the spatial arm also a horizontal reach of at least ``(L1 + L2) sim.sing_eps``:
the base's axis is singular too), with the elbow short of the canvas, and the path must not touch the
canvas before its end. Each violation is one :class:`ScenarioError` line naming the keys and values
(docs/MODEL.md, Approach controller).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from vangogh_codegen.model.approach import min_jerk
from vangogh_codegen.model.layout import PATH_KEY, PATH_POINTS, kind_keys
from vangogh_codegen.model.naming import SPATIAL
from vangogh_codegen.units import from_si

from .text import ScenarioError, num_text

_A = "control.approach"
#: points of the path checked (s = t / T at k / N)
PATH_SAMPLES = 400


def _cm(v: float) -> str:
    return num_text(round(from_si(v, "cm"), 2))


def _spatial(si: Mapping[str, Any]) -> bool:
    return si["arm.kind"] == SPATIAL


def start_state(si: Mapping[str, Any]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The arm tip's position (m) and velocity (m/s) at the start configuration (SI values by key): (x, y)
    on the 2-link arm, (x, y, z) on the spatial arm (its plane turned by q0: x = r cos q0, z = -r sin q0,
    r the tip's reach in the plane)."""
    L1, L2 = float(si["arm.L1"]), float(si["arm.L2"])
    q1, q2 = float(si["robot.q1"]), float(si["robot.q2"])
    dq1, dq2 = float(si["robot.dq1"]), float(si["robot.dq2"])
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    pos = (L1 * c1 + L2 * c12, L1 * s1 + L2 * s12)
    vel = (-(L1 * s1 + L2 * s12) * dq1 - L2 * s12 * dq2, (L1 * c1 + L2 * c12) * dq1 + L2 * c12 * dq2)
    if not _spatial(si):
        return pos, vel
    q0, dq0 = float(si["robot.q0"]), float(si["robot.dq0"])
    (r, y), (dr, dy) = pos, vel
    c0, s0 = math.cos(q0), math.sin(q0)
    return (c0 * r, y, -s0 * r), (c0 * dr - s0 * r * dq0, dy, -s0 * dr - c0 * r * dq0)


def target_point(si: Mapping[str, Any]) -> tuple[float, ...]:
    """The arm tip's target (m): the brush (along +x) then touches the canvas at the stroke's start, its
    height ``y_cm`` (2-link arm) or the path's start (spatial arm)."""
    x = float(si["canvas.x"]) - float(si["brush.length"])
    if _spatial(si):
        return x, float(si[PATH_KEY][0]), float(si[PATH_KEY][PATH_POINTS])
    return x, float(si[f"{_A}.y_cm"])


def path(si: Mapping[str, Any], s: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The reference's (position, velocity) at normalised time ``s`` in [0, 1] (the model's own formula)."""
    (p0, v0), pT = start_state(si), target_point(si)
    vT = (float(si[f"{_A}.speed_cm_s"]), *(0.0 for _ in pT[1:]))
    T = float(si[f"{_A}.time_s"])
    axes = [min_jerk(p0[i], v0[i], pT[i], vT[i], T, s) for i in range(len(pT))]
    return tuple(a[0] for a in axes), tuple(a[1] for a in axes)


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


def _in_reach(si: Mapping[str, Any], p: tuple[float, ...], side: float) -> tuple[str, float | None]:
    """Whether the configuration on the start's elbow side reaching the tip position ``p`` is one the
    controller can invert: (what is wrong, '' if nothing; the elbow's x, None when out of reach)."""
    eps = float(si["sim.sing_eps"])
    if _spatial(si):
        x, y, z = p
        r = math.hypot(x, z)
        sin_q2, elbow_r = _elbow(si, r, y, side)
        if elbow_r is None or sin_q2 < eps:
            return "reach", elbow_r
        if r < (float(si["arm.L1"]) + float(si["arm.L2"])) * eps:
            return "axis", None
        return "", elbow_r * x / r
    sin_q2, elbow = _elbow(si, p[0], p[1], side)
    return ("reach" if elbow is None or sin_q2 < eps else ""), elbow


def _axis_text(si: Mapping[str, Any]) -> str:
    eps, L = float(si["sim.sing_eps"]), float(si["arm.L1"]) + float(si["arm.L2"])
    return (f"the tip passes within {_cm(L * eps)} cm of the base's vertical axis ((arm.L1 + arm.L2) "
            f"sim.sing_eps), where the spatial arm's Jacobian is singular")


def check(si: Mapping[str, Any], values: Mapping[str, Any]) -> None:
    """Raise :class:`ScenarioError` when the approach's start, target or path is out of reach (SI values
    ``si`` and thesis-unit ``values`` by key); nothing when the approach controller is off."""
    if not si[f"{_A}.enabled"] or f"{_A}.enabled" not in kind_keys()[values["arm.kind"]]:
        return  # off, or an arm kind without it (the scenario warns that the key has no effect)
    eps, x_c = float(si["sim.sing_eps"]), float(si["canvas.x"])
    q2 = float(si["robot.q2"])
    side = 1.0 if math.sin(q2) >= 0 else -1.0
    joints = "(robot.q0, robot.q1, robot.q2)" if _spatial(si) else "(robot.q1, robot.q2)"
    if abs(math.sin(q2)) < eps:
        raise ScenarioError(
            f"robot.q2 = {num_text(values['robot.q2'])} deg: the approach's start is out of the task-space "
            f"controller's reach: |sin q2| = {num_text(round(abs(math.sin(q2)), 4))} < sim.sing_eps = "
            f"{num_text(eps)} (the arm is stretched or folded, its Jacobian singular)")
    pT = target_point(si)
    if _spatial(si):
        y0, z0 = values[PATH_KEY][0]
        target_text = f"the path's start {PATH_KEY}[0] = [{num_text(y0)}, {num_text(z0)}] cm"
    else:
        target_text = f"{_A}.y_cm = {num_text(values[f'{_A}.y_cm'])} cm"
    coords = ", ".join(_cm(v) for v in pT)
    wrong, elbow_T = _in_reach(si, pT, side)
    if wrong:
        cause = reach_text(si) if wrong == "reach" else _axis_text(si)
        raise ScenarioError(
            f"{target_text} is out of reach: the arm tip's target ({coords}) cm is "
            f"{_cm(math.hypot(*pT))} cm from the base; {cause}")
    if elbow_T is not None and elbow_T >= x_c:
        raise ScenarioError(
            f"{target_text} is out of reach: at the target the elbow would be at x = {_cm(elbow_T)} cm, on or "
            f"past the canvas (canvas.x = {_cm(x_c)} cm)")
    T = float(si[f"{_A}.time_s"])
    if T >= float(si["sim.t_max"]):
        raise ScenarioError(f"{_A}.time_s = {num_text(values[f'{_A}.time_s'])} s is not allowed: with the approach "
                            f"controller on it must be below sim.t_max = {num_text(values['sim.t_max'])} s (the "
                            "first contact is planned at t = time_s, inside the run)")
    start = ", ".join(num_text(values[f"robot.q{i}"]) for i in ((0, 1, 2) if _spatial(si) else (1, 2)))
    where = f"the approach path from the start {joints} = ({start}) deg to {target_text} in {_A}.time_s = {num_text(T)} s"
    rates = "robot.dq0, robot.dq1, robot.dq2" if _spatial(si) else "robot.dq1, robot.dq2"
    for k in range(PATH_SAMPLES + 1):
        s = k / PATH_SAMPLES
        p, _ = path(si, s)
        wrong, elbow = _in_reach(si, p, side)
        at = f"at t = {num_text(round(s * T, 3))} s, tip ({', '.join(_cm(v) for v in p)}) cm"
        if wrong:
            raise ScenarioError(f"{where} leaves the arm's reach {at}; "
                                f"{reach_text(si) if wrong == 'reach' else _axis_text(si)}")
        if elbow is not None and elbow >= x_c:
            raise ScenarioError(f"{where} takes the elbow to the canvas {at} (canvas.x = {_cm(x_c)} cm)")
        if k < PATH_SAMPLES and p[0] >= pT[0]:
            raise ScenarioError(f"{where} touches the canvas before its end, {at}: change {_A}.time_s, "
                                f"{_A}.speed_cm_s = {num_text(values[f'{_A}.speed_cm_s'])} cm/s or the start's "
                                f"rates ({rates})")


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
