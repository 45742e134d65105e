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
    # the calibration's target (docs/CALIBRATION.md section 3: ki = 2500 was chosen for it; measured
    # 1.71 %, 15 % under the limit)
    assert m.sum() > 4000, m.sum()  # 4.6 s of 1 ms samples: from contact + 0.5 s to dry at 5.34 s
    assert np.abs(s["dy"][m] / s["vy_d"][m] - 1).max() < 0.02
    assert np.all(s["vy_d"][m] == pytest.approx(0.06))


def test_painting_speed_torque_does_not_disturb_x(runs):
    """The emitted flow kernel, same state with the speed loop on and off: the tip's x acceleration is
    the same, its y acceleration differs. This is a property of the control law M J^-1 (0, a_y) (thesis
    5.2), so the joints' torque limits are lifted here: a saturated joint couples the axes again."""
    import ctypes

    from vangogh_codegen.runtime.dynamics import load_dynamics
    from vangogh_codegen.runtime.library import c_library
    from vangogh_codegen.model import painting_layout

    r = runs["s5-speed-control"]
    s = r.series
    P_on = np.array(list(r.params.values()))
    L = painting_layout("centre_of_mass")
    for limit in ("tau_max1", "tau_max2"):
        P_on[L.parameter(limit)] = 1e9
    P_off = P_on.copy()
    P_off[L.parameter("spd_on")] = 0.0
    dyn = load_dynamics("centre_of_mass", "c")
    p_arm = P_on[: L.n_arm_parameters]
    iq, idq = [L.state(n) for n in ("q1", "q2")], [L.state(n) for n in ("dq1", "dq2")]
    checked = {}
    for mode in ("spring", "snubber", "hard"):
        flow = getattr(c_library(), L.kernel("flow", mode))
        flow.argtypes = [ctypes.c_void_p] * 3
        rows = np.flatnonzero(s["phase"] == L.mode(mode))
        for i in rows[:: max(1, rows.size // 10)]:
            y = np.array([s[n][i] for n in L.state_names])
            q, dq = y[iq], y[idq]
            acc = []
            for P in (P_on, P_off):
                dy = np.empty(len(L.states))
                flow(y.ctypes.data, P.ctypes.data, dy.ctypes.data)
                acc.append(dyn.J(q, p_arm) @ dy[idq] + dyn.Jdot(q, dq, p_arm) @ dq)
            checked[mode] = checked.get(mode, 0) + 1
            # x: the same to rounding (measured <= 5.6e-15 m/s^2 on accelerations of order 1)
            assert abs(acc[0][0] - acc[1][0]) < 1e-12 * (1 + abs(acc[1][0])), (mode, i)
            # y: the loop is acting (measured >= 0.098 m/s^2; the limit is 100x below that)
            assert abs(acc[0][1] - acc[1][1]) > 1e-3, (mode, i, acc)
    # every contact mode of s5 was sampled, about 10 states each
    assert sorted(checked) == ["hard", "snubber", "spring"] and min(checked.values()) >= 10, checked


def test_quality_held_within_5_percent_over_90_percent_of_the_stroke(runs):
    """The calibration's target for the quality loop (docs/CALIBRATION.md section 5, the thesis's
    Fig. 5.30 "holds it flat"): phi within 5 % of its setpoint over >= 90 % of the stroke, i.e. off
    the band over at most 10 % of it (measured: 1.8 %), and a quality CV under 0.05 (measured 0.014)."""
    r = runs["s6-quality-control"]
    s = r.series
    c = np.flatnonzero(s["phase"] > 0)
    ds = np.diff(s["s_len"])[c[:-1]]
    phi = s["phi"][c[:-1]]
    off_band = np.abs(phi / r.params["q_phi"] - 1) >= 0.05
    assert r.params["q_phi"] == pytest.approx(5e-5)  # 0.5 mL/cm, Fig. 5.30
    assert ds[off_band].sum() / ds.sum() <= 0.10
    assert r.outputs["paint_quality_cv"] < 0.05


def test_without_quality_control_the_stroke_loses_40_percent_of_its_quality(runs):
    s = runs["s5-speed-control"].series  # s6 without its quality loop
    c = s["phase"] > 0
    t0 = s["t"][c][0]
    initial = np.median(s["phi"][c & (s["t"] > t0 + 0.3) & (s["t"] < t0 + 0.5)])
    final = s["phi"][c][-2]
    assert final < 0.6 * initial


def test_quality_control_shortens_the_stroke_and_slows_it_table_5_2(runs):
    """Table 5.2: with the quality loop the stroke is shorter and slower; thesis 5.3: the loop lowers
    the painting speed "6 -> 3 cm/s". The speeds are read off the thesis's text, so they are checked to
    30 %: about 6 cm/s just after contact (the median from contact + 0.3 s to + 0.5 s; measured
    6.84) and about 3 cm/s at the end of the stroke (measured 2.70)."""
    off, on = runs["s5-speed-control"].outputs, runs["s6-quality-control"].outputs
    assert on["stroke_length_cm"] < off["stroke_length_cm"]
    assert on["average_painting_speed_cm_s"] < off["average_painting_speed_cm_s"]
    s = runs["s6-quality-control"].series
    c = s["phase"] > 0
    t0 = s["t"][c][0]
    start = np.median(s["vy_d"][c & (s["t"] > t0 + 0.3) & (s["t"] < t0 + 0.5)])
    end = s["vy_d"][c][-1]
    assert start == pytest.approx(0.06, rel=0.30) and end == pytest.approx(0.03, rel=0.30), (start, end)
    assert abs(s["dy"][c][-1] / end - 1) < 0.02  # and the arm follows it (the speed loop's 2 %)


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
