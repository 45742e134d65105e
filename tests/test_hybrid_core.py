"""The generic hybrid integrator (vangogh_codegen/runtime/c/vg_hybrid.c) against closed-form solutions.

vg_hybrid.c and the toy systems of tests/c_toys/ are compiled into one shared library (cached like the
generated C) and driven through the ctypes mirror vangogh_codegen.runtime.hybrid_ctypes.
"""

from __future__ import annotations

import ctypes
import math
from pathlib import Path

import numpy as np
import pytest

from vangogh_codegen.runtime import hybrid_ctypes as hc
from vangogh_codegen.runtime.build import RUNTIME_C_DIR, build_shared_library
from conftest import require

REPO = Path(__file__).resolve().parents[1]
TOYS = REPO / "tests" / "c_toys"


@pytest.fixture(scope="session")
def lib():
    """vg_hybrid.c and the toys, built like the generated C (the project's flags, the kernel cache);
    a compile error fails the tests."""
    require("cc")
    path = build_shared_library("vg_hybrid_toys", [RUNTIME_C_DIR / "vg_hybrid.c", *sorted(TOYS.glob("*.c"))])
    return ctypes.CDLL(str(path))


def _run(lib, name, y0, p, mode0=0, t0=0.0, n_obs=1, cap_samples=20000, cap_events=1000, **options):
    fn = hc.bind(lib, f"toy_{name}_run")
    return hc.run(fn, t0, y0, mode0, p, options, len(y0), n_obs, cap_samples, cap_events)


def _bisect(f, a, b, tol=1e-15):
    fa = f(a)
    assert fa * f(b) < 0
    while b - a > tol:
        m = 0.5 * (a + b)
        if (f(m) < 0) == (fa < 0):
            a, fa = m, f(m)
        else:
            b = m
    return 0.5 * (a + b)


def _on_grid(t, t0, dt):
    k = np.round((t - t0) / dt)
    return np.abs(t - (t0 + k * dt)) <= 1e-12 * np.maximum(1.0, np.abs(t))


# ---------------------------------------------------------------------------------------------- ABI


def test_struct_layout_matches_header(lib):
    """The ctypes structs and constants agree with what the library reports (vg_abi) and the header."""
    abi = hc.library_abi(lib)
    hc.check_abi(lib)
    assert abi["vg_output.y_end"][1] == hc.MAX_NY * ctypes.sizeof(ctypes.c_double)
    assert {name: abi[name][0] for name in hc.ABI_CONSTANTS} == {name: hc.header_constants()[name]
                                                                   for name in hc.ABI_CONSTANTS}
    statuses = {v for k, v in hc.header_constants().items() if k.startswith(("VG_OK_", "VG_ERR_"))}
    assert set(hc.STATUS_NAMES) == statuses


def test_a_wrong_structure_is_refused_naming_the_field(lib):
    """A ctypes mirror that differs from the C struct (here n_steps as an int, not a long) is a BuildError
    that names the field, not a run that writes past it."""
    from vangogh_codegen.runtime.errors import BuildError

    fields = [(n, ctypes.c_int if n == "n_steps" else t) for n, t in hc.VgOutput._fields_]
    wrong = type("WrongOutput", (ctypes.Structure,), {"_c_name_": "vg_output", "_fields_": fields})
    with pytest.raises(BuildError, match=r"ABI mismatch in vg_output\.n_steps: .* size 4, .* size 8"):
        hc.check_structures(hc.library_abi(lib), (hc.VgOptions, wrong))
    short = type("ShortOptions", (ctypes.Structure,),
                 {"_c_name_": "vg_options", "_fields_": hc.VgOptions._fields_[:-1]})
    with pytest.raises(BuildError, match=r"vg_options\.max_zero_time_events: .*no such field"):
        hc.check_structures(hc.library_abi(lib), (short,))
    with pytest.raises(BuildError, match=r"ABI mismatch in VG_MAX_NY: .* 32, .* 64"):
        hc.check_constants(hc.library_abi(lib), {**hc.header_constants(), "VG_MAX_NY": 32})


# ------------------------------------------------------------------------------------------ accuracy


def test_harmonic_oscillator_matches_exact_solution(lib):
    w = 2.0 * math.pi
    r = _run(lib, "osc", [1.0, 0.0], [w], t_max=10.0, dt_out=0.01, rtol=1e-12, atol=1e-12)
    assert r.status == hc.OK_TMAX and r.final_mode == 0
    assert r.n_samples == 1001 and r.t[-1] == 10.0 and r.t_end == 10.0
    np.testing.assert_allclose(r.t, np.arange(1001) * 0.01, rtol=0, atol=1e-12)
    # dense-output samples and the end state
    assert np.max(np.abs(r.y[:, 0] - np.cos(w * r.t))) < 1e-9
    assert np.max(np.abs(r.y[:, 1] + w * np.sin(w * r.t))) < 1e-8
    assert np.max(np.abs(r.obs[:, 0] - 0.5 * w**2)) < 1e-8
    assert abs(r.y_end[0] - 1.0) < 1e-10
    assert r.n_events == 0 and r.n_steps > 0
    assert r.n_flow_evals >= 6 * (r.n_steps + r.n_rejected)


def test_loose_tolerance_error_scales(lib):
    w = 1.0
    errs = []
    for tol in (1e-6, 1e-9):
        r = _run(lib, "osc", [1.0, 0.0], [w], t_max=20.0, dt_out=0.1, rtol=tol, atol=tol)
        errs.append(np.max(np.abs(r.y[:, 0] - np.cos(r.t))))
    assert errs[0] < 1e-4 and errs[1] < 1e-7 and errs[1] < errs[0] / 100


def test_h_max_and_max_steps(lib):
    r = _run(lib, "osc", [1.0, 0.0], [1.0], t_max=1.0, dt_out=0.5, h_max=0.01)
    assert r.status == hc.OK_TMAX and r.n_steps >= 100
    r = _run(lib, "osc", [1.0, 0.0], [1.0], t_max=100.0, dt_out=0.5, max_steps=10, rtol=1e-12, atol=1e-12)
    assert r.status == hc.ERR_MAX_STEPS and r.n_steps + r.n_rejected == 10
    assert r.t_end < 100.0 and r.t[-1] == r.t_end  # the last state is written as the last sample
    assert abs(r.y_end[0] - math.cos(r.t_end)) < 1e-10


# ---------------------------------------------------------------------------------- bouncing ball


def _ball_event_times(h0, g, e, n):
    t1 = math.sqrt(2.0 * h0 / g)
    v1 = g * t1
    ts = [t1]
    for k in range(1, n):
        ts.append(ts[-1] + 2.0 * e**k * v1 / g)
    return np.array(ts), v1


@pytest.mark.parametrize("toy", ["ball", "ball_fused"])
def test_bouncing_ball_event_times_closed_form(lib, toy):
    g, e, h0 = 9.81, 0.8, 1.0
    r = _run(lib, toy, [h0, 0.0], [g, e], t_max=3.0, dt_out=0.05, rtol=1e-10, atol=1e-12, event_tol=1e-12)
    ts, v1 = _ball_event_times(h0, g, e, 20)
    n = int(np.sum(ts < 3.0))
    assert r.status == hc.OK_TMAX and n == 6 and r.n_events == n
    assert np.max(np.abs(r.ev_t - ts[:n])) < 1e-10
    assert list(r.ev_from) == [0] * n and list(r.ev_to) == [0] * n and list(r.ev_guard) == [0] * n
    # pre- and post-event samples at every event: v jumps from -v_k to +e v_k
    for k, te in enumerate(r.ev_t):
        idx = np.flatnonzero(r.t == te)
        assert len(idx) == 2
        pre, post = r.y[idx[0]], r.y[idx[1]]
        vk = v1 * e**k
        assert abs(pre[1] + vk) < 1e-8 and abs(post[1] - e * vk) < 1e-8
        assert pre[0] <= 0.0 and abs(pre[0]) < 1e-10  # the guard -x is >= 0 at the located time
    # samples: the dt_out grid plus the event samples plus the final one, in order
    assert np.all(np.diff(r.t) >= 0)
    grid = _on_grid(r.t, 0.0, 0.05)
    is_event = np.isin(r.t, r.ev_t)
    assert np.all(grid | is_event | (r.t == r.t_end))
    assert np.sum(grid & ~is_event) == 61  # 0, 0.05, ..., 2.95 and the final sample at t_max = 3.0
    assert r.t[-1] == 3.0
    # energy between bounces is conserved (obs = v^2/2 + g x)
    mid = ~is_event
    seg = np.searchsorted(r.ev_t, r.t[mid], side="right")
    expected = 0.5 * (v1 * e**seg) ** 2  # after bounce k the floor speed is e^k v1 (v1^2 / 2 = g h0)
    assert np.max(np.abs(r.obs[mid, 0] - expected)) < 1e-8


def test_bouncing_ball_accumulation_ends_as_zeno(lib):
    # bounce times accumulate at 9 t1 (e = 0.8): the run must stop with ZENO there, not sink through
    g, e = 9.81, 0.8
    r = _run(lib, "ball", [1.0, 0.0], [g, e], t_max=6.0, dt_out=0.05, rtol=1e-10, atol=1e-12, max_zero_time_events=20)
    t_inf = math.sqrt(2.0 / g) * (1.0 + 2.0 * e / (1.0 - e))
    assert r.status == hc.ERR_ZENO
    assert abs(r.t_end - t_inf) < 1e-5 and r.n_events > 100
    assert np.min(r.y[:, 0]) > -1e-9 and r.y_end[0] > -1e-9


def test_event_capacity_keeps_what_fits(lib):
    g, e = 9.81, 0.8
    r = _run(lib, "ball", [1.0, 0.0], [g, e], t_max=3.0, dt_out=0.05, cap_events=2, rtol=1e-10, atol=1e-12)
    ts, _ = _ball_event_times(1.0, g, e, 3)
    assert r.status == hc.ERR_EVENT_CAP and r.n_events == 2
    assert np.max(np.abs(r.ev_t - ts[:2])) < 1e-10
    assert r.t[-1] == pytest.approx(ts[2], abs=1e-10)  # the pre-event sample of the third bounce


# ------------------------------------------------------------------------------ wall contact


def _contact_solution(p, u0, du0):
    """x(tau) in contact (x'' = (F - k x - c x')/m) from x(0) = u0 + F/k, x'(0) = du0 (u = x - F/k)."""
    m, k, c, F = p
    s = c / (2 * m)
    wd = math.sqrt(k / m - s * s)
    B = (du0 + s * u0) / wd

    def x(tau):
        return F / k + np.exp(-s * tau) * (u0 * np.cos(wd * tau) + B * np.sin(wd * tau))

    def v(tau):
        cs, sn = np.cos(wd * tau), np.sin(wd * tau)
        return np.exp(-s * tau) * (-s * (u0 * cs + B * sn) + wd * (B * cs - u0 * sn))

    return x, v


def test_one_sided_spring_damper_against_wall(lib):
    m, k, c, F, D = 1.0, 100.0, 2.0, 1.0, 0.1
    p = [m, k, c, F]
    r = _run(lib, "wall", [-D, 0.0], p, t_max=20.0, dt_out=0.01, rtol=1e-11, atol=1e-13)
    assert r.status == hc.OK_TMAX
    # first contact: free fall under F
    t_c = math.sqrt(2 * D * m / F)
    v_c = F / m * t_c
    assert abs(r.ev_t[0] - t_c) < 1e-10 and (r.ev_from[0], r.ev_to[0]) == (0, 1)
    # contact phase in closed form, then the first separation (x back to 0)
    x, v = _contact_solution(p, -F / k, v_c)
    tau_s = _bisect(x, 0.2, 0.5)
    assert abs(r.ev_t[1] - (t_c + tau_s)) < 1e-9 and (r.ev_from[1], r.ev_to[1]) == (1, 0)
    in_contact = (r.mode == 1) & (r.t > r.ev_t[0]) & (r.t < r.ev_t[1])
    assert in_contact.sum() > 10
    tt = r.t[in_contact] - t_c
    assert np.max(np.abs(r.y[in_contact, 0] - x(tt))) < 1e-9
    assert np.max(np.abs(r.obs[in_contact, 0] - (k * x(tt) + c * v(tt)))) < 1e-7
    # flight after separation: back on the wall after 2 m |v_s| / F
    v_s = float(v(tau_s))
    assert v_s < 0
    assert abs(r.ev_t[2] - (r.ev_t[1] + 2 * m * (-v_s) / F)) < 1e-8
    # it settles in contact at the static deformation F/k
    assert r.final_mode == 1 and abs(r.y_end[0] - F / k) < 1e-9 and abs(r.y_end[1]) < 1e-7
    assert np.all(np.diff(r.ev_t) > 0) and r.n_events % 2 == 1


# ---------------------------------------------------------------------------- viscous sliding


def test_viscous_sliding_terminal_guard(lib):
    m, c, v0, v_stop = 2.0, 0.5, 3.0, 0.1
    r = _run(lib, "slide", [0.0, v0], [m, c, v_stop], t_max=100.0, dt_out=0.5, rtol=1e-11, atol=1e-13)
    t_stop = m / c * math.log(v0 / v_stop)
    assert r.status == hc.OK_TERMINAL and r.final_mode == hc.TERMINAL_DRY
    assert r.n_events == 1 and r.ev_to[0] == hc.TERMINAL_DRY and r.ev_from[0] == 0
    assert abs(r.ev_t[0] - t_stop) < 1e-9 and r.t_end == r.ev_t[0]
    assert abs(r.y_end[0] - m / c * (v0 - v_stop)) < 1e-9 and abs(r.y_end[1] - v_stop) < 1e-10
    assert r.y_end[1] <= v_stop  # the guard is >= 0 at the located state
    # the last sample is the pre-event state; nothing after it
    assert r.t[-1] == r.ev_t[0] and r.mode[-1] == 0
    np.testing.assert_allclose(r.y[:, 1], v0 * np.exp(-c * r.t / m), rtol=1e-9)
    assert np.sum(_on_grid(r.t, 0.0, 0.5)) == int(t_stop / 0.5) + 1


# ------------------------------------------------------------------------------ guard logic


# (centre, half width): windows inside the step [1, 2] that only interior checks see, at the
# dense-only screening point 11/20 and at the stage abscissae 1/5, 3/10, 4/5, 8/9
WINDOWS = [(1.5, 0.15), (1.55, 0.03), (1.2, 0.02), (1.3, 0.02), (1.8, 0.02), (1.89, 0.02)]


@pytest.mark.parametrize("toy", ["window", "window_fused"])
@pytest.mark.parametrize("centre, half", WINDOWS)
def test_guard_crossing_and_recrossing_inside_one_step(lib, toy, centre, half):
    # guard positive only on tau in [centre - half, centre + half]; the flow is exact, so steps are
    # h_max = 1 long: [0, 1] and [1, 2], both ends of the second step see the guard negative
    r = _run(lib, toy, [0.0], [centre, half], t_max=5.0, dt_out=10.0, h_init=1.0, h_max=1.0)
    assert r.status == hc.OK_TERMINAL and r.final_mode == hc.TERMINAL_USER
    assert r.n_steps == 2 and r.n_rejected == 0
    assert abs(r.ev_t[0] - (centre - half)) < 1e-12 and abs(r.y_end[0] - (centre - half)) < 1e-12
    assert r.y_end[0] >= centre - half - 1e-15


def test_fused_flow_guards_same_run_as_separate_kernels(lib):
    # the screened path may skip guard evaluations, never change a step, an event or a sample
    kw = dict(t_max=3.0, dt_out=0.05, rtol=1e-10, atol=1e-12, event_tol=1e-12)
    a, b = _run(lib, "ball", [1.0, 0.0], [9.81, 0.8], **kw), _run(lib, "ball_fused", [1.0, 0.0], [9.81, 0.8], **kw)
    assert (a.n_steps, a.n_rejected, a.n_flow_evals) == (b.n_steps, b.n_rejected, b.n_flow_evals)
    np.testing.assert_array_equal(a.ev_t, b.ev_t)
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.obs, b.obs)  # ball_fused observes in batches


def _discard_run(lib, name, y0, p, states, use_states=True, **options):
    """A run keeping no sample, its samples recorded by an on_sample callback (t, mode, replace and the
    entries ``states``); with ``use_states`` the run is given ``states`` as its sample_states."""
    fn = hc.bind(lib, f"toy_{name}_run")
    seen = []

    def on_sample(_user, t, y, mode, replace):
        seen.append((t, mode, replace, *(y[i] for i in states)))

    buf = hc.allocate_output(len(y0), 1, 1, 1000, discard=True)
    cb = hc.SAMPLE_FN(on_sample)
    sel = (ctypes.c_int * len(states))(*states)

    def call(*args):  # (run() clears on_sample and sample_states: set them here, just before the run)
        buf.out.on_sample = cb
        buf.out.n_sample_states, buf.out.sample_states = (len(states), sel) if use_states else (0, None)
        return fn(*args)

    call.argtypes = fn.argtypes
    r = hc.run(call, 0.0, y0, 0, p, options, len(y0), 1, 1, 1000, buffers=buf)
    return r, seen


@pytest.mark.parametrize("toy, y0, p, t_max", [("ball", [1.0, 0.0], [9.81, 0.8], 3.0),
                                               ("ball_fused", [1.0, 0.0], [9.81, 0.8], 3.0),
                                               ("circle", [math.cos(-0.5), math.sin(-0.5)], [2.0, 0.3], 10.0)])
@pytest.mark.parametrize("states", [[0], [1], [1, 0]])
def test_sample_states_compute_only_what_on_sample_reads(lib, toy, y0, p, t_max, states):
    # a discard run told which state entries its on_sample reads takes the same steps, events and end,
    # and those entries of every sample bit for bit (the dense output's other entries made only when
    # an event, a guard check or a projected sample needs them); the circle projects every step
    kw = dict(t_max=t_max, dt_out=0.01, rtol=1e-10, atol=1e-12, event_tol=1e-12)
    full, seen_full = _discard_run(lib, toy, y0, p, states, use_states=False, **kw)
    lean, seen_lean = _discard_run(lib, toy, y0, p, states, **kw)
    assert full.status == lean.status == hc.OK_TMAX and full.n_events >= 3
    assert len(seen_full) == full.n_samples > 300
    assert seen_lean == seen_full
    assert (lean.n_steps, lean.n_rejected, lean.n_flow_evals) == (full.n_steps, full.n_rejected, full.n_flow_evals)
    np.testing.assert_array_equal(lean.ev_t, full.ev_t)
    np.testing.assert_array_equal(lean.y_end, full.y_end)
    # and a full run keeping its samples has the same ones
    kept = _run(lib, toy, y0, p, **kw)
    assert [(t, m, *(y[i] for i in states)) for t, m, y in zip(kept.t, kept.mode, kept.y)] == \
        [(t, m, *v) for t, m, _r, *v in seen_full if not _r]


@pytest.mark.parametrize("states", [[2], [-1], [0, 1, 0]])
def test_bad_sample_states(lib, states):
    # an entry outside [0, ny), or more entries than ny: refused (VG_ERR_ARGS), nothing run
    r, seen = _discard_run(lib, "osc", [1.0, 0.0], [1.0], states, t_max=1.0, dt_out=0.1)
    assert r.status == hc.ERR_ARGS and r.n_samples == 0 and seen == []


def test_zero_time_transition_chain(lib):
    r = _run(lib, "chain", [0.0, 0.0], [], t_max=1.0, dt_out=0.25)
    assert r.status == hc.OK_TMAX and r.final_mode == 3
    assert list(r.ev_t) == [0.0, 0.0, 0.0]
    assert list(zip(r.ev_from, r.ev_to)) == [(0, 1), (1, 2), (2, 3)]
    assert r.y_end[1] == 3.0  # every reset applied
    # t0 (mode 0) doubles as the first pre-event sample; each post-event sample is the next pre-event one
    assert list(r.t) == [0.0, 0.0, 0.0, 0.0, 0.25, 0.5, 0.75, 1.0]
    assert list(r.mode) == [0, 1, 2, 3, 3, 3, 3, 3]
    assert list(r.obs[:, 0]) == [0.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0, 3.0]


def test_zeno_error(lib):
    r = _run(lib, "chain", [0.0, 0.0], [], mode0=4, t_max=1.0, dt_out=0.25, max_zero_time_events=20)
    assert r.status == hc.ERR_ZENO
    assert r.n_events == 20 and np.all(r.ev_t == 0.0) and r.t_end == 0.0
    r = _run(lib, "chain", [0.0, 0.0], [], mode0=4, t_max=1.0, dt_out=0.25, max_zero_time_events=3)
    assert r.status == hc.ERR_ZENO and r.n_events == 3


def test_guard_on_zero_at_mode_entry_is_disarmed(lib):
    # the ball starts on the floor moving up: guard -x = 0, so no event at t0; it lands at 2 v0 / g
    g, e, v0 = 9.81, 0.5, 2.0
    r = _run(lib, "ball", [0.0, v0], [g, e], t_max=0.6, dt_out=0.1, rtol=1e-10, atol=1e-12)
    assert r.n_events == 1 and abs(r.ev_t[0] - 2 * v0 / g) < 1e-10
    # on the floor moving down at t0: nothing was just crossed, so it bounces at once
    r = _run(lib, "ball", [0.0, -1.0], [g, e], t_max=0.1, dt_out=0.1)
    assert r.ev_t[0] == 0.0 and list(r.mode[:2]) == [0, 0] and r.y[1, 1] == 0.5
    # started below the floor moving down, the guard (> 0) fires at once
    r = _run(lib, "ball", [-0.01, -1.0], [g, e], t_max=0.01, dt_out=0.1)
    assert r.n_events >= 1 and r.ev_t[0] == 0.0 and r.y[1, 1] == 0.5


# ------------------------------------------------------------------------------ projection


def test_manifold_projection_keeps_unit_circle(lib):
    w, drift, a0 = 2.0, 0.3, -0.5
    r = _run(lib, "circle", [math.cos(a0), math.sin(a0)], [w, drift], t_max=10.0, dt_out=0.05, rtol=1e-10, atol=1e-12)
    assert r.status == hc.OK_TMAX
    radius = np.hypot(r.y[:, 0], r.y[:, 1])
    assert np.max(np.abs(radius - 1.0)) < 1e-12 and np.max(np.abs(r.obs[:, 0] - 1.0)) < 1e-12
    assert abs(math.hypot(*r.y_end[:2]) - 1.0) < 1e-12
    ang = np.arctan2(r.y[:, 1], r.y[:, 0])
    err = np.angle(np.exp(1j * (ang - (a0 + w * r.t))))
    assert np.max(np.abs(err)) < 1e-7
    # guard y: upward crossings of the x axis at (2 pi k - a0) / w
    expected = (2 * math.pi * np.arange(4) - a0) / w
    expected = expected[expected < 10.0]
    assert r.n_events == len(expected) == 4
    assert np.max(np.abs(r.ev_t - expected)) < 1e-8


# ------------------------------------------------------------------------------ outcomes, errors


def test_t_max_outcome_final_sample_exact(lib):
    r = _run(lib, "osc", [1.0, 0.0], [1.0], t_max=1.234, dt_out=0.1, rtol=1e-10, atol=1e-12)
    assert r.status == hc.OK_TMAX and r.final_mode == 0
    assert r.n_samples == 14 and r.t[-1] == 1.234 and r.t_end == 1.234
    np.testing.assert_allclose(r.t[:-1], np.arange(13) * 0.1, rtol=0, atol=1e-12)
    assert abs(r.y_end[0] - math.cos(1.234)) < 1e-9 and np.all(r.y[-1] == r.y_end)


def test_sample_capacity_keeps_samples_written(lib):
    r = _run(lib, "osc", [1.0, 0.0], [1.0], cap_samples=5, t_max=10.0, dt_out=0.1, rtol=1e-10, atol=1e-12)
    assert r.status == hc.ERR_CAPACITY and r.n_samples == 5
    np.testing.assert_allclose(r.t, [0.0, 0.1, 0.2, 0.3, 0.4], rtol=0, atol=1e-14)
    assert np.max(np.abs(r.y[:, 0] - np.cos(r.t))) < 1e-9
    assert np.max(np.abs(r.obs[:, 0] - 0.5)) < 1e-9  # observables too, although fewer than a chunk
    assert r.t_end <= 0.5


def test_nonfinite_state_flow_and_guard(lib):
    r = _run(lib, "nan", [math.nan, 0.0], [], t_max=1.0, dt_out=0.1)
    assert r.status == hc.ERR_NONFINITE and r.n_samples == 0
    # ds/dt = sqrt(1 - tau): NaN beyond tau = 1, reached at t = 1
    r = _run(lib, "nan", [0.0, 0.0], [], t_max=3.0, dt_out=0.1)
    assert r.status == hc.ERR_NONFINITE and 0.99 < r.t_end <= 1.0
    assert np.all(np.isfinite(r.y)) and r.t[-1] == r.t_end
    assert abs(r.y_end[1] - 2.0 / 3.0 * (1.0 - (1.0 - r.t_end) ** 1.5)) < 1e-6
    # guard NaN once tau > 0.5
    r = _run(lib, "nan", [0.0, 0.0], [], mode0=1, t_max=3.0, dt_out=0.1)
    assert r.status == hc.ERR_NONFINITE and r.t_end <= 0.5 and np.all(np.isfinite(r.y))


@pytest.mark.parametrize(
    "change",
    [dict(dt_out=0.0), dict(dt_out=-1.0), dict(rtol=0.0), dict(atol=-1e-9), dict(event_tol=0.0),
     dict(t_max=-1.0), dict(max_steps=0), dict(t_max=math.nan)],
)
def test_bad_options(lib, change):
    opts = dict(t_max=1.0, dt_out=0.1)
    opts.update(change)
    r = _run(lib, "osc", [1.0, 0.0], [1.0], **opts)
    assert r.status == hc.ERR_ARGS and r.n_samples == 0


def test_bad_sizes_and_buffers(lib):
    fn_big = hc.bind(lib, "toy_big_run")
    with pytest.raises(ValueError):  # the Python side refuses ny > 64 itself
        hc.run(fn_big, 0.0, [1.0] * 65, 0, [], dict(t_max=1.0, dt_out=0.1), 65, 0, 10, 10)
    buf = hc.allocate_output(64, 0, 10, 10)
    y0 = (ctypes.c_double * 65)(*([1.0] * 65))
    opt = hc.make_options(dict(t_max=1.0, dt_out=0.1))
    assert fn_big(0.0, y0, 0, None, ctypes.byref(opt), ctypes.byref(buf.out)) == hc.ERR_ARGS
    assert buf.out.n_samples == 0
    r = _run(lib, "osc", [1.0, 0.0], [1.0], mode0=1, t_max=1.0, dt_out=0.1)
    assert r.status == hc.ERR_ARGS
    fn = hc.bind(lib, "toy_osc_run")
    buf = hc.allocate_output(2, 1, 10, 10)
    buf.out.t = ctypes.POINTER(ctypes.c_double)()  # NULL
    y0 = (ctypes.c_double * 2)(1.0, 0.0)
    p = (ctypes.c_double * 1)(1.0)
    opt = hc.make_options(dict(t_max=1.0, dt_out=0.1))
    assert fn(0.0, y0, 0, p, ctypes.byref(opt), ctypes.byref(buf.out)) == hc.ERR_ARGS
    with pytest.raises(ValueError):
        hc.make_options(dict(t_max=1.0, dt_out=0.1, rtoll=1e-3))
