"""Drawings (the format, its validation) and the planner (smoothing, resampling, order): no simulation."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from vangogh_codegen.painting import DrawingError, drawing_from_toml_text, load_drawing, plan
from vangogh_codegen.painting.planner import SPACING, distance_to_path, path_length, resample, smooth_path

GOOD = textwrap.dedent("""
    name = "two strokes"
    extends = "s6-quality-control"

    [canvas]
    eta = 0.3

    [[stroke]]
    path = [[-30.0, 0.0], [-20.0, 0.0]]
    colour = "#C03020"

    [[stroke]]
    path = [[-30, 5], [-25, 7], [-18, 6]]
    colour = "#2040c0"
    control.speed.vy_cm_s = 4.0
""")


def _stroke(fields: str) -> str:
    return "[[stroke]]\n" + textwrap.dedent(fields)


def test_a_drawing_is_read():
    d = drawing_from_toml_text(GOOD, source="d.toml")
    assert d.name == "two strokes" and len(d.strokes) == 2
    s1, s2 = d.strokes
    assert (s1.index, s2.index) == (1, 2)
    np.testing.assert_allclose(s1.points, [[-0.30, 0.0], [-0.20, 0.0]])  # cm -> m
    assert s1.colour == "#c03020" and s1.rgb == pytest.approx((0xc0 / 255, 0x30 / 255, 0x20 / 255))
    # the drawing's sections and extends are the base scenario of every stroke
    assert d.base.get("canvas.eta") == 0.3 and d.base.get("control.quality.enabled") is True
    # a stroke's own keys are that stroke's only
    assert s2.settings == {"control.speed.vy_cm_s": 4.0}
    assert s2.scenario.get("control.speed.vy_cm_s") == 4.0
    assert s1.scenario.get("control.speed.vy_cm_s") == d.base.get("control.speed.vy_cm_s") != 4.0
    assert s2.scenario.get("canvas.eta") == 0.3


def test_stroke_settings_as_a_sub_table():
    d = drawing_from_toml_text(_stroke("""
        path = [[-30, 0], [-20, 0]]
        colour = "#000000"
        [stroke.control.quality]
        phi_ml_cm = 0.4
    """))
    assert d.strokes[0].scenario.get("control.quality.phi_ml_cm") == 0.4


def test_a_drawing_file(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text(GOOD.replace('name = "two strokes"\n', ""))
    d = load_drawing(p)
    assert d.name == "mine" and d.source == str(p)


OK_STROKE = 'path = [[-30, 0], [-20, 0]]\ncolour = "#ffffff"\n'

BAD = {
    # case: (text, words the one-line message must hold)
    "empty path": (_stroke('path = []\ncolour = "#ffffff"'), ["stroke 1", "path", "empty"]),
    "one point": (_stroke('path = [[-30, 0]]\ncolour = "#ffffff"'), ["stroke 1", "path", "one point"]),
    "out of reach": (_stroke('path = [[-30, 0], [-90, 0]]\ncolour = "#ffffff"'),
                     ["stroke 1", "path[1]", "out of reach", "arm.L1 + arm.L2 + brush.length"]),
    "malformed colour": (_stroke('path = [[-30, 0], [-20, 0]]\ncolour = "red"'), ["stroke 1", "colour", '"red"']),
    "short colour": (_stroke(OK_STROKE) + _stroke('path = [[-30, 0], [-20, 0]]\ncolour = "#fffff"'),
                     ["stroke 2", "colour", "#rrggbb"]),
    "colour as number": (_stroke('path = [[-30, 0], [-20, 0]]\ncolour = 3'), ["stroke 1", "colour"]),
    "no colour": (_stroke('path = [[-30, 0], [-20, 0]]\ncolor = "#ffffff"'), ["stroke 1", "no colour"]),
    "no path": (_stroke('colour = "#ffffff"'), ["stroke 1", "no path"]),
    "not TOML": ("this is [ not toml", ["malformed TOML"]),
    "unknown stroke key": (_stroke(OK_STROKE + "speed = 3"), ["stroke 1", '"speed"', "unknown"]),
    "unknown scenario key in a stroke": (_stroke(OK_STROKE + "control.speed.vy = 3"),
                                         ["stroke 1", '"control.speed.vy"']),
    "a stroke key out of range": (_stroke(OK_STROKE + "control.speed.kp = -3"), ["stroke 1", "control.speed.kp"]),
    "a point not a pair": (_stroke('path = [[-30, 0, 1], [-20, 0]]\ncolour = "#ffffff"'), ["stroke 1", "path[0]"]),
    "a point not numbers": (_stroke('path = [[-30, 0], [-20, "a"]]\ncolour = "#ffffff"'), ["stroke 1", "path[1]"]),
    "a point a flag": (_stroke('path = [[-30, 0], [-20, true]]\ncolour = "#ffffff"'), ["stroke 1", "path[1]"]),
    "a path not a list": (_stroke('path = "up"\ncolour = "#ffffff"'), ["stroke 1", "path"]),
    "zero length": (_stroke('path = [[-30, 0], [-30, 0]]\ncolour = "#ffffff"'), ["stroke 1", "zero length"]),
    "unknown top-level key": ("strokes = 3", ['"strokes"', 'did you mean "stroke"']),
    "no strokes": ('name = "x"', ["no strokes"]),
    "stroke not tables": ("stroke = 3", ["stroke", "array of tables"]),
    "bad section value": ("[canvas]\neta = -1\n" + _stroke(OK_STROKE), ["canvas.eta"]),
    "unknown section": ("[paint]\nx = 1\n" + _stroke(OK_STROKE), ['"paint"']),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_drawing_is_one_line_naming_the_stroke_and_field(case):
    text, words = BAD[case]
    with pytest.raises(DrawingError) as info:
        drawing_from_toml_text(text, source="bad.toml")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("bad.toml: "), msg
    for w in words:
        assert w in msg, (w, msg)


def test_a_missing_file_and_a_binary_file(tmp_path):
    with pytest.raises(DrawingError, match="no such drawing"):
        load_drawing(tmp_path / "none.toml")
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(DrawingError, match="bin.toml"):
        load_drawing(p)


def test_reach_is_the_stretched_arm_from_the_shoulder():
    """The reach limit, computed here from the key values: a point just inside passes, just outside fails."""
    d = drawing_from_toml_text(_stroke(OK_STROKE))
    s = d.base
    R = s.get_si("arm.L1") + s.get_si("arm.L2") + s.get_si("brush.length")
    y_edge = -math.sqrt(R ** 2 - s.get_si("canvas.x") ** 2) * 100  # cm
    drawing_from_toml_text(_stroke(f'path = [[-30, 0], [{y_edge * 0.999}, 0]]\ncolour = "#ffffff"'))
    with pytest.raises(DrawingError, match="out of reach"):
        drawing_from_toml_text(_stroke(f'path = [[-30, 0], [{y_edge * 1.001}, 0]]\ncolour = "#ffffff"'))
    # z counts too
    with pytest.raises(DrawingError, match=r"path\[1\].*out of reach"):
        drawing_from_toml_text(_stroke(f'path = [[0, 0], [0, {-y_edge * 1.001}]]\ncolour = "#ffffff"'))


# ----------------------------------------------------------------------------------------------
# the planner
# ----------------------------------------------------------------------------------------------


def test_the_smooth_path_passes_through_the_drawn_points():
    rng = np.random.default_rng(1)
    pts = np.cumsum(rng.uniform(0.005, 0.05, (7, 2)) * rng.choice([-1, 1], (7, 2)), axis=0)
    smooth = smooth_path(pts, subdivisions=16)
    np.testing.assert_allclose(smooth[::16], pts, atol=1e-15)


def test_the_smooth_path_of_points_on_a_circle_is_the_circle():
    """Closed form: 13 points on a circle of radius 5 cm; the spline stays within 0.2 % of the radius."""
    a = np.linspace(0, 1.5 * np.pi, 13)
    r = 0.05
    pts = np.column_stack([r * np.cos(a), r * np.sin(a)])
    smooth = smooth_path(pts)
    inner = smooth[32:-32]  # the end segments depend on the reflected end points
    assert np.max(np.abs(np.hypot(*inner.T) - r)) < 2e-3 * r


def test_no_corner_after_smoothing():
    """A polyline with a 90 degree corner: the resampled smooth path turns by under 10 degrees per mm."""
    path = resample(smooth_path(np.array([[0.0, 0.0], [0.05, 0.0], [0.05, 0.05]])))
    d = np.diff(path, axis=0)
    turn = np.degrees(np.abs(np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0])))))
    assert turn.max() < 10
    # it passes through the corner, bulging outward a little, never far (no loop, no overshoot of a leg)
    legs = np.array([[0.0, 0.0], [0.05, 0.0], [0.05, 0.05]])
    assert np.min(np.hypot(*(path - legs[1]).T)) < SPACING  # resampled: within a sample of it
    assert np.max(distance_to_path(path, legs)) < 0.1 * 0.05


def test_a_two_point_path_stays_straight():
    path = resample(smooth_path(np.array([[-0.3, 0.01], [-0.2, 0.04]])))
    assert path_length(path) == pytest.approx(math.hypot(0.1, 0.03), rel=1e-12)
    assert np.max(distance_to_path(path, np.array([[-0.3, 0.01], [-0.2, 0.04]]))) < 1e-15


def test_resampling_spacing():
    path = resample(smooth_path(np.array([[0.0, 0.0], [0.03, 0.01], [0.05, 0.04], [0.02, 0.07]])))
    seg = np.hypot(*np.diff(path, axis=0).T)
    assert seg.max() <= SPACING * (1 + 1e-9)
    assert seg.max() - seg.min() < 0.05 * SPACING  # equal arc length (chords of a curve: nearly equal)


def test_repeated_points_are_dropped():
    pts = np.array([[0.0, 0.0], [0.0, 0.0], [0.02, 0.0], [0.02, 0.0], [0.04, 0.01]])
    smooth = smooth_path(pts)
    assert np.all(np.isfinite(smooth))


def test_distance_to_path_against_brute_force():
    rng = np.random.default_rng(2)
    path = rng.uniform(-1, 1, (6, 2))
    q = rng.uniform(-1.5, 1.5, (40, 2))
    dense = np.vstack([a + np.linspace(0, 1, 20001)[:, None] * (b - a) for a, b in zip(path[:-1], path[1:])])
    brute = np.min(np.hypot(q[:, None, 0] - dense[None, :, 0], q[:, None, 1] - dense[None, :, 1]), axis=1)
    np.testing.assert_allclose(distance_to_path(q, path), brute, atol=2e-4)
    assert np.all(distance_to_path(q, path) <= brute + 1e-12)


def test_plan_keeps_the_order_and_measures_the_travel():
    d = drawing_from_toml_text(GOOD)
    p = plan(d)
    assert [x.index for x in p] == [1, 2]
    np.testing.assert_allclose(p[0].start, [-0.30, 0.0])
    np.testing.assert_allclose(p[0].path[-1], [-0.20, 0.0])
    assert p[0].travel == 0.0
    assert p[1].travel == pytest.approx(math.hypot(0.10, 0.05))
    assert p[0].length == pytest.approx(0.10)


# ----------------------------------------------------------------------------------------------
# the SVG subset
# ----------------------------------------------------------------------------------------------

SVG = """<svg xmlns="http://www.w3.org/2000/svg">
  <rect x="0" y="0" width="10" height="10" fill="white"/>
  <path id="a" d="M -60 300 L -60 220" stroke="#d02010" fill="none"/>
  <g><path d="M 0,320 C 20,300 -20,260 0,220 m 60 0 l 0 -60" style="fill:none;stroke:#13d"/></g>
</svg>"""


def test_svg_strokes(tmp_path):
    from vangogh_codegen.painting.svg import BEZIER_SAMPLES

    p = tmp_path / "d.svg"
    p.write_text(SVG)
    d = load_drawing(p)
    assert [(s.index, s.colour) for s in d.strokes] == [(1, "#d02010"), (2, "#1133dd"), (3, "#1133dd")]
    # 1 unit = 1 mm; canvas y = -svg y, z = svg x
    np.testing.assert_allclose(d.strokes[0].points, [[-0.30, -0.06], [-0.22, -0.06]])
    np.testing.assert_allclose(d.strokes[2].points, [[-0.22, 0.06], [-0.16, 0.06]])  # relative m and l
    # the Bezier: its end points and its midpoint by the closed form (P0 + 3 P1 + 3 P2 + P3) / 8
    bez = d.strokes[1].points
    assert len(bez) == 1 + BEZIER_SAMPLES
    mid = (np.array([0, 320]) + 3 * np.array([20, 300]) + 3 * np.array([-20, 260]) + np.array([0, 220])) / 8
    np.testing.assert_allclose(bez[BEZIER_SAMPLES // 2], [-mid[1] / 1000, mid[0] / 1000], atol=1e-15)


def test_svg_in_a_toml_drawing(tmp_path):
    (tmp_path / "d.svg").write_text(SVG)
    (tmp_path / "d.toml").write_text('svg = "d.svg"\n[canvas]\neta = 0.3\n' + _stroke(OK_STROKE))
    d = load_drawing(tmp_path / "d.toml")
    assert len(d.strokes) == 4 and d.strokes[0].colour == "#ffffff"  # the [[stroke]]s first
    assert d.strokes[3].scenario.get("canvas.eta") == 0.3


@pytest.mark.parametrize("body, words", [
    ('<path d="M 0 300 Q 10 10 0 200" stroke="#000000"/>', ["path 1", "'Q'", "not supported"]),
    ('<path d="M 0 300 L 0 200"/>', ["path 1", "no stroke colour"]),
    ('<path d="M 0 300 L 0 200" stroke="black"/>', ["stroke 1", "colour", '"black"']),
    ('<path d="L 0 200" stroke="#000000"/>', ["path 1", "must start with M"]),
    ('<path d="M 0 300 L 0" stroke="#000000"/>', ["path 1", "needs 2 numbers"]),
    ('<path d="M 0 300" stroke="#000000"/>', ["stroke 1", "one point"]),
    ('<path d="M 0 300 L 0 200" stroke="#000000" transform="scale(2)"/>', ["transform"]),
    ('<path d="M 0 300 L 0 900" stroke="#000000"/>', ["stroke 1", "out of reach"]),
])
def test_bad_svg(tmp_path, body, words):
    p = tmp_path / "bad.svg"
    p.write_text(f'<svg xmlns="http://www.w3.org/2000/svg">{body}</svg>')
    with pytest.raises(DrawingError) as info:
        load_drawing(p)
    msg = str(info.value)
    assert "\n" not in msg and str(p) in msg and all(w in msg for w in words), msg


def test_not_svg(tmp_path):
    p = tmp_path / "x.svg"
    p.write_text("<svg><path")
    with pytest.raises(DrawingError, match="not an SVG file"):
        load_drawing(p)
    p.write_text("<html/>")
    with pytest.raises(DrawingError, match="root element is <html>"):
        load_drawing(p)
