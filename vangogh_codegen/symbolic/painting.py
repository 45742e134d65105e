"""The painting robot's hybrid model (thesis 3.15-3.31 and chapter 5's controllers) as a hybrid
automaton: modes with flows, guards, resets, a manifold projection and observables, all symbolic.

docs/MODEL.md is the specification of this module; its state vector, parameter vector, observables,
modes and terminals are those of ``model/layout.py``, whose names the symbols here carry. The emitters
print each mode's pieces as kernels (``kernels.painting_system`` names them); a generic hybrid
integrator runs the automaton. Nothing here knows about files or numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, partial

import sympy as sp

from ..model.approach import min_jerk
from ..model.layout import ModeSpec, PaintingLayout, painting_layout
from .arm import PlanarArm
from .cse_group import cse_group, ungroup
from .saturation import Max, Min, clip

#: the painting speed below which phi = Vdot / v_y is evaluated at this floor (m/s)
VY_FLOOR = 1e-3


@dataclass(frozen=True)
class ModeFlags:
    """A mode's switches as 0/1 factors of the equations (from the layout's ``ModeSpec``)."""

    contact: int  # brush touches the canvas: spring, friction, paint, speed and quality loops
    snubber: int  # snubber spring and damper engaged
    hard: int  # holonomic constraint x = x_hard

    @classmethod
    def of(cls, mode: ModeSpec) -> "ModeFlags":
        return cls(int(mode.contact), int(mode.snubber), int(mode.hard))


@dataclass(frozen=True)
class Guard:
    expr: sp.Expr  # fires when it crosses from < 0 to >= 0
    target: str  # a mode's or a terminal's name (the layout's)
    reset: str | None = None  # name of a reset in PaintingModel.resets
    doc: str = ""


@dataclass(frozen=True)
class Mode:
    name: str
    flags: ModeFlags
    flow: sp.Matrix
    guards: tuple[Guard, ...]
    observe: sp.Matrix
    project: sp.Matrix | None = None


def pid_terms(w: dict, e, I, filt, pre: str, active, feedforward=0) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """A PID of the controllers (5.1.4, 5.2, 5.3) on error e, its parameters ``<pre>_kp`` ... in ``w``:
    (output, d(integrator)/dt with back-calculation, d(filter)/dt), each times ``active``."""
    kd = w[pre + "_kd"]
    u_raw = feedforward + w[pre + "_kp"] * e + w[pre + "_ki"] * I + kd * (e - filt) / w["t_f"]
    u = clip(u_raw, -w[pre + "_umax"], w[pre + "_umax"])
    # the derivative filter runs only when kd > 0 (kd >= 0 is validated): an inert filter
    # would only hold the integrator's steps to the fast parts of e
    d_on = Min(1, kd * 1e12)
    return active * u, active * (e + w[pre + "_kaw"] * (u - u_raw)), active * d_on * (e - filt) / w["t_f"]


def quality_setpoints(w: dict, pid, contact, phi: sp.Expr, I_q: sp.Symbol, f_q: sp.Symbol, delta: sp.Expr,
                      delta_hard: sp.Expr, hard: int) -> tuple[sp.Expr, ...]:
    """The stroke-quality loop (5.3) and the setpoints it moves, shared by the painting models: on the
    quality error e_q = q_phi - phi its PID's output u_q (``pid``, on in contact with ``q_on``) lowers the
    painting speed's setpoint and raises the deformation rate's, each clipped to its range; the rate's
    setpoint then lands softly, falling linearly to def_land within def_ramp of the hard point, and is
    def_land on it. Returns (e_q, u_q, dI_q, df_q, speed setpoint, rate setpoint)."""
    qa = contact * w["q_on"]
    e_q = w["q_phi"] - phi
    u_q, dI_q, df_q = pid(e_q, I_q, f_q, "q", qa)
    v_d = w["spd_vy"] + qa * (clip(w["spd_vy"] - u_q, w["vy_min"], w["vy_max"]) - w["spd_vy"])
    rate_d = w["def_rate"] + qa * (
        clip(w["def_rate"] + w["q_def_gain"] * u_q, w["def_rate_min"], w["def_rate_max"]) - w["def_rate"]
    )
    if hard:
        rate_d = w["def_land"]
    else:
        to_go = (delta_hard - delta) / w["def_ramp"]
        rate_d = Min(rate_d, Max(w["def_land"], rate_d * to_go))
    return e_q, u_q, dI_q, df_q, v_d, rate_d


def after_quality_reset(ts: dict, f_q: sp.Symbol, names: tuple[str, ...]) -> dict[str, sp.Expr]:
    """The terms ``names`` of ``ts`` just after the contact reset, which sets the quality loop's filter
    f_q = e_q: its derivative part, and with it the other loops' setpoints, change (with q_kd > 0)."""
    return {k: ts[k].xreplace({f_q: ts["e_q"]}) for k in names}


def approach_path(w: dict, s: dict, p0: sp.Matrix, v0: sp.Matrix, pT: sp.Matrix,
                  vT: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """The approach controller's reference (position, velocity, acceleration), shared by the painting
    models: per task axis the minimum-jerk path (``model/approach.py``) from (p0, v0) to (pT, vT) in
    ap_T, on its clock t_a (the state f_def, idle in the approach mode with the controller on); held at
    the target after ap_T, and on any approach after the first contact (s_len > 0)."""
    T = w["ap_T"]
    touched = s["s_len"] * 1e12  # >= 1 once a contact has painted
    tn = Min(1, Max(s["f_def"] / T, touched))  # normalised time t_a / T, clamped to [0, 1]
    axes = [min_jerk(p0[i], v0[i], pT[i], vT[i], T, tn) for i in range(len(p0))]
    return tuple(sp.Matrix([axis[k] for axis in axes]) for k in range(3))  # type: ignore[return-value]


def contact_filters(ts: dict, f_q: sp.Symbol) -> dict[str, sp.Expr]:
    """The derivative filters at first touch (no derivative kick): each at its loop's error just after
    the reset."""
    after = after_quality_reset(ts, f_q, ("e_def", "e_spd"))
    return {"f_def": after["e_def"], "f_spd": after["e_spd"], "f_q": ts["e_q"]}


class HybridModel:
    """What every painting model shares (the 2-link arm's, the tilted brush's, the two-axis model's): its
    layout's symbols, the resets (the impact, the first touch with its filters and the approach
    controller's handover, the dry brush) and the hard point's projection. A model gives its arm
    (``_make_arm``), its terms per mode (``_terms``), the handover (``_handover``) and its modes.

    Its state, parameters, observables and modes are those of its layout (``model/layout.py``): the
    symbols are built from the layout's names, and the flows, guards and observables are checked to
    have the layout's lengths."""

    #: the arm kind this class models (``model/naming.py`` ARM_KINDS)
    KIND: str

    def __init__(self, model: str):
        self.layout: PaintingLayout = painting_layout(model, self.KIND)
        self.arm = self._make_arm(model)
        self.model = model
        L = self.layout
        world_states = sp.symbols([q.name for q in L.world_states], real=True)
        world_parameters = sp.symbols([p.name for p in L.world_parameters], real=True)
        self.y = sp.Matrix([*self.arm.q, *self.arm.dq, *world_states])
        self.P = sp.Matrix([*self.arm.p, *world_parameters])
        if tuple(map(str, self.y)) != L.state_names or tuple(map(str, self.P)) != L.parameter_names:
            raise AssertionError(f"the arm's symbols disagree with the {self.KIND} painting layout")
        self.s = dict(zip(L.state_names, self.y))
        self.w = dict(zip(L.parameter_names[L.n_arm_parameters :], world_parameters))
        self.flags = {m.name: ModeFlags.of(m) for m in L.modes}

    def _make_arm(self, model: str):
        raise NotImplementedError

    @property
    def approach(self) -> bool:
        """Whether this model's layout holds the approach controller (``KIND_LAYOUTS``)."""
        return "ap_on" in self.w

    @cached_property
    def terms(self) -> dict[str, dict[str, sp.Expr]]:
        return {name: self._terms(f) for name, f in self.flags.items()}

    @property
    def delta_hard(self) -> sp.Expr:
        return self.w["L_b"] - self.w["h"]

    # --- resets and projection ---------------------------------------------------------------------
    @cached_property
    def resets(self) -> dict[str, sp.Matrix]:
        arm, y = self.arm, self.y
        T = arm.energies[0]
        # inelastic impact onto the hard point: M-weighted velocity projection, the lost energy booked
        dq_plus = self.impact_projection
        T_plus = T.subs(dict(zip(arm.dq, dq_plus)), simultaneous=True)
        impact = sp.Matrix(y)
        n = self.layout.links
        for i in range(n):
            impact[n + i] = dq_plus[i]
        impact[self.layout.state("E_impact")] = self.s["E_impact"] + T - T_plus
        # first touch: derivative filters start at the current errors (no derivative kick); with the
        # approach controller on, the integrators take over its torque (the handover, ``_handover``).
        # f_def, the approach's clock, enters none of the errors (only its own PID's derivative term)
        ts = self.terms["spring"]
        contact = sp.Matrix(y)
        # the filters at the errors just after the reset (f_q = e_q); f_def, f_spd enter none of them
        f_q = self.s["f_q"]
        for st, e in contact_filters(ts, f_q).items():
            contact[self.layout.state(st)] = e
        after = after_quality_reset(ts, f_q, ("u_def_reset", "u_spd_reset"))
        for st, step in (self._handover(after) if self.approach else {}).items():
            contact[self.layout.state(st)] = self.s[st] + cse_group(ungroup(step))
        # dry brush: the event is located just past V = 0; the brush is dry, so V is exactly 0
        dry = sp.Matrix(y)
        dry[self.layout.state("V")] = 0
        return {"impact": impact, "contact": contact, "dry": dry}

    @property
    def impact_projection(self) -> sp.Matrix:
        """dq+ after the inelastic impact onto A dq = 0 (the arm's, A = J[0, :])."""
        return self.arm.impact_projection

    def hard_residual(self) -> tuple[sp.Expr, sp.Matrix]:
        """(r, A): the hard point's residual r(q) (0 on it) and its gradient A = dr/dq."""
        x_hard = self.w["x_c"] - self.w["L_b"] + self.delta_hard
        return self.arm.fk[0] - x_hard, self.arm.A

    @cached_property
    def hard_projection(self) -> sp.Matrix:
        """One Newton step of q onto the hard point r(q) = 0, then dq onto A dq = 0 (M-weighted)."""
        arm = self.arm
        r, A = self.hard_residual()
        q_new = arm.q - A.T * (r / (A * A.T)[0])
        out = sp.Matrix(self.y)
        n = self.layout.links
        for i in range(n):
            out[i], out[n + i] = q_new[i], self.impact_projection[i]
        return out


class PaintingModel(HybridModel):
    """The 2-link painting robot (thesis chapter 3) with its brush, friction, paint and controllers."""

    KIND = "planar2"

    def _make_arm(self, model: str) -> PlanarArm:
        return PlanarArm(self.layout.links, model)

    # --- the contact geometry (a kind with another brush overrides these) ---------------------------
    @cached_property
    def geometry(self) -> dict[str, sp.Expr]:
        """The contact's geometry: the observed tip (x, y) and its rates (dx, dy), the deformation delta
        and its rate, the painting speed vy, the constraint row A = d(delta)/dq and its rate Adot. The
        thesis's arm: the brush perpendicular to the canvas, delta = x + L_b - x_c, A = J[0, :]."""
        arm, w = self.arm, self.w
        x, y = arm.fk[0], arm.fk[1]
        v = arm.J * arm.dq
        return dict(x=x, y=y, dx=v[0], dy=v[1], vy=v[1], ddelta=v[0], delta=x + w["L_b"] - w["x_c"],
                    A=arm.A, Adot=arm.Adot)

    # the linear solves of the equations (a kind with larger matrices solves them faster)
    def solve_M(self, rhs: sp.Matrix) -> sp.Matrix:
        """M^-1 rhs."""
        return self.arm.solve_M(rhs)

    def solve_JT(self, rhs: sp.Matrix) -> sp.Matrix:
        """J^-T rhs."""
        return self.arm.J.T.LUsolve(rhs)

    def contact_forces(self, F_brush: sp.Expr, F_fric_y: sp.Expr) -> sp.Matrix:
        """The generalised forces of the brush (along the deformation) and of friction (along the stroke)."""
        return self.arm.J.T * sp.Matrix([-F_brush, F_fric_y])

    def task_torque(self, u_spd: sp.Expr) -> sp.Matrix:
        """The painting-speed loop's torque: M J^-1 (0, a_y) leaves x's acceleration alone."""
        return self.arm.M * self.arm.J.LUsolve(sp.Matrix([0, u_spd]))

    def extra_terms(self, pid: Callable, f: ModeFlags) -> dict:
        """A kind's own loops: ``{"task": keywords of task_torque, "terms": terms by name}`` (``pid`` the
        shared PID law); the tilted brush adds its orientation loop."""
        return {}

    # --- the shared physics, for given mode flags -------------------------------------------------
    def _terms(self, f: ModeFlags) -> dict[str, sp.Expr]:
        arm, s, w = self.arm, self.s, self.w
        dq = arm.dq
        geo = self.geometry
        x, y, dx, vy, delta = geo["x"], geo["y"], geo["ddelta"], geo["vy"], geo["delta"]
        A, Adot = geo["A"], geo["Adot"]
        c, sn, hd = f.contact, f.snubber, f.hard
        F_spring = c * w["k1"] * delta

        def snubber(rate):  # the snubber's spring and damper at deflection rate `rate`
            return sn * (w["k2"] * (delta - w["a"]) + w["b2"] * rate)

        F_snub = snubber(dx)
        F_brush = F_spring + F_snub
        gV = 1 - s["V"] / w["V_max"]
        sigma = (w["mu"] - w["alpha"]) * gV + w["alpha"]
        F_fric_y = -c * sigma * vy
        # g of (3.29): delta / L_b as printed (g_hard = 0), or delta / delta_hard (g_hard = 1: z = z_max on
        # the hard point, as 5.1.4 says)
        z = (w["z_max"] - w["z_min"]) * delta / (w["L_b"] - w["g_hard"] * w["h"]) + w["z_min"]
        s_w = w["b_w"] * z
        beta = (w["beta_min"] - w["beta_max"]) * gV + w["beta_max"]
        Vdot = c * s_w * w["eta"] * beta
        phi = Vdot / Max(sp.Abs(vy), VY_FLOOR)  # the painting speed's magnitude: no spike at contact

        pid = partial(pid_terms, w)

        def pid_at_reset(e, I, pre, feedforward=0):  # u_raw just after a reset that set filt = e
            return feedforward + w[pre + "_kp"] * e + w[pre + "_ki"] * I

        # quality loop -> setpoints of the two speed loops (the rate's landing softly on the hard point)
        e_q, u_q, dI_q, df_q, vy_d, rate_d = quality_setpoints(w, pid, c, phi, s["I_q"], s["f_q"], delta,
                                                               self.delta_hard, hd)
        # deformation-rate PID: a force along x mapped through J^T, in every contact mode until the hard
        # point. On a held hard point (the thesis's) the loop is off, its work done ("until the hard
        # point", 5.1.4); on a one-sided one it stays on with setpoint def_land, where dx = 0: it keeps
        # pressing instead of letting go, which would make the hard point chatter (docs/MODEL.md).
        held = w["hard_held"]
        e_def = rate_d - dx
        # feedforward of the brush's own resistance at the desired rate (the model's spring, snubber and
        # damper), so the PID only corrects the arm's dynamics and can stay gentle (not stiff)
        F_ff = F_spring + snubber(rate_d)
        def_active = c * w["def_on"] * ((1 - held) if hd else 1)
        u_def, dI_def, df_def = pid(e_def, s["I_def"], s["f_def"], "def", def_active, F_ff)
        tau_def = A.T * u_def
        # painting-speed PID: a y acceleration command, tau = M J^-1 (0, a_y) leaves x's acceleration alone
        e_spd = vy_d - vy
        u_spd, dI_spd, df_spd = pid(e_spd, s["I_spd"], s["f_spd"], "spd", c * w["spd_on"])
        extra = self.extra_terms(pid, f)
        tau_spd = self.task_torque(u_spd, **extra.get("task", {}))
        # the actuators' range: each joint's total torque saturated to +-tau_max; the loops' integrators
        # see what was not delivered, in their own coordinates (back-calculation): the deformation loop
        # the task force's x part J^-T dtau, the speed loop the task acceleration's y part J M^-1 dtau
        joints = range(1, self.layout.links + 1)
        tau_const = sp.Matrix([w[f"tau{i}"] for i in joints])
        tau_raw = tau_const + tau_def + tau_spd
        if extra:  # a kind's own torque, given the others and the rest of the generalised forces (the wrist)
            rest = self.contact_forces(F_brush, F_fric_y) - w["d"] * dq - arm.h
            tau_raw = tau_raw + self.extra_torque(tau_raw, rest, extra)
        if not c and self.approach:  # the approach mode: the approach controller replaces the constant torques
            tau_ap = self._approach_torque()
            tau_raw = sp.Matrix([tau_raw[i] + w["ap_on"] * cse_group(tau_ap[i] - tau_raw[i], w["ap_on"]) for i in range(2)])
        tau = sp.Matrix([clip(tau_raw[i - 1], -w[f"tau_max{i}"], w[f"tau_max{i}"]) for i in joints])
        dtau = tau - tau_raw
        dF_x = self.solve_JT(dtau)[0]
        da = arm.J * self.solve_M(dtau)
        da_y = da[1]
        dI_def = dI_def + def_active * w["def_kaw"] * dF_x
        dI_spd = dI_spd + c * w["spd_on"] * w["spd_kaw"] * da_y
        # generalised forces besides inertia, c and g
        Q = tau - w["d"] * dq + self.contact_forces(F_brush, F_fric_y)
        rhs = Q - arm.h
        if hd:
            lam = ((A * self.solve_M(rhs))[0] + (Adot * dq)[0]) / (A * self.solve_M(A.T))[0]
            ddq = self.solve_M(rhs - A.T * lam)
        else:
            lam = sp.Integer(0)
            ddq = self.solve_M(rhs)
        T, Pg = arm.energies
        E_spring = c * w["k1"] * delta**2 / 2 + sn * w["k2"] * (delta - w["a"]) ** 2 / 2
        return dict(
            **extra.get("terms", {}), **({"da": da, "dtau": dtau} if extra else {}),
            A=A, dy=geo["dy"], dx_tip=geo["dx"],
            x=x, y=y, dx=dx, vy=vy, delta=delta, F_spring=F_spring, F_snub=F_snub, F_brush=F_brush,
            F_friction=c * sigma * sp.Abs(vy), F_fric_y=F_fric_y, sigma=sigma, z=z, s_w=s_w, beta=beta,
            Vdot=Vdot, phi=phi, vy_d=vy_d, rate_d=rate_d, tau=tau, lam=lam, ddq=ddq,
            tau_const=tau_const, u_def_reset=pid_at_reset(e_def, s["I_def"], "def", F_ff),
            u_spd_reset=pid_at_reset(e_spd, s["I_spd"], "spd"),
            e_def=e_def, e_spd=e_spd, e_q=e_q, dI_def=dI_def, dI_spd=dI_spd, dI_q=dI_q,
            df_def=df_def, df_spd=df_spd, df_q=df_q, E_kin=T, E_pot=Pg, E_spring=E_spring,
        )  # fmt: skip

    def _flow(self, t: dict, f: ModeFlags) -> sp.Matrix:
        w, dq = self.w, self.arm.dq
        c = f.contact
        return sp.Matrix(
            [
                *dq, *t["ddq"], -t["Vdot"],
                # f_def is idle in the approach mode (reset at first touch): the approach controller's clock
                t["dI_def"], t["dI_spd"], t["dI_q"], t["df_def"] + (1 - c) * w.get("ap_on", 0), t["df_spd"], t["df_q"],
                (t["tau"].T * dq)[0],
                w["d"] * (dq.T * dq)[0],
                f.snubber * w["b2"] * t["dx"] ** 2,
                c * t["sigma"] * t["vy"] ** 2,
                0,
                c * sp.Abs(t["vy"]),
                c * t["s_w"] * sp.Abs(t["vy"]),
                *self.extra_flow(t, f),
            ]
        )  # fmt: skip

    def extra_torque(self, tau: sp.Matrix, rest: sp.Matrix, extra: dict) -> sp.Matrix:
        """A kind's own torque, added to the loops' and inputs' torques ``tau`` (before their limits), given
        the rest of the generalised forces (contact, damping, -c - g)."""
        return sp.zeros(self.layout.links, 1)

    def extra_flow(self, t: dict, f: ModeFlags) -> list:
        """The flows of a kind's own states (after the shared ones)."""
        return []

    def extra_observables(self, t: dict) -> dict:
        """A kind's own observables by name."""
        return {}

    def _observe(self, t: dict) -> sp.Matrix:
        F_tip = self.solve_JT(t["A"].T * t["lam"])  # (3.19)
        vals = dict(
            x=t["x"], y=t["y"], dx=t["dx_tip"], dy=t["dy"], deformation=t["delta"], F_spring=t["F_spring"],
            F_snubber=t["F_snub"], F_brush=t["F_brush"], F_friction=t["F_friction"], lambda_=t["lam"],
            F_tip_x=F_tip[0], F_tip_y=F_tip[1], Vdot=t["Vdot"], sigma=t["sigma"], beta=t["beta"], z=t["z"],
            stroke_width=t["s_w"], phi=t["phi"], rate_d=t["rate_d"],
            vy_d=t["vy_d"], E_kin=t["E_kin"], E_pot=t["E_pot"], E_spring=t["E_spring"],
            **{f"tau{i + 1}": t["tau"][i] for i in range(self.layout.links)}, **self.extra_observables(t),
        )  # fmt: skip
        return sp.Matrix([vals[k] for k in self.layout.observable_names])

    # --- the task-space approach controller (docs/MODEL.md, Approach controller) ---------------------
    def approach_reference(self) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
        """The arm tip's reference (position, velocity, acceleration): per axis the quintic (minimum-jerk)
        from the start (fk and J dq at the scenario's start configuration, zero acceleration) to the
        target (x_c - L_b, ap_y) reached at t_a = ap_T with velocity (ap_v, 0) and zero acceleration; held
        there (velocity (ap_v, 0)) after ap_T and on any approach after the first contact (s_len > 0)."""
        arm, w, s = self.arm, self.w, self.s
        start = {**dict(zip(arm.q, (w["ap_q1"], w["ap_q2"]))), **dict(zip(arm.dq, (w["ap_dq1"], w["ap_dq2"])))}
        p0 = arm.fk[:2, 0].xreplace(start)
        v0 = (arm.J * arm.dq).xreplace(start)
        pT = sp.Matrix([w["x_c"] - w["L_b"], w["ap_y"]])
        vT = sp.Matrix([w["ap_v"], 0])
        return approach_path(w, s, p0, v0, pT, vT)

    def _approach_torque(self) -> sp.Matrix:
        """Computed torque in task space: tau = M J^-1 (a_d - Jdot dq) + c + g + d dq with the PD command
        a_d = a_ref + kd (v_ref - v) + kp (p_ref - p); J^-1 through det J / max(det J^2, (L1 L2 sing_eps)^2),
        exact away from the singularity (the scenario checks the path) and finite everywhere."""
        arm, w = self.arm, self.w
        p_ref, v_ref, a_ref = self.approach_reference()
        p, v = arm.fk[:2, 0], arm.J * arm.dq
        a_d = a_ref + w["ap_kd"] * (v_ref - v) + w["ap_kp"] * (p_ref - p)
        J = arm.J
        det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        floor = (arm.L[0] * arm.L[1] * w["sing_eps"]) ** 2
        J_inv = sp.Matrix([[J[1, 1], -J[0, 1]], [-J[1, 0], J[0, 0]]]) * (det / Max(det**2, floor))
        return arm.M * (J_inv * (a_d - arm.Jdot * arm.dq)) + arm.h + w["d"] * arm.dq

    def _handover(self, ts: dict[str, sp.Expr]) -> dict[str, sp.Expr]:  # state -> its step at the reset
        """At first touch with the approach controller on: the deformation-rate and painting-speed
        integrators set so that the contact mode's torque tau_const + A^T u_def + M J^-1 (0, u_spd) equals
        the approach torque just before (no jump): with dtau = tau_approach - tau_const, b = J M^-1 dtau
        and G = J M^-1 J^T, u_def = b_x / G_xx, u_spd = b_y - G_yx u_def; a loop that is off or has no
        integral gain takes no share (its part of the torque then jumps)."""
        arm, w = self.arm, self.w
        ta = self.terms["approach"]
        dtau = ta["tau"] - ta["tau_const"]
        b = arm.J * arm.solve_M(dtau)
        G = arm.J * arm.solve_M(arm.J.T)
        out = {}
        u_def = 0
        for pre, state in (("def", "I_def"), ("spd", "I_spd")):
            ki = w[pre + "_ki"]
            share = w["ap_on"] * w[pre + "_on"] * Min(1, ki * 1e12)
            if pre == "def":
                u_def = share * b[0] / G[0, 0]
                target = u_def
            else:
                target = share * (b[1] - G[1, 0] * u_def)
            out[state] = share * (target - ts[f"u_{pre}_reset"]) / Max(ki, 1e-12)
        return out

    # --- the automaton -----------------------------------------------------------------------------
    @cached_property
    def modes(self) -> tuple[Mode, ...]:
        w, s = self.w, self.s
        sing = Guard(w["sing_eps"] ** 2 - sp.sin(self.arm.q[1]) ** 2, "singular", doc="|sin q2| < sing_eps")
        dry = Guard(-s["V"], "dry", "dry", doc="paint volume reaches 0")
        # the whole arm stays on its side of the canvas: every link is a segment between joints, so it
        # is enough that every joint is (the tip is the brush holder: the brush's deformation keeps it
        # at x <= x_c - h, the hard point). Written for the elbow as cos(q1) - x_c / L1 (L1 > 0), the
        # sign of x_elbow - x_c: L1*cos(q1) would be a common subexpression of the flow's x, whose sums
        # the CSE would then reorder (other roundings, other runs); this form shares only cos(q1)
        L1 = self.arm.L[0]
        collide = tuple(Guard(sp.expand(jx / L1) - w["x_c"] / L1, "collision",
                              doc=f"joint {i} reaches the canvas: x = x_c")
                        for i, (jx, _) in enumerate(self.arm.joint_points, 2))
        t = self.terms
        d = {name: t[name]["delta"] for name in self.flags}
        guards = {
            "approach": (Guard(d["approach"], "spring", "contact", "first touch: delta = 0"), *collide),
            "spring": (
                Guard(-d["spring"], "approach", doc="contact lost: delta = 0"),
                Guard(d["spring"] - w["a"], "snubber", doc="snubber engages: delta = a"),
                dry,
                sing,
                *collide,
            ),
            "snubber": (
                Guard(w["a"] - d["snubber"], "spring", doc="snubber released: delta = a"),
                Guard(d["snubber"] - self.delta_hard, "hard", "impact", "hard point: delta = L_b - h"),
                dry,
                sing,
                *collide,
            ),
            "hard": (
                # one-sided: left when lambda < 0; held (hard_held = 1): the guard is -1, never crossed
                Guard((1 - w["hard_held"]) * (-t["hard"]["lam"]) - w["hard_held"], "snubber",
                      doc="lambda < 0 on a one-sided hard point: the canvas would have to pull"),
                dry,
                sing,
                *collide,
            ),
        }
        modes = tuple(
            Mode(
                name=name,
                flags=f,
                flow=self._flow(t[name], f),
                guards=guards[name],
                observe=self._observe(t[name]),
                project=self.hard_projection if f.hard else None,
            )
            for name, f in self.flags.items()
        )
        L, targets = self.layout, {*self.layout.mode_names, *(t.name for t in self.layout.terminals)}
        for m in modes:
            if m.flow.shape != (len(L.states), 1) or m.observe.shape != (len(L.observables), 1):
                raise AssertionError(f"mode {m.name}: flow or observables disagree with the painting layout")
            if any(g.target not in targets for g in m.guards):
                raise AssertionError(f"mode {m.name}: a guard targets neither a mode nor a terminal")
        return modes
