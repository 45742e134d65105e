"""Every script in examples/ runs as a script (this worktree's package, this interpreter), and the
standalone C program builds with its Makefile and prints the Python backend's numbers."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import needs_cc, require

ROOT = Path(__file__).resolve().parents[1]
EXPECT = {
    "quickstart.py": ([], "paint_quality_mL_per_cm"),
    "opti_least_torque.py": ([], "compiled (casadi.external)"),
    "opti_least_torque.py --sx": (["--sx"], "saved SX"),
    "sweep_pandas.py": (["{tmp}"], "quality_restyled.pdf"),
}
#: examples that need an optional dependency (they are skipped only when it is missing)
NEEDS = {"sweep_pandas.py": "pandas"}
C_EXAMPLE = ROOT / "examples" / "c_standalone"


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}


def test_every_example_is_run_here():
    assert {k.split()[0] for k in EXPECT} == {p.name for p in (ROOT / "examples").glob("*.py")}


@needs_cc
@pytest.mark.parametrize("example", sorted(EXPECT))
def test_example_runs(example, tmp_path):
    script = example.split()[0]
    if script in NEEDS:
        require(NEEDS[script])
    argv, expected = EXPECT[example]
    argv = [a.format(tmp=tmp_path) for a in argv]
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / script), *argv], cwd=ROOT,
                          env=_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert expected in proc.stdout
    if example.startswith("opti"):
        assert "tip at (0.35, 0.1)" in proc.stdout and "effort" in proc.stdout
    if script == "sweep_pandas.py":
        assert {p.name for p in tmp_path.iterdir()} == {"stroke_length_vs_eta.png", "stroke_length_vs_eta.svg",
                                                        "quality_restyled.pdf"}


@needs_cc
def test_the_standalone_c_program_prints_the_python_numbers(tmp_path):
    """examples/c_standalone: make in a copy of the folder (the generated C and runtime from here)."""
    require("make")
    from vangogh_codegen import Scenario, load_dynamics, quanser_parameters, simulate
    from vangogh_codegen.paths import generated_dir
    from vangogh_codegen.runtime.build import RUNTIME_C_DIR

    work = shutil.copytree(C_EXAMPLE, tmp_path / "c_standalone")
    proc = subprocess.run(["make", "run", f"PYTHON={sys.executable}", f"GEN={generated_dir() / 'c'}",
                           f"RT={RUNTIME_C_DIR}", "CFLAGS=-std=c99 -O2 -ffp-contract=off -Wall -Wextra -pedantic "
                           "-Werror"], cwd=work, env=_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = [ln.split() for ln in proc.stdout.splitlines() if ln.startswith(("M ", "status ", "event "))]
    M = np.array([float(v) for v in lines[0][1:]]).reshape(2, 2)
    np.testing.assert_allclose(M, load_dynamics("centre_of_mass", "c").M(np.array([-1.3, 0.5]), quanser_parameters()),
                               rtol=1e-14, atol=0)
    status = dict(zip(lines[1][::2], lines[1][1::2]))
    result = simulate(Scenario.preset("s2"))
    assert status["status"] == "0" and status["final_mode"] == "-1"
    assert int(status["samples"]) == len(result.series)
    assert float(status["t_end"]) == pytest.approx(result.series["t"][-1], rel=1e-12, abs=0)
    events = [(float(ln[1]), ln[2]) for ln in lines[2:]]
    want = [(e.t, e.from_phase) for e in result.events[1:]]
    assert [p for _, p in events] == [p for _, p in want]
    np.testing.assert_allclose([t for t, _ in events], [t for t, _ in want], rtol=1e-12, atol=0)


def test_python_dash_m_and_version():
    from vangogh_codegen import __version__

    proc = subprocess.run([sys.executable, "-m", "vangogh_codegen", "--version"], cwd=ROOT, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"vangogh {__version__}"
