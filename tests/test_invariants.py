"""Physics invariants on the generated kernels of every backend, both link models, 2 and 3 links and the
spatial RRR arm."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import ALL_ARMS, BACKENDS, arm_dynamics, joints, needs_cc, random_states

CASES = [
    pytest.param(m, n, b, id=f"{m}-{n}-{b}", marks=[needs_cc] if b == "c" else [])
    for m, n in ALL_ARMS
    for b in BACKENDS
]


@pytest.mark.parametrize("model, links, backend", CASES)
def test_mass_matrix_symmetric_positive_definite(model, links, backend):
    dyn = arm_dynamics(model, backend, links)
    for q, _, _, p in random_states(1, links):
        M = dyn.M(q, p)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("model, links, backend", CASES)
def test_mdot_minus_2c_is_skew(model, links, backend):
    """dq^T (Mdot - 2C) dq = 0, Mdot by central differences of M along dq."""
    dyn = arm_dynamics(model, backend, links)
    h = 1e-6
    for q, dq, _, p in random_states(2, links):
        Mdot = (dyn.M(q + h * dq, p) - dyn.M(q - h * dq, p)) / (2 * h)
        N = Mdot - 2 * dyn.C(q, dq, p)
        scale = np.abs(Mdot).max() * (dq @ dq)
        assert abs(dq @ N @ dq) < 1e-8 * scale
        np.testing.assert_allclose(N + N.T, 0, atol=1e-7 * np.abs(Mdot).max())


@pytest.mark.parametrize("model, links, backend", CASES)
def test_jacobian_matches_finite_differences_of_fk(model, links, backend):
    dyn = arm_dynamics(model, backend, links)
    h = 1e-6
    n = joints(links)
    for q, _, _, p in random_states(3, links):
        fd = np.column_stack(
            [(dyn.fk(q + h * e, p) - dyn.fk(q - h * e, p))[:n] / (2 * h) for e in np.eye(n)]
        )
        np.testing.assert_allclose(dyn.J(q, p), fd, rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize("model, links, backend", CASES)
def test_jdot_and_adot_match_finite_differences_along_dq(model, links, backend):
    dyn = arm_dynamics(model, backend, links)
    h = 1e-6
    for q, dq, _, p in random_states(4, links):
        fdJ = (dyn.J(q + h * dq, p) - dyn.J(q - h * dq, p)) / (2 * h)
        np.testing.assert_allclose(dyn.Jdot(q, dq, p), fdJ, rtol=1e-6, atol=1e-7)
        fdA = (dyn.A(q + h * dq, p) - dyn.A(q - h * dq, p)) / (2 * h)
        np.testing.assert_allclose(dyn.Adot(q, dq, p), fdA, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(dyn.A(q, p), dyn.J(q, p)[:1], rtol=0, atol=0)


@pytest.mark.parametrize("model, links, backend", CASES)
def test_lambda_and_constrained_dynamics_solve_the_kkt_system(model, links, backend):
    """[[M, A^T], [A, 0]] [ddq; lambda] = [tau - h; -Adot dq] (3.15-3.17)."""
    dyn = arm_dynamics(model, backend, links)
    for q, dq, tau, p in random_states(5, links):
        M, A = dyn.M(q, p), dyn.A(q, p)
        h = dyn.c(q, dq, p) + dyn.g(q, p)
        K = np.block([[M, A.T], [A, np.zeros((1, 1))]])
        sol = np.linalg.solve(K, np.concatenate([tau - h, -dyn.Adot(q, dq, p) @ dq]))
        np.testing.assert_allclose(dyn.lagrange_multiplier(q, dq, tau, p), sol[-1:], rtol=1e-9, atol=1e-9)
        ddq = dyn.constrained_forward_dynamics(q, dq, tau, p)
        np.testing.assert_allclose(ddq, sol[:-1], rtol=1e-9, atol=1e-9)
        # the tip force (3.19) satisfies J^T F_tip = A^T lambda (3.18)
        F = dyn.tip_force(q, dq, tau, p)
        np.testing.assert_allclose(dyn.J(q, p).T @ F, A.T @ sol[-1:], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("model, links, backend", CASES)
def test_impact_projection_is_the_m_weighted_projection(model, links, backend):
    dyn = arm_dynamics(model, backend, links)
    for q, dq, _, p in random_states(6, links):
        M, A = dyn.M(q, p), dyn.A(q, p)
        dq_plus = dyn.impact_projection(q, dq, p)
        assert abs(A @ dq_plus) < 1e-12 * (1 + np.abs(dq).max())
        # M-orthogonal: the removed velocity is M^-1 A^T times a scalar; kinetic energy never grows
        removed = dq - dq_plus
        np.testing.assert_allclose(M @ removed, A.ravel() * (M @ removed)[0] / A[0, 0], rtol=1e-8, atol=1e-10)
        assert dq_plus @ M @ dq_plus <= dq @ M @ dq + 1e-12
        np.testing.assert_allclose(dyn.impact_projection(q, dq_plus, p), dq_plus, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("model, links, backend", CASES)
def test_energy_conserved_over_5_s_of_free_motion(model, links, backend):
    """No damping, torque or contact: kinetic + potential energy conserved to 1e-8 relative."""
    dyn = arm_dynamics(model, backend, links)
    q0, dq0, _, p = random_states(7, links, 1)[0]
    n = joints(links)
    zero = np.zeros(n)

    def rhs(_t, x):
        return np.concatenate([x[n:], dyn.forward_dynamics(x[:n], x[n:], zero, p)])

    sol = solve_ivp(rhs, (0.0, 5.0), np.concatenate([q0, dq0]), method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=np.linspace(0, 5, 51))
    assert sol.success
    E = np.array([dyn.energy(x[:n], x[n:], p).sum() for x in sol.y.T])
    scale = abs(E[0]) + dyn.energy(q0, dq0, p)[0]
    assert np.abs(E - E[0]).max() < 1e-8 * scale
