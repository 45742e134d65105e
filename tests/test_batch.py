"""The sweep's fast path (vangogh_codegen/batch.py) gives run_one's outcome: status, message, outputs
(to 1e-12 relative) and warnings, for valid, invalid and warned overrides, and the keys it cannot
take (selectors, flags, sim keys, keys read by defaults) go through run_one."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from vangogh_codegen import Scenario
from vangogh_codegen.batch import _cached_base, run_outputs, run_outputs_many
from vangogh_codegen.runtime import batch_run
from vangogh_codegen.runtime.simulate import simulate_packed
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


# ----------------------------------------------------------------------------------------------
# The batch entry point (runtime/c/vg_batch.c): many runs in one call into C
# ----------------------------------------------------------------------------------------------

def _cases(seed: int, n: int) -> list:
    rng = random.Random(seed)
    cases = [{}, {"canvas.eta": -1.0}, {"brush.type": "soft"}, {"canvas.eta": 0.9}, {"sim.t_max": 1.0},
             {"canvas.etaa": 0.3}, {"robot.q1": -75.0}]
    for _ in range(n):
        cases.append({"canvas.eta": round(rng.uniform(0.05, 0.7), 3), "robot.tau2": round(rng.uniform(0.5, 5.5), 2)})
    return cases


@pytest.mark.parametrize("preset", ["s2", "s6-quality-control"])
def test_many_runs_give_each_runs_outcome_exactly(preset):
    base = Scenario.preset(preset)
    cases = _cases(7, 14)
    many = run_outputs_many(base, cases)
    assert len(many) == len(cases)
    for c, got in zip(cases, many):
        one = run_outputs(base, c)
        assert (got.status, got.message, got.warnings, got.outputs) == (one.status, one.message, one.warnings,
                                                                          one.outputs), c
    assert {"dry", "invalid"} <= {o.status for o in many}


def test_a_full_batch_buffer_splits_the_call_and_an_overflow_reruns_with_samples(monkeypatch):
    base = Scenario.preset("s6-quality-control")
    cases = _cases(11, 6)
    expected = [run_outputs(base, c) for c in cases]
    calls = []
    buf = batch_run.batch_buffers(base.model, base.kind, 64)
    fn = buf.fn

    def counting(*args):
        calls.append(args[1])
        return fn(*args)

    # room for one run's events at a time: every run is its own call into C
    monkeypatch.setattr(buf, "fn", counting)
    monkeypatch.setattr(buf, "cap_ev", batch_run.CAP_EVENTS + 3)
    got = run_outputs_many(base, cases)
    assert [(o.status, o.message, o.outputs) for o in got] == [(o.status, o.message, o.outputs) for o in expected]
    assert len(calls) > 2 and calls[0] > 1
    # an accumulator that holds 3 stretch edges overflows: the run is made again with its samples
    monkeypatch.setattr(buf, "cap_ev", batch_run.CAP_EVENTS + 16 * buf.n)
    monkeypatch.setattr(buf, "cap_edges", 3)
    reruns = []
    monkeypatch.setattr(batch_run, "simulate_packed", lambda *a, **k: reruns.append(k) or simulate_packed(*a, **k))
    got = run_outputs_many(base, cases)
    assert [(o.status, o.message, o.outputs) for o in got] == [(o.status, o.message, o.outputs) for o in expected]
    assert reruns and all(k["series"] for k in reruns)


def test_simulate_batch_bad_input(monkeypatch):
    base = Scenario.preset("s2")
    P = np.array([base.hybrid_parameters()])
    y0 = np.array([base.initial_state()])
    assert batch_run.simulate_batch(base, P[:0], y0[:0]) == []
    with pytest.raises(ValueError, match="are \\(n, n_p\\) and \\(n, ny\\) arrays"):
        batch_run.simulate_batch(base, P[0], y0)
    with pytest.raises(ValueError, match="parameters and .* states"):
        batch_run.simulate_batch(base, P[:, :-1], y0)
    buf = batch_run.batch_buffers(base.model, base.kind, 1)
    monkeypatch.setattr(buf, "ny", 0)  # vg_batch_run checks its sizes
    with pytest.raises(RuntimeError, match="refused its arguments \\(returned -1\\)"):
        buf.run(P, y0, batch_run.vg_options(t_max=1.0, rtol=1e-7, atol=1e-9, dt_out=1e-3))


def test_batched_task_functions():
    from vangogh_codegen.pool import Batched, run_items

    fn = Batched(lambda x: x + 1, lambda xs: [x + 1 for x in xs])
    assert list(run_items(fn, [(3, 1), (5, 2)])) == [(3, 2), (5, 3)]
    assert list(run_items(fn, [(0, 9)])) == [(0, 10)] and fn(1) == 2
    broken = Batched(lambda x: x, lambda xs: xs[:1])
    with pytest.raises(RuntimeError, match="gave 1 values for 2 items"):
        list(run_items(broken, [(0, 1), (1, 2)]))
    # automatic chunks: at least four per slot, at most MAX_AUTO_CHUNK items, MAX_AUTO_BATCH for a batch
    from vangogh_codegen.runs import MAX_AUTO_BATCH, MAX_AUTO_CHUNK, _auto_chunksize

    assert MAX_AUTO_BATCH > MAX_AUTO_CHUNK
    assert [_auto_chunksize(n, 2) for n in (1, 8, 100, 10_000)] == [1, 1, 13, MAX_AUTO_CHUNK]
    assert [_auto_chunksize(n, 2, fn) for n in (1, 8, 100, 10_000)] == [1, 1, 13, MAX_AUTO_BATCH]
    assert _auto_chunksize(10_000, 2, lambda x: x) == MAX_AUTO_CHUNK


def test_packed_vectors_once_per_scenario_and_read_only():
    from vangogh_codegen.runtime.simulate import packed_vectors

    base = Scenario.preset("s6-quality-control")
    P, y0 = packed_vectors(base)
    assert packed_vectors(Scenario.preset("s6-quality-control"))[0] is P  # an equal scenario: the same vectors
    assert P.tolist() == list(base.hybrid_parameters()) and y0.tolist() == list(base.initial_state())
    other = base.with_overrides({"canvas.eta": 0.3})
    assert packed_vectors(other)[0].tolist() == list(other.hybrid_parameters()) != P.tolist()
    with pytest.raises(ValueError, match="read-only"):
        P[0] = 1.0


def test_outputs_only_runs_reuse_their_buffers_without_sharing_results():
    from vangogh_codegen import simulate
    from vangogh_codegen.runtime import simulate as sim_mod

    a = Scenario.preset("s6-quality-control")
    b = a.with_overrides({"canvas.eta": 0.45, "robot.tau2": 2.0})
    first = simulate(a, series=False, check=False)
    events, outputs = [(e.phase, e.t) for e in first.events], first.outputs
    scratch = dict(sim_mod._strokes.scratch)
    second = simulate(b, series=False, check=False)
    assert sim_mod._strokes.scratch == scratch  # the same buffers, not new ones
    assert [(e.phase, e.t) for e in first.events] == events and first.outputs == outputs
    assert second.outputs != outputs
    for sc, res in ((a, first), (b, second)):  # each as a run with its samples gives it
        assert res.outputs == simulate(sc, check=False).outputs


def test_warnings_of_the_changed_keys_are_every_warning_they_add():
    # Scenario._warn with changed_keys (the fast path's shortcut) gives exactly the warnings, in order,
    # of the full check against the same baseline: keys of another arm kind, the reach, the quality loop
    import warnings

    from vangogh_codegen.scenario import ScenarioWarning
    from vangogh_codegen.scenario.keys import KEY_INDEX

    base = Scenario.preset("s6-quality-control")
    baseline = base.values()
    cases = [{"arm.L3": 0.3}, {"arm.L3": 0.3, "robot.tau3": 1.0, "canvas.eta": 0.2}, {"canvas.x": 5.0},
             {"arm.L1": 2.0, "canvas.x": 3.0}, {"control.deformation.enabled": False, "control.speed.enabled": False},
             {"control.angle.kp": 3.0, "arm.m3": 2.0}, {"canvas.eta": 0.3}]
    for case in cases:
        values = dict(baseline)
        values.update({k: KEY_INDEX[k].coerce(v, from_text=False) for k, v in case.items()})
        got = []
        for changed in (list(case), None):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                Scenario._warn(values, baseline, changed)
            got.append([str(w.message) for w in caught if issubclass(w.category, ScenarioWarning)])
        assert got[0] == got[1], case
        assert got[0] or case == {"canvas.eta": 0.3}, case
