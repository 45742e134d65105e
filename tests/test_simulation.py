"""The hybrid painting simulation on the generated kernels: invariants, events, energy, presets.

The integrator itself is checked against closed-form hybrid systems in test_hybrid_core.py (one-sided
spring-damper pressed by a constant force, viscous sliding decay, bouncing, event localisation).
"""

from __future__ import annotations

import numpy as np
import pytest

from vangogh_codegen.results import OUTPUT_KEYS

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.runtime.errors import SimulationError
from conftest import needs_cc, random_overrides

pytestmark = needs_cc

PRESETS = ["s1", "s2", "s2-k2-0.6", "s2-one-sided", "s3-eta-0.3", "s3-eta-0.4", "s4-deformation-control", "s5-speed-control",
           "s6-quality-control"]
#: overrides no preset uses, to keep the invariants honest off the calibrated points
VARIANTS = [
    ("s2", {"arm.model": "point_mass", "robot.tau1": 4.33, "robot.tau2": 1.5}),
    ("s2", {"brush.type": "soft", "canvas.eta": 0.5}),
    ("s1", {"robot.tau1": 4.7, "robot.damping": 0.95}),
    ("s5-speed-control", {"brush.size": "medium", "canvas.mu": 0.4}),
    ("s6-quality-control", {"brush.type": "medium"}),
]


def run(name: str, overrides: dict | None = None):
    scenario = Scenario.preset(name)
    if overrides:
        scenario = scenario.with_overrides(overrides)
    return simulate(scenario, check=False)


#: the presets of the other arm kinds (arm.kind), under the same invariants
KIND_PRESETS = ["s8-tilted-brush"]


def cases():
    return [pytest.param(n, None, id=n) for n in (*PRESETS, *KIND_PRESETS)] + [
        pytest.param(n, o, id=f"{n}+{','.join(f'{k}={v}' for k, v in o.items())}") for n, o in VARIANTS
    ]


@pytest.fixture(scope="module")
def results():
    cache: dict = {}

    def get(name, overrides=None):
        key = (name, tuple(sorted((overrides or {}).items())))
        if key not in cache:
            cache[key] = run(name, overrides)
        return cache[key]

    return get


def check_invariants(r, ctx=None) -> np.ndarray:
    """Paint only decreases and stays >= 0, the deformation stops at the hard point, the tip stays on
    it in mode hard, and the outputs are finite or None; returns the hard-mode mask."""
    s, P = r.series, r.params
    assert np.all(s["V"] >= 0.0), ctx
    assert np.all(np.diff(s["V"]) <= 1e-18), ("paint volume increased", ctx)
    delta_hard = P["L_b"] - P["h"]
    assert s["deformation"].max() <= delta_hard + 1e-9, ctx
    hard = s["phase"] == 3
    if hard.any():  # the constraint holds: the deformation stays at the hard point (the tip's x on the
        # thesis's arm, x = x_c - L_b + delta_hard)
        assert np.abs(s["deformation"][hard] - delta_hard).max() < 1e-9, ctx
    # outputs are finite numbers (no NaN in the table)
    for k in OUTPUT_KEYS:
        v = r.outputs[k]
        assert v is None or isinstance(v, bool) or np.isfinite(v), (k, ctx)
    assert r.outputs["events"] == r.to_json_dict()["events"], ctx  # as simulate --json prints them
    return hard


#: The energy balance's limit as a share of the run's rtol. The energy terms (W_tau, E_damp, E_snub,
#: E_fric) are states integrated by the same error-controlled embedded RK step as the arm, so the balance
#: closes to the integrator's accuracy, not to rounding: at rtol = 1e-7 the largest measured residual is
#: 4.0e-9 of the energy scale over the presets and variants (0.04 rtol, s1) and 8.8e-9 over the seeded
#: random scenarios (0.09 rtol). The limit 0.5 rtol is 12x resp. 6x those. It stays below the smallest thing it must see: the smallest
#: impact loss of a preset is 8.4e-7 J = 1.7e-7 of s1's scale (the 0.5 rtol limit is 5e-8), and the
#: 1.6 uJ jump of a snubber engaging at 1.01 a is 6e-7 of s2's scale.
ENERGY_RTOL_SHARE = 0.5


def energy_residual(s) -> tuple[np.ndarray, float]:
    """(W_tau - stored - dissipated over the run, the run's energy scale)."""
    stored = (s["E_kin"] + s["E_pot"] + s["E_spring"]) - (s["E_kin"][0] + s["E_pot"][0] + s["E_spring"][0])
    dissipated = s["E_damp"] + s["E_snub"] + s["E_fric"] + s["E_impact"]
    scale = float(np.abs(s["W_tau"]).max() + np.abs(dissipated).max())
    return s["W_tau"] - stored - dissipated, scale


def check_energy_balance(s, rtol: float, ctx=None) -> None:
    """Work of the joint torques = change of kinetic, gravity and spring energy + energy dissipated by
    joint damping, the snubber's damper, friction and the impact, to ENERGY_RTOL_SHARE * rtol."""
    residual, scale = energy_residual(s)
    assert np.abs(residual).max() < ENERGY_RTOL_SHARE * rtol * scale, (np.abs(residual).max() / scale, ctx)


def scenario_of(name: str, overrides: dict | None = None) -> Scenario:
    return Scenario.preset(name).with_overrides(overrides or {})


def impacts(r):
    """The (event, sample before, sample after) of every impact onto the hard point (snubber -> hard)."""
    s, out = r.series, []
    for ev in r.events:
        if (ev.from_phase, ev.phase) == ("snubber", "hard"):
            at = np.flatnonzero(s["t"] == ev.t)
            assert at.size == 2, f"impact {ev}: samples {at} (one in each phase expected)"
            out.append((ev, at[0], at[1]))
    return out


def check_impact_losses(r, scenario: Scenario, ctx=None) -> int:
    """At every impact the booked loss (the jump of E_impact, and of E_kin) is the kinetic energy of the
    velocity change, 1/2 (dq- - dq+)^T M(q) (dq- - dq+): the M-weighted projection of dq onto A dq = 0
    is M-orthogonal, so T- = T+ + that (Pythagoras in the M metric; thesis 3.16 with e = 0). M comes
    from the compiled arm kernels at the sampled q, dq- and dq+ from the samples around the event."""
    from vangogh_codegen import load_dynamics

    s = r.series
    links = scenario.layout.links
    dyn = load_dynamics(scenario.model, "c", links)
    p = scenario.arm_parameters()
    found = impacts(r)
    qs, dqs = [f"q{k}" for k in range(1, links + 1)], [f"dq{k}" for k in range(1, links + 1)]
    for ev, i, j in found:
        q = np.array([s[n][i] for n in qs])
        # the impact keeps q; entering hard, one Newton step puts x(q) on x_hard, a rounding-size move
        # (measured <= 7e-15 rad) as the event is located on the guard to event_tol
        assert np.abs(q - [s[n][j] for n in qs]).max() <= 1e-13, (ev, "the impact moved q")
        dq_minus = np.array([s[n][i] for n in dqs])
        dq_plus = np.array([s[n][j] for n in dqs])
        jump = dq_minus - dq_plus
        loss = 0.5 * jump @ dyn.M(q, p) @ jump
        # the velocity after the impact is tangent to the canvas (A dq+ = 0, to rounding of |A| |dq-|);
        # the thesis's arm's A is the arm kernel J[0, :] (the tilted brush's, d(delta)/dq: test_tilted.py)
        if scenario.kind == "planar2":
            A = dyn.A(q, p).ravel()
            assert abs(A @ dq_plus) <= 1e-12 * np.abs(A).sum() * np.abs(dq_minus).max(), (ev, ctx)
        assert loss > 0, (ev, ctx)
        booked = s["E_impact"][j] - s["E_impact"][i]
        kinetic = s["E_kin"][i] - s["E_kin"][j]
        # both sides are differences of O(E_kin) numbers: rounding (measured <= 1.2e-15 of E_kin; the
        # limit 1e-13 is ~80x that and 1e-9 of the smallest loss/E_kin ratio, 3e-3)
        for got in (booked, kinetic):
            assert abs(got - loss) <= 1e-13 * s["E_kin"][i], (ev, got, loss, ctx)
    return len(found)


@pytest.mark.parametrize("name, overrides", cases())
def test_invariants(results, name, overrides):
    r = results(name, overrides)
    # s2-k2-0.6 loses contact (thesis 5.1.2), and the arm, free again, swings into the singularity
    assert r.status in (("dry", "t_max", "singular") if name == "s2-k2-0.6" else ("dry", "t_max")), r.message
    hard = check_invariants(r)
    if r.params["hard_held"] == 0:  # a one-sided hard point only pushes; a held one may pull
        assert np.all(r.series["lambda_"][hard] >= -1e-9)


#: the cases whose arm never reaches the canvas: their only event is the start
UNREACHED = {("s2", (("arm.model", "point_mass"), ("robot.tau1", 4.33), ("robot.tau2", 1.5)))}


def check_events(r) -> int:
    """Events in time order, each from the phase the previous one entered, each sample at an event on
    its guard's surface; returns how many events after the start were checked (all of them)."""
    s, P = r.series, r.params
    delta_hard = P["L_b"] - P["h"]
    times = [e.t for e in r.events]
    assert times == sorted(times)
    checked = 0
    for prev, ev in zip(r.events, r.events[1:]):
        assert ev.from_phase == prev.phase, (prev, ev)
        # the samples at the event time, the last one in the new phase, sit on the guard surface
        at = np.flatnonzero(np.isclose(s["t"], ev.t, rtol=0, atol=1e-15))
        assert at.size, f"no sample at event {ev}"
        i = at[-1]
        d = s["deformation"][i]
        pair = (prev.phase, ev.phase)
        if pair in (("approach", "spring"), ("spring", "approach")):
            assert abs(d) < 1e-9, (ev, d)
        elif pair in (("spring", "snubber"), ("snubber", "spring")):
            assert abs(d - P["a"]) < 1e-9, (ev, d)
        elif pair == ("snubber", "hard"):
            assert abs(d - delta_hard) < 1e-9, (ev, d)
        elif pair == ("hard", "snubber"):
            # leaves the hard point where lambda crosses 0 (the sample before the switch, in hard):
            # measured 1.6e-13 N (located to event_tol); 1e-9 N is 1e-8 of lambda's peak (0.12 N)
            assert abs(d - delta_hard) < 1e-9 and abs(s["lambda_"][at[0]]) < 1e-9, (ev, s["lambda_"][at[0]])
        elif ev.phase == "dry":
            assert abs(s["V"][i]) < 1e-9 * P["V_max"], (ev, s["V"][i])
        elif ev.phase == "singular":  # the guard sing_eps^2 - sin(q2)^2 crosses 0 (located to event_tol)
            assert abs(abs(np.sin(s["q2"][i])) - P["sing_eps"]) < 1e-9, (ev, s["q2"][i])
        else:
            pytest.fail(f"an event this test does not check: {prev.phase} -> {ev.phase}")
        checked += 1
    return checked


@pytest.mark.parametrize("name, overrides", cases())
def test_events_are_located_and_ordered(results, name, overrides):
    r = results(name, overrides)
    checked = check_events(r)
    # every event after the start was checked; only an arm that never reaches the canvas has none
    assert checked == len(r.events) - 1
    key = (name, tuple(sorted((overrides or {}).items())))
    assert (checked == 0) == (key in UNREACHED), (checked, r.status)


@pytest.mark.parametrize("name, overrides", cases())
def test_energy_balance(results, name, overrides):
    check_energy_balance(results(name, overrides).series, scenario_of(name, overrides).get_si("sim.rtol"))


@pytest.mark.parametrize("name, overrides", cases())
def test_impact_loss_is_the_kinetic_energy_of_the_velocity_jump(results, name, overrides):
    r = results(name, overrides)
    n = check_impact_losses(r, scenario_of(name, overrides))
    # the runs that reach the hard point hit it (an impact each), the others book no loss
    assert (n > 0) == r.reached_hard_point, (n, r.reached_hard_point)
    if n == 0:
        assert np.all(r.series["E_impact"] == 0.0)


def test_impact_cases_cover_impacts(results):
    """The impact check above runs on cases with impacts: the thesis's s1, s2 (and its one-sided twin) and
    the three controller runs reach the hard point (5.1.1, 5.2, 5.3); s2 with k2 = 0.6 does not (5.1.2)."""
    with_impact = [n for n in PRESETS if impacts(results(n))]
    assert "s2-k2-0.6" not in with_impact
    assert {"s1", "s2", "s2-one-sided", "s4-deformation-control", "s5-speed-control",
            "s6-quality-control"} <= set(with_impact)


def _peak_approach_speed(r) -> float:
    s = r.series
    before = s["phase"] == 0
    first_contact = next(e.t for e in r.events if e.phase == "spring")
    mask = before & (s["t"] <= first_contact)
    return float(np.hypot(s["dx"][mask], s["dy"][mask]).max())


def test_s1_approaches_faster_than_s2(results):
    assert _peak_approach_speed(results("s1")) > 1.2 * _peak_approach_speed(results("s2"))


def test_s2_reaches_the_hard_point_and_paints_its_calibrated_stroke(results):
    """s2 reaches the hard point (thesis 5.1.2) and paints the calibrated stroke: the golden value
    (tests/golden/presets.json) to 1e-8 relative. The tolerance is the integrator's: s2's outputs at
    rtol 1e-7 and 1e-9 differ by 1.1e-9 (measured), so a change of rounding (compiler, CPU) stays
    inside it while any change of the model moves the stroke far more (the thesis's own 25.00 cm and
    the deviation are the report's business: tests/test_reproduce.py)."""
    import json
    from pathlib import Path

    golden = json.loads((Path(__file__).parent / "golden" / "presets.json").read_text())["s2"]["outputs"]
    r = results("s2")
    assert r.ok and r.reached_hard_point
    assert r.outputs["stroke_length_cm"] == pytest.approx(float(golden["stroke_length_cm"]), rel=1e-8)


def test_stiffer_snubber_k2_0_6_does_not_reach_the_hard_point(results):
    r = results("s2-k2-0.6")
    assert not r.reached_hard_point


def test_stroke_length_falls_as_eta_rises(results):
    lengths = [results(n).outputs["stroke_length_cm"] for n in ("s2", "s3-eta-0.3", "s3-eta-0.4")]
    assert lengths[0] > lengths[1] > lengths[2]


def test_unreachable_canvas_raises_with_the_partial_result():
    scenario = Scenario.preset("s2").with_overrides({"robot.tau1": 1.0, "robot.tau2": 1.0, "sim.t_max": 1.0})
    with pytest.raises(SimulationError, match="never reached the canvas") as info:
        simulate(scenario)
    partial = info.value.result
    assert partial is not None and partial.status == "t_max"
    assert partial.series["t"][-1] == pytest.approx(1.0)
    assert partial.outputs["stroke_length_cm"] == 0.0


def test_singular_configuration_ends_the_run_plainly():
    scenario = Scenario.preset("s2").with_overrides({"robot.tau1": 5.0, "robot.tau2": 5.0})
    with pytest.raises(SimulationError, match="singular configuration") as info:
        simulate(scenario)
    partial = info.value.result
    assert partial.status == "singular" and partial.events[-1].phase == "singular"
    # the run stops on the guard |sin q2| = sing_eps (0.05), located to the event tolerance
    assert abs(np.sin(partial.series["q2"][-1])) == pytest.approx(0.05, abs=1e-9)
    assert partial.outputs["stroke_length_cm"] > 0  # what was painted until then is kept


def test_point_mass_arm_reports_the_unreached_canvas(results):
    r = results("s2", {"arm.model": "point_mass", "robot.tau1": 4.33, "robot.tau2": 1.5})
    assert r.status == "t_max" and "never reached the canvas" in r.message
    assert r.to_json_dict()["reached_hard_point"] is False


#: The trapezoid rule on the 1 ms samples against the integrated s_len / area / V states: measured
#: <= 4.8e-5 relative over the presets (s1); the limit is 10x that.
TRAPEZOID_RTOL = 5e-4


#: the presets that paint until the brush is dry (s2 with k2 = 0.6 loses contact and ends singular)
DRY_PRESETS = [n for n in PRESETS if n != "s2-k2-0.6"]


@pytest.mark.parametrize("name", DRY_PRESETS)
def test_outputs_from_the_series_and_events(results, name):
    """Table 4.6's outputs rebuilt here from the samples and the events (not through results/outputs.py):
    the stroke length and area as trapezoid integrals of |v_y| and s_w |v_y| over the contact samples,
    the painted volume as the integral of Vdot, and the event times."""
    r = results(name)
    s, o, ev = r.series, r.outputs, r.to_json_dict()["events"]
    phases = [e["phase"] for e in ev]
    assert phases[0] == "approach" and phases[1] == "spring" and phases[-1] == "dry", phases
    first = {}
    for e in ev:
        first.setdefault(e["phase"], e["t"])
    contact = np.isin(r.phase_names(), ["spring", "snubber", "hard"])
    vy = np.where(contact, np.abs(s["dy"]), 0.0)
    length_cm = np.trapezoid(vy, s["t"]) * 100.0
    area_cm2 = np.trapezoid(vy * s["stroke_width"], s["t"]) * 1e4
    used = np.trapezoid(s["Vdot"], s["t"])
    V_max_mL = r.V_max * 1e6
    assert o["total_time_s"] == s["t"][-1] - s["t"][0] == first["dry"]
    assert o["t_contact_s"] == first["spring"] and o["t_dry_s"] == first["dry"]
    assert o["t_hard_point_s"] == first.get("hard") and o["reached_hard_point"] == ("hard" in first)
    assert o["stroke_length_cm"] == pytest.approx(length_cm, rel=TRAPEZOID_RTOL)
    assert o["paint_area_cm2"] == pytest.approx(area_cm2, rel=TRAPEZOID_RTOL)
    assert used == pytest.approx(r.V_max, rel=TRAPEZOID_RTOL) and s["V"][-1] == 0.0  # dry: all paint used
    # the derived columns, to rounding
    assert o["average_painting_speed_cm_s"] == pytest.approx(o["stroke_length_cm"] / o["total_time_s"], rel=1e-14)
    assert o["paint_consumption_cm2_per_mL"] == pytest.approx(o["paint_area_cm2"] / V_max_mL, rel=1e-14)
    assert o["paint_quality_mL_per_cm"] == pytest.approx(V_max_mL / o["stroke_length_cm"], rel=1e-14)


def test_invariants_hold_on_random_scenarios():
    """Seeded random overrides across the thesis's ranges: the run ends dry, at t_max or at the
    singularity guard (never in an integrator error), and the invariants, the energy balance and the
    impact losses hold; the outputs are finite or None."""
    import random

    from vangogh_codegen.scenario import ScenarioError

    rng = random.Random(2026)
    choices = random_overrides(rng)
    outcomes, checked_impacts, invalid = [], 0, 0
    for _ in range(80):
        overrides = {k: f() for k, f in choices.items() if rng.random() < 0.35}
        try:
            scenario = Scenario.preset(rng.choice(PRESETS)).with_overrides(overrides)
        except ScenarioError:
            invalid += 1
            continue
        r = simulate(scenario, check=False)
        outcomes.append(r.status)
        # an integrator "error" is never an acceptable outcome of a valid scenario
        assert r.status in ("dry", "t_max", "singular"), (r.status, r.message, overrides)
        if r.status == "singular":
            assert abs(np.sin(r.series["q2"][-1])) <= scenario.get_si("sim.sing_eps") + 1e-9, overrides
        check_invariants(r, overrides)
        check_energy_balance(r.series, scenario.get_si("sim.rtol"), overrides)
        checked_impacts += check_impact_losses(r, scenario, overrides)
    # what the loop checked: a scenario is invalid only when the seed draws an impossible combination
    # (2 of 80 today); every outcome occurs, and impacts were checked
    assert len(outcomes) + invalid == 80 and invalid <= 8, invalid
    assert {"dry", "t_max", "singular"} == set(outcomes), outcomes
    assert checked_impacts >= 21, checked_impacts  # 42 today; at least half of them


@pytest.mark.parametrize("name, overrides", cases())
def test_every_sample_has_the_observables_of_its_state(results, name, overrides):
    """The integrator writes a sample's state at once and its observables in chunks, through the
    generated _batch kernels (vg_hybrid.c): every row, the last one too (the dry reset rewrites it),
    must hold bit for bit what the scalar observe kernel of its mode gives at its state."""
    import ctypes

    from vangogh_codegen.runtime.library import c_library, c_library_sources
    from vangogh_codegen.runtime.simulate import painting_system

    r, scenario = results(name, overrides), Scenario.preset(name).with_overrides(overrides or {})
    L = painting_system(scenario.model, scenario.kind).layout
    state, obs_names = L.state_names, L.observable_names
    s, P = r.series, np.ascontiguousarray(scenario.hybrid_parameters(), dtype=float)
    Y = np.ascontiguousarray(np.column_stack([s[k] for k in state]))
    got = np.column_stack([s[k] for k in obs_names])
    want = np.empty_like(got)
    dp = ctypes.POINTER(ctypes.c_double)
    for m, mode in enumerate(L.mode_names):
        fn = getattr(c_library(), L.kernel("observe", mode))
        for i in np.flatnonzero(s["phase"] == m):
            fn(Y[i].ctypes.data_as(dp), P.ctypes.data_as(dp), want[i].ctypes.data_as(dp))
    np.testing.assert_array_equal(got, want)


@pytest.mark.slow
def test_guard_screening_changes_no_run():
    """The stages' guard values screen the interior guard checks (runtime/c/vg_hybrid.c). The same
    generated C built with -DVG_CHECK_EVERY_STEP recomputes them on the dense output at every step, and
    with -DVG_NO_TARGET_CLONES observes its samples without the AVX2 clones of the batch kernels: on the
    presets and seeded random scenarios every run must come out bit for bit the same."""
    import ctypes
    import random

    from vangogh_codegen.runtime import hybrid_ctypes as hc
    from vangogh_codegen.runtime.build import build_shared_library
    from vangogh_codegen.runtime.library import c_library, c_library_sources
    from vangogh_codegen.runtime.simulate import painting_system
    from vangogh_codegen.scenario import ScenarioError

    L = painting_system("centre_of_mass").layout
    name = f"{L.system}_run"
    unscreened = ctypes.CDLL(str(build_shared_library(
        "vangogh_kernels_check_every_step", c_library_sources(),
        extra_flags=("-DVG_CHECK_EVERY_STEP", "-DVG_NO_TARGET_CLONES"))))
    runs = [hc.bind(c_library(), name), hc.bind(unscreened, name)]
    rng = random.Random(11)
    scenarios = [Scenario.preset(n) for n in PRESETS]
    while len(scenarios) < len(PRESETS) + 30:
        overrides = {"canvas.eta": round(rng.uniform(0.1, 0.6), 3), "robot.tau1": round(rng.uniform(2, 5), 2),
                     "brush.k2": round(rng.uniform(0.2, 0.8), 2), "robot.q1": round(rng.uniform(-100, -60), 1)}
        try:
            scenarios.append(Scenario.preset(rng.choice(PRESETS)).with_overrides(overrides))
        except ScenarioError:
            continue
    options = dict(t_max=20.0, rtol=1e-7, atol=1e-12, dt_out=1e-3, event_tol=1e-12, max_steps=2_000_000)
    for sc in scenarios:
        if sc.model != "centre_of_mass":
            continue
        a, b = (hc.run(fn, 0.0, sc.initial_state(), 0, sc.hybrid_parameters(), options, len(L.states),
                       len(L.observables), 30000, 1000) for fn in runs)
        assert (a.status, a.n_steps, a.n_rejected, a.n_events) == (b.status, b.n_steps, b.n_rejected, b.n_events), sc.name
        np.testing.assert_array_equal(a.ev_t, b.ev_t)
        np.testing.assert_array_equal(a.ev_to, b.ev_to)
        np.testing.assert_array_equal(a.y, b.y)
        np.testing.assert_array_equal(a.obs, b.obs)
