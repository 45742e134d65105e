"""A generic Euler-Lagrange engine.

From generalised coordinates q, their rates dq, the kinetic energy T(q, dq) (quadratic in dq) and the
potential energy P(q), it forms the standard manipulator form

    M(q) ddq + C(q, dq) dq + g(q) = tau

with M the Hessian of T in dq, C built from the Christoffel symbols of the first kind (so that
Mdot - 2C is skew-symmetric), c = C dq and g = dP/dq. Nothing here knows about robots or files.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class LagrangianSystem:
    """The manipulator-form terms of a mechanical system with n generalised coordinates."""

    q: sp.Matrix  # (n, 1) generalised coordinates
    dq: sp.Matrix  # (n, 1) generalised rates
    kinetic: sp.Expr
    potential: sp.Expr
    M: sp.Matrix  # (n, n) mass matrix
    C: sp.Matrix  # (n, n) Christoffel Coriolis matrix
    c: sp.Matrix  # (n, 1) Coriolis and centripetal torques C dq
    g: sp.Matrix  # (n, 1) gravity torques

    @property
    def n(self) -> int:
        return self.q.rows

    def mass_matrix_dot(self) -> sp.Matrix:
        """dM/dt along dq (used by the skew-symmetry test)."""
        n = self.n
        return sp.Matrix(n, n, lambda i, j: sum(sp.diff(self.M[i, j], self.q[k]) * self.dq[k] for k in range(n)))


def euler_lagrange(q: sp.Matrix, dq: sp.Matrix, kinetic: sp.Expr, potential: sp.Expr) -> LagrangianSystem:
    """Derive M, C, c, g from the energies. T must be quadratic in dq (true for every rigid-body chain)."""
    q = sp.Matrix(q)
    dq = sp.Matrix(dq)
    n = q.rows
    if dq.rows != n:
        raise ValueError(f"dq has {dq.rows} entries but q has {n}")
    kinetic = sp.expand(kinetic)
    M = sp.Matrix(n, n, lambda i, j: sp.expand(sp.diff(kinetic, dq[i], dq[j])))
    # Christoffel symbols of the first kind: C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) dq_k
    dM = [[[sp.diff(M[i, j], q[k]) for k in range(n)] for j in range(n)] for i in range(n)]
    C = sp.Matrix(
        n,
        n,
        lambda i, j: sp.expand(
            sum(sp.Rational(1, 2) * (dM[i][j][k] + dM[i][k][j] - dM[j][k][i]) * dq[k] for k in range(n))
        ),
    )
    c = sp.Matrix([sp.expand((C * dq)[i]) for i in range(n)])
    g = sp.Matrix([sp.expand(sp.diff(potential, q[i])) for i in range(n)])
    return LagrangianSystem(q=q, dq=dq, kinetic=kinetic, potential=potential, M=M, C=C, c=c, g=g)
