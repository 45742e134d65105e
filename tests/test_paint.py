"""Painting a drawing that is not in the repository: every stroke in strokes.csv and on canvas.png, failed
strokes as rows, the interim runner against the physics it stands on, the StrokeRunner interface, the CLI."""

from __future__ import annotations

import csv
import json
import textwrap
from dataclasses import dataclass

import numpy as np
import pytest

from vangogh_codegen import Scenario
from vangogh_codegen.cli import main
from vangogh_codegen.painting import (PAINTED, SHORT, PlanarStrokeRunner, StrokeResult, drawing_from_toml_text,
                                      paint, plan)
from vangogh_codegen.painting.planner import SPACING
from vangogh_codegen.report.painting import CANVAS_RGB, compose_canvas
from vangogh_codegen.results import CONTACT_PHASES, OUTPUT_KEYS
from vangogh_codegen.runtime.simulate import simulate

#: strokes apart on the canvas: vertical, curved, one that cannot land (sim.t_max before the first contact),
#: one whose brush runs dry before its end, a straight one drawn downwards at an angle
DRAWING = textwrap.dedent("""
    name = "test drawing"
    extends = "s6-quality-control"

    [[stroke]]
    path = [[-30.0, -6.0], [-22.0, -6.0]]
    colour = "#d02010"

    [[stroke]]
    path = [[-32.0, 0.0], [-27.0, 1.0], [-22.0, 0.5]]
    colour = "#1030d0"
    control.speed.vy_cm_s = 5.0

    [[stroke]]
    path = [[-30.0, 6.0], [-24.0, 6.0]]
    colour = "#10a020"
    sim.t_max = 0.1

    [[stroke]]
    path = [[-40.0, 12.0], [-10.0, 12.0]]
    colour = "#a0a000"
    brush.capacity = 4.0

    [[stroke]]
    path = [[-22.0, 15.0], [-30.0, 20.0]]
    colour = "#802080"
""")


@pytest.fixture(scope="module")
def drawing():
    return drawing_from_toml_text(DRAWING, source="test.toml")


@pytest.fixture(scope="module")
def painting(drawing):
    return paint(drawing, workers=1)


@pytest.fixture(scope="module")
def written(painting, tmp_path_factory):
    out = tmp_path_factory.mktemp("painting")
    files = painting.write(out, max_frames=24)
    return out, files


def test_every_stroke_has_a_row(painting):
    rows = painting.rows()
    assert [r["stroke"] for r in rows] == [1, 2, 3, 4, 5]
    assert [r["status"] for r in rows] == [PAINTED, PAINTED, "t_max", SHORT, PAINTED]
    assert "sim.t_max" in rows[2]["message"] and "never reached the canvas" in rows[2]["message"]
    assert "dry after" in rows[3]["message"]
    assert painting.columns[-len(OUTPUT_KEYS):] == list(OUTPUT_KEYS)


def test_the_interim_stroke_follows_a_vertical_path(painting, drawing):
    """A vertical path drawn upwards: the tip lands on its start, rises along it at constant z, lifts off at
    its length; the outputs are those of the simulated run up to the lift-off (independent: the states)."""
    r = painting.results[0]
    planned = plan(drawing)[0]
    np.testing.assert_allclose(r.tip[0], planned.start, atol=1e-12)
    assert np.all(r.tip[:, 1] == planned.start[1])
    assert r.deviation_max < 1e-9
    assert r.painted_length == pytest.approx(planned.length, rel=1e-12)
    # the run: the painted length is s_len at the cut, within one sample's travel of the path's length
    res = simulate(drawing.strokes[0].scenario)
    s = res.series
    assert r.outputs["stroke_length_cm"] / 100 == pytest.approx(planned.length, abs=float(np.max(s["dy"])) * 2e-3)
    assert r.outputs["t_dry_s"] is None  # lifted off before the brush was dry
    # paint conservation: the paint laid along the trace is the volume the run used to the cut
    used = r.outputs["paint_quality_mL_per_cm"] * r.outputs["stroke_length_cm"] * 1e-6  # m^3
    laid = np.trapezoid(r.phi, dx=planned.length / (len(r.phi) - 1))
    assert laid == pytest.approx(used, rel=0.02)
    # the width along the trace is the model's stroke width at that height
    i = np.flatnonzero(np.asarray(s["s_len"]) > 0.05)[0]
    k = int(round(float(s["s_len"][i]) / (planned.length / (len(r.width) - 1))))
    assert r.width[k] == pytest.approx(float(s["stroke_width"][i]), rel=0.02)


def test_a_curved_path_reports_how_far_the_tip_left_it(painting, drawing):
    """The interim paints straight along the chord: the drawn curve bends 1 cm off it, so the tip leaves it
    by millimetres; the value is the largest distance of the trace from the path (brute force here)."""
    r = painting.results[1]
    path = plan(drawing)[1].path
    brute = np.max(np.min(np.hypot(r.tip[:, None, 0] - path[None, :, 0], r.tip[:, None, 1] - path[None, :, 1]),
                          axis=1))
    assert r.deviation_max == pytest.approx(brute, abs=SPACING)
    assert 0.002 < r.deviation_max < 0.0101
    assert r.deviation_mean < r.deviation_max
    # painted vertically instead (the base only moved), it leaves the curve by its whole sideways bend
    vertical = PlanarStrokeRunner(turn=False)(drawing.strokes[1].scenario, plan(drawing)[1])
    assert np.all(vertical.tip[:, 1] == 0.0) and vertical.deviation_max > r.deviation_max


def test_a_stroke_at_an_angle_is_painted_along_it(painting, drawing):
    """A straight path drawn downwards at 32 degrees from the vertical: the base turns so the arm's plane
    meets the canvas along it, painted from its lower end; in the arm's plane gravity is g0 cos(32 deg),
    and the stroke is that scenario's run (independent: simulate with arm.g0 set by hand)."""
    r = painting.results[4]
    planned = plan(drawing)[4]
    end, start = planned.path[0], planned.path[-1]
    assert "painted from its end" in r.message
    np.testing.assert_allclose(r.tip[0], start, atol=1e-12)
    e = (end - start) / np.hypot(*(end - start))
    offset = r.tip - start
    assert np.max(np.abs(offset[:, 0] * e[1] - offset[:, 1] * e[0])) < 1e-12  # on the chord's line
    assert r.deviation_max < 1e-9
    base = drawing.strokes[4].scenario
    res = simulate(base.with_overrides({"arm.g0": base.get("arm.g0") * e[0]}))
    assert r.outputs["t_contact_s"] == pytest.approx(res.outputs["t_contact_s"], rel=1e-12)
    # how far along the line the tip got: the arm's y at the painted length, from where it landed (the
    # tip may move back a little after landing, so this is at most the painted length)
    ser = res.series
    land = np.flatnonzero(np.isin(ser["phase"], CONTACT_PHASES))[0]
    s_rel = ser["s_len"] - ser["s_len"][land]
    y_cut = np.interp(planned.length, s_rel[land:], ser["y"][land:])
    assert np.hypot(*(r.tip[-1] - start)) == pytest.approx(y_cut - ser["y"][land], abs=1e-6)
    assert e[0] == pytest.approx(8 / np.hypot(8, 5))


def test_a_failed_stroke_is_a_row_and_not_on_the_canvas(painting):
    r = painting.results[2]
    assert not r.ok and len(r.tip) == 0
    assert [x.index for x in painting.failed] == [3]


def test_strokes_csv(written, painting):
    out, files = written
    with open(files["strokes.csv"], newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["stroke"]) for r in rows] == [1, 2, 3, 4, 5]
    assert list(rows[0]) == painting.columns
    assert float(rows[0]["painted_length_cm"]) == pytest.approx(8.0)
    assert rows[2]["status"] == "t_max" and rows[2]["message"] and rows[2]["painted_length_cm"] == "0.0"
    assert float(rows[0]["stroke_length_cm"]) == painting.rows()[0]["stroke_length_cm"]  # exact repr


def _canvas_png(out):
    from matplotlib.image import imread

    meta = json.loads((out / "painting.json").read_text())["canvas"]
    img = imread(out / "canvas.png")[..., :3]
    ext = meta["extent_cm"]
    ppcm = meta["px_per_mm"] * 10

    def pixel(y_cm, z_cm):
        return img[int((ext["y_max"] - y_cm) * ppcm), int((z_cm - ext["z_min"]) * ppcm)]

    return img, pixel


def test_canvas_png_has_every_painted_stroke_in_its_colour(written, painting):
    out, _ = written
    img, pixel = _canvas_png(out)
    canvas = CANVAS_RGB.astype(np.float32)
    red, blue, yellow = pixel(-26, -6), pixel(-26.5, 0.0), pixel(-36, 12)
    assert red[0] > 0.6 and red[1] < 0.5 and red[2] < 0.5, red
    assert blue[2] > 0.6 and blue[0] < 0.5, blue
    assert yellow[0] > 0.5 and yellow[1] > 0.5 and yellow[2] < 0.4, yellow
    # blank elsewhere: between the strokes, below them, and where the failed stroke was (beside its sketch)
    # and beyond where the short stroke's brush ran dry (8.3 cm of its 30 cm)
    for y, z in ((-26, -3.0), (-36, 0.0), (-27, 7.5), (-27, 4.5), (-25, 12.8)):
        np.testing.assert_allclose(pixel(y, z), canvas, atol=1.5 / 255)
    # the failed stroke's place has no paint of its colour: only the grey sketch line
    for y, z in ((-27, 6.0), (-25, 12.0)):  # the failed stroke, the short one beyond its dry point
        grey = pixel(y, z)
        assert np.ptp(grey - canvas) < 0.03 and np.all(grey <= canvas), grey


def test_canvas_stroke_width_is_the_model_width(written, painting):
    """Across the first stroke at mid-height, the painted band is as wide as the model's stroke width."""
    out, _ = written
    img, _ = _canvas_png(out)
    meta = json.loads((out / "painting.json").read_text())["canvas"]
    ppmm = meta["px_per_mm"]
    r = painting.results[0]
    k = len(r.tip) // 2
    row = int((meta["extent_cm"]["y_max"] - r.tip[k, 0] * 100) * ppmm * 10)
    centre = int((r.tip[k, 1] * 100 - meta["extent_cm"]["z_min"]) * ppmm * 10)
    painted = np.abs(img[row] - CANVAS_RGB).max(axis=1) > 0.05
    assert painted[centre]
    left = right = centre
    while painted[left - 1]:
        left -= 1
    while painted[right + 1]:
        right += 1
    assert (right - left + 1) / ppmm == pytest.approx(r.width[k] * 1e3, abs=1.0)


def test_the_animation(written, painting):
    from PIL import Image

    out, files = written
    with Image.open(files["painting.gif"]) as im:
        assert im.n_frames >= 2 * 3  # at least two frames per stroke with poses
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=float) / 255
    # the last frame shows the paint: pixels of the first stroke's red
    red = (last[..., 0] > 0.6) & (last[..., 1] < 0.4) & (last[..., 2] < 0.4)
    assert red.sum() > 50


# ----------------------------------------------------------------------------------------------
# the interface: any StrokeRunner paints
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ExactRunner:
    """A runner that paints the planned path exactly, 1 cm wide, 0.5 mL/cm (no model)."""

    name: str = "exact"

    def __call__(self, scenario, planned):
        n = len(planned.path)
        return StrokeResult(planned.index, planned.stroke.colour, PAINTED, "", path_length=planned.length,
                            painted_length=planned.length, deviation_max=0.0, deviation_mean=0.0,
                            tip=planned.path.copy(), tip_t=np.linspace(0, 1, n), width=np.full(n, 0.01),
                            phi=np.full(n, 0.5e-4), arm=np.zeros((2, 2, 3)), t=np.array([0.0, 1.0]))


def test_paint_takes_any_stroke_runner(drawing):
    p = paint(drawing, runner=ExactRunner())
    assert p.runner == "exact" and [r.status for r in p.results] == [PAINTED] * 5
    c = p.canvas(px_per_mm=2.0)
    # the curved second stroke drawn on its own path: its mid point is blue, 8 mm beside it is blank
    mid = p.planned[1].path[len(p.planned[1].path) // 2]
    assert c.image[c.pixel(*mid)][2] > 0.6
    assert np.allclose(c.image[c.pixel(mid[0], mid[1] + 0.008)], CANVAS_RGB, atol=1e-9)


def test_compose_canvas_over_order():
    """A later stroke lies over an earlier one where they cross (full opacity: its colour exactly)."""
    @dataclass
    class S:
        tip: np.ndarray
        width: np.ndarray
        phi: np.ndarray
        colour: str

    n = 50
    line = np.linspace(-0.02, 0.02, n)
    a = S(np.column_stack([line, np.zeros(n)]), np.full(n, 0.01), np.full(n, 1.0), "#ff0000")
    b = S(np.column_stack([np.zeros(n), line]), np.full(n, 0.01), np.full(n, 1.0), "#0000ff")
    c = compose_canvas([a, b], px_per_mm=2.0, d_ref=1.0 / 0.01)
    from vangogh_codegen.report.painting import ALPHA_MAX

    centre = c.image[c.pixel(0.0, 0.0)]
    expected = (1 - ALPHA_MAX) * ((1 - ALPHA_MAX) * CANVAS_RGB + ALPHA_MAX * np.array([1, 0, 0])) \
        + ALPHA_MAX * np.array([0, 0, 1])
    np.testing.assert_allclose(centre, expected, atol=1e-9)


# ----------------------------------------------------------------------------------------------
# the command
# ----------------------------------------------------------------------------------------------


def test_cli_paint(tmp_path, capsys):
    d = tmp_path / "mine.toml"
    d.write_text(DRAWING)
    out = tmp_path / "out"
    code = main(["paint", str(d), "--out", str(out), "--workers", "1", "--no-animation"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert sorted(p.name for p in out.iterdir()) == ["canvas.png", "painting.json", "strokes.csv"]
    assert "stroke   3 #10a020 t_max" in captured.out and "5 strokes" in captured.out
    assert "1 of 5 strokes are not on the canvas" in captured.err  # a warning line, exit 0 (as vangogh sweep)


@pytest.mark.parametrize("text, words", [
    ('[[stroke]]\npath = []\ncolour = "#ffffff"\n', ["stroke 1", "path", "empty"]),
    ('[[stroke]]\npath = [[-30, 0], [-20, 0]]\ncolour = "blue"\n', ["stroke 1", "colour"]),
    ("not = toml = at all", ["malformed TOML"]),
])
def test_cli_bad_drawing_exit_2(tmp_path, capsys, text, words):
    d = tmp_path / "bad.toml"
    d.write_text(text)
    code = main(["paint", str(d), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("vangogh: error: ")
    assert str(d) in err and all(w in err for w in words), err
    assert not (tmp_path / "out").exists()


def test_cli_bad_options(tmp_path, capsys):
    d = tmp_path / "d.toml"
    d.write_text(DRAWING)
    assert main(["paint", str(d), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    f = tmp_path / "file"
    f.write_text("")
    assert main(["paint", str(d), "--out", str(f)]) == 2


def test_lost_stroke_row():
    from vangogh_codegen.painting.paint import _lost

    p = plan(drawing_from_toml_text(DRAWING))[0]
    r = _lost((PlanarStrokeRunner(), p), "its worker died twice")
    assert (r.status, r.message, r.index, r.ok) == ("lost", "its worker died twice", 1, False)


@pytest.mark.slow
def test_workers_give_the_same_painting(drawing, painting):
    two = paint(drawing, workers=2)
    assert two.workers == 2
    assert two.rows() == painting.rows()
    for a, b in zip(two.results, painting.results):
        np.testing.assert_array_equal(a.tip, b.tip)
        np.testing.assert_array_equal(a.phi, b.phi)


def test_spacing_of_the_trace(painting):
    r = painting.results[0]
    assert np.max(np.hypot(*np.diff(r.tip, axis=0).T)) <= SPACING * (1 + 1e-9)


def test_the_example_drawing():
    """examples/sunflower.toml (what make demo paints): 20 to 50 curved strokes, every one on the canvas."""
    from pathlib import Path

    from vangogh_codegen.painting import load_drawing

    d = load_drawing(Path(__file__).resolve().parents[1] / "examples" / "sunflower.toml")
    assert 20 <= len(d.strokes) <= 50
    assert all(len(s.points) >= 3 for s in d.strokes)  # curves, not segments
    p = paint(d)
    assert all(r.ok for r in p.results), [(r.index, r.status, r.message) for r in p.results if not r.ok]


def test_report_section(tmp_path, drawing):
    from vangogh_codegen.painting.section import BEGIN, END, insert_section, section

    p = paint(drawing, runner=ExactRunner())
    files = p.write(tmp_path / "painting", animation=False)
    report = tmp_path / "REPORT.md"
    report.write_text("# Report\n\nTables.\n\n---\n\nReport written in 1.0 s.\n")
    insert_section(report, section(p, files, tmp_path))
    text = report.read_text()
    assert text.index("Tables.") < text.index(BEGIN) < text.index(END) < text.index("Report written")
    assert "![test drawing on canvas](painting/canvas.png)" in text and "5 strokes (5 painted)" in text
    insert_section(report, section(p, files, tmp_path))  # again: replaced, not added
    assert report.read_text() == text


@dataclass(frozen=True)
class BrokenRunner:
    """A runner that raises for every even stroke (a bug in a model's runner, say)."""

    name: str = "broken"

    def __call__(self, scenario, planned):
        if planned.index % 2 == 0:
            raise ZeroDivisionError("a bug")
        return ExactRunner()(scenario, planned)


def test_a_runner_that_raises_gives_rows(drawing, tmp_path):
    p = paint(drawing, runner=BrokenRunner())
    assert [r.status for r in p.results] == [PAINTED, "error", PAINTED, "error", PAINTED]
    assert p.results[1].message == "ZeroDivisionError: a bug"
    files = p.write(tmp_path / "out", max_frames=6)
    assert all(f.exists() for f in files.values())


def test_nothing_painted_still_writes_every_file(tmp_path):
    """Every stroke fails: a blank canvas with the sketch, the rows, a GIF of one frame."""
    from PIL import Image

    d = drawing_from_toml_text(DRAWING.replace('extends = "s6-quality-control"',
                                               'extends = "s6-quality-control"\n[sim]\nt_max = 0.1'))
    p = paint(d)
    assert all(r.status == "t_max" for r in p.results)
    files = p.write(tmp_path / "out")
    with Image.open(files["painting.gif"]) as im:
        assert im.n_frames == 1
    c = p.canvas()
    assert np.all(c.image <= CANVAS_RGB + 1e-12) and np.all(c.image >= CANVAS_RGB - 0.2)  # only grey sketch


def test_animation_frames_are_capped():
    from vangogh_codegen.report.painting import animation_frames

    @dataclass
    class P:
        t: np.ndarray

    few = [P(np.arange(24.0)) for _ in range(5)]
    frames = animation_frames(few, 120)
    assert len(frames) == 120 and {i for i, _ in frames} == set(range(5))
    many = [P(np.arange(24.0)) for _ in range(500)]
    frames = animation_frames(many, 120)
    assert len(frames) == 120 and all(j == 23 for _, j in frames) and frames[-1][0] == 499
    assert animation_frames([P(np.zeros(0))], 120) == []


def test_cli_paint_json(tmp_path, capsys):
    d = tmp_path / "one.svg"
    d.write_text('<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 300 L 0 220" stroke="#d02010"/></svg>')
    code = main(["paint", str(d), "--out", str(tmp_path / "o"), "--workers", "1", "--no-animation", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["strokes"] == 1 and out["failed"] == 0 and out["columns"][0] == "stroke"
    assert out["rows"][0]["status"] == PAINTED and out["rows"][0]["painted_length_cm"] == pytest.approx(8.0)


def test_a_runner_refuses_an_arm_kind_it_does_not_paint(drawing):
    """Checked for every stroke before any run: one line naming the stroke and arm.kind (exit 2)."""
    from vangogh_codegen.painting import DrawingError

    @dataclass(frozen=True)
    class OtherKind(ExactRunner):
        kinds: tuple = ("spatial3",)

    with pytest.raises(DrawingError, match=r"test.toml: stroke 1: arm.kind = 'planar2' cannot be painted"):
        paint(drawing, runner=OtherKind())
    assert PlanarStrokeRunner().kinds == ("planar2",)


# ---------------------------------------------------------------------------------------------
# the two-axis runner (arm.kind = "spatial3"): every stroke's path followed as a curve
# ---------------------------------------------------------------------------------------------

#: on s9's spatial arm: a C-shaped curve 10 cm high bulging 4 cm along z, an S 8 cm high and 6 cm wide
SPATIAL_DRAWING = textwrap.dedent("""
    name = "two-axis test drawing"
    extends = "s9-two-axis-curve"

    [[stroke]]
    path = [[-36.0, -2.0], [-33.0, 1.0], [-29.0, 2.0], [-26.0, -1.0]]
    colour = "#d02010"

    [[stroke]]
    path = [[-30.0, 8.0], [-28.0, 11.0], [-26.0, 8.0], [-24.0, 5.0], [-22.0, 8.0]]
    colour = "#1030d0"
""")


@pytest.fixture(scope="module")
def spatial_painting():
    return paint(drawing_from_toml_text(SPATIAL_DRAWING, source="spatial.toml"), workers=1)


def test_the_drawings_arm_kind_selects_the_runner(spatial_painting, drawing):
    from vangogh_codegen.painting import SpatialStrokeRunner, default_runner

    assert isinstance(default_runner(spatial_painting.drawing), SpatialStrokeRunner)
    assert isinstance(default_runner(drawing), PlanarStrokeRunner)
    assert spatial_painting.runner == SpatialStrokeRunner().name and "spatial3" in spatial_painting.runner


def test_a_curved_stroke_is_followed_within_2_mm(spatial_painting):
    """The tip covers a two-dimensional curve (both strokes bend over centimetres along y and z) along the
    whole planned length and stays within 2 mm of the planned path, measured again here point by point."""
    from vangogh_codegen.painting.planner import distance_to_path

    for p, r in zip(spatial_painting.planned, spatial_painting.results):
        assert r.status == PAINTED, (r.index, r.status, r.message)
        assert r.painted_length == pytest.approx(p.length, abs=SPACING)
        assert np.ptp(r.tip[:, 0]) > 0.07 and np.ptp(r.tip[:, 1]) > 0.03  # genuinely 2-D
        # the drawn chord's sagitta is centimetres: a straight stroke would be far off
        chord = p.path[[0, -1]]
        assert distance_to_path(p.path, chord).max() > 0.01
        dev = distance_to_path(r.tip, p.path)
        assert dev.max() < 2e-3 and r.deviation_max == pytest.approx(dev.max())
        assert np.hypot(*(r.tip[0] - p.path[0])) < 2e-3 and np.hypot(*(r.tip[-1] - p.path[-1])) < 2e-3


def test_the_spatial_trace_is_the_arms_forward_kinematics(spatial_painting):
    """The animation's poses: the elbow L1 from the shoulder, the link end at the spatial arm's fk of the
    run's joint angles (the generated kernel), the brush tip on the canvas at the trace's (y, z)."""
    from vangogh_codegen import load_dynamics

    dyn = load_dynamics("centre_of_mass", "c", kind="spatial3")
    r = spatial_painting.results[0]
    sc = spatial_painting.planned[0].stroke.scenario
    L1, x_c = sc.get_si("arm.L1"), sc.get_si("canvas.x")
    assert np.allclose(np.linalg.norm(r.arm[:, 1], axis=1), L1, rtol=1e-12)
    res = simulate(sc.with_overrides({"stroke.path": [[-36.0, -2.0], [-20.0, 0.0]]}), check=False)  # any run
    q = np.column_stack([res.series[f"q{i}"] for i in range(3)])[::50]
    fk = np.array([dyn.fk(qi, sc.arm_parameters()) for qi in q])
    assert np.allclose(fk, np.column_stack([res.series[n] for n in ("x", "y", "z_tip")])[::50], atol=1e-12)
    on = r.arm[:, 3, 0] >= x_c - 1e-9  # the brush tip on the canvas
    assert on.sum() > 2
    assert np.allclose(np.interp(r.t[on], r.tip_t, r.tip[:, 0]), r.arm[on, 3, 1], atol=2e-3)


def test_a_point_out_of_the_spatial_arms_reach_is_one_line(tmp_path, capsys):
    """A point inside the arm-and-brush sphere (the drawing's own check) but where the spatial arm's tip,
    with the brush on its hard point, would be past its links' reach: exit 2, the stroke and the point."""
    d = tmp_path / "far.toml"
    d.write_text(SPATIAL_DRAWING + '\n[[stroke]]\npath = [[-30.0, 0.0], [-50.0, 0.0]]\ncolour = "#000000"\n')
    code = main(["paint", str(d), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("vangogh: error: "), err
    assert f"{d}: stroke 3: path[1] = [-50, 0] cm is out of the spatial arm's reach" in err
    assert "arm.L1" in err and "sim.sing_eps" in err and not (tmp_path / "out").exists()


def test_a_drawing_paints_on_the_two_axis_model_unless_it_names_another():
    """Without ``extends`` or ``[arm] kind`` a drawing extends DEFAULT_BASE (the two-axis model: the
    curves followed, the approach controller between strokes); ``[arm] kind = "planar2"`` keeps the
    thesis's defaults and the interim runner."""
    from vangogh_codegen.painting import SpatialStrokeRunner, default_runner
    from vangogh_codegen.painting.drawing import DEFAULT_BASE

    strokes = '[[stroke]]\npath = [[-36.0, -2.0], [-30.0, 1.0]]\ncolour = "#102030"\n'
    plain = drawing_from_toml_text(strokes, source="plain.toml")
    assert plain.base.kind == "spatial3" and plain.name == "plain"
    assert plain.base.get("canvas.x") == Scenario.preset(DEFAULT_BASE).get("canvas.x")
    assert isinstance(default_runner(plain), SpatialStrokeRunner)
    planar = drawing_from_toml_text('[arm]\nkind = "planar2"\n' + strokes, source="planar.toml")
    assert planar.base.kind == "planar2" and planar.base.get("canvas.x") == Scenario().get("canvas.x")
    assert isinstance(default_runner(planar), PlanarStrokeRunner)
