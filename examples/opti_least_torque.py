"""Optimal control over the generated dynamics with CasADi's Opti and IPOPT.

1. Static: the 3-link arm's joint angles that hold the tip at a canvas point with the least gravity
   torque (the redundant joint is chosen by the optimiser).
2. Dynamic: a multiple-shooting torque trajectory (RK4 over the 2-link forward dynamics) that moves the
   Quanser arm between two rest configurations with the least torque effort.

Both run over the compiled CasADi functions (casadi.external, with derivatives); pass --sx for the
saved SX functions instead.

    python examples/opti_least_torque.py [--sx]
"""

import sys

import casadi as ca
import numpy as np

from vangogh_codegen import load_dynamics, quanser_parameters

COMPILED = "--sx" not in sys.argv[1:]
IPOPT = ({"print_time": False}, {"print_level": 0, "sb": "yes"})


def least_gravity_torque(target=(0.35, 0.1)) -> np.ndarray:
    dyn = load_dynamics("centre_of_mass", "casadi", links=3)
    p = np.array([0.343, 0.267, 0.2, 1.51, 0.873, 0.4, 0.0392, 0.00808, 0.002, 9.81])
    g, fk = dyn.function("g", COMPILED), dyn.function("fk", COMPILED)
    opti = ca.Opti()
    q = opti.variable(3)
    opti.minimize(ca.sumsqr(g(q, p)))
    opti.subject_to(fk(q, p)[:2] == ca.DM(target))
    opti.set_initial(q, [-0.5, 1.5, 0.5])
    opti.solver("ipopt", *IPOPT)
    q_opt = opti.solve().value(q)
    print(f"tip at {target}: q = {np.round(q_opt, 4)} rad, gravity torque = {np.round(dyn.g(q_opt, p), 4)} N m")
    return q_opt


def least_effort_move(q0=(-1.3, 0.5), q1=(-0.9, 1.0), T=1.0, N=20) -> np.ndarray:
    dyn = load_dynamics("centre_of_mass", "casadi")
    p = quanser_parameters()
    fd = dyn.function("forward_dynamics", COMPILED)

    def f(x, u):  # x = (q, dq)
        return ca.vertcat(x[2:], fd(x[:2], x[2:], u, p))

    h = T / N
    opti = ca.Opti()
    X, U = opti.variable(4, N + 1), opti.variable(2, N)
    for k in range(N):  # RK4 shooting intervals
        x, u = X[:, k], U[:, k]
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        opti.subject_to(X[:, k + 1] == x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    opti.subject_to(X[:, 0] == ca.DM([*q0, 0, 0]))
    opti.subject_to(X[:, N] == ca.DM([*q1, 0, 0]))
    opti.subject_to(opti.bounded(-5, ca.vec(U), 5))  # the thesis's 1-5 N m range
    opti.minimize(h * ca.sumsqr(U))
    opti.set_initial(X, np.linspace([*q0, 0, 0], [*q1, 0, 0], N + 1).T)
    opti.solver("ipopt", *IPOPT)
    sol = opti.solve()
    tau = sol.value(U)
    print(f"move {q0} -> {q1} rad in {T} s: effort {h * np.sum(tau**2):.4f} N^2 m^2 s, "
          f"peak |tau| = {np.abs(tau).max():.3f} N m")
    return tau


if __name__ == "__main__":
    print("CasADi functions:", "compiled (casadi.external)" if COMPILED else "saved SX")
    least_gravity_torque()
    least_effort_move()
