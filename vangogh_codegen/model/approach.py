"""The approach controller's reference path, written once for numbers and for SymPy expressions.

The task-space approach controller (docs/MODEL.md, Approach controller; thesis 6.1/6.2, "a controller to
adjust the approaching speed of robotic arm") tracks, per task axis, the minimum-jerk path between two
states: the quintic with given position, velocity and acceleration at both ends. Its acceleration is
zero at both ends here (the controller starts with no jump in torque and arrives with none). The
symbolic model (``symbolic/painting.py``) builds its flow from :func:`min_jerk`; the scenario
(``scenario/approach.py``) samples the same function to check the path's reach. Only ``+ - * /`` and
integer powers are used, so the arguments may be floats or SymPy expressions alike.
"""

from __future__ import annotations

from typing import Any


def min_jerk_coefficients(p0: Any, v0: Any, pT: Any, vT: Any, T: Any) -> tuple[Any, Any, Any]:
    """(c3, c4, c5) of p(s) = p0 + v0 T s + c3 s^3 + c4 s^4 + c5 s^5, s = t / T in [0, 1], from p(0) = p0,
    p'(0) = v0, p''(0) = 0 to p(T) = pT, p'(T) = vT, p''(T) = 0."""
    D = pT - p0 - v0 * T
    V = (vT - v0) * T
    return 10 * D - 4 * V, -15 * D + 7 * V, 6 * D - 3 * V


def min_jerk(p0: Any, v0: Any, pT: Any, vT: Any, T: Any, s: Any) -> tuple[Any, Any, Any]:
    """(position, velocity, acceleration) of the minimum-jerk path at normalised time ``s`` = t / T."""
    c3, c4, c5 = min_jerk_coefficients(p0, v0, pT, vT, T)
    pos = p0 + v0 * T * s + c3 * s**3 + c4 * s**4 + c5 * s**5
    vel = v0 + (3 * c3 * s**2 + 4 * c4 * s**3 + 5 * c5 * s**4) / T
    acc = (6 * c3 * s + 12 * c4 * s**2 + 20 * c5 * s**3) / T**2
    return pos, vel, acc


__all__ = ["min_jerk", "min_jerk_coefficients"]
