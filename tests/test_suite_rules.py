"""Rules of the suite itself: no test skips silently in CI.

Every skip goes through tests/conftest.py's ``require()`` (or the ``needs`` mark), which fails instead of
skipping when ``CI`` is set; ``.ci/run`` sets it. A ``pytest.skip`` / ``importorskip`` / ``skipif``
anywhere else would drop its checks on a CI machine that lost a dependency, so this test forbids them.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

import conftest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
#: the ways a pytest test can skip itself or be skipped
SKIPS = re.compile(r"pytest\.(skip|importorskip)\s*\(|mark\.skip(if)?\b|unittest\.skip")


def test_every_skip_goes_through_require():
    files = sorted(p for p in TESTS.rglob("*.py") if p.name not in ("conftest.py", Path(__file__).name))
    assert len(files) >= 20, "the test files were not found"
    offenders = [f"{p.relative_to(ROOT)}:{i}: {line.strip()}" for p in files
                 for i, line in enumerate(p.read_text().splitlines(), 1) if SKIPS.search(line)]
    assert not offenders, "skip through conftest.require() instead:\n" + "\n".join(offenders)
    # the one pytest.skip of the suite is require()'s, after its CI check
    src = (TESTS / "conftest.py").read_text()
    assert src.count("pytest.skip(") == 1 and src.index("if IN_CI:") < src.index("pytest.skip(")


def test_ci_script_sets_ci():
    text = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^export CI=1$", text, re.M), ".ci/run must export CI=1 before make test"
    assert text.index("export CI=1") < text.rindex("\nmake test")


@pytest.mark.parametrize("value, on", [("1", True), ("true", True), ("yes-please", True), ("", False),
                                       ("0", False), ("false", False), ("no", False)])
def test_missing_oracle_fails_when_ci_is_set(tmp_path, value, on):
    """require() of a missing module: a failure under CI, a skip otherwise (run in a child pytest)."""
    (tmp_path / "conftest.py").write_text((TESTS / "conftest.py").read_text()
                                          + '\nORACLES["no_such_module_xyz"] = "a module that does not exist"\n')
    (tmp_path / "test_x.py").write_text("from conftest import require\n\n"
                                        "def test_x():\n    require('no_such_module_xyz')\n")
    import os
    import sys

    env = {k: v for k, v in os.environ.items() if k != "CI"} | {"CI": value}
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                          str(tmp_path)], capture_output=True, text=True, env=env, cwd=tmp_path)
    if on:
        assert out.returncode == 1 and "1 failed" in out.stdout and "CI is set" in out.stdout, out.stdout
    else:
        assert out.returncode == 0 and "1 skipped" in out.stdout, out.stdout
    assert conftest.IN_CI in (True, False)
