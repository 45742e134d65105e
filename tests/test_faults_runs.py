"""Faults around the runs (issue 11, part B): files never half-written or mixed, --out problems named
before the work, sweeps that survive dead workers and signals, resources capped.

Each test reproduces a class of fault, not only the issue's example: a crash at any point of a write,
every kind of unusable --out, a worker killed from outside or by its own run, SIGINT and SIGTERM."""

from __future__ import annotations

import csv
import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import needs_cc, require
from vangogh_codegen import Scenario
from vangogh_codegen.pool import MAX_START_FAILURES, WorkerLostError, run_chunks, usable_cores
from vangogh_codegen.results.atomic import OutputError, atomic_write, check_output_dir, staged_folder
from vangogh_codegen.results.result import RUN_FILES, TIMING_STATS, SimulationResult
from vangogh_codegen.runs import LOST, OVERSUBSCRIBE, RunsError, map_runs
from vangogh_codegen.scenario import ScenarioError
from vangogh_codegen.sweep import MAX_RUNS, grid, parse_vary, run_sweep

ROOT = Path(__file__).resolve().parents[1]
HOOKS = Path(__file__).resolve().parent / "faults_hooks"


def cli(*args: str, env: dict | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vangogh_codegen.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, **(env or {})})


def error_line(stderr: str) -> str:
    """The one ``vangogh: error:`` line; no traceback, no internal error."""
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    errors = [line for line in stderr.splitlines() if line.startswith("vangogh: error:")]
    assert len(errors) == 1, stderr
    return errors[0]


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file below ``folder`` (hidden ones too) and its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def s2_result() -> SimulationResult:
    from vangogh_codegen import simulate

    return simulate(Scenario.preset("s2"))


def _mount(target: Path, options: str) -> Path:
    require("tmpfs")
    target.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(target)], capture_output=True)
    assert done.returncode == 0, done.stderr.decode()
    return target


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 kB file system: a full disk for real (root only; skipped elsewhere)."""
    mnt = _mount(tmp_path / "tiny", "size=64k")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


@pytest.fixture
def readonly_dir(tmp_path):
    """A folder nobody may write into: a read-only tmpfs as root, chmod 0500 otherwise."""
    if os.geteuid() != 0:
        d = tmp_path / "ro"
        d.mkdir()
        d.chmod(0o500)
        yield d
        d.chmod(0o700)
        return
    mnt = _mount(tmp_path / "ro", "ro,size=64k")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


# ----------------------------------------------------------------------------------------------
# Files never half-written or mixed
# ----------------------------------------------------------------------------------------------


def test_atomic_write_crash_keeps_the_old_file(tmp_path, monkeypatch):
    path = atomic_write(tmp_path / "table.csv", "old\n")
    from vangogh_codegen.results import atomic

    def boom(*args):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", boom)
    with pytest.raises(OSError):
        atomic_write(path, "new, longer content\n" * 1000)
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]  # no temporary file left behind


@pytest.mark.parametrize("fault", [KeyboardInterrupt(), OSError(errno.ENOSPC, "No space left on device")])
@pytest.mark.parametrize("where", ["timeseries", "events", "stats"])
@needs_cc
def test_a_run_folder_is_replaced_as_a_whole(tmp_path, monkeypatch, s2_result, fault, where):
    """A crash (Ctrl-C, a full disk) after any file of the new run: the folder holds the older run only
    (never a header-only timeseries.csv beside the older outputs.json)."""
    folder = tmp_path / "run"
    older = SimulationResult(series=s2_result.series[:10], events=s2_result.events[:1], status="t_max",
                             message="older", scenario_name="older", params=s2_result.params,
                             stats=s2_result.stats)
    older.write(folder)
    (folder / "notes.txt").write_text("the user's own file\n")
    before = snapshot(folder)
    real = SimulationResult.write_files

    def crashing(self, staged):
        paths = real(self, staged)
        paths[where].write_text(paths[where].read_text()[:50])  # half of it
        raise fault

    monkeypatch.setattr(SimulationResult, "write_files", crashing)
    with pytest.raises(type(fault)):
        s2_result.write(folder)
    assert snapshot(folder) == before
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # the staged folder is gone


@needs_cc
def test_a_run_folder_holds_one_run(tmp_path, s2_result):
    """Files of an earlier run that this one does not write go; files that are not a run's stay."""
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "NOT_RUN.txt").write_text("old note\n")
    (folder / "notes.txt").write_text("mine\n")
    paths = s2_result.write(folder)
    assert sorted(p.name for p in folder.iterdir()) == sorted([*(p.name for p in paths.values()), "notes.txt"])
    assert set(paths.values()) <= {folder / n for n in RUN_FILES}


@needs_cc
def test_identical_runs_write_identical_files_but_stats(tmp_path):
    from vangogh_codegen import simulate

    a, b = (simulate(Scenario.preset("s2")) for _ in range(2))
    b.stats["wall_time_s"] = a.stats["wall_time_s"] + 1.0  # what differs between identical runs
    pa, pb = a.write(tmp_path / "a"), b.write(tmp_path / "b")
    for kind in ("timeseries", "outputs", "events"):
        assert pa[kind].read_bytes() == pb[kind].read_bytes(), kind
    outputs = json.loads(pa["outputs"].read_text())
    assert not set(TIMING_STATS) & set(outputs["stats"]) and outputs["stats"]["steps"] == a.stats["steps"]
    stats = json.loads(pa["stats"].read_text())
    assert stats["wall_time_s"] == a.stats["wall_time_s"] and stats["steps"] == a.stats["steps"]
    assert outputs == {**a.to_json_dict(), "stats": {k: v for k, v in a.stats.items() if k not in TIMING_STATS}}


def test_staged_folder_keeps_the_target_on_error(tmp_path):
    target = tmp_path / "sweep"
    with staged_folder(target, owned=("sweep.*",)) as staged:
        (staged / "sweep.csv").write_text("old\n")
    with pytest.raises(RuntimeError):
        with staged_folder(target, owned=("sweep.*",)) as staged:
            (staged / "sweep.csv").write_text("run,")
            raise RuntimeError("a crash while writing")
    assert snapshot(tmp_path) == {"sweep/sweep.csv": b"old\n"}


def test_leftovers_of_a_killed_writer_are_removed(tmp_path):
    """A writer killed by SIGKILL cannot clean up; the next write of the same folder does."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    (tmp_path / f".run.partial-{dead}-0123abcd").mkdir()
    (tmp_path / f".run.partial-{dead}-0123abcd" / "timeseries.csv").write_text("t_s,")
    (tmp_path / f".other.partial-{dead}-0123abcd").mkdir()  # another folder's: not ours to judge here
    with staged_folder(tmp_path / "run") as staged:
        (staged / "outputs.json").write_text("{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == [f".other.partial-{dead}-0123abcd", "run"]


def test_study_run_folders_are_whole(tmp_path, monkeypatch):
    """The thesis study's runs/<name>/ and its twin copies: staged as well."""
    from vangogh_codegen.studies.thesis import files

    runs = tmp_path / "runs"
    runs.mkdir()
    files.write_run("a", None, "could not run", runs)
    files.write_run("b", None, "could not run either", runs)
    before = snapshot(runs)

    def boom(src, dst, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(dst))

    monkeypatch.setattr(files.shutil, "copy2", boom)
    with pytest.raises(OSError):
        files.copy_run(runs / "a", runs / "b")
    assert snapshot(runs) == before and sorted(p.name for p in runs.iterdir()) == ["a", "b"]
    monkeypatch.undo()
    files.copy_run(runs / "a", runs / "b")
    assert (runs / "b" / "NOT_RUN.txt").read_text() == "a: could not run\n"


# ----------------------------------------------------------------------------------------------
# --out problems: one line naming the path and the cause, before the work
# ----------------------------------------------------------------------------------------------


def _bad_out(kind: str, tmp_path: Path, request) -> tuple[Path, str]:
    if kind == "a file":
        (tmp_path / "f").write_text("x")
        return tmp_path / "f", "exists and is not a folder"
    if kind == "below a file":
        (tmp_path / "f").write_text("x")
        return tmp_path / "f" / "run", "is a file, not a folder"
    if kind == "/dev/full":
        return Path("/dev/full"), "exists and is not a folder"
    if kind == "a name too long":
        return tmp_path / ("n" * 300), "File name too long"
    if kind == "read-only":
        return request.getfixturevalue("readonly_dir") / "run", "cannot write there"
    if kind == "full disk":
        disk = request.getfixturevalue("tiny_disk")
        with pytest.raises(OSError), (disk / "fill").open("wb") as fh:
            for _ in range(100):  # fill it up
                fh.write(b"\0" * 4096)
                fh.flush()
        return disk / "run", "No space left on device"
    raise AssertionError(kind)


BAD_OUTS = ["a file", "below a file", "/dev/full", "read-only", "full disk"]


@pytest.mark.parametrize("kind", [*BAD_OUTS, "a name too long"])
def test_check_output_dir_names_path_and_cause(kind, tmp_path, request):
    path, cause = _bad_out(kind, tmp_path, request)
    with pytest.raises(OutputError) as info:
        check_output_dir(path)
    assert str(path) in str(info.value) and cause in str(info.value)


def test_check_output_dir_refuses_an_empty_path():
    with pytest.raises(OutputError, match="--out: the path is empty"):
        check_output_dir("")


@needs_cc
def test_cli_a_folder_where_a_run_file_goes(tmp_path):
    """The folder passes the check, but its outputs.json is a folder: exit 1, one line; nothing replaced."""
    (tmp_path / "run" / "outputs.json").mkdir(parents=True)
    (tmp_path / "run" / "events.csv").write_text("older\n")
    before = snapshot(tmp_path)
    done = cli("simulate", "--preset", "s2", "--out", str(tmp_path / "run"))
    line = error_line(done.stderr)
    assert done.returncode == 1 and f"{tmp_path / 'run' / 'outputs.json'} is a folder" in line
    assert snapshot(tmp_path) == before


@pytest.mark.slow
@pytest.mark.parametrize("kind", BAD_OUTS)
@needs_cc
def test_cli_bad_out_is_one_line_before_the_work(kind, tmp_path, request):
    """simulate, sweep and reproduce: exit 2 and one line. The sweep has far more runs than it could run
    within the timeout, so an exit inside it shows the folder was checked before the runs."""
    path, cause = _bad_out(kind, tmp_path, request)
    for args in (["simulate", "--preset", "s2"],
                 ["sweep", "--preset", "s2", "--vary", f"canvas.eta=0.15:0.5:{MAX_RUNS}", "--no-progress"],
                 ["reproduce", "--no-progress"]):
        done = cli(*args, "--out", str(path), timeout=60)
        line = error_line(done.stderr)
        assert done.returncode == 2, (args, done.stderr)
        assert str(path) in line and cause in line, line
        assert done.stdout == ""


@pytest.mark.slow
@needs_cc
def test_cli_disk_full_while_writing_keeps_the_old_files_and_the_rows(tiny_disk):
    """The folder passes the check but fills up while the sweep's tables are written: exit 1, one line
    naming the folder and the cause; the older tables stay whole; the rows are kept elsewhere."""
    out = tiny_disk / "sweep"
    first = cli("sweep", "--preset", "s2", "--vary", "canvas.eta=0.2,0.3", "--workers", "1", "--out", str(out))
    assert first.returncode == 0, first.stderr
    before = snapshot(out)
    done = cli("sweep", "--preset", "s2", "--vary", "canvas.eta=0.15:0.5:300", "--workers", "2", "--out", str(out),
               "--no-progress")
    line = error_line(done.stderr)
    assert done.returncode == 1
    assert f"cannot write into {out}: No space left on device" in line
    assert snapshot(out) == before
    kept = Path(line.split("are kept in ")[1].strip())
    try:
        with kept.open() as fh:
            rows = list(csv.DictReader(fh))
        assert len(rows) == 300 and {r["status"] for r in rows} == {"dry"}
    finally:
        import shutil

        shutil.rmtree(kept.parents[1], ignore_errors=True)


# ----------------------------------------------------------------------------------------------
# Dead workers (the pool, with items that kill their own process)
# ----------------------------------------------------------------------------------------------


def _square_or_die(marks: Path, item: int) -> int:
    """Kills its own process for item 7 always, for item 3 only the first time (a mark file)."""
    if item == 7:
        os.kill(os.getpid(), signal.SIGKILL)
    if item == 3 and not (marks / "3").exists():
        (marks / "3").write_text("died once")
        os.kill(os.getpid(), signal.SIGKILL)
    return item * item


def _lost_value(item: int, message: str) -> str:
    return f"lost {item}: {message}"


@needs_cc
def test_a_run_that_kills_its_worker_twice_is_lost_the_rest_recover(tmp_path):
    from functools import partial

    mapped = map_runs(partial(_square_or_die, tmp_path), list(range(20)), workers=2, chunksize=4,
                      progress=False, start_method="fork", lost=_lost_value)
    values = mapped.values
    assert values[7].startswith("lost 7: the worker process running this run died 2 times (pid ")
    assert "killed by SIGKILL" in values[7]
    assert values[:7] + values[8:] == [i * i for i in range(20) if i != 7]  # item 3 died once: run again
    assert (tmp_path / "3").exists()


@needs_cc
def test_without_lost_a_run_that_kills_its_worker_twice_raises(tmp_path):
    from functools import partial

    with pytest.raises(RunsError, match="died 2 times"):
        map_runs(partial(_square_or_die, tmp_path), [7, 1], workers=2, chunksize=1, progress=False,
                 start_method="fork")


def _die_at_start() -> None:
    os._exit(3)


def test_workers_that_die_at_start_stop_the_pool():
    import multiprocessing

    t0 = time.perf_counter()
    with pytest.raises(WorkerLostError, match=f"{MAX_START_FAILURES} worker processes in a row died .*exit code 3"):
        run_chunks(abs, [[(0, -1)], [(1, -2)]], 2, multiprocessing.get_context("fork"), initializer=_die_at_start)
    assert time.perf_counter() - t0 < 30


def _fails(item: int) -> int:
    raise ValueError(f"item {item} is bad")


def test_an_exception_of_the_function_propagates_and_stops_the_workers():
    import multiprocessing

    before = set(multiprocessing.active_children())
    with pytest.raises(ValueError, match="item [0-3] is bad"):  # whichever worker fails first
        map_runs(_fails, [0, 1, 2, 3], workers=2, chunksize=1, progress=False, start_method="fork")
    assert set(multiprocessing.active_children()) <= before


def _blas_threads(item: int) -> str | None:
    return os.environ.get("OPENBLAS_NUM_THREADS")


@pytest.mark.parametrize("parent", [None, "3"])
def test_workers_start_with_one_blas_thread_unless_the_environment_says(monkeypatch, parent):
    # a worker runs one stroke at a time: NumPy's OpenBLAS gets one thread (pool.WORKER_ENV), not one
    # spinning per core in every worker; a value the user set is passed on, and this process's
    # environment is left as it was
    if parent is None:
        monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    else:
        monkeypatch.setenv("OPENBLAS_NUM_THREADS", parent)
    mapped = map_runs(_blas_threads, [0, 1, 2, 3], workers=2, chunksize=1, progress=False)
    assert mapped.values == [parent or "1"] * 4
    assert os.environ.get("OPENBLAS_NUM_THREADS") == parent


# ----------------------------------------------------------------------------------------------
# Sweeps on the command line: a killed worker, a lost run, signals, resources
# ----------------------------------------------------------------------------------------------


def _children(pid: int) -> list[int]:
    done = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(p) for p in done.stdout.split()]


def _workers_of(pid: int) -> list[int]:
    out = []
    for child in _children(pid):
        try:
            if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes():
                out.append(child)
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in status  # a zombie has exited


def _start_sweep(out: Path, runs: int, env: dict | None = None) -> tuple[subprocess.Popen, list[int]]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "vangogh_codegen.cli", "sweep", "--preset", "s2", "--vary",
         f"canvas.eta=0.15:0.5:{runs}", "--workers", "2", "--out", str(out), "--no-progress"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, **(env or {})},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # a test runner may ignore SIGINT
    deadline = time.monotonic() + 30
    while len(workers := _workers_of(proc.pid)) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    return proc, workers


@pytest.mark.slow
@needs_cc
def test_cli_sweep_survives_a_killed_worker(tmp_path):
    """kill -KILL one worker in the middle of a sweep: every run is still computed, exactly as in one process."""
    runs = 9000  # (3,000 could end within the 1.5 s: about 2,000 s2 strokes a second on 2 idle cores)
    proc, workers = _start_sweep(tmp_path / "sweep", runs)
    time.sleep(1.5)
    assert proc.poll() is None, "the sweep ended before the kill: make it longer"
    os.kill(workers[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "Traceback" not in err and "vangogh: error" not in err
    with (tmp_path / "sweep" / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == runs and {r["status"] for r in rows} == {"dry"}
    serial = run_sweep(Scenario.preset("s2"), grid(dict([parse_vary(f"canvas.eta=0.15:0.5:{runs}")]))[::97],
                       workers=1, progress=False)
    for row in serial.rows:  # a sample of the runs, computed here: the same floats
        i = row["run"] * 97
        assert rows[i]["total_time_s"] == repr(row["total_time_s"]), i


@pytest.mark.slow
@needs_cc
def test_cli_sweep_with_a_run_that_kills_its_worker_exits_1_with_a_summary(tmp_path):
    out = tmp_path / "sweep"
    done = cli("sweep", "--preset", "s2", "--vary", "canvas.eta=0.2,0.25,0.3,0.35", "--workers", "2",
               "--out", str(out), "--no-progress",
               env={"PYTHONPATH": os.pathsep.join([str(HOOKS), str(ROOT)]), "VANGOGH_TEST_KILL_ETA": "0.3"})
    line = error_line(done.stderr)
    assert done.returncode == 1
    assert "1 of 4 runs were lost to the infrastructure" in line and "first: run 2" in line, line
    with (out / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["status"] for r in rows] == ["dry", "dry", LOST, "dry"]
    assert "died 2 times" in rows[2]["message"]


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
@needs_cc
def test_cli_sweep_stopped_by_a_signal_leaves_no_worker_and_no_table(tmp_path, sig, code):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "sweep.csv").write_text("run,status\n0,dry\n")  # an older sweep's table
    before = snapshot(out)
    proc, workers = _start_sweep(out, 9000)  # (long enough to be running after the 1 s, as above)
    time.sleep(1.0)
    children = _children(proc.pid)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == code, err
    assert error_line(err).startswith(f"vangogh: error: interrupted ({sig.name})")
    deadline = time.monotonic() + 5
    while any(_alive(p) for p in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in children if _alive(p)], "orphans outlived the sweep"
    assert set(workers) <= set(children)
    assert snapshot(out) == before  # nothing that looks like this sweep's table


@pytest.mark.slow
@needs_cc
def test_workers_die_with_a_killed_parent(tmp_path):
    """SIGKILL to the parent (no cleanup possible): the workers still end (PR_SET_PDEATHSIG, or the pipe)."""
    proc, workers = _start_sweep(tmp_path / "sweep", 4000)
    proc.kill()
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 10
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in workers if _alive(p)]


@needs_cc
def test_workers_are_capped_at_the_runs_and_warned_above_the_cores():
    base = Scenario.preset("s2")
    runs = grid({"canvas.eta": [0.2 + 0.01 * i for i in range(12)]})
    with pytest.warns(RuntimeWarning, match=f"workers = 1000 is more than the {usable_cores()} usable cores"):
        result = run_sweep(base, runs, workers=1000, progress=False)
    assert result.workers <= min(len(runs), OVERSUBSCRIBE * usable_cores())
    assert len(result.rows) == 12 and {r["status"] for r in result.rows} == {"dry"}
    small = run_sweep(base, runs[:2], workers=usable_cores(), progress=False)
    assert small.workers <= 2


@pytest.mark.parametrize("text", ["canvas.eta=0.2:0.4:30000000", f"canvas.eta=0.2:0.4:{MAX_RUNS + 1}",
                                  "canvas.eta=0.2:0.4:99999999999999999999999"])
def test_a_grid_too_large_is_refused_with_its_size(text):
    with pytest.raises(ScenarioError, match=r"runs|digits") as info:
        parse_vary(text)
    assert f"{MAX_RUNS:,}" in str(info.value)


def test_a_product_too_large_is_refused_before_it_is_made():
    vary = {"canvas.eta": [0.2] * 1000, "canvas.mu": [0.3] * 1000}
    with pytest.raises(ScenarioError, match=r"1,000,000 runs; their rows would take about 8 GB"):
        grid(vary)


def test_cli_grid_too_large_is_one_line():
    done = cli("sweep", "--preset", "s2", "--vary", "canvas.eta=0.2:0.4:30000000", timeout=60)
    line = error_line(done.stderr)
    assert done.returncode == 2 and "30,000,000 runs" in line and "GB" in line


def _squares_or_die(marks: Path, items: list) -> list:
    """_square_or_die over a whole chunk at once (a Batched task's ``many``)."""
    return [_square_or_die(marks, item) for item in items]


@needs_cc
def test_a_batched_chunk_whose_run_kills_its_worker_loses_only_that_run(tmp_path):
    from functools import partial

    from vangogh_codegen.runs import Batched

    fn = Batched(partial(_square_or_die, tmp_path), partial(_squares_or_die, tmp_path))
    mapped = map_runs(fn, list(range(20)), workers=2, chunksize=6, progress=False, start_method="fork",
                      lost=_lost_value)
    values = mapped.values
    # the chunk [6..11] dies with item 7 in it: its first unfinished item (6) runs alone, then the rest
    # as a chunk again, until 7 runs alone and dies a second time
    assert values[7].startswith("lost 7: the worker process running this run died 2 times (pid ")
    assert values[:7] + values[8:] == [i * i for i in range(20) if i != 7]
