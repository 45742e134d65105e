"""The C controller library compiled and run with no Python (examples/c_controller): built with the
system compiler under -std=c99 -Wall -Wextra -Werror -pedantic, its answers to bad input, and the
stroke it runs in the loop with the compiled plant, the same to the last bit as `vangogh sil`'s."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import needs_cc, require

ROOT = Path(__file__).resolve().parents[1]
STRICT = "-std=c99 -O2 -ffp-contract=off -Wall -Wextra -Werror -pedantic"


@needs_cc
def test_the_c_controller_runs_without_python(tmp_path):
    require("make")
    from vangogh_codegen import Scenario
    from vangogh_codegen.paths import generated_dir
    from vangogh_codegen.runtime.build import RUNTIME_C_DIR
    from vangogh_codegen.sil import sil

    work = shutil.copytree(ROOT / "examples" / "c_controller", tmp_path / "c_controller")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    build = subprocess.run(["make", "vgc_demo", f"CTL={generated_dir() / 'controller' / 'com2'}",
                            f"GEN={generated_dir() / 'c'}", f"RT={RUNTIME_C_DIR}", f"CFLAGS={STRICT}"],
                           cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    inputs = subprocess.run([sys.executable, "write_inputs.py", "s6-quality-control"], cwd=work, env=env,
                            capture_output=True, text=True, timeout=120)
    assert inputs.returncode == 0, inputs.stderr
    (work / "s6.txt").write_text(inputs.stdout)
    # the program alone: nothing of Python in its environment
    proc = subprocess.run([str(work / "vgc_demo"), "s6.txt"], cwd=work, env={"PATH": "/usr/bin:/bin"},
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout.splitlines()
    assert out[0] == "bad rate: 11 rate_hz in [100, 1e+06]"
    assert out[1] == "bad k1: 10 k1 finite"
    assert out[2] == "first step: 0 tau 4 1.5"  # before contact: the constant torques
    assert out[3] == "nan angle: 12 steps 1" and out[4] == "late step: 13 steps 1"
    run = dict(zip(out[5].split()[::2], out[5].split()[1::2]))
    ref = sil(Scenario.preset("s6-quality-control"), series=False)
    assert run["status"] == "0" and run["final_mode"] == "-1"
    assert float(run["t_end"]) == ref.outputs["total_time_s"]
    assert float(run["s_len"]) * 100 == pytest.approx(ref.outputs["stroke_length_cm"], rel=1e-14)
    assert int(run["hook_calls"]) == int(run["controller_steps"]) == ref.stats["hook_calls"]
    events = [float(ln.split()[1]) for ln in out[6:]]
    assert events == [e.t for e in ref.events[1:]]


@needs_cc
def test_make_controller_builds_both_libraries(tmp_path):
    """`make controller`: per painting model vgc.h, libvgc.a and libvgc.so, under the strict flags; the
    archive needs nothing beyond libm's basics and allocates nothing."""
    require("make")
    proc = subprocess.run(["make", "-s", "controller", f"CONTROLLER_OUT={tmp_path}"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["com2", "pm2"]
    for arm in ("com2", "pm2"):
        assert sorted(p.name for p in (tmp_path / arm).iterdir()) == ["libvgc.a", "libvgc.so", "vgc.h"]
    if shutil.which("nm"):
        nm = subprocess.run(["nm", "-u", str(tmp_path / "com2" / "libvgc.a")], capture_output=True, text=True)
        undefined = {ln.split()[-1] for ln in nm.stdout.splitlines() if ln.strip().startswith("U")}
        # pow: the approach controller's minimum-jerk path (its powers of the normalised time), since it landed
        assert undefined <= {"sin", "cos", "sincos", "exp", "fabs", "sqrt", "pow"}, undefined
