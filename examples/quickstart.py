"""Quickstart: the arm's dynamics through load_dynamics, then one preset stroke through simulate.

    python examples/quickstart.py
"""

import numpy as np

from vangogh_codegen import Scenario, load_dynamics, quanser_parameters, simulate


def main() -> None:
    dyn = load_dynamics("centre_of_mass", "c")  # or "casadi", "sympy"
    p = quanser_parameters()  # Table 4.5, SI
    q, dq = np.array([-1.3, 0.5]), np.array([0.2, -0.1])
    print("M(q) =\n", dyn.M(q, p))
    print("g(q) =", dyn.g(q, p))
    print("tip (x, y, phi) =", dyn.fk(q, p))
    print("ddq with tau = 0 =", dyn.forward_dynamics(q, dq, np.zeros(2), p))

    scenario = Scenario.preset("s6-quality-control").with_overrides({"canvas.eta": 0.3})
    result = simulate(scenario)
    print(f"\n{scenario.name}: {len(result.series)} samples")
    for key, value in result.outputs.items():
        print(f"  {key:36s} {value}")
    phi = result.series["phi"]
    print(f"  phi over the stroke: min {np.nanmin(phi):.4g}, max {np.nanmax(phi):.4g}")


if __name__ == "__main__":
    main()
