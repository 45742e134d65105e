"""The standalone C controller library (generated/controller/, issue 14.3) through ctypes: its ABI, its
parameter checks, its bad inputs, and its loops against the continuous model's.

The independent route: a continuous s6 run of the compiled simulation (the loops inside the flow, on
the true state); the controller is fed that run's joint angles only, sampled at its rate, and must give
the same torques and the same paint volume from its own estimate."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.model import controller as C
from vangogh_codegen.runtime import controller as rc
from vangogh_codegen.runtime.errors import BuildError


@pytest.fixture(scope="module")
def s6():
    return Scenario.preset("s6-quality-control")


@pytest.fixture(scope="module")
def s6_run(s6):
    return simulate(s6, dt_out=1e-4)


def _feed(ctl, run, t_end=None):
    """Feed ``ctl`` the run's exact joint angles at its rate; (times, torques, estimates, modes)."""
    s = run.series
    h = ctl.period
    ts = np.arange(0.0, s["t"][-1] if t_end is None else t_end, h)
    q = np.stack([np.interp(ts, s["t"], s["q1"]), np.interp(ts, s["t"], s["q2"])], axis=1)
    taus, ys, modes = [], [], []
    for k, t in enumerate(ts):
        code, tau = ctl.step(q[k], t)
        assert code == C.STATUS[0].code
        taus.append(tau)
        ys.append(ctl.state.y[:])
        modes.append(ctl.state.mode)
    return ts, np.array(taus), np.array(ys), np.array(modes)


@pytest.mark.parametrize("model", ["centre_of_mass", "point_mass"])
def test_each_painting_model_has_its_library(model):
    """Both link models' libraries load with their ABI checked; vgc_params is the model's layout."""
    lib = rc.controller_library(model)
    names = [f[0] for f in rc.structures(model)[0]._fields_]
    assert names[: len(rc.painting_layout(model).parameters)] == list(rc.painting_layout(model).parameter_names)
    assert lib.vgc_param_name(0) == b"L1" and lib.vgc_param_name(10**6) == b""


def test_abi_mirror_is_checked(s6):
    """The ctypes structs are the library's (vgc_abi); a struct that differs is refused, naming the field."""
    lib = rc.controller_library(s6.model)
    params_t, state_t = rc.structures(s6.model)
    abi = rc.library_abi(lib, "vgc_abi")
    assert abi["vgc_params"][1] == ctypes.sizeof(params_t) == 8 * len(C.params_fields(s6.layout))
    assert abi["vgc_state.y"] == (state_t.y.offset, state_t.y.size)
    bad = rc._structure("vgc_params", [(p.name, ctypes.c_double) for p in C.params_fields(s6.layout)][::-1])
    with pytest.raises(BuildError, match="ABI mismatch in vgc_params"):
        rc.check_structures(abi, (bad,))


def test_params_fields_follow_the_layout(s6):
    """vgc_params: the layout's parameters in P order (by name), then the controller's; each has its key."""
    names = [f[0] for f in rc.structures(s6.model)[0]._fields_]
    assert names == [*s6.layout.parameter_names, *(p.name for p in C.CONTROLLER_PARAMETERS)]
    values = rc.params_values(s6.layout, s6.values_si())
    assert values[: len(s6.layout.parameters)] == list(s6.hybrid_parameters())
    assert values[-3:] == [1000.0, C.OBSERVER_DEFAULT_HZ, C.OBSERVER_APPROACH_DEFAULT_HZ]


def test_discrete_gains(s6):
    """vgc_init discretises the loops by backward Euler: kp + ki h and t_f + h in its P, the rest is P."""
    ctl = rc.Controller.from_scenario(s6)
    L, P, h = s6.layout, s6.hybrid_parameters(), 1e-3
    got = np.array(ctl.state.P[:])
    for pid in C.PIDS:
        i = L.parameter(f"{pid}_kp")
        assert got[i] == P[i] + P[L.parameter(f"{pid}_ki")] * h
    assert got[L.parameter("t_f")] == P[L.parameter("t_f")] + h
    # a robot's hard point holds only while the arm presses: the one-sided kind's law, whatever the model's
    assert P[L.parameter("hard_held")] == 1.0 and got[L.parameter("hard_held")] == 0.0
    same = [i for i, n in enumerate(L.parameter_names) if n not in ("t_f", "def_kp", "spd_kp", "q_kp", "hard_held")]
    assert np.array_equal(got[same], P[same])
    # the observer's gain sets, by the mode's contact flag: [approach, contact]
    for k, hz in enumerate((C.OBSERVER_APPROACH_DEFAULT_HZ, C.OBSERVER_DEFAULT_HZ)):
        pole = math.exp(-2 * math.pi * hz * h)
        assert ctl.state.gain_q[k] == pytest.approx(1 - pole**2)
        assert ctl.state.gain_dq[k] == pytest.approx((1 - pole) ** 2 / h)
    assert C.OBSERVER_APPROACH_DEFAULT_HZ != C.OBSERVER_DEFAULT_HZ  # so the two sets are told apart


def test_torques_and_paint_from_the_angles_alone(s6, s6_run):
    """Fed only the continuous run's angles at 1 kHz, the controller's torques are the continuous loops'
    from 0.45 s after the contact (the 3 Hz observer settles from the contact's jump in the rates in
    about 0.4 s; measured: within 0.05 N m over 99.5 % of the window, median error 2e-5 N m) to the hard
    point (on it the library presses on, docs/CONTROLLER.md), and before the contact exactly,
    its modes follow the run's, and its paint volume (an observer: no sensor) stays within 0.1 % of the
    capacity over the whole stroke."""
    ctl = rc.Controller.from_scenario(s6)
    ts, taus, ys, modes = _feed(ctl, s6_run)
    s = s6_run.series
    L = s6.layout
    t_contact, t_hard = s6_run.outputs["t_contact_s"], s6_run.outputs["t_hard_point_s"]
    window = (ts > t_contact + 0.45) & (ts < t_hard)
    for j, name in enumerate(("tau1", "tau2")):
        ref = np.interp(ts, s["t"], s[name])
        assert np.mean(np.abs(taus[window, j] - ref[window]) < 0.05) > 0.98
        assert np.median(np.abs(taus[window, j] - ref[window])) < 1e-3
        assert np.array_equal(taus[ts < t_contact, j], ref[ts < t_contact])
        assert np.all(np.abs(taus[:, j]) <= s6.get_si(f"robot.tau_max{j + 1}") + 1e-12)
    V = np.interp(ts, s["t"], s["V"])
    assert np.max(np.abs(ys[:, L.state("V")] - V)) < 1e-3 * s6.get_si("brush.capacity")
    # the estimate's mode switches within 20 ms of the run's events
    for e in s6_run.events[1:-1]:
        k = np.argmax(modes == L.mode(e.phase))
        assert abs(ts[k] - e.t) < 0.02, e


def test_a_finer_rate_is_closer(s6):
    """The discrete loops converge to the continuous ones: the mean torque error over the stroke's first
    2 s falls about as the period (first order: backward Euler, the observer's Euler prediction) from
    2 kHz to 8 kHz."""
    run = simulate(s6, dt_out=1e-5)
    errs = []
    for rate in (2000.0, 8000.0):
        ctl = rc.Controller.from_scenario(s6.with_overrides({"control.rate_hz": rate}))
        ts, taus, _, _ = _feed(ctl, run, t_end=2.0)
        errs.append(np.mean(np.abs(taus[:, 0] - np.interp(ts, run.series["t"], run.series["tau1"]))))
    assert errs[1] < 0.35 * errs[0]


def test_loop_ratio_bound(s6):
    """At the first contact the library measures def_kp h / m_x (the arm's task-space mass from its own
    M and J kernels, checked here against NumPy's); above 2 it refuses (VGC_ERR_RATE, the constant
    torques), and keeps refusing."""
    from vangogh_codegen import load_dynamics

    run = simulate(s6, dt_out=1e-4)
    fast = s6.with_overrides({"control.deformation.kp": 3000.0})
    ctl = rc.Controller.from_scenario(fast)
    s, h = run.series, ctl.period
    code = 0
    for t in np.arange(0.0, 0.4, h):
        q = [np.interp(t, s["t"], s["q1"]), np.interp(t, s["t"], s["q2"])]
        code, tau = ctl.step(q, t)
        if code:
            break
    assert code == rc.STATUS["VGC_ERR_RATE"]
    q = np.array(ctl.state.y[:2])
    dyn = load_dynamics(s6.model, "c")
    p = s6.arm_parameters()
    J = dyn.J(q, p)[:2, :2]
    m_x = 1.0 / (J @ np.linalg.solve(dyn.M(q, p), J.T))[0, 0]
    assert ctl.state.loop_ratio == pytest.approx((3000.0 + s6.get_si("control.deformation.ki") * h) * h / m_x)
    assert ctl.state.loop_ratio > 2.0
    assert np.array_equal(tau, [s6.get_si("robot.tau1"), s6.get_si("robot.tau2")])
    assert ctl.step(q, t + h)[0] == rc.STATUS["VGC_ERR_RATE"]


def _values(s6, **changes):
    names = [p.name for p in C.params_fields(s6.layout)]
    values = rc.params_values(s6.layout, s6.values_si())
    for k, v in changes.items():
        values[names.index(k)] = v
    return values


@pytest.mark.parametrize("field, value, message", [
    ("rate_hz", 50.0, r"rate_hz \[control.rate_hz\] must be in \[100, 1e\+06\]; below 100 Hz the sampled"),
    ("t_f", 0.0, r"t_f \[control.t_f\] must be in \(0, inf\)"),
    ("k1", math.nan, r"k1 \[brush.k1\] must be finite"),
    ("observer_hz", -1.0, r"observer_hz \[control.observer_hz\] must be in \(0, inf\)"),
    ("observer_approach_hz", 0.0, r"observer_approach_hz \[control.observer_approach_hz\] must be in \(0, inf\)"),
])
def test_bad_params_are_named(s6, field, value, message):
    with pytest.raises(rc.ControllerError, match=message):
        rc.Controller(s6.model, _values(s6, **{field: value}))


def test_bad_inputs_change_nothing(s6):
    """A non-finite angle or time, or a step at the wrong time: an error, the last torques again, the
    estimate untouched; the next good step goes on."""
    ctl = rc.Controller.from_scenario(s6)
    q0 = [s6.get_si("robot.q1"), s6.get_si("robot.q2")]
    assert ctl.step(q0, 0.0)[0] == 0
    code, tau = ctl.step(q0, 1e-3)
    before = (ctl.state.y[:], ctl.state.steps, ctl.state.t)
    for q, t, name in (([math.nan, q0[1]], 2e-3, "VGC_ERR_INPUT"), (q0, math.inf, "VGC_ERR_INPUT"),
                       (q0, 5e-3, "VGC_ERR_TIME"), (q0, 1e-3, "VGC_ERR_TIME")):
        got, tau2 = ctl.step(q, t)
        assert got == rc.STATUS[name]
        assert np.array_equal(tau2, tau)
        assert (ctl.state.y[:], ctl.state.steps, ctl.state.t) == before
    assert ctl.step(q0, 2e-3)[0] == 0 and ctl.state.steps == 3


def test_step_before_init(s6):
    lib = rc.controller_library(s6.model)
    _, state_t = rc.structures(s6.model)
    st = state_t()
    q = (ctypes.c_double * 2)(0.0, 0.0)
    tau = (ctypes.c_double * 2)()
    assert lib.vgc_step(ctypes.byref(st), q, 0.0, tau) == rc.STATUS["VGC_ERR_NOT_INIT"]
