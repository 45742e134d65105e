"""Write the inputs of the C controller demo (main.c) for a preset: every vgc_params field by name, the
plant's P (its loops off) and y0, the SIL settings and the integrator settings, all SI.

    python write_inputs.py s6-quality-control > s6.txt
"""

import sys

from vangogh_codegen import Scenario
from vangogh_codegen.model.controller import params_fields
from vangogh_codegen.runtime.controller import params_values
from vangogh_codegen.runtime.simulate import run_raw_options
from vangogh_codegen.sil import plant_scenario
from vangogh_codegen.units import to_si

scenario = Scenario.preset(sys.argv[1] if len(sys.argv) > 1 else "s6-quality-control")
plant = plant_scenario(scenario)
names = [p.name for p in params_fields(scenario.layout)]
print("params", len(names))
for name, value in zip(names, params_values(scenario.layout, scenario.values_si())):
    print(name, repr(float(value)))
opt = run_raw_options(scenario)
sil = (scenario.get("robot.encoder_counts"), to_si(scenario.get("robot.noise_deg"), "deg"),
       scenario.get("robot.noise_seed"))
for tag, values in (("plant", plant.hybrid_parameters()), ("y0", plant.initial_state()), ("sil", sil),
                    ("options", [opt[k] for k in ("t_max", "rtol", "atol", "dt_out", "h_max", "event_tol")])):
    print(tag, len(values), " ".join(repr(float(v)) for v in values))
