"""The reference's model: parameter vector and state layout (docs/MODEL.md order), the baseline,
its own SymPy derivation of the 2R arm (Lagrangian, ``lambdify``) and the hybrid model's mode
dynamics and observables (``Model``). Used by ``reference_sim.py``; like it, it imports nothing of
the project."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import sympy as sp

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
    "ap_on", "ap_y", "ap_v", "ap_T", "ap_kp", "ap_kd", "ap_q1", "ap_q2", "ap_dq1", "ap_dq2",
)
assert len(P_NAMES) == 70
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
    # the task-space approach controller (MODEL.md, Approach controller): off
    ap_on=0.0, ap_y=-0.45, ap_v=0.02, ap_T=1.0, ap_kp=400.0, ap_kd=40.0,
    ap_q1=math.radians(-75.0), ap_q2=math.radians(30.0), ap_dq1=0.0, ap_dq2=0.0,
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
    # -- the approach controller (own route: the quintic from its 6 x 6 boundary-value system, the
    # clock is the integration time t, the first approach only) --------------------------------
    def _quintics(self):
        if getattr(self, "_quintic_coefs", None) is None:
            p = self.p
            o = self.arm(p["ap_q1"], p["ap_q2"], p["ap_dq1"], p["ap_dq2"], *self.parm)
            J0 = np.array([[o[9], o[10]], [o[11], o[12]]])
            p0, v0 = np.array([o[7], o[8]]), J0 @ np.array([p["ap_dq1"], p["ap_dq2"]])
            pT, vT, T = np.array([p["x_c"] - p["L_b"], p["ap_y"]]), np.array([p["ap_v"], 0.0]), p["ap_T"]
            rows = []
            for t in (0.0, T):  # position, velocity, acceleration of sum c_k t^k at t = 0 and t = T
                rows += [[t**k for k in range(6)], [k * t ** (k - 1) if k else 0.0 for k in range(6)],
                         [k * (k - 1) * t ** (k - 2) if k > 1 else 0.0 for k in range(6)]]
            A = np.array(rows)
            self._quintic_coefs = [np.linalg.solve(A, [p0[i], v0[i], 0.0, pT[i], vT[i], 0.0]) for i in range(2)]
        return self._quintic_coefs

    def approach_torque(self, t, y):
        """Computed torque in task space on the quintic (held at its end after ap_T and after a first
        contact, at ``self.touched_at``)."""
        p = self.p
        M, h, J, Jd, x, yt, _ = self.arm_eval(*y[:4])
        tt = p["ap_T"] if t >= getattr(self, "touched_at", math.inf) else min(t, p["ap_T"])
        ref = np.array([[sum(c[k] * tt**k for k in range(6)),
                         sum(k * c[k] * tt ** (k - 1) for k in range(1, 6)),
                         sum(k * (k - 1) * c[k] * tt ** (k - 2) for k in range(2, 6))] for c in self._quintics()])
        dq = y[2:4]
        a = ref[:, 2] + p["ap_kd"] * (ref[:, 1] - J @ dq) + p["ap_kp"] * (ref[:, 0] - np.array([x, yt]))
        return M @ np.linalg.solve(J, a - Jd @ dq) + h + p["d"] * dq

    def handover(self, t, y_pre, y):
        """First touch: I_def and I_spd solved (2 x 2, by differences: the torque is linear in them) so
        that the spring mode's unsaturated torque equals the approach torque at y_pre."""
        lim = np.array([self.p["tau_max1"], self.p["tau_max2"]])
        want = np.clip(self.approach_torque(t, y_pre), -lim, lim)
        base = self.evaluate(y, SPRING)["tau_want"]
        cols = []
        for i, ki in ((5, self.p["def_ki"]), (6, self.p["spd_ki"])):
            step = 1e-6 / max(ki, 1e-6)  # a small change of the loop's output: inside its saturation
            yy = y.copy()
            yy[i] += step
            cols.append((self.evaluate(yy, SPRING)["tau_want"] - base) / step)
        y = y.copy()
        y[5:7] += np.linalg.lstsq(np.array(cols).T, want - base, rcond=None)[0]
        return y

    def evaluate(self, y, mode, t=0.0):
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
        if not contact and p["ap_on"] > 0.5:
            tau_want = self.approach_torque(t, y)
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
        out.update(dyn=dy, M=M, J=J, tau_total=tau_act, tau_want=tau_want, PEg=PEg, KE=0.5 * dq @ M @ dq,
                   F_tip_x=F_tip[0], F_tip_y=F_tip[1], q1=q1, q2=q2)
        return out

    def rhs(self, t, y, mode):
        return self.evaluate(y, mode, t)["dyn"]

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
