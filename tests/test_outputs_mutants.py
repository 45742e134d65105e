"""Checks of vangogh_codegen/results/outputs.py added for its mutation run (docs/MUTANTS.md): the
output columns against the thesis's Tables 4.6 and 5.1, and hand-computed outputs and notes on small
hand-made runs (no simulator)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vangogh_codegen.report import Event, series_from_columns
from vangogh_codegen.results.outputs import (
    OUTPUT_COLUMN,
    OUTPUT_COLUMNS,
    OUTPUT_KEYS,
    QUALITY_BIN,
    OutputColumn,
    StrokeEnds,
    _finite,
    compute_outputs_with_notes,
    contact_intervals,
    event_time,
    outputs_with_notes,
    quality_cv,
    quality_cv_from_stroke,
    stretch_edges,
)

CM, ML = 1e-2, 1e-6  # m per cm, m^3 per mL (hand conversions, independent of units.py)

# Table 4.6 of the thesis (names and units of the outputs; cm2 written cm^2, "S" as s)
TABLE_4_6 = (("total time", "s"), ("stroke length", "cm"), ("average painting speed", "cm/s"),
             ("paint area", "cm^2"), ("paint consumption", "cm^2/mL"), ("paint quality", "mL/cm"))
# the unit each key names in its suffix
KEY_SUFFIX = {"s": "_s", "cm": "_cm", "cm/s": "_cm_s", "cm^2": "_cm2", "cm^2/mL": "_cm2_per_mL",
              "mL/cm": "_mL_per_cm", "1": "_cv"}


def test_columns_are_table_4_6_in_order():
    for col, (name, unit) in zip(OUTPUT_COLUMNS, TABLE_4_6):
        assert col.label == name.replace("average", "avg"), col
        assert col.unit == unit and col.header == f"{col.label} ({unit})"
    assert OUTPUT_KEYS[:6] == ("total_time_s", "stroke_length_cm", "average_painting_speed_cm_s",
                               "paint_area_cm2", "paint_consumption_cm2_per_mL", "paint_quality_mL_per_cm")


def _abbreviates(word: str, key_word: str) -> bool:
    """'avg' abbreviates 'average': same first letter, the letters in order."""
    it = iter(key_word)
    return word[0] == key_word[0] and all(ch in it for ch in word)


@pytest.mark.parametrize("col", OUTPUT_COLUMNS, ids=lambda c: c.key)
def test_column_unit_and_label_follow_its_key(col):
    """The key names the display unit in its suffix, and the label is the key's words in plain text."""
    if col.unit:
        assert col.key.endswith(KEY_SUFFIX[col.unit]), col
        assert col.header == f"{col.label} ({col.unit})"
    else:  # the one flag: no unit, its header is the bare label
        assert col.key == "reached_hard_point" and col.header == col.label
    key_words = col.key.lower().split("_")
    words = col.label.lower().split()
    assert words and all(any(_abbreviates(w, k) for k in key_words) for w in words), col
    assert OUTPUT_COLUMN[col.key] is col


def test_column_digits():
    """Decimals in tables: Table 5.1's row at eta = 0.2 reads as the thesis prints it (two decimals);
    the paint quality (below 1 mL/cm: 12.8 mL over 25 cm is 0.512) and the event times (ms) take
    three; the flag none."""
    row = {"total_time_s": 5.98, "stroke_length_cm": 25.0, "average_painting_speed_cm_s": 25.0 / 5.98,
           "paint_area_cm2": 52.0, "paint_consumption_cm2_per_mL": 52.0 / 12.8}
    printed = {k: f"{v:.{OUTPUT_COLUMN[k].digits}f}" for k, v in row.items()}
    assert printed == {"total_time_s": "5.98", "stroke_length_cm": "25.00", "average_painting_speed_cm_s": "4.18",
                       "paint_area_cm2": "52.00", "paint_consumption_cm2_per_mL": "4.06"}
    assert OutputColumn("k", "l", "u").digits == 2
    assert f"{12.8 / 25:.{OUTPUT_COLUMN['paint_quality_mL_per_cm'].digits}f}" == "0.512"
    assert OUTPUT_COLUMN["paint_quality_cv"].digits == 2
    for k in ("t_contact_s", "t_hard_point_s", "t_dry_s"):
        assert OUTPUT_COLUMN[k].digits == 3  # 1 ms
    assert OUTPUT_COLUMN["reached_hard_point"].digits is None


def test_column_is_frozen_and_header_is_a_property():
    col = OUTPUT_COLUMNS[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        col.label = "x"  # type: ignore[misc]
    assert isinstance(col.header, str)


# ----------------------------------------------------------------------------------------------
# Outputs on small hand-made runs
# ----------------------------------------------------------------------------------------------



def _run(phase, s_len, V, t=None, area=None):
    """A series with these phases, painted lengths (m) and volumes (m^3), 1 s apart."""
    n = len(phase)
    t = np.arange(n, dtype=float) if t is None else t
    area = np.asarray(s_len, dtype=float) * 2 * CM if area is None else area
    return series_from_columns(dict(t=t, phase=np.asarray(phase), s_len=s_len, V=V, area=area))


def test_finite():
    assert _finite("2.5") == 2.5 and _finite(3) == 3.0
    assert _finite(None) is None and _finite("x") is None
    assert _finite(math.inf) is None and _finite(math.nan) is None and _finite(-math.inf) is None


def test_event_time_first_entry_and_legacy_start():
    ev = [Event.start(0.0), Event("spring", 1.0, "approach", 0), Event("snubber", 2.0, "spring", 1),
          Event("spring", 3.0, "snubber", 2)]
    assert event_time(ev, ("spring", "snubber")) == 1.0
    assert event_time(ev, ("snubber",)) == 2.0
    assert event_time(ev, ("hard",)) is None
    assert event_time([Event("start", 0.5, "spring", -1)], ("spring",)) == 0.5  # Event("start", t0, phase)
    assert event_time([Event.start(0.25, "spring")], ("spring",)) == 0.25
    assert event_time([Event("dry", math.inf, "spring", 3)], ("dry",)) is None


def test_contact_intervals():
    # approach, spring, spring, approach (lift-off), spring, dry (terminal closes the stroke)
    s = _run([0, 1, 1, 0, 1, -1], np.zeros(6), np.zeros(6))
    assert contact_intervals(s).tolist() == [False, True, False, False, True]


def test_stretch_edges_half_bin_rule():
    b = QUALITY_BIN
    assert b == 0.01  # 1 cm stretches
    np.testing.assert_allclose(stretch_edges(0.0, 0.03), [0.0, 0.01, 0.02, 0.03])
    np.testing.assert_allclose(stretch_edges(0.0, 0.0349), [0.0, 0.01, 0.02, 0.03])  # 0.49 bin: left out
    np.testing.assert_allclose(stretch_edges(0.0, 0.035), [0.0, 0.01, 0.02, 0.03, 0.035])  # half a bin: kept
    np.testing.assert_allclose(stretch_edges(0.1, 0.12, 0.005), [0.1, 0.105, 0.11, 0.115, 0.12])
    # exactly half a bin (binary fractions, no rounding): kept; just under half: left out
    assert stretch_edges(0.0, 0.625, 0.25).tolist() == [0.0, 0.25, 0.5, 0.625]
    assert stretch_edges(0.0, 0.5 + 0.125 - 2.0**-20, 0.25).tolist() == [0.0, 0.25, 0.5]
    assert stretch_edges(0.0, 0.75, 0.25).tolist() == [0.0, 0.25, 0.5, 0.75]  # a whole last bin once


def _linear_stroke(n_cm, dep_per_cm):
    """Painting from s = 0 to n_cm cm, one sample per cm, dep_per_cm[i] mL on the i-th cm."""
    s_len = np.arange(n_cm + 1) * CM
    V = 10 * ML - np.concatenate([[0.0], np.cumsum(dep_per_cm)]) * ML
    return _run(np.ones(n_cm + 1, int), s_len, V)


def test_quality_cv_hand_values():
    cv, note = quality_cv(_linear_stroke(4, [0.2, 0.2, 0.2, 0.2]))
    assert cv == pytest.approx(0.0, abs=1e-12) and note == ""
    # 0.1 and 0.3 mL/cm: mean 0.2, std 0.1
    cv, note = quality_cv(_linear_stroke(2, [0.1, 0.3]))
    assert cv == pytest.approx(0.5, rel=1e-12) and note == ""
    # 2 cm stretches over 4 cm: (0.1 + 0.3) / 2 and (0.5 + 0.7) / 2 mL/cm: mean 0.4, std 0.2
    cv, _ = quality_cv(_linear_stroke(4, [0.1, 0.3, 0.5, 0.7]), 2 * CM)
    assert cv == pytest.approx(0.5, rel=1e-12)


def test_quality_cv_last_short_stretch_is_per_length():
    # 2.5 cm at a uniform 0.2 mL/cm: the last stretch is half a bin, with half the paint: CV 0
    s = _run(np.ones(4, int), np.array([0.0, 1.0, 2.0, 2.5]) * CM, (10 - 0.2 * np.array([0.0, 1.0, 2.0, 2.5])) * ML)
    cv, note = quality_cv(s)
    assert cv == pytest.approx(0.0, abs=1e-9) and note == ""
    # 0.2 mL/cm on the first 2 cm, 0.4 on the last half cm: qualities 0.2, 0.2, 0.4
    s["V"][-1] = (10 - 0.4 - 0.2) * ML
    q = np.array([0.2, 0.2, 0.4])
    assert quality_cv(s)[0] == pytest.approx(q.std() / q.mean(), rel=1e-9)


def test_quality_cv_undefined_notes():
    assert quality_cv(_run([1], [0.0], [1e-6])) == (None, "paint quality CV undefined: fewer than two samples")
    none, note = quality_cv(_run([0, 0, 0], [0.0, 0.0, 0.0], [1e-6] * 3))
    assert none is None and "no stroke" in note
    none, note = quality_cv(_linear_stroke(1, [0.2]))  # one 1 cm stretch
    assert none is None and note == "paint quality CV undefined: the stroke is shorter than two 1 cm stretches"
    none, note = quality_cv(_linear_stroke(3, [0.0, 0.0, 0.0]))
    assert none is None and note == "paint quality CV undefined: no paint deposited along the stroke"


def test_quality_cv_leaves_out_non_contact_and_nan_samples():
    # approach samples before (s_len 0, V full) and a NaN sample inside: the same CV as without them
    base = _linear_stroke(2, [0.1, 0.3])
    s = np.concatenate([_run([0, 0], [0.0, 0.0], [10 * ML] * 2, t=np.array([-2.0, -1.0])), base])
    assert quality_cv(s)[0] == pytest.approx(0.5, rel=1e-12)
    # uniform 0.2 mL/cm sampled at 0, 0.4, 1.2, 2 cm, V not recorded at 1.2 cm: the edge at 1 cm is
    # interpolated between 0.4 and 2 cm, the same V (linear in s), CV 0
    s_cm = np.array([0.0, 0.4, 1.2, 2.0])
    s3 = _run(np.ones(4, int), s_cm * CM, (10 - 0.2 * s_cm) * ML)
    s3["V"][2] = np.nan
    cv, note = quality_cv(s3)
    assert cv == pytest.approx(0.0, abs=1e-9) and note == ""


@dataclasses.dataclass
class _Stroke:
    n: int
    n_bounds: int
    s0: float
    s_end: float
    vol_end: float
    n_edges: int
    edge_vol: np.ndarray


def test_quality_cv_from_stroke_matches_the_samples():
    V = np.array([10.0, 9.9, 9.6]) * ML  # 0.1 then 0.3 mL/cm
    assert quality_cv_from_stroke(_Stroke(3, 3, 0.0, 0.02, V[-1], 3, V))[0] == pytest.approx(0.5, rel=1e-12)
    # the edges past n_edges take the final volume: the same stroke with the last edge not stored
    assert quality_cv_from_stroke(_Stroke(3, 3, 0.0, 0.02, V[-1], 2, V[:2]))[0] == pytest.approx(0.5, rel=1e-12)
    # more edges stored than the stroke has: only the stroke's are read
    big = np.concatenate([V, [0.0, 0.0]])
    assert quality_cv_from_stroke(_Stroke(3, 3, 0.0, 0.02, V[-1], 5, big))[0] == pytest.approx(0.5, rel=1e-12)
    assert quality_cv_from_stroke(_Stroke(1, 0, 0.0, 0.0, 0.0, 0, V))[1].endswith("fewer than two samples")
    assert quality_cv_from_stroke(_Stroke(2, 1, 0.0, 0.0, 0.0, 0, V))[1].endswith("(no contact samples)")
    assert "shorter than two 1 cm" in quality_cv_from_stroke(_Stroke(3, 2, 0.0, 0.01, V[1], 2, V))[1]


def test_stroke_ends():
    assert StrokeEnds.of_series(_run([], [], [])) == StrokeEnds(0)
    with pytest.raises(dataclasses.FrozenInstanceError):  # a value: the C outputs build one too
        StrokeEnds(0).n = 1  # type: ignore[misc]
    e = StrokeEnds(0)
    assert all(math.isnan(v) for v in (*e.t, *e.s_len, *e.area, e.V_end)) and e.in_hard is False
    s = _run([0, 1, 3, -1], [0.0, 0.0, 0.01, 0.02], [4.0, 4.0, 3.0, 2.0], t=np.array([0.5, 1.0, 2.0, 3.5]))
    e = StrokeEnds.of_series(s)
    assert (e.n, e.t, e.s_len, e.area, e.V_end, e.in_hard) == (4, (0.5, 3.5), (0.0, 0.02), (0.0, 0.02 * 2 * CM),
                                                            2.0, True)
    assert StrokeEnds.of_series(_run([0, 1, 2], [0.0] * 3, [1.0] * 3)).in_hard is False


def _outputs(ends, events=(), V_max=10 * ML, cv=lambda: (0.25, "")):
    return outputs_with_notes(ends, cv, list(events), V_max)


def test_outputs_hand_values():
    # 2 s to 6 s, 0.01 m to 0.21 m painted (s_len starts at 1 cm), 4e-4 to 6e-4 m^2, V 10 -> 4 mL
    ends = StrokeEnds(5, (2.0, 6.0), (0.01, 0.21), (4e-4, 6e-4), 4 * ML, False)
    ev = [Event.start(2.0), Event("spring", 3.0, "approach", 0), Event("dry", 6.0, "spring", 2)]
    o, notes = _outputs(ends, ev)
    assert notes == []
    assert o["total_time_s"] == pytest.approx(4.0)
    assert o["stroke_length_cm"] == pytest.approx(20.0)
    assert o["average_painting_speed_cm_s"] == pytest.approx(5.0)
    assert o["paint_area_cm2"] == pytest.approx(2.0)
    assert o["paint_consumption_cm2_per_mL"] == pytest.approx(0.2)
    assert o["paint_quality_mL_per_cm"] == pytest.approx(6.0 / 20.0)
    assert o["paint_quality_cv"] == 0.25
    assert (o["t_contact_s"], o["t_hard_point_s"], o["t_dry_s"], o["reached_hard_point"]) == (3.0, None, 6.0, False)
    # a first s_len / area not recorded counts as 0
    o, _ = _outputs(StrokeEnds(5, (2.0, 6.0), (math.nan, 0.21), (math.nan, 6e-4), 4 * ML), ev)
    assert o["stroke_length_cm"] == pytest.approx(21.0) and o["paint_area_cm2"] == pytest.approx(6.0)


def test_outputs_hard_point_from_samples_or_events():
    ends = StrokeEnds(3, (0.0, 1.0), (0.0, 0.01), (0.0, 1e-4), 9 * ML, True)
    o, _ = _outputs(ends, [Event.start(0.0, "spring")])
    assert o["reached_hard_point"] is True and o["t_hard_point_s"] is None
    o, _ = _outputs(dataclasses.replace(ends, in_hard=False), [Event.start(0.0, "spring"), Event("hard", 0.5, "snubber", 1)])
    assert o["reached_hard_point"] is True and o["t_hard_point_s"] == 0.5
    o, notes = _outputs(StrokeEnds(0, in_hard=True), [Event("hard", 0.5, "snubber", 1)])
    assert o["reached_hard_point"] is True and notes == ["no samples recorded: outputs undefined"]
    o, notes = _outputs(StrokeEnds(0), [])
    assert o == {k: (False if k == "reached_hard_point" else None) for k in OUTPUT_KEYS}
    assert notes == ["no samples recorded: outputs undefined"]
    assert compute_outputs_with_notes(_run([0, 0], [0.0, 0.0], [1.0, 1.0]), [], 1.0)[0]["reached_hard_point"] is False
    o, _ = compute_outputs_with_notes(_run([0, 3], [0.0, 0.0], [1.0, 1.0]), [], 1.0)
    assert o["reached_hard_point"] is True  # a sample in hard, no hard event


def test_outputs_undefined_and_their_notes():
    ev = [Event.start(0.0), Event("spring", 1.0, "approach", 0)]
    calls = []

    def cv():
        calls.append(1)
        return None, "cv note"

    # nothing painted, with and without contact: speed, quality and CV undefined, cv() not called
    for events, why in ((ev, "zero stroke length"), (ev[:1], "no contact")):
        o, notes = outputs_with_notes(StrokeEnds(2, (0.0, 2.0), (0.0, 0.0), (0.0, 0.0), 10 * ML), cv, events, 10 * ML)
        assert notes == [f"{why}: nothing painted, so average painting speed, paint quality and its CV are undefined"]
        assert o["stroke_length_cm"] == 0.0 and o["average_painting_speed_cm_s"] is None
        assert o["paint_quality_mL_per_cm"] is None and o["paint_quality_cv"] is None
        assert o["paint_consumption_cm2_per_mL"] == 0.0
    assert calls == []
    # painted in zero time
    o, notes = outputs_with_notes(StrokeEnds(2, (1.0, 1.0), (0.0, 0.01), (0.0, 1e-4), 9 * ML), cv, ev, 10 * ML)
    assert o["total_time_s"] == 0.0 and o["average_painting_speed_cm_s"] is None
    assert notes == ["average painting speed undefined: zero total time", "cv note"] and calls == [1]
    assert o["paint_quality_mL_per_cm"] == pytest.approx(1.0)  # 1 mL over 1 cm
    # s_len, area, V, t not recorded
    o, notes = _outputs(StrokeEnds(2, (0.0, math.nan), (0.0, math.nan), (0.0, math.nan), math.nan), ev)
    assert notes == ["stroke length undefined: s_len not recorded", "paint area undefined: area not recorded"]
    assert all(o[k] is None for k in ("total_time_s", "stroke_length_cm", "paint_area_cm2",
                                      "paint_consumption_cm2_per_mL", "paint_quality_cv"))
    o, notes = _outputs(StrokeEnds(2, (0.0, 1.0), (0.0, 0.01), (0.0, 1e-4), math.nan), ev)
    assert notes == ["paint quality undefined: final paint volume V not recorded"]
    assert o["paint_quality_mL_per_cm"] is None and o["paint_consumption_cm2_per_mL"] == pytest.approx(0.1)
    # V_max unknown, zero or negative
    for vmax in (None, 0.0, -1e-6, math.nan):
        o, notes = _outputs(StrokeEnds(2, (0.0, 1.0), (0.0, 0.01), (0.0, 1e-4), 9 * ML), ev, V_max=vmax)
        assert notes == [f"V_max = {vmax!r} is not a positive volume: paint consumption and quality undefined"]
        assert o["paint_consumption_cm2_per_mL"] is None and o["paint_quality_mL_per_cm"] is None
        assert o["average_painting_speed_cm_s"] == pytest.approx(1.0) and o["paint_quality_cv"] == 0.25
    o, _ = _outputs(StrokeEnds(2, (0.0, 1.0), (0.0, 0.01), (0.0, 1e-4), 9 * ML), ev, V_max=1e-12)
    assert o["paint_consumption_cm2_per_mL"] == pytest.approx(1e6)  # a tiny positive V_max is a volume
