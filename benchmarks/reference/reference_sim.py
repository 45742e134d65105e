"""Independent reference simulation of the model in docs/MODEL.md.

Written "the way a user would write it without this project": its own SymPy Lagrangian derivation of
the 2-link arm (both link models), ``sympy.lambdify`` to NumPy, ``scipy.integrate.solve_ivp`` with
terminal events per mode and the mode switching in a Python loop.  It deliberately does NOT import
``vangogh_codegen``: it is the independent check of it.

Conventions (docs/MODEL.md): everything SI; state ``y`` has the 18 entries of MODEL.md section 2,
the parameter vector ``P`` the 60 entries in MODEL.md order (see ``P_NAMES``); modes
0 approach, 1 spring, 2 snubber, 3 hard.

Hard-point drift: in the hard mode the constrained dynamics (3.15-3.17) are integrated with
Baumgarte stabilisation of the holonomic constraint,
``A ddq + Adot dq = -2 w A dq - w^2 (x(q) - x_hard)`` with ``w = BAUMGARTE_W``; in addition the state
is projected onto ``x(q) = x_hard``, ``A dq = 0`` (Newton on q, M-weighted projection on dq) at the
start and at the end of every hard-mode segment.  With rtol = 1e-10 the drift stays below ~1e-12 m
(``max_hard_drift_m`` in the result), and the Baumgarte terms change lambda by less than that.

Run ``python benchmarks/reference/reference_sim.py`` for the calibrated scenarios of
docs/CALIBRATION.md.
"""

from __future__ import annotations

import argparse
import math
import time
from functools import lru_cache

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

# ----------------------------------------------------------------------------------------------
# Parameter vector (MODEL.md order) and state layout
# ----------------------------------------------------------------------------------------------

P_NAMES = (
    "L1", "L2", "m1", "m2", "I1", "I2", "g0",
    "L_b", "b_w", "V_max", "k1", "k2", "b2", "a", "h", "x_c",
    "alpha", "mu", "eta", "z_min", "z_max", "beta_min", "beta_max",
    "tau1", "tau2", "d", "sing_eps",
    "def_on", "def_rate", "def_kp", "def_ki", "def_kd", "def_umax", "def_kaw",
    "spd_on", "spd_vy", "spd_kp", "spd_ki", "spd_kd", "spd_umax", "spd_kaw",
    "q_on", "q_phi", "q_kp", "q_ki", "q_kd", "q_umax", "q_kaw", "q_def_gain",
    "vy_min", "vy_max", "def_rate_min", "def_rate_max", "t_f", "def_land", "def_ramp",
    "hard_held", "tau_max1", "tau_max2", "g_hard",
)
assert len(P_NAMES) == 60
IDX = {n: i for i, n in enumerate(P_NAMES)}

Y_NAMES = (
    "q1", "q2", "dq1", "dq2", "V", "I_def", "I_spd", "I_q", "f_def", "f_spd", "f_q",
    "W_tau", "E_damp", "E_snub", "E_fric", "E_impact", "s_len", "area",
)
YI = {n: i for i, n in enumerate(Y_NAMES)}

APPROACH, SPRING, SNUBBER, HARD = 0, 1, 2, 3
MODE_NAMES = {0: "approach", 1: "spring", 2: "snubber", 3: "hard"}
VY_FLOOR = 1e-3  # m/s, MODEL.md: phi = Vdot / max(|v_y|, vy_floor)
BAUMGARTE_W = 50.0  # 1/s, hard-mode constraint stabilisation

# Baseline (docs/CALIBRATION.md, preset "s2"), all SI.  Thesis units -> SI:
#   k [N/cm] * 100, b2 [N s/cm] * 100, alpha/mu [N s/cm] * 100, eta [mL/(mm s)] * 1e-3,
#   V [mL] * 1e-6, phi [mL/cm] * 1e-4, speeds [cm/s] * 1e-2.
BASELINE = dict(
    L1=0.343, L2=0.267, m1=1.51, m2=0.873, I1=0.0392, I2=0.00808, g0=9.81,
    L_b=0.050, b_w=0.016, V_max=12.8e-6,
    k1=40.0, k2=50.0, b2=100.0, a=0.025, h=0.010, x_c=0.408,
    alpha=5.0, mu=20.0, eta=0.2e-3, z_min=1.0, z_max=1.5, beta_min=0.3, beta_max=1.0,
    tau1=4.75, tau2=2.05, d=0.9, sing_eps=0.05,
    def_on=0.0, def_rate=0.020, def_kp=1000.0, def_ki=1.0e5, def_kd=0.0, def_umax=20.0,
    def_kaw=1.0e-3,
    spd_on=0.0, spd_vy=0.06, spd_kp=50.0, spd_ki=2500.0, spd_kd=0.0, spd_umax=30.0,
    spd_kaw=0.02,
    q_on=0.0, q_phi=5.0e-5, q_kp=1.0e4, q_ki=5.0e4, q_kd=0.0, q_umax=0.04, q_kaw=1.0e-4,
    q_def_gain=0.1,
    vy_min=0.02, vy_max=0.10, def_rate_min=0.0, def_rate_max=0.030, t_f=0.01,
    def_land=0.002, def_ramp=0.005,
    # hard point held once reached (1; 0 = one-sided), torque limits (N m), g = delta / L_b (0) or
    # delta / (L_b - h) (1)
    hard_held=1.0, tau_max1=5.0, tau_max2=5.0, g_hard=0.0,
)


def build_P(**overrides) -> np.ndarray:
    """SI parameter vector (56 entries, MODEL.md order) from BASELINE plus named SI overrides."""
    vals = dict(BASELINE)
    for k, v in overrides.items():
        if k not in IDX:
            raise KeyError(f"unknown parameter {k!r}; known: {', '.join(P_NAMES)}")
        vals[k] = float(v)
    return np.array([vals[n] for n in P_NAMES], dtype=float)


def P_dict(P) -> dict:
    return {n: float(P[i]) for i, n in enumerate(P_NAMES)}


def make_y0(q_deg=(-75.0, 30.0), dq=(0.0, 0.0), V0=None, P=None) -> np.ndarray:
    """18-entry initial state: joint angles in degrees, rates in rad/s, V0 defaults to V_max."""
    y0 = np.zeros(18)
    y0[0:2] = np.radians(q_deg)
    y0[2:4] = dq
    if V0 is None:
        V0 = float(P[IDX["V_max"]]) if P is not None else BASELINE["V_max"]
    y0[4] = V0
    return y0


# ----------------------------------------------------------------------------------------------
# Symbolic derivation (own Lagrangian, not the project's)
# ----------------------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def arm_functions(link_model: str = "centre_of_mass"):
    """Lambdified kinematics/dynamics of the 2R arm.

    Returns f(q1, q2, dq1, dq2, L1, L2, m1, m2, I1, I2, g0) -> tuple
    (M11, M12, M22, c1, c2, g1, g2, x, y, J11, J12, J21, J22, Jd11, Jd12, Jd21, Jd22, PE_g)
    with tau = M ddq + c + g, c = C(q, dq) dq (Christoffel symbols), J = d(x, y)/dq, Jd = dJ/dt.
    """
    q1, q2, dq1, dq2 = sp.symbols("q1 q2 dq1 dq2", real=True)
    L1, L2, m1, m2, I1, I2, g0 = sp.symbols("L1 L2 m1 m2 I1 I2 g0", positive=True)
    q = sp.Matrix([q1, q2])
    dq = sp.Matrix([dq1, dq2])
    if link_model == "point_mass":
        r1 = sp.Matrix([L1 * sp.cos(q1), L1 * sp.sin(q1)])
        r2 = r1 + sp.Matrix([L2 * sp.cos(q1 + q2), L2 * sp.sin(q1 + q2)])
        Krot = 0
    elif link_model == "centre_of_mass":
        r1 = sp.Matrix([L1 / 2 * sp.cos(q1), L1 / 2 * sp.sin(q1)])
        r2 = sp.Matrix([L1 * sp.cos(q1), L1 * sp.sin(q1)]) + sp.Matrix(
            [L2 / 2 * sp.cos(q1 + q2), L2 / 2 * sp.sin(q1 + q2)])
        Krot = sp.Rational(1, 2) * I1 * dq1**2 + sp.Rational(1, 2) * I2 * (dq1 + dq2) ** 2
    else:
        raise ValueError(f"link_model must be 'point_mass' or 'centre_of_mass', got {link_model!r}")
    v1 = r1.jacobian(q) * dq
    v2 = r2.jacobian(q) * dq
    K = sp.Rational(1, 2) * m1 * (v1.T * v1)[0] + sp.Rational(1, 2) * m2 * (v2.T * v2)[0] + Krot
    PE = g0 * (m1 * r1[1] + m2 * r2[1])
    M = sp.hessian(K, dq).applyfunc(sp.simplify)
    # Christoffel symbols of the first kind: c_i = sum_jk 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) dq_j dq_k
    c = sp.zeros(2, 1)
    for i in range(2):
        s = 0
        for j in range(2):
            for k in range(2):
                s += sp.Rational(1, 2) * (sp.diff(M[i, j], q[k]) + sp.diff(M[i, k], q[j])
                                          - sp.diff(M[j, k], q[i])) * dq[j] * dq[k]
        c[i] = sp.simplify(s)
    g = sp.Matrix([sp.diff(PE, q1), sp.diff(PE, q2)]).applyfunc(sp.simplify)
    tip = sp.Matrix([L1 * sp.cos(q1) + L2 * sp.cos(q1 + q2), L1 * sp.sin(q1) + L2 * sp.sin(q1 + q2)])
    J = tip.jacobian(q)
    Jd = sp.zeros(2, 2)
    for i in range(2):
        for j in range(2):
            Jd[i, j] = sp.simplify(sp.diff(J[i, j], q1) * dq1 + sp.diff(J[i, j], q2) * dq2)
    outs = [M[0, 0], M[0, 1], M[1, 1], c[0], c[1], g[0], g[1], tip[0], tip[1],
            J[0, 0], J[0, 1], J[1, 0], J[1, 1], Jd[0, 0], Jd[0, 1], Jd[1, 0], Jd[1, 1], PE]
    f = sp.lambdify((q1, q2, dq1, dq2, L1, L2, m1, m2, I1, I2, g0), outs, modules="math", cse=True)
    return f, dict(M=M, c=c, g=g, J=J, Jd=Jd, tip=tip, PE=PE, K=K)


# ----------------------------------------------------------------------------------------------
# The hybrid model
# ----------------------------------------------------------------------------------------------

def _pid(e, I, f, kp, ki, kd, umax, kaw, t_f, ff=0.0):
    u_raw = ff + kp * e + ki * I + kd * (e - f) / t_f
    u = min(max(u_raw, -umax), umax)
    return u, e + kaw * (u - u_raw), (e - f) / t_f


class Model:
    """One parameter set + link model; evaluates the mode dynamics and observables."""

    def __init__(self, P, link_model="centre_of_mass"):
        P = np.asarray(P, dtype=float)
        if P.shape != (len(P_NAMES),):
            raise ValueError(f"P must have {len(P_NAMES)} entries, got shape {P.shape}")
        self.P = P
        self.p = P_dict(P)
        self.link_model = link_model
        self.arm, _ = arm_functions(link_model)
        self.parm = tuple(P[:7])
        p = self.p
        self.delta_hard = p["L_b"] - p["h"]
        self.x_hard = p["x_c"] - p["L_b"] + self.delta_hard
        self.nfev = 0
        self.held = p["hard_held"] > 0.5  # MODEL.md: a held hard point is never left
        self.one_sided = not self.held
        self.def_in_hard = not self.held  # MODEL.md: on a one-sided hard point the PID keeps pressing

    # -- arm -------------------------------------------------------------------------------
    def arm_eval(self, q1, q2, dq1, dq2):
        o = self.arm(q1, q2, dq1, dq2, *self.parm)
        M = np.array([[o[0], o[1]], [o[1], o[2]]])
        h = np.array([o[3] + o[5], o[4] + o[6]])
        J = np.array([[o[9], o[10]], [o[11], o[12]]])
        Jd = np.array([[o[13], o[14]], [o[15], o[16]]])
        return M, h, J, Jd, o[7], o[8], o[17]

    # -- full evaluation ---------------------------------------------------------------------
    def evaluate(self, y, mode):
        """All right-hand-side quantities in a dict (rhs 'dy' included)."""
        self.nfev += 1
        p = self.p
        q1, q2, dq1, dq2, V = y[0], y[1], y[2], y[3], y[4]
        dq = np.array([dq1, dq2])
        M, h, J, Jd, x, yt, PEg = self.arm_eval(q1, q2, dq1, dq2)
        v = J @ dq
        dx, vy = v[0], v[1]
        delta = x + p["L_b"] - p["x_c"]
        dy = np.zeros(18)
        out = dict(x=x, y=yt, dx=dx, dy=vy, delta=delta, F_spring=0.0, F_snubber=0.0, F_brush=0.0,
                   F_friction=0.0, lam=0.0, sigma=0.0, beta=0.0, z=0.0, s_w=0.0, Vdot=0.0, phi=0.0,
                   rate_d=np.nan, vy_d=np.nan, u_def=0.0, u_spd=0.0, u_q=0.0)
        tau_in = np.array([p["tau1"], p["tau2"]])
        tau_ctrl = np.zeros(2)
        F_task = np.zeros(2)  # external task-space force on the tip (brush + friction)
        contact = mode != APPROACH
        if contact:
            gV = 1.0 - V / p["V_max"]
            sigma = (p["mu"] - p["alpha"]) * gV + p["alpha"]
            F_fric = -sigma * vy
            if mode == HARD:
                d_e, dx_e = self.delta_hard, 0.0
            else:
                d_e, dx_e = delta, dx
            F_spring = p["k1"] * d_e
            F_snub = p["k2"] * (d_e - p["a"]) + p["b2"] * dx_e if mode >= SNUBBER else 0.0
            F_brush = F_spring + F_snub
            F_task[0] -= F_brush
            F_task[1] += F_fric
            # paint transfer (3.27-3.31)
            g_den = p["L_b"] - p["h"] if p["g_hard"] > 0.5 else p["L_b"]
            z = (p["z_max"] - p["z_min"]) * (d_e / g_den) + p["z_min"]
            s_w = p["b_w"] * z
            beta = (p["beta_min"] - p["beta_max"]) * gV + p["beta_max"]
            Vdot = s_w * p["eta"] * beta
            phi = Vdot / max(abs(vy), VY_FLOOR)
            dy[4] = -Vdot
            dy[16] = abs(vy)
            dy[17] = s_w * abs(vy)
            dy[14] = sigma * vy * vy
            if mode == SNUBBER:
                dy[13] = p["b2"] * dx * dx
            out.update(F_spring=F_spring, F_snubber=F_snub, F_brush=F_brush, F_friction=abs(F_fric),
                       sigma=sigma, beta=beta, z=z, s_w=s_w, Vdot=Vdot, phi=phi)
            # ---- controllers (MODEL.md "Controllers") ----
            t_f = p["t_f"]
            u_q = 0.0
            if p["q_on"] > 0.5:
                e_q = p["q_phi"] - phi
                u_q, dy[7], dy[10] = _pid(e_q, y[7], y[10], p["q_kp"], p["q_ki"], p["q_kd"],
                                           p["q_umax"], p["q_kaw"], t_f)
                vy_d = min(max(p["spd_vy"] - u_q, p["vy_min"]), p["vy_max"])
                rate_d = min(max(p["def_rate"] + p["q_def_gain"] * u_q, p["def_rate_min"]),
                             p["def_rate_max"])
            else:
                vy_d, rate_d = p["spd_vy"], p["def_rate"]
            out.update(u_q=u_q)
            if p["def_on"] > 0.5 and (mode in (SPRING, SNUBBER) or (mode == HARD and self.def_in_hard)):
                # MODEL.md: soft landing within def_ramp of the hard point, def_land on it
                if mode == HARD:
                    rate_d = p["def_land"]
                else:
                    to_go = (p["L_b"] - p["h"] - delta) / p["def_ramp"]
                    rate_d = min(rate_d, max(p["def_land"], rate_d * to_go))
                e = rate_d - dx
                # MODEL.md: feedforward of the brush's resistance at the desired rate
                ff = F_spring + (p["k2"] * (d_e - p["a"]) + p["b2"] * rate_d if mode >= SNUBBER else 0.0)
                u, dy[5], dy[8] = _pid(e, y[5], y[8], p["def_kp"], p["def_ki"], p["def_kd"],
                                       p["def_umax"], p["def_kaw"], t_f, ff)
                tau_ctrl += J.T @ np.array([u, 0.0])
                out.update(u_def=u, rate_d=rate_d)
            if p["spd_on"] > 0.5:
                e = vy_d - vy
                u, dy[6], dy[9] = _pid(e, y[6], y[9], p["spd_kp"], p["spd_ki"], p["spd_kd"],
                                       p["spd_umax"], p["spd_kaw"], t_f)
                tau_ctrl += M @ np.linalg.solve(J, np.array([0.0, u]))
                out.update(u_spd=u, vy_d=vy_d)
        tau_want = tau_in + tau_ctrl
        lim = np.array([p["tau_max1"], p["tau_max2"]])
        tau_act = np.minimum(np.maximum(tau_want, -lim), lim)
        excess = tau_act - tau_want
        if np.any(excess != 0.0):
            # anti-windup of the actuator limit: each loop's integrator is corrected by what it did
            # not get, in its own coordinates (deformation: tip force along x; speed: tip y acceleration)
            if out["rate_d"] == out["rate_d"] and p["def_on"] > 0.5:  # the deformation loop ran
                dy[5] += p["def_kaw"] * np.linalg.solve(J.T, excess)[0]
            if contact and p["spd_on"] > 0.5:
                dy[6] += p["spd_kaw"] * (J @ np.linalg.solve(M, excess))[1]
        tau = tau_act - p["d"] * dq + J.T @ F_task
        rhs = tau - h
        if mode == HARD:
            A = J[0]
            Minv_At = np.linalg.solve(M, A)
            Minv_rhs = np.linalg.solve(M, rhs)
            w = BAUMGARTE_W
            lam = (A @ Minv_rhs + Jd[0] @ dq + 2.0 * w * dx + w * w * (x - self.x_hard)) / (A @ Minv_At)
            ddq = Minv_rhs - Minv_At * lam
            out["lam"] = lam
        else:
            ddq = np.linalg.solve(M, rhs)
        dy[0], dy[1] = dq1, dq2
        dy[2], dy[3] = ddq
        dy[11] = tau_act @ dq
        dy[12] = p["d"] * (dq1 * dq1 + dq2 * dq2)
        F_tip = np.linalg.solve(J.T, J[0] * out["lam"]) if mode == HARD else np.zeros(2)
        out.update(dyn=dy, M=M, J=J, tau_total=tau_act, PEg=PEg, KE=0.5 * dq @ M @ dq,
                   F_tip_x=F_tip[0], F_tip_y=F_tip[1], q1=q1, q2=q2)
        return out

    def rhs(self, t, y, mode):
        return self.evaluate(y, mode)["dyn"]

    def spring_pe(self, delta, mode):
        p = self.p
        if mode == APPROACH:
            return 0.0
        if mode == HARD:
            delta = self.delta_hard
        e = 0.5 * p["k1"] * delta**2
        if mode >= SNUBBER:
            e += 0.5 * p["k2"] * (delta - p["a"]) ** 2
        return e

    # -- hard point --------------------------------------------------------------------------
    def project_hard(self, y):
        """Project q onto x(q) = x_hard (Newton, minimum-norm in M metric) and dq onto A dq = 0."""
        y = y.copy()
        for _ in range(20):
            M, h, J, Jd, x, yt, _ = self.arm_eval(y[0], y[1], y[2], y[3])
            r = x - self.x_hard
            if abs(r) < 1e-15:
                break
            A = J[0]
            Minv_At = np.linalg.solve(M, A)
            y[0:2] -= Minv_At * r / (A @ Minv_At)
        y[2:4] = self.impact(y)[0]
        return y

    def impact(self, y):
        """Inelastic impact: dq+ = (I - M^-1 A^T (A M^-1 A^T)^-1 A) dq-; returns (dq+, KE lost)."""
        M, h, J, Jd, x, yt, _ = self.arm_eval(y[0], y[1], y[2], y[3])
        A = J[0]
        dq = y[2:4]
        Minv_At = np.linalg.solve(M, A)
        dq_p = dq - Minv_At * (A @ dq) / (A @ Minv_At)
        return dq_p, 0.5 * dq @ M @ dq - 0.5 * dq_p @ M @ dq_p

    # -- guards ------------------------------------------------------------------------------
    def guards(self, mode):
        """[(event function, target, sign)] for the mode; target is a mode index or a terminal status.

        MODEL.md guard table: a guard fires when its value crosses from negative to non-negative."""
        p = self.p
        L_b, x_c, a, dh, eps = p["L_b"], p["x_c"], p["a"], self.delta_hard, p["sing_eps"]
        arm, parm = self.arm, self.parm

        def delta_of(y):
            o = arm(y[0], y[1], y[2], y[3], *parm)
            return o[7] + L_b - x_c

        # (event function, target, sign): sign = +1/-1 marks guards that are +-(delta - const), used
        # by simulate_reference to detect a guard that is already crossed at a segment's start.
        gl = []
        if mode == APPROACH:
            gl.append((lambda t, y: delta_of(y), SPRING, 1))
        if mode == SPRING:
            gl.append((lambda t, y: -delta_of(y), APPROACH, -1))
            gl.append((lambda t, y: delta_of(y) - a, SNUBBER, 1))
        if mode == SNUBBER:
            gl.append((lambda t, y: a - delta_of(y), SPRING, -1))
            gl.append((lambda t, y: delta_of(y) - dh, HARD, 1))
        if mode == HARD and getattr(self, "one_sided", True):
            gl.append((lambda t, y: -self.evaluate(y, HARD)["lam"], SNUBBER, 0))
        if mode != APPROACH:
            gl.append((lambda t, y: -y[4], "dry", 0))
            gl.append((lambda t, y: eps * eps - math.sin(y[1]) ** 2, "singular", 0))
        for fn, _, _ in gl:
            fn.terminal = True
            fn.direction = 1.0
        return gl


# ----------------------------------------------------------------------------------------------
# Simulation loop
# ----------------------------------------------------------------------------------------------

def simulate_reference(P, y0, mode0=0, t_max=20.0, rtol=1e-10, atol=1e-12, link_model="centre_of_mass",
                       sample_dt=1e-3, method="DOP853", max_events=500, max_step=np.inf,
                       one_sided=None, zeno_count=20, def_in_hard=None):
    """Simulate the hybrid model of docs/MODEL.md.

    P: 56 SI entries (``build_P``); y0: 18-entry state (``make_y0``); mode0: 0..3.
    Returns a dict with the MODEL.md section 3 outputs (``total_time_s``, ``stroke_length_cm``,
    ``average_painting_speed_cm_s``, ``paint_area_cm2``, ``paint_consumption_cm2_per_mL``,
    ``paint_quality_mL_per_cm``, ``phi_cv``), ``reached_hard_point``, ``status`` ('dry', 't_max',
    'singular'; and 'zeno', which MODEL.md does not have: 20 mode switches within 1e-9 s, the run is
    stopped there), ``events`` [(t, from_mode, to_mode_or_status)], the dense series ``t``, ``y``
    (len(t) x 18), ``mode`` sampled every ``sample_dt`` plus the final state, ``obs`` (observables at
    those samples), ``energy`` (the balance W_tau = dKE + dPE_gravity + dPE_springs + E_damp + E_snub
    + E_fric + E_impact and its residual), ``first_contact_s``, ``max_hard_drift_m``, ``wall_s``.

    The hard point's kind is P's ``hard_held``: held (1) never leaves the hard mode and switches the
    deformation-rate PID off there; one-sided (0) leaves it when lambda < 0 and keeps the PID on
    (``def_in_hard``, the fix of docs/CALIBRATION.md 6.1: there dx = 0, so it keeps pressing; without
    it a run whose hard-point lambda crosses zero while def_on = 1 switches hard <-> snubber
    infinitely often at one instant, status 'zeno').  ``one_sided`` and ``def_in_hard`` override
    what P says (None: as P says), for the diagnoses of docs/CALIBRATION.md.
    """
    model = Model(P, link_model)
    if one_sided is not None:
        model.one_sided = one_sided
    if def_in_hard is not None:
        model.def_in_hard = def_in_hard
    p = model.p
    y = np.asarray(y0, dtype=float).copy()
    if y.shape != (18,):
        raise ValueError(f"y0 must have 18 entries, got shape {y.shape}")
    mode = int(mode0)
    t = 0.0
    if mode == HARD:
        y = model.project_hard(y)
    ev0 = model.evaluate(y, mode)
    E0 = dict(KE=ev0["KE"], PEg=ev0["PEg"], PEs=model.spring_pe(ev0["delta"], mode))
    events = []
    ts, ys, ms = [], [], []
    next_sample = 0.0
    status = None
    reached_hard = mode == HARD
    first_contact = 0.0 if mode != APPROACH else None
    hard_drift = 0.0
    t_wall = time.perf_counter()
    while status is None:
        guards = model.guards(mode)
        # a guard already at/over zero and still rising at the segment's start fires at once
        # (solve_ivp only sees sign changes after its first step)
        now = None
        ev = model.evaluate(y, mode)
        ddx = ev["J"][0] @ ev["dyn"][2:4] + model.arm_eval(*y[:4])[3][0] @ y[2:4]
        for k, (fn, target, sign) in enumerate(guards):
            g = fn(t, y)
            if sign == 0:
                if g > 0.0:
                    now = k
                    break
                continue
            if g < -1e-12:
                continue
            rate, acc = sign * ev["dx"], sign * ddx
            if g > 1e-12 or rate > 1e-9 or (abs(rate) <= 1e-9 and acc > 1e-6):
                now = k
                break
        if now is not None:
            target = guards[now][1]
            events.append((t, mode, target))
            if isinstance(target, str):
                status = target
                break
            zeno = sum(1 for e in events[-zeno_count:] if t - e[0] < 1e-9)
            if len(events) >= zeno_count and zeno >= zeno_count:
                status = "zeno"
                break
            if target == HARD:
                reached_hard = True
                dq_p, dE = model.impact(y)
                y[2:4] = dq_p
                y[YI["E_impact"]] += dE
                y = model.project_hard(y)
            if target == SPRING and first_contact is None:
                first_contact = t
            mode = target
            continue
        sol = solve_ivp(lambda tt, yy, m=mode: model.rhs(tt, yy, m), (t, t_max), y, method=method,
                        rtol=rtol, atol=atol,
                        events=[g for g, _, _ in guards], dense_output=True, max_step=max_step)
        if sol.status < 0:
            raise RuntimeError(f"solve_ivp failed in mode {MODE_NAMES[mode]} at t={sol.t[-1]}: {sol.message}")
        # which event (earliest) fired?
        fired = None
        for k, te in enumerate(sol.t_events):
            if len(te) and (fired is None or te[0] < fired[0]):
                fired = (te[0], k)
        t_end = sol.t[-1] if fired is None else fired[0]
        # dense samples of this segment
        while next_sample < t_end - 1e-14:
            ts.append(next_sample)
            ys.append(sol.sol(next_sample))
            ms.append(mode)
            next_sample = round(next_sample + sample_dt, 12)
        y_end = sol.y[:, -1] if fired is None else sol.y_events[fired[1]][0]
        if mode == HARD:
            hard_drift = max(hard_drift, float(np.max(np.abs(
                [model.evaluate(sol.sol(tt), HARD)["x"] - model.x_hard
                 for tt in np.linspace(sol.t[0], t_end, 50)]))))
            y_end = model.project_hard(y_end)
        t, y = float(t_end), np.array(y_end, dtype=float)
        if fired is None:
            status = "t_max"
            break
        target = guards[fired[1]][1]
        if isinstance(target, str):
            status = target
            events.append((t, mode, target))
            break
        events.append((t, mode, target))
        if len(events) >= zeno_count and all(t - e[0] < 1e-9 for e in events[-zeno_count:]):
            status = "zeno"
            break
        if len(events) > max_events:
            raise RuntimeError(f"more than {max_events} mode switches by t={t}: chattering contact?")
        if target == SPRING and mode == APPROACH and first_contact is None:
            first_contact = t
        if target == HARD:
            reached_hard = True
            dq_p, dE = model.impact(y)
            y[2:4] = dq_p
            y[YI["E_impact"]] += dE
            y = model.project_hard(y)
        mode = target
    ts.append(t)
    ys.append(y.copy())
    ms.append(mode)
    T = np.array(ts)
    Y = np.array(ys)
    Mo = np.array(ms)
    wall = time.perf_counter() - t_wall

    # energy balance
    evN = model.evaluate(y, mode)
    dKE = evN["KE"] - E0["KE"]
    dPEg = evN["PEg"] - E0["PEg"]
    dPEs = model.spring_pe(evN["delta"], mode) - E0["PEs"]
    W = y[YI["W_tau"]] - y0[YI["W_tau"]]
    diss = sum(y[YI[n]] - y0[YI[n]] for n in ("E_damp", "E_snub", "E_fric", "E_impact"))
    resid = W - (dKE + dPEg + dPEs + diss)
    scale = max(abs(W), abs(dKE), abs(dPEg), abs(dPEs), abs(diss), 1e-300)

    s_len = y[YI["s_len"]]
    area = y[YI["area"]]
    V_end = y[YI["V"]]
    V_max = p["V_max"]
    total_time = t
    res = dict(
        status=status,
        reached_hard_point=bool(reached_hard),
        events=events,
        t=T, y=Y, mode=Mo,
        total_time_s=total_time,
        stroke_length_cm=100.0 * s_len,
        average_painting_speed_cm_s=100.0 * s_len / total_time if total_time > 0 else 0.0,
        paint_area_cm2=1e4 * area,
        paint_consumption_cm2_per_mL=1e4 * area / (1e6 * V_max),
        paint_quality_mL_per_cm=(1e6 * (V_max - V_end)) / (100.0 * s_len) if s_len > 0 else float("nan"),
        first_contact_s=first_contact,
        energy=dict(W_tau=W, dKE=dKE, dPE_gravity=dPEg, dPE_springs=dPEs,
                    E_damp=y[YI["E_damp"]], E_snub=y[YI["E_snub"]], E_fric=y[YI["E_fric"]],
                    E_impact=y[YI["E_impact"]], residual=resid, relative_residual=resid / scale),
        max_hard_drift_m=hard_drift,
        wall_s=wall,
        nfev=model.nfev,
        model=model,
    )
    obs = observables(model, T, Y, Mo)
    res["obs"] = obs
    # coefficient of variation of the quality along the stroke (MODEL.md 3): paint deposited per 1 cm
    # stretch of painted length, from the sampled V and stroke length (last stretch kept if >= 0.5 cm)
    c = Mo != APPROACH
    if c.sum() > 2:
        sv, vv = Y[c, YI["s_len"]], Y[c, YI["V"]]
        # the stroke starts at first contact with a full brush (s = 0, V = V_max), between two samples
        sv, vv = np.concatenate([[0.0], sv]), np.concatenate([[V_max], vv])
        grid = np.arange(sv[0], sv[-1] + 1e-15, 0.01)
        if sv[-1] - grid[-1] >= 0.005:
            grid = np.append(grid, sv[-1])
        if grid.size >= 3:
            V_at = np.interp(grid, sv, vv)  # s_len is non-decreasing along the stroke
            q = -np.diff(V_at) / np.diff(grid)
            res["phi_cv"] = float(q.std() / q.mean()) if q.mean() > 0 else float("nan")
    return res


def observables(model, T, Y, Mo):
    keys = ("x", "y", "dx", "dy", "delta", "F_spring", "F_snubber", "F_brush", "F_friction", "lam",
            "sigma", "beta", "z", "s_w", "Vdot", "phi", "rate_d", "vy_d", "u_def", "u_spd", "u_q",
            "F_tip_x", "F_tip_y", "KE", "PEg")
    o = {k: np.empty(len(T)) for k in keys}
    o["tau1"] = np.empty(len(T))
    o["tau2"] = np.empty(len(T))
    for i in range(len(T)):
        ev = model.evaluate(Y[i], int(Mo[i]))
        for k in keys:
            o[k][i] = ev[k]
        o["tau1"][i], o["tau2"][i] = ev["tau_total"]
    return o


# ----------------------------------------------------------------------------------------------
# Presets (docs/CALIBRATION.md) and checks
# ----------------------------------------------------------------------------------------------

Q_S1 = (-90.0, 15.0)
Q_S2 = (-75.0, 30.0)

# Controller settings of the controlled presets (SI).  Thesis units: def_rate 20 mm/s, spd_vy 6 cm/s,
# spd_kp 50 1/s, q_phi 0.5 mL/cm, q_kp 100 (cm/s)/(mL/cm) = 1e4 (m/s)/(m^3/m).
DEF_ON = dict(def_on=1.0, def_rate=0.020, tau1=4.0, tau2=1.5)  # the controlled runs' own torques
SPD_ON = dict(spd_on=1.0, spd_vy=0.06)
Q_ON = dict(q_on=1.0, q_phi=5.0e-5)

# name: (initial joint angles in degrees, SI overrides of BASELINE, simulate_reference options)
# The controlled presets hold the hard point (P's hard_held = 1): the deformation PID is off there.
# FIX = the one-sided kind's fix (deformation PID also active in the hard mode), see CALIBRATION.md 6.1.
FIX = dict(def_in_hard=True)
ONE = dict(hard_held=0.0)
PRESETS = {
    "s1": (Q_S1, {}, {}),
    "s2": (Q_S2, {}, {}),
    # the one-sided hard point with the first calibration's torques (docs/CALIBRATION.md 2)
    "s2-one-sided": (Q_S2, dict(hard_held=0.0, tau1=4.33, tau2=1.50), {}),
    # the thesis's own robot input (5.1.1), for the diagnosis in CALIBRATION.md
    "s1-thesis-torques": (Q_S1, dict(tau1=3.0, tau2=2.6), {}),
    "s2-thesis-torques": (Q_S2, dict(tau1=3.0, tau2=2.6), {}),
    "s2-k2-0.6": (Q_S2, dict(k2=60.0), {}),
    "s2-k1-0.5": (Q_S2, dict(k1=50.0), {}),
    "s3-eta-0.3": (Q_S2, dict(eta=0.3e-3), {}),
    "s3-eta-0.4": (Q_S2, dict(eta=0.4e-3), {}),
    "s4-deformation-control": (Q_S2, dict(DEF_ON), {}),
    "s5-speed-control": (Q_S2, dict(DEF_ON, **SPD_ON), {}),
    "s5-eta-0.3": (Q_S2, dict(DEF_ON, **SPD_ON, eta=0.3e-3), {}),
    "s5-eta-0.4": (Q_S2, dict(DEF_ON, **SPD_ON, eta=0.4e-3), {}),
    "s6-quality-control": (Q_S2, dict(DEF_ON, **SPD_ON, **Q_ON), {}),
    # the controlled presets on a one-sided hard point, pressing there (FIX), and without (zeno)
    "s6-one-sided": (Q_S2, dict(DEF_ON, **SPD_ON, **Q_ON, **ONE), FIX),
    "s4-spec": (Q_S2, dict(DEF_ON, **ONE), dict(def_in_hard=False)),
    "s5-spec": (Q_S2, dict(DEF_ON, **SPD_ON, **ONE), dict(def_in_hard=False)),
    "s6-spec": (Q_S2, dict(DEF_ON, **SPD_ON, **Q_ON, **ONE), dict(def_in_hard=False)),
}


def preset_P(name, **extra):
    q0, over, opts = PRESETS[name]
    over = dict(over)
    over.update(extra)
    P = build_P(**over)
    return P, make_y0(q0, P=P), dict(opts)


def run_preset(name, t_max=20.0, sample_dt=1e-3, **extra):
    P, y0, opts = preset_P(name, **extra)
    return simulate_reference(P, y0, t_max=t_max, sample_dt=sample_dt, **opts)


def metrics(res) -> dict:
    """Checks of docs/CALIBRATION.md on one result (time windows and tolerances named in the keys)."""
    p = res["model"].p
    T, M, o = res["t"], res["mode"], res["obs"]
    out = {}
    tc = res["first_contact_s"]
    hard = [t for t, a, b in res["events"] if b == HARD]
    th = hard[0] if hard else None
    out["t_contact_s"] = tc
    out["t_hard_s"] = th
    pre = T <= (tc if tc is not None else T[-1])
    out["peak_approach_speed_m_s"] = float(np.max(np.hypot(o["dx"][pre], o["dy"][pre])))
    contact = M != APPROACH
    if tc is None:
        return out
    # deformation rate: from the first time after contact it is within 5 % until the hard point
    if p["def_on"] > 0.5 and th is not None:
        w = (T > tc) & (T < th) & np.isin(M, (SPRING, SNUBBER))
        rel = np.abs(o["dx"][w] - o["rate_d"][w]) / np.abs(o["rate_d"][w])
        bad = T[w][rel > 0.05]
        t_in = float(bad.max()) if len(bad) else tc
        out["def_settle_after_contact_s"] = t_in - tc  # |err| <= 5 % from here until the hard point
        ww = T[w] >= tc + 0.1
        out["def_rate_max_rel_err_contact+0.1s_to_hard"] = float(rel[ww].max()) if ww.any() else float("nan")
    if p["spd_on"] > 0.5:
        if th is not None:
            w = contact & (T >= th + 0.5)
            rel = np.abs(o["dy"][w] - o["vy_d"][w]) / o["vy_d"][w]
            out["vy_max_rel_err_hard+0.5s_to_dry"] = float(rel.max())
            w = contact & (T >= tc + 0.5) & (T < th)
            if w.any():
                rel = np.abs(o["dy"][w] - o["vy_d"][w]) / o["vy_d"][w]
                out["vy_max_rel_err_contact+0.5s_to_hard"] = float(rel.max())
        w = contact & (T >= tc + 0.5)
        rel = np.abs(o["dy"][w] - o["vy_d"][w]) / o["vy_d"][w]
        out["vy_max_rel_err_contact+0.5s_to_dry"] = float(rel.max())
    # quality along the stroke (weights = stroke length of each sample)
    dt = np.gradient(T)
    wts = np.where(contact, np.abs(o["dy"]) * dt, 0.0)
    i0 = np.searchsorted(T, tc + 0.3)
    if i0 < len(T):
        out["phi_initial_mL_cm(contact+0.3s)"] = 1e4 * float(o["phi"][i0])
        out["phi_final_mL_cm"] = 1e4 * float(o["phi"][-1])
        out["phi_loss"] = 1.0 - float(o["phi"][-1] / o["phi"][i0])
    if p["q_on"] > 0.5:
        inside = np.abs(o["phi"] / p["q_phi"] - 1.0) <= 0.05
        out["phi_within_5pct_stroke_fraction"] = float(np.sum(wts[inside]) / np.sum(wts))
    if th is not None:
        ia = np.searchsorted(T, th + 0.1)
        out["vy_at_hard+0.1s_cm_s"] = 100 * float(o["dy"][min(ia, len(T) - 1)])
    out["vy_at_dry_cm_s"] = 100 * float(o["dy"][-1])
    if "phi_cv" in res:
        out["phi_cv"] = res["phi_cv"]
        w = np.where(T >= tc + 0.3, wts, 0.0)
        if w.sum() > 0:
            m = np.sum(w * o["phi"]) / w.sum()
            out["phi_cv_from_contact+0.3s"] = math.sqrt(np.sum(w * (o["phi"] - m) ** 2) / w.sum()) / m
    out["max_hard_drift_m"] = res["max_hard_drift_m"]
    return out


def summary(res):
    keys = ("total_time_s", "stroke_length_cm", "average_painting_speed_cm_s", "paint_area_cm2",
            "paint_consumption_cm2_per_mL", "paint_quality_mL_per_cm")
    s = {k: round(float(res[k]), 4) for k in keys}
    s.update(status=res["status"], reached_hard_point=res["reached_hard_point"],
             rel_energy_residual=float(f"{res['energy']['relative_residual']:.2e}"),
             wall_s=round(res["wall_s"], 2))
    return s


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("presets", nargs="*", default=[n for n in PRESETS])
    ap.add_argument("--link-model", default="centre_of_mass", choices=("centre_of_mass", "point_mass"))
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="SI override of a P entry, e.g. --set k2=60")
    args = ap.parse_args(argv)
    extra = {}
    for kv in args.set:
        k, v = kv.split("=", 1)
        extra[k] = float(v)
    results = {}
    for name in args.presets:
        P, y0, opts = preset_P(name, **extra)
        res = simulate_reference(P, y0, t_max=20.0, sample_dt=1e-3, link_model=args.link_model, **opts)
        results[name] = res
        print(f"== {name}")
        print("   outputs:", summary(res))
        ev = res["events"]
        evs = [(round(t, 4), a, b) for t, a, b in ev[:8]]
        print(f"   events ({len(ev)}):", evs, "..." if len(ev) > 8 else "")
        print("   checks:", {k: _fmt(v) for k, v in metrics(res).items()})
        e = res["energy"]
        print("   energy [J]:", {k: f"{v:.6g}" for k, v in e.items()})
    sweeps = [("s2", "s3-eta-0.3", "s3-eta-0.4"), ("s5-speed-control", "s5-eta-0.3", "s5-eta-0.4")]
    for trio in sweeps:
        if all(n in results for n in trio):
            etas = [results[n]["model"].p["eta"] * 1e3 for n in trio]
            sl = [results[n]["stroke_length_cm"] for n in trio]
            prod = [a * b for a, b in zip(etas, sl)]
            print(f"== eta sweep {trio}: eta [mL/(mm s)] {etas}, stroke [cm] {[round(float(x), 2) for x in sl]}, "
                  f"stroke*eta {[round(float(x), 3) for x in prod]}, max/min {max(prod) / min(prod):.4f}")
    for line in targets(results):
        print(line)


def targets(R) -> list:
    """The calibration targets of docs/CALIBRATION.md, evaluated on the results that are present."""
    out = ["== targets"]

    def chk(name, ok, detail):
        out.append(f"   [{'PASS' if ok else 'FAIL'}] {name}: {detail}")

    m = {n: metrics(r) for n, r in R.items()}
    if "s1" in R and "s2" in R:
        a, b = m["s1"]["peak_approach_speed_m_s"], m["s2"]["peak_approach_speed_m_s"]
        chk("S1 approach faster than S2", a > b, f"peak tip speed before contact {a:.3f} vs {b:.3f} m/s")
    if "s2" in R:
        r = R["s2"]
        ok = r["reached_hard_point"] and r["status"] == "dry" and 10 <= r["stroke_length_cm"] < 100 \
            and r["total_time_s"] < 10
        chk("s2 reaches the hard point, paints tens of cm until dry in a few s", ok,
            f"hard={r['reached_hard_point']} status={r['status']} stroke={r['stroke_length_cm']:.2f} cm "
            f"time={r['total_time_s']:.3f} s")
    if "s2-k2-0.6" in R:
        r = R["s2-k2-0.6"]
        chk("k2 = 0.6 N/cm does not reach the hard point", not r["reached_hard_point"],
            f"hard={r['reached_hard_point']}")
    if all(n in R for n in ("s2", "s3-eta-0.3", "s3-eta-0.4")):
        sl = [R[n]["stroke_length_cm"] for n in ("s2", "s3-eta-0.3", "s3-eta-0.4")]
        chk("open loop: stroke falls as eta rises", sl[0] > sl[1] > sl[2], f"{[round(float(x), 2) for x in sl]} cm")
    if "s4-deformation-control" in R:
        mm = m["s4-deformation-control"]
        e = mm.get("def_rate_max_rel_err_contact+0.1s_to_hard", float("nan"))
        chk("s4: deformation rate within 5 % from contact + 0.1 s to the hard point",
            e <= 0.05 and R["s4-deformation-control"]["status"] == "dry",
            f"max rel err {100 * e:.2f} %, within 5 % from {1e3 * mm.get('def_settle_after_contact_s', float('nan')):.0f} ms "
            f"after contact; status {R['s4-deformation-control']['status']}")
    if "s5-speed-control" in R:
        mm = m["s5-speed-control"]
        e = mm.get("vy_max_rel_err_hard+0.5s_to_dry", float("nan"))
        chk("s5: v_y within 2 % of 6 cm/s from 0.5 s after the start of sliding (hard point) until dry",
            e <= 0.02, f"max rel err {100 * e:.2f} % (from contact + 0.5 s, impact at the hard point included: "
            f"{100 * mm.get('vy_max_rel_err_contact+0.5s_to_dry', float('nan')):.1f} %)")
    if "s6-quality-control" in R:
        mm = m["s6-quality-control"]
        f = mm.get("phi_within_5pct_stroke_fraction", 0.0)
        chk("s6: phi within 5 % of 0.5 mL/cm over >= 90 % of the stroke", f >= 0.9, f"{100 * f:.1f} % of the stroke")
        if "s5-speed-control" in R:
            loss = m["s5-speed-control"]["phi_loss"]
            chk("s5 (no quality control) loses >= 40 % of its initial quality", loss >= 0.4,
                f"phi {m['s5-speed-control']['phi_initial_mL_cm(contact+0.3s)']:.3f} -> "
                f"{m['s5-speed-control']['phi_final_mL_cm']:.3f} mL/cm, loss {100 * loss:.1f} %")
            a, b = R["s5-speed-control"], R["s6-quality-control"]
            chk("quality control shortens the stroke and lowers the average painting speed",
                b["stroke_length_cm"] < a["stroke_length_cm"] and
                b["average_painting_speed_cm_s"] < a["average_painting_speed_cm_s"],
                f"stroke {a['stroke_length_cm']:.2f} -> {b['stroke_length_cm']:.2f} cm, "
                f"speed {a['average_painting_speed_cm_s']:.2f} -> {b['average_painting_speed_cm_s']:.2f} cm/s")
        v0, v1 = mm.get("vy_at_hard+0.1s_cm_s", float("nan")), mm["vy_at_dry_cm_s"]
        chk("s6: painting speed falls from about 6 to about 3 cm/s", 5 <= v0 <= 7 and 2.3 <= v1 <= 3.5,
            f"{v0:.2f} -> {v1:.2f} cm/s")
    trio = ("s5-speed-control", "s5-eta-0.3", "s5-eta-0.4")
    if all(n in R for n in trio):
        prod = [R[n]["stroke_length_cm"] * R[n]["model"].p["eta"] * 1e3 for n in trio]
        chk("speed controlled: stroke * eta constant within 10 %", max(prod) / min(prod) <= 1.10,
            f"{[round(float(x), 3) for x in prod]} cm mL/(mm s), max/min {max(prod) / min(prod):.4f}")
    worst = max(abs(r["energy"]["relative_residual"]) for r in R.values())
    chk("energy balance, all runs", worst < 1e-6, f"max |relative residual| {worst:.2e}")
    for n in ("s4-spec", "s5-spec", "s6-spec"):
        if n in R:
            out.append(f"   [info] {n} (MODEL.md as written): status {R[n]['status']} at t = "
                       f"{R[n]['total_time_s']:.4f} s, {len(R[n]['events'])} events")
    return out


if __name__ == "__main__":
    main()
