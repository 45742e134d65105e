"""Sweeps (vangogh_codegen.sweep, `vangogh sweep`): grids, --vary parsing, local and Dask runs that
agree bitwise with serial runs, failed runs as rows, the CSV/Markdown files, and the kernel cache
surviving concurrent builders."""

from __future__ import annotations

import csv
import ctypes
import multiprocessing
import os
from pathlib import Path

import pytest

from conftest import needs_cc, require
from vangogh_codegen import Scenario
from vangogh_codegen.results import OUTPUT_KEYS
from vangogh_codegen.scenario import ScenarioError
from vangogh_codegen.sweep import SweepResult, grid, parse_varies, parse_vary, run_sweep

PRESET = "s5-speed-control"  # ends with a dry brush; the sweeps below do not depend on it
ETAS = [0.2, 0.3, 0.4]


@pytest.fixture(scope="module")
def base() -> Scenario:
    return Scenario.preset(PRESET)


@pytest.fixture(scope="module")
def serial(base) -> SweepResult:
    return run_sweep(base, grid({"canvas.eta": ETAS}), workers=1, progress=False)


# ----------------------------------------------------------------------------------------------
# grid and parse_vary
# ----------------------------------------------------------------------------------------------


def test_grid_order_and_size():
    g = grid({"canvas.eta": [0.2, 0.3, 0.4], "canvas.mu": [0.1, 0.5], "control.speed.enabled": [True, False]})
    assert len(g) == 12
    assert g[0] == {"canvas.eta": 0.2, "canvas.mu": 0.1, "control.speed.enabled": True}
    assert g[1] == {"canvas.eta": 0.2, "canvas.mu": 0.1, "control.speed.enabled": False}
    assert g[2] == {"canvas.eta": 0.2, "canvas.mu": 0.5, "control.speed.enabled": True}
    assert g[-1] == {"canvas.eta": 0.4, "canvas.mu": 0.5, "control.speed.enabled": False}
    assert [d["canvas.eta"] for d in g] == [0.2] * 4 + [0.3] * 4 + [0.4] * 4  # first key slowest
    assert g == grid({"canvas.eta": [0.2, 0.3, 0.4], "canvas.mu": [0.1, 0.5],
                      "control.speed.enabled": [True, False]})
    assert grid({}) == [{}]
    with pytest.raises(ScenarioError, match="canvas.mu has no values"):
        grid({"canvas.eta": [0.2], "canvas.mu": []})


def test_parse_vary_lists_and_ranges():
    assert parse_vary("canvas.eta=0.2,0.3,0.4") == ("canvas.eta", [0.2, 0.3, 0.4])
    assert parse_vary(" canvas.eta = 0.3 ") == ("canvas.eta", [0.3])
    assert parse_vary("control.speed.enabled=true,off") == ("control.speed.enabled", [True, False])
    name, values = parse_vary("canvas.eta=0.2:0.4:5")
    assert name == "canvas.eta"
    assert values == [0.2, 0.25, 0.3, 0.35, 0.4]
    assert values[0] == 0.2 and values[-1] == 0.4 and all(type(v) is float for v in values)
    assert parse_vary("canvas.eta=0.3:0.5:1")[1] == [0.3]
    assert len(parse_vary("canvas.eta=0.2:0.4:1000")[1]) == 1000
    assert parse_varies(["canvas.eta=0.2,0.3", "canvas.mu=0.1:0.5:3"]) == {
        "canvas.eta": [0.2, 0.3], "canvas.mu": [0.1, 0.3, 0.5]}


@pytest.mark.parametrize("text, match", [
    ("canvas.etta=0.2,0.3", r'unknown key "canvas.etta".*canvas\.eta'),
    ("canvas.eta=0.2,abc", r"canvas\.eta = .*abc.* is not allowed"),
    ("canvas.eta=0.2,,0.3", r"canvas\.eta: empty value"),
    ("canvas.eta=", r"canvas\.eta: empty value"),
    ("canvas.eta", r"key=v1,v2"),
    ("canvas.eta=0.2:0.4", r"canvas\.eta=0\.2:0\.4: a range is start:stop:count"),
    ("canvas.eta=0.2:0.4:0", r"canvas\.eta=0\.2:0\.4:0: the count"),
    ("canvas.eta=0.2:0.4:2.5", r"canvas\.eta=.*the count"),
    ("control.speed.enabled=0:1:2", r"control\.speed\.enabled=0:1:2: a range .* needs a number key"),
])
def test_parse_vary_errors_name_the_key(text, match):
    with pytest.raises(ScenarioError, match=match):
        parse_vary(text)


def test_parse_varies_rejects_a_key_twice():
    with pytest.raises(ScenarioError, match="canvas.eta is given twice"):
        parse_varies(["canvas.eta=0.2", "canvas.eta=0.3"])


# ----------------------------------------------------------------------------------------------
# running
# ----------------------------------------------------------------------------------------------


@needs_cc
def test_rows_in_input_order_with_outputs(serial, base):
    assert [r["run"] for r in serial.rows] == [0, 1, 2]
    assert [r["canvas.eta"] for r in serial.rows] == ETAS
    assert serial.columns == ["run", "canvas.eta", "status", "message", *OUTPUT_KEYS]
    from vangogh_codegen import simulate

    for row, eta in zip(serial.rows, ETAS):
        direct = simulate(base.with_overrides({"canvas.eta": eta}), check=False)
        assert row["status"] == direct.status
        assert {k: row[k] for k in OUTPUT_KEYS} == {k: direct.outputs[k] for k in OUTPUT_KEYS}  # same floats
        assert not any(isinstance(v, float) and v != v for v in row.values())  # no NaN


@needs_cc
def test_two_workers_give_identical_rows(serial, base):
    parallel = run_sweep(base, grid({"canvas.eta": ETAS}), workers=2, progress=False, chunksize=1)
    assert parallel.workers == 2
    assert [list(map(repr, r.values())) for r in parallel.rows] == \
           [list(map(repr, r.values())) for r in serial.rows]  # bitwise: repr of every float


@needs_cc
def test_failed_runs_are_rows(base):
    runs = [{"canvas.eta": 0.3}, {"canvas.x": 0.7}, {"canvas.eta": -1.0}, {"canvas.eta": "abc"},
            {"canvas.x": 0.3}]
    from vangogh_codegen.scenario import ScenarioWarning

    with pytest.warns(ScenarioWarning, match="beyond the reach"):  # canvas.x = 0.7, re-emitted once
        res = run_sweep(base, runs, workers=1, progress=False)
    good, far, negative, text, pressed = res.rows
    assert res.override_keys == ["canvas.eta", "canvas.x"]
    # the valid run paints to dry, as the same scenario run directly does (its outputs, to the bit)
    from vangogh_codegen import simulate

    direct = simulate(base.with_overrides({"canvas.eta": 0.3}), check=False)
    assert good["status"] == "dry" and good["message"] == "", good
    assert all(good[k] == direct.outputs[k] for k in OUTPUT_KEYS)
    # the brush never reaches the canvas: the simulator's t_max, with its outputs
    assert far["status"] == "t_max" and "never reached the canvas" in far["message"]
    assert far["canvas.x"] == 0.7 and far["canvas.eta"] is None
    assert far["stroke_length_cm"] == 0.0 and far["paint_quality_mL_per_cm"] is None
    # values the scenario layer rejects: rows with its message, no outputs
    assert negative["status"] == "invalid" and "canvas.eta" in negative["message"]
    assert text["status"] == "invalid" and "abc" in text["message"]
    assert pressed["status"] == "invalid" and "the brush must start off the canvas" in pressed["message"]
    for row in (negative, text, pressed):
        assert all(row[k] is None for k in OUTPUT_KEYS)
    assert res.n_failed == len(res.failed) == 4


@needs_cc
def test_base_travels_as_toml_and_numpy_values_are_plain(base, tmp_path):
    changed = base.with_overrides({"canvas.mu": "0.45", "brush.size": "large"})
    assert Scenario.from_toml_text(changed.to_toml()) == changed  # what a task rebuilds
    import numpy as np
    res = run_sweep(changed, [{"canvas": {"eta": v}} for v in np.linspace(0.2, 0.3, 2)], workers=1,
                    progress=False)
    assert [type(r["canvas.eta"]) for r in res.rows] == [float, float]
    assert "np.float64" not in res.to_csv(tmp_path / "s.csv").read_text()


def test_unknown_override_key_raises_before_running(base):
    with pytest.raises(ScenarioError, match='unknown key "canvas.etta"'):
        run_sweep(base, [{"canvas.eta": 0.2}, {"canvas.etta": 0.3}], workers=1, progress=False)
    with pytest.raises(ScenarioError, match="workers"):
        run_sweep(base, [{}], workers=0, progress=False)


@needs_cc
def test_csv_and_markdown(serial, tmp_path):
    csv_path = serial.to_csv(tmp_path / "a" / "sweep.csv")
    md_path = serial.to_markdown(tmp_path / "a" / "sweep.md")
    with csv_path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == serial.columns
    assert len(rows) == 1 + len(ETAS)
    col = {name: i for i, name in enumerate(rows[0])}
    for line, row in zip(rows[1:], serial.rows):
        assert float(line[col["canvas.eta"]]) == row["canvas.eta"]
        for k in OUTPUT_KEYS:
            v = row[k]
            if v is None:
                assert line[col[k]] == ""
            elif isinstance(v, bool):
                assert line[col[k]] == ("true" if v else "false")
            else:
                assert float(line[col[k]]) == v  # exact round trip
        assert "nan" not in ",".join(line).lower()
    md = md_path.read_text()
    table = [ln for ln in md.splitlines() if ln.startswith("|")]
    assert len(table) == 2 + len(ETAS)
    header = table[0]
    for text in ("canvas.eta (mL/(mm s))", "total time (s)", "stroke length (cm)", "paint area (cm^2)",
                 "paint quality (mL/cm)", "status", "message"):
        assert text in header
    assert all(ln.count("|") == header.count("|") for ln in table)


# ----------------------------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------------------------


@needs_cc
def test_cli_sweep(tmp_path, capsys, serial):
    from vangogh_codegen import cli

    out = tmp_path / "sweep"
    code = cli.main(["sweep", "--preset", PRESET, "--vary", "canvas.eta=0.2,0.3,0.4", "--workers", "1",
                     "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "| run | canvas.eta (mL/(mm s)) |" in captured.out
    assert f"{serial.n_failed} of 3 runs failed" in captured.out
    ref = tmp_path / "ref.csv"
    serial.to_csv(ref)
    assert (out / "sweep.csv").read_text() == ref.read_text()
    assert (out / "sweep.md").is_file()

    # a grid with failed rows still exits 0; --set changes the base
    code = cli.main(["sweep", "--preset", PRESET, "--set", "canvas.mu=0.5", "--vary", "canvas.eta=-1,0.3",
                     "--vary", "canvas.x=0.7", "--workers", "1", "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "2 of 2 runs failed" in captured.out
    rows = list(csv.DictReader((out / "sweep.csv").open(newline="")))
    assert [r["status"] for r in rows] == ["invalid", "t_max"]


@pytest.mark.parametrize("argv, match", [
    (["--vary", "canvas.etta=0.2"], 'unknown key "canvas.etta"'),
    (["--vary", "canvas.eta=0.2,x"], "canvas.eta"),
    (["--vary", "canvas.eta=0.2", "--vary", "canvas.eta=0.3"], "given twice"),
    ([], "--vary"),
    (["--vary", "canvas.eta=0.2", "--workers", "0"], "--workers"),
    (["--vary", "canvas.eta=0.2", "--bogus"], "unrecognized arguments"),
    (["--vary", "canvas.eta=0.2", "--set", "canvas.etx=1"], 'unknown key "canvas.etx"'),
])
def test_cli_sweep_bad_input(tmp_path, capsys, argv, match):
    from vangogh_codegen import cli

    code = cli.main(["sweep", "--preset", PRESET, "--out", str(tmp_path), "--no-progress", *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("vangogh: error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert match in err
    assert not (tmp_path / "sweep.csv").exists()


def test_cli_sweep_bad_scheduler_address(capsys):
    require("dask.distributed")
    from vangogh_codegen import cli

    assert cli.main(["sweep", "--preset", PRESET, "--vary", "canvas.eta=0.2", "--scheduler", "bogus://x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vangogh: error: --scheduler:") and err.count("\n") == 1


def test_cli_sweep_needs_a_scenario(capsys):
    from vangogh_codegen import cli

    assert cli.main(["sweep", "--vary", "canvas.eta=0.2"]) == 2
    assert "sweep needs a scenario" in capsys.readouterr().err


# ----------------------------------------------------------------------------------------------
# Dask
# ----------------------------------------------------------------------------------------------


@pytest.mark.slow  # ~4 s on an idle 2-core machine (the workers compile the kernels), >10 s when loaded
@needs_cc
def test_dask_local_cluster_matches_local(serial, base, tmp_path):
    distributed = require("dask.distributed")
    worker_cache = tmp_path / "worker-cache"  # empty: the workers build the kernels themselves
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, env={"VANGOGH_CACHE_DIR": str(worker_cache)}) as cluster:
        res = run_sweep(base, grid({"canvas.eta": ETAS}), scheduler=cluster.scheduler_address,
                        progress=False, chunksize=1)
        with distributed.Client(cluster.scheduler_address) as client:  # a Client works too
            again = run_sweep(base, grid({"canvas.eta": ETAS}), scheduler=client, progress=False)
    assert res.scheduler == cluster.scheduler_address
    for other in (res, again):
        assert [list(map(repr, r.values())) for r in other.rows] == \
               [list(map(repr, r.values())) for r in serial.rows]
    assert list(worker_cache.glob("vangogh_kernels-*.so")), "the workers did not build their own kernels"


def test_dask_missing_is_a_clear_error(base, monkeypatch):
    import builtins

    from vangogh_codegen.sweep import SweepError

    real_import = builtins.__import__

    def no_dask(name, *args, **kwargs):
        if name.startswith("dask"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    with pytest.raises(SweepError, match=r"vangogh-codegen\[distributed\]"):
        run_sweep(base, [{}], scheduler="tcp://127.0.0.1:1", progress=False)


# ----------------------------------------------------------------------------------------------
# runs: run_one's error policy, map_runs's order
# ----------------------------------------------------------------------------------------------


@needs_cc
@pytest.mark.parametrize("workers", [1, 2])
def test_map_runs_keeps_input_order(workers):
    from vangogh_codegen.runs import map_runs, one_line

    items = [f" run  {i} " for i in range(7)]
    mapped = map_runs(one_line, items, workers=workers, chunksize=2, progress=False)
    assert mapped.values == [f"run {i}" for i in range(7)]
    assert mapped.workers == workers


@needs_cc
def test_run_one_statuses(base, monkeypatch):
    from vangogh_codegen.runs import INVALID, OS_ERROR, run_one
    from vangogh_codegen.runtime import simulate as simulate_mod
    from vangogh_codegen.runtime.errors import SimulationError

    bad = run_one(base, {"canvas.eta": -1.0})
    assert bad.status == INVALID and "canvas.eta" in bad.message and bad.result is None
    assert all(v is None for v in bad.outputs.values())
    real = simulate_mod.simulate
    partial = real(base.with_overrides({"sim.t_max": 0.05}), check=False)  # stops before the canvas

    def cannot_finish(scenario, **kw):
        raise SimulationError("could not finish", partial)

    monkeypatch.setattr(simulate_mod, "simulate", cannot_finish)
    out = run_one(base)
    assert out.status == partial.status and out.message == "could not finish" and out.result is partial
    assert out.outputs["total_time_s"] == partial.outputs["total_time_s"]

    def disk_full(scenario, **kw):
        raise OSError(28, "No space left on device", "/x/y")

    monkeypatch.setattr(simulate_mod, "simulate", disk_full)
    out = run_one(base)
    assert out.status == OS_ERROR and out.message == "OSError: No space left on device (/x/y)"


# ----------------------------------------------------------------------------------------------
# The kernel cache under concurrent builders
# ----------------------------------------------------------------------------------------------

N_RACERS = 4


def _race_build(cache: str, barrier, queue) -> None:
    os.environ["VANGOGH_CACHE_DIR"] = cache
    from vangogh_codegen.paths import generated_dir
    from vangogh_codegen.runtime.build import build_shared_library

    sources = [generated_dir() / "c" / "vangogh_pm2.c"]
    barrier.wait(timeout=60)
    try:
        queue.put(("ok", str(build_shared_library("vangogh_race", sources))))
    except Exception as exc:  # pragma: no cover - reported to the test
        queue.put(("error", f"{type(exc).__name__}: {exc}"))


@needs_cc
def test_concurrent_builds_share_one_library(tmp_path):
    cache = tmp_path / "cache"  # fresh: every racer finds nothing and builds
    ctx = multiprocessing.get_context("spawn")
    barrier = ctx.Barrier(N_RACERS)
    queue = ctx.Queue()
    procs = [ctx.Process(target=_race_build, args=(str(cache), barrier, queue)) for _ in range(N_RACERS)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert all(status == "ok" for status, _ in results), results
    paths = {path for _, path in results}
    assert len(paths) == 1
    lib_path = Path(paths.pop())
    assert lib_path.parent == cache and lib_path.is_file()
    # only the library, its lock file and its sidecar (size, SHA-256): no temporary files left behind
    assert sorted(p.name for p in cache.iterdir()) == sorted([lib_path.name, lib_path.stem + ".lock",
                                                         lib_path.name + ".sha256"])
    # the library loads and its kernels work: the tip of a stretched arm is at x = L1 + L2
    lib = ctypes.CDLL(str(lib_path))
    fk = lib.pm2_forward_kinematics_checked
    fk.restype = ctypes.c_int
    q = (ctypes.c_double * 2)(0.0, 0.0)
    p = (ctypes.c_double * 7)(0.343, 0.267, 1.51, 0.873, 0.0392, 0.00808, 9.81)
    out = (ctypes.c_double * 3)()
    assert fk(q, p, out) == 0
    assert out[0] == pytest.approx(0.61) and out[1] == pytest.approx(0.0, abs=1e-15)
