"""The everyday entry points: ``vangogh sweep --json``, ``-q``/``-v`` through logging, progress bars
only on a terminal, short reprs, ``dir()`` of a Dynamics listing its kernels, batches of states in
every backend."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import needs_cc

from vangogh_codegen import cli

BACKENDS = ("c", "casadi", "sympy")


def vangogh(*args, cwd=None):
    proc = subprocess.run([sys.executable, "-m", "vangogh_codegen.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


@needs_cc
def test_sweep_json_is_one_object_with_the_csv_rows(tmp_path):
    code, out, err = vangogh("sweep", "--preset", "s2", "--vary", "canvas.eta=0.2,-1", "--workers", "1", "--json",
                             "--out", str(tmp_path))
    assert code == 0, err
    j = json.loads(out)
    assert j["runs"] == 2 and j["failed"] == 1 and j["status_counts"] == {"dry": 1, "invalid": 1}
    assert [r["status"] for r in j["rows"]] == ["dry", "invalid"] and j["rows"][1]["stroke_length_cm"] is None
    header = (tmp_path / "sweep.csv").read_text().splitlines()[0].split(",")
    assert j["columns"] == header and list(j["rows"][0]) == header
    assert err.strip() == f"wrote {tmp_path / 'sweep.csv'} and {tmp_path / 'sweep.md'}"


@needs_cc
@pytest.mark.parametrize("flag, info, debug", [(None, True, False), ("-q", False, False), ("-v", True, True),
                                               ("--quiet", False, False)])
def test_quiet_and_verbose_through_logging(tmp_path, flag, info, debug):
    """A sweep's info line (the files written) and the debug lines, on stderr; stdout unchanged."""
    flags = [flag] if flag else []
    for before, after in ((flags, []), ([], flags)):
        code, out, err = vangogh(*before, "sweep", *after, "--preset", "s2", "--vary", "canvas.eta=0.2",
                                 "--workers", "1", "--out", str(tmp_path))
        assert code == 0, err
        assert "0 of 1 runs failed" in out
        assert (f"wrote {tmp_path / 'sweep.csv'}" in err) is info, err
        code, out, err = vangogh(*before, "simulate", *after, "--preset", "s2", "--json", "--out", str(tmp_path))
        assert code == 0 and json.loads(out)["status"] == "dry"
        assert ("simulating s2" in err and "wrote timeseries.csv" in err) is debug, err
        assert (err == "") is (not debug), err


def test_quiet_and_verbose_exclude_each_other():
    code, out, err = vangogh("-q", "-v", "presets")
    assert code == 2 and err.startswith("vangogh: error: argument -v/--verbose: not allowed with argument -q")


@pytest.mark.parametrize("argv, tty, shown", [([], True, True), ([], False, False), (["--no-progress"], True, False),
                                              (["-q"], True, False)])
def test_progress_bars_only_on_a_terminal(monkeypatch, argv, tty, shown):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: tty, raising=False)
    quiet = [a for a in argv if a == "-q"]
    args = cli.build_parser().parse_args([*quiet, "sweep", "--preset", "s2", "--vary", "canvas.eta=0.2",
                                          *[a for a in argv if a != "-q"]])
    assert cli.progress(args) is shown


def test_reprs_are_short():
    from vangogh_codegen import load_dynamics
    from vangogh_codegen.sweep import SweepResult

    assert repr(load_dynamics("point_mass", "sympy")) == "Dynamics(model='point_mass', backend='sympy', links=2)"
    sweep = SweepResult(rows=[{"status": "dry"}] * 500 + [{"status": "invalid"}], override_keys=["canvas.eta"],
                        output_keys=[], scenario_name="s2", workers=2)
    assert repr(sweep) == "SweepResult(scenario='s2', runs=501, failed=1, vary=['canvas.eta'], workers=2)"


def test_dir_lists_the_kernels_before_any_call():
    from vangogh_codegen.runtime.dynamics import ALIASES, Dynamics

    d = Dynamics("centre_of_mass", "sympy", 3)
    names = dir(d)
    assert set(d.quantities) <= set(names) and set(ALIASES) <= set(names)
    assert "function" in names and "parameter_names" in names


@pytest.fixture(params=BACKENDS)
def dyn(request):
    if request.param == "c":
        from conftest import require

        require("cc")
    from vangogh_codegen import load_dynamics

    return load_dynamics("centre_of_mass", request.param)


def test_kernels_take_a_batch_of_states(dyn):
    from vangogh_codegen import quanser_parameters

    p = quanser_parameters()
    rng = np.random.default_rng(3)
    q, dq, tau = rng.normal(size=(5, 2)), rng.normal(size=(5, 2)), rng.normal(size=2)
    M = dyn.M(q, p)
    assert M.shape == (5, 2, 2)
    for i in range(5):
        np.testing.assert_array_equal(M[i], dyn.M(q[i], p))
    fd = dyn.forward_dynamics(q, dq, tau, np.tile(p, (5, 1)))
    assert fd.shape == (5, 2)
    np.testing.assert_array_equal(fd[2], dyn.forward_dynamics(q[2], dq[2], tau, p))
    assert dyn.A(q, p).shape == (5, 1, 2) and dyn.M(np.zeros((0, 2)), p).shape == (0, 2, 2)
    with pytest.raises(ValueError, match=r"coriolis: the batched arguments hold different numbers of points "
                                         r"\(q has 5, dq has 4\)"):
        dyn.c(q, dq[:4], p)
    bad = q.copy()
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="argument q holds a non-finite value"):
        dyn.M(bad, p)
    with pytest.raises(ValueError, match=r"argument q must have shape \(2,\), got \(5, 3\)"):
        dyn.M(np.zeros((5, 3)), p)
