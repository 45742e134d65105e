"""The CasADi face of the toolchain: symbolic kernels, their derivatives (SX and compiled), Opti with
IPOPT over both forms, and the painting automaton's saved Functions against the C kernels."""

from __future__ import annotations

import ctypes

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from conftest import needs_cc

from vangogh_codegen import Scenario, load_dynamics, quanser_parameters
from vangogh_codegen.runtime.dynamics import painting_functions
from vangogh_codegen.runtime.index import arm_kernels, painting_entry
from vangogh_codegen.runtime.library import c_library

P = quanser_parameters()
FORMS = [pytest.param(True, marks=needs_cc, id="compiled"), pytest.param(False, id="sx")]


@pytest.fixture(scope="module")
def dyn():
    return load_dynamics("centre_of_mass", "casadi")


@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
def test_kernels_take_symbols_and_return_the_same_type(dyn, sym):
    q, dq = sym.sym("q", 2), sym.sym("dq", 2)
    M, c = dyn.M(q, P), dyn.c(q, dq, P)
    assert isinstance(M, sym) and isinstance(c, sym) and M.shape == (2, 2) and c.shape == (2, 1)
    # composed: the kinetic energy from M against the energy kernel, at a numeric point
    T = ca.Function("T", [q, dq], [0.5 * ca.dot(dq, ca.mtimes(M, dq))])
    q0, dq0 = np.array([-1.3, 0.5]), np.array([0.2, -0.1])
    assert float(T(q0, dq0)) == pytest.approx(dyn.energy(q0, dq0, P)[0], rel=1e-12)
    assert isinstance(dyn.M(ca.DM(q0), P), ca.DM)
    assert isinstance(dyn.M(q0, P), np.ndarray)  # NumPy in -> NumPy out, as before


def test_function_accepts_every_name_and_says_which_exist(dyn):
    names = ("M", "mass_matrix", "com2_mass_matrix")
    assert {dyn.function(n, compiled=False).name() for n in names} == {"com2_mass_matrix"}
    with pytest.raises(ValueError, match="no kernel 'Q'"):
        dyn.function("Q")


@pytest.mark.parametrize("compiled", FORMS)
def test_jacobians_against_sympy_and_the_jacobian_kernel(dyn, compiled):
    from vangogh_codegen.symbolic.kernels import arm

    a = arm("centre_of_mass", 2)
    q = ca.MX.sym("q", 2)
    dg = ca.Function("dg", [q], [ca.jacobian(dyn.function("g", compiled)(q, P), q)])
    dfk = ca.Function("dfk", [q], [ca.jacobian(dyn.function("fk", compiled)(q, P), q)])
    ref = sp.lambdify([list(a.q), list(a.p)], a.g.jacobian(a.q), modules="numpy")
    for q0 in np.random.default_rng(3).uniform(-np.pi, np.pi, (5, 2)):
        np.testing.assert_allclose(dg(q0).full(), ref(q0, P), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(dfk(q0).full()[:2], dyn.J(q0, P), rtol=1e-12, atol=1e-12)


def least_gravity_torque(compiled: bool, target=(0.35, 0.1)):
    """The 3-link joint angles that hold the tip at ``target`` with the least squared gravity torque."""
    d3 = load_dynamics("centre_of_mass", "casadi", links=3)
    p3 = np.array([0.343, 0.267, 0.2, 1.51, 0.873, 0.4, 0.0392, 0.00808, 0.002, 9.81])
    opti = ca.Opti()
    q = opti.variable(3)
    opti.minimize(ca.sumsqr(d3.function("g", compiled)(q, p3)))
    opti.subject_to(d3.function("fk", compiled)(q, p3)[:2] == ca.DM(target))
    opti.set_initial(q, [-0.5, 1.5, 0.5])
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    sol = opti.solve()
    return sol.value(q), d3, p3


@pytest.mark.parametrize("compiled", FORMS)
def test_opti_least_gravity_torque_with_ipopt(compiled):
    q, d3, p3 = least_gravity_torque(compiled)
    np.testing.assert_allclose(d3.fk(q, p3)[:2], (0.35, 0.1), atol=1e-9)
    sx, _, _ = least_gravity_torque(False)
    np.testing.assert_allclose(q, sx, atol=1e-7)
    # a local minimum along the constraint: the elbow-plus-wrist self-motion raises the cost
    best = np.sum(d3.g(q, p3) ** 2)
    J = d3.J(q, p3)[:2]
    null = np.linalg.svd(J)[2][-1]
    for s in (-1e-3, 1e-3):
        qs = q + s * null
        for _ in range(5):  # back onto the constraint (Gauss-Newton)
            qs -= np.linalg.pinv(d3.J(qs, p3)[:2]) @ (d3.fk(qs, p3)[:2] - (0.35, 0.1))
        assert np.sum(d3.g(qs, p3) ** 2) > best


@needs_cc
@pytest.mark.parametrize("model", ["point_mass", "centre_of_mass"])
def test_painting_functions_give_the_c_kernels_numbers(model):
    meta = painting_entry(model)["kernels"]
    fns = painting_functions(model)
    assert set(fns) == set(meta)
    scenario = Scenario.preset("s6-quality-control").with_overrides({"arm.model": model})
    p = np.ascontiguousarray(scenario.hybrid_parameters(), dtype=float)
    y0 = scenario.initial_state()
    rng = np.random.default_rng(7)
    lib, dp = c_library(), ctypes.POINTER(ctypes.c_double)
    for _ in range(5):
        y = np.ascontiguousarray(y0 + rng.normal(0, 0.05, y0.size) * np.maximum(np.abs(y0), 1.0))
        for name, f in fns.items():
            rows, cols = meta[name]["shape"]
            out = np.empty(rows * cols)
            getattr(lib, name)(y.ctypes.data_as(dp), p.ctypes.data_as(dp), out.ctypes.data_as(dp))
            got = f(y, p).full().ravel()  # C is row-major, as full().ravel()
            np.testing.assert_allclose(got, out, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(out).max()),
                                       err_msg=name)


@needs_cc
def test_the_compiled_library_carries_every_kernels_derivatives():
    from vangogh_codegen.runtime.library import casadi_library_path

    lib = ctypes.CDLL(str(casadi_library_path()))
    names = list(arm_kernels())
    symbols = [f"{d}{n}" for n in names for d in ("", "jac_", "fwd1_", "adj1_", "fwd1_adj1_")]
    missing = [s for s in symbols if not hasattr(lib, s)]
    assert not missing
