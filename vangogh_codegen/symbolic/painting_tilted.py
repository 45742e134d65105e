"""The tilted brush (arm kind ``planar3``): the thesis's painting model on a 3-link planar arm whose last
link holds the brush along its axis, at the angle theta = q1 + q2 + q3 to the canvas normal (+x).

Everything but the contact geometry and the orientation loop is ``painting.PaintingModel``'s (brush
laws, friction, paint, the deformation-rate, painting-speed and quality loops, torque limits, modes,
guards, resets); docs/MODEL.md section 8 gives every choice and its reason. In short, with H the brush
holder (the tip of link 3) and e_b = (cos theta, sin theta) the brush axis:

- deformation: the brush's axial compression delta = L_b - (x_c - x_H) / cos(theta), the undeformed
  length minus the holder's distance to the canvas along the axis (the thesis's x + L_b - x_c at
  theta = 0); the spring, the snubber and the hard point act on it, as generalised forces
  -F dDelta/dq (the gradient of their energy), so the constraint row of the hard point is
  A = d(delta)/dq;
- the paint is laid where the axis meets the canvas, y_c = y_H + (x_c - x_H) tan(theta); friction
  opposes its velocity v_y = dy_c/dt and acts there (generalised force (dy_c/dq)^T F_y);
- the stroke width follows the axial deformation as in (3.28)-(3.29);
- the task is (x_H, y_H, theta): the painting-speed loop's torque M J^-1 (0, a_y, 0) moves neither x_H
  nor the brush angle; the brush-angle loop (a PID on theta_d - theta, its derivative on the measured
  rate, theta_d = theta_b + theta_rate s_len) commands theta's acceleration a_theta, and joint 3's
  torque delivers it exactly (the exact feedback linearisation of theta through the wrist, in each
  mode's own dynamics).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache, cached_property

import sympy as sp

from .painting import ModeFlags, PaintingModel
from .cse_group import cse_group
from .saturation import clip


@cache
def _generic_solve(n: int, cols: int) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(K, b, K^-1 b) for placeholder symbols: the LU solve of an n x n system, done once on symbols."""
    K = sp.Matrix(n, n, lambda i, j: sp.Dummy(f"k{i}{j}"))
    b = sp.Matrix(n, cols, lambda i, j: sp.Dummy(f"b{i}{j}"))
    return K, b, K.LUsolve(b)


def solve(K: sp.Matrix, rhs: sp.Matrix) -> sp.Matrix:
    """K^-1 rhs by the LU solve of placeholders, then the entries put in (``xreplace``): the expression
    LUsolve gives, without its zero tests on the 3-link arm's large entries (minutes of SymPy time)."""
    Ks, bs, sol = _generic_solve(K.rows, rhs.cols)
    return sol.xreplace({**dict(zip(Ks, K)), **dict(zip(bs, rhs))})


class TiltedPaintingModel(PaintingModel):
    """The painting model of arm kind ``planar3``: a third joint holds the brush at an angle."""

    KIND = "planar3"

    @cached_property
    def M_inv(self) -> sp.Matrix:
        """M^-1, each entry a CSE boundary (``cse_group``): every solve with M in the flow (the dynamics,
        the hard point's constraint, the wrist's linearisation, the anti-windup) multiplies these nine
        numbers, computed once per evaluation, instead of repeating an LU solve's expressions."""
        inv = solve(self.arm.M, sp.eye(self.arm.n))
        return inv.applyfunc(cse_group)

    @cached_property
    def M_grouped(self) -> sp.Matrix:
        """M, each entry a CSE boundary: computed in the same pass as :attr:`M_inv` (which reads them), so
        the flow's other products with M (the painting-speed torque) do not compute them again."""
        return self.arm.M.applyfunc(cse_group)

    def solve_M(self, rhs: sp.Matrix) -> sp.Matrix:
        return self.M_inv * rhs

    @cached_property
    def J_inv(self) -> sp.Matrix:
        """J^-1 of the task (x_H, y_H, theta), each entry a CSE boundary as :attr:`M_inv`'s."""
        return solve(self.arm.J, sp.eye(self.arm.n)).applyfunc(cse_group)

    def solve_JT(self, rhs: sp.Matrix) -> sp.Matrix:
        return self.J_inv.T * rhs

    @cached_property
    def geometry(self) -> dict[str, sp.Expr]:
        arm, w = self.arm, self.w
        q, dq = arm.q, arm.dq
        xH, yH, theta = arm.fk[0], arm.fk[1], arm.fk[2]
        cos_t = sp.cos(theta)
        gap = w["x_c"] - xH  # the holder's distance to the canvas along the normal
        delta = w["L_b"] - gap / cos_t
        y_c = yH + gap * sp.sin(theta) / cos_t
        A = sp.Matrix([delta]).jacobian(q)
        Jc_y = sp.Matrix([y_c]).jacobian(q)
        v = arm.J * dq
        vy = (Jc_y * dq)[0]
        return dict(x=xH, y=yH, dx=v[0], dy=vy, vy=vy, ddelta=(A * dq)[0], delta=delta, A=A,
                    Adot=arm.time_derivative(A), theta=theta, y_c=y_c, Jc_y=Jc_y)

    def contact_forces(self, F_brush: sp.Expr, F_fric_y: sp.Expr) -> sp.Matrix:
        """The brush along its deformation (-F_brush dDelta/dq), friction at the contact point."""
        return self.geometry["A"].T * (-F_brush) + self.geometry["Jc_y"].T * F_fric_y

    def task_torque(self, u_spd: sp.Expr) -> sp.Matrix:
        """M J^-1 (0, a_y, 0): the painting speed, neither x_H nor the brush angle moved."""
        return self.M_grouped * (self.J_inv * sp.Matrix([0, u_spd, 0]))

    def extra_torque(self, tau: sp.Matrix, rest: sp.Matrix, extra: dict) -> sp.Matrix:
        """The wrist servo by exact feedback linearisation of the brush angle through joint 3: given the
        other joints' torques and the rest of the generalised forces (contact, damping, c and g), joint 3's
        torque is the one for which theta'' = q1'' + q2'' + q3'' is the loop's command a_theta, in the
        mode's own dynamics (on the hard point, the constrained ones). ddq is affine in tau3,
        ddq = R (tau_0 + rest + e3 tau3) + r (R = M^-1, or M^-1 projected off A on the hard point; r the
        constraint's drift term), so tau3 = (a_theta - b (R (tau_0 + rest) + r)) / (b R e3), b = (1, 1, 1).
        It replaces joint 3's share of the other loops' torques (their task torques keep the angle only
        approximately). A joint-space law (M33 a_theta + g3) leaves the arm's motion and the joint
        damping to swing the light wrist (between 10 and 45 deg on s8)."""
        arm, w, geo = self.arm, self.w, self.geometry
        A, Adot, dq = geo["A"], geo["Adot"], arm.dq
        n = arm.n
        b = sp.ones(1, n)
        e3 = sp.Matrix([0] * (n - 1) + [1])
        if extra["flags"].hard:
            Minv_At = self.solve_M(A.T)
            s_A = (A * Minv_At)[0]

            def response(v: sp.Matrix) -> sp.Matrix:
                m = self.solve_M(v)
                return m - Minv_At * ((A * m)[0] / s_A)

            drift = -Minv_At * ((Adot * dq)[0] / s_A)
        else:
            response, drift = self.solve_M, sp.zeros(n, 1)
        # the other joints' torques as delivered (within their limits)
        tau0 = sp.Matrix([*(clip(tau[i], -w[f"tau_max{i + 1}"], w[f"tau_max{i + 1}"]) for i in range(n - 1)), 0])
        gain = (b * response(e3))[0]
        theta_dd0 = (b * (response(tau0 + rest) + drift))[0]
        terms = extra["terms"]
        terms["ang_gain"] = gain  # theta'' per N m of joint 3: the anti-windup's undelivered share
        tau3 = (terms["u_ang"] - theta_dd0) / gain
        return sp.Matrix([0] * (n - 1) + [w["ang_on"] * (tau3 - tau[n - 1])])

    def extra_terms(self, pid: Callable, f: ModeFlags) -> dict:
        s, w = self.s, self.w
        theta_d = w["theta_b"] + w["theta_rate"] * s["s_len"]
        e_ang = theta_d - self.geometry["theta"]
        dtheta = sum(self.arm.dq)
        # a PID whose derivative acts on the measured rate (no kick when the setpoint moves), on in every
        # mode: the brush is held at its angle from the start, through the approach
        u_raw = w["ang_kp"] * e_ang + w["ang_ki"] * s["I_ang"] - w["ang_kd"] * dtheta
        u_ang = w["ang_on"] * clip(u_raw, -w["ang_umax"], w["ang_umax"])
        return {"flags": f, "terms": dict(theta_d=theta_d, e_ang=e_ang, dI_ang=w["ang_on"] * e_ang, u_ang=u_ang,
                                          u_ang_raw=w["ang_on"] * u_raw)}

    def extra_flow(self, t: dict, f: ModeFlags) -> list:
        w = self.w
        # back-calculation: the loop's own saturation and the angular acceleration the wrist's torque
        # limit did not deliver (not the other joints' limits: they are not this loop's to unwind)
        return [t["dI_ang"] + w["ang_kaw"] * (t["u_ang"] - t["u_ang_raw"]
                                               + w["ang_on"] * t["dtau"][2] * t["ang_gain"])]

    def extra_observables(self, t: dict) -> dict:
        g = self.geometry
        return dict(theta=g["theta"], theta_d=t["theta_d"], y_contact=g["y_c"])

    # --- the hard point on the axial deformation -----------------------------------------------
    @cached_property
    def impact_projection(self) -> sp.Matrix:
        """dq+ = dq - M^-1 A^T (A dq) / (A M^-1 A^T), A = d(delta)/dq: the inelastic impact."""
        arm, A = self.arm, self.geometry["A"]
        Minv_At = self.solve_M(A.T)
        return arm.dq - Minv_At * ((A * arm.dq)[0] / (A * Minv_At)[0])

    def hard_residual(self) -> tuple[sp.Expr, sp.Matrix]:
        return self.geometry["delta"] - self.delta_hard, self.geometry["A"]
