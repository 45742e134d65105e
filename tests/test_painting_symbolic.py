"""The painting model's SymPy (``symbolic/painting.py``) at random states and parameters, in every mode,
against independent equations: no regeneration, no compiler. It is the fast oracle of the model's
mutation run (docs/MUTANTS.md): a mutant of painting.py takes seconds here instead of a regeneration,
a rebuild and three test files.

What is evaluated is what the emitters print: ``kernels.painting_kernels(model)``, every kernel (flow,
guards, flow_guards, observe, project, the resets) with its inputs, and ``kernels.painting_system(model)``,
the automaton (each guard's target and reset as the C mode table has them), built from a fresh
``PaintingModel`` and ``lambdify``-ed. Every kernel the C and CasADi backends print is one of these
matrices, so a mutant that changes any kernel's value somewhere changes one of them there.

The expected values come from elsewhere: ``test_observables.expected`` (the thesis's 3.20-3.31), the
controllers and the actuator saturation of docs/MODEL.md ("Controllers") written out here, the 2R arm's
Coriolis and gravity torques in closed form (its M from ``test_observables``), the hard point's
constraint as the KKT system solved by NumPy, the impact and the projection from their definitions; the
approach controller (docs/MODEL.md, "Approach controller") from its equations: the minimum-jerk path as
the quintic solved here from its six boundary conditions, the computed torque with its own Jdot dq and
J^-1 scaled by its determinant's floor, the handover at first touch from its formula and, separately, by
its purpose (the torque does not jump). The controller parameters are random (each loop on or off, its
output saturated or not, kd and ki zero or not, the joint torques saturated or not, both hard-point kinds,
the approach controller on or off, its clock before, on and past its path or after a contact, J^-1's
floor active or not) and the tests count that every branch was seen.

The model's ``Min``/``Max`` are ``symbolic/saturation.py``'s (no factoring on construction): a fresh
``PaintingModel`` is built in about a second, as the pipeline builds it.
"""

from __future__ import annotations

import dataclasses
import zlib
from math import cos, sin

import numpy as np
import pytest
import sympy as sp

from test_observables import MODE_PARTS, expected, mass_matrix, random_case, tip

#: the centre-of-mass arm first: a mutant run stops at the first failure, and it has every arm parameter
MODELS = ("centre_of_mass", "point_mass")
#: the modes with the most physics first (a mutant run stops at the first failure)
MODES = ("snubber", "hard", "spring", "approach")
N_CASES = 40  # random states per mode and model
RTOL, ATOL = 1e-9, 1e-12  # SI; lambdify's NumPy against this file's NumPy: rounding only


# ---------------------------------------------------------------------------------------------
# the kernels, as the emitters get them
# ---------------------------------------------------------------------------------------------

def lambdified(kernel):
    f = sp.lambdify([list(a.symbols) for a in kernel.inputs], kernel.output,
                    modules=[{"cse_group": lambda v, *switch: v}, "numpy"], cse=True)  # a CSE boundary: the identity
    return lambda *args: np.asarray(f(*args), float).reshape(-1)


@dataclasses.dataclass
class Built:
    model: str
    pm: object
    layout: object
    kernels: dict  # name -> Kernel
    system: object  # kernels.HybridSpec
    fns: dict = dataclasses.field(default_factory=dict)  # name -> f(y, P), lambdified when first used

    def fn(self, name):
        if name not in self.fns:
            self.fns[name] = lambdified(self.kernels[name])
        return self.fns[name]

    def __call__(self, what, mode=None):
        return self.fn(self.layout.kernel(what, mode))


def build(model: str, layout=None) -> Built:
    """The kernels and the automaton of a fresh ``PaintingModel`` (of the module as it is imported now: a
    mutant's, in the mutation run), through ``kernels.py``'s own functions; on ``layout`` instead of its
    kind's if given."""
    from vangogh_codegen.symbolic import kernels, painting
    from vangogh_codegen.symbolic.painting import PaintingModel

    kind = PaintingModel.KIND  # the 2-link arm's, with the approach controller
    own = painting.painting_layout
    if layout is not None:  # the module reads its layout through this name
        painting.painting_layout = lambda m, k: layout
    try:
        pm = PaintingModel(model)
    finally:
        painting.painting_layout = own
    cached = kernels.painting
    kernels.painting = lambda m, k=kind: pm  # painting_kernels and painting_system read the model through it
    try:
        ks = kernels.painting_kernels(model, kind)
        system = kernels.painting_system.__wrapped__(model, kind)
    finally:
        kernels.painting = cached
    by_name = {k.name: k for k in ks}
    assert len(by_name) == len(ks), "two kernels share a name"
    return Built(model, pm, pm.layout, by_name, system)


@pytest.fixture(scope="module", params=MODELS)
def built(request):
    return build(request.param)


# ---------------------------------------------------------------------------------------------
# the oracle: the controllers (docs/MODEL.md) and the arm's dynamics, written out here
# ---------------------------------------------------------------------------------------------

def clip(v, lo, hi):
    return min(max(v, lo), hi)


def pid(p, pre, e, I, f, active, feedforward=0.0):
    """u, dI/dt, df/dt of one loop: u_raw = ff + kp e + ki I + kd (e - f) / t_f, u = clip(u_raw, +-umax),
    dI = e + kaw (u - u_raw), df = (e - f) / t_f when kd > 0; all 0 when the loop is inactive."""
    kd, t_f = p[pre + "_kd"], p["t_f"]
    u_raw = feedforward + p[pre + "_kp"] * e + p[pre + "_ki"] * I + kd * (e - f) / t_f
    u = clip(u_raw, -p[pre + "_umax"], p[pre + "_umax"])
    if not active:
        return 0.0, 0.0, 0.0, False
    return u, e + p[pre + "_kaw"] * (u - u_raw), ((e - f) / t_f if kd > 0 else 0.0), u != u_raw


def coriolis_gravity(model, q, dq, p):
    """c(q, dq) + g(q) of the 2R arm: M depends on q2 through m2 L1 r2 cos q2 (r2 the distance of link 2's
    mass from the elbow), so c = hh (2 dq1 dq2 + dq2^2, -dq1^2) with hh = -m2 L1 r2 sin q2; g = dV/dq."""
    L1, L2, m1, m2, g0 = (p[k] for k in ("L1", "L2", "m1", "m2", "g0"))
    f = 1.0 if model == "point_mass" else 0.5
    hh = -m2 * L1 * (f * L2) * sin(q[1])
    c = np.array([hh * (2 * dq[0] * dq[1] + dq[1] ** 2), -hh * dq[0] ** 2])
    c1, c12 = cos(q[0]), cos(q[0] + q[1])
    g = g0 * np.array([m1 * f * L1 * c1 + m2 * (L1 * c1 + f * L2 * c12), m2 * f * L2 * c12])
    return c + g


def quintic(p0, v0, pT, vT, T, t):
    """(position, velocity, acceleration) at time t of the polynomial of degree 5 with p(0) = p0,
    p'(0) = v0, p''(0) = 0, p(T) = pT, p'(T) = vT, p''(T) = 0 (the minimum-jerk path between two states
    at rest in acceleration, docs/MODEL.md's "Approach controller"): its six coefficients solved here from
    the six conditions."""
    def rows(t):
        return ([1, t, t**2, t**3, t**4, t**5], [0, 1, 2 * t, 3 * t**2, 4 * t**3, 5 * t**4],
                [0, 0, 2, 6 * t, 12 * t**2, 20 * t**3])

    coef = np.linalg.solve(np.array([*rows(0.0), *rows(T)], float), [p0, v0, 0.0, pT, vT, 0.0])
    return tuple(float(np.dot(r, coef)) for r in rows(t))


def approach_torque(model, ys, p, seen=None):
    """The approach controller's torque (docs/MODEL.md, Approach controller), before the joints' limits:
    tau = M J^-1 (a_d - Jdot dq) + c + g + d dq, a_d = a_ref + kd (v_ref - v) + kp (p_ref - p), the
    reference the minimum-jerk path from the start configuration (ap_q, ap_dq) to (x_c - L_b, ap_y) at
    t = ap_T with velocity (ap_v, 0), its clock t_a = f_def held in [0, ap_T] and at ap_T once a contact has
    painted (s_len > 0); J^-1 with the determinant's floor: J^-1 (det J)^2 / max((det J)^2, (L1 L2 sing_eps)^2),
    det J = L1 L2 sin q2 for the 2R arm."""
    L1, L2, T = p["L1"], p["L2"], p["ap_T"]
    q, dq = np.array([ys["q1"], ys["q2"]]), np.array([ys["dq1"], ys["dq2"]])
    q0, dq0 = np.array([p["ap_q1"], p["ap_q2"]]), np.array([p["ap_dq1"], p["ap_dq2"]])
    (p_start, J0), (pos, J) = tip(q0, L1, L2), tip(q, L1, L2)
    v_start, v = J0 @ dq0, J @ dq
    t_a = T if ys["s_len"] > 0 else min(max(ys["f_def"], 0.0), T)
    target, v_target = (p["x_c"] - p["L_b"], p["ap_y"]), (p["ap_v"], 0.0)
    ref = np.array([quintic(p_start[i], v_start[i], target[i], v_target[i], T, t_a) for i in range(2)])  # axis, k
    a_d = ref[:, 2] + p["ap_kd"] * (ref[:, 1] - v) + p["ap_kp"] * (ref[:, 0] - pos)
    q12, dq12 = q[0] + q[1], dq[0] + dq[1]  # Jdot dq: the tip's acceleration at ddq = 0
    Jdot_dq = np.array([-L1 * cos(q[0]) * dq[0] ** 2 - L2 * cos(q12) * dq12**2,
                        -L1 * sin(q[0]) * dq[0] ** 2 - L2 * sin(q12) * dq12**2])
    shrink = min(1.0, (sin(q[1]) / p["sing_eps"]) ** 2)  # det^2 / max(det^2, floor^2)
    M = mass_matrix(model, q[1], p)
    tau = M @ (np.linalg.inv(J) * shrink) @ (a_d - Jdot_dq) + coriolis_gravity(model, q, dq, p) + p["d"] * dq
    if seen is not None:
        k = ("ap", "touched" if ys["s_len"] > 0 else "before" if ys["f_def"] < 0 else
             "after" if ys["f_def"] > T else "on the path", shrink < 1)
        seen[k] = seen.get(k, 0) + 1
    return tau


def handover(model, ys, p, seen=None):
    """The contact reset's integrator steps (docs/MODEL.md, Approach controller, Handover): with
    dtau = tau_approach - (tau1, tau2) (tau_approach the approach mode's delivered torque), b = J M^-1 dtau,
    G = J M^-1 J^T: u_def = b_x / G_xx, u_spd = b_y - G_yx u_def, I += (u - u_raw) / ki with u_raw the loop's
    output just after the reset (its derivative term 0, f_q = e_q); a loop that is off or has ki = 0, or
    ap_on = 0, takes no share. Returns {I_def: step, I_spd: step}."""
    q = np.array([ys["q1"], ys["q2"]])
    M, J = mass_matrix(model, q[1], p), tip(q, p["L1"], p["L2"])[1]
    tau_a = np.array([oracle(model, "approach", ys, p)[0][k] for k in ("tau1", "tau2")])
    dtau = tau_a - [p["tau1"], p["tau2"]]
    b, G = J @ np.linalg.solve(M, dtau), J @ np.linalg.solve(M, J.T)
    after = oracle(model, "spring", dict(ys, f_q=oracle(model, "spring", ys, p)[2]["e_q"]), p)[3]
    share = {pre: bool(p["ap_on"] and p[pre + "_on"] and p[pre + "_ki"] > 0) for pre in ("def", "spd")}
    u = {"def": b[0] / G[0, 0] if share["def"] else 0.0}
    u["spd"] = b[1] - G[1, 0] * u["def"] if share["spd"] else 0.0
    if seen is not None:
        seen[tuple(share.values())] = seen.get(tuple(share.values()), 0) + 1
    return {f"I_{pre}": (u[pre] - after[pre]) / p[pre + "_ki"] if share[pre] else 0.0 for pre in ("def", "spd")}


def oracle(model, mode, ys, p, seen=None):
    """Every observable and every flow entry of ``mode`` at the named state ``ys`` and parameters ``p``."""
    obs, flow = expected(model, mode, ys, p)
    c, sn = MODE_PARTS[mode]
    hard = mode == "hard"
    q, dq = np.array([ys["q1"], ys["q2"]]), np.array([ys["dq1"], ys["dq2"]])
    _, J = tip(q, p["L1"], p["L2"])
    dx, dy = J @ dq
    delta, phi = obs["deformation"], obs["phi"]
    M = mass_matrix(model, q[1], p)
    seen = {} if seen is None else seen

    def count(k):
        seen[k] = seen.get(k, 0) + 1

    # quality loop -> the setpoints of the other two
    qa = c * p["q_on"]
    e_q = p["q_phi"] - phi
    u_q, dI_q, df_q, sat_q = pid(p, "q", e_q, ys["I_q"], ys["f_q"], qa)
    vy_d = clip(p["spd_vy"] - u_q, p["vy_min"], p["vy_max"]) if qa else p["spd_vy"]
    rate_d = clip(p["def_rate"] + p["q_def_gain"] * u_q, p["def_rate_min"], p["def_rate_max"]) if qa else p["def_rate"]
    # deformation-rate loop, landing softly on the hard point
    delta_hard = p["L_b"] - p["h"]
    if hard:
        rate_eff = p["def_land"]
    else:
        rate_eff = min(rate_d, max(p["def_land"], rate_d * (delta_hard - delta) / p["def_ramp"]))
        count(("landing", rate_eff == rate_d, rate_eff == p["def_land"]))
    e_def = rate_eff - dx
    F_ff = obs["F_spring"] + sn * (p["k2"] * (delta - p["a"]) + p["b2"] * rate_eff)
    def_active = c * p["def_on"] * ((1 - p["hard_held"]) if hard else 1)
    u_def, dI_def, df_def, sat_def = pid(p, "def", e_def, ys["I_def"], ys["f_def"], def_active, F_ff)
    u_at_reset = {"def": F_ff + p["def_kp"] * e_def + p["def_ki"] * ys["I_def"]}  # no derivative term
    # painting-speed loop: a y acceleration through M J^-1
    e_spd = vy_d - dy
    spd_active = c * p["spd_on"]
    u_spd, dI_spd, df_spd, sat_spd = pid(p, "spd", e_spd, ys["I_spd"], ys["f_spd"], spd_active)
    u_at_reset["spd"] = p["spd_kp"] * e_spd + p["spd_ki"] * ys["I_spd"]
    tau_raw = np.array([p["tau1"], p["tau2"]]) + J[0] * u_def + M @ np.linalg.solve(J, [0.0, u_spd])
    if mode == "approach" and p["ap_on"]:  # the approach controller replaces the constant torques
        tau_raw = approach_torque(model, ys, p, seen)
    tau_max = np.array([p["tau_max1"], p["tau_max2"]])
    tau = np.clip(tau_raw, -tau_max, tau_max)
    dtau = tau - tau_raw
    dI_def += def_active * p["def_kaw"] * np.linalg.solve(J.T, dtau)[0]
    dI_spd += spd_active * p["spd_kaw"] * (J @ np.linalg.solve(M, dtau))[1]
    for name, on, sat in (("q", qa, sat_q), ("def", def_active, sat_def), ("spd", spd_active, sat_spd)):
        count((name, bool(on), sat, bool(p[name + "_kd"] > 0)))
    count(("tau", tuple(bool(v) for v in dtau != 0)))
    if mode == "approach":
        count(("ap tau", bool(p["ap_on"]), tuple(bool(v) for v in dtau != 0)))
    # the arm: M ddq = tau - d dq + J^T (-F_brush, -sigma v_y) - c - g (+ the hard point's constraint)
    rhs = tau - p["d"] * dq + J.T @ [-obs["F_brush"], -c * obs["sigma"] * dy] - coriolis_gravity(model, q, dq, p)
    if hard:  # [M A^T; A 0] (ddq, lambda) = (rhs, -Adot dq), A = J[0] (the tip's x), Adot dq from x's second derivative
        L1, L2, q12, dq12 = p["L1"], p["L2"], q[0] + q[1], dq[0] + dq[1]
        Adot_dq = -L1 * cos(q[0]) * dq[0] ** 2 - L2 * cos(q12) * dq12**2
        K = np.block([[M, J[0].reshape(2, 1)], [J[0].reshape(1, 2), np.zeros((1, 1))]])
        *ddq, lam = np.linalg.solve(K, [*rhs, -Adot_dq])
        count(("hard", p["hard_held"], lam > 0))
    else:
        ddq, lam = np.linalg.solve(M, rhs), 0.0
    obs.update(tau1=tau[0], tau2=tau[1], rate_d=rate_eff, vy_d=vy_d, lambda_=lam,
               F_tip_x=lam, F_tip_y=0.0)  # F_tip = J^-T A^T lambda = (lambda, 0): A is J's x row (3.19)
    # f_def runs as the approach controller's clock in the approach mode (its filter is idle there)
    flow.update(dq1=ddq[0], dq2=ddq[1], I_def=dI_def, I_spd=dI_spd, I_q=dI_q, f_def=df_def + (1 - c) * p["ap_on"], f_spd=df_spd,
                f_q=df_q, W_tau=tau @ dq)
    errors = dict(e_def=e_def, e_spd=e_spd, e_q=e_q, lam=lam)
    return obs, flow, errors, u_at_reset


def loguniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def controlled_case(rng, model, mode, clock=None):
    """random_case's state and brush, with random controllers: every loop on or off, its gains, saturation
    (often active), kd and ki zero or not, its integrator and filter states; the joint torques and their
    limits; the approach controller on or off, its path (start, target, time, gains), its clock f_def
    before, on and past the path (``clock``; by default in the approach mode only), a contact painted or
    not (s_len), the singularity floor of J^-1 active or not."""
    lay = _layout(model)
    y, P, ys, p = random_case(rng, model, mode, "s6-quality-control")
    for pre, kp, umax in (("def", 1e3, (0.3, 100.0)), ("spd", 50.0, (0.3, 100.0)), ("q", 1e4, (0.01, 10.0))):
        p[pre + "_on"] = float(rng.random() < 0.8)
        p[pre + "_kp"] = kp * rng.uniform(0.2, 2.0)
        p[pre + "_ki"] = 0.0 if rng.random() < 0.15 else kp * rng.uniform(0, 20)
        p[pre + "_kd"] = 0.0 if rng.random() < 0.3 else kp * rng.uniform(1e-3, 1e-2)
        p[pre + "_umax"] = loguniform(rng, *umax)
        p[pre + "_kaw"] = rng.uniform(0, 0.1) / kp
    p.update(
        q_phi=rng.uniform(2e-5, 8e-5), q_def_gain=rng.uniform(0.05, 0.5), spd_vy=rng.uniform(0.02, 0.12),
        vy_min=rng.uniform(0.005, 0.03), vy_max=rng.uniform(0.06, 0.15), def_rate=rng.uniform(0.005, 0.04),
        def_rate_min=rng.uniform(0, 0.004), def_rate_max=rng.uniform(0.02, 0.05), t_f=rng.uniform(0.005, 0.05),
        def_land=rng.uniform(0.001, 0.004), def_ramp=rng.uniform(0.002, 0.05) * p["L_b"] / 0.05,
        hard_held=float(rng.integers(2)), tau1=rng.uniform(-2, 5), tau2=rng.uniform(-2, 3),
        tau_max1=loguniform(rng, 1.0, 50.0), tau_max2=loguniform(rng, 1.0, 50.0),
    )
    ys.update(I_def=rng.uniform(-1, 1) * 1e-3, I_spd=rng.uniform(-1, 1) * 1e-2, I_q=rng.uniform(-1, 1) * 1e-6,
              f_def=rng.uniform(-0.05, 0.05), f_spd=rng.uniform(-0.1, 0.1), f_q=rng.uniform(-5e-5, 5e-5))
    p.update(
        ap_on=float(rng.random() < 0.75), ap_T=rng.uniform(0.5, 3.0), ap_kp=rng.uniform(0, 800),
        ap_kd=rng.uniform(0, 80), ap_q1=rng.uniform(-1.9, -0.9), ap_q2=rng.uniform(0.2, 1.2),
        ap_dq1=rng.uniform(-1, 1), ap_dq2=rng.uniform(-1, 1), ap_y=rng.uniform(-0.6, -0.3),
        ap_v=rng.uniform(0.005, 0.5), sing_eps=rng.choice([0.05, rng.uniform(0.3, 0.95)]),
    )
    if mode == "approach" if clock is None else clock:
        ys.update(f_def=p["ap_T"] * rng.uniform(-0.2, 1.3), s_len=rng.choice([0.0, 0.0, rng.uniform(1e-3, 0.3)]))
    y = np.array([ys[n] for n in lay.state_names])
    P = np.array([p[n] for n in lay.parameter_names])
    return y, P, ys, p


def _layout(model):
    from vangogh_codegen.model import painting_layout

    return painting_layout(model)


def close(got, want, what):
    got, want = float(got), float(want)
    assert abs(got - want) <= RTOL * abs(want) + ATOL, f"{what}: model {got!r}, oracle {want!r}"


# ---------------------------------------------------------------------------------------------
# the tests (the flow first: a mutant run stops at the first failure)
# ---------------------------------------------------------------------------------------------

def test_without_the_approach_entries_the_model_is_the_controller_off(built):
    """A layout without the approach controller's parameters (a kind that has none) gives the model with the
    controller off: ``approach`` false, and the approach mode's flow and observables and the contact reset
    those of the full model at ap_on = 0, at every state (docs/MODEL.md: with ap_on = 0 every term of the
    controller is multiplied by 0)."""
    from vangogh_codegen.model.layout import APPROACH_PARAMETERS

    L = built.layout
    bare_layout = dataclasses.replace(L, parameters=tuple(q for q in L.parameters if q not in APPROACH_PARAMETERS))
    bare = build(built.model, bare_layout)
    assert built.pm.approach is True and bare.pm.approach is False
    keep = [L.parameter(n) for n in bare_layout.parameter_names]
    rng = np.random.default_rng(29)
    for _ in range(N_CASES // 4):
        y, P, ys, p = controlled_case(rng, built.model, "approach", clock=True)
        P[L.parameter("ap_on")] = 0.0
        for what, mode in (("flow", "approach"), ("observe", "approach"), ("reset", "contact")):
            kernel = L.kernel(what, mode)
            np.testing.assert_allclose(bare.fn(kernel)(y, P[keep]), built.fn(kernel)(y, P), rtol=1e-13, atol=0,
                                       err_msg=kernel)


def test_the_models_records_are_frozen(built):
    from vangogh_codegen.symbolic import painting

    m = built.pm.modes[0]
    for obj, field in ((m, "name"), (m.flags, "contact"), (m.guards[0], "target")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, getattr(obj, field))
    g = painting.Guard(sp.Integer(0), "dry")
    assert (g.reset, g.doc) == (None, "")
    assert painting.Mode("x", m.flags, m.flow, m.guards, m.observe).project is None
    assert painting.ModeFlags.of(built.layout.modes[-1]) == painting.ModeFlags(1, 1, 1)


@pytest.mark.parametrize("mode", MODES)
def test_flow_and_observables_against_the_equations(built, mode):
    """Every observable and every flow entry at N_CASES random states with random controllers."""
    L = built.layout
    observe, flow = built("observe", mode), built("flow", mode)
    rng = np.random.default_rng(zlib.crc32(f"{built.model} {mode}".encode()))
    seen: dict = {}
    for _ in range(N_CASES):
        y, P, ys, p = controlled_case(rng, built.model, mode)
        want_obs, want_flow, *_ = oracle(built.model, mode, ys, p, seen)
        assert set(want_obs) == set(L.observable_names) and set(want_flow) == set(L.state_names)
        got_obs, got_flow = observe(y, P), flow(y, P)
        for name, want in want_obs.items():
            close(got_obs[L.observable(name)], want, f"{mode} {name}")
        for name, want in want_flow.items():
            close(got_flow[L.state(name)], want, f"{mode} d{name}/dt")
    # every branch was evaluated: each loop on and off (contact modes), saturated and not, kd zero and not
    c, _ = MODE_PARTS[mode]
    for loop in ("q", "def", "spd"):
        on = [k for k in seen if k[0] == loop and k[1]]
        if c and not (loop == "def" and mode == "hard"):
            assert {k[2] for k in on} == {True, False}, f"{mode}: {loop} loop saturated and not: {on}"
            assert {k[3] for k in on} == {True, False}, f"{mode}: {loop} loop with kd = 0 and kd > 0"
        elif not c:
            assert not on
    taus = {k[1] for k in seen if k[0] == "tau"}
    assert (False, False) in taus and len(taus) >= 3, taus
    if mode == "hard":
        assert {k[1:] for k in seen if k[0] == "hard"} >= {(0.0, True), (1.0, True), (0.0, False)}
        assert any(k[0] == "def" and k[1] for k in seen)  # on, on a one-sided hard point
    if mode == "approach":  # the reference's clock before, on and past the path, and after a contact;
        # J^-1 with and without its floor; the controller off, on, and on with each joint's torque saturated
        ap = {k[1:] for k in seen if k[0] == "ap"}
        assert {k[0] for k in ap} == {"before", "on the path", "after", "touched"}, ap
        assert {k[1] for k in ap if k[0] == "on the path"} == {True, False}, ap
        ap_tau = {k[1:] for k in seen if k[0] == "ap tau"}
        assert {(False, (False, False)), (True, (False, False)), (True, (True, False)), (True, (False, True))} <= ap_tau
    if mode in ("spring", "snubber"):
        landing = {k[1:] for k in seen if k[0] == "landing"}
        assert (True, False) in landing and (False, False) in landing or (False, True) in landing, landing


def _guards_expected(mode, ys, p, q, lam):
    delta = tip(q, p["L1"], p["L2"])[0][0] + p["L_b"] - p["x_c"]
    a, hard, held = p["a"], p["L_b"] - p["h"], p["hard_held"]
    dry = ("dry", "dry", -ys["V"])
    sing = ("singular", None, p["sing_eps"] ** 2 - sin(q[1]) ** 2)
    collide = ("collision", None, cos(q[0]) - p["x_c"] / p["L1"])  # the elbow at x = x_c
    return {"approach": [("spring", "contact", delta), collide],
            "spring": [("approach", None, -delta), ("snubber", None, delta - a), dry, sing, collide],
            "snubber": [("spring", None, a - delta), ("hard", "impact", delta - hard), dry, sing, collide],
            "hard": [("snubber", None, (1 - held) * -lam - held), dry, sing, collide]}[mode]


@pytest.mark.parametrize("mode", MODES)
def test_guards_targets_and_resets(built, mode):
    """Each mode's guards as the C mode table has them (value, target, reset) against docs/MODEL.md's
    table: delta = 0, delta = a, delta = L_b - h (the impact), V = 0 (dry), lambda < 0 on a one-sided hard
    point, |sin q2| = sing_eps, the elbow on the canvas."""
    L = built.layout
    names = {str(i): m for i, m in enumerate(L.mode_names)} | {f"({t.code})": t.name for t in L.terminals}
    resets = {L.kernel("reset", r): r for r in ("impact", "contact", "dry")}
    spec = built.system.modes[L.mode(mode)]
    guards = built("guards", mode)
    rng = np.random.default_rng(zlib.crc32(f"guards {built.model} {mode}".encode()))
    for _ in range(N_CASES):
        y, P, ys, p = controlled_case(rng, built.model, mode)
        lam = oracle(built.model, mode, ys, p)[2]["lam"]
        got = guards(y, P)
        assert len(got) == len(spec.guards)
        table = [(names[g.target], resets.get(g.reset) if g.reset else None, v) for g, v in zip(spec.guards, got)]
        for target, reset, want in _guards_expected(mode, ys, p, [ys["q1"], ys["q2"]], lam):
            hits = [v for t, r, v in table if (t, r) == (target, reset)]
            assert hits, f"{mode}: no guard to {target} (reset {reset}) among {table}"
            assert min(abs(v - want) for v in hits) <= RTOL * abs(want) + ATOL, f"{mode} -> {target}: {hits} vs {want}"


def test_resets(built):
    """impact: dq+ = dq - M^-1 A^T (A dq) / (A M^-1 A^T), E_impact += T(dq-) - T(dq+); contact: the three
    derivative filters start at the spring mode's errors just after it (f_q = e_q), and the deformation and speed integrators take
    the approach controller's torque over (``handover``); dry: V = 0. Nothing else changes."""
    L = built.layout
    rng = np.random.default_rng(5)
    shares: dict = {}
    for _ in range(N_CASES):
        for reset, mode in (("impact", "hard"), ("contact", "spring"), ("dry", "snubber")):
            y, P, ys, p = controlled_case(rng, built.model, mode, clock=reset == "contact")
            out = built("reset", reset)(y, P)
            want = dict(ys)
            q, dq = np.array([ys["q1"], ys["q2"]]), np.array([ys["dq1"], ys["dq2"]])
            if reset == "impact":
                M, A = mass_matrix(built.model, q[1], p), tip(q, p["L1"], p["L2"])[1][0]
                MiA = np.linalg.solve(M, A)
                dq_plus = dq - MiA * (A @ dq) / (A @ MiA)
                want.update(dq1=dq_plus[0], dq2=dq_plus[1],
                            E_impact=ys["E_impact"] + 0.5 * dq @ M @ dq - 0.5 * dq_plus @ M @ dq_plus)
            elif reset == "contact":
                e = oracle(built.model, "spring", ys, p)[2]
                # the errors once f_q = e_q (the quality loop's derivative part moves the setpoints)
                e_after = oracle(built.model, "spring", dict(ys, f_q=e["e_q"]), p)[2]
                step = handover(built.model, ys, p, shares)
                want.update(f_def=e_after["e_def"], f_spd=e_after["e_spd"], f_q=e["e_q"], I_def=ys["I_def"] + step["I_def"],
                            I_spd=ys["I_spd"] + step["I_spd"])
            else:
                want["V"] = 0.0
            for name in L.state_names:
                close(out[L.state(name)], want[name], f"reset {reset}: {name}")
    assert set(shares) == {(a, b) for a in (True, False) for b in (True, False)}, shares  # each loop's share or none


def test_handover_keeps_the_torque(built):
    """With the approach controller, both loops on with integral gains and no output saturated, the spring
    mode's torque just after the contact reset is the approach mode's just before (the observables of the
    model itself, and the oracle's), for every state, the quality loop's kd included (its filter's reset
    moves the other loops' setpoints, which the reset takes into account): the handover's purpose, not its
    formula."""
    L = built.layout
    rng = np.random.default_rng(11)
    reset, before, after = built("reset", "contact"), built("observe", "approach"), built("observe", "spring")
    taus = [L.observable("tau1"), L.observable("tau2")]
    for k in range(N_CASES):
        y, P, ys, p = controlled_case(rng, built.model, "spring", clock=True)
        p.update(ap_on=1.0, def_on=1.0, spd_on=1.0, def_ki=p["def_kp"] * rng.uniform(1, 20),
                 spd_ki=p["spd_kp"] * rng.uniform(1, 20), def_umax=1e9, spd_umax=1e9,
                 q_kd=(k % 2) * p["q_kp"] * rng.uniform(0.005, 0.05))  # every other case with a quality kd
        P = np.array([p[n] for n in L.parameter_names])
        y_after = reset(y, P)
        want = before(y, P)[taus]
        np.testing.assert_allclose(after(y_after, P)[taus], want, rtol=1e-9, atol=1e-9)
        ys_after = dict(zip(L.state_names, y_after))
        got = oracle(built.model, "spring", ys_after, p)[0]
        np.testing.assert_allclose([got["tau1"], got["tau2"]], want, rtol=1e-9, atol=1e-9)


def test_hard_projection(built):
    """One Newton step of q onto x(q) = x_c - h (the tip at the hard point), q - A^T r / (A A^T), and dq
    M-weighted onto A dq = 0 (at the unprojected q); nothing else changes."""
    L = built.layout
    project = built("project", "hard")
    rng = np.random.default_rng(17)
    for _ in range(N_CASES):
        y, P, ys, p = controlled_case(rng, built.model, "hard")
        q = np.array([ys["q1"], ys["q2"]]) + rng.uniform(-1e-3, 1e-3, 2)  # off the hard point
        ys.update(q1=q[0], q2=q[1])
        y = np.array([ys[n] for n in L.state_names])
        (x, _), J = tip(q, p["L1"], p["L2"])
        A, dq = J[0], np.array([ys["dq1"], ys["dq2"]])
        r = x - (p["x_c"] - p["h"])
        assert abs(r) > 1e-6
        q_new = q - A * r / (A @ A)
        MiA = np.linalg.solve(mass_matrix(built.model, q[1], p), A)
        dq_new = dq - MiA * (A @ dq) / (A @ MiA)
        want = dict(ys, q1=q_new[0], q2=q_new[1], dq1=dq_new[0], dq2=dq_new[1])
        out = project(y, P)
        for name in L.state_names:
            close(out[L.state(name)], want[name], f"projection: {name}")
        # Newton: the residual is second order
        assert abs(tip(q_new, p["L1"], p["L2"])[0][0] - (p["x_c"] - p["h"])) < 1e-3 * abs(r)


def test_kernels_are_the_layouts(built):
    """One flow, guards, flow_guards and observe kernel per mode, a projection for the hard mode only, the
    three resets; every kernel of (y, P) in the layout's order; flow_guards is flow then guards."""
    L, pm = built.layout, built.pm
    want = {L.kernel(w, m.name) for m in L.modes for w in ("flow", "guards", "flow_guards", "observe")}
    want |= {L.kernel("project", m.name) for m in L.modes if m.hard}
    want |= {L.kernel("reset", r) for r in ("impact", "contact", "dry")}
    assert want <= set(built.kernels), want - set(built.kernels)
    assert [L.kernel("project", m.name) in built.kernels for m in L.modes] == [m.hard for m in L.modes]
    observe = {L.kernel("observe", m) for m in L.mode_names}
    for k in built.kernels.values():
        assert [tuple(map(str, a.symbols)) for a in k.inputs] == [L.state_names, L.parameter_names], k.name
        assert k.batch == (k.name in observe), k.name
    assert [m.name for m in pm.modes] == list(L.mode_names) == list(built.system.mode_names)
    for m, spec in zip(pm.modes, L.modes):
        assert (m.flags.contact, m.flags.snubber, m.flags.hard) == (spec.contact, spec.snubber, spec.hard)
        assert (m.project is not None) == spec.hard
    rng = np.random.default_rng(3)
    for m in L.mode_names:
        y, P, _, _ = controlled_case(rng, built.model, m)
        both = built("flow_guards", m)(y, P)
        np.testing.assert_allclose(both, np.concatenate([built("flow", m)(y, P), built("guards", m)(y, P)]),
                                   rtol=1e-12, atol=ATOL)
