"""The API reference builds from the docstrings with warnings as errors (what `make docs` runs).
Skipped where Sphinx (the ``docs`` extra) is missing, except in CI, where that fails."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import require

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_api_reference_builds_without_warnings(tmp_path):
    require("sphinx")
    make = (ROOT / "Makefile").read_text()
    assert "-m sphinx -W --keep-going -q -b html docs/api docs/_build/html" in make  # what is run here
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           str(ROOT / "docs" / "api"), str(tmp_path / "html")], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    page = (tmp_path / "html" / "dynamics.html").read_text()
    assert "load_dynamics" in page and "painting_functions" in page
    assert "to_pandas" in (tmp_path / "html" / "results.html").read_text()
