"""The sweep's fast path (vangogh_codegen/batch.py) gives run_one's outcome: status, message, outputs
(to 1e-12 relative) and warnings, for valid, invalid and warned overrides, and the keys it cannot
take (selectors, flags, sim keys, keys read by defaults) go through run_one."""

from __future__ import annotations

import math
import random

import pytest

from vangogh_codegen import Scenario
from vangogh_codegen.batch import _cached_base, run_outputs
from vangogh_codegen.runs import run_one
from vangogh_codegen.scenario.keys import KEY_INDEX


def _same_outcome(base, overrides):
    slow = run_one(base, overrides, keep_result=False)
    fast = run_outputs(base, overrides)
    assert (fast.status, fast.message, fast.warnings) == (slow.status, slow.message, slow.warnings), overrides
    assert fast.outputs.keys() == slow.outputs.keys()
    for k, a in slow.outputs.items():
        b = fast.outputs[k]
        if isinstance(a, float) and isinstance(b, float):
            assert math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0), (k, a, b)
        else:
            assert a == b, (k, a, b)
    return slow.status


def test_fast_keys_are_model_parameters_only():
    fast = _cached_base(Scenario.preset("s6-quality-control")).fast
    assert {"canvas.eta", "canvas.mu", "robot.tau1", "brush.k2"} <= fast
    for name in fast:
        assert KEY_INDEX[name].kind == "float" and not name.startswith("sim.")
    # brush.length fills brush.h and brush.a by default: it must take the full path
    assert "brush.length" not in fast and "brush.size" not in fast


@pytest.mark.parametrize("preset", ["s2", "s6-quality-control"])
def test_fast_path_gives_run_ones_outcome(preset):
    base = Scenario.preset(preset)
    rng = random.Random(5)
    cases = [{}, {"canvas.eta": 0.31}, {"canvas.eta": "0.25"}, {"canvas.eta": -1.0}, {"canvas.eta": 0.9},
             {"canvas.alpha": 0.5, "canvas.mu": 0.2}, {"canvas.mu": 0.01}, {"robot.tau1": 0.0},
             {"canvas": {"eta": 0.3}}, {"brush.length": 20.0}, {"brush.type": "soft"}, {"sim.t_max": 1.0},
             {"canvas.eta": None}, {"canvas.etaa": 0.3}, {"canvas.eta": "abc"}, {"robot.q1": -75.0}]
    for _ in range(12):
        cases.append({"canvas.eta": round(rng.uniform(0.05, 0.7), 3), "canvas.mu": round(rng.uniform(0.05, 0.7), 3),
                      "robot.tau2": round(rng.uniform(0.5, 5.5), 2)})
    statuses = {_same_outcome(base, c) for c in cases}
    assert {"dry", "invalid"} <= statuses
