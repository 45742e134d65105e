"""The tilted brush on a third joint (arm kind planar3, docs/MODEL.md 5): its observables and flows at
fixed states against the geometry written out here independently (numpy, finite differences), the
hard point's constraint row, the energy rates, the limit case of a rigidly held perpendicular brush
against the thesis's 2-link stroke, the s8 preset, and bad input."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.scenario import ScenarioError
from conftest import needs_cc

pytestmark = needs_cc

DP = ctypes.POINTER(ctypes.c_double)


def s8() -> Scenario:
    return Scenario.preset("s8-tilted-brush")


def kernel(L, what: str, mode: str | None, y: np.ndarray, P: np.ndarray, n: int) -> np.ndarray:
    from vangogh_codegen.runtime.library import c_library

    out = np.zeros(n)
    y, P = np.ascontiguousarray(y, dtype=float), np.ascontiguousarray(P, dtype=float)
    getattr(c_library(), L.kernel(what, mode))(y.ctypes.data_as(DP), P.ctypes.data_as(DP), out.ctypes.data_as(DP))
    return out


# --- the geometry, written out independently ------------------------------------------------------
def holder(q, p):
    """(x_H, y_H, theta) of the 3-link arm: the tip of link 3 and its absolute angle."""
    th = np.cumsum(q)
    L = np.array([p["L1"], p["L2"], p["L3"]])
    return float(L @ np.cos(th)), float(L @ np.sin(th)), float(th[-1])


def deformation(q, p):
    """The axial compression: the brush length minus the holder's distance to the canvas along the axis."""
    x, _, th = holder(q, p)
    return p["L_b"] - (p["x_c"] - x) / math.cos(th)


def contact_y(q, p):
    """Where the brush axis meets the canvas plane x = x_c."""
    x, y, th = holder(q, p)
    return y + (p["x_c"] - x) * math.tan(th)


def along(f, q, dq, h=1e-6):
    """d/dt f(q(t)) along dq (central difference)."""
    return (f(q + h * dq) - f(q - h * dq)) / (2 * h)


def states(L, P, mode_delta, seed, count=5):
    """Random states of the s8 arm near its painting pose whose deformation lies in the given range."""
    rng = np.random.default_rng(seed)
    p = dict(zip(L.parameter_names, P))
    out = []
    while len(out) < count:
        q = np.radians([-75, 30, 75]) + rng.uniform(-0.3, 0.3, 3)
        # move q1 until the deformation is in range (the canvas is at x_c): pick the canvas instead
        d = rng.uniform(*mode_delta)
        x, _, th = holder(q, p)
        x_c = x + (p["L_b"] - d) * math.cos(th)
        y = np.zeros(len(L.states))
        y[:3], y[3:6] = q, rng.uniform(-1, 1, 3)
        y[L.state("V")] = rng.uniform(0.2, 1) * p["V_max"]
        y[L.state("s_len")] = rng.uniform(0, 0.2)
        for name in ("I_def", "I_spd", "I_q", "f_def", "f_spd", "f_q", "I_ang"):
            y[L.state(name)] = rng.uniform(-1e-3, 1e-3)
        Pm = P.copy()
        Pm[L.parameter("x_c")] = x_c
        out.append((y, Pm))
    return out


@pytest.fixture(scope="module")
def setup():
    sc = s8()
    return sc.layout, sc.hybrid_parameters()


def test_observables_are_the_geometry_written_out(setup):
    L, P0 = setup
    for y, P in states(L, P0, (0.001, 0.02), seed=3):
        p = dict(zip(L.parameter_names, P))
        q, dq = y[:3], y[3:6]
        obs = dict(zip(L.observable_names, kernel(L, "observe", "spring", y, P, len(L.observables))))
        x, yH, th = holder(q, p)
        d = deformation(q, p)
        assert obs["x"] == pytest.approx(x, abs=1e-13) and obs["y"] == pytest.approx(yH, abs=1e-13)
        assert obs["theta"] == pytest.approx(th, abs=1e-13)
        assert obs["deformation"] == pytest.approx(d, abs=1e-13)
        assert obs["y_contact"] == pytest.approx(contact_y(q, p), abs=1e-13)
        # the painting speed is the contact point's, and the deformation rate is d(delta)/dt
        assert obs["dy"] == pytest.approx(along(lambda qq: contact_y(qq, p), q, dq), abs=1e-8)
        assert obs["F_spring"] == pytest.approx(p["k1"] * d, rel=1e-12)
        z = p["z_min"] + (p["z_max"] - p["z_min"]) * d / p["L_b"]  # (3.28)-(3.29), g_hard = 0
        assert obs["z"] == pytest.approx(z, rel=1e-12)
        assert obs["stroke_width"] == pytest.approx(p["b_w"] * z, rel=1e-12)
        assert obs["theta_d"] == pytest.approx(p["theta_b"] + p["theta_rate"] * y[L.state("s_len")], abs=1e-15)
        assert obs["E_spring"] == pytest.approx(p["k1"] * d**2 / 2, rel=1e-12)


def test_energy_rates_close_with_the_gradient_forces(setup):
    """In the snubber mode, d/dt (E_kin + E_pot + E_spring) along the flow (a central difference of the
    observed energies at y -+ h dy/dt) equals the torques' power minus the damping, snubber-damper and
    friction losses the flow books: the brush's force is the gradient of its energy and friction's
    power is -sigma v_y^2 at the contact point (a force anywhere else would break this)."""
    L, P0 = setup
    i_e = [L.observable(n) for n in ("E_kin", "E_pot", "E_spring")]
    for y, P in states(L, P0, (0.026, 0.038), seed=5):
        f = kernel(L, "flow", "snubber", y, P, len(L.states))
        h = 1e-6

        def energy(yy):
            return kernel(L, "observe", "snubber", yy, P, len(L.observables))[i_e].sum()

        dE = (energy(y + h * f) - energy(y - h * f)) / (2 * h)
        s = {n: f[L.state(n)] for n in ("W_tau", "E_damp", "E_snub", "E_fric")}
        want = s["W_tau"] - s["E_damp"] - s["E_snub"] - s["E_fric"]
        assert dE == pytest.approx(want, rel=1e-6, abs=1e-9 * (abs(s["W_tau"]) + s["E_fric"] + s["E_snub"])), s


def test_hard_mode_holds_the_axial_deformation(setup):
    """The hard mode's ddq keeps d^2 delta/dt^2 = 0 (A ddq + Adot dq = 0 with A = d(delta)/dq): the
    second difference of delta along q + dq t + ddq t^2/2, against its size without the constraint."""
    L, P0 = setup
    for y, P in states(L, P0, (0.039, 0.0399), seed=7):
        p = dict(zip(L.parameter_names, P))
        q, dq = y[:3], y[3:6]
        ddq = kernel(L, "flow", "hard", y, P, len(L.states))[3:6]
        # the second difference's truncation error (h^2 / 12 of the 4th derivative, large where the light
        # wrist's ddq is) is removed by Richardson extrapolation over h and h / 2; rounding is eps delta / h^2
        h = 1e-4

        def second(acc, h):
            path = [q + dq * t + acc * t * t / 2 for t in (-h, 0.0, h)]
            return (deformation(path[0], p) - 2 * deformation(path[1], p) + deformation(path[2], p)) / h**2

        def extrapolated(acc):
            return (4 * second(acc, h / 2) - second(acc, h)) / 3

        scale = abs(extrapolated(np.zeros(3))) + 1e-3
        assert abs(extrapolated(ddq)) < 1e-5 * scale + 5e-7, (extrapolated(ddq), scale)


def test_the_impact_leaves_the_velocity_tangent_to_the_hard_point(setup):
    L, P0 = setup
    for y, P in states(L, P0, (0.0399, 0.04), seed=9):
        p = dict(zip(L.parameter_names, P))
        q = y[:3]
        out = kernel(L, "reset", "impact", y, P, len(L.states))
        grad = np.array([along(lambda qq: deformation(qq, p), q, e) for e in np.eye(3)])
        assert abs(grad @ out[3:6]) < 1e-7 * np.abs(grad).sum() * np.abs(y[3:6]).max()
        assert np.array_equal(out[:3], q)


@pytest.mark.parametrize("mode, band", [("approach", (-0.05, -0.01)), ("spring", (0.001, 0.02)),
                                        ("snubber", (0.026, 0.038)), ("hard", (0.039, 0.0399))])
def test_the_wrist_linearises_the_brush_angle(setup, mode, band):
    """Exact feedback linearisation through joint 3: in every mode (on the hard point with its
    constraint) theta'' = q1'' + q2'' + q3'' of the flow is the brush-angle PID's command written out
    here, kp (theta_d - theta) + ki I_ang - kd theta', wherever neither the command nor tau3 saturates
    (the states are drawn so; the count is asserted)."""
    L, P0 = setup
    checked = 0
    for y, P in states(L, P0, band, seed=11, count=6):
        p = dict(zip(L.parameter_names, P))
        q, dq = y[:3], y[3:6]
        theta_d = p["theta_b"] + p["theta_rate"] * y[L.state("s_len")]
        u = p["ang_kp"] * (theta_d - q.sum()) + p["ang_ki"] * y[L.state("I_ang")] - p["ang_kd"] * dq.sum()
        tau3 = kernel(L, "observe", mode, y, P, len(L.observables))[L.observable("tau3")]
        if abs(u) >= p["ang_umax"] or abs(tau3) >= p["tau_max3"]:
            continue
        ddq = kernel(L, "flow", mode, y, P, len(L.states))[3:6]
        assert ddq.sum() == pytest.approx(u, rel=1e-9, abs=1e-9 * np.abs(ddq).max()), (mode, ddq, u)
        checked += 1
    assert checked >= 3, f"only {checked} unsaturated states in {mode}"


# --- runs ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def s8_run():
    return simulate(s8(), check=False)


def test_s8_paints_to_a_dry_brush_at_its_angle(s8_run):
    r = s8_run
    assert r.status == "dry", r.message
    assert r.kind == "planar3" and r.reached_hard_point
    s = r.series
    assert np.abs(s["tau3"]).max() <= r.params["tau_max3"] + 1e-12
    # the brush starts at its angle; the quality loop holds phi (S6's setpoint 0.5 mL/cm)
    assert np.degrees(s["theta"][0]) == pytest.approx(30.0, abs=1e-9)
    assert r.outputs["paint_quality_mL_per_cm"] == pytest.approx(0.5, rel=0.01)
    # the wrist holds the brush at its angle over the whole stroke: within 0.1 deg (measured 0.024 deg, at
    # the hard point's impact, which jumps the rates; with a joint-space wrist servo instead of the exact
    # linearisation it swung between 10 and 45 deg)
    assert np.abs(np.degrees(s["theta"]) - 30.0).max() < 0.1


def test_a_rigidly_held_perpendicular_brush_is_the_thesis_arm():
    """The limit case (issue 15.1): at angle 0, with a short light wrist (1 cm, 1 g) held by the angle loop
    and the canvas moved out by the wrist's length, the 3-link model paints s6's stroke: the same event
    sequence, the angle within 0.1 deg (measured 0.03), every output within 0.5 % of the 2-link model's
    (measured at most 0.19 %, the first contact's time: the wrist's gram is the difference) and the
    quality's spread, a statistic of phi's 1 % ripple, within 2 % (measured 0.8 %)."""
    two = simulate(Scenario.preset("s6-quality-control"))
    sc = s8()
    L3, m3 = 0.01, 1e-3
    three = simulate(sc.with_overrides({
        "brush.angle": 0.0, "robot.q3": -(sc.get("robot.q1") + sc.get("robot.q2")),
        "arm.L3": L3, "arm.m3": m3, "arm.I3": m3 * L3**2 / 12, "canvas.x": sc.get("canvas.x") + L3}))
    assert three.status == two.status == "dry"
    assert [e.phase for e in three.events] == [e.phase for e in two.events]
    assert np.abs(np.degrees(three.series["theta"])).max() < 0.1
    compared = [k for k, v in two.outputs.items() if isinstance(v, float)]
    assert len(compared) >= 10
    for k in compared:
        assert three.outputs[k] == pytest.approx(two.outputs[k], rel=2e-2 if k == "paint_quality_cv" else 5e-3), k


def test_the_tilt_study_widens_the_stroke(capsys):
    """studies/tilt.py, docs/MODEL.md's angle sweep: the wrist holds each angle (within 0.1 deg), and with
    the quality loop off a tilted brush paints a wider stroke (the axial compression p / cos(theta))."""
    from vangogh_codegen.studies import tilt

    assert tilt.main(["--angles", "0,45"]) == 0
    rows = [r.split("|")[1:-1] for r in capsys.readouterr().out.strip().splitlines()[2:]]
    assert [r[0].strip() for r in rows] == ["0", "0 (quality off)", "45", "45 (quality off)"]
    assert all(r[1].strip() == "dry" and float(r[-1]) < 0.1 for r in rows)
    width = {r[0].strip(): float(r[5]) for r in rows}
    assert width["45 (quality off)"] > width["0 (quality off)"] * 1.005


# --- bad input ------------------------------------------------------------------------------------
def test_an_angle_out_of_its_range_names_the_key():
    with pytest.raises(ScenarioError) as exc:
        s8().with_overrides({"brush.angle": 75.0})
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("brush.angle = 75 deg is not allowed") and "60" in msg


@pytest.mark.parametrize("missing", ["arm.L3", "arm.m3", "arm.I3", "robot.q3", "robot.tau_max3"])
def test_a_3_link_scenario_without_a_link_3_parameter_names_it(missing):
    spec = {k: v for k, v in s8().spec.items() if k != missing}
    with pytest.raises(ScenarioError) as exc:
        Scenario(spec)
    msg = str(exc.value)
    assert "\n" not in msg and f"needs {missing} " in msg and 'arm.kind = "planar3"' in msg


def test_the_cli_refuses_a_3_link_preset_without_link_3_parameters(capsys):
    from vangogh_codegen.cli import main

    code = main(["simulate", "--preset", "s6-quality-control", "--set", "arm.kind=planar3"])
    err = capsys.readouterr().err.strip()
    assert code != 0 and len(err.splitlines()) == 1 and "arm.L3" in err, err
