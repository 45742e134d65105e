"""Memory follows the run, and every cause of a stop is reported as itself (issue 11).

The sample buffer of a run starts small and grows (vg_output.grow); at the cap on kept samples the run
stops with its own status or decimates. The integrator's step cap, a collapsed step, the event cap each
have their own C status and message.
"""

from __future__ import annotations

import ctypes
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.runtime import hybrid_ctypes as hc
from vangogh_codegen.runtime import simulate as S
from vangogh_codegen.runtime.build import RUNTIME_C_DIR, build_shared_library
from conftest import require

TOYS = Path(__file__).resolve().parent / "c_toys"


@pytest.fixture(scope="module")
def lib():
    require("cc")
    path = build_shared_library("vg_hybrid_toys", [RUNTIME_C_DIR / "vg_hybrid.c", *sorted(TOYS.glob("*.c"))])
    return ctypes.CDLL(str(path))


def _run(lib, name, y0, p, cap_samples=20000, max_samples=None, on_full="stop", rows=False, **options):
    fn = hc.bind(lib, f"toy_{name}_run")
    return hc.run(fn, 0.0, y0, 0, p, options, len(y0), 1, cap_samples, 1000, rows=rows,
                  max_samples=max_samples, on_full=on_full)


@pytest.mark.parametrize("rows", [False, True])
@pytest.mark.parametrize("name, y0, p", [("osc", [1.0, 0.0], [1.0]), ("ball", [1.0, 0.0], [9.81, 0.8])])
def test_growing_buffer_is_bit_for_bit(lib, rows, name, y0, p):
    kw = dict(t_max=3.0, dt_out=0.01, rtol=1e-10, atol=1e-12)
    big = _run(lib, name, y0, p, rows=rows, **kw)
    grown = _run(lib, name, y0, p, cap_samples=3, max_samples=10**6, rows=rows, **kw)
    assert big.status == grown.status and big.status in (hc.OK_TMAX, hc.OK_TERMINAL)
    assert big.n_samples == grown.n_samples > 300
    for a in ("t", "y", "obs", "mode", "y_end"):
        assert np.array_equal(getattr(big, a), getattr(grown, a)), a
    assert grown.n_steps == big.n_steps and grown.n_decimations == 0


def test_sample_cap_stops_with_its_status(lib):
    kw = dict(t_max=10.0, dt_out=0.01, rtol=1e-10, atol=1e-12)
    full = _run(lib, "osc", [1.0, 0.0], [1.0], **kw)
    capped = _run(lib, "osc", [1.0, 0.0], [1.0], cap_samples=4, max_samples=50, **kw)
    assert capped.status == hc.ERR_SAMPLE_CAP and capped.n_samples == 50
    assert np.array_equal(capped.t, full.t[:50]) and np.array_equal(capped.y, full.y[:50])
    assert capped.t_end < 0.51


@pytest.mark.parametrize("rows", [False, True])
def test_decimation_keeps_every_other_grid_sample(lib, rows):
    kw = dict(t_max=10.0, dt_out=0.01, rtol=1e-10, atol=1e-12)
    full = _run(lib, "osc", [1.0, 0.0], [1.0], rows=rows, **kw)
    dec = _run(lib, "osc", [1.0, 0.0], [1.0], cap_samples=8, max_samples=100, on_full="decimate", rows=rows, **kw)
    assert dec.status == hc.OK_TMAX and dec.n_samples <= 100
    assert dec.n_decimations == 4 and dec.dt_out_end == pytest.approx(0.16)
    assert dec.t[-1] == 10.0 and np.all(np.diff(dec.t) > 0)
    # every kept sample is the full run's sample at that time, bit for bit
    index = {t: k for k, t in enumerate(full.t.tolist())}
    ks = [index[t] for t in dec.t.tolist()]
    assert np.array_equal(dec.y, full.y[ks]) and np.array_equal(dec.obs, full.obs[ks])
    # the last stretch is on the final grid
    steps = np.diff(dec.t[:-1])
    assert np.allclose(steps[-10:], 0.16, rtol=0, atol=1e-12)


def test_decimation_keeps_event_samples(lib):
    kw = dict(t_max=3.0, dt_out=0.001, rtol=1e-10, atol=1e-12)
    full = _run(lib, "ball", [1.0, 0.0], [9.81, 0.8], **kw)
    dec = _run(lib, "ball", [1.0, 0.0], [9.81, 0.8], cap_samples=8, max_samples=200, on_full="decimate", **kw)
    assert dec.status == full.status and dec.n_events == full.n_events > 3
    assert np.array_equal(dec.ev_t, full.ev_t)
    for te in full.ev_t.tolist():  # pre- and post-event samples stay
        assert np.count_nonzero(dec.t == te) == np.count_nonzero(full.t == te) == 2


def test_long_t_max_allocates_what_the_run_needs():
    """sim.t_max = 1e5 used to allocate 33.5 GiB up front; the stroke dries at 5 s."""
    sc = Scenario.preset("s2")
    ref = simulate(sc)
    tracemalloc.start()
    long = simulate(sc.with_overrides({"sim.t_max": 1e5}))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert long.status == "dry" and peak < 64 * 2**20
    assert np.array_equal(long.series, ref.series)


def test_sample_cap_message_and_decimation_warning():
    sc = Scenario.preset("s2").with_overrides({"sim.t_max": 1e5, "sim.dt_out": 1e-5, "sim.max_samples_mb": 1})
    r = simulate(sc, check=False)
    assert r.status == "error" and r.stats["run_status"] == "sample_cap"
    assert "sim.max_samples_mb = 1 MB" in r.message and "decimate" in r.message
    assert r.series.nbytes <= 2**20
    with pytest.warns(RuntimeWarning, match="decimated"):
        d = simulate(sc.with_overrides({"sim.on_sample_cap": "decimate"}))
    assert d.status == "dry" and d.series.nbytes <= 2**20 and d.stats["dt_out_end"] > 1e-5
    assert d.outputs["stroke_length_cm"] == pytest.approx(simulate(Scenario.preset("s2")).outputs["stroke_length_cm"],
                                                         rel=1e-9)


def test_step_cap_is_not_a_collapsed_step(monkeypatch):
    monkeypatch.setattr(S, "MAX_STEPS", 20_000)
    r = simulate(Scenario.preset("s2").with_overrides({"sim.h_max": 1e-6}), check=False)
    assert r.status == "error" and r.stats["run_status"] == "max_steps"
    assert "cap of 20000 steps (0 rejected" in r.message and "sim.h_max" in r.message
    assert "collapsed" not in r.message


def test_every_run_failure_has_its_own_message():
    failures = set(S.RUN_FAILURES)
    assert failures == {v for k, v in vars(hc).items() if k.startswith("ERR_") and isinstance(v, int)}
    assert len(set(hc.STATUS_NAMES[c] for c in failures)) == len(failures)
