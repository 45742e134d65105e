"""Results for other tools: pandas frames (the optional extra), figures as matplotlib Figures in png, pdf
and svg, and the canvas blur in NumPy (the same as SciPy's)."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from conftest import needs, needs_cc, require

from vangogh_codegen.report import plots
from vangogh_codegen.report.canvas import gaussian_blur
from vangogh_codegen.results import PHASES, SERIES_FIELDS, csv_column_name

MAGIC = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml"}


@pytest.fixture(scope="module")
def s2():
    from conftest import require

    require("cc")
    from vangogh_codegen import Scenario, simulate

    return simulate(Scenario.preset("s2"))


@needs("scipy")
@pytest.mark.parametrize("shape, sigma", [((60, 17), 1.2), ((6, 5), 0.6), ((120, 40), 3.0), ((9,), 4.0)])
def test_the_numpy_blur_is_scipys(shape, sigma):
    from scipy.ndimage import gaussian_filter, gaussian_filter1d

    a = np.random.default_rng(len(shape) * 7 + int(10 * sigma)).random(shape)
    np.testing.assert_allclose(gaussian_blur(a, sigma), gaussian_filter(a, sigma), rtol=0, atol=1e-14)
    np.testing.assert_allclose(gaussian_blur(a, sigma, axis=0, mode="wrap"),
                               gaussian_filter1d(a, sigma, axis=0, mode="wrap"), rtol=0, atol=1e-14)


def test_the_canvas_needs_no_scipy(monkeypatch, s2, tmp_path):
    from vangogh_codegen.report import canvas

    monkeypatch.setitem(sys.modules, "scipy", None)
    monkeypatch.setitem(sys.modules, "scipy.ndimage", None)
    path = canvas.render_stroke(s2, tmp_path / "stroke.png", px_per_mm=4)
    assert path.read_bytes().startswith(MAGIC["png"])


@needs_cc
@pytest.mark.parametrize("fmt", sorted(MAGIC))
def test_figures_are_returned_and_written_in_each_format(s2, tmp_path, fmt):
    from matplotlib.figure import Figure

    from vangogh_codegen.report import canvas

    fig = plots.run_figure(s2, "fig_quality")
    assert isinstance(fig, Figure) and fig.axes
    paths = plots.plot_run(s2, tmp_path, figures=["fig_position", "fig_speed.png"], format=fmt)
    assert [p.name for p in paths] == [f"fig_position.{fmt}", f"fig_speed.{fmt}"]
    assert all(p.read_bytes().lstrip().startswith(MAGIC[fmt]) for p in paths)
    cmp_path = plots.plot_comparison({"a": s2, "b": s2}, "V", tmp_path / "cmp_eta-0.3", format=fmt)
    assert cmp_path.name == f"cmp_eta-0.3.{fmt}" and cmp_path.read_bytes().lstrip().startswith(MAGIC[fmt])
    assert isinstance(canvas.stroke_figure(s2, px_per_mm=2), Figure)
    side = canvas.render_side_by_side({"one": s2, "two": s2}, tmp_path / f"side.{fmt}", px_per_mm=2)
    assert side.read_bytes().lstrip().startswith(MAGIC[fmt])


def test_an_unknown_format_is_named(s2, tmp_path):
    with pytest.raises(ValueError, match="'jpg' is not one of png, pdf, svg"):
        plots.plot_run(s2, tmp_path, figures=["fig_speed"], format="jpg")


def test_to_pandas_names_the_optional_dependency_when_missing(monkeypatch, s2):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"pandas, an optional dependency: pip install 'vangogh-codegen\[pandas\]'"):
        s2.to_pandas()


def test_result_to_pandas(s2):
    pd = require("pandas")
    df = s2.to_pandas()
    assert list(df.columns) == [csv_column_name(n) for n in SERIES_FIELDS]
    assert isinstance(df["phase"].dtype, pd.CategoricalDtype)
    assert list(df["phase"].cat.categories[: len(PHASES)]) == list(PHASES)
    assert list(df["phase"].astype(str)) == s2.phase_names()
    np.testing.assert_array_equal(df["q1_rad"].to_numpy(), s2.series["q1"])
    assert df.attrs["units"]["q1_rad"] == "rad" and df.attrs["units"]["t_s"] == "s"
    events = s2.events_to_pandas()
    assert list(events["phase"].astype(str)) == [e.phase for e in s2.events]
    assert events["t_s"].tolist() == [e.t for e in s2.events]


@needs_cc
def test_sweep_to_pandas():
    pd = require("pandas")
    from vangogh_codegen import Scenario
    from vangogh_codegen.sweep import grid, run_sweep

    sweep = run_sweep(Scenario.preset("s2"), grid({"canvas.eta": [0.2, -5.0, 0.3]}), workers=1,
                      progress=False)
    df = sweep.to_pandas()
    assert list(df.columns) == sweep.columns and len(df) == 3
    assert list(df["status"].astype(str)) == ["dry", "invalid", "dry"]
    assert str(df["reached_hard_point"].dtype) == "boolean" and df["reached_hard_point"].isna().tolist() == [
        False, True, False]
    assert isinstance(df["status"].dtype, pd.CategoricalDtype)
    assert list(df["status"].astype(str)) == [r["status"] for r in sweep.rows]
    assert df["stroke_length_cm"].dtype == float
    want = [np.nan if r["stroke_length_cm"] is None else r["stroke_length_cm"] for r in sweep.rows]
    np.testing.assert_array_equal(df["stroke_length_cm"].to_numpy(), want)
    assert df.attrs["units"]["canvas.eta"] == "mL/(mm s)" and df.attrs["units"]["stroke_length_cm"] == "cm"
