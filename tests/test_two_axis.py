"""The two-axis painting model (arm.kind = "spatial3", docs/MODEL.md 6): the path planner, the stroke.path
key, the path follower's equations on the generated kernels, and the preset s9-two-axis-curve against
every invariant of the 2-link model (energy balance, the hard point's constraint, V monotone, events on
their guards) and its stroke: a genuinely two-dimensional path followed within 2 mm."""

from __future__ import annotations

import numpy as np
import pytest

from vangogh_codegen import Scenario, ScenarioError, simulate
from vangogh_codegen.model.layout import PATH_POINTS, PATH_SEGMENTS, painting_layout
from vangogh_codegen.scenario.path import bezier_chain_eval, bezier_chain_points, path_parameters
from conftest import needs_cc
from test_simulation import check_energy_balance, check_events, check_invariants

PRESET = "s9-two-axis-curve"
S_CURVE = np.array([[-40 + 2.5 * k, 5 * np.sin(2 * np.pi * k / 8)] for k in range(9)]) / 100


# --- the planner -------------------------------------------------------------------------------------
def chain_derivatives(values, u, h=1e-6):
    return [(bezier_chain_eval(values, u + h) - bezier_chain_eval(values, u - h)) / (2 * h),
            (bezier_chain_eval(values, u + h) - 2 * bezier_chain_eval(values, u) + bezier_chain_eval(values, u - h))
            / h**2]


def test_the_chain_passes_through_the_points_and_is_c2():
    values = path_parameters(S_CURVE)
    assert len(values) == 2 * PATH_POINTS
    np.testing.assert_allclose(bezier_chain_eval(values, np.arange(9.0)), S_CURVE, atol=1e-15)
    for k in range(1, PATH_SEGMENTS):  # tangent and curvature continuous at every joint of two segments
        left = [d[0] for d in chain_derivatives(values, np.array([k - 1e-3]))]
        right = [d[0] for d in chain_derivatives(values, np.array([k + 1e-3]))]
        np.testing.assert_allclose(left[0], right[0], atol=2e-4)
        np.testing.assert_allclose(left[1], right[1], atol=2e-2)
    # natural ends: no curvature at the first point
    np.testing.assert_allclose(chain_derivatives(values, np.array([1e-3]))[1][0], 0.0, atol=2e-2)


def test_a_short_path_is_padded_straight_and_a_long_one_resampled():
    values = path_parameters(np.array([[0.0, 0.0], [0.1, 0.05]]))
    u = np.linspace(0, PATH_SEGMENTS, 41)
    p = bezier_chain_eval(values, u)
    np.testing.assert_allclose(p, np.outer(u, [0.1, 0.05]), atol=1e-15)  # a line at constant speed
    long = np.column_stack([np.linspace(0, 0.2, 40), 0.02 * np.sin(np.linspace(0, 3, 40))])
    B = bezier_chain_points(long)
    np.testing.assert_allclose(B[0], long[0]) and np.testing.assert_allclose(B[-1], long[-1])
    dense = bezier_chain_eval(path_parameters(long), np.linspace(0, PATH_SEGMENTS, 400))
    gap = np.min(np.linalg.norm(dense[:, None] - long[None], axis=2), axis=0)
    assert gap.max() < 1e-3  # the smoothed path stays within 1 mm of the polyline


def test_start_angles_put_the_tip_on_the_point():
    from vangogh_codegen import load_dynamics
    from vangogh_codegen.scenario.path import start_angles

    dyn = load_dynamics("centre_of_mass", "casadi", kind="spatial3")
    p = Scenario.preset(PRESET).arm_parameters()
    for point in ((0.30, -0.40, 0.0), (0.32, -0.25, 0.06), (0.28, -0.30, -0.08)):
        q = np.array(start_angles(*point, p[0], p[1]))
        np.testing.assert_allclose(dyn.fk(q, p), point, atol=1e-12)
        assert q[2] > 0
    with pytest.raises(ValueError, match=r"out of the arm's reach \(0.076 to 0.61 m"):
        start_angles(0.7, 0.0, 0.0, p[0], p[1])
    # the preset starts there: 2 cm in front of the canvas at the path's first point
    s = Scenario.preset(PRESET)
    x = s.get_si("canvas.x") - s.get_si("brush.length") - 0.02
    np.testing.assert_allclose(start_angles(x, -0.40, 0.0, p[0], p[1]), s.initial_state()[:3], atol=1e-12)


@pytest.mark.parametrize("path, says", [
    ([], "at least 2"),
    ([[1.0, 2.0]], "at least 2"),
    ([[0, 0], [1, "a"]], "point 1 is"),
    ([[0, 0], [0, 0]], "two consecutive points are equal"),
    ("not a list", "at least 2"),
])
def test_bad_paths_are_one_line_errors_naming_the_key(path, says):
    with pytest.raises(ScenarioError, match=r"stroke\.path = .* is not allowed: it must be a list of at least 2 "
                                            r"distinct \[y, z\] points \(cm\)") as exc:
        Scenario.preset(PRESET).with_overrides({"stroke.path": path})
    assert says in str(exc.value) and "\n" not in str(exc.value)


def test_the_spatial_kind_requires_its_keys_and_packs_the_planned_path():
    s = Scenario.preset(PRESET)
    L = painting_layout(s.model, "spatial3")
    P = s.hybrid_parameters()
    y = P[L.parameter("path_y0") : L.parameter("path_y0") + PATH_POINTS]
    z = P[L.parameter("path_z0") : L.parameter("path_z0") + PATH_POINTS]
    np.testing.assert_allclose(np.column_stack([y, z])[::3][: len(S_CURVE)], S_CURVE, atol=1e-12)
    with pytest.raises(ScenarioError, match=r'arm.kind = "spatial3" needs arm.Ix1 .* which is not set'):
        Scenario({"arm.kind": "spatial3"})
    spec = dict(s.spec)
    del spec["stroke.path"]
    with pytest.raises(ScenarioError, match=r'arm.kind = "spatial3" needs stroke.path .* which is not set'):
        Scenario(spec)


# --- the preset's run -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run():
    return simulate(Scenario.preset(PRESET), check=False)


def distance_to_path(r) -> np.ndarray:
    """The tip's distance to the planned path in the canvas plane, at every sample: the chain, and past
    its end the straight line along its end tangent (docs/MODEL.md 6)."""
    P = r.params
    values = [P[f"path_y{i}"] for i in range(PATH_POINTS)] + [P[f"path_z{i}"] for i in range(PATH_POINTS)]
    dense = bezier_chain_eval(values, np.linspace(0, PATH_SEGMENTS, 20001))
    end = dense[-1] - dense[-2]
    dense = np.vstack([dense, dense[-1] + np.outer(np.arange(1, 20001), end)])
    from scipy.spatial import cKDTree

    tip = np.column_stack([r.series["y"], r.series["z_tip"]])
    return cKDTree(dense).query(tip)[0]  # the nearest of points 12 um apart: within 6 um of the distance


@needs_cc
def test_s9_paints_a_two_dimensional_stroke_to_a_dry_brush(run):
    assert run.status == "dry", run.message
    contact = run.series["phase"] > 0
    y, z = run.series["y"][contact], run.series["z_tip"][contact]
    assert np.ptp(y) > 0.1 and np.ptp(z) > 0.05, (np.ptp(y), np.ptp(z))  # 20 cm up, 10 cm across
    # paint laid along the arc length: s_len is the length of the tip's path in the canvas plane
    arc = np.sum(np.hypot(np.diff(y), np.diff(z)))
    assert run.outputs["stroke_length_cm"] > 15
    np.testing.assert_allclose(run.series["s_len"][-1], arc, rtol=1e-3)


@needs_cc
def test_s9_follows_its_path_within_2_mm(run):
    contact = run.series["phase"] > 0
    d = distance_to_path(run)[contact]
    assert d.max() < 2e-3, d.max()
    # the controller's own cross-track error agrees with the independent distance
    assert np.abs(run.series["e_n"][contact]).max() < 2e-3


@needs_cc
def test_s9_keeps_every_invariant_of_the_two_link_model(run):
    s = run.series
    hard = check_invariants(run)
    assert hard.any(), "the stroke never reached the hard point"
    check_energy_balance(s, Scenario.preset(PRESET).get_si("sim.rtol"))
    assert check_events(run) == len(run.events) - 1


# --- the path follower's equations on the generated kernels (CasADi's saved functions) -----------------
def flow_case(seed: int, hard: bool):
    """(layout, P, y) at a random state near the preset's stroke: the speed and quality loops off (the
    along-path command is then 0), the torque limits out of reach (no saturation)."""
    from vangogh_codegen import load_dynamics

    s = Scenario.preset(PRESET)
    L = painting_layout(s.model, "spatial3")
    P = s.hybrid_parameters().copy()
    for name, value in (("spd_on", 0.0), ("q_on", 0.0), ("tau_max0", 1e6), ("tau_max1", 1e6), ("tau_max2", 1e6)):
        P[L.parameter(name)] = value
    rng = np.random.default_rng(seed)
    y = s.initial_state().copy()
    y[:3] += rng.uniform(-0.05, 0.05, 3)
    dq = rng.uniform(-0.3, 0.3, 3)
    if hard:  # on the hard point the rates are tangent to the canvas
        dyn = load_dynamics(s.model, "casadi", kind="spatial3")
        dq = dyn.impact_projection(y[:3], dq, s.arm_parameters())
    y[3:6] = dq
    y[L.state("V")] = 0.5 * P[L.parameter("V_max")]
    y[L.state("u")] = rng.uniform(0.5, 7.5)
    return s, L, P, y


@pytest.mark.parametrize("mode", ["spring", "snubber", "hard"])
def test_the_tips_in_plane_acceleration_is_the_commanded_one(mode):
    """(J ddq + Jdot dq)_(y, z) = kappa v_t^2 n - kp e_n n - kd v_n n with the along-path loop off, the
    tangent and normal from finite differences of the path's observed reference point; on the hard
    point the tip's x acceleration is 0 (A ddq + Adot dq = 0)."""
    from vangogh_codegen import load_dynamics
    from vangogh_codegen.runtime.dynamics import painting_functions

    for seed in range(4):
        s, L, P, y = flow_case(seed, mode == "hard")
        fns = painting_functions(s.model, "spatial3")
        flow = np.asarray(fns[L.kernel("flow", mode)](y, P)).ravel()
        obs = lambda yy: dict(zip(L.observable_names, np.asarray(fns[L.kernel("observe", mode)](yy, P)).ravel()))  # noqa: E731
        o = obs(y)
        h = 1e-6
        du = np.zeros_like(y)
        du[L.state("u")] = h
        o_plus, o_minus = obs(y + du), obs(y - du)
        t = np.array([o_plus["path_y"] - o_minus["path_y"], o_plus["path_z"] - o_minus["path_z"]])
        t /= np.linalg.norm(t)
        n = np.array([-t[1], t[0]])
        v = np.array([o["dy"], o["dz_tip"]])
        kp, kd = P[L.parameter("path_kp")], P[L.parameter("path_kd")]
        a_n = o["kappa"] * (v @ t) ** 2 - kp * o["e_n"] - kd * (v @ n)
        dyn = load_dynamics(s.model, "casadi", kind="spatial3")
        p = s.arm_parameters()
        acc = dyn.J(y[:3], p) @ flow[3:6] + dyn.Jdot(y[:3], y[3:6], p) @ y[3:6]
        scale = np.abs(a_n) + kp * 1e-3
        np.testing.assert_allclose(acc[1:], a_n * n, rtol=0, atol=1e-8 * scale)
        if mode == "hard":
            assert abs(acc[0]) < 1e-9 * scale


@pytest.mark.parametrize("mode", ["approach", "spring", "snubber", "hard"])
def test_the_flow_books_every_joule(mode):
    """d/dt (E_kin + E_pot + E_spring) along the flow = the torques' power - damping - snubber damper -
    friction (the energy states' rates), the stored energy from the observables at y +- h f."""
    from vangogh_codegen.runtime.dynamics import painting_functions

    for seed in range(4):
        s, L, P, y = flow_case(10 + seed, mode == "hard")
        fns = painting_functions(s.model, "spatial3")
        f = np.asarray(fns[L.kernel("flow", mode)](y, P)).ravel()

        def stored(yy):
            o = dict(zip(L.observable_names, np.asarray(fns[L.kernel("observe", mode)](yy, P)).ravel()))
            return o["E_kin"] + o["E_pot"] + o["E_spring"]

        h = 1e-7
        dE = (stored(y + h * f) - stored(y - h * f)) / (2 * h)
        booked = f[L.state("W_tau")] - f[L.state("E_damp")] - f[L.state("E_snub")] - f[L.state("E_fric")]
        scale = abs(f[L.state("W_tau")]) + abs(f[L.state("E_damp")]) + 1e-3
        assert abs(dE - booked) < 1e-6 * scale, (dE, booked)


def test_layout_doc_gives_the_two_axis_layout_its_own_tables():
    """generated/LAYOUT.md: the thesis's arm's tables first (as before), then spatial3's own, each with the
    counts of its layout (codegen/layout_doc.py; test_generated checks the file is fresh)."""
    from vangogh_codegen.codegen.layout_doc import render
    from vangogh_codegen.model import painting_layout

    planar, spatial = (painting_layout("point_mass", k) for k in ("planar2", "spatial3"))
    text = render([planar, spatial])
    head, sep, tail = text.partition("# Arm kind `spatial3`")
    assert sep and f"## Parameters P ({len(planar.parameters)} entries, SI)" in head
    assert "vg_pms3_painting" not in head and "vg_pm2_painting" in head
    assert f"## Parameters P ({len(spatial.parameters)} entries, SI)" in tail and "vg_pms3_painting" in tail
    assert f"## State y ({len(spatial.states)} entries)" in tail and "| `path_z24` |" in tail
