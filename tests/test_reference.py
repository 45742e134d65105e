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

import importlib
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from conftest import needs

BENCH_DIR = Path(__file__).resolve().parents[1] / "benchmarks"

pytestmark = [needs("cc", "scipy", "sympy"), pytest.mark.slow]


def _module(name: str, folder: Path):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    return importlib.import_module(name)


def preset_names():
    from vangogh_codegen.scenario import preset_names

    return preset_names()


@pytest.mark.parametrize("name", preset_names())
def test_simulate_agrees_with_the_reference(name):
    from vangogh_codegen import Scenario, simulate
    from vangogh_codegen.model import painting_layout

    bench = _module("bench", BENCH_DIR)
    ref = _module("reference_sim", BENCH_DIR / "reference")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = Scenario.preset(name)
    lay = painting_layout(sc.model)
    P, y0 = np.asarray(sc.hybrid_parameters(), float), np.asarray(sc.initial_state(), float)
    P_ref = np.array([P[lay.parameter(n)] for n in ref.P_NAMES])
    y0_ref = np.array([y0[lay.state(n)] for n in ref.Y_NAMES])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = ref.simulate_reference(P_ref, y0_ref, t_max=sc.sim.t_max, link_model=sc.model)
    got = simulate(sc, check=False)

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
