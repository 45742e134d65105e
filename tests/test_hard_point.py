"""The hard point as the thesis designs it (5.1.1, 5.1.2) and the actuators in their range (Table 4.4).

Held (the thesis's model): reached in the deformation that follows first contact, then the stroke is
painted on it, x fixed and F_brush constant, until the brush is dry; with k2 = 0.6 N/cm, k1 = 0.5 N/cm
or b2 = 1.5 N s/cm it is not reached and contact is lost. One-sided: left when lambda would pull.
Every run keeps its joint torques within robot.tau_max1/2."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from conftest import needs_cc, require

pytestmark = needs_cc


def run(name, overrides=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a limit outside the thesis's range warns
        return simulate(Scenario.preset(name).with_overrides(overrides or {}), check=False)


def hard_share(r):
    """The stroke length painted on the hard point over the whole stroke."""
    s = r.series
    ds = np.diff(s["s_len"], prepend=0.0)
    return ds[s["phase"] == 3].sum() / ds.sum()


def event_time(r, phase):
    return next((e.t for e in r.events if e.phase == phase), None)


@pytest.mark.parametrize("name, share", [("s1", 0.8), ("s2", 0.65)])
def test_held_hard_point_reached_during_deformation_and_held_until_dry(name, share):
    r = run(name)
    assert r.status == "dry"
    t_contact, t_hard = event_time(r, "spring"), event_time(r, "hard")
    assert t_hard - t_contact < 1.0  # within the deformation after first contact, no creep
    phases = [e.phase for e in r.events]
    assert phases[phases.index("hard"):] == ["hard", "dry"]  # never left
    assert hard_share(r) > share
    s = r.series
    on = s["phase"] == 3
    # constant to what the tip's 1e-9 m on the hard point allows (k1 + k2 = 90 N/m)
    assert np.ptp(s["x"][on]) < 1e-9
    assert np.ptp(s["F_brush"][on]) < 1e-7 and s["F_brush"][on][0] == pytest.approx(2.35)


@pytest.mark.parametrize("override", [{"brush.k2": 0.6}, {"brush.k1": 0.5}, {"brush.b2": 1.5}])
def test_stiffer_brush_does_not_reach_the_hard_point_and_loses_contact(override):
    r = run("s2", override)
    assert not r.reached_hard_point
    lost = [e for e in r.events if e.from_phase == "spring" and e.phase == "approach"]
    assert lost, [(e.t, e.phase) for e in r.events]


def test_one_sided_hard_point_is_left_when_lambda_would_pull():
    r = run("s2-one-sided")
    s = r.series
    left = [e for e in r.events if e.from_phase == "hard" and e.phase == "snubber"]
    assert left
    i = np.flatnonzero(s["t"] <= left[0].t)[-1]
    assert abs(s["lambda_"][i]) < 1e-6
    # the same run with the hard point held keeps it until dry, lambda going negative
    held = run("s2-one-sided", {"brush.hard_point": "held"})
    assert [e.phase for e in held.events][-2:] == ["hard", "dry"]
    assert held.series["lambda_"][held.series["phase"] == 3].min() < 0


@pytest.mark.parametrize("name", ["s1", "s2", "s4-deformation-control", "s5-speed-control", "s6-quality-control"])
def test_torques_within_the_limit(name):
    r = run(name)
    s, P = r.series, r.params
    assert np.abs(s["tau1"]).max() <= P["tau_max1"] + 1e-12
    assert np.abs(s["tau2"]).max() <= P["tau_max2"] + 1e-12


def test_torque_limit_binds_and_the_integrator_does_not_wind_up():
    """A lower limit is reached by the deformation loop; the anti-windup keeps its integral bounded, so
    the run with the limit and the unlimited one both finish, the limited one within its limit."""
    lim = run("s4-deformation-control", {"robot.tau_max1": 4.5})
    assert np.abs(lim.series["tau1"]).max() == pytest.approx(4.5)
    free = run("s4-deformation-control", {"robot.tau_max1": 50.0})
    assert np.abs(free.series["tau1"]).max() > 5.0
    assert lim.status == free.status == "dry"
    assert np.abs(lim.series["I_def"]).max() < 10 * np.abs(free.series["I_def"]).max()


def test_phi_has_no_spike_at_contact():
    """phi = Vdot / max(|v_y|, 1 mm/s): after contact v_y runs down to -5 cm/s in s6 and back; the
    signed speed read phi as Vdot / 1 mm/s (tens of mL/cm) over that whole stretch. With the magnitude
    only the instants where v_y crosses 0 remain: phi exceeds 1 mL/cm (twice the setpoint) over less
    than 0.5 mm of the stroke."""
    s = run("s6-quality-control").series
    c = np.flatnonzero(s["phase"] > 0)[:-1]
    ds = np.diff(s["s_len"])[c]
    assert (s["dy"][c] < -0.01).any()  # the stretch is there
    assert ds[s["phi"][c] > 1e-4].sum() < 5e-4


@pytest.mark.parametrize("reading, z_hard", [("length", 1.4), ("hard_point", 1.5)])
def test_width_reading(reading, z_hard):
    r = run("s2", {"brush.width_reading": reading})
    s = r.series
    assert s["z"][s["phase"] == 3] == pytest.approx(z_hard)


@pytest.mark.slow
@pytest.mark.parametrize("name, overrides", [
    ("s2", {"brush.width_reading": "hard_point"}),
    ("s4-deformation-control", {"robot.tau_max1": 4.5}),
    ("s6-quality-control", {"brush.hard_point": "one_sided"}),
])
def test_options_agree_with_the_reference(name, overrides):
    """The new options against the independent reference (as tests/test_reference.py for the presets)."""
    require("scipy")
    require("sympy")
    from reference_runs import bench_and_reference, run_both

    bench, ref = bench_and_reference()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = Scenario.preset(name).with_overrides(overrides)
    got, want = run_both(sc)
    assert got.status == want["status"]
    for ours, theirs in bench.OUTPUT_MAP:
        a, b = got.outputs[ours], want[theirs]
        assert a == b or abs(a - b) <= bench.REF_REL_TOL * abs(b), (ours, a, b)
    names = ref.MODE_NAMES
    ours = [e.phase for e in got.events if not e.is_start]
    theirs = [b if isinstance(b, str) else names[b] for _, _, b in want["events"]]
    assert ours == theirs
