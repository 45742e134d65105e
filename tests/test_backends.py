"""Cross-backend agreement and an independent rigid-body library (Pinocchio) as an oracle."""

from __future__ import annotations

import numpy as np
import pytest

from vangogh_codegen import load_dynamics, quanser_parameters
from conftest import ARMS, needs_cc, random_states, require

QUANTITIES = {
    "M": ("q", "p"), "C": ("q", "dq", "p"), "c": ("q", "dq", "p"), "g": ("q", "p"), "fk": ("q", "p"),
    "J": ("q", "p"), "Jdot": ("q", "dq", "p"), "A": ("q", "p"), "Adot": ("q", "dq", "p"),
    "forward_dynamics": ("q", "dq", "tau", "p"), "lagrange_multiplier": ("q", "dq", "tau", "p"),
    "constrained_forward_dynamics": ("q", "dq", "tau", "p"), "tip_force": ("q", "dq", "tau", "p"),
    "impact_projection": ("q", "dq", "p"), "energy": ("q", "dq", "p"),
}  # fmt: skip


def close(a, b, rtol=1e-12):
    scale = max(1.0, np.abs(b).max())
    return np.abs(a - b).max() <= rtol * scale


def assert_backends_agree(ref, dyn, other: str, states) -> None:
    """Every quantity of QUANTITIES of ``dyn`` (the ``other`` backend) equals SymPy's ``ref`` to 1e-12 at
    each of ``states`` ((q, dq, tau, p) tuples)."""
    for q, dq, tau, p in states:
        vals = {"q": q, "dq": dq, "tau": tau, "p": p}
        for name, args in QUANTITIES.items():
            a = getattr(dyn, name)(*(vals[x] for x in args))
            b = getattr(ref, name)(*(vals[x] for x in args))
            assert a.shape == b.shape, name
            assert close(a, b), f"{name}: {other} {a} vs sympy {b}"


@pytest.mark.parametrize("model, links", ARMS)
@pytest.mark.parametrize("other", ["casadi", pytest.param("c", marks=needs_cc)])
def test_backends_agree_to_1e_12(model, links, other):
    ref, dyn = load_dynamics(model, "sympy", links), load_dynamics(model, other, links)
    assert_backends_agree(ref, dyn, other, random_states(21, links, 6))


def pinocchio_model(model: str, p: np.ndarray, links: int):
    pin = require("pinocchio")
    L, m, inertia, g0 = p[:links], p[links : 2 * links], p[2 * links : 3 * links], p[-1]
    pm = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for i in range(links):
        jid = pm.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        if model == "point_mass":
            body = pin.Inertia(m[i], np.array([L[i], 0, 0]), np.zeros((3, 3)))
        else:
            body = pin.Inertia(m[i], np.array([L[i] / 2, 0, 0]), np.diag([inertia[i] / 2, inertia[i] / 2, inertia[i]]))
        pm.appendBodyToJoint(jid, body, pin.SE3.Identity())
        parent, placement = jid, pin.SE3(np.eye(3), np.array([L[i], 0, 0]))
    pm.gravity = pin.Motion(np.array([0, -g0, 0]), np.zeros(3))
    return pin, pm, pm.createData()


@pytest.mark.parametrize("model, links", ARMS)
@pytest.mark.parametrize("backend", ["casadi", pytest.param("c", marks=needs_cc)])
def test_pinocchio_agrees_on_M_c_g(model, links, backend):
    dyn = load_dynamics(model, backend, links)
    for q, dq, _, p in random_states(31, links, 6):
        pin, pm, data = pinocchio_model(model, p, links)
        M = pin.crba(pm, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(pm, data, q)
        c = pin.rnea(pm, data, q, dq, np.zeros(links)) - g
        assert close(dyn.M(q, p), M), (dyn.M(q, p), M)
        assert close(dyn.g(q, p), g), (dyn.g(q, p), g)
        assert close(dyn.c(q, dq, p), c), (dyn.c(q, dq, p), c)


def test_quanser_parameters_are_table_4_5():
    np.testing.assert_array_equal(quanser_parameters(), [0.343, 0.267, 1.51, 0.873, 0.0392, 0.00808, 9.81])


@pytest.mark.parametrize("backend", ["sympy", "casadi", pytest.param("c", marks=needs_cc)])
def test_bad_arguments_name_the_argument(backend):
    dyn = load_dynamics("centre_of_mass", backend)
    p = quanser_parameters()
    with pytest.raises(ValueError, match=r"argument q must have shape \(2,\)"):
        dyn.M(np.zeros(3), p)
    with pytest.raises(ValueError, match=r"argument p must have shape \(7,\)"):
        dyn.g(np.zeros(2), p[:5])
    with pytest.raises(ValueError, match="argument dq holds a non-finite value"):
        dyn.c(np.zeros(2), np.array([np.nan, 0.0]), p)
    with pytest.raises(ValueError, match="argument p holds a non-finite value"):
        dyn.M(np.zeros(2), np.full(7, np.inf))
    with pytest.raises(TypeError):
        dyn.M(np.zeros(2))


def test_unknown_names_are_value_errors():
    with pytest.raises(ValueError, match="model = 'planar'"):
        load_dynamics("planar", "c")
    with pytest.raises(ValueError, match="backend = 'julia'"):
        load_dynamics("point_mass", "julia")
    with pytest.raises(ValueError, match="links = 4"):
        load_dynamics("point_mass", "c", links=4)
    with pytest.raises(AttributeError, match="no kernel 'Q'"):
        load_dynamics("point_mass", "casadi").Q


@needs_cc
def test_casadi_backend_compiled_external_and_saved_functions_agree():
    """CasADi's own C code generation loaded with casadi.external, and the Function.save'd SX."""
    from vangogh_codegen.runtime.library import casadi_function

    compiled = casadi_function("com2_forward_dynamics", compiled=True)
    saved = casadi_function("com2_forward_dynamics", compiled=False)
    assert compiled.class_name() != saved.class_name()  # an external, not the loaded SX function
    for q, dq, tau, p in random_states(41, 2, 4):
        a, b = compiled(q, dq, tau, p).full(), saved(q, dq, tau, p).full()
        assert close(a, b)


def test_without_a_c_compiler_the_c_backend_says_so_and_casadi_still_works(tmp_path):
    import subprocess
    import sys

    code = (
        "import numpy as np\n"
        "from vangogh_codegen import load_dynamics, quanser_parameters, BuildError\n"
        "p = quanser_parameters()\n"
        "try:\n"
        "    load_dynamics('centre_of_mass', 'c').M(np.zeros(2), p)\n"
        "    print('NO ERROR')\n"
        "except BuildError as e:\n"
        "    print('BUILD ERROR:', e)\n"
        "print('CASADI', load_dynamics('centre_of_mass', 'casadi').M(np.zeros(2), p)[0, 0])\n"
    )
    env = {**__import__("os").environ, "CC": "no-such-compiler-xyz", "VANGOGH_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "BUILD ERROR: no C compiler found" in proc.stdout
    assert "CASADI 0.28" in proc.stdout


@needs_cc
def test_cffi_fallback_of_the_c_backend_agrees():
    """Where the CPython extension cannot be built (no Python headers), cffi calls the same C."""
    from vangogh_codegen.runtime.dynamics import _cffi_call
    from vangogh_codegen.runtime.library import c_kernels_ffi

    ffi, lib = c_kernels_ffi()
    fd = _cffi_call(ffi, lib.com2_forward_dynamics_checked, "forward_dynamics", [("q", 2), ("dq", 2), ("tau", 2), ("p", 7)], (2,))
    ref = load_dynamics("centre_of_mass", "c")
    for q, dq, tau, p in random_states(51, 2, 4):
        assert close(fd(q, dq, tau, p), ref.forward_dynamics(q, dq, tau, p))
    with pytest.raises(ValueError, match="argument tau holds a non-finite value"):
        fd(q, dq, np.array([0.0, np.inf]), p)
    with pytest.raises(ValueError, match=r"argument p must have shape \(7,\)"):
        fd(q, dq, tau, p[:3])


@needs_cc
def test_a_switched_group_is_computed_only_where_its_switch_is_on(tmp_path):
    """cse_group(x, s) (symbolic/cse_group.py): the C kernel computes x, its sines and cosines included,
    in a block taken only when s != 0, and s * group is then 0 even where x is not finite (here 1/0); with
    s on, the kernel and its batch twin give s x + the rest, as the expression says."""
    import ctypes

    import sympy as sp

    from vangogh_codegen.codegen.c_backend import render_unit
    from vangogh_codegen.runtime.build import compile_library
    from vangogh_codegen.symbolic.cse_group import cse_group
    from vangogh_codegen.symbolic.kernels import Arg, Kernel

    y0, y1, s, a = sp.symbols("y0 y1 s a", real=True)
    group = cse_group(sp.sin(a) / y0 + sp.cos(y1) * y0, s)
    out = sp.Matrix([s * group + y1, sp.cos(y1) + y0])
    kernel = Kernel("toy_switched", (Arg("y", (y0, y1), "state"), Arg("p", (s, a), "parameters")), out, "toy",
                    batch=True)
    c_file = next(p for p in render_unit("toy_unit", "toy", [kernel], tmp_path) if p.suffix == ".c")
    text = c_file.read_text()
    block = text[text.index("if (p[0] != 0.0)"):]
    assert text.index("sin(p[1])") > text.index("if (p[0] != 0.0)")  # the parameter's sine inside the block
    assert "sin(p[1])" in block[: block.index("}")]
    lib_path = tmp_path / "toy.so"
    compile_library("toy", [c_file], lib_path)
    lib = ctypes.CDLL(str(lib_path))
    dp = ctypes.POINTER(ctypes.c_double)
    for s_val, y in ((0.0, (0.0, 0.7)), (2.0, (0.3, 0.7)), (-1.5, (1.1, -0.2))):
        yv, pv, res = (np.ascontiguousarray(v, dtype=float) for v in (y, (s_val, 0.4), np.zeros(2)))
        lib.toy_switched(yv.ctypes.data_as(dp), pv.ctypes.data_as(dp), res.ctypes.data_as(dp))
        want = np.array([(s_val * (np.sin(0.4) / y[0] + np.cos(y[1]) * y[0]) if s_val else 0.0) + y[1],
                         np.cos(y[1]) + y[0]])
        np.testing.assert_allclose(res, want, rtol=1e-15, atol=0)
        ys = np.ascontiguousarray(np.tile(yv, (3, 1)))
        outs = np.zeros((3, 2))
        lib.toy_switched_batch(3, ys.ctypes.data_as(dp), 2, pv.ctypes.data_as(dp), outs.ctypes.data_as(dp), 2)
        np.testing.assert_array_equal(outs, np.tile(res, (3, 1)))  # the batch twin: the same bits
