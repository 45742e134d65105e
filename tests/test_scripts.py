"""The README's ``run_sweep`` example pasted into a plain script: without the ``__main__`` guard it fails
at once with one message naming the guard (never error rows and exit 0); with the guard it runs."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

from conftest import needs_cc

ROOT = Path(__file__).resolve().parents[1]


def readme_sweep_example() -> str:
    """The README's Python API block from its ``vangogh_codegen.sweep`` import on, as written."""
    block = re.search(r"## Python API\n\n```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S).group(1)
    return "from vangogh_codegen import Scenario\n" + block[block.index("from vangogh_codegen.sweep import"):]


def _run(tmp_path: Path, code: str) -> subprocess.CompletedProcess:
    script = tmp_path / "sweep_script.py"
    script.write_text(code)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    return subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)


@needs_cc
def test_the_readme_sweep_in_a_script_without_the_guard_names_the_guard(tmp_path):
    code = readme_sweep_example()
    assert "workers=2" in code and "__main__" not in code
    proc = _run(tmp_path, code)
    assert proc.returncode != 0
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("vangogh_codegen.runs.RunsError: ") and 'if __name__ == "__main__":' in last, proc.stderr
    assert "died" not in proc.stderr and not (tmp_path / "out").exists()


@needs_cc
def test_the_readme_sweep_in_a_script_with_the_guard_runs(tmp_path):
    body = textwrap.indent(readme_sweep_example(), "    ")
    proc = _run(tmp_path, f'if __name__ == "__main__":\n{body}    print("failed", sweep.n_failed)\n')
    assert proc.returncode == 0, proc.stderr
    assert "failed 0" in proc.stdout
    assert len((tmp_path / "out" / "sweep.csv").read_text().splitlines()) == 4
