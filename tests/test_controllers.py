"""Chapter 5's controllers on the calibrated presets, judged as the thesis describes them."""

from __future__ import annotations

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from conftest import needs_cc

pytestmark = needs_cc


@pytest.fixture(scope="module")
def runs():
    names = ["s4-deformation-control", "s5-speed-control", "s6-quality-control"]
    out = {n: simulate(Scenario.preset(n)) for n in names}
    for eta in (0.3, 0.4):
        out[f"s5-eta-{eta}"] = simulate(Scenario.preset("s5-speed-control").with_overrides({"canvas.eta": eta}))
    return out


def event_time(result, phase):
    return next(e.t for e in result.events if e.phase == phase)


def test_deformation_rate_within_5_percent_of_its_setpoint_during_deformation(runs):
    r = runs["s4-deformation-control"]
    s = r.series
    t_contact, t_hard = event_time(r, "spring"), event_time(r, "hard")
    # after the contact transient (the loop brakes a ~0.7 m/s approach) until the hard point
    m = (s["t"] > t_contact + 0.1) & (s["t"] < t_hard) & np.isin(s["phase"], (1, 2))
    assert m.sum() > 1000
    assert np.abs(s["dx"][m] / s["rate_d"][m] - 1).max() < 0.05
    assert s["rate_d"][m].max() == pytest.approx(0.02)  # 20 mm/s, softly landing to 2 mm/s


def test_painting_speed_within_2_percent_from_half_a_second_after_sliding_starts(runs):
    r = runs["s5-speed-control"]
    s = r.series
    start = event_time(r, "spring")  # the stroke (friction and paint) starts at first contact
    m = (s["t"] > start + 0.5) & (s["phase"] > 0)
    assert np.abs(s["dy"][m] / s["vy_d"][m] - 1).max() < 0.02
    assert np.all(s["vy_d"][m] == pytest.approx(0.06))


def test_painting_speed_torque_does_not_disturb_x(runs):
    """The emitted flow kernel, same state with the speed loop on and off: the tip's x acceleration is
    the same, its y acceleration differs."""
    import ctypes

    from vangogh_codegen.runtime.dynamics import load_dynamics
    from vangogh_codegen.runtime.library import c_library
    from vangogh_codegen.model import painting_layout

    r = runs["s5-speed-control"]
    s = r.series
    P_on = np.array(list(r.params.values()))
    P_off = P_on.copy()
    L = painting_layout("centre_of_mass")
    P_off[L.parameter("spd_on")] = 0.0
    flow = c_library().com2_painting_flow_snubber
    flow.argtypes = [ctypes.c_void_p] * 3
    dyn = load_dynamics("centre_of_mass", "c")
    p_arm = P_on[: L.n_arm_parameters]
    iq, idq = [L.state(n) for n in ("q1", "q2")], [L.state(n) for n in ("dq1", "dq2")]
    checked = 0
    for i in np.flatnonzero(s["phase"] == L.mode("snubber"))[100::400]:
        y = np.array([s[n][i] for n in L.state_names])
        q, dq = y[iq], y[idq]
        acc = []
        for P in (P_on, P_off):
            dy = np.empty(len(L.states))
            flow(y.ctypes.data, P.ctypes.data, dy.ctypes.data)
            acc.append(dyn.J(q, p_arm) @ dy[idq] + dyn.Jdot(q, dq, p_arm) @ dq)
        checked += 1
        assert abs(acc[0][0] - acc[1][0]) < 1e-9 * (1 + abs(acc[1][0]))
        assert abs(acc[0][1] - acc[1][1]) > 1e-6  # the loop is acting along y
    assert checked >= 3


def test_quality_held_within_5_percent_over_90_percent_of_the_stroke(runs):
    r = runs["s6-quality-control"]
    s = r.series
    c = np.flatnonzero(s["phase"] > 0)
    ds = np.diff(s["s_len"])[c[:-1]]
    phi = s["phi"][c[:-1]]
    within = np.abs(phi / 5e-5 - 1) < 0.05
    assert ds[within].sum() / ds.sum() >= 0.9
    assert r.outputs["paint_quality_cv"] < 0.05


def test_without_quality_control_the_stroke_loses_40_percent_of_its_quality(runs):
    s = runs["s5-speed-control"].series  # s6 without its quality loop
    c = s["phase"] > 0
    t0 = s["t"][c][0]
    initial = np.median(s["phi"][c & (s["t"] > t0 + 0.3) & (s["t"] < t0 + 0.5)])
    final = s["phi"][c][-2]
    assert final < 0.6 * initial


def test_quality_control_shortens_the_stroke_and_slows_it_table_5_2(runs):
    off, on = runs["s5-speed-control"].outputs, runs["s6-quality-control"].outputs
    assert on["stroke_length_cm"] < off["stroke_length_cm"]
    assert on["average_painting_speed_cm_s"] < off["average_painting_speed_cm_s"]
    s = runs["s6-quality-control"].series
    c = s["phase"] > 0
    assert s["vy_d"][c].max() >= 0.06 and s["vy_d"][c][-1] < 0.035  # 6 -> 3 cm/s (thesis 5.3)


def test_speed_controlled_stroke_length_times_eta_is_constant_table_5_1(runs):
    lengths = {0.2: runs["s5-speed-control"].outputs["stroke_length_cm"]}
    lengths.update({eta: runs[f"s5-eta-{eta}"].outputs["stroke_length_cm"] for eta in (0.3, 0.4)})
    assert lengths[0.2] > lengths[0.3] > lengths[0.4]
    products = np.array([eta * L for eta, L in lengths.items()])
    assert products.max() / products.min() - 1 < 0.10


def test_all_three_loops_keep_the_invariants(runs):
    for r in runs.values():
        s, P = r.series, r.params
        assert r.ok and np.all(s["V"] >= 0) and np.all(np.diff(s["V"]) <= 1e-18)
        assert s["deformation"].max() <= P["L_b"] - P["h"] + 1e-9
