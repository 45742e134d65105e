"""Unit conversions against factors written out by hand, and every preset's SI parameter vector against
a table computed by hand from the preset TOMLs and the thesis's tables (not by the project's converter).
"""

from __future__ import annotations

import math
import warnings

import pytest

from vangogh_codegen import units

#: thesis unit -> (SI unit, SI value of one thesis unit), each worked out by hand
FACTORS = {
    "mm": ("m", 1e-3),
    "cm": ("m", 1e-2),
    "cm^2": ("m^2", 1e-4),
    "mL": ("m^3", 1e-6),                      # 1 mL = 1 cm^3 = 1e-6 m^3
    "deg": ("rad", math.pi / 180),
    "deg/s": ("rad/s", math.pi / 180),
    "N/cm": ("N/m", 100.0),
    "N s/cm": ("N s/m", 100.0),
    "mL/(mm s)": ("m^2/s", 1e-3),             # 1e-6 m^3 / (1e-3 m s)
    "mL/cm": ("m^3/m", 1e-4),                 # 1e-6 m^3 / 1e-2 m
    "cm/s": ("m/s", 1e-2),
    "mm/s": ("m/s", 1e-3),
    "cm^2/mL": ("m^2/m^3", 1e2),              # 1e-4 m^2 / 1e-6 m^3
    "(cm/s)/(mL/cm)": ("(m/s)/(m^3/m)", 1e2),  # 1e-2 / 1e-4
    "(cm/s)/(mL/cm s)": ("(m/s)/(m^3/m s)", 1e2),
    "(cm/s) s/(mL/cm)": ("(m/s) s/(m^3/m)", 1e2),
    "(mL/cm)/(cm/s)": ("(m^3/m)/(m/s)", 1e-2),  # 1e-4 / 1e-2
    "deg/cm": ("rad/m", math.pi / 180 / 1e-2),  # the tilted brush's angle change along the stroke
    **{u: (u, 1.0) for u in ("", "m", "kg", "kg m^2", "m/s^2", "N m", "N m s/rad", "s", "Hz", "1/s", "1/s^2",
                             "N", "N s/m", "N/m", "N s^2/m", "m/(N s)", "1/s^3", "s^2", "rad/s^2")},
}


def test_every_unit_has_a_row():
    assert set(FACTORS) == set(units.UNITS), "a unit without a hand-written factor here (or a stale row)"


@pytest.mark.parametrize("symbol", sorted(FACTORS))
def test_unit_factor(symbol):
    si, factor = FACTORS[symbol]
    u = units.unit(symbol)
    assert u.si_symbol == si
    assert math.isclose(u.factor, factor, rel_tol=1e-15)
    for value in (1.0, 0.4, 12.8, -3.0, 250.0):
        assert math.isclose(units.to_si(value, symbol), value * factor, rel_tol=1e-15), value
        assert math.isclose(units.from_si(value * factor, symbol), value, rel_tol=1e-15), value
        assert units.from_si(units.to_si(value, symbol), symbol) == value  # the round trip is exact


@pytest.mark.parametrize("value, symbol, si", [
    (0.4, "N/cm", 40.0), (0.05, "N s/cm", 5.0), (12.8, "mL", 1.28e-05), (0.2, "mL/(mm s)", 0.0002),
    (20.0, "mm/s", 0.02), (6.0, "cm/s", 0.06), (0.5, "mL/cm", 5e-05), (100.0, "(cm/s)/(mL/cm)", 1e4),
    (0.01, "(mL/cm)/(cm/s)", 1e-4), (50.0, "mm", 0.05), (15.0, "deg", math.pi / 12),
])
def test_thesis_values_convert_to_the_si_numbers_one_writes_by_hand(value, symbol, si):
    assert units.to_si(value, symbol) == si


def test_named_factors():
    """The named factors, in both directions."""
    assert units.M_PER_S_PER_MM_PER_S == 1e-3 and units.M_PER_S_PER_CM_PER_S == 1e-2
    assert units.N_PER_M_PER_N_PER_CM == 100.0 and units.NS_PER_M_PER_NS_PER_CM == 100.0
    assert units.M2_PER_S_PER_ML_PER_MM_S == 1e-3 and units.M3_PER_M_PER_ML_PER_CM == 1e-4
    assert units.M3_PER_ML == 1e-6 and units.M_PER_MM == 1e-3 and units.M2_PER_CM2 == 1e-4
    assert math.isclose(units.ML_PER_CM_PER_M3_PER_M, 1e4, rel_tol=1e-15)
    assert math.isclose(units.NS_PER_CM_PER_NS_PER_M, 1e-2, rel_tol=1e-15)
    assert math.isclose(units.M2_PER_ML_PER_CM2_PER_ML, 1e2, rel_tol=1e-15)
    assert units.QUALITY_GAIN_SI_PER_THESIS == 1e2


# ---------------------------------------------------------------------------------------------
# every preset's P, by name: Tables 4.1-4.5 and the preset files, converted by hand
# ---------------------------------------------------------------------------------------------

S1 = dict(
    # Table 4.5, Quanser arm
    L1=0.343, L2=0.267, m1=1.51, m2=0.873, I1=0.0392, I2=0.00808, g0=9.81,
    # Table 4.1 long brush: 50 mm, 16 mm, 12.8 mL; Table 4.2 hard: 0.4, 0.5 N/cm, 1 N s/cm, a = L/2, h = L/5
    L_b=0.050, b_w=0.016, V_max=12.8e-6, k1=40.0, k2=50.0, b2=100.0, a=0.025, h=0.010,
    # canvas x = 0.408 m; alpha 0.05, mu 0.2 N s/cm; eta 0.2 mL/(mm s)
    x_c=0.408, alpha=5.0, mu=20.0, eta=2e-4,
    z_min=1.0, z_max=1.5, beta_min=0.3, beta_max=1.0,
    # calibrated torques (4.75, 2.05) N m, limits 5 N m (Table 4.4); hard point held; g = delta / L_b
    tau1=4.75, tau2=2.05, d=0.9, sing_eps=0.05, tau_max1=5.0, tau_max2=5.0, hard_held=1.0, g_hard=0.0,
    # the loops are off; their values are the defaults (deformation 10 mm/s, speed 6 cm/s, phi 0.5 mL/cm)
    def_on=0.0, def_rate=0.010, def_kp=200.0, def_ki=0.0, def_kd=0.0, def_umax=20.0, def_kaw=0.0,
    spd_on=0.0, spd_vy=0.06, spd_kp=50.0, spd_ki=0.0, spd_kd=0.0, spd_umax=10.0, spd_kaw=0.0,
    q_on=0.0, q_phi=5e-5, q_kp=1e4, q_ki=0.0, q_kd=0.0, q_umax=0.05, q_kaw=0.0, q_def_gain=0.1,
    vy_min=0.01, vy_max=0.10, def_rate_min=0.0, def_rate_max=0.020, t_f=0.01, def_land=0.002, def_ramp=0.005,
    # the approach controller is off; its defaults (-45 cm, 2 cm/s, 1 s, 400 1/s^2, 40 1/s); its start
    # angles (ap_q1, ap_q2) are the initial ones, added below from EXPECTED_Q0, its start rates 0
    ap_on=0.0, ap_y=-0.45, ap_v=0.02, ap_T=1.0, ap_kp=400.0, ap_kd=40.0, ap_dq1=0.0, ap_dq2=0.0,
)
# S4: its own torques (4.0, 1.5) N m; 20 mm/s, kp 1000, ki 1e5, umax 20 N, kaw 1e-3, landing 2 mm/s within 5 mm
S4 = dict(S1, tau1=4.0, tau2=1.5, def_on=1.0, def_rate=0.020, def_kp=1000.0, def_ki=1e5, def_kaw=1e-3, def_land=0.002, def_ramp=0.005)
# S5: 6 cm/s, Kp 50, ki 2500, umax 30 m/s^2, kaw 0.02 s
S5 = dict(S4, spd_on=1.0, spd_vy=0.06, spd_kp=50.0, spd_ki=2500.0, spd_umax=30.0, spd_kaw=0.02)
# S6: phi 0.5 mL/cm; Kp 100, ki 500 (cm/s)/(mL/cm) -> x 1e2; umax 4 cm/s; kaw 0.01 (mL/cm)/(cm/s) -> x 1e-2;
# v_y in 2..10 cm/s, deformation rate in 0..30 mm/s
S6 = dict(S5, q_on=1.0, q_phi=5e-5, q_kp=1e4, q_ki=5e4, q_umax=0.04, q_kaw=1e-4, q_def_gain=0.1,
          vy_min=0.02, vy_max=0.10, def_rate_min=0.0, def_rate_max=0.030)
# S7: S6 with the approach controller to -45.03 cm at 2 cm/s in 1.5 s (far: 2 s)
S7 = dict(S6, ap_on=1.0, ap_y=-0.4503, ap_v=0.02, ap_T=1.5)


# S9 (the spatial arm, arm.kind = "spatial3"; its approach controller off, with the 2-link arm's approach
# parameters but y_cm (the target is the path's start) and its start the three joints'): S6 with x_c 0.37 m, inputs (0, 1, 1) N m, gentler loops
# (deformation kp 200, ki 5000, umax 5 N, kaw 5e-3; speed kp 20, ki 200, umax 2 m/s^2, kaw 0.05), the
# links' other inertias and the base's, the path follower (2500, 100, 50), the path's control points
# (the planner's, tests/test_two_axis.py checks them; here their packing: cm -> m, y then z)
def _s9() -> dict:
    from vangogh_codegen.scenario.path import path_parameters

    knots = [[-0.40 + 0.025 * k, 0.0 if k % 4 == 0 else 0.05 * math.sin(2 * math.pi * k / 8)] for k in range(9)]
    values = path_parameters(knots)
    path = {f"path_{c}{i}": values[j * 25 + i] for j, c in enumerate("yz") for i in range(25)}
    s6 = {k: v for k, v in S6.items() if not k.startswith(("ap_y", "ap_q", "ap_dq"))}
    start = {f"ap_q{i}": math.radians(q) for i, q in enumerate((0.0, *EXPECTED_Q0["s9-two-axis-curve"]))}
    return dict(s6, **start, ap_dq0=0.0, ap_dq1=0.0, ap_dq2=0.0, x_c=0.37, tau0=0.0, tau1=1.0, tau2=1.0, tau_max0=5.0, def_kp=200.0, def_ki=5000.0, def_umax=5.0,
                def_kaw=0.005, spd_kp=20.0, spd_ki=200.0, spd_umax=2.0, spd_kaw=0.05, Ix1=0.0005, Ix2=0.0003,
                Iy1=0.0392, Iy2=0.00808, I0=0.01, path_on=1.0, path_kp=2500.0, path_kd=100.0, path_ku=50.0, **path)


_P = {
    "s1": S1, "s2": S1, "s2-k2-0.6": dict(S1, k2=60.0), "s2-one-sided": dict(S1, tau1=4.33, tau2=1.5, hard_held=0.0),
    "s3-eta-0.3": dict(S1, eta=3e-4), "s3-eta-0.4": dict(S1, eta=4e-4),
    "s4-deformation-control": S4, "s5-speed-control": S5, "s6-quality-control": S6,
    "s7-approach": S7, "s7-approach-far": dict(S7, ap_T=2.0),
    # S8 (planar3, no approach controller: it is planar2's): S6 on a 5 cm, 0.1 kg wrist (I3 = m3 L3^2 / 12), joint 3 limited to 2 N m, the brush at
    # 30 deg, the angle PID's defaults (kp 2500, ki 2e4, kd 100, umax 2e4, kaw 1/kp)
    "s8-tilted-brush": dict({k: v for k, v in S6.items() if not k.startswith("ap_")}, L3=0.05, m3=0.1, I3=2.1e-5, tau3=0.0, tau_max3=2.0, theta_b=math.radians(30.0),
                            theta_rate=0.0, ang_on=1.0, ang_kp=2500.0, ang_ki=20000.0, ang_kd=100.0,
                            ang_umax=20000.0, ang_kaw=0.0004),
}
#: initial joint angles (deg) of each preset: S1 (-90, 15) (and s7-approach), s7-approach-far (-110, 20),
#: s8-tilted-brush's wrist at 75 deg, S9 its path's start, the others S2's (-75, 30)
EXPECTED_Q0 = {name: {"s1": (-90.0, 15.0), "s7-approach": (-90.0, 15.0), "s7-approach-far": (-110.0, 20.0),
                      "s8-tilted-brush": (-75.0, 30.0, 75.0)}.get(name, (-75.0, 30.0)) for name in _P}
EXPECTED_P = {name: dict(d, ap_q1=math.radians(EXPECTED_Q0[name][0]), ap_q2=math.radians(EXPECTED_Q0[name][1]))
              if len(EXPECTED_Q0[name]) == 2 else d for name, d in _P.items()}  # (the approach is planar2's)
EXPECTED_Q0["s9-two-axis-curve"] = (-83.35873434994018, 70.52612502240079)
EXPECTED_P["s9-two-axis-curve"] = _s9()


def preset(name):
    from vangogh_codegen import Scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Scenario.preset(name)


def test_every_preset_has_an_expected_table():
    from vangogh_codegen.scenario import preset_names

    assert set(preset_names()) == set(EXPECTED_P)


@pytest.mark.parametrize("name", sorted(EXPECTED_P))
def test_preset_si_parameters(name):
    from vangogh_codegen.model import painting_layout

    sc = preset(name)
    lay = painting_layout(sc.model, sc.kind)
    P = sc.hybrid_parameters()
    assert len(P) == len(lay.parameter_names)
    want = EXPECTED_P[name]
    assert set(want) == set(lay.parameter_names)
    bad = {n: (float(P[lay.parameter(n)]), w) for n, w in want.items()
           if not math.isclose(P[lay.parameter(n)], w, rel_tol=1e-15, abs_tol=0.0)}
    assert not bad, f"{name}: (project, by hand) {bad}"


@pytest.mark.parametrize("name", sorted(EXPECTED_P))
def test_preset_initial_state(name):
    from vangogh_codegen.model import painting_layout

    sc = preset(name)
    lay = painting_layout(sc.model, sc.kind)
    y0 = sc.initial_state()
    want = dict.fromkeys(lay.state_names, 0.0)
    want.update({f"q{i}": math.radians(q) for i, q in enumerate(EXPECTED_Q0[name], 1)}, V=12.8e-6)
    for n, w in want.items():
        assert math.isclose(y0[lay.state(n)], w, rel_tol=1e-15, abs_tol=0.0), (name, n, y0[lay.state(n)], w)


def test_report_only_factors():
    """Factors only the report uses (mutation testing found them unchecked, docs/MUTANTS.md)."""
    # 1 m^3 of paint on 1 m^2 = 1e6 mL on 1e4 cm^2 = 100 mL/cm^2 (report/canvas.py's paint density)
    assert math.isclose(units.ML_PER_CM2_PER_M, 100.0, rel_tol=1e-15)


def test_units_are_immutable_and_a_zero_factor_is_no_power_of_ten():
    import dataclasses

    u = units.UNITS["N/cm"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        u.factor = 1.0
    # decimal-exact scaling applies to positive powers of ten only: 0 and negatives are not (no log10 error)
    assert units._power_of_ten(0.0) is None and units._power_of_ten(-10.0) is None
    assert units._power_of_ten(1e-3) == -3 and units._power_of_ten(2e-3) is None


def test_arrays_convert_both_ways():
    """NumPy arrays are scaled by plain multiplication, both ways (mutation testing: from_si of an
    array was unchecked)."""
    import numpy as np

    for symbol, (_, factor) in FACTORS.items():
        a = np.array([0.4, 12.8, -3.0])
        np.testing.assert_allclose(units.to_si(a, symbol), a * factor, rtol=1e-15)
        np.testing.assert_allclose(units.from_si(a * factor, symbol), a, rtol=1e-15)


def test_is_si_marks_the_units_without_conversion():
    assert {s for s, u in units.UNITS.items() if u.is_si} == {s for s, (_, f) in FACTORS.items() if f == 1.0}


def test_an_unknown_unit_is_named_with_the_known_ones():
    with pytest.raises(KeyError) as info:
        units.unit("furlong")
    msg = info.value.args[0]
    assert msg.startswith("unknown unit 'furlong'; known: [") and msg.endswith("]") and "'N/cm'" in msg
