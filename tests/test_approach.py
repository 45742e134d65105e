"""The task-space approach controller (thesis 6.1, 6.2; docs/MODEL.md, Approach controller), judged on
the compiled simulation's time series: the sample rows at the first-contact event (the integrator writes
the state just before and just after it), never the controller's own reference.

Targets (issue 14.2): the tip's normal velocity at first contact within 5 % of the setpoint, no contact
lost after the first touch, the stroke's start height within 1 mm of the target, |tau| within the
limit over the whole run, and the torque continuous at the handover.
"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

from conftest import needs_cc
from vangogh_codegen import Scenario, simulate
from vangogh_codegen.model.approach import min_jerk
from vangogh_codegen.scenario import ScenarioError, ScenarioWarning
from vangogh_codegen.scenario import approach as sa

A = "control.approach"
PRESETS = ("s7-approach", "s7-approach-far")
#: the torque's jump at the handover: the reset solves two linear equations for the integrators, so the
#: jump is rounding (1e-13 N m measured); 1e-9 N m leaves room and is 1e-9 of the jump of s6 (4.5 N m)
TORQUE_JUMP_TOL = 1e-9


def contact_rows(result):
    """(index of the row just before, just after the first touch); the run samples both at the event."""
    s = result.series
    t_c = next(e.t for e in result.events if e.phase == "spring" and e.from_phase == "approach")
    i = np.flatnonzero(s["t"] == t_c)
    assert len(i) == 2 and s["phase"][i[0]] == 0 and s["phase"][i[1]] == 1, "no pre/post-event rows"
    return int(i[0]), int(i[1])


def check_targets(sc, result):
    """The issue's targets on the run's time series; returns (contact speed, height error, max |tau|)."""
    s = result.series
    pre, post = contact_rows(result)
    v_set, y_set = sc.get_si(f"{A}.speed_cm_s"), sc.get_si(f"{A}.y_cm")
    v_c = float(s["dx"][pre])
    assert abs(v_c - v_set) <= 0.05 * v_set, f"contact speed {v_c} m/s, setpoint {v_set}"
    assert abs(float(s["y"][pre]) - y_set) <= 1e-3, f"contact height {s['y'][pre]} m, target {y_set}"
    assert abs(float(s["deformation"][pre])) < 1e-9  # the row is on the guard delta = 0
    later = [e for e in result.events if e.t > s["t"][post]]
    assert not [e for e in later if e.phase == "approach"], f"contact lost: {later}"
    for j in (1, 2):
        lim = sc.get_si(f"robot.tau_max{j}")
        assert np.max(np.abs(s[f"tau{j}"])) <= lim * (1 + 1e-12), f"|tau{j}| over {lim}"
    jump = max(abs(float(s[f"tau{j}"][post] - s[f"tau{j}"][pre])) for j in (1, 2))
    assert jump <= TORQUE_JUMP_TOL, f"torque jumps by {jump} N m at first contact"
    return v_c, float(s["y"][pre]) - y_set, jump


@needs_cc
@pytest.mark.parametrize("name", PRESETS)
def test_presets_meet_the_targets_and_paint_until_dry(name):
    sc = Scenario.preset(name)
    r = simulate(sc)
    check_targets(sc, r)
    assert r.status == "dry" and r.outputs["reached_hard_point"]
    # the contact happens when the path plans it (the tracking error is the integrator's)
    assert abs(r.outputs["t_contact_s"] - sc.get(f"{A}.time_s")) < 1e-3
    # it starts where S1 starts (29 cm from the canvas) or farther
    x0 = float(r.series["x"][0]) + sc.get_si("brush.length")
    assert sc.get_si("canvas.x") - x0 >= 0.289 - 1e-3


@needs_cc
@pytest.mark.parametrize("start, speed, height, time_s", [
    ((-90.0, 15.0), 1.0, -48.0, 1.5),
    ((-75.0, 30.0), 5.0, -40.0, 1.0),
    ((-100.0, 40.0), 2.0, -35.0, 2.0),
    ((-80.0, 80.0), 10.0, -45.0, 0.8),
])
def test_several_starts_and_setpoints(start, speed, height, time_s):
    sc = Scenario.preset("s7-approach").with_overrides({
        "robot.q1": start[0], "robot.q2": start[1], f"{A}.speed_cm_s": speed, f"{A}.y_cm": height,
        f"{A}.time_s": time_s})
    r = simulate(sc)
    check_targets(sc, r)


@needs_cc
def test_a_moving_start_and_the_plain_loops():
    """A start with joint rates (v0 != 0) and no quality loop: the same targets."""
    sc = Scenario.preset("s7-approach").with_overrides({
        "robot.dq1": 20.0, "robot.dq2": -10.0, "control.quality.enabled": False})
    check_targets(sc, simulate(sc))


@needs_cc
def test_without_the_handover_the_torque_jumps():
    """The continuity test can fail: with the loops' integral gains at 0 the integrators cannot take the
    approach torque over (a warning says so) and the torque jumps by newtons."""
    with pytest.warns(ScenarioWarning, match="torque jumps"):
        sc = Scenario.preset("s7-approach").with_overrides({"control.deformation.ki": 0.0,
                                                             "control.speed.ki": 0.0})
    r = simulate(sc, check=False)
    pre, post = contact_rows(r)
    assert max(abs(float(r.series[f"tau{j}"][post] - r.series[f"tau{j}"][pre])) for j in (1, 2)) > 0.1


@needs_cc
def test_a_saturated_approach_misses_the_contact_speed():
    """Too short an approach time asks for more than 5 N m: the torque sits at the limit, the tip lags
    its path and touches too fast; the targets' check fails there (it can fail)."""
    sc = Scenario.preset("s7-approach").with_overrides({f"{A}.time_s": 0.4})
    r = simulate(sc)
    s = r.series
    approach = s["phase"] == 0
    assert np.max(np.abs(s["tau1"][approach])) == 5.0 and np.max(np.abs(s["tau2"][approach])) == 5.0
    with pytest.raises(AssertionError, match="contact speed"):
        check_targets(sc, r)
    pre, _ = contact_rows(r)
    assert float(s["dx"][pre]) > 1.3 * sc.get_si(f"{A}.speed_cm_s")


@needs_cc
def test_the_contact_without_the_controller_is_fast():
    """From the same start, S6's loops without the approach controller touch at about 1 m/s."""
    sc = Scenario.preset("s7-approach").with_overrides({f"{A}.enabled": False})
    r = simulate(sc)
    pre, _ = contact_rows(r)
    assert float(r.series["dx"][pre]) > 0.5


@needs_cc
def test_the_tip_follows_the_path():
    """The tip's samples against the path's closed form (model/approach.py) sampled by the scenario."""
    sc = Scenario.preset("s7-approach")
    r = simulate(sc)
    s = r.series
    T = sc.get(f"{A}.time_s")
    k = s["t"] < T
    si = sc.values_si()
    ref = np.array([sa.path(si, t / T)[0] for t in s["t"][k]])
    err = np.hypot(s["x"][k] - ref[:, 0], s["y"][k] - ref[:, 1])
    assert err.max() < 1e-5


def test_min_jerk_meets_its_boundary_conditions_and_is_consistent():
    """Position, velocity and acceleration at both ends, and velocity/acceleration as the finite
    differences of position/velocity (an independent route for the coefficients)."""
    p0, v0, pT, vT, T = 0.1, -0.3, 0.36, 0.02, 1.7
    for s, (p, v, a) in ((0.0, (p0, v0, 0.0)), (1.0, (pT, vT, 0.0))):
        got = min_jerk(p0, v0, pT, vT, T, s)
        assert np.allclose(got, (p, v, a), atol=1e-12)
    h = 1e-6
    for s in np.linspace(0.05, 0.95, 7):
        pos = [min_jerk(p0, v0, pT, vT, T, s + d * h / T) for d in (-1, 1)]
        _, v, a = min_jerk(p0, v0, pT, vT, T, s)
        assert math.isclose((pos[1][0] - pos[0][0]) / (2 * h), v, rel_tol=1e-6, abs_tol=1e-9)
        assert math.isclose((pos[1][1] - pos[0][1]) / (2 * h), a, rel_tol=1e-6, abs_tol=1e-6)


def test_start_state_is_the_forward_kinematics():
    sc = Scenario.preset("s7-approach")
    (x, y), _ = sa.start_state(sc.values_si())
    # S1's start: the brush tip 28.9 cm from the canvas, y = -60.09 cm (the thesis's "29 cm")
    assert abs(x - 0.0691047) < 1e-6 and abs(y - (-0.6009022)) < 1e-6


# -- bad input: one line naming the key, its value and the range ---------------------------------------

@pytest.mark.parametrize("overrides, fragments", [
    ({f"{A}.y_cm": 70.0}, [f"{A}.y_cm = 70 cm is out of reach", "from the base", "sim.sing_eps"]),
    ({f"{A}.y_cm": -120.0}, [f"{A}.y_cm = -120 cm is out of reach"]),
    ({"robot.q2": 1.0}, ["robot.q2 = 1 deg", "start is out of", "sim.sing_eps = 0.05"]),
    ({f"{A}.speed_cm_s": 0.0}, [f"{A}.speed_cm_s = 0 cm/s is not allowed", "(0, 50]"]),
    ({f"{A}.speed_cm_s": -2.0}, [f"{A}.speed_cm_s = -2 cm/s is not allowed", "(0, 50]"]),
    ({f"{A}.speed_cm_s": 500.0}, [f"{A}.speed_cm_s = 500 cm/s is not allowed", "(0, 50]"]),
    ({f"{A}.time_s": 0.0}, [f"{A}.time_s = 0 s is not allowed"]),
    ({f"{A}.time_s": 25.0}, [f"{A}.time_s = 25 s is not allowed", "sim.t_max"]),
    ({"robot.q1": -75.0, "robot.q2": 30.0, "robot.dq1": 60.0, f"{A}.time_s": 2.0},
     ["touches the canvas before its end", "robot.dq1"]),
    ({"robot.q1": -60.0, "robot.q2": -30.0, "canvas.x": 0.33, f"{A}.y_cm": -20.0},
     [f"{A}.y_cm = -20 cm is out of reach", "the elbow would be at x = 33.76 cm", "canvas.x = 33 cm"]),
    ({"robot.dq1": 100.0}, ["leaves the arm's reach at t = 0.079 s", "robot.q1, robot.q2"]),
    ({f"{A}.kp": -1.0}, [f"{A}.kp = -1 1/s^2 is not allowed"]),
])
def test_bad_input_is_one_line_naming_the_key(overrides, fragments):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ScenarioError) as info:
            Scenario.preset("s7-approach").with_overrides(overrides)
    msg = str(info.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, msg


def test_a_path_past_the_base_is_refused():
    """A start above and behind the base: the path to the target passes within the inner reach (the
    folded arm, |sin q2| -> 0), although start and target are in reach."""
    with pytest.raises(ScenarioError, match=r"leaves the arm's reach at t = 0\.622 s, tip \(-3\.22, 6\.88\) cm"):
        Scenario.preset("s7-approach").with_overrides({"robot.q1": 90.0, "robot.q2": 120.0, f"{A}.y_cm": -20.0})


@needs_cc
def test_the_study_measures_the_contact(capsys):
    from vangogh_codegen.studies import approach as study

    assert study.main(["--speeds", "2,30"]) == 0
    rows = [r for r in capsys.readouterr().out.splitlines() if r.startswith("| 2 ") or r.startswith("| 30 ")]
    assert len(rows) == 2 and all(r.endswith("| 0 |") for r in rows)
    sc = Scenario.preset("s7-approach")
    c = study.contact(sc, simulate(sc))
    assert abs(c.speed - 0.02) < 1e-6 and abs(c.height_error) < 1e-6 and c.torque_jump < TORQUE_JUMP_TOL
    with pytest.warns(ScenarioWarning, match="beyond the reach"):
        dry = Scenario.preset("s1").with_overrides({"canvas.x": 0.7})
    with pytest.raises(ValueError, match="never touched"):
        study.contact(dry, simulate(dry, check=False))


def test_the_checks_apply_only_when_enabled():
    sc = Scenario.preset("s6-quality-control").with_overrides({f"{A}.y_cm": 70.0})
    assert sc.get(f"{A}.y_cm") == 70.0 and not sc.get(f"{A}.enabled")


@needs_cc
def test_cli_out_of_reach_is_one_line_exit_2():
    proc = subprocess.run([sys.executable, "-m", "vangogh_codegen.cli", "simulate", "--preset", "s7-approach",
                           "--set", f"{A}.y_cm=70"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{A}.y_cm = 70 cm is out of reach" in lines[0], proc.stderr


def test_another_arm_kind_has_no_approach_controller():
    """The approach controller is the planar2 arm's (KIND_LAYOUTS): on planar3 its keys warn when set,
    its reach is not checked with the 2-link geometry, and its defaults say nothing."""
    third = {"arm.kind": "planar3", "arm.L3": 0.05, "arm.m3": 0.1, "arm.I3": 1e-4, "robot.q3": 0.0,
             "robot.dq3": 0.0, "robot.tau3": 0.0, "robot.tau_max3": 5.0}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sc = Scenario.preset("s7-approach").with_overrides({**third, f"{A}.y_cm": 70.0})
        Scenario.preset("s6-quality-control").with_overrides(third)
    approach_msgs = [str(w.message) for w in caught if A in str(w.message)]
    assert "ap_on" not in sc.layout.parameter_names
    assert any(f'{A}.enabled has no effect with arm.kind = "planar3"' in m for m in approach_msgs)
    assert len(approach_msgs) == 3  # enabled, y_cm, time_s of s7-approach; none from s6's defaults
