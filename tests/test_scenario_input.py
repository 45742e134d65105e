"""Scenario layer: overrides, TOML files and ``extends``, validation messages and warnings.

(Split from test_scenario.py.) The simulator itself is not exercised here.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from vangogh_codegen.scenario import (
    KEYS,
    Scenario,
    ScenarioError,
    ScenarioWarning,
)


def P(scenario: Scenario, name: str) -> float:
    return float(scenario.hybrid_parameters()[scenario.layout.parameter(name)])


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
