"""Planar serial arms with n revolute joints, in the thesis's two link models.

Both models share the parameter vector p = (L1..Ln, m1..mn, I1..In, g0) so a user switches model
without changing the numeric interface (the point-mass model ignores I):

- ``point_mass``: mass m_i concentrated at the distal end of link i, no rotational inertia
  (thesis 3.1.2, the Lynch & Park 2R example);
- ``centre_of_mass``: mass m_i at mid-link and inertia I_i about the link's centre of mass
  (thesis 3.1.2 "for comparison", with the typos named in docs/MODEL.md 1 corrected).

Gravity g0 acts along -y (the vertical x-y plane of Fig. 3.3). Joint angles are relative: link i's
absolute angle is q1 + ... + qi.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from ..model.layout import arm_parameters
from ..model.naming import MODELS
from .manipulator import Manipulator


def parameter_names(n: int) -> list[str]:
    """Names of the numeric parameter vector p, in order (from the model's layout)."""
    return [p.name for p in arm_parameters(n)]


@dataclass(frozen=True)
class PlanarArm(Manipulator):
    """Symbolic model of an n-link planar arm. All quantities are SymPy matrices (column vectors); the
    manipulator form and everything derived from it come from ``Manipulator``."""

    n: int
    model: str

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model = {self.model!r} is not known: choose one of {', '.join(MODELS)}")
        if not 2 <= self.n <= 3:
            raise ValueError(f"links = {self.n} is not supported: the task Jacobian (x, y, phi) needs 2 or 3 links")

    # --- symbols ---------------------------------------------------------------------------------
    @cached_property
    def q(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols(f"q1:{self.n + 1}", real=True))

    @cached_property
    def dq(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols(f"dq1:{self.n + 1}", real=True))

    @cached_property
    def tau(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols(f"tau1:{self.n + 1}", real=True))

    @cached_property
    def p(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols(" ".join(parameter_names(self.n)), positive=True))

    @property
    def L(self) -> list[sp.Symbol]:
        return list(self.p[0 : self.n])

    @property
    def m(self) -> list[sp.Symbol]:
        return list(self.p[self.n : 2 * self.n])

    @property
    def inertia(self) -> list[sp.Symbol]:
        return list(self.p[2 * self.n : 3 * self.n])

    @property
    def g0(self) -> sp.Symbol:
        return self.p[3 * self.n]

    # --- kinematics ------------------------------------------------------------------------------
    def _absolute_angles(self) -> list[sp.Expr]:
        return [sum(self.q[: i + 1]) for i in range(self.n)]

    def _joint_points(self) -> list[tuple[sp.Expr, sp.Expr]]:
        """Positions of the distal end of every link."""
        pts, x, y = [], sp.Integer(0), sp.Integer(0)
        for Li, th in zip(self.L, self._absolute_angles()):
            x, y = x + Li * sp.cos(th), y + Li * sp.sin(th)
            pts.append((x, y))
        return pts

    @property
    def joint_points(self) -> list[tuple[sp.Expr, sp.Expr]]:
        """(x, y) of every joint after the base (the elbow of a 2-link arm), not the tip."""
        return self._joint_points()[:-1]

    def _mass_points(self) -> list[tuple[sp.Expr, sp.Expr]]:
        if self.model == "point_mass":
            return self._joint_points()
        pts, prev = [], (sp.Integer(0), sp.Integer(0))
        for Li, th, end in zip(self.L, self._absolute_angles(), self._joint_points()):
            pts.append((prev[0] + Li / 2 * sp.cos(th), prev[1] + Li / 2 * sp.sin(th)))
            prev = end
        return pts

    @cached_property
    def fk(self) -> sp.Matrix:
        """Tip pose (x, y, phi) of the last link."""
        x, y = self._joint_points()[-1]
        return sp.Matrix([x, y, self._absolute_angles()[-1]])

    @cached_property
    def J(self) -> sp.Matrix:
        """Task Jacobian d(first n of (x, y, phi))/dq, n x n (2 links: (x, y); 3 links: (x, y, phi))."""
        return self.fk[: self.n, 0].jacobian(self.q)

    # --- dynamics --------------------------------------------------------------------------------
    @cached_property
    def energies(self) -> tuple[sp.Expr, sp.Expr]:
        """Kinetic and potential energy, written with |v|^2 = sum_kl l_k l_l dth_k dth_l cos(th_k - th_l)
        (th absolute link angles) so that no trigonometric simplification is needed."""
        n = self.n
        dth = [sum(self.dq[: i + 1]) for i in range(n)]
        r = sp.Integer(1) if self.model == "point_mass" else sp.Rational(1, 2)
        T, P = sp.Integer(0), sp.Integer(0)
        for i in range(n):
            lever = [self.L[k] for k in range(i)] + [r * self.L[i]]
            v2 = sum(
                lever[k] * lever[l] * dth[k] * dth[l] * sp.cos(sum(self.q[min(k, l) + 1 : max(k, l) + 1]))
                for k in range(i + 1)
                for l in range(i + 1)
            )
            T += sp.Rational(1, 2) * self.m[i] * v2
            if self.model == "centre_of_mass":
                T += sp.Rational(1, 2) * self.inertia[i] * dth[i] ** 2
            P += self.m[i] * self.g0 * self._mass_points()[i][1]
        return sp.expand(T), P
