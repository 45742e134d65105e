"""Scenario layer: units, presets, SI values and the key table.

Overrides, files, validation and warnings are in test_scenario_input.py, the CLI's input paths in
test_scenario_cli.py. The simulator itself is not exercised here.
"""

from __future__ import annotations

import math
import pickle
import warnings

import numpy as np
import pytest

from vangogh_codegen import units
from vangogh_codegen.scenario import (
    KEYS,
    Scenario,
    keys_markdown,
    preset_names,
)


PRESETS = [
    "s1", "s2", "s2-k2-0.6", "s2-one-sided", "s3-eta-0.3", "s3-eta-0.4",
    "s4-deformation-control", "s5-speed-control", "s6-quality-control", "s7-approach", "s7-approach-far",
    "s8-tilted-brush",
]  # fmt: skip
#: the presets of the models beyond the thesis's arm (issue 15): listed, loaded and round-tripped too
MODEL_PRESETS = ["s9-two-axis-curve"]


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
    assert preset_names() == sorted(PRESETS + MODEL_PRESETS)
    listed = Scenario.presets()
    assert list(listed) == sorted(PRESETS + MODEL_PRESETS)
    assert all(desc and "\n" not in desc for desc in listed.values())


@pytest.mark.parametrize("name", PRESETS + MODEL_PRESETS)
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
    controlled = name.startswith(("s4", "s5", "s6", "s7", "s8"))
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
    assert p.shape == (len(s.layout.parameters),) == (70,) and p.dtype == float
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
    "ap_on": "control.approach.enabled", "ap_y": "control.approach.y", "ap_v": "control.approach.speed",
    "ap_T": "control.approach.time", "ap_kp": "control.approach.kp", "ap_kd": "control.approach.kd",
    **{f"ap_{n}": f"robot.{n}" for n in ("q1", "q2", "dq1", "dq2")},
}  # fmt: skip
#: P entries set by a choice key: the index of its value among the layout's choices
CHOICE_VIEW = {"hard_held": ("brush.hard_point", ("one_sided", "held")),
               "g_hard": ("brush.width_reading", ("length", "hard_point"))}


@pytest.mark.parametrize("name", [*(n for n in PRESETS if not n.startswith("s8")), "s1+point_mass"])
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
    # the keys of joints the thesis's arm does not have (arm.L3 ...) are unset: None
    assert all(type(si[k.name]) is {"float": float, "bool": bool, "choice": str}[k.kind] for k in KEYS
               if si[k.name] is not None)
    assert [k.name for k in KEYS if si[k.name] is None] == [k.name for k in KEYS if k.default_doc.startswith("unset")]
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
    s4, s5, s6 = (Scenario.preset(n) for n in PRESETS[6:9])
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
