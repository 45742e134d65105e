"""The platform wheel carries the compiled libraries, found by content hash; a source tree compiles them
at run time and says so on stderr.

The slow test builds the wheel (``pip wheel``, the build backend compiling the libraries), installs it
into a fresh venv (``--no-deps``; the dependencies come from this interpreter's site-packages through a
``.pth`` line, so no network is needed) and runs ``vangogh simulate`` and ``vangogh reproduce`` from a
folder outside the source tree with no C compiler on PATH, ``CC`` unset and an empty kernel cache.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest
from conftest import needs_cc

from vangogh_codegen.runtime import build

ROOT = Path(__file__).resolve().parents[1]


def _sources(tmp_path: Path) -> list[Path]:
    src = tmp_path / "src"
    src.mkdir()
    (src / "toy.h").write_text("double toy(double x);\n")
    (src / "toy.c").write_text('#include "toy.h"\ndouble toy(double x) { return 2.0 * x; }\n')
    return [src / "toy.c"]


def test_the_prebuilt_name_follows_the_sources_and_flags_not_the_include_paths(tmp_path):
    sources = _sources(tmp_path)
    key = build.source_key(sources)
    assert build.source_key(sources, ("-I/somewhere/else",)) == key
    assert build.source_key(sources, ("-O0",)) != key
    (tmp_path / "src" / "toy.h").write_text("double toy(double x); /* edited */\n")
    assert build.source_key(sources) != key, "an edited header must miss the prebuilt library"


def test_a_prebuilt_library_is_used_without_a_compiler(tmp_path, monkeypatch):
    sources = _sources(tmp_path)
    prebuilt = tmp_path / "_lib"
    monkeypatch.setattr(build, "prebuilt_dir", lambda: prebuilt)
    prebuilt.mkdir()
    target = build.prebuilt_path("toy", sources)
    target.write_bytes(b"stands for a compiled library")
    monkeypatch.setenv("VANGOGH_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("PATH", str(tmp_path / "nothing"))
    monkeypatch.delenv("CC", raising=False)
    assert build.build_shared_library("toy", sources) == target
    assert not (tmp_path / "cache").exists()
    (tmp_path / "src" / "toy.c").write_text('#include "toy.h"\ndouble toy(double x) { return 3.0 * x; }\n')
    with pytest.raises(build.BuildError, match="no C compiler found"):
        build.build_shared_library("toy", sources)


@needs_cc
def test_the_run_time_build_says_so_once(tmp_path, monkeypatch, capfd):
    sources = _sources(tmp_path)
    monkeypatch.setenv("VANGOGH_CACHE_DIR", str(tmp_path / "cache"))
    first = build.build_shared_library("toy", sources)
    assert "compiling the kernels, once (toy" in capfd.readouterr().err
    assert build.build_shared_library("toy", sources) == first
    assert capfd.readouterr().err == ""


def _wheel(tmp_path: Path) -> Path:
    """``pip wheel`` of a copy of the source tree (the worktree stays clean)."""
    src = tmp_path / "source"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "out", "build", "dist", "*.egg-info",
                                                              "__pycache__", ".pytest_cache", "docs/_build"))
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist"),
                           str(src)], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (wheel,) = (tmp_path / "dist").glob("vangogh_codegen-*.whl")
    return wheel


@pytest.mark.slow
@needs_cc
def test_the_wheel_runs_without_a_compiler(tmp_path):
    wheel = _wheel(tmp_path)
    assert "py3-none-any" not in wheel.name, f"{wheel.name} is not a platform wheel"
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    bindir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    py = bindir / "python"
    proc = subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (Path(site) / "_vangogh_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "PYTHONPATH", "VANGOGH_GENERATED_DIR")}
    env.update(PATH=str(bindir), VANGOGH_CACHE_DIR=str(work / "cache"), HOME=str(work), MPLBACKEND="Agg")
    assert not any(shutil.which(cc, path=env["PATH"]) for cc in ("cc", "gcc", "clang"))
    # the installed package, with only its declared dependencies (no SciPy, no pandas)
    launcher = ("import sys; sys.modules['scipy'] = sys.modules['pandas'] = None; "
                "import vangogh_codegen, vangogh_codegen.cli as cli; "
                "assert 'site-packages' in vangogh_codegen.__file__, vangogh_codegen.__file__; "
                "sys.exit(cli.main())")

    def vangogh(*argv: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(py), "-c", launcher, *argv], cwd=work, env=env, capture_output=True, text=True,
                              timeout=900)

    run = vangogh("simulate", "--preset", "s2", "--json")
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["status"] == "dry"
    assert "compiling" not in run.stderr
    assert not (work / "cache").exists(), "the wheel's prebuilt libraries were not used"

    report = vangogh("reproduce", "--out", "report", "--no-progress")
    assert report.returncode == 0, report.stderr
    assert "not drawn" not in report.stdout and "Image not drawn" not in (work / "report" / "REPORT.md").read_text()
    assert "compiling" not in report.stderr
    from vangogh_codegen.studies.thesis import CANVAS_FILE, figure_plan

    drawn = {p.name for p in (work / "report" / "figures").glob("*.png")}
    missing = {f.file for f in figure_plan()} | {CANVAS_FILE}
    assert not missing - drawn, f"not drawn: {sorted(missing - drawn)}"
