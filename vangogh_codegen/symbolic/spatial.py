"""The spatial RRR arm: the thesis's two links on a base joint that turns about the vertical axis.

Joint 0 turns the whole arm about the vertical y axis (through the shoulder, at the origin); joints 1
and 2 are the thesis's planar shoulder and elbow, turning about the horizontal axis normal to the plane
the base has turned to. At base angle q0 = 0 that plane is the x-y plane of the 2-link arm (Fig. 3.3),
and for any fixed q0 the arm is the 2-link arm in the rotated plane.

The derivation is the rigid-body one, in 3-D: every body's frame is a rotation matrix (``R_y(q0)
R_z(q1)``, then ``R_z(q2)``), its centre of mass a point of that frame, its velocity the Jacobian of
that point times dq, its angular velocity the sum of the joint axes times their rates, and its kinetic
energy ``m v.v / 2 + w_b^T I_b w_b / 2`` with ``I_b`` its inertia tensor in its own frame; the
potential energy is ``m g0 y``. The same Euler-Lagrange engine (``lagrange.py``) then forms M, C, c
and g. The parameter vector is that of ``model/layout.py`` (``spatial_arm_parameters``):

    p = (L1, L2, m1, m2, I1, I2, Ix1, Ix2, Iy1, Iy2, I0, g0)

Each link's inertia tensor about its centre of mass is diagonal in the link's frame (x along the link,
z along the planar joints' axis, y the third axis, in the arm's plane): ``diag(Ix_i, Iy_i, I_i)``; I_i
is the planar arm's inertia, Ix_i the one about the link's own axis (0 for a thin rod), Iy_i the other
transverse one (I_i for a rod). I0 is the base's (the turntable's) inertia about the vertical axis.
``point_mass``: the masses at the link ends, no link inertia (I, Ix, Iy unused), as the planar
``point_mass`` model; I0 is kept in both models (without it M would be singular whenever every mass
lies on the vertical axis). With q0 held (dq0 = 0) nothing but I_i acts, and the (q1, q2) block of M,
c and g is the 2-link arm's: ``tests/test_spatial.py`` checks it.

The tip position is 3-D, ``fk = (x, y, z)`` (no orientation), J its 3 x 3 Jacobian, and the canvas is
still the plane x = x_c: the constraint row A = J[0, :] = J_x.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from ..model.layout import spatial_arm_parameters
from ..model.naming import MODELS
from .manipulator import Manipulator


def rot_y(a: sp.Expr) -> sp.Matrix:
    """Rotation by ``a`` about +y (right-handed: x turns towards -z)."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a: sp.Expr) -> sp.Matrix:
    """Rotation by ``a`` about +z (x turns towards +y)."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _trig_reduce(expr: sp.Expr, angles: list[sp.Expr]) -> sp.Expr:
    """sin(a)^2 -> 1 - cos(a)^2 for each angle (joint and absolute link angles), expanded: the cheap, exact step that removes the
    cos^2 + sin^2 of the rotations (no ``simplify`` over large expressions)."""
    expr = sp.expand(expr)
    for a in angles:
        expr = sp.expand(expr.subs(sp.sin(a) ** 2, 1 - sp.cos(a) ** 2))
    return expr


@dataclass(frozen=True)
class SpatialArm(Manipulator):
    """Symbolic model of the spatial RRR arm (base about the vertical, then the 2-link planar arm)."""

    model: str
    n: int = 3  # joints: q0 (base), q1 (shoulder), q2 (elbow)

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model = {self.model!r} is not known: choose one of {', '.join(MODELS)}")

    # --- symbols ---------------------------------------------------------------------------------
    @cached_property
    def q(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols("q0:3", real=True))

    @cached_property
    def dq(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols("dq0:3", real=True))

    @cached_property
    def tau(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols("tau0:3", real=True))

    @cached_property
    def p(self) -> sp.Matrix:
        return sp.Matrix(sp.symbols(" ".join(p.name for p in spatial_arm_parameters()), positive=True))

    def _param(self, name: str) -> sp.Symbol:
        return {str(s): s for s in self.p}[name]

    @property
    def L(self) -> list[sp.Symbol]:
        return [self._param("L1"), self._param("L2")]

    @property
    def m(self) -> list[sp.Symbol]:
        return [self._param("m1"), self._param("m2")]

    @property
    def g0(self) -> sp.Symbol:
        return self._param("g0")

    def inertia_tensor(self, link: int) -> sp.Matrix:
        """Link ``link``'s (1 or 2) inertia tensor about its centre of mass, in its own frame."""
        if self.model == "point_mass":
            return sp.zeros(3, 3)
        return sp.diag(*(self._param(f"{k}{link}") for k in ("Ix", "Iy", "I")))

    # --- kinematics ------------------------------------------------------------------------------
    @cached_property
    def frames(self) -> list[tuple[sp.Matrix, sp.Matrix]]:
        """(rotation, origin) of link 1's and link 2's frames (x along the link, z the joint axis)."""
        q0, q1, q2 = self.q
        R1 = rot_y(q0) * rot_z(q1)
        R2 = rot_y(q0) * rot_z(q1 + q2)  # the planar joints' axes are parallel: angles add
        o1 = sp.zeros(3, 1)
        o2 = o1 + R1 * sp.Matrix([self.L[0], 0, 0])
        return [(R1, o1), (R2, o2)]

    @property
    def joint_points(self) -> list[sp.Matrix]:
        """3-D positions of the joints after the base (the elbow), not the tip."""
        return [self.frames[1][1]]

    def _mass_points(self) -> list[sp.Matrix]:
        r = sp.Integer(1) if self.model == "point_mass" else sp.Rational(1, 2)
        return [o + R * sp.Matrix([r * Li, 0, 0]) for (R, o), Li in zip(self.frames, self.L)]

    def _angular_velocities(self) -> list[sp.Matrix]:
        """World-frame angular velocity of link 1 and link 2."""
        dq0, dq1, dq2 = self.dq
        axis = rot_y(self.q[0]) * sp.Matrix([0, 0, 1])  # the planar joints' axis
        w0 = dq0 * sp.Matrix([0, 1, 0])
        return [w0 + dq1 * axis, w0 + (dq1 + dq2) * axis]

    @cached_property
    def fk(self) -> sp.Matrix:
        """Tip position (x, y, z): x towards the canvas, y up, z along the canvas."""
        q0, q1, q2 = self.q
        # the planar arm's tip in the arm's plane, then turned by the base (so x = cos(q0) r, z = -sin(q0) r
        # with r the tip's horizontal reach: J's rows are single products of its sums, identical in A)
        in_plane = rot_z(q1) * sp.Matrix([self.L[0], 0, 0]) + rot_z(q1 + q2) * sp.Matrix([self.L[1], 0, 0])
        return rot_y(q0) * in_plane

    @cached_property
    def J(self) -> sp.Matrix:
        """The tip position's Jacobian d(x, y, z)/dq, 3 x 3."""
        return self.fk.jacobian(self.q)

    @cached_property
    def J_adjugate(self) -> tuple[sp.Matrix, sp.Expr]:
        """(adj J, det J): J's first pivot, -r sin(q0), is 0 at q0 = 0, so J is solved by its adjugate
        (no pivot; det J = 0 only where J is singular)."""
        adj = self.J.adjugate()
        return adj, sum(self.J[0, j] * adj[j, 0] for j in range(3))

    def solve_J(self, rhs: sp.Matrix) -> sp.Matrix:
        adj, det = self.J_adjugate
        return adj * rhs / det

    def solve_JT(self, rhs: sp.Matrix) -> sp.Matrix:
        adj, det = self.J_adjugate
        return adj.T * rhs / det

    # --- dynamics --------------------------------------------------------------------------------
    @cached_property
    def energies(self) -> tuple[sp.Expr, sp.Expr]:
        """Kinetic and potential energy from the 3-D kinematics and the inertia tensors."""
        T, P = sp.Integer(0), sp.Integer(0)
        for (R, _), c, w, m, i in zip(self.frames, self._mass_points(), self._angular_velocities(), self.m, (1, 2)):
            v = c.jacobian(self.q) * self.dq
            w_b = R.T * w
            T += m * (v.T * v)[0] / 2 + (w_b.T * self.inertia_tensor(i) * w_b)[0] / 2
            P += m * self.g0 * c[1]
        T += self._param("I0") * self.dq[0] ** 2 / 2
        q0, q1, q2 = self.q
        return _trig_reduce(T, [q0, q1, q1 + q2]), sp.expand(P)
