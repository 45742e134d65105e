"""Mutation testing of the project, on a scratch copy (``make mutants``).

Two parts:

- ``c``: a curated list of C mutants of the hybrid integrator (vangogh_codegen/runtime/c/vg_hybrid.c)
  and of the physics (symbolic/painting.py, regenerated), each applied to a fresh copy of the tree and
  judged by the tests named with it (tests/test_golden.py is left out: it fails on any change of a
  run's bits, so it would kill every mutant and say nothing about which check sees the bug);
- ``py``: mutmut 2.x over the physics, units, outputs and report modules, on a copy, its runner
  running that module's tests (``PY_TARGETS``: for painting.py its fast oracle, which evaluates the
  module's SymPy without regenerating; ``--full``: the pipeline, the model regenerated per mutant).

Usage: python tools/mutants.py c [NAME ...] | py [--paths P ...] [--full] | verify COPY TARGET | runner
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
@dataclass(frozen=True)
class PyTarget:
    tests: tuple[str, ...]  # pytest arguments
    regenerate: bool = False  # regenerate the model (and rebuild the library) before the tests


#: module -> the tests that judge it. painting.py's are its fast oracle (tests/test_painting_symbolic.py:
#: the module's SymPy kernels evaluated at random states against independent equations, seconds a mutant);
#: ``--full`` judges it instead by the pipeline (regenerated, rebuilt, the simulations: minutes a mutant)
PY_TARGETS = {
    "vangogh_codegen/units.py": PyTarget(("tests/test_units.py", "tests/test_scenario.py",
                                          "tests/test_scenario_input.py", "tests/test_scenario_cli.py")),
    "vangogh_codegen/results/outputs.py": PyTarget(("tests/test_simulation.py", "tests/test_report.py",
                                                    "tests/test_outputs_c.py", "tests/test_outputs_mutants.py", "-k",
                                                    "outputs or cv or json or hard_point or speed or stroke")),
    "vangogh_codegen/studies/thesis/deviations.py": PyTarget(("tests/test_deviations.py",)),
    # one arm model: painting.py builds both from the same code (nothing in it depends on the model),
    # and the centre-of-mass arm has every arm parameter; the suite runs both
    PAINTING: PyTarget(("tests/test_painting_symbolic.py", "-m", "not slow", "-k", "centre_of_mass")),
}
PY_FULL_TARGETS = {
    "vangogh_codegen/studies/thesis/deviations.py": PyTarget(("tests/test_reproduce.py",)),  # ~60 s a mutant
    PAINTING: PyTarget(("tests/test_observables.py", "tests/test_simulation.py", "tests/test_controllers.py"),
                       regenerate=True),
}


def py_target(path: str, full: bool = False) -> PyTarget:
    return (PY_FULL_TARGETS if full else {}).get(path) or PY_TARGETS[path]


def runner() -> int:
    """mutmut's runner, inside the copy: regenerate when the target asks for it, run its tests."""
    env = env_for(Path.cwd())
    target = py_target(os.environ["MUTANTS_TARGET"], os.environ.get("MUTANTS_FULL") == "1")  # set by run_py
    try:
        if target.regenerate:
            regenerate(Path.cwd(), env)
    except subprocess.CalledProcessError:
        return 1  # a mutant that breaks the generator is killed
    # one process, first failure stops: a mutant is killed as soon as one test fails
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", *target.tests]
    return subprocess.run(cmd, env=env, capture_output=True).returncode


def run_py(paths: list[str], keep: Path | None, full: bool = False) -> int:
    tmp = Path(tempfile.mkdtemp(prefix="mutmut-")) if keep is None else keep
    copy = copy_tree(tmp)
    env = env_for(copy) | {"MUTANTS_FULL": "1" if full else "0"}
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
        verify(copy, p, full)
    print(f"(the copy and mutmut's cache are in {copy})")
    return 0


def _first_change(old: str, new: str) -> str:
    for k, (a, b) in enumerate(zip(old.splitlines(), new.splitlines()), 1):
        if a != b:
            return f"L{k}: {a.strip()}  ->  {b.strip()}"
    return "(lines added or removed)"


def run_jobs(paths: list[str], keep: Path | None, full: bool, jobs: int, only: str = "") -> int:
    """mutmut's mutants of each path (its own enumeration and numbering: ``mutmut show N`` is mutant N
    here), judged ``jobs`` at a time, each in its own copy of the tree, by the runner (as ``mutmut run``
    would, without its serial loop). Writes ``<copy dir>/<module>.results`` (id, verdict, seconds, the
    changed line) and prints the survivors; a mutant whose tests exceed the timeout is killed (as mutmut
    counts a timeout)."""
    import queue
    from concurrent.futures import ThreadPoolExecutor

    from mutmut import Context, list_mutations, mutate

    base = Path(tempfile.mkdtemp(prefix="mutants-")) if keep is None else keep
    base.mkdir(parents=True, exist_ok=True)
    for p in paths:
        if p not in PY_TARGETS:
            raise SystemExit(f"mutants: no tests are named for {p} (tools/mutants.py PY_TARGETS)")
        text = (ROOT / p).read_text()
        ids = list(enumerate(list_mutations(Context(source=text, filename=p)), 1))
        if only:
            ids = [(i, m) for i, m in ids if i in set(_ids(only))]
        slug = Path(p).stem
        copies = [copy_tree(Path(tempfile.mkdtemp(prefix=f"{slug}-", dir=base))) for _ in range(max(1, jobs))]
        free: queue.Queue = queue.Queue()
        for c in copies:
            free.put(c)
        runner_cmd = [sys.executable, "tools/mutants.py", "runner"]
        env0 = env_for(copies[0]) | {"MUTANTS_TARGET": p, "MUTANTS_FULL": "1" if full else "0"}
        t0 = time.perf_counter()
        if subprocess.run(runner_cmd, cwd=copies[0], env=env0, capture_output=True).returncode != 0:
            raise SystemExit(f"mutants: the tests of {p} fail without a mutant (in {copies[0]})")
        timeout = max(300.0, 10 * (time.perf_counter() - t0))
        print(f"{p}: {len(ids)} mutants, {jobs} at a time (baseline {time.perf_counter() - t0:.0f} s)", flush=True)

        def judge(item):
            i, mid = item
            copy = free.get()
            try:
                new, _ = mutate(Context(source=text, filename=p, mutation_id=mid))
                (copy / p).write_text(new)
                env = env_for(copy) | {"MUTANTS_TARGET": p, "MUTANTS_FULL": "1" if full else "0"}
                t = time.perf_counter()
                try:
                    rc = subprocess.run(runner_cmd, cwd=copy, env=env, capture_output=True, timeout=timeout).returncode
                    verdict = "survived" if rc == 0 else "killed"
                except subprocess.TimeoutExpired:
                    verdict = "timeout"
                return i, verdict, time.perf_counter() - t, _first_change(text, new)
            finally:
                (copy / p).write_text(text)
                free.put(copy)

        out = base / f"{slug}.results"
        survived = []
        with ThreadPoolExecutor(max(1, jobs)) as pool, out.open("w") as f:
            for i, verdict, dt, change in pool.map(judge, ids):
                line = f"{i}\t{verdict}\t{dt:.0f}\t{change}"
                f.write(line + "\n")
                f.flush()
                print(line, flush=True)
                if verdict == "survived":
                    survived.append(i)
        n = len(ids)
        print(f"{p}: {n - len(survived)} of {n} killed; survived: {','.join(map(str, survived)) or 'none'} "
              f"({out}; {time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


# --- in one process: the fast oracles ------------------------------------------------------------
#: modules judged in memory, one process per job: each mutant's source is executed as the module (no
#: file written, no copy), the judging test module imported again, its test functions called in order
#: (parametrize marks expanded, slow ones left out; a fixture named here is built from the test module);
#: the first exception kills the mutant. Seconds a mutant instead of a pytest start and its imports.
IN_PROCESS = {
    # one arm model: painting.py builds both from the same code (nothing in it depends on the model),
    # and the centre-of-mass arm has every arm parameter; the suite runs both
    PAINTING: ("tests/test_painting_symbolic.py", {"built": lambda tm: tm.build("centre_of_mass")}),
    "vangogh_codegen/studies/thesis/deviations.py": ("tests/test_deviations.py", {}),
}
IN_PROCESS_TIMEOUT = 600  # s, one mutant (a timeout kills it, as mutmut counts one)


def _call_tests(tm, fixtures: dict) -> int:
    import inspect

    made, n = {}, 0
    for name, fn in list(vars(tm).items()):
        if not (name.startswith("test_") and inspect.isfunction(fn) and fn.__module__ == tm.__name__):
            continue
        marks = getattr(fn, "pytestmark", [])
        if any(m.name == "slow" for m in marks):
            continue
        combos: list[dict] = [{}]
        for m in (m for m in reversed(marks) if m.name == "parametrize"):
            names = [a.strip() for a in m.args[0].split(",")] if isinstance(m.args[0], str) else list(m.args[0])
            combos = [{**c, **dict(zip(names, v if len(names) > 1 else (v,)))} for c in combos for v in m.args[1]]
        for kwargs in combos:
            for arg in inspect.signature(fn).parameters:
                if arg in fixtures:
                    if arg not in made:
                        made[arg] = fixtures[arg](tm)
                    kwargs = {**kwargs, arg: made[arg]}
            fn(**kwargs)
            n += 1
    return n


def worker(target: str, ids: list[int]) -> int:
    """Judge mutants ``ids`` of ``target`` in this process (0: the module as it is, which must pass)."""
    import importlib
    import signal
    import types

    from mutmut import Context, list_mutations, mutate

    sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
    test_file, fixtures = IN_PROCESS[target]
    text = (ROOT / target).read_text()
    mids = dict(enumerate(list_mutations(Context(source=text, filename=target)), 1))
    modname = target[:-3].replace("/", ".")
    pkg, _, leaf = modname.rpartition(".")
    original = importlib.import_module(modname)
    tname = Path(test_file).stem

    def alarm(*_):
        raise TimeoutError

    signal.signal(signal.SIGALRM, alarm)
    for i in ids:
        src = text if i == 0 else mutate(Context(source=text, filename=target, mutation_id=mids[i]))[0]
        t, verdict, why = time.perf_counter(), "survived", ""
        signal.alarm(IN_PROCESS_TIMEOUT)
        try:
            mod = types.ModuleType(modname)
            mod.__file__, mod.__package__ = str(ROOT / target), pkg
            sys.modules[modname] = mod
            setattr(sys.modules[pkg], leaf, mod)
            exec(compile(src, str(ROOT / target), "exec"), mod.__dict__)
            sys.modules.pop(tname, None)
            why = f"{_call_tests(importlib.import_module(tname), fixtures)} tests"
        except TimeoutError:
            verdict = "timeout"
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - any failure of the judge (pytest.fail too) kills it
            verdict, why = "killed", f"{type(exc).__name__}: {str(exc)[:80]}".replace("\n", " ").replace("\t", " ")
        finally:
            signal.alarm(0)
            sys.modules[modname] = original
            setattr(sys.modules[pkg], leaf, original)
        print(f"{i}\t{verdict}\t{time.perf_counter() - t:.1f}\t{_first_change(text, src) if i else 'baseline'}"
              f"\t{why}", flush=True)
        if i == 0 and verdict != "survived":
            return 1
    return 0


def run_inprocess(path: str, jobs: int, only: str, keep: Path | None) -> int:
    """``path``'s mutants (mutmut's enumeration and numbering) over ``jobs`` worker processes."""
    from mutmut import Context, list_mutations

    text = (ROOT / path).read_text()
    n = len(list_mutations(Context(source=text, filename=path)))
    ids = _ids(only) if only else list(range(1, n + 1))
    chunks = [[0, *ids[k::jobs]] for k in range(max(1, jobs))]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, str(ROOT / "tools" / "mutants.py"), "worker", path, "--ids",
                               ",".join(map(str, c))], cwd=ROOT, env=env, stdout=subprocess.PIPE, text=True)
             for c in chunks if len(c) > 1]
    out = (keep or Path(tempfile.mkdtemp(prefix="mutants-"))) / f"{Path(path).stem}.results"
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = {}
    with out.open("w") as f:
        import selectors

        sel = selectors.DefaultSelector()
        for p in procs:
            sel.register(p.stdout, selectors.EVENT_READ)
        open_ = len(procs)
        while open_:
            for key, _ in sel.select():
                line = key.fileobj.readline()
                if not line:
                    sel.unregister(key.fileobj)
                    open_ -= 1
                    continue
                f.write(line)
                f.flush()
                print(line, end="", flush=True)
                i, verdict = line.split("\t")[:2]
                if i != "0":
                    rows[int(i)] = verdict
    if any(p.wait() != 0 for p in procs):
        raise SystemExit(f"mutants: the tests of {path} fail without a mutant")
    survived = sorted(i for i, v in rows.items() if v == "survived")
    print(f"{path}: {len(rows) - len(survived)} of {len(rows)} killed; survived: "
          f"{','.join(map(str, survived)) or 'none'} ({out}; {time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


def _ids(spec: str) -> list[int]:
    out = []
    for part in spec.replace(" ", "").split(","):
        if part:
            a, _, b = part.partition("-")
            out += list(range(int(a), int(b or a) + 1))
    return out


def verify(copy: Path, target: str, full: bool = False) -> int:
    """Judge again, one by one (``mutmut apply`` + the runner), every mutant that mutmut's cache in
    ``copy`` lists as survived or untested; print the ids that survive."""
    mutmut = shutil.which("mutmut") or str(Path(sys.executable).parent / "mutmut")
    env = env_for(copy) | {"MUTANTS_TARGET": target, "MUTANTS_FULL": "1" if full else "0"}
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
    py.add_argument("--jobs", type=int, default=1,
                    help="judge this many mutants at a time, each in its own copy (mutmut's mutants, this "
                         "script's loop; 1: mutmut run itself)")
    py.add_argument("--ids", default="", help="with --jobs: only these mutants (e.g. 3,7-9)")
    py.add_argument("--full", action="store_true",
                    help="judge painting.py and deviations.py by the pipeline (regenerated; hours) instead of their fast oracles")
    sub.add_parser("runner", help="(mutmut's runner, inside the copy)")
    w = sub.add_parser("worker", help="(judge mutants of an IN_PROCESS module in this process)")
    w.add_argument("target")
    w.add_argument("--ids", default="0")
    v = sub.add_parser("verify", help="re-judge the survived/untested mutants of a copy one by one")
    v.add_argument("copy", type=Path)
    v.add_argument("target")
    v.add_argument("--full", action="store_true")
    a = ap.parse_args(argv)
    if a.what == "c":
        return run_c(a.names, a.tests)
    if a.what == "worker":
        return worker(a.target, _ids(a.ids))
    if a.what == "py" and not a.full and all(p in IN_PROCESS for p in a.paths):
        return max([run_inprocess(p, a.jobs, a.ids, a.keep) for p in a.paths])
    if a.what == "py" and not a.full and any(p in IN_PROCESS for p in a.paths):
        rest = [p for p in a.paths if p not in IN_PROCESS]
        return max(main(["py", "--jobs", str(a.jobs), "--paths", *[p for p in a.paths if p in IN_PROCESS]]
                        + (["--keep", str(a.keep)] if a.keep else [])),
                   main(["py", "--jobs", str(a.jobs), "--paths", *rest] + (["--keep", str(a.keep)] if a.keep else [])))
    if a.what == "py" and (a.jobs > 1 or a.ids):
        return run_jobs(a.paths, a.keep, a.full, a.jobs, a.ids)
    if a.what == "py":
        return run_py(a.paths, a.keep, a.full)
    if a.what == "verify":
        return verify(a.copy.resolve(), a.target, a.full)
    return runner()


if __name__ == "__main__":
    sys.exit(main())
