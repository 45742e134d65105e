"""The `vangogh` command as a user runs it: a subprocess, its stdout, stderr and exit code."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import needs_cc
from vangogh_codegen import Scenario, simulate

pytestmark = needs_cc


def vangogh(*args, cwd=None):
    proc = subprocess.run([sys.executable, "-m", "vangogh_codegen.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def test_simulate_s2_json():
    code, out, err = vangogh("simulate", "--preset", "s2", "--json")
    assert code == 0, err
    j = json.loads(out)
    for key in ("total_time_s", "stroke_length_cm", "average_painting_speed_cm_s", "paint_area_cm2",
                "paint_consumption_cm2_per_mL", "paint_quality_mL_per_cm", "paint_quality_cv", "reached_hard_point",
                "events"):
        assert key in j, key
    # the same numbers as the run in this process (JSON carries a float's repr: equal to the bit)
    direct = simulate(Scenario.preset("s2"))
    assert j["reached_hard_point"] is True
    assert {k: j[k] for k in direct.outputs} == direct.outputs
    assert j["events"][0] == {"phase": "approach", "t": 0.0} and j["events"][-1]["phase"] == "dry"
    assert "NaN" not in out


def test_simulate_writes_outputs_and_plots(tmp_path):
    code, out, err = vangogh("simulate", "--preset", "s6-quality-control", "--out", str(tmp_path), "--plot")
    assert code == 0, err
    assert (tmp_path / "timeseries.csv").is_file() and (tmp_path / "outputs.json").is_file()
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    for col in ("t_s", "phase", "x_m", "F_brush_N", "lambda_N", "V_m3", "phi_m3_m"):
        assert col in header
    # every figure of report.plots, each a decodable image drawn from the run's data: the same
    # figures of another run (s5, the same stroke without the quality loop) differ in their pixels
    from PIL import Image

    from vangogh_codegen.report.plots import FIGURES

    other = tmp_path / "s5"
    code, _, err = vangogh("simulate", "--preset", "s5-speed-control", "--out", str(other), "--plot")
    assert code == 0, err
    for d in (tmp_path, other):
        assert sorted(p.name for p in d.glob("*.png")) == sorted(FIGURES)
    for name in FIGURES:
        with Image.open(tmp_path / name) as im, Image.open(other / name) as im5:
            px, px5 = np.asarray(im.convert("L"), dtype=float), np.asarray(im5.convert("L"), dtype=float)
        # measured: grey-level std >= 31 and mean |s6 - s5| >= 1.7 grey levels on every figure
        assert min(px.shape) > 200 and px.std() > 10, name
        assert px.shape != px5.shape or np.abs(px - px5).mean() > 0.5, f"{name}: s5's and s6's figures are the same"
    # the written outputs are the run's
    direct = simulate(Scenario.preset("s6-quality-control"))
    assert json.loads((tmp_path / "outputs.json").read_text())["stroke_length_cm"] == direct.outputs["stroke_length_cm"]


def test_scenario_file_with_overrides(tmp_path):
    scenario = tmp_path / "mine.toml"
    scenario.write_text('extends = "s2"\n[canvas]\neta = 0.3\n')
    code, out, err = vangogh("simulate", str(scenario), "--set", "brush.type=medium", "--json")
    assert code == 0, err
    # both the file's value and the --set override were applied: the stroke is the one of the same
    # scenario built here, and differs from the run without the override
    base = Scenario.preset("s2").with_overrides({"canvas.eta": 0.3})
    want = simulate(base.with_overrides({"brush.type": "medium"}), check=False).outputs
    got = json.loads(out)
    assert got["stroke_length_cm"] == want["stroke_length_cm"]
    assert got["stroke_length_cm"] != simulate(base, check=False).outputs["stroke_length_cm"]
    assert got["stroke_length_cm"] != simulate(Scenario.preset("s2"), check=False).outputs["stroke_length_cm"]


def test_unreachable_canvas_exits_1_with_one_line_and_keeps_the_partial_run(tmp_path):
    code, out, err = vangogh("simulate", "--preset", "s2", "--set", "canvas.x=0.6", "--set", "sim.t_max=2",
                             "--out", str(tmp_path))
    assert code == 1
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("vangogh: error:") and "never reached the canvas" in lines[0]
    assert "Traceback" not in err
    assert (tmp_path / "timeseries.csv").is_file()


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--set", "arm.m1=-1"), "arm.m1 = -1"),
        (("--set", "brush.a=55"), "brush.a = 55"),
        (("--set", "brush.beta_min=0"), "brush.beta_min = 0"),
        (("--set", "canvas.etaa=0.3"), "canvas.eta"),
        (("--set", "sim.t_max=abc"), "sim.t_max"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, fragment):
    code, out, err = vangogh("simulate", "--preset", "s2", *args)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in err


def test_malformed_toml_exits_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[brush\nk2 = 0.6\n")
    code, _, err = vangogh("simulate", str(bad))
    assert code == 2 and "malformed TOML" in err and "Traceback" not in err


def test_presets_lists_the_thesis_runs():
    code, out, _ = vangogh("presets")
    assert code == 0
    for name in ("s1", "s2", "s4-deformation-control", "s5-speed-control", "s6-quality-control"):
        assert name in out
