"""The approach controller on the two-axis model (arm.kind = "spatial3", docs/MODEL.md 6, the approach):
its computed torque on the generated kernels against the minimum-jerk reference sampled by the scenario's
own numbers, its runs landing on the path's start at the planned time and speed with the loops taking its
torque over without a jump, its scenario checks, and the painting's strokes brought from one stroke's
end to the next one's start (painting/runner.py)."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from vangogh_codegen import Scenario, ScenarioError, simulate
from vangogh_codegen.model.layout import painting_layout
from vangogh_codegen.scenario import approach as sa
from vangogh_codegen.painting import drawing_from_toml_text
from vangogh_codegen.scenario.path import start_angles
from conftest import needs_cc
from test_simulation import check_energy_balance, check_events, check_invariants

PRESET = "s9-two-axis-curve"
A = "control.approach"


def from_pose(tip: tuple[float, float, float], **over) -> Scenario:
    """s9 with the approach controller on, starting at rest with its arm's tip at ``tip`` (m)."""
    sc = Scenario.preset(PRESET)
    q = start_angles(*tip, sc.get_si("arm.L1"), sc.get_si("arm.L2"))
    return sc.with_overrides({f"{A}.enabled": True, **{f"robot.q{i}": math.degrees(v) for i, v in enumerate(q)},
                              **over})


#: start tips (x, y, z) in m: behind the path's start, beside it, above and across
STARTS = ((0.30, -0.40, 0.0), (0.25, -0.30, 0.10), (0.28, -0.46, -0.12))


# --- the computed torque on the generated kernels ------------------------------------------------------
@pytest.mark.parametrize("seed", range(3))
def test_the_approach_flow_tracks_the_minimum_jerk_reference(seed):
    """In the approach mode (torque limits out of reach) the tip's acceleration J ddq + Jdot dq of the flow
    is a_ref + kd (v_ref - v) + kp (p_ref - p), the reference at the clock t_a (the state f_def) from the
    scenario's sampling of the path (scenario/approach.py, numbers), a_ref by its finite difference; the
    clock runs at 1."""
    from vangogh_codegen import load_dynamics
    from vangogh_codegen.runtime.dynamics import painting_functions

    rng = np.random.default_rng(seed)
    sc = from_pose(STARTS[seed], **{f"robot.dq{i}": float(v) for i, v in enumerate(rng.uniform(-5, 5, 3))})
    L = painting_layout(sc.model, "spatial3")
    P, y = sc.hybrid_parameters().copy(), sc.initial_state().copy()
    for i in range(3):
        P[L.parameter(f"tau_max{i}")] = 1e6
    y[:3] += rng.uniform(-0.02, 0.02, 3)  # off the reference: the PD acts
    y[3:6] += rng.uniform(-0.2, 0.2, 3)
    T = sc.get_si(f"{A}.time_s")
    t_a = rng.uniform(0.1, 0.9) * T
    y[L.state("f_def")] = t_a
    fns = painting_functions(sc.model, "spatial3")
    f = np.asarray(fns[L.kernel("flow", "approach")](y, P)).ravel()
    o = dict(zip(L.observable_names, np.asarray(fns[L.kernel("observe", "approach")](y, P)).ravel()))
    dyn = load_dynamics(sc.model, "casadi", kind="spatial3")
    p = sc.arm_parameters()
    acc = dyn.J(y[:3], p) @ f[3:6] + dyn.Jdot(y[:3], y[3:6], p) @ y[3:6]
    si = sc.values_si()
    p_ref, v_ref = (np.array(v) for v in sa.path(si, t_a / T))
    h = 1e-5
    a_ref = (np.array(sa.path(si, t_a / T + h)[1]) - np.array(sa.path(si, t_a / T - h)[1])) / (2 * h * T)
    tip, v = np.array([o["x"], o["y"], o["z_tip"]]), np.array([o["dx"], o["dy"], o["dz_tip"]])
    kp, kd = sc.get_si(f"{A}.kp"), sc.get_si(f"{A}.kd")
    want = a_ref + kd * (v_ref - v) + kp * (p_ref - tip)
    np.testing.assert_allclose(acc, want, rtol=0, atol=1e-6 * (1 + np.abs(want).max()))
    assert f[L.state("f_def")] == 1.0  # the clock
    assert f[L.state("I_def")] == 0.0  # the deformation loop idle until the first touch


# --- runs ---------------------------------------------------------------------------------------------
@needs_cc
@pytest.mark.parametrize("tip, T", list(zip(STARTS, (1.0, 1.5, 2.0))))
def test_the_approach_lands_on_the_paths_start_and_hands_over_without_a_jump(tip, T):
    """From rest at ``tip`` the brush touches the canvas at t = time_s, at the path's start, with the
    normal speed speed_cm_s; at the touch the torque does not jump (the loops' integrators take it over),
    and the stroke is then painted to a dry brush within 2 mm of its path."""
    sc = from_pose(tip, **{f"{A}.time_s": T})
    r = simulate(sc)
    assert r.status == "dry", r.message
    s = r.series
    contact = next(ev for ev in r.events if ev.from_phase == "approach")
    assert contact.phase == "spring" and contact.t == pytest.approx(T, abs=1e-6)
    i = int(np.flatnonzero(s["phase"] > 0)[0])
    y0, z0 = sa.target_point(sc.values_si())[1:]
    assert abs(s["y"][i] - y0) < 1e-5 and abs(s["z_tip"][i] - z0) < 1e-5
    assert s["dx"][i] == pytest.approx(sc.get_si(f"{A}.speed_cm_s"), rel=1e-3)
    for j in range(3):  # the samples on either side of the touch, 1 ms apart: the torque continuous
        assert abs(s[f"tau{j}"][i] - s[f"tau{j}"][i - 1]) < 0.05, (j, s[f"tau{j}"][i - 1: i + 1])
    assert np.abs(s["e_n"][i:]).max() < 2e-3
    # the 2-link model's invariants hold through the approach controller too
    assert check_invariants(r).any()
    check_energy_balance(s, sc.get_si("sim.rtol"))
    assert check_events(r) == len(r.events) - 1


def test_with_the_approach_off_the_run_is_s9s():
    """control.approach.enabled = false (the preset's): the approach's parameters change nothing."""
    base = simulate(Scenario.preset(PRESET), series=False, check=False)
    other = simulate(Scenario.preset(PRESET).with_overrides({f"{A}.kp": 1.0, f"{A}.time_s": 7.0}),
                     series=False, check=False)
    assert base.outputs == other.outputs


# --- the scenario's checks ------------------------------------------------------------------------------
@pytest.mark.parametrize("over, says", [
    ({"stroke.path": [[-80.0, 0.0], [-70.0, 0.0]]}, "stroke.path[0] = [-80, 0] cm is out of reach"),
    ({"robot.q1": -90.0, "robot.q2": 2.0}, "robot.q2 = 2 deg"),
    ({"robot.q1": -60.0, "robot.q2": -70.0}, "of the base's vertical axis"),
    ({f"{A}.time_s": 25.0}, "must be below sim.t_max"),
    ({"robot.dq1": 15.0}, "touches the canvas before its end"),
])
def test_a_spatial_approach_out_of_reach_is_one_line_naming_the_key(over, says):
    with pytest.raises(ScenarioError) as err:
        Scenario.preset(PRESET).with_overrides({f"{A}.enabled": True, **over})
    text = str(err.value)
    assert says in text and "\n" not in text, text


def test_the_spatial_start_state_is_the_arms_forward_kinematics():
    """scenario.approach.start_state on the spatial arm: the tip and its velocity of the generated fk and J."""
    from vangogh_codegen import load_dynamics

    sc = Scenario.preset(PRESET).with_overrides({"robot.q0": 20.0, "robot.dq0": 30.0, "robot.dq1": -10.0,
                                                  "robot.dq2": 40.0})
    dyn = load_dynamics(sc.model, "casadi", kind="spatial3")
    y, p = sc.initial_state(), sc.arm_parameters()
    pos, vel = sa.start_state(sc.values_si())
    np.testing.assert_allclose(pos, np.ravel(dyn.fk(y[:3], p)), atol=1e-14)
    np.testing.assert_allclose(vel, dyn.J(y[:3], p) @ y[3:6], atol=1e-14)


# --- the painting: from one stroke's end to the next one's start ----------------------------------------
DRAWING = textwrap.dedent("""
    extends = "s9-two-axis-curve"

    [[stroke]]
    path = [[-36.0, -2.0], [-33.0, 1.0], [-29.0, 2.0], [-26.0, -1.0]]
    colour = "#d02010"

    [[stroke]]
    path = [[-44.0, 10.0], [-40.0, 12.0], [-36.0, 10.0]]
    colour = "#1030d0"
""")


@pytest.fixture(scope="module")
def painted():
    from vangogh_codegen.painting import SpatialStrokeRunner, paint

    d = drawing_from_toml_text(DRAWING, source="approach.toml")
    return {on: paint(d, runner=SpatialStrokeRunner(approach=on), workers=1) for on in (True, False)}


@needs_cc
def test_the_approach_brings_the_brush_from_the_last_lift_off_to_the_next_start(painted):
    """With the approach controller (the runner's default) stroke 2 starts at rest, ``standoff`` in front
    of the canvas where stroke 1's path ends, and lands on its own start at t = max(time_s, travel /
    travel_speed); stroke 1 starts from the drawing's start pose. Without it each stroke starts in front
    of its own start."""
    from vangogh_codegen.painting import SpatialStrokeRunner

    runner = SpatialStrokeRunner()
    for on, painting in painted.items():
        (p1, p2), (r1, r2) = painting.planned, painting.results
        assert r1.ok and r2.ok, (r1.message, r2.message)
        sc = p2.stroke.scenario
        x0 = sc.get_si("canvas.x") - sc.get_si("brush.length") - runner.standoff
        start = p1.path[-1] if on else p2.path[0]
        np.testing.assert_allclose(r2.arm[0, 2], [x0, *start], atol=1e-9)  # the arm's tip at t = 0
        assert np.hypot(*(r2.tip[0] - p2.path[0])) < 1e-4  # landed on the start
        if on:
            T = max(sc.get("control.approach.time_s"), p2.travel / runner.travel_speed)
            assert p2.travel > 0.1 and r2.outputs["t_contact_s"] == pytest.approx(T, abs=1e-6)
            s1 = Scenario.preset(PRESET)
            np.testing.assert_allclose(r1.arm[0, 2], sa.start_state(s1.values_si())[0], atol=1e-9)


@needs_cc
def test_a_stroke_whose_approach_cannot_start_is_a_row_with_its_reason():
    from vangogh_codegen.painting import paint

    text = DRAWING.replace('extends = "s9-two-axis-curve"', 'extends = "s9-two-axis-curve"\n[robot]\nq2 = 1.0')
    painting = paint(drawing_from_toml_text(text, source="bad.toml"), workers=1)
    first, second = painting.results
    assert not first.ok and "robot.q2 = 1 deg" in first.message and "\n" not in first.message
    assert second.ok  # its start is the first stroke's end, not the drawing's pose


@needs_cc
def test_strokes_the_arm_cannot_paint_are_rows_with_their_reasons():
    """A stroke above the shoulder, whose weight the joints' torque limits cannot hold, is painted but
    ``off_path`` (its row names the joints at their limits); a stroke whose brush never reaches the canvas
    is its run's ``t_max`` row; the painting completes and every other stroke is painted."""
    from vangogh_codegen.painting import OFF_PATH, paint

    text = textwrap.dedent("""
        [[stroke]]
        path = [[-42.0, 0.0], [-41.0, 2.0], [-40.0, 4.0]]
        colour = "#22aa33"
        [[stroke]]
        path = [[15.0, 0.0], [16.0, 2.0], [17.0, 4.0]]
        colour = "#22aa33"
        [[stroke]]
        path = [[0.0, -35.0], [1.0, -33.0], [2.0, -31.0]]
        colour = "#22aa33"
        [[stroke]]
        path = [[-36.0, -2.0], [-33.0, 1.0], [-29.0, 2.0]]
        colour = "#22aa33"
    """)
    painting = paint(drawing_from_toml_text(text, source="hard.toml"), workers=1)
    first, high, never, last = painting.results
    assert first.status == last.status == "painted" and last.deviation_max < 2e-3
    assert high.status == OFF_PATH and high.ok and high.deviation_max > 2e-3
    assert "could not follow the path within 2 mm" in high.message and "robot.tau_max1 = 5 N m" in high.message
    assert never.status == "t_max" and not never.ok and "never reached the canvas" in never.message
    rows = painting.rows()
    assert [r["status"] for r in rows] == ["painted", OFF_PATH, "t_max", "painted"]


@needs_cc
def test_a_drawing_that_switches_the_approach_off_starts_each_stroke_in_front_of_it():
    from vangogh_codegen.painting import SpatialStrokeRunner, paint

    text = DRAWING.replace('extends = "s9-two-axis-curve"', 'extends = "s9-two-axis-curve"\n[control.approach]\n'
                           'enabled = false')
    painting = paint(drawing_from_toml_text(text, source="off.toml"), workers=1)
    p2, r2 = painting.planned[1], painting.results[1]
    sc = p2.stroke.scenario
    x0 = sc.get_si("canvas.x") - sc.get_si("brush.length") - SpatialStrokeRunner().standoff
    assert r2.ok and not SpatialStrokeRunner().uses_approach(sc)
    np.testing.assert_allclose(r2.arm[0, 2], [x0, *p2.path[0]], atol=1e-9)
