"""Scenario layer: presets, SI conversion, overrides, validation messages, TOML, and the CLI's input paths.

The simulator itself is not exercised here (a stand-in ``simulate`` checks only the CLI's plumbing).
"""

from __future__ import annotations

import math
import pickle
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import pytest

from vangogh_codegen import cli, units
from vangogh_codegen.scenario import (
    KEYS,
    Scenario,
    ScenarioError,
    ScenarioWarning,
    keys_markdown,
    preset_names,
)

PRESETS = [
    "s1", "s2", "s2-k2-0.6", "s2-one-sided", "s3-eta-0.3", "s3-eta-0.4",
    "s4-deformation-control", "s5-speed-control", "s6-quality-control",
]  # fmt: skip


def P(scenario: Scenario, name: str) -> float:
    return float(scenario.hybrid_parameters()[scenario.layout.parameter(name)])


# ----------------------------------------------------------------------------------------------
# units
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value, symbol, si",
    [
        (0.4, "N/cm", 40.0),
        (1.0, "N s/cm", 100.0),
        (0.05, "N s/cm", 5.0),
        (12.8, "mL", 1.28e-5),
        (50, "mm", 0.05),
        (25, "cm", 0.25),
        (0.2, "mL/(mm s)", 2e-4),
        (0.5, "mL/cm", 5e-5),
        (6, "cm/s", 0.06),
        (100, "(cm/s)/(mL/cm)", 1e4),
        (180, "deg", math.pi),
    ],
)
def test_units_to_si_and_back(value, symbol, si):
    assert units.to_si(value, symbol) == si  # decimal-exact for powers of ten
    assert units.from_si(si, symbol) == value


def test_unit_factors_are_consistent():
    assert units.M2_PER_S_PER_ML_PER_MM_S == pytest.approx(units.M3_PER_ML / units.M_PER_MM, rel=1e-15)
    assert units.M3_PER_M_PER_ML_PER_CM == pytest.approx(units.M3_PER_ML / units.M_PER_CM, rel=1e-15)
    assert units.QUALITY_GAIN_SI_PER_THESIS == pytest.approx(
        units.M_PER_S_PER_CM_PER_S / units.M3_PER_M_PER_ML_PER_CM, rel=1e-15)
    assert units.from_si(math.pi / 12, "deg") == 15.0
    np.testing.assert_allclose(units.to_si(np.array([1.0, 2.0]), "mm"), [1e-3, 2e-3])


# ----------------------------------------------------------------------------------------------
# presets
# ----------------------------------------------------------------------------------------------


def test_preset_list():
    assert preset_names() == sorted(PRESETS)
    listed = Scenario.presets()
    assert list(listed) == sorted(PRESETS)
    assert all(desc and "\n" not in desc for desc in listed.values())


@pytest.mark.parametrize("name", PRESETS)
def test_preset_loads_without_warnings_and_round_trips(name, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = Scenario.preset(name)
        assert s.name == name
        path = tmp_path / f"{name}.toml"
        path.write_text(s.to_toml())
        back = Scenario.from_toml(path)
    assert back == s
    assert back.values() == s.values()
    np.testing.assert_array_equal(back.hybrid_parameters(), s.hybrid_parameters())
    np.testing.assert_array_equal(back.initial_state(), s.initial_state())
    assert Scenario.from_toml_text(s.to_toml()) == s
    assert Scenario.from_dict(s.to_dict()) == s
    assert pickle.loads(pickle.dumps(s)) == s


@pytest.mark.parametrize("name", PRESETS)
def test_presets_share_the_thesis_base(name):
    s = Scenario.preset(name)
    assert s.model == "centre_of_mass" and s.arm.robot == "quanser"
    assert s.brush_size.name == "long" and s.brush_type.name == "hard"
    assert (s.get("canvas.alpha"), s.get("canvas.mu")) == (0.05, 0.2)
    # docs/CALIBRATION.md 2, 3: the open-loop torques, the controlled runs' own, the first calibration's
    torques = {"s2-one-sided": (4.33, 1.5)}
    controlled = name.startswith(("s4", "s5", "s6"))
    want = torques.get(name, (4.0, 1.5) if controlled else (4.75, 2.05))
    assert (s.robot.tau1, s.robot.tau2, s.robot.damping) == (*want, 0.9)
    assert (s.robot.tau_max1, s.robot.tau_max2) == (5.0, 5.0)
    assert s.get("brush.hard_point") == ("one_sided" if name == "s2-one-sided" else "held")
    assert s.get("brush.width_reading") == "length"
    assert s.canvas.x == 0.408
    assert (s.sim.t_max, s.sim.dt_out, s.sim.rtol, s.sim.atol) == (20.0, 1e-3, 1e-7, 1e-12)
    assert (s.sim.event_tol, s.sim.sing_eps) == (1e-12, 0.05)


def test_hybrid_parameters_are_si():
    s = Scenario.preset("s1")
    p = s.hybrid_parameters()
    assert p.shape == (len(s.layout.parameters),) == (60,) and p.dtype == float
    expected = {
        "L1": 0.343, "L2": 0.267, "m1": 1.51, "m2": 0.873, "I1": 0.0392, "I2": 0.00808, "g0": 9.81,
        "L_b": 0.05, "b_w": 0.016, "V_max": 1.28e-5, "k1": 40.0, "k2": 50.0, "b2": 100.0,
        "a": 0.025, "h": 0.010, "x_c": 0.408, "alpha": 5.0, "mu": 20.0, "eta": 2e-4,
        "z_min": 1.0, "z_max": 1.5, "beta_min": 0.3, "beta_max": 1.0,
        "tau1": 4.75, "tau2": 2.05, "d": 0.9, "sing_eps": 0.05,
        "hard_held": 1.0, "tau_max1": 5.0, "tau_max2": 5.0, "g_hard": 0.0,
        "def_on": 0.0, "spd_on": 0.0, "q_on": 0.0, "spd_kp": 50.0, "q_kp": 1e4, "q_phi": 5e-5,
    }  # fmt: skip
    for name, value in expected.items():
        assert P(s, name) == pytest.approx(value, rel=1e-15, abs=0), name
    assert P(s, "k1") == 40.0  # exact, not 40.00000000000001
    np.testing.assert_array_equal(s.arm_parameters(), p[: s.layout.n_arm_parameters])
    assert s.hybrid_parameter_dict()["x_c"] == 0.408


#: P entries -> the typed SI view attribute that holds the same value (an independent route to P)
TYPED_VIEW = {
    **{n: f"arm.{n}" for n in ("L1", "L2", "m1", "m2", "I1", "I2", "g0")},
    "L_b": "brush_size.length", "b_w": "brush_size.width", "V_max": "brush_size.capacity",
    **{n: f"brush_type.{n}" for n in ("k1", "k2", "b2", "a", "h")},
    "x_c": "canvas.x", **{n: f"canvas.{n}" for n in ("alpha", "mu", "eta")},
    **{n: f"paint.{n}" for n in ("z_min", "z_max", "beta_min", "beta_max")},
    "tau1": "robot.tau1", "tau2": "robot.tau2", "d": "robot.damping", "sing_eps": "sim.sing_eps",
    "def_on": "control.deformation.enabled", "def_rate": "control.deformation.rate",
    **{f"def_{n}": f"control.deformation.{n}" for n in ("kp", "ki", "kd", "umax", "kaw", "land", "ramp")},
    "spd_on": "control.speed.enabled", "spd_vy": "control.speed.vy",
    **{f"spd_{n}": f"control.speed.{n}" for n in ("kp", "ki", "kd", "umax", "kaw")},
    "q_on": "control.quality.enabled", "q_phi": "control.quality.phi",
    **{f"q_{n}": f"control.quality.{n}" for n in ("kp", "ki", "kd", "umax", "kaw", "def_gain")},
    "vy_min": "control.quality.vy_min", "vy_max": "control.quality.vy_max",
    "def_rate_min": "control.quality.rate_min", "def_rate_max": "control.quality.rate_max", "t_f": "control.t_f",
    "tau_max1": "robot.tau_max1", "tau_max2": "robot.tau_max2",
}  # fmt: skip
#: P entries set by a choice key: the index of its value among the layout's choices
CHOICE_VIEW = {"hard_held": ("brush.hard_point", ("one_sided", "held")),
               "g_hard": ("brush.width_reading", ("length", "hard_point"))}


@pytest.mark.parametrize("name", [*PRESETS, "s1+point_mass"])
def test_P_packed_by_key_holds_the_typed_views_values(name):
    """P is packed from the scenario's SI values by each layout entry's key; the typed SI views are built
    by the key table's targets: both routes give the same floats, bit for bit."""
    import operator

    s = Scenario.preset(name.split("+")[0])
    if name.endswith("+point_mass"):
        s = s.with_overrides({"arm.model": "point_mass", "arm.robot": "generic"})
    assert set(TYPED_VIEW) | set(CHOICE_VIEW) == set(s.layout.parameter_names)
    for (pname, value) in s.hybrid_parameter_dict().items():
        if pname in CHOICE_VIEW:
            key, choices = CHOICE_VIEW[pname]
            assert value == float(choices.index(s.get(key))), pname
            continue
        assert value == float(operator.attrgetter(TYPED_VIEW[pname])(s)), pname


def test_values_si_is_read_only_typed_and_cached():
    s = Scenario.preset("s6-quality-control")
    si = s.values_si()
    assert si is s.values_si() and list(si) == [k.name for k in KEYS]
    with pytest.raises(TypeError):
        si["canvas.eta"] = 1.0  # type: ignore[index]
    assert si["canvas.eta"] == s.canvas.eta == s.get_si("canvas.eta") == 2e-4
    assert si["control.quality.enabled"] is True and si["brush.size"] == "long"
    assert all(type(si[k.name]) is {"float": float, "bool": bool, "choice": str}[k.kind] for k in KEYS)
    assert pickle.loads(pickle.dumps(s)).values_si() == si


def test_a_key_without_a_target_reaches_values_si_only(monkeypatch):
    from vangogh_codegen.scenario import KEY_INDEX, Key
    from vangogh_codegen.scenario import scenario as scenario_module

    extra = Key(name="brush.extra", kind="float", target=None, doc="a parameter of the model only",
                unit="mm", default=2.5)
    monkeypatch.setattr(scenario_module, "KEYS", (*KEYS, extra))
    monkeypatch.setitem(KEY_INDEX, extra.name, extra)
    s = Scenario()
    assert s.values_si()["brush.extra"] == pytest.approx(2.5e-3, rel=1e-15)
    assert s.get("brush.extra") == 2.5
    assert (s.brush_size, s.brush_type, s.paint) == (Scenario().brush_size, Scenario().brush_type,
                                                      Scenario().paint)


def test_initial_state():
    for name, q in (("s1", (-90, 15)), ("s2", (-75, 30))):
        y0 = Scenario.preset(name).initial_state()
        L = Scenario.preset(name).layout
        y = dict(zip(L.state_names, y0))
        assert y0.shape == (len(L.states),) == (18,)
        np.testing.assert_allclose([y["q1"], y["q2"]], np.radians(q), rtol=1e-15)
        assert y["V"] == 1.28e-5
        assert not any(v for n, v in y.items() if n not in ("q1", "q2", "V"))


def test_canvas_distance_matches_the_thesis():
    """MODEL_NOTES.md 4: the brush tip starts 29 cm (S1) and 8 cm (S2) from the canvas."""
    for name, gap in (("s1", 0.29), ("s2", 0.08)):
        s = Scenario.preset(name)
        x = s.arm.L1 * math.cos(s.robot.q1) + s.arm.L2 * math.cos(s.robot.q1 + s.robot.q2)
        assert s.canvas.x - (x + s.brush_size.length) == pytest.approx(gap, abs=0.005)


def test_variant_presets():
    assert P(Scenario.preset("s2-k2-0.6"), "k2") == 60.0
    assert P(Scenario.preset("s3-eta-0.3"), "eta") == 3e-4
    assert P(Scenario.preset("s3-eta-0.4"), "eta") == 4e-4
    s4, s5, s6 = (Scenario.preset(n) for n in PRESETS[6:])
    assert [P(s4, k) for k in ("def_on", "spd_on", "q_on")] == [1, 0, 0]
    assert [P(s5, k) for k in ("def_on", "spd_on", "q_on")] == [1, 1, 0]
    assert [P(s6, k) for k in ("def_on", "spd_on", "q_on")] == [1, 1, 1]
    assert P(s5, "spd_kp") == 50.0 and P(s5, "spd_vy") == 0.06
    assert P(s6, "q_kp") == 1e4 and P(s6, "q_phi") == 5e-5
    assert s6.robot.q1 == Scenario.preset("s2").robot.q1  # inherited through s5 -> s4 -> s2


def test_presets_mark_calibration_entries():
    from vangogh_codegen.scenario import PRESET_DIR

    for name in ("s1", "s4-deformation-control", "s5-speed-control", "s6-quality-control"):
        assert "# CALIBRATION:" in (PRESET_DIR / f"{name}.toml").read_text(), name


@pytest.mark.parametrize("size, length, width, capacity", [
    ("long", 0.050, 0.016, 1.28e-5), ("medium", 0.042, 0.013, 7.1e-6), ("short", 0.030, 0.008, 1.9e-6)])
def test_brush_sizes_and_derived_geometry(size, length, width, capacity):
    s = Scenario.preset("s2").with_overrides({"brush.size": size})
    assert (P(s, "L_b"), P(s, "b_w"), P(s, "V_max")) == (length, width, capacity)
    assert P(s, "h") == pytest.approx(length / 5, rel=1e-15)
    assert P(s, "a") == pytest.approx(length / 2, rel=1e-15)
    assert s.initial_state()[4] == capacity


@pytest.mark.parametrize("btype, k1, k2", [("hard", 40.0, 50.0), ("medium", 30.0, 40.0), ("soft", 20.0, 30.0)])
def test_brush_types(btype, k1, k2):
    s = Scenario.preset("s2").with_overrides({"brush.type": btype})
    assert (P(s, "k1"), P(s, "k2"), P(s, "b2")) == (k1, k2, 100.0)


def test_generic_arm_and_point_mass_model():
    s = Scenario.preset("s2").with_overrides({"arm.robot": "generic", "arm.model": "point_mass", "canvas.x": 1.2})
    assert s.model == "point_mass"
    np.testing.assert_array_equal(s.arm_parameters(), [1, 1, 1, 1, 0, 0, 9.81])


def test_defaults_without_a_file_are_the_s1_base():
    assert Scenario.from_dict({}).values() == Scenario.preset("s1").values()


# ----------------------------------------------------------------------------------------------
# overrides
# ----------------------------------------------------------------------------------------------


def test_overrides_parse_strings_and_return_a_new_scenario():
    base = Scenario.preset("s2")
    s = base.with_overrides({"canvas.eta": "0.3", "brush.type": "soft", "control.speed.enabled": "true",
                             "robot.q1": " -80 "})
    assert P(s, "eta") == 3e-4 and P(s, "k1") == 20.0 and P(s, "spd_on") == 1.0
    assert s.get("robot.q1") == -80.0
    assert P(base, "eta") == 2e-4 and P(base, "spd_on") == 0.0  # unchanged
    assert s != base and s.name == base.name
    with pytest.raises(AttributeError):
        s.name = "x"  # type: ignore[misc]


def test_overrides_nested_numbers_and_none():
    base = Scenario.preset("s2")
    s = base.with_overrides({"canvas": {"eta": 0.4}, "brush.a": 20}, name="mine")
    assert s.name == "mine" and P(s, "eta") == 4e-4 and P(s, "a") == 0.020
    # an explicit value wins over the selector; None goes back to the selector's row
    short = s.with_overrides({"brush.size": "short"})
    assert P(short, "a") == 0.020 and P(short, "L_b") == 0.030
    assert P(short.with_overrides({"brush.a": None}), "a") == 0.015
    assert P(base.with_overrides({"brush.size": "large"}), "L_b") == 0.05  # thesis's word, alias


def test_from_toml_with_extends(tmp_path):
    (tmp_path / "mine.toml").write_text('extends = "s2"\n[canvas]\neta = 0.3\n')
    s = Scenario.from_toml(tmp_path / "mine.toml")
    assert s.name == "mine"
    np.testing.assert_array_equal(s.hybrid_parameters(), Scenario.preset("s3-eta-0.3").hybrid_parameters())
    (tmp_path / "child.toml").write_text('name = "kid"\nextends = "mine.toml"\n[brush]\nk2 = 0.6\n')
    kid = Scenario.from_toml(tmp_path / "child.toml")
    assert kid.name == "kid" and P(kid, "eta") == 3e-4 and P(kid, "k2") == 60.0


def test_extends_cycle(tmp_path):
    (tmp_path / "a.toml").write_text('extends = "b.toml"\n')
    (tmp_path / "b.toml").write_text('extends = "a.toml"\n')
    with pytest.raises(ScenarioError, match="cycle"):
        Scenario.from_toml(tmp_path / "a.toml")


# ----------------------------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------------------------

IMPOSSIBLE = [
    # key, value, text the message must contain (value with unit, and the allowed range)
    ("arm.m1", 0, ["arm.m1 = 0 kg", "(0, inf) kg"]),
    ("arm.m2", -1.0, ["arm.m2 = -1 kg", "(0, inf)"]),
    ("arm.L1", 0, ["arm.L1 = 0 m", "(0, inf) m"]),
    ("arm.L2", -0.2, ["arm.L2 = -0.2 m", "(0, inf)"]),
    ("arm.I1", -0.01, ["arm.I1 = -0.01 kg m^2", "[0, inf)"]),
    ("brush.length", 0, ["brush.length = 0 mm", "(0, inf) mm"]),
    ("brush.width", -16, ["brush.width = -16 mm", "(0, inf)"]),
    ("brush.capacity", 0, ["brush.capacity = 0 mL", "(0, inf) mL"]),
    ("brush.a", 60, ["brush.a = 60 mm is not allowed: it must be in (0, brush.length = 50 mm)"]),
    ("brush.a", 50, ["brush.a = 50 mm", "(0, brush.length = 50 mm)"]),
    ("brush.a", 45, ["brush.a = 45 mm", "(0, brush.length - brush.h = 40 mm)"]),
    ("brush.a", 0, ["brush.a = 0 mm", "(0, brush.length = 50 mm)"]),
    ("brush.a", -5, ["brush.a = -5 mm", "(0, brush.length = 50 mm)"]),
    ("brush.h", 0, ["brush.h = 0 mm", "(0, brush.length = 50 mm)"]),
    ("brush.h", 50, ["brush.h = 50 mm", "(0, brush.length = 50 mm)"]),
    ("brush.h", 70, ["brush.h = 70 mm", "(0, brush.length = 50 mm)"]),
    ("brush.beta_min", 0, ["brush.beta_min = 0 ", "(0, 1]"]),
    ("brush.beta_min", 1.2, ["brush.beta_min = 1.2 ", "(0, 1]"]),
    ("brush.z_min", 0.9, ["brush.z_min = 0.9 ", "[1, inf)"]),
    ("brush.z_max", 0.8, ["brush.z_max = 0.8 ", "[brush.z_min = 1, inf)"]),
    ("brush.k1", -0.4, ["brush.k1 = -0.4 N/cm", "[0, inf) N/cm"]),
    ("brush.k2", -0.1, ["brush.k2 = -0.1 N/cm", "[0, inf) N/cm"]),
    ("brush.b2", -1, ["brush.b2 = -1 N s/cm", "[0, inf) N s/cm"]),
    ("canvas.mu", -0.1, ["canvas.mu = -0.1 N s/cm", "[0, inf) N s/cm"]),
    ("canvas.alpha", -0.05, ["canvas.alpha = -0.05 N s/cm", "[0, canvas.mu = 0.2 N s/cm]"]),
    ("canvas.alpha", 0.3, ["canvas.alpha = 0.3 N s/cm", "[0, canvas.mu = 0.2 N s/cm]"]),
    ("canvas.eta", -0.2, ["canvas.eta = -0.2 mL/(mm s)", "[0, inf) mL/(mm s)"]),
    ("canvas.x", 0.3, ["canvas.x = 0.3 m", "largest x of the arm at (robot.q1, robot.q2) with arm.L1, arm.L2",
                       "tip + brush.length = 0.327572 m",
                       "start off the canvas"]),
    ("robot.damping", -0.9, ["robot.damping = -0.9 N m s/rad", "[0, inf)"]),
    ("sim.t_max", 0, ["sim.t_max = 0 s", "(0, inf) s"]),
    ("sim.t_max", -1, ["sim.t_max = -1 s", "(0, inf) s"]),
    ("sim.rtol", 0, ["sim.rtol = 0 ", "[1e-13, 0.001]"]),
    ("sim.atol", -1e-12, ["sim.atol = -1e-12 ", "(0, 1e-08]"]),
    ("sim.dt_out", 0, ["sim.dt_out = 0 s", "(0, sim.t_max = 20 s]"]),
    ("sim.sing_eps", 0, ["sim.sing_eps = 0 ", "(0, 1)"]),
    ("control.t_f", 0, ["control.t_f = 0 s", "(0, inf) s"]),
    ("control.speed.kp", -50, ["control.speed.kp = -50 1/s", "[0, inf) 1/s"]),
    ("control.quality.phi_ml_cm", 0, ["control.quality.phi_ml_cm = 0 mL/cm", "(0, inf) mL/cm"]),
    ("control.quality.vy_max_cm_s", 0.5,
     ["control.quality.vy_max_cm_s = 0.5 cm/s", "[control.quality.vy_min_cm_s = 1 cm/s, inf)"]),
    # non-finite numbers
    ("canvas.eta", math.nan, ["canvas.eta = nan mL/(mm s)", "finite", "[0, inf) mL/(mm s)"]),
    ("arm.m1", math.inf, ["arm.m1 = inf kg", "finite", "(0, inf) kg"]),
    ("robot.tau1", -math.inf, ["robot.tau1 = -inf N m", "finite"]),
    ("robot.q1", "nan", ["robot.q1 = nan deg", "finite"]),
    # wrong types
    ("canvas.eta", "abc", ['canvas.eta = "abc"', "a number in [0, inf) mL/(mm s)"]),
    ("canvas.eta", True, ["canvas.eta = true", "a number"]),
    ("control.speed.enabled", "maybe", ['control.speed.enabled = "maybe"', "true or false"]),
    ("control.speed.enabled", 1.0, ["control.speed.enabled = 1", "true or false"]),
    # unknown choices (with a suggestion)
    ("arm.model", "pointmass_model", ['arm.model = "pointmass_model"', '"point_mass", "centre_of_mass"',
                                      'did you mean "point_mass"']),
    ("arm.model", "center_of_mas", ['did you mean "centre_of_mass"']),
    ("arm.robot", "kuka", ['arm.robot = "kuka"', 'one of "quanser", "generic"']),
    ("brush.size", "huge", ['brush.size = "huge"', 'one of "long", "medium", "short"']),
    ("brush.type", "sofft", ['brush.type = "sofft"', 'one of "hard", "medium", "soft"', 'did you mean "soft"']),
]


@pytest.mark.parametrize("key_, value, fragments", IMPOSSIBLE, ids=[f"{k}={v}" for k, v, _ in IMPOSSIBLE])
def test_impossible_value_is_a_scenario_error(key_, value, fragments):
    with pytest.raises(ScenarioError) as info:
        Scenario.preset("s2").with_overrides({key_: value})
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert "\n" not in msg
    for fragment in fragments:
        assert fragment in msg, (fragment, msg)


def test_strings_are_not_numbers_in_files():
    with pytest.raises(ScenarioError, match=r'canvas\.eta = "0\.3" .*a number in \[0, inf\) mL/\(mm s\), not a string'):
        Scenario.from_dict({"canvas": {"eta": "0.3"}})
    with pytest.raises(ScenarioError, match=r"control\.deformation\.enabled = \"true\""):
        Scenario.from_toml_text('[control.deformation]\nenabled = "true"\n')


def test_every_key_rejects_non_finite_numbers():
    for k in KEYS:
        if k.kind == "float":
            with pytest.raises(ScenarioError, match=k.name.replace(".", r"\.")):
                Scenario.from_dict({k.name: math.nan})


@pytest.mark.parametrize(
    "data, fragments",
    [
        ({"brush": {"lenght": 40}}, ['unknown key "brush.lenght"', 'did you mean "brush.length"']),
        ({"canvas.etta": 0.3}, ['unknown key "canvas.etta"', 'did you mean "canvas.eta"']),
        ({"control": {"speed": {"Kp": 50}}}, ['did you mean "control.speed.kp"']),
        ({"brushes": {"k1": 0.4}}, ["unknown section [brushes]", "did you mean [brush]"]),
        ({"control": {"sped": {"kp": 50}}}, ["unknown section [control.sped]", "did you mean [control.speed]"]),
        ({"brush": 3}, ["[brush] must be a table"]),
        ({"name": 3}, ["name = 3", "string"]),
    ],
)
def test_unknown_keys_and_sections_suggest(data, fragments):
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data)
    for fragment in fragments:
        assert fragment in str(info.value), (fragment, str(info.value))


def test_unknown_override_key_suggests():
    with pytest.raises(ScenarioError, match=r'unknown key "robot\.dampng" \(did you mean "robot\.damping"\?\)'):
        Scenario.preset("s2").with_overrides({"robot.dampng": 3})
    with pytest.raises(ScenarioError, match="canvas.x = 0.408 m is not allowed"):  # generic arm reaches further
        Scenario.preset("s2").with_overrides({"arm.robot": "generic"})


def test_unknown_preset():
    with pytest.raises(ScenarioError, match=r'unknown preset "s2-k2-06".*did you mean "s2-k2-0\.6".*s1, s2'):
        Scenario.preset("s2-k2-06")
    with pytest.raises(ScenarioError, match="unknown preset"):
        Scenario.from_toml_text('extends = "nope"\n')


def test_malformed_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[brush]\nk1 = 0.4\nk2 = \n")
    with pytest.raises(ScenarioError) as info:
        Scenario.from_toml(bad)
    msg = str(info.value)
    assert str(bad) in msg and "malformed TOML" in msg and "line 3" in msg and "column" in msg
    with pytest.raises(ScenarioError, match="no such scenario file"):
        Scenario.from_toml(tmp_path / "missing.toml")


# ----------------------------------------------------------------------------------------------
# warnings
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "key_, value, fragments",
    [
        ("canvas.eta", 0.8, ["canvas.eta = 0.8 mL/(mm s)", "0.1 to 0.6", "Table 4.3"]),
        ("canvas.eta", 0.05, ["canvas.eta = 0.05"]),
        ("canvas.alpha", 0.01, ["canvas.alpha = 0.01 N s/cm", "0.05 to 0.2"]),
        ("canvas.mu", 0.7, ["canvas.mu = 0.7 N s/cm", "0.1 to 0.6"]),
        ("robot.tau1", 6, ["robot.tau1 = 6 N m", "1 to 5", "Table 4.4"]),
        ("robot.tau2", 0.5, ["robot.tau2 = 0.5 N m", "1 to 5"]),
        ("robot.damping", 0.3, ["robot.damping = 0.3 N m s/rad", "0.5 to 1"]),
    ],
)
def test_out_of_studied_range_warns(key_, value, fragments):
    with pytest.warns(ScenarioWarning) as record:
        Scenario.preset("s2").with_overrides({key_: value})
    msgs = [str(w.message) for w in record]
    assert len(msgs) == 1
    for fragment in fragments:
        assert fragment in msgs[0], (fragment, msgs[0])


def test_within_studied_range_is_quiet_and_unchanged_values_do_not_warn_again():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Scenario.preset("s2").with_overrides({"canvas.mu": 0.55, "canvas.eta": 0.6, "robot.tau1": 5})
    with pytest.warns(ScenarioWarning):
        hot = Scenario.preset("s2").with_overrides({"canvas.eta": 0.8})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hot.with_overrides({"canvas.mu": 0.3})


def test_quality_loop_alone_warns():
    with pytest.warns(ScenarioWarning, match="control.quality.enabled = true has no effect"):
        Scenario.preset("s2").with_overrides({"control.quality.enabled": True})


# ----------------------------------------------------------------------------------------------
# key table
# ----------------------------------------------------------------------------------------------


def test_key_table_drives_docs():
    md = keys_markdown()
    for k in KEYS:
        assert f"`{k.name}`" in md
    assert len({k.name for k in KEYS}) == len(KEYS)
    assert all(k.doc for k in KEYS)


def test_to_toml_lists_every_key():
    text = Scenario.preset("s2-k2-0.6").to_toml()
    assert "k2 = 0.6  # N/cm" in text
    assert "# k1 = 0.4  # N/cm, from brush.type (Table 4.2)" in text
    for k in KEYS:
        assert f"{k.leaf} = " in text


# ----------------------------------------------------------------------------------------------
# CLI: presets and bad input
# ----------------------------------------------------------------------------------------------


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _single_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("vangogh: error: "), err
    assert "Traceback" not in err
    return lines[0]


def test_cli_presets(capsys):
    code, out, err = _run(capsys, "presets")
    assert code == 0 and err == ""
    for name in PRESETS:
        assert name in out
    assert "S2 (thesis 5.1.1)" in out


def test_cli_presets_keys(capsys):
    code, out, err = _run(capsys, "presets", "--keys")
    assert code == 0 and err == ""
    for k in KEYS:
        assert k.name in out
    assert "N/cm" in out and "mL/(mm s)" in out and "(0, brush.length)" in out


def test_cli_presets_show_one(capsys):
    code, out, _ = _run(capsys, "presets", "s3-eta-0.4")
    assert code == 0
    assert Scenario.from_toml_text(out) == Scenario.preset("s3-eta-0.4")


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "--preset", "s7"], 'unknown preset "s7"'),
        (["simulate", "--preset", "s2", "--set", "brush.a=60"],
         "brush.a = 60 mm is not allowed: it must be in (0, brush.length = 50 mm)"),
        (["simulate", "--preset", "s2", "--set", "canvas.etta=0.3"], 'did you mean "canvas.eta"'),
        (["simulate", "--preset", "s2", "--set", "canvas.eta=abc"], 'canvas.eta = "abc"'),
        (["simulate", "--preset", "s2", "--set", "canvas.eta"], "--set expects key=value"),
        (["simulate"], "simulate needs a scenario"),
        (["simulate", "x.toml", "--preset", "s2"], "not both"),
        (["simulate", "--preset", "s2", "--plot"], "--plot needs --out"),
        (["simulate", "--preset", "s2", "--bogus"], "unrecognized arguments: --bogus"),
        (["nosuchcommand"], "invalid choice"),
        ([], "required"),
        (["presets", "s9"], 'unknown preset "s9"'),
        (["sweep", "--preset", "s2"], "required: --vary"),
        (["reproduce", "--all"], "unrecognized arguments: --all"),
        (["bench"], "invalid choice"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(capsys, argv, fragment):
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert fragment in _single_error_line(err)


def test_cli_bad_toml_file(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[canvas\neta = 0.3\n")
    code, _, err = _run(capsys, "simulate", str(bad))
    assert code == 2
    line = _single_error_line(err)
    assert str(bad) in line and "malformed TOML" in line and "line 1" in line
    code, _, err = _run(capsys, "simulate", str(tmp_path / "missing.toml"))
    assert code == 2 and "no such scenario file" in _single_error_line(err)


def test_cli_warning_then_error(capsys):
    code, _, err = _run(capsys, "simulate", "--preset", "s2", "--set", "canvas.eta=0.8",
                        "--set", "canvas.alpha=0.5")
    assert code == 2
    _single_error_line(err)  # the error stops validation before any warning


# -- the CLI's plumbing around simulate(), with a stand-in simulator ---------------------------


class _FakeResult:
    def __init__(self, status: str):
        self.status, self.message = status, ("" if status == "dry" else "stopped early")
        self.outputs = {"total_time_s": 5.98, "stroke_length_cm": 25.0, "reached_hard_point": True}
        self.written: list[Path] = []

    @property
    def ok(self) -> bool:
        return self.status == "dry"

    def to_json_dict(self):
        return {"status": self.status, "message": self.message, **self.outputs, "x": np.float64(1.5)}

    def write(self, out_dir):
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "outputs.json").write_text("{}")
        self.written.append(out)


@pytest.fixture
def fake_simulate(monkeypatch):
    import vangogh_codegen
    from vangogh_codegen.runtime.errors import SimulationError

    calls: dict = {}

    def install(kind: str):
        def simulate(scenario):
            calls["scenario"] = scenario
            if kind == "raise":
                calls["result"] = _FakeResult("singular")
                raise SimulationError("the arm reached a singular configuration", calls["result"])
            calls["result"] = _FakeResult(kind)
            return calls["result"]

        monkeypatch.setattr(vangogh_codegen, "simulate", simulate, raising=False)
        return calls

    return install


def test_cli_simulate_json_with_overrides(capsys, fake_simulate, tmp_path):
    import json

    calls = fake_simulate("dry")
    code, out, err = _run(capsys, "simulate", "--preset", "s2", "--set", "canvas.eta=0.3", "--json",
                          "--out", str(tmp_path / "run"))
    assert code == 0 and err == ""
    assert json.loads(out)["stroke_length_cm"] == 25.0
    assert P(calls["scenario"], "eta") == 3e-4
    assert calls["result"].written == [tmp_path / "run"]


def test_cli_simulate_table_and_warning_line(capsys, fake_simulate):
    fake_simulate("dry")
    code, out, err = _run(capsys, "simulate", "--preset", "s2", "--set", "canvas.eta=0.8")
    assert code == 0
    assert "stroke_length_cm" in out and "25" in out
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vangogh: warning: canvas.eta = 0.8")


def test_cli_simulation_error_writes_partial_result(capsys, fake_simulate, tmp_path):
    calls = fake_simulate("raise")
    code, _, err = _run(capsys, "simulate", "--preset", "s2", "--out", str(tmp_path / "partial"))
    assert code == 1
    line = _single_error_line(err)
    assert "singular configuration" in line and str(tmp_path / "partial") in line
    assert calls["result"].written == [tmp_path / "partial"]


def test_cli_unfinished_run_exits_1(capsys, fake_simulate):
    fake_simulate("t_max")
    code, out, err = _run(capsys, "simulate", "--preset", "s2")
    assert code == 1 and "t_max" in out
    assert "status t_max" in _single_error_line(err)


def test_cli_internal_error_is_one_line(capsys, monkeypatch):
    import vangogh_codegen

    def broken(scenario):
        raise RuntimeError("boom")

    monkeypatch.setattr(vangogh_codegen, "simulate", broken, raising=False)
    monkeypatch.delenv("VANGOGH_DEBUG", raising=False)
    code, _, err = _run(capsys, "simulate", "--preset", "s2")
    assert code == 1 and "internal error: RuntimeError: boom" in _single_error_line(err)


def test_cli_generate_check_with_a_stand_in_pipeline(capsys, monkeypatch, tmp_path):
    fake = types.ModuleType("vangogh_codegen.codegen.pipeline")
    fake.check = lambda out: "" if (Path(out) / "ok").exists() else "--- a\n+++ b\n@@ -1 +1 @@\n-x\n+y\n"
    fake.generate = lambda out: [Path(out) / "ok"]
    monkeypatch.setitem(sys.modules, "vangogh_codegen.codegen.pipeline", fake)
    code, out, err = _run(capsys, "generate", "--check", "--out", str(tmp_path))
    assert code == 1 and "+y" in out and "out of date" in _single_error_line(err)
    (tmp_path / "ok").write_text("")
    code, out, err = _run(capsys, "generate", "--check", "--out", str(tmp_path))
    assert code == 0 and "up to date" in out and err == ""
    code, out, _ = _run(capsys, "generate", "--out", str(tmp_path))
    assert code == 0 and "wrote 1 files" in out
