"""Section 7 of benchmarks/bench.py: the C controller library's step time (issue 14.3).

examples/c_controller is built in a scratch folder (the system compiler, -O2 as `make controller`), runs
the s6 stroke with the controller in the loop, then replays the stroke's measured angles through
vgc_step alone, 20 times, timing every step: per step the fastest of the 20 (the step's own cost), of
which the median and the worst are reported, and the worst single step seen (the machine's
interruptions included). The target: the worst step well inside the 1 ms period of 1 kHz.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from bench_common import REPO, fmt_t, table

T_CONTROLLER_STEP = 100e-6  # s: a tenth of the 1 kHz period


def run_controller_section() -> dict:
    from vangogh_codegen.paths import generated_dir
    from vangogh_codegen.runtime.build import RUNTIME_C_DIR

    with tempfile.TemporaryDirectory(prefix="vgc-bench-") as tmp:
        work = Path(shutil.copytree(REPO / "examples" / "c_controller", Path(tmp) / "c_controller"))
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        build = subprocess.run(["make", "-s", "vgc_demo", f"CTL={generated_dir() / 'controller' / 'com2'}",
                                f"GEN={generated_dir() / 'c'}", f"RT={RUNTIME_C_DIR}"], cwd=work, env=env,
                               capture_output=True, text=True)
        if build.returncode != 0:
            return dict(available=False, reason=(build.stderr or build.stdout).strip()[-300:])
        inputs = subprocess.run([sys.executable, "write_inputs.py", "s6-quality-control"], cwd=work, env=env,
                                capture_output=True, text=True)
        (work / "s6.txt").write_text(inputs.stdout)
        run = subprocess.run([str(work / "vgc_demo"), "s6.txt", "--time"], cwd=work, capture_output=True, text=True)
    line = next((ln for ln in run.stdout.splitlines() if ln.startswith("step_time")), None)
    if run.returncode != 0 or line is None:
        return dict(available=False, reason=(run.stderr or run.stdout).strip()[-300:])
    words = line.split()[1:]
    vals = dict(zip(words[::2], words[1::2]))
    return dict(available=True, steps=int(vals["steps"]), repeats=int(vals["repeats"]),
                **{k: float(vals[k]) for k in ("median", "p99", "worst", "worst_any")})


def report(section: dict) -> tuple[list[str], dict]:
    """(Markdown lines, the target row) of section 7."""
    L = ["## 7. The C controller library's step (vgc_step, s6 at 1 kHz, examples/c_controller --time)", ""]
    if not section.get("available"):
        L += [f"not measured: {section.get('reason', '?')}", ""]
        return L, dict(name="C controller: worst step (1 kHz)", measured="n/a", target="< 100 us", ok=None)
    L.append(table(["steps", "repeats", "median", "p99", "worst (fastest of the repeats)", "worst single step"],
                   [[str(section["steps"]), str(section["repeats"]), fmt_t(section["median"]),
                     fmt_t(section["p99"]), fmt_t(section["worst"]), fmt_t(section["worst_any"])]]))
    L += ["", "The worst single step includes the machine's interruptions (no real-time kernel here); "
              "the worst of the per-step minima is the step's own worst case.", ""]
    return L, dict(name="C controller: worst step (1 kHz)", measured=fmt_t(section["worst"]), target="< 100 us",
                   ok=section["worst"] < T_CONTROLLER_STEP)
