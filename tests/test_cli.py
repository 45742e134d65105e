"""The `vangogh` command as a user runs it: a subprocess, its stdout, stderr and exit code."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import needs_cc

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
    assert j["reached_hard_point"] is True and 10 < j["stroke_length_cm"] < 100
    assert j["events"][0] == {"phase": "approach", "t": 0.0} and j["events"][-1]["phase"] == "dry"
    assert "NaN" not in out


def test_simulate_writes_outputs_and_plots(tmp_path):
    code, out, err = vangogh("simulate", "--preset", "s6-quality-control", "--out", str(tmp_path), "--plot")
    assert code == 0, err
    assert (tmp_path / "timeseries.csv").is_file() and (tmp_path / "outputs.json").is_file()
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    for col in ("t_s", "phase", "x_m", "F_brush_N", "lambda_N", "V_m3", "phi_m3_m"):
        assert col in header
    assert len(list(tmp_path.glob("*.png"))) >= 8


def test_scenario_file_with_overrides(tmp_path):
    scenario = tmp_path / "mine.toml"
    scenario.write_text('extends = "s2"\n[canvas]\neta = 0.3\n')
    code, out, err = vangogh("simulate", str(scenario), "--set", "brush.type=medium", "--json")
    assert code == 0, err
    assert json.loads(out)["stroke_length_cm"] > 0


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
