"""The thesis's printed equations (section 3.1.2) as oracles, each typo of MODEL_NOTES.md named.

The point-mass equations are printed correctly. The centre-of-mass ones carry three typos; each test
checks that the corrected equation matches every backend AND that the printed one does not (so the
typo is real and the test would catch a derivation that copied it).
"""

from __future__ import annotations

import numpy as np
import pytest

from vangogh_codegen import load_dynamics
from conftest import ALL_BACKENDS, random_states

STATES = random_states(seed=11, links=2, count=8)


def unpack(p):
    L1, L2, m1, m2, I1, I2, g0 = p
    return L1, L2, m1, m2, I1, I2, g0


# ---- point-mass model: the explicit torque equations of 3.1.2 --------------------------------------
def thesis_point_mass_torques(q, dq, ddq, p):
    L1, L2, m1, m2, _, _, g = unpack(p)
    c1, c2, s2, c12 = np.cos(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[0] + q[1])
    tau1 = (
        (m1 * L1**2 + m2 * (L1**2 + 2 * L1 * L2 * c2 + L2**2)) * ddq[0]
        + m2 * (L1 * L2 * c2 + L2**2) * ddq[1]
        - m2 * L1 * L2 * s2 * (2 * dq[0] * dq[1] + dq[1] ** 2)
        + (m1 + m2) * L1 * g * c1
        + m2 * g * L2 * c12
    )
    tau2 = m2 * (L1 * L2 * c2 + L2**2) * ddq[0] + m2 * L2**2 * ddq[1] + m2 * L1 * L2 * dq[0] ** 2 * s2 + m2 * g * L2 * c12
    return np.array([tau1, tau2])


@pytest.mark.parametrize("backend", ALL_BACKENDS)
def test_point_mass_inverse_dynamics_matches_printed_torque_equations(backend):
    dyn = load_dynamics("point_mass", backend)
    rng = np.random.default_rng(3)
    for q, dq, _, p in STATES:
        ddq = rng.uniform(-2, 2, 2)
        tau = dyn.M(q, p) @ ddq + dyn.c(q, dq, p) + dyn.g(q, p)
        np.testing.assert_allclose(tau, thesis_point_mass_torques(q, dq, ddq, p), rtol=1e-12, atol=1e-12)
        # and the forward dynamics inverts them
        np.testing.assert_allclose(dyn.forward_dynamics(q, dq, tau, p), ddq, rtol=1e-9, atol=1e-10)


# ---- centre-of-mass model -------------------------------------------------------------------------
def com_M(q, p, *, thesis_typo: bool):
    L1, L2, m1, m2, I1, I2, _ = unpack(p)
    c2 = np.cos(q[1])
    # thesis prints "I_o2 m2 L2^2/4": the '+' between I_o2 and m2 L2^2/4 is missing
    term = I2 * m2 * L2**2 / 4 if thesis_typo else I2 + m2 * L2**2 / 4
    M11 = I1 + m1 * L1**2 / 4 + term + m2 * L1**2 + m2 * L1 * L2 * c2
    M12 = I2 + m2 * L2**2 / 4 + m2 * L1 * L2 * c2 / 2
    M22 = I2 + m2 * L2**2 / 4
    return np.array([[M11, M12], [M12, M22]])


def com_D(q, dq, p, *, thesis_typo: bool):
    L1, L2, _, m2, _, _, _ = unpack(p)
    h = m2 * L1 * L2 * np.sin(q[1]) / 2
    # thesis prints D11 = -(m2 L1 L2 sin q2 / 2) * theta_2: the angle instead of its rate
    D11 = -h * (q[1] if thesis_typo else dq[1])
    return np.array([[D11, -h * (dq[0] + dq[1])], [h * dq[0], 0.0]])


def com_g(q, p, *, thesis_typo: bool):
    L1, L2, m1, m2, _, _, g0 = unpack(p)
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    # thesis prints g2 = m2 g0 L2 cos(q1 + q2): the '/2' of the first row's term is dropped
    g2 = m2 * g0 * L2 * c12 * (1.0 if thesis_typo else 0.5)
    return np.array([m1 * g0 * L1 * c1 / 2 + m2 * g0 * L1 * c1 + m2 * g0 * L2 * c12 / 2, g2])


@pytest.mark.parametrize("backend", ALL_BACKENDS)
def test_com_mass_matrix_typo_missing_plus_in_M11(backend):
    dyn = load_dynamics("centre_of_mass", backend)
    for q, _, _, p in STATES:
        np.testing.assert_allclose(dyn.M(q, p), com_M(q, p, thesis_typo=False), rtol=1e-12, atol=1e-14)
        assert not np.allclose(dyn.M(q, p)[0, 0], com_M(q, p, thesis_typo=True)[0, 0], rtol=1e-6)


@pytest.mark.parametrize("backend", ALL_BACKENDS)
def test_com_coriolis_matrix_typo_theta2_instead_of_its_rate_in_D11(backend):
    dyn = load_dynamics("centre_of_mass", backend)
    for q, dq, _, p in STATES:
        np.testing.assert_allclose(dyn.C(q, dq, p), com_D(q, dq, p, thesis_typo=False), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(dyn.c(q, dq, p), com_D(q, dq, p, thesis_typo=False) @ dq, rtol=1e-12, atol=1e-14)
        assert not np.isclose(dyn.C(q, dq, p)[0, 0], com_D(q, dq, p, thesis_typo=True)[0, 0], rtol=1e-6)


@pytest.mark.parametrize("backend", ALL_BACKENDS)
def test_com_gravity_typo_missing_half_in_g2(backend):
    dyn = load_dynamics("centre_of_mass", backend)
    for q, _, _, p in STATES:
        np.testing.assert_allclose(dyn.g(q, p), com_g(q, p, thesis_typo=False), rtol=1e-12, atol=1e-14)
        assert not np.isclose(dyn.g(q, p)[1], com_g(q, p, thesis_typo=True)[1], rtol=1e-6)


@pytest.mark.parametrize("backend", ALL_BACKENDS)
def test_kinematics_match_printed_equations_3_1_to_3_6_and_j(backend):
    """fk (3.1-3.3), J (3.6), the thesis's j (Jdot), A and Adot of 3.1.3."""
    dyn = load_dynamics("centre_of_mass", backend)
    for q, dq, _, p in STATES:
        L1, L2 = p[:2]
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q.sum()), np.cos(q.sum())
        np.testing.assert_allclose(dyn.fk(q, p), [L1 * c1 + L2 * c12, L1 * s1 + L2 * s12, q.sum()], rtol=1e-13)
        J = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
        w1, w12 = dq[0], dq.sum()
        j = np.array([[-L1 * w1 * c1 - L2 * w12 * c12, -L2 * w12 * c12], [-L1 * w1 * s1 - L2 * w12 * s12, -L2 * w12 * s12]])
        np.testing.assert_allclose(dyn.J(q, p), J, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(dyn.Jdot(q, dq, p), j, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(dyn.A(q, p), J[:1], rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(dyn.Adot(q, dq, p), j[:1], rtol=1e-13, atol=1e-14)
