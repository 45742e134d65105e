"""The painting model's observables, flows, guards and impact reset at fixed states, against the
thesis's equations (3.20-3.31) written out here, independently of the project.

Everything the project computes is read from its compiled C kernels (``<prefix>_painting_observe_<mode>``,
``_flow_<mode>``, ``_guards_<mode>``, ``_reset_impact``, through their ``_checked`` wrappers); every
expected value comes from this file: its own forward kinematics, velocity and mass matrix of the 2-link
arm (both link models), its own brush, friction and paint equations. Entries are found by name through
``painting_layout`` (never by number). Tolerance 1e-12 relative.
"""

from __future__ import annotations

import ctypes
import warnings
import zlib
from math import cos, sin

import numpy as np
import pytest

from conftest import MODELS, needs_cc

pytestmark = needs_cc

RTOL = 1e-12
VY_FLOOR = 1e-3  # m/s, the floor of phi = Vdot / max(|v_y|, 1 mm/s) (docs/MODEL.md)
#: mode -> (contact, snubber) as the thesis's chapter 3 switches the brush's parts on
MODE_PARTS = {"approach": (0, 0), "spring": (1, 0), "snubber": (1, 1), "hard": (1, 1)}
N_STATES_PER_MODE = 6


# ---------------------------------------------------------------------------------------------
# the project's kernels, by name
# ---------------------------------------------------------------------------------------------

def layout(model):
    from vangogh_codegen.model import painting_layout

    return painting_layout(model)


def kernel(model: str, what: str, mode: str | None = None):
    """f(y, P) -> the kernel's output vector, through its ``_checked`` wrapper."""
    from vangogh_codegen.runtime.index import painting_entry
    from vangogh_codegen.runtime.library import c_library

    lay = layout(model)
    name = lay.kernel(what, mode)
    meta = painting_entry(model, lay.kind)["kernels"][name]
    n_out = int(np.prod(meta["shape"]))
    fn = getattr(c_library(), f"{name}_checked")
    dp = ctypes.POINTER(ctypes.c_double)
    fn.argtypes, fn.restype = [dp, dp, dp], ctypes.c_int

    def call(y, P):
        y, P = np.ascontiguousarray(y, float), np.ascontiguousarray(P, float)
        out = np.full(n_out, np.nan)
        rc = fn(y.ctypes.data_as(dp), P.ctypes.data_as(dp), out.ctypes.data_as(dp))
        assert rc == 0, f"{name}_checked rejected input {rc - 1}"
        return out

    return call


# ---------------------------------------------------------------------------------------------
# the oracle: the 2-link arm and the thesis's brush, friction and paint equations
# ---------------------------------------------------------------------------------------------

def tip(q, L1, L2):
    """Tip position (x, y) and Jacobian d(x, y)/dq of the planar 2R arm, angles from the x axis."""
    q1, q12 = q[0], q[0] + q[1]
    pos = np.array([L1 * cos(q1) + L2 * cos(q12), L1 * sin(q1) + L2 * sin(q12)])
    J = np.array([[-L1 * sin(q1) - L2 * sin(q12), -L2 * sin(q12)],
                  [L1 * cos(q1) + L2 * cos(q12), L2 * cos(q12)]])
    return pos, J


def mass_matrix(model, q2, p):
    """M(q) of the 2-link arm: point masses at the link ends, or mass at mid-link with inertia I_i."""
    L1, L2, m1, m2, I1, I2 = (p[k] for k in ("L1", "L2", "m1", "m2", "I1", "I2"))
    c2 = cos(q2)
    if model == "point_mass":
        M11 = m1 * L1**2 + m2 * (L1**2 + L2**2 + 2 * L1 * L2 * c2)
        M12 = m2 * (L2**2 + L1 * L2 * c2)
        M22 = m2 * L2**2
    else:
        r2 = L2 / 2
        M11 = I1 + I2 + m1 * (L1 / 2) ** 2 + m2 * (L1**2 + r2**2 + 2 * L1 * r2 * c2)
        M12 = I2 + m2 * (r2**2 + L1 * r2 * c2)
        M22 = I2 + m2 * r2**2
    return np.array([[M11, M12], [M12, M22]])


def potential(model, q, p):
    """Gravity's potential energy (along -y, zero at y = 0)."""
    L1, L2, m1, m2, g0 = (p[k] for k in ("L1", "L2", "m1", "m2", "g0"))
    s1, s12 = sin(q[0]), sin(q[0] + q[1])
    f = 1.0 if model == "point_mass" else 0.5
    return g0 * (m1 * f * L1 * s1 + m2 * (L1 * s1 + f * L2 * s12))


def expected(model, mode, ys, p):
    """The observables and flow entries of the thesis (3.20-3.31) at the named state ``ys``."""
    c, sn = MODE_PARTS[mode]
    q, dq = np.array([ys["q1"], ys["q2"]]), np.array([ys["dq1"], ys["dq2"]])
    (x, y), J = tip(q, p["L1"], p["L2"])
    dx, dy = J @ dq
    delta = x + p["L_b"] - p["x_c"]                                   # (3.20)
    F_spring = c * p["k1"] * delta                                    # (3.21)
    F_snubber = sn * (p["k2"] * (delta - p["a"]) + p["b2"] * dx)      # (3.22)
    gV = 1 - ys["V"] / p["V_max"]                                     # (3.26)
    sigma = (p["mu"] - p["alpha"]) * gV + p["alpha"]                  # (3.25): alpha wet, mu dry
    g_den = p["L_b"] - p["h"] if p["g_hard"] else p["L_b"]           # (3.29) as printed, or 5.1.4
    z = (p["z_max"] - p["z_min"]) * delta / g_den + p["z_min"]        # (3.28)
    s_w = p["b_w"] * z                                                # (3.29)
    beta = (p["beta_min"] - p["beta_max"]) * gV + p["beta_max"]       # (3.30): beta_max wet
    Vdot = c * s_w * p["eta"] * beta                                  # (3.27)
    obs = dict(
        x=x, y=y, dx=dx, dy=dy, deformation=delta, F_spring=F_spring, F_snubber=F_snubber,
        F_brush=F_spring + F_snubber, F_friction=c * sigma * abs(dy),  # (3.24)
        Vdot=Vdot, sigma=sigma, beta=beta, z=z, stroke_width=s_w,
        phi=Vdot / max(abs(dy), VY_FLOOR),                            # 5.3, the speed's magnitude
        E_kin=0.5 * dq @ mass_matrix(model, q[1], p) @ dq, E_pot=potential(model, q, p),
        E_spring=c * p["k1"] * delta**2 / 2 + sn * p["k2"] * (delta - p["a"]) ** 2 / 2,
    )
    flow = dict(
        q1=dq[0], q2=dq[1], V=-Vdot, s_len=c * abs(dy), area=c * s_w * abs(dy),
        E_fric=c * sigma * dy**2, E_snub=sn * p["b2"] * dx**2, E_damp=p["d"] * (dq @ dq), E_impact=0.0,
    )
    if not (p["def_on"] or p["spd_on"] or p["q_on"]):  # no controller: the torques are the inputs
        obs.update(tau1=p["tau1"], tau2=p["tau2"])
        flow["W_tau"] = p["tau1"] * dq[0] + p["tau2"] * dq[1]
    return obs, flow


# ---------------------------------------------------------------------------------------------
# random states: each mode's deformation range, its tip velocity, random brush and paint
# ---------------------------------------------------------------------------------------------

def base_parameters(preset):
    from vangogh_codegen import Scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return np.asarray(Scenario.preset(preset).hybrid_parameters(), float)


def random_case(rng, model, mode, preset, delta=None, dx=None):
    """(y, P, named y, named P): a state of ``mode`` (the canvas placed so that delta is in the mode's
    range, or ``delta(p)``) with random brush, canvas and paint parameters."""
    lay = layout(model)
    P = base_parameters(preset)
    p = dict(zip(lay.parameter_names, P))
    L_b = rng.uniform(0.03, 0.06)
    p.update(
        L_b=L_b, b_w=rng.uniform(0.008, 0.02), V_max=rng.uniform(2e-6, 2e-5),
        k1=rng.uniform(10, 80), k2=rng.uniform(10, 80), b2=rng.uniform(20, 200),
        a=rng.uniform(0.3, 0.6) * L_b, h=rng.uniform(0.1, 0.3) * L_b,
        alpha=rng.uniform(1, 10), mu=rng.uniform(12, 40), eta=rng.uniform(1e-4, 5e-4),
        z_min=rng.uniform(0.8, 1.2), z_max=rng.uniform(1.3, 2.0),
        beta_min=rng.uniform(0.1, 0.4), beta_max=rng.uniform(0.6, 1.0), d=rng.uniform(0.5, 1.0),
        g_hard=float(rng.integers(2)),  # both readings of g (brush.width_reading)
    )
    q = np.array([rng.uniform(-1.7, -0.9), rng.uniform(0.2, 1.0)])
    (x, _), J = tip(q, p["L1"], p["L2"])
    a, hard = p["a"], p["L_b"] - p["h"]
    if delta is not None:
        delta = delta(p)
    else:
        delta = {"approach": -rng.uniform(0.002, 0.05), "spring": rng.uniform(0.1, 0.9) * a,
                 "snubber": a + rng.uniform(0.1, 0.9) * (hard - a), "hard": hard}[mode]
    p["x_c"] = x + p["L_b"] - delta
    if dx is None:
        dx = rng.choice([-1, 1]) * rng.uniform(0.01, 0.1)
    # v_y: either sign, and sometimes under the 1 mm/s floor of phi
    vy = rng.choice([rng.uniform(0.01, 0.15), -rng.uniform(0.01, 0.1), rng.uniform(1e-4, 9e-4)])
    dq = np.linalg.solve(J, [dx, vy])
    ys = dict.fromkeys(lay.state_names, 0.0)
    ys.update(q1=q[0], q2=q[1], dq1=dq[0], dq2=dq[1], V=rng.uniform(0.02, 1.0) * p["V_max"],
              E_impact=rng.uniform(0, 0.1), W_tau=rng.uniform(-1, 1))
    y = np.array([ys[n] for n in lay.state_names])
    P = np.array([p[n] for n in lay.parameter_names])
    return y, P, ys, p


def assert_close(got, want, what):
    got, want = float(got), float(want)
    assert abs(got - want) <= RTOL * abs(want), f"{what}: project {got!r}, thesis {want!r}"


CASES = [(m, mode, preset) for m in MODELS for mode in MODE_PARTS for preset in ("s2", "s6-quality-control")]


@pytest.mark.parametrize("model, mode, preset", CASES)
def test_observables_and_flow_are_the_thesis_equations(model, mode, preset):
    lay = layout(model)
    observe, flow = kernel(model, "observe", mode), kernel(model, "flow", mode)
    rng = np.random.default_rng(zlib.crc32(f"{model} {mode} {preset}".encode()))
    for _ in range(N_STATES_PER_MODE):
        y, P, ys, p = random_case(rng, model, mode, preset)
        want_obs, want_flow = expected(model, mode, ys, p)
        got_obs, got_flow = observe(y, P), flow(y, P)
        for name, want in want_obs.items():
            assert_close(got_obs[lay.observable(name)], want, f"{mode} {name}")
        for name, want in want_flow.items():
            assert_close(got_flow[lay.state(name)], want, f"{mode} d{name}/dt")


@pytest.mark.parametrize("model", MODELS)
def test_guards_lie_on_the_thesis_switching_surfaces(model):
    """Each mode's guards (0 on the switching surface) include the thesis's: delta = 0 at first touch
    and contact loss, delta = a where the snubber engages and releases, delta = L_b - h at the hard
    point, V = 0 when the brush is dry (guards may come in any order)."""
    rng = np.random.default_rng(7)
    for mode in MODE_PARTS:
        guards = kernel(model, "guards", mode)
        for _ in range(N_STATES_PER_MODE):
            y, P, ys, p = random_case(rng, model, mode, "s2")
            delta = tip([ys["q1"], ys["q2"]], p["L1"], p["L2"])[0][0] + p["L_b"] - p["x_c"]
            a, hard = p["a"], p["L_b"] - p["h"]
            want = {"approach": [delta], "spring": [-delta, delta - a, -ys["V"]],
                    "snubber": [a - delta, delta - hard, -ys["V"]], "hard": [-ys["V"]]}[mode]
            got = guards(y, P)
            for w in want:
                assert np.min(np.abs(got - w)) <= 1e-14, f"{mode}: no guard {w!r} among {got}"


@pytest.mark.parametrize("model", MODELS)
def test_snubber_engages_continuously_at_delta_a(model):
    """At delta = a the spring and the snubber mode give the same spring force and stored energy; the
    snubber adds only its damper b2 ddelta (nothing when ddelta = 0)."""
    lay = layout(model)
    spring, snubber = kernel(model, "observe", "spring"), kernel(model, "observe", "snubber")
    rng = np.random.default_rng(11)
    for _ in range(N_STATES_PER_MODE):
        y, P, ys, p = random_case(rng, model, "snubber", "s2", delta=lambda p: p["a"])
        o1, o2 = spring(y, P), snubber(y, P)
        dx = o1[lay.observable("dx")]
        F = lambda o, n: o[lay.observable(n)]  # noqa: E731
        assert abs(F(o1, "deformation") - p["a"]) <= 1e-15 and abs(dx) >= 0.01
        assert abs(F(o2, "F_brush") - F(o1, "F_brush") - p["b2"] * dx) <= 1e-12 * abs(F(o1, "F_brush"))
        assert abs(F(o2, "F_snubber") - p["b2"] * dx) <= 1e-12 * abs(F(o1, "F_brush"))
        assert abs(F(o2, "E_spring") - F(o1, "E_spring")) <= 1e-12 * F(o1, "E_spring")
    # and with ddelta = 0 the brush force does not jump at all
    y, P, ys, p = random_case(rng, model, "snubber", "s2", delta=lambda p: p["a"], dx=0.0)
    o1, o2 = spring(y, P), snubber(y, P)
    assert abs(o2[lay.observable("F_brush")] - o1[lay.observable("F_brush")]) <= 1e-12 * abs(o1[lay.observable("F_brush")])


@pytest.mark.parametrize("model", MODELS)
def test_impact_reset_books_the_lost_kinetic_energy(model):
    """The inelastic impact onto the hard point: dq+ has no x velocity (A dq+ = 0), q and every other
    state unchanged, and E_impact jumps by 1/2 (dq- - dq+)^T M (dq- - dq+) = T(dq-) - T(dq+)."""
    lay = layout(model)
    reset = kernel(model, "reset", "impact")
    rng = np.random.default_rng(13)
    iq = [lay.state(n) for n in ("dq1", "dq2")]
    for _ in range(2 * N_STATES_PER_MODE):
        y, P, ys, p = random_case(rng, model, "hard", "s6-quality-control", dx=rng.uniform(0.005, 0.2))
        out = reset(y, P)
        q, dq_minus, dq_plus = y[[lay.state("q1"), lay.state("q2")]], y[iq], out[iq]
        (_, _), J = tip(q, p["L1"], p["L2"])
        M = mass_matrix(model, q[1], p)
        assert abs(J[0] @ dq_plus) <= 1e-12 * np.abs(J[0] * dq_minus).max()
        jump = dq_minus - dq_plus
        lost = 0.5 * jump @ M @ jump
        assert lost > 0
        assert_close(out[lay.state("E_impact")] - y[lay.state("E_impact")], lost, "E_impact jump")
        assert_close(lost, 0.5 * dq_minus @ M @ dq_minus - 0.5 * dq_plus @ M @ dq_plus, "T- - T+")
        others = [i for i in range(len(y)) if i not in iq and i != lay.state("E_impact")]
        np.testing.assert_array_equal(out[others], y[others])
