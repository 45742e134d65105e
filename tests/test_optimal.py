"""The optimal stroke (issue 14.1, docs/OPTIMAL.md): judged on the compiled replay, never on the plan.

- the plan's mode sequence is the automaton's (guard targets and resets, from the symbolic model);
- s6 through `vangogh optimize --json --out`: phi within 1 % of its setpoint over >= 98 % of the
  replayed stroke's length, read back from the replay's timeseries.csv (not from the summary), |tau|
  within the limit, the JSON's keys those of `simulate --json` plus the solver's, the files written;
- a second scenario (another absorption coefficient eta) through the API, the same target;
- bad input: options out of range, a target length out of reach (exit 2, one line, before any work);
- IPOPT failure (max_iter = 1): its status, the iteration and the constraint violated most, exit 1.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from vangogh_codegen import cli
from vangogh_codegen.model.layout import painting_layout
from vangogh_codegen.optimal.problem import PHASES, OcpOptions, OptimalError, Problem, SolveFailed
from vangogh_codegen.optimal.replay import ReplayOptions, plan_check, share_within
from vangogh_codegen.optimal.run import PHI_FIGURE, TRAJECTORY_CSV, optimize_stroke
from vangogh_codegen.scenario import Scenario

S6 = "s6-quality-control"


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vangogh: error: ") and "Traceback" not in err, err
    return lines[0]


def test_the_plans_mode_sequence_is_the_compiled_automatons():
    """Each phase ends by the guard the generated C mode table (what the compiled replay runs) has for
    that transition, with its reset."""
    import re

    from vangogh_codegen.paths import generated_dir

    L = painting_layout()
    text = (generated_dir() / "c" / f"{L.unit}.c").read_text()
    codes = {t.name: t.code for t in L.terminals}
    after = [ph.mode for ph in PHASES[1:]] + ["dry"]
    for ph, nxt in zip(PHASES, after):
        table = re.search(rf"{L.system}_guards_{ph.mode}\[\d+\] = {{(.*?)}};", text, re.S).group(1)
        rows = re.findall(r"{ \(?(-?\d+)\)?, (\w+) }", table)
        target, reset = rows[ph.guard]
        assert int(target) == (codes[nxt] if nxt in codes else L.mode(nxt)), (ph, rows)
        assert reset == (L.kernel("reset", ph.reset) if ph.reset else "NULL"), (ph, rows)


@pytest.mark.slow
def test_the_plans_mode_sequence_is_the_symbolic_models():
    """The same from the symbolic model (SymPy): each phase's guard targets the next mode, its reset."""
    from vangogh_codegen.symbolic.kernels import painting

    pm = painting("centre_of_mass")
    modes = {m.name: m for m in pm.modes}
    after = [ph.mode for ph in PHASES[1:]] + ["dry"]
    for ph, nxt in zip(PHASES, after):
        g = modes[ph.mode].guards[ph.guard]
        assert (g.target, g.reset) == (nxt, ph.reset), (ph, g)
    assert [ph.mode for ph in PHASES] == list(painting_layout().mode_names)  # every mode, in order


# ----------------------------------------------------------------------------------------------
# the target, on the compiled replay
# ----------------------------------------------------------------------------------------------


def _csv_share(path, band: float, phi_d: float) -> tuple[float, np.ndarray]:
    """share_within recomputed from the replay's timeseries.csv (another route than the result)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    contact = [r for r in rows if r["phase"] in ("spring", "snubber", "hard")]
    s = np.array([float(r["s_len_m"]) for r in contact])
    phi = np.array([float(r["phi_m3_m"]) for r in contact])
    ds = np.diff(s)
    inside = np.abs(phi[:-1] / phi_d - 1) < band
    tau = np.array([[float(r["tau1_N_m"]), float(r["tau2_N_m"])] for r in rows])
    return float(ds[inside].sum() / ds.sum()), tau


@pytest.fixture(scope="module")
def s6_cli(tmp_path_factory):
    out = tmp_path_factory.mktemp("optimal") / "s6"
    import contextlib
    import io

    buf, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
        code = cli.main(["optimize", "--preset", S6, "--json", "--out", str(out)])
    return code, buf.getvalue(), err.getvalue(), out


@pytest.mark.slow
def test_s6_replayed_optimal_stroke_holds_phi_within_1_percent(s6_cli):
    """The issue's target: within 1 % over >= 98 % of the length (measured: 99.9 %; the PID loop 98.2 %),
    and better than the PID loop in the 0.5 % band (measured 99.6 % against 85 %)."""
    code, out, err, folder = s6_cli
    assert code == 0 and err == "", err
    d = json.loads(out)
    phi_d = Scenario.preset(S6).get_si("control.quality.phi_ml_cm")
    share, tau = _csv_share(folder / "timeseries.csv", 0.01, phi_d)
    assert share >= 0.98, share
    assert share == pytest.approx(d["phi_share_within"]["1%"], abs=1e-9)
    assert d["phi_share_within"]["0.5%"] > d["pid_phi_share_within"]["0.5%"] + 0.05
    # the torque limit, on every sample of the compiled run (5 N m, robot.tau_max1/2)
    assert np.abs(tau).max() <= 5.0 + 1e-12
    assert d["status"] == "dry" and d["reached_hard_point"] is True


@pytest.mark.slow
def test_s6_optimize_json_has_simulates_keys_and_the_solvers(s6_cli, capsys):
    code, out, err, folder = s6_cli
    d = json.loads(out)
    code2, sim_out, _ = _run(capsys, "simulate", "--preset", S6, "--json")
    assert code2 == 0
    assert set(json.loads(sim_out)) <= set(d)
    assert d["solver_status"] == "Solve_Succeeded" and d["iterations"] > 0 and d["solve_time_s"] > 0
    for name in ("timeseries.csv", "outputs.json", "events.csv", TRAJECTORY_CSV, PHI_FIGURE):
        assert (folder / name).is_file(), name
    with open(folder / TRAJECTORY_CSV) as f:
        rows = list(csv.DictReader(f))
    assert [r["phase"] for r in rows][0] == "approach" and rows[-1]["phase"] == "hard"
    assert {"t_s", "q1_rad", "V_m3", "tau1_N_m", "tau2_N_m"} <= set(rows[0])


@pytest.mark.slow
def test_another_eta_replayed_within_1_percent_and_the_plan_checks_out():
    """canvas.eta = 0.3 (a faster-drying canvas): the same target on the compiled replay, within the
    torque limit; the plan itself integrated again in finer steps stays on its nodes."""
    scenario = Scenario.preset(S6).with_overrides({"canvas.eta": 0.3})
    run = optimize_stroke(scenario)
    r = run.replayed
    assert r.status == "dry"
    assert share_within(r, 0.01, run.phi_d) >= 0.98
    for i in (1, 2):
        assert np.abs(r.series[f"tau{i}"]).max() <= r.params[f"tau_max{i}"] + 1e-12
    # lambda >= 0 on the hard point (the plan's constraint), read on the compiled run
    hard = r.series["phase"] == painting_layout().mode("hard")
    assert hard.any() and r.series["lambda_"][hard].min() > -0.05
    check = plan_check(run.problem, run.solution)
    assert check["gap"] < 1e-2 and check["share_1pct"] >= 0.98


# ----------------------------------------------------------------------------------------------
# bad input and failures
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("field, value", [
    ("max_iter", 0), ("step_ms", 0.0), ("step_ms", 50.0), ("substeps", 0), ("objective", "fastest"),
    ("length_cm", -3.0), ("tau_margin", 1.0), ("intervals", (3, 4)), ("rate_weight", float("nan")),
])
def test_bad_options_are_one_line_naming_the_option(field, value):
    with pytest.raises(OptimalError, match=rf"^optimize: {field} = .* is out of range") as exc:
        OcpOptions(**{field: value}).checked()
    assert "\n" not in str(exc.value)


def test_bad_replay_options():
    with pytest.raises(OptimalError, match="kp = -1"):
        ReplayOptions(kp=-1).checked()
    with pytest.raises(OptimalError, match="dt_ms = 0"):
        ReplayOptions(dt_ms=0).checked()


def test_cli_bad_option_exit_2_before_any_work(capsys, tmp_path):
    code, out, err = _run(capsys, "optimize", "--preset", S6, "--max-iter", "0", "--out", str(tmp_path / "o"))
    assert code == 2 and out == ""
    assert "max_iter = 0 is out of range" in _one_error_line(err)
    assert not (tmp_path / "o").exists()
    code, _, err = _run(capsys, "optimize", "--preset", S6, "--objective", "fastest")
    assert code == 2 and "--objective" in _one_error_line(err)
    code, _, err = _run(capsys, "optimize", "--preset", "nope")
    assert code == 2 and "nope" in _one_error_line(err)


def test_cli_target_length_out_of_reach_exit_2(capsys):
    """The arm's reach circle (L1 + L2 = 61 cm) cuts the hard point's line x = 0.398 m in a 92 cm chord."""
    code, out, err = _run(capsys, "optimize", "--preset", S6, "--length-cm", "500")
    line = _one_error_line(err)
    assert code == 2 and out == ""
    assert "length_cm = 500 cm is out of reach" in line and "92.5 cm" in line


def test_reach_is_the_chord_of_the_reach_circle():
    p = Problem(Scenario.preset(S6))
    R, x = 0.343 + 0.267, p.x_hard()
    assert p.reach_cm() == pytest.approx(200 * np.sqrt(R**2 - x**2))
    assert x == pytest.approx(0.398)


def test_ipopt_failure_names_status_iteration_and_the_worst_constraint():
    """max_iter = 1 on a coarse grid: SolveFailed, one line, the solver's last iterate kept."""
    scenario = Scenario.preset(S6)
    problem = Problem(scenario, OcpOptions(intervals=(3, 4, 4, 6), max_iter=1))
    from vangogh_codegen import simulate

    with pytest.raises(SolveFailed) as exc:
        problem.solve(simulate(scenario))
    msg = str(exc.value)
    assert "\n" not in msg
    assert "status Maximum_Iterations_Exceeded after 1 iterations" in msg
    import re

    assert re.search(r"the constraint violated most: (phase \w+|\w+ -> \w+|the \w+).*\(by [0-9.e+-]+\)$", msg), msg
    sol = exc.value.solution
    assert not sol.success and sol.iterations == 1 and len(sol.x) == len(PHASES)


@pytest.mark.slow
def test_cli_ipopt_failure_exit_1_one_line(capsys):
    code, out, err = _run(capsys, "optimize", "--preset", S6, "--max-iter", "1", "--step-ms", "20")
    line = _one_error_line(err)
    assert code == 1 and out == ""
    assert "IPOPT stopped with status Maximum_Iterations_Exceeded after 1 iterations" in line


def test_warm_start_off_the_mode_sequence_is_named():
    """s2-k2-0.6 never reaches the hard point: the plan's sequence cannot be warm-started from it."""
    from vangogh_codegen import simulate
    from vangogh_codegen.optimal.problem import WarmStartError

    scenario = Scenario.preset("s2-k2-0.6")
    with pytest.raises(WarmStartError, match="not approach -> spring -> snubber -> hard -> dry"):
        Problem(scenario).solve(simulate(scenario, check=False))


def test_another_arm_kind_is_refused_naming_it(capsys):
    """The plan's states are the 2-link arm's: a planar3 scenario is one line, exit 2."""
    sets = ["arm.kind=planar3", "arm.L3=0.1", "arm.m3=0.1", "arm.I3=0.0001", "robot.q3=0", "robot.dq3=0",
            "robot.tau3=0", "robot.tau_max3=5"]
    code, out, err = _run(capsys, "optimize", "--preset", S6, *(a for s in sets for a in ("--set", s)))
    line = _one_error_line(err)
    assert code == 2 and out == "" and "not arm.kind = 'planar3'" in line


@pytest.mark.slow
def test_a_stiffer_brush_needs_the_continuation_and_then_holds_1_percent():
    """brush.k1 = 0.6 N/cm: IPOPT's first optimum from the PID warm start holds 1 % over only 95 % of the
    plan (a local optimum); the continuation through a relaxed torque limit then the real one reaches
    the target on the compiled replay, within the real 5 N m."""
    scenario = Scenario.preset(S6).with_overrides({"brush.k1": 0.6})
    run = optimize_stroke(scenario)
    assert run.solution.stats.get("passes") == 3
    r = run.replayed
    assert r.status == "dry" and share_within(r, 0.01, run.phi_d) >= 0.98
    assert max(np.abs(r.series["tau1"]).max(), np.abs(r.series["tau2"]).max()) <= 5.0 + 1e-12
