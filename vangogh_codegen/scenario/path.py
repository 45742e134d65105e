"""The stroke's path planner: a polyline on the canvas -> the two-axis model's Bezier chain (docs/MODEL.md 6).

A path is given as points ``[y, z]`` in canvas coordinates (y the height in the arm's frame, z along
the canvas). The planner draws a natural cubic spline through them, one segment per interval, with a
uniform parameter (segment k over u in [k, k + 1]): C2, so the chain's position, tangent and curvature
are continuous (``symbolic/two_axis.bezier_chain`` needs it). A polyline of more than
``PATH_SEGMENTS + 1`` points is first resampled at that many points equally spaced along its length
(the planner smooths it). Each segment is written as its cubic Bezier control points; the segments
after the last are straight, along the end tangent at the same parameter speed (a natural spline has
no curvature there, so the chain stays C2). The result, ``y`` of every control point then ``z`` of
every one, is the SI value of the key ``stroke.path`` that P packs (``layout.PATH_KEY``).
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Callable
from typing import Any

import numpy as np

from vangogh_codegen.model.layout import PATH_POINTS, PATH_SEGMENTS


def parse_points(value: Any, from_text: bool, bad: Callable[[str], Exception]) -> tuple[tuple[float, float], ...]:
    """A path as a scenario gives it: ``[[y, z], ...]`` (TOML, or JSON text on a command line), at least
    two points, each two finite numbers, no two consecutive ones equal; ``bad(reason)`` the error."""
    if from_text and isinstance(value, str):
        try:
            value = json.loads(value)
        except ValueError:
            raise bad(", such as [[-40, 0], [-30, 5]]") from None
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise bad("")
    out = []
    for i, pt in enumerate(value):
        if not (isinstance(pt, (list, tuple)) and len(pt) == 2 and all(
                isinstance(c, numbers.Real) and not isinstance(c, bool) and math.isfinite(c) for c in pt)):
            raise bad(f"; point {i} is {pt!r}")
        out.append((float(pt[0]), float(pt[1])))
    if any(a == b for a, b in zip(out, out[1:])):
        raise bad("; two consecutive points are equal")
    return tuple(out)


def resample(points: np.ndarray, count: int) -> np.ndarray:
    """``count`` points equally spaced along the polyline's length (its ends kept)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    at = np.linspace(0.0, s[-1], count)
    return np.column_stack([np.interp(at, s, points[:, j]) for j in range(points.shape[1])])


def natural_spline_slopes(points: np.ndarray) -> np.ndarray:
    """dp/du at every knot of the natural cubic spline through ``points`` with knots u = 0, 1, 2 ...
    (the tridiagonal system of a natural spline: p'' = 0 at both ends)."""
    n = len(points)
    A = np.zeros((n, n))
    rhs = np.zeros_like(points)
    A[0, :2], rhs[0] = (2.0, 1.0), 3.0 * (points[1] - points[0])
    A[-1, -2:], rhs[-1] = (1.0, 2.0), 3.0 * (points[-1] - points[-2])
    for i in range(1, n - 1):
        A[i, i - 1 : i + 2] = (1.0, 4.0, 1.0)
        rhs[i] = 3.0 * (points[i + 1] - points[i - 1])
    return np.linalg.solve(A, rhs)


def bezier_chain_points(points: np.ndarray) -> np.ndarray:
    """The ``PATH_POINTS`` control points (rows (y, z)) of the chain through ``points`` (rows (y, z))."""
    pts = np.asarray(points, dtype=float)
    if len(pts) > PATH_SEGMENTS + 1:
        pts = resample(pts, PATH_SEGMENTS + 1)
    d = natural_spline_slopes(pts)
    B = [pts[0]]
    for k in range(len(pts) - 1):
        B += [pts[k] + d[k] / 3, pts[k + 1] - d[k + 1] / 3, pts[k + 1]]
    while len(B) < PATH_POINTS:  # straight on past the end, at the end's parameter speed
        end = B[-1]
        B += [end + d[-1] / 3, end + 2 * d[-1] / 3, end + d[-1]]
    return np.array(B)


def start_angles(x: float, y: float, z: float, L1: float, L2: float) -> tuple[float, float, float]:
    """The spatial arm's joint angles (q0, q1, q2), rad, that put its tip at (x, y, z) with the elbow
    bent below the shoulder-tip line (q2 > 0, as the presets): q0 turns the arm's plane to the point
    (``z = -r sin q0``, ``x = r cos q0``), then the 2-link arm's inverse kinematics in that plane. A
    point out of reach raises a ValueError saying so (for a stroke's start: the approach begins there)."""
    r = math.hypot(x, z)
    c2 = (r * r + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    if not -1.0 < c2 < 1.0:
        raise ValueError(f"the point (x, y, z) = ({x:g}, {y:g}, {z:g}) m is out of the arm's reach "
                         f"({abs(L1 - L2):g} to {L1 + L2:g} m from the shoulder)")
    q2 = math.acos(c2)
    q1 = math.atan2(y, r) - math.atan2(L2 * math.sin(q2), L1 + L2 * math.cos(q2))
    return math.atan2(-z, x), q1, q2


def path_parameters(points_m: np.ndarray) -> tuple[float, ...]:
    """``stroke.path``'s SI value: the control points' y, then their z (m)."""
    B = bezier_chain_points(points_m)
    return tuple(float(v) for v in (*B[:, 0], *B[:, 1]))


def bezier_chain_eval(values: np.ndarray, u: np.ndarray) -> np.ndarray:
    """p(u) of the chain (rows (y, z)) from ``stroke.path``'s SI value: the planner's inverse check."""
    values = np.asarray(values, dtype=float)
    B = np.column_stack([values[:PATH_POINTS], values[PATH_POINTS:]])
    u = np.clip(np.atleast_1d(np.asarray(u, dtype=float)), 0.0, PATH_SEGMENTS)
    k = np.minimum(np.floor(u).astype(int), PATH_SEGMENTS - 1)
    t = (u - k)[:, None]
    b0, b1, b2, b3 = (B[3 * k + i] for i in range(4))
    return (1 - t) ** 3 * b0 + 3 * (1 - t) ** 2 * t * b1 + 3 * (1 - t) * t**2 * b2 + t**3 * b3


__all__ = ["parse_points", "start_angles", "bezier_chain_eval", "bezier_chain_points", "natural_spline_slopes", "path_parameters", "resample"]
