"""Mutation testing of the project, on a scratch copy (``make mutants``).

Two parts:

- ``c``: a curated list of C mutants of the hybrid integrator (vangogh_codegen/runtime/c/vg_hybrid.c)
  and of the physics (symbolic/painting.py, regenerated), each applied to a fresh copy of the tree and
  judged by the tests named with it (tests/test_golden.py is left out: it fails on any change of a
  run's bits, so it would kill every mutant and say nothing about which check sees the bug);
- ``py``: mutmut 2.x over the physics, units, outputs and report modules, on a copy, its runner
  regenerating the model when the mutated file is symbolic/ and running that module's tests.

Usage: python tools/mutants.py c [NAME ...] | py [--paths P ...] [--max-seconds S] | runner
Prints one line per mutant (killed / SURVIVED) and a score; exits 1 when a curated mutant survives.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INTEGRATOR = "vangogh_codegen/runtime/c/vg_hybrid.c"
PAINTING = "vangogh_codegen/symbolic/painting.py"


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str
    old: str  # must occur exactly once in file
    new: str
    tests: tuple[str, ...]
    why: str


SIM_TESTS = ("tests/test_simulation.py", "tests/test_guards.py", "tests/test_hybrid_core.py")

C_MUTANTS: tuple[Mutant, ...] = (
    Mutant("guard-either-direction", INTEGRATOR,
           "if (gs[j - 1][i] - th < 0.0 && gs[j][i] - th >= 0.0) {",
           "if ((gs[j - 1][i] < 0.0) != (gs[j][i] < 0.0)) {", SIM_TESTS,
           "a guard fires on a sign change either way"),
    Mutant("guard-either-direction-thr", INTEGRATOR,
           "if (gs[j - 1][i] - th < 0.0 && gs[j][i] - th >= 0.0) {",
           "if ((gs[j - 1][i] - th < 0.0) != (gs[j][i] - th < 0.0)) {", SIM_TESTS,
           "a guard fires when g - thr changes sign either way"),
    Mutant("event-tolerance-1000x", INTEGRATOR,
           "c->ev_tol = fmax(opt->event_tol, EVENT_TOL_FLOOR);",
           "c->ev_tol = 1e3 * fmax(opt->event_tol, EVENT_TOL_FLOOR);", SIM_TESTS,
           "events located 1000x more loosely than asked"),
    Mutant("located-side-a", INTEGRATOR, "    *t_out = b;\n    return 0;", "    *t_out = a;\n    return 0;",
           SIM_TESTS, "the located event time is the bracket's side before the crossing"),
    Mutant("error-norm-100x-small", INTEGRATOR, "err = sqrt(err / ny);", "err = 0.01 * sqrt(err / ny);",
           SIM_TESTS, "the error norm 100x too small: steps 100x less accurate than rtol"),
    Mutant("error-norm-max-not-rms", INTEGRATOR, "for (i = 0; i < ny; ++i) err += es[i];",
           "for (i = 0; i < ny; ++i) err = es[i] > err ? es[i] : err;", SIM_TESTS,
           "the error norm: max of the components instead of their mean square (looser by up to ny)"),
    Mutant("dense-output-D4", INTEGRATOR, "C_D4 = -10690763975.0 / 1880347072.0",
           "C_D4 = -10690763975.0 / 1880347072.0 * 1.01", SIM_TESTS,
           "a dense-output coefficient 1 % off (samples and event location between steps)"),
    Mutant("guard-zero-abs-1e-6", INTEGRATOR, "#define GUARD_ZERO_ABS 1e-12", "#define GUARD_ZERO_ABS 1e-6",
           SIM_TESTS, "a guard up to 1e-6 on its firing side counts as 'on zero' at mode entry"),
    Mutant("resets-skipped", INTEGRATOR, "if (gd->reset && !apply_map(c, gd->reset, y, y)) {",
           "if (0 && gd->reset && !apply_map(c, gd->reset, y, y)) {", SIM_TESTS,
           "no reset map is applied (impact, first-touch filters, dry V = 0)"),
    Mutant("zeno-count-off-by-one", INTEGRATOR, "if (++*n_zero > c->opt->max_zero_time_events) {",
           "if (++*n_zero >= c->opt->max_zero_time_events) {", SIM_TESTS,
           "the Zeno limit one event early"),
    Mutant("impact-loss-not-booked", PAINTING,
           'impact[self.layout.state("E_impact")] = self.s["E_impact"] + T - T_plus',
           'impact[self.layout.state("E_impact")] = self.s["E_impact"]', ("tests/test_simulation.py",),
           "the impact's energy loss not booked (regenerated)"),
    Mutant("deviation-sign", "vangogh_codegen/studies/thesis/text.py", "return 100.0 * (p - t) / t",
           "return 100.0 * (t - p) / t", ("tests/test_reproduce.py",),
           "the sign of the deviation in the reproduction report (issue 16's survivor)"),
    Mutant("mm-per-s-10x", "vangogh_codegen/units.py", "M_PER_S_PER_MM_PER_S: float = 1e-3",
           "M_PER_S_PER_MM_PER_S: float = 1e-2", ("tests/test_units.py", "tests/test_simulation.py"),
           "the mm/s conversion factor 10x (issue 16's table)"),
    Mutant("snubber-at-1.01a", PAINTING, 'Guard(d["spring"] - w["a"], "snubber"',
           'Guard(d["spring"] - 1.01 * w["a"], "snubber"', ("tests/test_simulation.py",),
           "the snubber engaging at 1.01 a instead of a (regenerated)"),
)


def copy_tree(dest: Path) -> Path:
    """The worktree's files (tracked and untracked, not ignored; as on disk) in dest, as a fresh git repository."""
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT, capture_output=True, check=True).stdout
    for rel in filter(None, files.decode().split("\0")):
        src = ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    for cmd in (["git", "init", "-q"], ["git", "add", "-A"],
                ["git", "-c", "user.name=mutants", "-c", "user.email=m@x", "commit", "-qm", "pristine"]):
        subprocess.run(cmd, cwd=dest, check=True, capture_output=True)
    return dest


def env_for(copy: Path) -> dict:
    env = dict(os.environ)
    env["VANGOGH_CACHE_DIR"] = str(copy / ".mutant-cache")  # the library built from the mutated source
    env["PYTHONPATH"] = str(copy)
    env.pop("CI", None)  # a missing oracle skips (and run_c reports the skip), it does not kill
    # the report test's oracle, the thesis's text, lies beside the checkout, not beside the copy
    for base in (ROOT.parent, ROOT.parent.parent):
        if (base / "shared" / "thesis.txt").is_file() and "VANGOGH_THESIS_TXT" not in env:
            env["VANGOGH_THESIS_TXT"] = str(base / "shared" / "thesis.txt")
    return env


def regenerate(copy: Path, env: dict) -> None:
    subprocess.run([sys.executable, "-m", "vangogh_codegen.cli", "generate"], cwd=copy, env=env, check=True,
                   capture_output=True, timeout=1800)


def pytest_cmd(tests) -> list[str]:
    return [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "2", *tests]


def run_c(names: list[str], tests: list[str] | None = None) -> int:
    chosen = [m for m in C_MUTANTS if not names or m.name in names]
    killed, errors, lines = 0, 0, []
    for m in chosen:
        with tempfile.TemporaryDirectory(prefix=f"mutant-{m.name}-") as tmp:
            copy = copy_tree(Path(tmp))
            path = copy / m.file
            text = path.read_text()
            if text.count(m.old) != 1:
                lines.append(f"{m.name:28s} NOT APPLIED ({m.file} has {text.count(m.old)} copies of the pattern)")
                continue
            path.write_text(text.replace(m.old, m.new))
            env = env_for(copy)
            t0 = time.perf_counter()
            if m.file.startswith("vangogh_codegen/symbolic/"):
                regenerate(copy, env)
            proc = subprocess.run(pytest_cmd(tests or m.tests), cwd=copy, env=env, capture_output=True, text=True)
            dt = time.perf_counter() - t0
            failed = [ln.split(" ")[1] for ln in proc.stdout.splitlines() if ln.startswith("FAILED ")]
            summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
            if proc.returncode == 0 and "skipped" in summary:  # a test that did not run judged nothing
                errors += 1
                verdict = f"ERROR (tests skipped: {summary})"
            elif proc.returncode == 0:
                verdict = "SURVIVED"
            elif proc.returncode == 1 and failed:
                killed += 1
                verdict = f"killed by {len(failed)} tests: {', '.join(failed[:3])}{' ...' if len(failed) > 3 else ''}"
            else:  # not a verdict: the tests could not run
                errors += 1
                tail = (proc.stdout + proc.stderr).strip().splitlines()[-3:]
                verdict = f"ERROR (pytest exit {proc.returncode}: {' / '.join(tail)})"
            lines.append(f"{m.name:28s} {verdict}  ({dt:.0f} s; {m.why})")
            print(lines[-1], flush=True)
    print(f"C and physics mutants: {killed} of {len(chosen)} killed" + (f", {errors} not run" if errors else ""))
    return 0 if killed == len(chosen) else 1


# --- mutmut over the Python modules -----------------------------------------------------------
#: module -> the tests that judge it (pytest arguments)
PY_TARGETS = {
    "vangogh_codegen/units.py": ("tests/test_units.py", "tests/test_scenario.py", "tests/test_scenario_input.py",
                                 "tests/test_scenario_cli.py"),  # test_scenario.py before its split
    "vangogh_codegen/results/outputs.py": ("tests/test_simulation.py", "tests/test_report.py",
                                           "tests/test_outputs_c.py", "tests/test_outputs_mutants.py", "-k",
                                           "outputs or cv or json or hard_point or speed or stroke"),
    "vangogh_codegen/studies/thesis/deviations.py": ("tests/test_reproduce.py",),
    PAINTING: ("tests/test_observables.py", "tests/test_simulation.py", "tests/test_controllers.py"),
}


def runner() -> int:
    """mutmut's runner, inside the copy: regenerate when the mutant is in symbolic/, run its tests."""
    diff = subprocess.run(["git", "diff", "--name-only"], capture_output=True, text=True, check=True).stdout.split()
    env = env_for(Path.cwd())
    target = os.environ["MUTANTS_TARGET"]  # the module being mutated (set by run_py)
    tests = PY_TARGETS[target]
    diff = diff or [target]  # mutmut's baseline run: nothing mutated yet
    try:
        if any(f.startswith("vangogh_codegen/symbolic/") for f in diff):
            regenerate(Path.cwd(), env)
    except subprocess.CalledProcessError:
        return 1  # a mutant that breaks the generator is killed
    # one process, first failure stops: a mutant is killed as soon as one test fails
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", *tests]
    return subprocess.run(cmd, env=env, capture_output=True).returncode


def run_py(paths: list[str], keep: Path | None) -> int:
    tmp = Path(tempfile.mkdtemp(prefix="mutmut-")) if keep is None else keep
    copy = copy_tree(tmp)
    env = env_for(copy)
    mutmut = shutil.which("mutmut") or str(Path(sys.executable).parent / "mutmut")
    for p in paths:
        if p not in PY_TARGETS:
            raise SystemExit(f"mutants: no tests are named for {p} (tools/mutants.py PY_TARGETS)")
        env["MUTANTS_TARGET"] = p
        cmd = [mutmut, "run", "--paths-to-mutate", p, "--runner", f"{sys.executable} tools/mutants.py runner",
               "--tests-dir", "tests", "--no-progress", "--simple-output"]
        print("$", " ".join(cmd), flush=True)
        subprocess.run(cmd, cwd=copy, env=env)
        # mutmut 2's cache has misjudged mutants after an interrupted run: its survivors are judged
        # again one by one, and that verdict is the one reported
        verify(copy, p)
    print(f"(the copy and mutmut's cache are in {copy})")
    return 0


def _ids(spec: str) -> list[int]:
    out = []
    for part in spec.replace(" ", "").split(","):
        if part:
            a, _, b = part.partition("-")
            out += list(range(int(a), int(b or a) + 1))
    return out


def verify(copy: Path, target: str) -> int:
    """Judge again, one by one (``mutmut apply`` + the runner), every mutant that mutmut's cache in
    ``copy`` lists as survived or untested; print the ids that survive."""
    mutmut = shutil.which("mutmut") or str(Path(sys.executable).parent / "mutmut")
    env = env_for(copy) | {"MUTANTS_TARGET": target}
    res = subprocess.run([mutmut, "results"], cwd=copy, env=env, capture_output=True, text=True).stdout
    ids, take, mine = [], False, False
    for line in res.splitlines():
        if line.startswith(("Survived", "Untested", "Suspicious", "Timed out")):
            take = True
        elif line.startswith("Killed"):
            take = False
        elif line.startswith("---- "):
            mine = line.startswith(f"---- {target} (")
        elif take and mine and re.match(r"^[\d, -]+$", line.strip()) and line.strip():
            ids += _ids(line)
    survived = []
    for i in sorted(set(ids)):
        subprocess.run(["git", "checkout", "-q", target], cwd=copy, check=True)
        subprocess.run([mutmut, "apply", str(i)], cwd=copy, env=env, check=True, capture_output=True)
        rc = subprocess.run([sys.executable, "tools/mutants.py", "runner"], cwd=copy, env=env).returncode
        if rc == 0:
            survived.append(i)
        print(f"mutant {i}: {'SURVIVED' if rc == 0 else 'killed'}", flush=True)
    subprocess.run(["git", "checkout", "-q", target], cwd=copy, check=True)
    print(f"{target}: {len(ids)} re-judged, {len(survived)} survive: {survived}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    c = sub.add_parser("c", help="the curated C and physics mutants")
    c.add_argument("names", nargs="*")
    c.add_argument("--tests", nargs="*", help="judge by these tests instead of each mutant's own")
    py = sub.add_parser("py", help="mutmut over the Python modules")
    py.add_argument("--paths", nargs="*", default=list(PY_TARGETS))
    py.add_argument("--keep", type=Path, default=None, help="where to put the copy (default: a temp dir)")
    sub.add_parser("runner", help="(mutmut's runner, inside the copy)")
    v = sub.add_parser("verify", help="re-judge the survived/untested mutants of a copy one by one")
    v.add_argument("copy", type=Path)
    v.add_argument("target")
    a = ap.parse_args(argv)
    if a.what == "c":
        return run_c(a.names, a.tests)
    if a.what == "py":
        return run_py(a.paths, a.keep)
    if a.what == "verify":
        return verify(a.copy.resolve(), a.target)
    return runner()


if __name__ == "__main__":
    sys.exit(main())
