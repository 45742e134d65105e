"""Scenario layer: the CLI's input paths (presets, bad input, and its plumbing around simulate()).

(Split from test_scenario.py.) The simulator itself is not exercised here: a stand-in ``simulate``
checks only the CLI's plumbing.
"""

from __future__ import annotations

import sys
import types
from pathlib import Path

import numpy as np
import pytest

from vangogh_codegen import cli
from vangogh_codegen.scenario import KEYS, Scenario


PRESETS = [
    "s1", "s2", "s2-k2-0.6", "s2-one-sided", "s3-eta-0.3", "s3-eta-0.4",
    "s4-deformation-control", "s5-speed-control", "s6-quality-control",
]  # fmt: skip


def P(scenario: Scenario, name: str) -> float:
    return float(scenario.hybrid_parameters()[scenario.layout.parameter(name)])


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
