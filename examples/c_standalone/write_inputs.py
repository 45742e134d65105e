"""Write the inputs of the standalone C demo (main.c) for a preset: the arm's p, the painting
parameters P and initial state y0 packed by the layout, and the integrator settings, all SI.

    python write_inputs.py s2 > s2.txt
"""

import sys

from vangogh_codegen import Scenario, quanser_parameters
from vangogh_codegen.runtime.simulate import run_raw_options

scenario = Scenario.preset(sys.argv[1] if len(sys.argv) > 1 else "s2")
opt = run_raw_options(scenario)
for values in (quanser_parameters(), scenario.hybrid_parameters(), scenario.initial_state(),
               [opt[k] for k in ("t_max", "rtol", "atol", "dt_out", "h_max", "event_tol")]):
    print(" ".join(repr(float(v)) for v in values))
