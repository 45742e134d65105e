"""Every script in examples/ runs as a script (this worktree's package, this interpreter)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import needs_cc

ROOT = Path(__file__).resolve().parents[1]
EXPECT = {
    "quickstart.py": ([], "paint_quality_mL_per_cm"),
    "opti_least_torque.py": ([], "compiled (casadi.external)"),
    "opti_least_torque.py --sx": (["--sx"], "saved SX"),
}


def test_every_example_is_run_here():
    assert {k.split()[0] for k in EXPECT} == {p.name for p in (ROOT / "examples").glob("*.py")}


@needs_cc
@pytest.mark.parametrize("example", sorted(EXPECT))
def test_example_runs(example):
    argv, expected = EXPECT[example]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / example.split()[0]), *argv], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert expected in proc.stdout
    if example.startswith("opti"):
        assert "tip at (0.35, 0.1)" in proc.stdout and "effort" in proc.stdout


def test_python_dash_m_and_version():
    from vangogh_codegen import __version__

    proc = subprocess.run([sys.executable, "-m", "vangogh_codegen", "--version"], cwd=ROOT, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"vangogh {__version__}"
