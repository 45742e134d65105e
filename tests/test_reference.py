"""``simulate()`` against the independent reference simulator on every preset.

``benchmarks/reference/reference_sim.py`` derives the model on its own (SymPy Lagrangian, ``lambdify``,
``solve_ivp`` with events per mode, the mode switching in a Python loop) and imports nothing of the
project. Both run the preset's SI parameters and initial state (mapped by name); they must give the
same outputs table (to ``REF_REL_TOL``, 0.5 %), status, hard-point verdict and event sequence, the events
at the same times (to ``REF_EVENT_TOL``, 1e-6 s). The tolerances and the outputs' names on both sides
are the benchmark's (``benchmarks/bench.py``, section 3), which compares the same way.

The reference takes 2-5 s of CPU per stroke (s6, with all three loops, is the slowest); the presets
are separate cases, so ``pytest -n`` runs them in parallel.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from conftest import needs
from reference_runs import bench_and_reference, run_both

pytestmark = [needs("cc", "scipy", "sympy"), pytest.mark.slow]


def preset_names():
    """The presets of the thesis's arm (arm.kind = "planar2"): the reference models only that one."""
    import warnings

    from vangogh_codegen import Scenario
    from vangogh_codegen.scenario import preset_names

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [n for n in preset_names() if Scenario.preset(n).kind == "planar2"]


@pytest.mark.parametrize("name", preset_names())
def test_simulate_agrees_with_the_reference(name):
    from vangogh_codegen import Scenario

    bench, ref = bench_and_reference()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = Scenario.preset(name)
    got, want = run_both(sc)

    assert got.status == want["status"], got.message
    assert bool(got.outputs["reached_hard_point"]) == bool(want["reached_hard_point"])
    bad = {}
    for ours, theirs in bench.OUTPUT_MAP:
        a, b = got.outputs[ours], want[theirs]
        if not (a == b or abs(a - b) <= bench.REF_REL_TOL * abs(b)):
            bad[ours] = (a, b, abs(a - b) / abs(b) if b else np.inf)
    assert not bad, f"{name}: outputs (runtime, reference, relative difference) {bad}"

    names = ref.MODE_NAMES
    ours = [(float(e.t), e.from_phase, e.phase) for e in got.events if not e.is_start]
    theirs = [(float(t), names.get(a, a), b if isinstance(b, str) else names[b]) for t, a, b in want["events"]]
    assert [e[1:] for e in ours] == [e[1:] for e in theirs], f"{name}: event sequences differ"
    dt = max(abs(x[0] - y[0]) for x, y in zip(ours, theirs))
    assert dt <= bench.REF_EVENT_TOL, f"{name}: event times differ by up to {dt:.3g} s: {ours} vs {theirs}"
