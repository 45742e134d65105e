"""Sampled inputs (vg_output.hook of runtime/c/vg_hybrid.h, the table hook of runtime/c/vg_inputs.c,
``runtime/inputs.py``) against closed forms: x' = p[0] with p written by the hook is a sum of ramps the
test computes itself, and the painting model driven by a table of its own constant torques is the plain run.
"""

from __future__ import annotations

import ctypes
from types import SimpleNamespace

import numpy as np
import pytest

from vangogh_codegen.runtime import hybrid_ctypes as hc
from vangogh_codegen.runtime.build import RUNTIME_C_DIR, build_shared_library
from conftest import require
from test_hybrid_core import TOYS

OPTS = dict(t_max=1.0, dt_out=0.01, rtol=1e-10, atol=1e-12)


@pytest.fixture(scope="module")
def lib():
    require("cc")
    path = build_shared_library("vg_inputs_toys", [RUNTIME_C_DIR / "vg_hybrid.c", RUNTIME_C_DIR / "vg_inputs.c",
                                                   TOYS / "toy_inputs.c"])
    return ctypes.CDLL(str(path))


def _run(lib, name, p, hook, **options):
    fn = hc.bind(lib, f"toy_{name}_run")
    return hc.run(fn, 0.0, [0.0], 0, p, {**OPTS, **options}, 1, 1, 20000, 100, hook=hook)


def _py_hook(P, law, period):
    """A Python hook writing law(t, x) into P (a NumPy array the run reads), and its call times."""
    calls = []

    def fn(_user, t, y, _mode):
        calls.append(t)
        return law(t, y[0], P)

    cb = hc.HOOK_FN(fn)
    return SimpleNamespace(fn=cb, user=None, period=period), calls


def test_zero_order_hold_is_exact(lib):
    """p[0] = k on [kT, (k+1)T): x(t) is the sum of the held values times T, to rounding."""
    T = 0.01
    P = np.zeros(2)
    hook, calls = _py_hook(P, lambda t, x, P: P.__setitem__(0, round(t / T)) or 0, T)
    raw = _run(lib, "ramp", P, hook)
    assert raw.status == hc.OK_TMAX
    n = len(calls)
    assert n == raw.n_hook_calls == 100  # t0 and every T before t_max (not at t_max itself)
    np.testing.assert_allclose(calls, np.arange(n) * T, rtol=0, atol=1e-15)
    assert raw.y_end[0] == pytest.approx(T * sum(range(n)), rel=1e-12)
    # between the calls the parameter is held: every sample's p[0] is its interval's k
    k = np.floor(raw.t[:-1] / T + 1e-9)
    np.testing.assert_allclose(raw.obs[:-1, 0], k, atol=0)


def test_a_guard_moved_by_the_hook_fires_at_the_hook_time(lib):
    T = 0.125
    P = np.array([1.0, 0.0])
    hook, _ = _py_hook(P, lambda t, x, P: P.__setitem__(1, 2.0 if t >= 0.5 else 0.0) or 0, T)
    raw = _run(lib, "ramp_guard", P, hook)
    assert raw.status == hc.OK_TERMINAL and raw.final_mode == hc.TERMINAL_DRY
    assert raw.t_end == 0.5 and raw.y_end[0] == pytest.approx(0.5, rel=1e-13)
    assert raw.events.ev_t.tolist() == [0.5]


def test_a_hook_that_stops_ends_the_run_there(lib):
    P = np.array([1.0, 0.0])
    hook, calls = _py_hook(P, lambda t, x, P: int(t >= 0.3 - 1e-12), 0.1)
    raw = _run(lib, "ramp", P, hook)
    assert raw.status == hc.ERR_HOOK and raw.t_end == pytest.approx(0.3, abs=1e-15)
    assert raw.y_end[0] == pytest.approx(0.3, rel=1e-12) and len(calls) == 4


@pytest.mark.parametrize("period", [0.0, -1.0, float("nan"), float("inf")])
def test_a_bad_period_is_an_argument_error(lib, period):
    P = np.zeros(2)
    hook, calls = _py_hook(P, lambda t, x, P: 0, period)
    assert _run(lib, "ramp", P, hook).status == hc.ERR_ARGS and not calls


def _table_hook(lib, P, u, dt, period, y_index=(), x_ref=None, K=None):
    dp, ip = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
    u = np.ascontiguousarray(u, dtype=float)
    pi = np.array([0], dtype=np.intc)
    yi = np.array(list(y_index) or [0], dtype=np.intc)
    keep = [u, pi, yi]
    tb = hc.VgInputTable(p=P.ctypes.data_as(dp), n_u=1, p_index=pi.ctypes.data_as(ip), n_knots=len(u), t0=0.0,
                         dt=dt, u=u.ctypes.data_as(dp), n_x=len(y_index), y_index=yi.ctypes.data_as(ip),
                         x_ref=dp(), K=dp())
    if K is not None:
        x_ref, K = np.ascontiguousarray(x_ref, dtype=float), np.ascontiguousarray(K, dtype=float)
        keep += [x_ref, K]
        tb.x_ref, tb.K = x_ref.ctypes.data_as(dp), K.ctypes.data_as(dp)
    keep.append(tb)
    fn = ctypes.cast(lib.vg_input_table_hook, ctypes.c_void_p).value
    return SimpleNamespace(fn=fn, user=ctypes.addressof(tb), period=period, keep=keep)


def test_table_hook_interpolates_and_holds(lib):
    """Knots every 0.2 s, hook every 0.01 s: p[0] at each call is the knots' linear interpolation, held
    after the last knot."""
    hc.check_structures(hc.library_abi(lib, "vg_inputs_abi"), (hc.VgInputTable,))
    knots = np.array([[0.0], [2.0], [-1.0], [3.0]])
    P, T = np.zeros(2), 0.01
    raw = _run(lib, "ramp", P, _table_hook(lib, P, knots, 0.2, T))
    tk = np.arange(100) * T
    u = np.interp(tk, np.arange(4) * 0.2, knots[:, 0])
    assert raw.y_end[0] == pytest.approx(T * u.sum(), rel=1e-12)
    assert P[0] == 3.0  # the last call (t = 0.99 s) is past the last knot: held


def test_table_hook_feedback_is_the_discrete_closed_loop(lib):
    """u = u_ff + K (x_ref - x), held for T: x_{k+1} = x_k + T u_k, computed here step by step."""
    n_k, dt, T = 6, 0.2, 0.01
    u_ff = np.linspace(0.5, -0.5, n_k)[:, None]
    x_ref = np.linspace(0.0, 0.3, n_k)[:, None]
    K = np.array([2.0, 3.0, 4.0, 5.0, 6.0, 7.0])[:, None, None]
    P = np.zeros(2)
    raw = _run(lib, "ramp", P, _table_hook(lib, P, u_ff, dt, T, (0,), x_ref, K))
    x = 0.0
    for k in range(100):
        t = k * T
        j = min(int(np.floor(t / dt + 1e-12)), n_k - 1)
        ref = np.interp(t, np.arange(n_k) * dt, x_ref[:, 0])
        ff = np.interp(t, np.arange(n_k) * dt, u_ff[:, 0])
        x += T * (ff + K[j, 0, 0] * (ref - x))
    assert raw.y_end[0] == pytest.approx(x, rel=1e-10)


# ---------------------------------------------------------------------------------------------- the painting model


@pytest.fixture(scope="module")
def s2():
    require("cc")
    from vangogh_codegen import Scenario

    return Scenario.preset("s2")


def test_painting_run_driven_by_its_own_torques_is_the_plain_run(s2):
    """A table holding tau1/tau2 at the scenario's values (applied every 1 ms) changes nothing but the
    step sequence: the outputs agree to the integration tolerance, the events to 1e-6 s."""
    from vangogh_codegen import simulate
    from vangogh_codegen.runtime.inputs import InputTable

    plain = simulate(s2)
    tau = [plain.params["tau1"], plain.params["tau2"]]
    driven = simulate(s2, inputs=InputTable(("tau1", "tau2"), [tau], dt=1.0))
    assert driven.status == plain.status == "dry"
    assert driven.stats["hook_calls"] >= int(plain.series["t"][-1] / 1e-3)
    assert driven.stats["steps"] > plain.stats["steps"]  # the steps end at every hook time
    for key in ("total_time_s", "stroke_length_cm", "paint_area_cm2", "t_contact_s", "t_dry_s"):
        assert driven.outputs[key] == pytest.approx(plain.outputs[key], rel=1e-5), key
    for a, b in zip(plain.events, driven.events, strict=True):
        assert a.phase == b.phase and a.t == pytest.approx(b.t, abs=1e-6)
    assert driven.params == plain.params  # the scenario's, not the last inputs


def test_painting_torque_step_changes_the_stroke_from_the_step_on(s2):
    """tau2 stepped at 0.3 s: identical samples before, different after; the total torque observable follows."""
    from vangogh_codegen import simulate
    from vangogh_codegen.runtime.inputs import InputTable

    plain = simulate(s2)
    t1, t2 = plain.params["tau1"], plain.params["tau2"]
    u = [[t1, t2]] * 3 + [[t1, t2 + 0.2]] * 2  # knots every 0.1 s: ramps from 0.2 to 0.3 s, then held
    driven = simulate(s2, inputs=InputTable(("tau1", "tau2"), u, dt=0.1), check=False)
    s, d = plain.series, driven.series
    before = d["t"] < 0.2
    np.testing.assert_allclose(d["tau2"][before], t2, rtol=0, atol=1e-15)
    late = d["t"] > 0.3
    assert np.all(np.abs(d["tau2"][late & (d["phase"] == 0)] - (t2 + 0.2)) < 1e-12)
    assert not np.allclose(np.interp(0.6, d["t"], d["q1"]), np.interp(0.6, s["t"], s["q1"]), atol=1e-6)


@pytest.mark.parametrize("kwargs, match", [
    (dict(inputs=("tau9",), u=[[1.0]], dt=1.0), "'tau9' is not a parameter"),
    (dict(inputs=("tau1", "tau2"), u=[[1.0]], dt=1.0), r"u must have shape \(1, 2\)"),
    (dict(inputs=("tau1",), u=[[np.nan]], dt=1.0), "u has non-finite"),
    (dict(inputs=("tau1",), u=[["a"]], dt=1.0), "u must be real numbers"),
    (dict(inputs=("tau1",), u=[[1.0]], dt=0.0), "dt must be > 0"),
    (dict(inputs=("tau1",), u=[[1.0]], dt=1.0, period=0.0), "period must be"),
    (dict(inputs=("tau1",), u=[[1.0]], dt=1.0, states=("q7",), x_ref=[[0.0]], K=[[[1.0]]]), "'q7' is not a state"),
    (dict(inputs=("tau1",), u=[[1.0]], dt=1.0, states=("q1",), x_ref=[[0.0]], K=[[1.0]]), r"K must have shape"),
    (dict(inputs=("tau1",), u=[[1.0]], dt=1.0, K=[[[1.0]]]), "need the states"),
])
def test_bad_tables_are_named(s2, kwargs, match):
    from vangogh_codegen import simulate
    from vangogh_codegen.runtime.inputs import InputTable

    with pytest.raises(ValueError, match=match):
        simulate(s2, inputs=InputTable(**kwargs))
