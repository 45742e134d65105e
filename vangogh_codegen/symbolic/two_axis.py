"""The two-axis painting model: the thesis's brush, friction and paint on the spatial arm, painting a
curve on the canvas x = x_c, and the path follower that draws it (docs/MODEL.md 6).

The same automaton as ``painting.py`` (its modes, guards, resets, terminals and controllers' PIDs),
with these differences, each written in docs/MODEL.md:

- the tip moves in 3-D; the brush stays normal to the canvas (along x), so its deformation, spring,
  snubber and hard point (A = J_x) are the 2-link model's;
- friction is viscous in the canvas plane, ``F = -sigma (v_y, v_z)`` (the thesis's law with the
  sliding velocity a vector: smooth at rest by construction, no sign function to regularise);
- paint is laid along the path: ``s_len`` integrates the tip's speed in the canvas plane, ``phi =
  Vdot / max(speed, 1 mm/s)``;
- the painting-speed loop acts along the path's tangent, a cross-track loop holds the tip on the path,
  an in-plane computed torque (the arm's own dynamics, the brush's and friction's forces, the hard
  point's multiplier) makes the tip's (y, z) acceleration the loops' command exactly, and leaves x to
  the thesis's deformation loop, whose force the arm's gravity and Coriolis compensation no longer
  disturbs.
"""

from __future__ import annotations

from functools import cached_property, partial

import sympy as sp

from ..model.layout import PATH_SEGMENTS
from .cse_group import cse_group
from .painting import VY_FLOOR, Guard, HybridModel, Mode, ModeFlags, approach_path, pid_terms, quality_setpoints
from .saturation import Max, Min, clip
from .spatial import SpatialArm


def bezier_chain(B: list[sp.Expr], u: sp.Expr, segments: int) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """p(u), p'(u), p''(u) of a chain of cubic Bezier segments (control points ``B``, segment k over
    u in [k, k + 1] with points B[3k .. 3k + 3]), without a branch: each segment's own parameter
    ``t_k = clip(u - k, 0, 1)`` and p(u) = B[0] + sum_k (b_k(t_k) - b_k(0)), which telescopes to the
    segment that holds u. p' and p'' telescope the same way when the chain is C2 (what the planner
    gives); past the last point p stays there and p' is its end tangent."""
    p, dp, ddp = B[0], 3 * (B[1] - B[0]), 6 * (B[2] - 2 * B[1] + B[0])
    for k in range(segments):
        b0, b1, b2, b3 = B[3 * k : 3 * k + 4]
        t = clip(u - k, 0, 1)
        s = 1 - t
        p += s**3 * b0 + 3 * s**2 * t * b1 + 3 * s * t**2 * b2 + t**3 * b3 - b0
        dp += 3 * (s**2 * (b1 - b0) + 2 * s * t * (b2 - b1) + t**2 * (b3 - b2)) - 3 * (b1 - b0)
        ddp += 6 * (s * (b2 - 2 * b1 + b0) + t * (b3 - 2 * b2 + b1)) - 6 * (b2 - 2 * b1 + b0)
    return p, dp, ddp


class TwoAxisPainting(HybridModel):
    """The painting robot on the spatial arm, painting the path of its parameters."""

    #: the arm kind this class models (``model/naming.py`` ARM_KINDS)
    KIND = "spatial3"

    def _make_arm(self, model: str) -> SpatialArm:
        return SpatialArm(model)

    @cached_property
    def path(self) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
        """p(u), p'(u), p''(u) as (y, z) columns."""
        n = 3 * PATH_SEGMENTS + 1
        cols = [bezier_chain([self.w[f"path_{c}{i}"] for i in range(n)], self.s["u"], PATH_SEGMENTS) for c in "yz"]
        return tuple(sp.Matrix([cols[0][j], cols[1][j]]) for j in range(3))

    # --- the shared physics, for given mode flags -------------------------------------------------
    def _terms(self, f: ModeFlags) -> dict[str, sp.Expr]:
        arm, s, w = self.arm, self.s, self.w
        dq = arm.dq
        x, y, z = arm.fk
        v = arm.J * dq
        dx, vy, vz = v
        v_plane = sp.Matrix([vy, vz])
        speed = sp.sqrt(vy**2 + vz**2)
        delta = x + w["L_b"] - w["x_c"]
        c, sn, hd = f.contact, f.snubber, f.hard
        F_spring = c * w["k1"] * delta

        def snubber(rate):
            return sn * (w["k2"] * (delta - w["a"]) + w["b2"] * rate)

        F_snub = snubber(dx)
        F_brush = F_spring + F_snub
        gV = 1 - s["V"] / w["V_max"]
        sigma = (w["mu"] - w["alpha"]) * gV + w["alpha"]
        F_fric = -c * sigma * v_plane
        zr = (w["z_max"] - w["z_min"]) * delta / (w["L_b"] - w["g_hard"] * w["h"]) + w["z_min"]
        s_w = w["b_w"] * zr
        beta = (w["beta_min"] - w["beta_max"]) * gV + w["beta_max"]
        Vdot = c * s_w * w["eta"] * beta
        phi = Vdot / Max(speed, VY_FLOOR)
        pid = partial(pid_terms, w)

        # the quality loop -> the setpoints of the speed (now along the path) and deformation loops
        e_q, u_q, dI_q, df_q, vt_d, rate_d = quality_setpoints(w, pid, c, phi, s["I_q"], s["f_q"], delta,
                                                               self.delta_hard, hd)
        held = w["hard_held"]
        ap = self.approach_on
        # the deformation-rate loop, a force along x through A^T as in the 2-link model; without the
        # approach controller it also brings the brush to the canvas (approach at rate_d), the path
        # follower holding the tip at the start; with it, it is idle until the first touch
        e_def = rate_d - dx
        F_ff = F_spring + snubber(rate_d)
        def_active = w["def_on"] * ((1 - held) if hd else 1) * (1 if c else 1 - ap)
        u_def, dI_def, df_def = pid(e_def, s["I_def"], s["f_def"], "def", def_active, F_ff)

        # the path: its reference point p(u), unit tangent t and normal n (t turned +90 deg in (y, z))
        p, dp, ddp = self.path
        dp_norm = sp.sqrt(dp[0] ** 2 + dp[1] ** 2)
        t = dp / dp_norm
        n = sp.Matrix([-t[1], t[0]])
        kappa = (dp[0] * ddp[1] - dp[1] * ddp[0]) / dp_norm**3
        e = sp.Matrix([y, z]) - p
        e_t, e_n = (e.T * t)[0], (e.T * n)[0]
        v_t, v_n = (v_plane.T * t)[0], (v_plane.T * n)[0]
        # along the path: the painting-speed PID (contact), or a hold at the start (approach)
        e_spd = vt_d - v_t
        u_spd, dI_spd, df_spd = pid(e_spd, s["I_spd"], s["f_spd"], "spd", c * w["spd_on"])
        a_t = u_spd if c else -w["path_kp"] * e_t - w["path_kd"] * v_t
        a_n = c * kappa * v_t**2 - w["path_kp"] * e_n - w["path_kd"] * v_n
        du = c * (v_t + w["path_ku"] * e_t) / dp_norm  # u follows the tip's closest point of the path
        a_plane = a_t * t + a_n * n

        # torques: the inputs, the deformation loop, gravity and Coriolis compensation, then the in-plane
        # computed torque tau_path = M J^-1 (0, a_y - b_y, a_z - b_z), b the tip's (y, z) acceleration
        # without it (with the hard point's multiplier, which tau_path does not change: A M^-1 tau_path = 0)
        on = w["path_on"]
        F_ext = sp.Matrix([-F_brush, *F_fric])
        tau_in = sp.Matrix([w["tau0"], w["tau1"], w["tau2"]])
        tau_rest = tau_in + arm.A.T * u_def + on * arm.h
        rhs_rest = tau_rest - w["d"] * dq + arm.J.T * F_ext - arm.h
        if hd:
            lam_rest = ((arm.A * arm.solve_M(rhs_rest))[0] + (arm.Adot * dq)[0]) / (arm.A * arm.solve_M(arm.A.T))[0]
            rhs_rest = rhs_rest - arm.A.T * lam_rest
        b = arm.J * arm.solve_M(rhs_rest) + arm.Jdot * dq
        tau_path = on * arm.M * arm.solve_J(sp.Matrix([0, a_plane[0] - b[1], a_plane[1] - b[2]]))
        tau_raw = tau_rest + tau_path
        if not c:  # the approach mode: with the approach controller on, its torque replaces the others
            tau_ap = self._approach_torque()
            tau_raw = sp.Matrix([tau_raw[i] + ap * cse_group(tau_ap[i] - tau_raw[i], ap) for i in range(3)])
        tau = sp.Matrix([clip(tau_raw[i], -w[f"tau_max{i}"], w[f"tau_max{i}"]) for i in range(3)])
        rhs = tau - w["d"] * dq + arm.J.T * F_ext - arm.h
        if hd:
            lam = ((arm.A * arm.solve_M(rhs))[0] + (arm.Adot * dq)[0]) / (arm.A * arm.solve_M(arm.A.T))[0]
            ddq = arm.solve_M(rhs - arm.A.T * lam)
        else:
            lam = sp.Integer(0)
            ddq = arm.solve_M(rhs)
        T, Pg = arm.energies
        E_spring = c * w["k1"] * delta**2 / 2 + sn * w["k2"] * (delta - w["a"]) ** 2 / 2
        return dict(
            x=x, y=y, z=z, dx=dx, vy=vy, vz=vz, speed=speed, delta=delta, F_spring=F_spring, F_snub=F_snub,
            F_brush=F_brush, F_friction=c * sigma * speed, sigma=sigma, zr=zr, s_w=s_w, beta=beta, Vdot=Vdot,
            phi=phi, vt_d=vt_d, rate_d=rate_d, tau=tau, lam=lam, ddq=ddq, du=du, e_def=e_def, e_spd=e_spd,
            e_q=e_q, dI_def=dI_def, dI_spd=dI_spd, dI_q=dI_q, df_def=df_def, df_spd=df_spd, df_q=df_q,
            E_kin=T, E_pot=Pg, E_spring=E_spring, p=p, e_t=e_t, e_n=e_n, kappa=kappa, tangent=t,
            tau_base=tau_in + on * arm.h,
            u_def_reset=F_ff + w["def_kp"] * e_def + w["def_ki"] * s["I_def"],  # the PIDs' outputs just after
            u_spd_reset=w["spd_kp"] * e_spd + w["spd_ki"] * s["I_spd"],          # a reset that sets filt = e
        )  # fmt: skip

    def _flow(self, t: dict, f: ModeFlags) -> sp.Matrix:
        w, dq = self.w, self.arm.dq
        c = f.contact
        return sp.Matrix(
            [
                *dq, *t["ddq"], -t["Vdot"],
                # f_def is idle in the approach mode with the approach controller on: its clock t_a
                t["dI_def"], t["dI_spd"], t["dI_q"], t["df_def"] + (1 - c) * self.approach_on, t["df_spd"], t["df_q"],
                (t["tau"].T * dq)[0],
                w["d"] * (dq.T * dq)[0],
                f.snubber * w["b2"] * t["dx"] ** 2,
                c * t["sigma"] * t["speed"] ** 2,
                0,
                c * t["speed"],
                c * t["s_w"] * t["speed"],
                t["du"],
            ]
        )  # fmt: skip

    def _observe(self, t: dict) -> sp.Matrix:
        F_tip = self.arm.solve_JT(self.arm.A.T * t["lam"])  # (3.19)
        vals = dict(
            x=t["x"], y=t["y"], dx=t["dx"], dy=t["vy"], deformation=t["delta"], F_spring=t["F_spring"],
            F_snubber=t["F_snub"], F_brush=t["F_brush"], F_friction=t["F_friction"], lambda_=t["lam"],
            F_tip_x=F_tip[0], F_tip_y=F_tip[1], Vdot=t["Vdot"], sigma=t["sigma"], beta=t["beta"], z=t["zr"],
            stroke_width=t["s_w"], phi=t["phi"], tau1=t["tau"][1], tau2=t["tau"][2], rate_d=t["rate_d"],
            vy_d=t["vt_d"], E_kin=t["E_kin"], E_pot=t["E_pot"], E_spring=t["E_spring"],
            z_tip=t["z"], dz_tip=t["vz"], speed=t["speed"], F_tip_z=F_tip[2], tau0=t["tau"][0],
            path_y=t["p"][0], path_z=t["p"][1], e_t=t["e_t"], e_n=t["e_n"], kappa=t["kappa"],
        )  # fmt: skip
        return sp.Matrix([vals[k] for k in self.layout.observable_names])

    # --- the task-space approach controller (docs/MODEL.md 6, the approach) ----------------------------
    @cached_property
    def approach_on(self) -> sp.Expr:
        """The approach controller's switch: ap_on until the first contact has painted (s_len > 0). After
        it, an approach (the brush lost the canvas mid-stroke) is the path follower's hold at the current
        path point while the deformation loop brings the brush back, not a pull back to the start."""
        return self.w["ap_on"] * (1 - Min(1, self.s["s_len"] * 1e12))

    def approach_reference(self) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
        """The arm tip's reference (position, velocity, acceleration): the minimum-jerk path from the start
        (fk and J dq at the scenario's start configuration) to the path's start, the brush touching the
        canvas (x_c - L_b, p(0)), reached at t_a = ap_T with velocity (ap_v, 0, 0)."""
        arm, w = self.arm, self.w
        start = {**{q: w[f"ap_q{i}"] for i, q in enumerate(arm.q)}, **{dq: w[f"ap_dq{i}"] for i, dq in enumerate(arm.dq)}}
        p0 = arm.fk.xreplace(start)
        v0 = (arm.J * arm.dq).xreplace(start)
        pT = sp.Matrix([w["x_c"] - w["L_b"], w["path_y0"], w["path_z0"]])
        vT = sp.Matrix([w["ap_v"], 0, 0])
        return approach_path(w, self.s, p0, v0, pT, vT)

    def _approach_torque(self) -> sp.Matrix:
        """Computed torque in task space, as the 2-link arm's: tau = M J^-1 (a_d - Jdot dq) + c + g + d dq,
        a_d = a_ref + kd (v_ref - v) + kp (p_ref - p); J^-1 = adj J det J / max(det J^2, floor^2) with
        floor = L1 L2 (L1 + L2) sing_eps^2 (|det J| = L1 L2 |sin q2| r, r the tip's horizontal reach):
        exact wherever |sin q2| and r / (L1 + L2) are at least sing_eps (the scenario checks the path),
        finite everywhere."""
        arm, w = self.arm, self.w
        p_ref, v_ref, a_ref = self.approach_reference()
        a_d = a_ref + w["ap_kd"] * (v_ref - arm.J * arm.dq) + w["ap_kp"] * (p_ref - arm.fk)
        adj, det = arm.J_adjugate
        floor = arm.L[0] * arm.L[1] * (arm.L[0] + arm.L[1]) * w["sing_eps"] ** 2
        a_q = adj * (a_d - arm.Jdot * arm.dq) * (det / Max(det**2, floor**2))
        return arm.M * a_q + arm.h + w["d"] * arm.dq

    def _handover(self, ts: dict[str, sp.Expr]) -> dict[str, sp.Expr]:  # state -> its step at the reset
        """At first touch with the approach controller on, the loops take its torque over: the deformation
        loop's integrator so that the tip's x acceleration does not jump (with dtau = tau_approach -
        (tau_in + c + g), b = J M^-1 dtau: u_def = b_x / (J M^-1 J^T)_xx; the in-plane computed torque
        does not change x), the painting-speed loop's so that its command is the approach's acceleration
        along the path's tangent (the path follower's in-plane command is exact). A loop that is off or
        has no integral gain takes no share."""
        arm, w = self.arm, self.w
        ta, tc = self.terms["approach"], self.terms["spring"]
        b = arm.J * arm.solve_M(ta["tau"] - ta["tau_base"])
        G_xx = (arm.A * arm.solve_M(arm.A.T))[0]
        a_ap = arm.J * ta["ddq"] + arm.Jdot * arm.dq
        targets = {"def": b[0] / G_xx, "spd": a_ap[1] * tc["tangent"][0] + a_ap[2] * tc["tangent"][1]}
        out = {}
        for pre, state in (("def", "I_def"), ("spd", "I_spd")):
            ki = w[pre + "_ki"]
            share = self.approach_on * w[pre + "_on"] * Min(1, ki * 1e12)
            out[state] = share * (targets[pre] - ts[f"u_{pre}_reset"]) / Max(ki, 1e-12)
        return out

    # --- the automaton -----------------------------------------------------------------------------
    @cached_property
    def modes(self) -> tuple[Mode, ...]:
        w, s = self.w, self.s
        sing = Guard(w["sing_eps"] ** 2 - sp.sin(self.arm.q[2]) ** 2, "singular", doc="|sin q2| < sing_eps")
        dry = Guard(-s["V"], "dry", "dry", doc="paint volume reaches 0")
        # the elbow on the canvas's side (the tip is the brush holder, kept off it by the brush): its x
        # is L1 cos(q0) cos(q1), written as cos(q0) cos(q1) - x_c / L1 (its sign)
        L1 = self.arm.L[0]
        collide = tuple(Guard(sp.expand(jx[0] / L1) - w["x_c"] / L1, "collision",
                              doc=f"joint {i} reaches the canvas: x = x_c")
                        for i, jx in enumerate(self.arm.joint_points, 2))
        t = self.terms
        d = {name: t[name]["delta"] for name in self.flags}
        guards = {
            "approach": (Guard(d["approach"], "spring", "contact", "first touch: delta = 0"), *collide),
            "spring": (
                Guard(-d["spring"], "approach", doc="contact lost: delta = 0"),
                Guard(d["spring"] - w["a"], "snubber", doc="snubber engages: delta = a"),
                dry, sing, *collide,
            ),
            "snubber": (
                Guard(w["a"] - d["snubber"], "spring", doc="snubber released: delta = a"),
                Guard(d["snubber"] - self.delta_hard, "hard", "impact", "hard point: delta = L_b - h"),
                dry, sing, *collide,
            ),
            "hard": (
                Guard((1 - w["hard_held"]) * (-t["hard"]["lam"]) - w["hard_held"], "snubber",
                      doc="lambda < 0 on a one-sided hard point: the canvas would have to pull"),
                dry, sing, *collide,
            ),
        }  # fmt: skip
        modes = tuple(
            Mode(name=name, flags=f, flow=self._flow(t[name], f), guards=guards[name], observe=self._observe(t[name]),
                 project=self.hard_projection if f.hard else None)
            for name, f in self.flags.items()
        )
        L = self.layout
        for m in modes:
            if m.flow.shape != (len(L.states), 1) or m.observe.shape != (len(L.observables), 1):
                raise AssertionError(f"mode {m.name}: flow or observables disagree with the two-axis layout")
        return modes
