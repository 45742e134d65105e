"""What every arm derives the same way from its energies, its joints and its tip Jacobian.

An arm (``arm.PlanarArm``, ``spatial.SpatialArm``) gives its symbols ``q``, ``dq``, ``tau``, its
energies ``(T, P)``, its task Jacobian ``J`` (first row: the tip's x, the canvas normal); this mixin
derives the manipulator form through the Euler-Lagrange engine and, from it, the forward dynamics, the
canvas constraint's multiplier (3.17), the tip force (3.19) and the impact projection, once for every
arm.
"""

from __future__ import annotations

from functools import cached_property

import sympy as sp

from .lagrange import LagrangianSystem, euler_lagrange


class Manipulator:
    """The derived terms of an arm. Subclasses define q, dq, tau, energies and J."""

    q: sp.Matrix
    dq: sp.Matrix
    tau: sp.Matrix
    J: sp.Matrix

    @property
    def energies(self) -> tuple[sp.Expr, sp.Expr]:  # pragma: no cover - every arm defines it
        raise NotImplementedError

    def time_derivative(self, expr: sp.Matrix) -> sp.Matrix:
        """d/dt of an expression of q along dq."""
        return sum((sp.diff(expr, qi) * dqi for qi, dqi in zip(self.q, self.dq)), sp.zeros(*expr.shape))

    @cached_property
    def Jdot(self) -> sp.Matrix:
        """dJ/dt, the thesis's j: ddx = J ddq + Jdot dq."""
        return self.time_derivative(self.J).applyfunc(sp.expand)

    @cached_property
    def A(self) -> sp.Matrix:
        """Canvas constraint row (1 x n): the canvas is the plane x = x_c, so A = J[0, :]."""
        return self.J[0, :]

    @cached_property
    def Adot(self) -> sp.Matrix:
        return self.Jdot[0, :]

    # --- dynamics --------------------------------------------------------------------------------
    @cached_property
    def lagrangian(self) -> LagrangianSystem:
        T, P = self.energies
        return euler_lagrange(self.q, self.dq, T, P)

    @property
    def M(self) -> sp.Matrix:
        return self.lagrangian.M

    @property
    def C(self) -> sp.Matrix:
        return self.lagrangian.C

    @property
    def c(self) -> sp.Matrix:
        return self.lagrangian.c

    @property
    def g(self) -> sp.Matrix:
        return self.lagrangian.g

    @property
    def h(self) -> sp.Matrix:
        """h = c + g, the thesis's (3.12)."""
        return self.c + self.g

    def solve_M(self, rhs: sp.Matrix) -> sp.Matrix:
        """M^-1 rhs by symbolic LU (no simplification: the emitters' CSE takes care of size)."""
        return self.M.LUsolve(rhs)

    @cached_property
    def forward_dynamics(self) -> sp.Matrix:
        """ddq = M^-1 (tau - c - g), thesis (3.13); tau is every generalised force but c and g."""
        return self.solve_M(self.tau - self.h)

    @cached_property
    def lagrange_multiplier(self) -> sp.Matrix:
        """lambda of (3.17) for tau = M ddq + h + A^T lambda, A ddq + Adot dq = 0 (1 x 1)."""
        Minv_At = self.solve_M(self.A.T)
        Minv_f = self.solve_M(self.tau - self.h)
        return sp.Matrix([((self.A * Minv_f)[0] + (self.Adot * self.dq)[0]) / (self.A * Minv_At)[0]])

    @cached_property
    def constrained_forward_dynamics(self) -> sp.Matrix:
        """ddq of (3.15)-(3.16): M^-1 (tau - h - A^T lambda)."""
        return self.solve_M(self.tau - self.h - self.A.T * self.lagrange_multiplier)

    def solve_J(self, rhs: sp.Matrix) -> sp.Matrix:
        """J^-1 rhs (symbolic LU; an arm whose J may have a zero first pivot overrides it)."""
        return self.J.LUsolve(rhs)

    def solve_JT(self, rhs: sp.Matrix) -> sp.Matrix:
        """J^-T rhs (symbolic LU; an arm whose J may have a zero first pivot overrides it)."""
        return self.J.T.LUsolve(rhs)

    @cached_property
    def tip_force(self) -> sp.Matrix:
        """F_tip = J^-T A^T lambda (3.19), in the task coordinates of J; singular where J is."""
        return self.solve_JT(self.A.T * self.lagrange_multiplier)

    @cached_property
    def impact_projection(self) -> sp.Matrix:
        """dq+ = (I - M^-1 A^T (A M^-1 A^T)^-1 A) dq-: the inelastic impact onto A dq = 0."""
        Minv_At = self.solve_M(self.A.T)
        return self.dq - Minv_At * ((self.A * self.dq)[0] / (self.A * Minv_At)[0])

    @cached_property
    def energy(self) -> sp.Matrix:
        """(kinetic, potential)."""
        return sp.Matrix(list(self.energies))
