"""The outputs computed in C during the run (runtime/c/vg_stroke.c) are results/outputs.py's, computed
from the kept samples, to 1e-12 relative (issue 17), on every preset and on seeded random scenarios;
``simulate(..., series=False)`` gives the same outputs, status, message and events without samples."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.results.outputs import compute_outputs_with_notes
from vangogh_codegen.scenario import ScenarioError
from vangogh_codegen.scenario.files import preset_names
from conftest import random_overrides

REL = 1e-12


def _same(a, b) -> bool:
    if a is None or b is None or isinstance(a, bool) or isinstance(b, bool):
        return a == b and type(a) is type(b)
    return math.isclose(a, b, rel_tol=REL, abs_tol=0.0)


def _check(scenario: Scenario) -> str:
    full = simulate(scenario, check=False)
    python, notes = compute_outputs_with_notes(full.series, full.events, full.V_max)  # from the samples
    lean = simulate(scenario, check=False, series=False)
    for got, got_notes in ((full.outputs, full.output_notes), (lean.outputs, lean.output_notes)):
        bad = {k: (python[k], got[k]) for k in python if not _same(python[k], got[k])}
        assert not bad, bad
        assert got_notes == notes
    assert len(lean.series) == 0 and lean.stats["samples"] == len(full.series)
    assert (lean.status, lean.message) == (full.status, full.message)
    assert [(e.phase, e.t) for e in lean.events] == [(e.phase, e.t) for e in full.events]
    # the run that keeps nothing computes only what its outputs read of each sample: the same run and
    # the same outputs as the full one, bit for bit
    assert {k: repr(v) for k, v in lean.outputs.items()} == {k: repr(v) for k, v in full.outputs.items()}
    counters = ("steps", "rejected", "flow_evals", "samples", "run_status")
    assert [lean.stats[k] for k in counters] == [full.stats[k] for k in counters]
    return full.status


@pytest.mark.parametrize("name", preset_names())
def test_c_outputs_equal_python_outputs_on_presets(name):
    # every preset paints to a dry brush, but s2 with k2 = 0.6, which loses contact (thesis 5.1.2) and
    # swings into the singular configuration
    assert _check(Scenario.preset(name)) == ("singular" if name == "s2-k2-0.6" else "dry")


def test_c_outputs_equal_python_outputs_on_random_scenarios():
    rng = random.Random(17)
    choices = {
        **random_overrides(rng),
        "sim.dt_out": lambda: rng.choice([1e-3, 2.5e-4, 7e-3]),
        "sim.t_max": lambda: rng.choice([20.0, 3.0, 0.5]),
    }
    presets = preset_names()
    statuses, done = set(), 0
    while done < 30:
        overrides = {k: f() for k, f in choices.items() if rng.random() < 0.4}
        try:
            scenario = Scenario.preset(rng.choice(presets)).with_overrides(overrides)
        except ScenarioError:
            continue
        statuses.add(_check(scenario))
        done += 1
    assert {"dry", "t_max"} <= statuses  # failed runs (what was simulated) are compared too


def test_outputs_only_does_not_keep_samples():
    lean = simulate(Scenario.preset("s6-quality-control"), series=False)
    assert lean.series.nbytes == 0 and lean.stats["samples"] > 5000
    assert lean.outputs["paint_quality_cv"] is not None and np.isfinite(lean.outputs["paint_quality_cv"])


def test_result_with_c_outputs_pickles():
    """Results travel between processes (reproduce, Dask): the C outputs' source goes with them."""
    import pickle

    r = simulate(Scenario.preset("s2"))
    back = pickle.loads(pickle.dumps(r))
    assert back.outputs == r.outputs and back.output_notes == r.output_notes


def test_quality_cv_is_numpys_mean_and_std_bit_for_bit():
    # results.outputs._cv computes the stretches' mean and standard deviation without ndarray.mean /
    # .std's Python layers: the same numbers to the last bit, short strokes and long ones (NumPy's
    # pairwise sum past 8 and 128 terms), non-monotonic volumes, NaN
    from vangogh_codegen.results.outputs import _cv

    rng = np.random.default_rng(17)
    for _ in range(3000):
        n = int(rng.integers(3, 600))
        edges = np.cumsum(rng.uniform(1e-3, 2e-2, n))
        V = np.sort(rng.uniform(0.0, 1e-5, n))[::-1] * rng.choice([1.0, 1e3, 1e-6])
        V += rng.normal(0.0, 1e-9, n) * rng.choice([0.0, 1.0])
        if rng.random() < 0.02:
            V[rng.integers(n)] = np.nan
        quality = -np.diff(V) / np.diff(edges)
        mean = float(quality.mean())
        got, note = _cv(edges, V)
        if mean > 0:
            assert repr(got) == repr(float(quality.std()) / mean) and note == ""
        else:
            assert got is None and "no paint deposited" in note
