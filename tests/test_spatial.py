"""The spatial RRR arm (symbolic/spatial.py): every backend against SymPy, Pinocchio as the independent
rigid-body oracle (M, c, g to 1e-12), and the reduction to the 2-link arm with the base held. The
invariants of tests/test_invariants.py run on it there (its ALL_ARMS)."""

from __future__ import annotations

import numpy as np
import pytest

from vangogh_codegen import load_dynamics
from conftest import SPATIAL, arm_dynamics, needs_cc, random_states, require
from test_backends import assert_backends_agree, close

MODELS = ("point_mass", "centre_of_mass")


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("other", ["casadi", pytest.param("c", marks=needs_cc)])
def test_backends_agree_to_1e_12(model, other):
    ref, dyn = arm_dynamics(model, "sympy", SPATIAL), arm_dynamics(model, other, SPATIAL)
    assert_backends_agree(ref, dyn, other, random_states(61, SPATIAL, 6))


def pinocchio_spatial(model: str, p: np.ndarray):
    """The same arm built in Pinocchio: a base joint about y carrying the turntable's inertia I0, then two
    joints about the (turned) z axis, each link's inertia diag(Ix, Iy, I) about its centre of mass."""
    pin = require("pinocchio")
    L, m, I, Ix, Iy, I0, g0 = p[0:2], p[2:4], p[4:6], p[6:8], p[8:10], p[10], p[11]
    pm = pin.Model()
    base = pm.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "joint0")
    pm.appendBodyToJoint(base, pin.Inertia(0.0, np.zeros(3), np.diag([0.0, I0, 0.0])), pin.SE3.Identity())
    parent, placement = base, pin.SE3.Identity()
    for i in range(2):
        jid = pm.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        if model == "point_mass":
            body = pin.Inertia(m[i], np.array([L[i], 0, 0]), np.zeros((3, 3)))
        else:
            body = pin.Inertia(m[i], np.array([L[i] / 2, 0, 0]), np.diag([Ix[i], Iy[i], I[i]]))
        pm.appendBodyToJoint(jid, body, pin.SE3.Identity())
        parent, placement = jid, pin.SE3(np.eye(3), np.array([L[i], 0, 0]))
    tip = pm.addFrame(pin.Frame("tip", parent, 0, pin.SE3(np.eye(3), np.array([L[1], 0, 0])), pin.FrameType.OP_FRAME))
    pm.gravity = pin.Motion(np.array([0, -g0, 0]), np.zeros(3))
    return pin, pm, pm.createData(), tip


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("backend", ["casadi", pytest.param("c", marks=needs_cc)])
def test_pinocchio_agrees_on_M_c_g_fk_and_J(model, backend):
    dyn = arm_dynamics(model, backend, SPATIAL)
    for q, dq, _, p in random_states(71, SPATIAL, 8):
        pin, pm, data, tip = pinocchio_spatial(model, p)
        M = pin.crba(pm, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(pm, data, q)
        c = pin.rnea(pm, data, q, dq, np.zeros(3)) - g
        assert close(dyn.M(q, p), M), (dyn.M(q, p), M)
        assert close(dyn.g(q, p), g), (dyn.g(q, p), g)
        assert close(dyn.c(q, dq, p), c), (dyn.c(q, dq, p), c)
        pin.forwardKinematics(pm, data, q)
        pin.updateFramePlacements(pm, data)
        assert close(dyn.fk(q, p), data.oMf[tip].translation)
        J = pin.computeFrameJacobian(pm, data, q, tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        assert close(dyn.J(q, p), J)


def planar_parameters(p: np.ndarray) -> np.ndarray:
    """The 2-link arm's p = (L1, L2, m1, m2, I1, I2, g0) inside the spatial arm's."""
    return np.concatenate([p[:6], p[-1:]])


@pytest.mark.parametrize("model", MODELS)
def test_with_the_base_held_the_arm_is_the_two_link_arm(model):
    """dq0 = 0: the (q1, q2) block of M, c and g is the 2-link arm's (I_i its inertia; Ix, Iy, I0 act
    only through dq0), the base row of M couples nothing (M01 = M02 = 0), and the tip is the 2-link
    tip turned about y by q0."""
    spatial, planar = arm_dynamics(model, "c", SPATIAL), load_dynamics(model, "c", 2)
    for q, dq, _, p in random_states(81, SPATIAL, 8):
        dq = dq.copy()
        dq[0] = 0.0
        pp, qp, dqp = planar_parameters(p), q[1:], dq[1:]
        M = spatial.M(q, p)
        assert close(M[1:, 1:], planar.M(qp, pp)) and close(M[0, 1:], np.zeros(2))
        assert close(spatial.g(q, p)[1:], planar.g(qp, pp)) and spatial.g(q, p)[0] == 0.0
        assert close(spatial.c(q, dq, p)[1:], planar.c(qp, dqp, pp))
        r, y, _ = planar.fk(qp, pp)
        assert close(spatial.fk(q, p), np.array([r * np.cos(q[0]), y, -r * np.sin(q[0])]))
        assert close(spatial.energy(q, dq, p), planar.energy(qp, dqp, pp))
        # the base's inertia about the vertical: the planar masses' reach, plus the tensors turned
        if model == "centre_of_mass":
            L1, L2, m1, m2, _, _, Ix1, Ix2, Iy1, Iy2, I0, _ = p
            a1, a2 = q[1], q[1] + q[2]
            reach1, reach2 = L1 / 2 * np.cos(a1), L1 * np.cos(a1) + L2 / 2 * np.cos(a2)
            M00 = (I0 + m1 * reach1**2 + m2 * reach2**2 + Ix1 * np.sin(a1) ** 2 + Iy1 * np.cos(a1) ** 2
                   + Ix2 * np.sin(a2) ** 2 + Iy2 * np.cos(a2) ** 2)
            assert close(M[0, 0], M00)


def test_spatial_arm_names_and_shapes():
    dyn = load_dynamics("centre_of_mass", "casadi", kind="spatial3")
    assert dyn.parameter_names == ("L1", "L2", "m1", "m2", "I1", "I2", "Ix1", "Ix2", "Iy1", "Iy2", "I0", "g0")
    assert dyn.kind == "spatial3" and "coms3" in repr(dyn.function("M"))
    assert repr(dyn) == "Dynamics(model='centre_of_mass', backend='casadi', kind='spatial3')"
    q, p = np.zeros(3), np.ones(12)
    assert dyn.M(q, p).shape == (3, 3) and dyn.J(q, p).shape == (3, 3) and dyn.A(q, p).shape == (1, 3)
    assert dyn.fk(np.zeros((4, 3)), p).shape == (4, 3)  # a batch
    assert load_dynamics("point_mass", "c", kind="planar3") is load_dynamics("point_mass", "c", 3)


def test_spatial_arm_bad_arguments_are_one_line_value_errors():
    with pytest.raises(ValueError, match="kind = 'spatial4' is not known: choose one of planar2, planar3, spatial3"):
        load_dynamics("point_mass", "c", kind="spatial4")
    with pytest.raises(ValueError, match="links = 3 and kind = 'spatial3' disagree"):
        load_dynamics("point_mass", "c", 3, kind="spatial3")
    dyn = load_dynamics("point_mass", "casadi", kind="spatial3")
    with pytest.raises(ValueError, match=r"argument p must have shape \(12,\)"):
        dyn.M(np.zeros(3), np.ones(7))
    with pytest.raises(ValueError, match=r"argument q must have shape \(3,\)"):
        dyn.g(np.zeros(2), np.ones(12))


@pytest.mark.parametrize("backend", ["sympy", "casadi", pytest.param("c", marks=needs_cc)])
def test_at_base_angle_zero_every_kernel_is_finite(backend):
    """q0 = 0 (the arm's plane is the x-y plane) zeroes J's first pivot, -r sin(q0): J is solved by its
    adjugate, so the tip force is finite there and still satisfies J^T F_tip = A^T lambda (3.18)."""
    dyn = arm_dynamics("centre_of_mass", backend, SPATIAL)
    for q, dq, tau, p in random_states(91, SPATIAL, 4):
        q = q.copy()
        q[0] = 0.0
        F = dyn.tip_force(q, dq, tau, p)
        assert np.all(np.isfinite(F))
        lam = dyn.lagrange_multiplier(q, dq, tau, p)
        np.testing.assert_allclose(dyn.J(q, p).T @ F, dyn.A(q, p).ravel() * lam, rtol=1e-9, atol=1e-9)
