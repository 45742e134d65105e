"""Software in the loop (issue 14.3): the C controller library drives the compiled simulation, its angles
quantised to the encoder and noisy; judged against the continuous loops' run of the same simulation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.cli import main
from vangogh_codegen.runtime.errors import SimulationError
from vangogh_codegen.scenario import ScenarioError
from vangogh_codegen.sil import deviations, phi_in_band, plant_scenario, sil

S6 = "s6-quality-control"


@pytest.fixture(scope="module")
def s6():
    return Scenario.preset(S6)


@pytest.fixture(scope="module")
def continuous(s6):
    return simulate(s6)


def test_s6_at_1khz_with_quantisation_and_noise(s6, continuous):
    """The target: at 1 kHz, 4,096 counts per revolution and 0.01 deg of noise, every output within 2 %
    of the continuous loops' (measured: 0.8 %, the time of the hard point) and phi within 5 % of its
    setpoint over >= 90 % of the stroke (measured 97.9 %; the continuous loops: 98.4 %)."""
    assert (s6.get("control.rate_hz"), s6.get("robot.encoder_counts")) == (1000.0, 4096.0)
    assert s6.get("robot.noise_deg") > 0
    r = sil(s6)
    assert r.status == "dry" and r.stats["controller_steps"] == r.stats["hook_calls"]
    d = deviations(r, continuous)
    assert len(d) >= 8 and max(d.values()) < 0.02, d
    assert r.outputs["reached_hard_point"]
    assert phi_in_band(r) >= 0.90
    # the plant's loops were off: every torque came from the controller, within the limit
    assert r.params["def_on"] == r.params["spd_on"] == r.params["q_on"] == 0.0
    assert np.abs(r.series["tau1"]).max() <= s6.get_si("robot.tau_max1")
    # the torque is held between the controller's steps (zero-order hold): constant on each period
    s = r.series
    k = np.floor(s["t"] * 1000.0 + 1e-9)
    inside = (np.diff(k) == 0) & (s["phase"][1:] == s["phase"][:-1])
    assert np.array_equal(s["tau2"][1:][inside], s["tau2"][:-1][inside])


def test_exact_angles_give_the_continuous_stroke(s6, continuous):
    """Without quantisation and noise the discrete loops are within 0.5 % of the continuous ones (the
    discretisation's own error; measured 0.36 %, the hard point's time)."""
    r = sil(s6.with_overrides({"robot.encoder_counts": 0, "robot.noise_deg": 0}))
    assert max(deviations(r, continuous).values()) < 0.005


def test_the_noise_is_seeded(s6):
    a = sil(s6, series=False).outputs
    b = sil(s6, series=False).outputs
    c = sil(s6.with_overrides({"robot.noise_seed": 7}), series=False).outputs
    assert a == b and a != c


def test_the_rate_where_it_breaks_down(s6, continuous):
    """docs/CONTROLLER.md's sweep: at 700 Hz both targets still hold, at 600 Hz phi leaves its band over
    more than 10 % of the stroke, and at 500 Hz the library refuses to run the deformation loop at the
    first contact (def_kp h / m_x >= 2): an error naming the bound, the run until then kept."""
    r700 = sil(s6.with_overrides({"control.rate_hz": 700}))
    assert max(deviations(r700, continuous).values()) < 0.02 and phi_in_band(r700) >= 0.90
    assert phi_in_band(sil(s6.with_overrides({"control.rate_hz": 600}))) < 0.90
    with pytest.raises(SimulationError, match=r"def_kp h / m_x = 2\.2\d >= 2 .*raise control\.rate_hz") as exc:
        sil(s6.with_overrides({"control.rate_hz": 500}))
    partial = exc.value.result
    assert partial.status == "error" and len(partial.series) > 100
    assert partial.series["t"][-1] == pytest.approx(continuous.outputs["t_contact_s"], abs=3e-3)


@pytest.mark.parametrize("key, value, match", [
    ("control.rate_hz", 50, r"control.rate_hz = 50 Hz is not allowed: it must be in \[100, 1000000\] Hz"),
    ("robot.encoder_counts", 4096.5, r"robot.encoder_counts = 4096.5 is not allowed: it must be a whole number"),
    ("robot.noise_seed", -1, r"robot.noise_seed = -1 is not allowed"),
    ("control.observer_hz", 0, r"control.observer_hz = 0 Hz is not allowed"),
    ("control.observer_approach_hz", -1, r"control.observer_approach_hz = -1 Hz is not allowed"),
])
def test_bad_sil_keys(s6, key, value, match):
    with pytest.raises(ScenarioError, match=match):
        sil(s6.with_overrides({key: value}))


def test_plant_has_its_loops_off(s6):
    p = plant_scenario(s6)
    assert not any(p.get(f"control.{k}.enabled") for k in ("deformation", "speed", "quality", "approach"))
    assert len(p.layout.loop_switch_keys) == 4
    assert p.hybrid_parameters()[p.layout.parameter("tau1")] == s6.get_si("robot.tau1")


def test_cli_sil_json_has_simulates_keys(capsys, tmp_path):
    assert main(["simulate", "--preset", S6, "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    assert main(["sil", "--preset", S6, "--rate", "800", "--json", "--out", str(tmp_path / "run")]) == 0
    got = json.loads(capsys.readouterr().out)
    assert set(got) == set(ref) and set(got["params"]) == set(ref["params"])
    assert got["status"] == "dry" and got["stats"]["controller_rate_hz"] == 800.0
    assert {"timeseries.csv", "outputs.json", "events.csv"} <= {p.name for p in (tmp_path / "run").iterdir()}


def test_cli_sil_bad_input(capsys, tmp_path):
    assert main(["sil", "--preset", S6, "--rate", "20"]) == 2
    assert "control.rate_hz = 20 Hz is not allowed" in capsys.readouterr().err
    assert main(["sil"]) == 2
    assert "sil needs a scenario" in capsys.readouterr().err
    assert main(["sil", "--preset", S6, "--rate", "450", "--out", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert "the C controller stopped the run at t = 0.25" in err and "the partial result is in" in err
    assert (tmp_path / "r" / "timeseries.csv").is_file()


def test_other_arm_kinds_are_refused(s6):
    """The library is the 2-link arm's: another arm kind is a one-line error before anything runs."""
    three = {"arm.kind": "planar3", "arm.L3": 0.05, "arm.m3": 0.1, "arm.I3": 1e-4, "robot.q3": 0.0,
             "robot.dq3": 0.0, "robot.tau3": 0.0, "robot.tau_max3": 5.0}
    with pytest.raises(ScenarioError, match="written for the 'planar2' arm"):
        sil(s6.with_overrides(three))


def test_the_rate_sweep_tool(tmp_path):
    """tools/sil_rates.py, docs/CONTROLLER.md's command: one Markdown row per rate, the targets judged."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, str(root / "tools" / "sil_rates.py"), "--rates", "1000,500"], cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(root)}, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rows = [ln for ln in proc.stdout.splitlines() if ln.startswith("| 1000 ") or ln.startswith("| 500 ")]
    assert rows[0].startswith("| 1000 | dry | ") and rows[0].endswith("| hold |")
    assert rows[1].startswith("| 500 | error |") and "refused: at the first contact" in rows[1]


@pytest.mark.parametrize("name", ["s7-approach", "s7-approach-far"])
def test_the_approach_runs_in_the_c_library(name):
    """The library's approach loop (the approach mode's own kernels: the minimum-jerk path's clock is a
    state) brings the plant's tip to the canvas with the issue's targets, judged on the plant's samples:
    the contact speed within 5 % of the setpoint, the height within 1 mm, no contact lost, |tau| within
    the limit, on every noise seed tried (measured over seeds 1-20: within 1.9 % and 0.04 mm with the
    approach's 1 Hz observer; with the contact's 3 Hz one the far start reached 5.4 %), and the stroke's
    outputs within 2 % of the continuous controllers' run."""
    from vangogh_codegen.studies.approach import contact

    sc = Scenario.preset(name)
    continuous = simulate(sc)
    v_set = sc.get_si("control.approach.speed_cm_s")
    speeds = []
    for seed in (1, 2, 3, 4, 5):
        r = sil(sc.with_overrides({"robot.noise_seed": seed}))
        assert r.params["ap_on"] == 0.0 and r.status == "dry"  # the plant's approach loop was off
        c = contact(sc, r)
        speeds.append(c.speed)
        assert abs(c.speed - v_set) <= 0.05 * v_set and abs(c.height_error) <= 1e-3 and c.lost == 0, (seed, c)
        assert all(c.tau_max[j] <= sc.get_si(f"robot.tau_max{j + 1}") for j in range(2))
        assert max(deviations(r, continuous).values()) < 0.02
    assert len(set(speeds)) == 5  # the seeds gave five different runs
