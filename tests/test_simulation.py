"""The hybrid painting simulation on the generated kernels: invariants, events, energy, presets.

The integrator itself is checked against closed-form hybrid systems in test_hybrid_core.py (one-sided
spring-damper pressed by a constant force, viscous sliding decay, bouncing, event localisation).
"""

from __future__ import annotations

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.runtime.errors import SimulationError
from conftest import needs_cc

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


def cases():
    return [pytest.param(n, None, id=n) for n in PRESETS] + [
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
    if hard.any():
        x_hard = P["x_c"] - P["L_b"] + delta_hard
        assert np.abs(s["x"][hard] - x_hard).max() < 1e-9, ctx
    # outputs are finite numbers (no NaN in the table)
    for k, v in r.outputs.items():
        assert v is None or isinstance(v, bool) or np.isfinite(v), (k, ctx)
    return hard


def check_energy_balance(s, ctx=None) -> None:
    """Work of the joint torques = change of kinetic, gravity and spring energy + energy dissipated by
    joint damping, the snubber's damper, friction and the impact, to 1e-6 relative."""
    stored = (s["E_kin"] + s["E_pot"] + s["E_spring"]) - (s["E_kin"][0] + s["E_pot"][0] + s["E_spring"][0])
    dissipated = s["E_damp"] + s["E_snub"] + s["E_fric"] + s["E_impact"]
    residual = s["W_tau"] - stored - dissipated
    scale = np.abs(s["W_tau"]).max() + np.abs(dissipated).max()
    assert np.abs(residual).max() < 1e-6 * scale, ctx


@pytest.mark.parametrize("name, overrides", cases())
def test_invariants(results, name, overrides):
    r = results(name, overrides)
    # s2-k2-0.6 loses contact (thesis 5.1.2), and the arm, free again, swings into the singularity
    assert r.status in (("dry", "t_max", "singular") if name == "s2-k2-0.6" else ("dry", "t_max")), r.message
    hard = check_invariants(r)
    if r.params["hard_held"] == 0:  # a one-sided hard point only pushes; a held one may pull
        assert np.all(r.series["lambda_"][hard] >= -1e-9)


@pytest.mark.parametrize("name, overrides", cases())
def test_events_are_located_and_ordered(results, name, overrides):
    r = results(name, overrides)
    s, P = r.series, r.params
    delta_hard = P["L_b"] - P["h"]
    times = [e.t for e in r.events]
    assert times == sorted(times)
    for prev, ev in zip(r.events, r.events[1:]):
        assert ev.from_phase == prev.phase, (prev, ev)
        # the sample at the event time in the new phase sits on the guard surface
        at = np.flatnonzero(np.isclose(s["t"], ev.t, rtol=0, atol=1e-15))
        assert at.size, f"no sample at event {ev}"
        i = at[-1]
        d = s["deformation"][i]
        if (prev.phase, ev.phase) in (("approach", "spring"), ("spring", "approach")):
            assert abs(d) < 1e-9, (ev, d)
        elif {prev.phase, ev.phase} == {"spring", "snubber"}:
            assert abs(d - P["a"]) < 1e-9, (ev, d)
        elif ev.phase == "hard":
            assert abs(d - delta_hard) < 1e-9, (ev, d)
        elif ev.phase == "dry":
            assert abs(s["V"][i]) < 1e-9 * P["V_max"], (ev, s["V"][i])


@pytest.mark.parametrize("name, overrides", cases())
def test_energy_balance(results, name, overrides):
    check_energy_balance(results(name, overrides).series)


def _peak_approach_speed(r) -> float:
    s = r.series
    before = s["phase"] == 0
    first_contact = next(e.t for e in r.events if e.phase == "spring")
    mask = before & (s["t"] <= first_contact)
    return float(np.hypot(s["dx"][mask], s["dy"][mask]).max())


def test_s1_approaches_faster_than_s2(results):
    assert _peak_approach_speed(results("s1")) > 1.2 * _peak_approach_speed(results("s2"))


def test_s2_reaches_the_hard_point_and_paints_tens_of_centimetres(results):
    r = results("s2")
    assert r.ok and r.reached_hard_point
    assert 10.0 < r.outputs["stroke_length_cm"] < 100.0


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
    assert abs(np.sin(partial.series["q2"][-1])) <= 0.05 + 1e-9
    assert partial.outputs["stroke_length_cm"] > 0  # what was painted until then is kept


def test_point_mass_arm_reports_the_unreached_canvas(results):
    r = results("s2", {"arm.model": "point_mass", "robot.tau1": 4.33, "robot.tau2": 1.5})
    assert r.status == "t_max" and "never reached the canvas" in r.message
    assert r.to_json_dict()["reached_hard_point"] is False


def test_phase_times_are_reported(results):
    r = results("s2")
    j = r.to_json_dict()
    phases = [e["phase"] for e in j["events"]]
    assert phases[0] == "approach" and "spring" in phases and phases[-1] == "dry"
    assert j["reached_hard_point"] is True
    for key in ("total_time_s", "stroke_length_cm", "average_painting_speed_cm_s", "paint_area_cm2",
                "paint_consumption_cm2_per_mL", "paint_quality_mL_per_cm", "paint_quality_cv"):
        assert isinstance(j[key], float), key


def test_invariants_hold_on_random_scenarios():
    """Seeded random overrides across the thesis's ranges: whatever the outcome, the invariants and the
    energy balance hold, and the outputs are finite or None."""
    import random

    from vangogh_codegen.scenario import ScenarioError

    rng = random.Random(2026)
    choices = {
        "canvas.eta": lambda: round(rng.uniform(0.1, 0.6), 3),
        "canvas.mu": lambda: round(rng.uniform(0.1, 0.6), 3),
        "brush.type": lambda: rng.choice(["hard", "medium", "soft"]),
        "brush.size": lambda: rng.choice(["long", "medium", "short"]),
        "robot.tau1": lambda: round(rng.uniform(1, 5), 2),
        "robot.tau2": lambda: round(rng.uniform(1, 5), 2),
        "robot.damping": lambda: round(rng.uniform(0.5, 1), 2),
        "brush.k2": lambda: round(rng.uniform(0.2, 0.8), 2),
        "robot.q1": lambda: round(rng.uniform(-100, -60), 1),
    }
    outcomes = set()
    for _ in range(80):
        overrides = {k: f() for k, f in choices.items() if rng.random() < 0.35}
        try:
            scenario = Scenario.preset(rng.choice(PRESETS)).with_overrides(overrides)
        except ScenarioError:
            continue
        r = simulate(scenario, check=False)
        outcomes.add(r.status)
        assert r.status in ("dry", "t_max", "singular", "error"), r.message
        check_invariants(r, overrides)
        check_energy_balance(r.series, overrides)
    assert {"dry", "t_max"} <= outcomes


@pytest.mark.parametrize("name, overrides", cases())
def test_every_sample_has_the_observables_of_its_state(results, name, overrides):
    """The integrator writes a sample's state at once and its observables in chunks, through the
    generated _batch kernels (vg_hybrid.c): every row, the last one too (the dry reset rewrites it),
    must hold bit for bit what the scalar observe kernel of its mode gives at its state."""
    import ctypes

    from vangogh_codegen.runtime.library import c_library, c_library_sources
    from vangogh_codegen.runtime.simulate import painting_system

    r, scenario = results(name, overrides), Scenario.preset(name).with_overrides(overrides or {})
    L = painting_system(scenario.model).layout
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
