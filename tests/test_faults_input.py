"""Faults of input, cache and checks (issue 11, part A), each class reproduced through the CLI (a
subprocess: exit 1 or 2, exactly one line on stderr, no traceback, no "internal error") and the API:

- a damaged compiled library (truncated, empty, garbage, one that fails to load) is rebuilt; an
  unusable cache folder (a file, below a file, read-only) falls back to a private one with one warning;
- no silent wrong number from load_dynamics (byte order, strides, dtypes; bool, complex, object, None
  refused naming the argument; links checked);
- numbers the parser cannot hold (400 digits, 10**400, 1e999), numbers as users write them (1_0, 0,3),
  NumPy scalars;
- values the checks used to let through (rtol, event_tol, atol; the whole arm off the canvas at the
  start, and the collision terminal during a run);
- messages: long values shortened, the file named, a duplicate --set warned.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from conftest import ALL_BACKENDS, needs_cc, require

REPO = Path(__file__).resolve().parent.parent


#: the one informational line a run may print when it compiles (runtime/build.py): not a diagnostic
COMPILE_NOTICE = "vangogh: compiling the kernels, once ("


def vangogh(*args, env=None, cwd=None):
    """(exit code, stdout, stderr without the compile notice) of a CLI run."""
    full_env = {**os.environ, **(env or {})}
    proc = subprocess.run([sys.executable, "-m", "vangogh_codegen.cli", *args], capture_output=True, text=True,
                          cwd=cwd or REPO, env=full_env, timeout=300)
    err = "".join(line for line in proc.stderr.splitlines(keepends=True) if not line.startswith(COMPILE_NOTICE))
    return proc.returncode, proc.stdout, err


def one_error_line(result: tuple[int, str, str], expected_code: int) -> str:
    """The single stderr line of a failed command ``(code, stdout, stderr)`` (no traceback, no internal
    error)."""
    code, _, err = result
    assert code == expected_code, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and "internal error" not in err
    assert lines[0].startswith("vangogh: error: ")
    return lines[0]


# ----------------------------------------------------------------------------------------------
# The compile cache heals itself
# ----------------------------------------------------------------------------------------------

TOY_NAME = "vangogh_fault_toy"


def _toy_sources():
    from vangogh_codegen.paths import generated_dir

    return [generated_dir() / "c" / "vangogh_pm2.c"]


def _stretched_tip_x(path: Path) -> float:
    lib = ctypes.CDLL(str(path))
    fk = lib.pm2_forward_kinematics_checked
    fk.restype = ctypes.c_int
    q = (ctypes.c_double * 2)(0.0, 0.0)
    p = (ctypes.c_double * 7)(0.343, 0.267, 1.51, 0.873, 0.0392, 0.00808, 9.81)
    out = (ctypes.c_double * 3)()
    assert fk(q, p, out) == 0
    return out[0]


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """An empty cache folder of its own (and no fallback folder chosen yet)."""
    from vangogh_codegen.runtime import build

    cache = tmp_path / "cache"
    monkeypatch.setenv("VANGOGH_CACHE_DIR", str(cache))
    monkeypatch.setattr(build, "_FALLBACK", [])
    return cache


def _damage(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[:1000])
    elif how == "zero":
        path.write_bytes(b"")
    elif how == "garbage":
        path.write_bytes(os.urandom(len(data)))
    elif how == "no sidecar":
        path.with_name(path.name + ".sha256").unlink()
    elif how == "bad sidecar":
        path.with_name(path.name + ".sha256").write_text("{not json")


@needs_cc
@pytest.mark.parametrize("how", ["truncated", "zero", "garbage", "no sidecar", "bad sidecar"])
def test_a_damaged_library_is_rebuilt_before_it_is_loaded(fresh_cache, how):
    from vangogh_codegen.runtime.build import build_shared_library, sidecar, verified

    path = build_shared_library(TOY_NAME, _toy_sources())
    record = json.loads(sidecar(path).read_text())
    assert record == {"size": path.stat().st_size, "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}
    good = path.read_bytes()
    _damage(path, how)
    assert not verified(path)
    again = build_shared_library(TOY_NAME, _toy_sources())
    assert again == path and verified(path) and path.stat().st_size == len(good)
    assert _stretched_tip_x(path) == pytest.approx(0.61)


@needs_cc
def test_a_library_that_fails_to_load_is_rebuilt_once_then_the_error_is_one_line(fresh_cache):
    from vangogh_codegen.runtime.build import build_shared_library, load_built
    from vangogh_codegen.runtime.errors import BuildError

    path = build_shared_library(TOY_NAME, _toy_sources())
    garbage = os.urandom(5000)  # garbage with a sidecar that matches it: passes the check, fails dlopen
    path.write_bytes(garbage)
    path.with_name(path.name + ".sha256").write_text(
        json.dumps({"size": len(garbage), "sha256": hashlib.sha256(garbage).hexdigest()}))
    rebuilds = []

    def rebuild():
        rebuilds.append(1)
        return build_shared_library(TOY_NAME, _toy_sources(), rebuild=True)

    lib = load_built(path, rebuild, lambda p: ctypes.CDLL(str(p)), "the toy")
    assert rebuilds == [1] and lib.pm2_forward_kinematics_checked
    with pytest.raises(BuildError, match=r"^cannot load the toy from .* even after rebuilding it: ") as info:
        load_built(path, rebuild, lambda p: ctypes.CDLL(str(p) + ".missing"), "the toy")
    assert rebuilds == [1, 1] and "\n" not in str(info.value)


@needs_cc
def test_cache_entries_that_are_folders_fall_back(fresh_cache):
    """A folder where the library's lock file would go: the cache cannot be written, the fallback can."""
    from vangogh_codegen.runtime import build

    first = build.build_shared_library(TOY_NAME, _toy_sources())
    first.unlink()
    first.with_suffix(".lock").unlink()
    first.with_suffix(".lock").mkdir()
    with pytest.warns(build.CacheWarning, match="VANGOGH_CACHE_DIR"):
        path = build.build_shared_library(TOY_NAME, _toy_sources())
    assert path.parent != fresh_cache and _stretched_tip_x(path) == pytest.approx(0.61)


@needs_cc
def test_no_usable_folder_at_all_is_one_build_error(tmp_path, monkeypatch):
    import tempfile

    from vangogh_codegen.runtime import build
    from vangogh_codegen.runtime.errors import BuildError

    monkeypatch.setattr(build, "_FALLBACK", [])
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    monkeypatch.setenv("VANGOGH_CACHE_DIR", str(blocker))
    monkeypatch.setattr(tempfile, "tempdir", str(blocker / "tmp"))  # no temporary folder either
    with pytest.raises(BuildError, match=r"cannot be used \(it is a file\), nor a temporary folder .*VANGOGH_CACHE_DIR"):
        build.build_shared_library(TOY_NAME, _toy_sources())


@needs_cc
@pytest.mark.parametrize("kind", ["a file", "below a file", "not writable"])
def test_an_unusable_cache_folder_falls_back_with_one_warning(tmp_path, monkeypatch, kind):
    from vangogh_codegen.runtime import build
    from vangogh_codegen.runtime.errors import CacheWarning

    monkeypatch.setattr(build, "_FALLBACK", [])
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    folder = {"a file": blocker, "below a file": blocker / "sub", "not writable": tmp_path / "ro"}[kind]
    monkeypatch.setenv("VANGOGH_CACHE_DIR", str(folder))
    if kind == "not writable":
        folder.mkdir()
        real_access = os.access
        monkeypatch.setattr(build.os, "access", lambda p, mode, **kw: False if Path(p) == folder else
                            real_access(p, mode, **kw))  # chmod does not stop root
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        path = build.build_shared_library(TOY_NAME, _toy_sources())
        path2 = build.build_shared_library(TOY_NAME, _toy_sources())
    cache_warnings = [w for w in caught if issubclass(w.category, CacheWarning)]
    assert len(cache_warnings) == 1, [str(w.message) for w in caught]
    text = str(cache_warnings[0].message)
    assert str(folder) in text and "VANGOGH_CACHE_DIR" in text
    assert path == path2 and path.parent != folder and path.is_file()
    assert _stretched_tip_x(path) == pytest.approx(0.61)


@needs_cc
def test_cli_heals_a_truncated_kernel_library(tmp_path):
    """The reproducer: a truncated library in the cache (a SIGBUS on every later run before)."""
    from vangogh_codegen.runtime.library import c_library_path

    built = c_library_path()  # the suite's own library: copied, not rebuilt
    cache = tmp_path / "cache"
    cache.mkdir()
    for f in (built, built.with_name(built.name + ".sha256")):
        (cache / f.name).write_bytes(f.read_bytes())
    lib = cache / built.name
    lib.write_bytes(lib.read_bytes()[:1000])
    code, out, err = vangogh("simulate", "--preset", "s2", env={"VANGOGH_CACHE_DIR": str(cache)})
    assert code == 0 and err == "", err
    assert lib.read_bytes() == built.read_bytes()


@needs_cc
def test_cli_survives_a_file_as_cache_folder(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    code, out, err = vangogh("simulate", "--preset", "s2", env={"VANGOGH_CACHE_DIR": str(blocker)})
    assert code == 0, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("vangogh: warning: ") and "VANGOGH_CACHE_DIR" in lines[0]
    assert str(blocker) in lines[0] and "internal error" not in err


# ----------------------------------------------------------------------------------------------
# No silent wrong number from load_dynamics
# ----------------------------------------------------------------------------------------------

Q = np.array([-1.3, 0.5])


@pytest.mark.parametrize("backend", ALL_BACKENDS)
def test_byte_order_strides_and_float_widths_give_the_right_numbers(backend):
    from vangogh_codegen import load_dynamics, quanser_parameters

    d, p = load_dynamics("centre_of_mass", backend), quanser_parameters()
    ref = d.M(Q, p)
    assert np.array_equal(d.M(Q.astype(">f8"), p), ref)
    assert np.array_equal(d.M(Q, p.astype(">f8")), ref)
    assert np.array_equal(d.M(np.array([-1.3, 7.0, 0.5])[::2], p), ref)  # a strided view
    assert np.array_equal(d.M(np.asfortranarray(Q), p), ref)
    assert np.allclose(d.M(Q.astype(np.float32), p), ref, atol=1e-6)
    assert np.array_equal(d.M(np.array([-1, 0]), p), d.M(np.array([-1.0, 0.0]), p))  # integers
    assert np.array_equal(d.fk(Q.astype(">f4"), p), d.fk(Q.astype(">f4").astype(float), p))


@pytest.mark.parametrize("backend", ALL_BACKENDS)
@pytest.mark.parametrize("bad, kind", [
    (Q.astype(complex), "complex"), (np.array([True, False]), "bool"), (None, "None"),
    (np.array([None, 1.0]), "object"), ([1.0, None], "object"), (np.array(["1", "2"]), "string"),
])
def test_complex_bool_object_none_and_strings_are_refused_naming_the_argument(backend, bad, kind):
    from vangogh_codegen import load_dynamics, quanser_parameters

    d = load_dynamics("centre_of_mass", backend)
    with pytest.raises(ValueError, match=rf"mass_matrix: argument q (is None|holds {kind} values)"):
        d.M(bad, quanser_parameters())
    with pytest.raises(ValueError, match=rf"gravity: argument p (is None|holds {kind} values)"):
        d.g(Q, bad)


def test_casadi_symbolic_arguments_still_compose_and_numeric_ones_beside_them_are_checked():
    ca = require("casadi")
    from vangogh_codegen import load_dynamics, quanser_parameters

    d = load_dynamics("centre_of_mass", "casadi")
    M = d.M(ca.MX.sym("q", 2), quanser_parameters().astype(">f8"))
    assert isinstance(M, ca.MX)
    f = ca.Function("f", [], [d.M(ca.DM(Q), quanser_parameters().astype(">f8"))])
    np.testing.assert_allclose(f()["o0"].full(), d.M(Q, quanser_parameters()), rtol=1e-14)
    with pytest.raises(ValueError, match="argument p holds complex values"):
        d.M(ca.MX.sym("q", 2), quanser_parameters().astype(complex))


@pytest.mark.parametrize("links, match", [
    (2.0, "not a float"), ("2", "not a str"), (True, "not a bool"), ([2], "not a list"), (4, "2 or 3 links"),
    (np.float64(2), "not a float"),
])
def test_links_is_checked(links, match):
    from vangogh_codegen import load_dynamics

    with pytest.raises(ValueError, match=rf"links = .*{match}"):
        load_dynamics("centre_of_mass", "sympy", links=links)


def test_links_as_numpy_integer_and_unhashable_model_names():
    from vangogh_codegen import load_dynamics

    assert load_dynamics("point_mass", "sympy", links=np.int64(3)).links == 3
    with pytest.raises(ValueError, match="model = \\['point_mass'\\] is not known"):
        load_dynamics(["point_mass"], "sympy")


# ----------------------------------------------------------------------------------------------
# Numbers the parser cannot hold; numbers as users write them
# ----------------------------------------------------------------------------------------------


def test_integers_beyond_a_float_are_a_named_scenario_error(tmp_path):
    from vangogh_codegen import Scenario
    from vangogh_codegen.scenario import ScenarioError

    base = Scenario.preset("s2")
    with pytest.raises(ScenarioError, match=r"^canvas.eta = 1000000000.*\(401 digits\).*too large"):
        base.with_overrides({"canvas.eta": 10**400})
    with pytest.raises(ScenarioError, match=r"^<string>: canvas.eta = 9999.*\(400 digits\).*too large"):
        Scenario.from_toml_text("[canvas]\neta = " + "9" * 400)
    path = tmp_path / "big.toml"
    path.write_text('extends = "s2"\n[canvas]\neta = ' + "9" * 400 + "\n")
    line = one_error_line(vangogh("simulate", str(path)), 2)
    assert str(path) in line and "canvas.eta" in line and len(line) < 400


def test_a_sweep_with_an_impossible_number_keeps_going():
    from vangogh_codegen import Scenario
    from vangogh_codegen.sweep import run_sweep

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run_sweep(Scenario.preset("s2"), [{"canvas.eta": 10**400}, {"canvas.eta": float("1e308") * 10}],
                        workers=1, progress=False)
    assert [row["status"] for row in res.rows] == ["invalid", "invalid"]
    assert all("canvas.eta" in row["message"] for row in res.rows)


@pytest.mark.parametrize("text, hint", [
    ("1_0", "without '_' separators (10)"), ("0,3", "decimal point, not a comma (0.3)"),
    ("1e999", "too large"), ("7" * 5000, "too large"), ("nan", "finite number"), ("-inf", "finite number"),
    ("0x10", "must be a number"), ("", "must be a number"),
])
def test_number_text_as_users_write_it(text, hint):
    from vangogh_codegen import Scenario
    from vangogh_codegen.scenario import ScenarioError

    with pytest.raises(ScenarioError, match=r"^canvas.eta = .*is not allowed") as info:
        Scenario.preset("s2").with_overrides({"canvas.eta": text})
    assert hint in str(info.value) and len(str(info.value)) < 400


def test_cli_refuses_digit_separators_and_decimal_commas():
    for value, hint in (("1_0", "'_'"), ("0,3", "decimal point")):
        line = one_error_line(vangogh("simulate", "--preset", "s2", "--set", f"canvas.eta={value}"), 2)
        assert "canvas.eta" in line and hint in line


def test_numpy_scalars_are_numbers():
    from vangogh_codegen import Scenario

    s = Scenario.preset("s2").with_overrides({"robot.tau1": np.int64(4), "robot.tau2": np.float32(1.5),
                                             "control.speed.enabled": np.bool_(True)})
    assert s.get("robot.tau1") == 4.0 and type(s.get("robot.tau1")) is float
    assert s.get("robot.tau2") == 1.5 and s.get("control.speed.enabled") is True
    from vangogh_codegen.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="robot.tau1 = .* is not allowed"):
        Scenario.preset("s2").with_overrides({"robot.tau1": np.complex128(1 + 2j)})
    with pytest.raises(ScenarioError, match="robot.tau1 = true is not allowed"):
        Scenario.preset("s2").with_overrides({"robot.tau1": np.bool_(True)})


# ----------------------------------------------------------------------------------------------
# Values the checks let through: tolerances, the arm against the canvas
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("setting, words", [
    ("sim.rtol=0.999", ["sim.rtol = 0.999", "[1e-13, 0.001]", "meaningful stroke"]),
    ("sim.rtol=1e-20", ["sim.rtol = 1e-20", "double-precision"]),
    ("sim.event_tol=1e3", ["sim.event_tol = 1000 s", "(0, 1e-06] s"]),
    ("sim.atol=1e-3", ["sim.atol = 0.001", "(0, 1e-08]", "paint volume"]),
    ("robot.q2=150", ["canvas.x = ", "robot.q1", "robot.q2", "off the canvas"]),
])
def test_cli_refuses_values_that_cannot_give_a_meaningful_stroke(setting, words):
    extra = ["--set", "robot.q1=0", "--set", "canvas.x=0.2"] if setting.startswith("robot") else []
    line = one_error_line(vangogh("simulate", "--preset", "s2", "--set", setting, *extra), 2)
    for w in words:
        assert w in line, line


def test_a_loose_rtol_warns():
    from vangogh_codegen import Scenario
    from vangogh_codegen.scenario import ScenarioWarning

    with pytest.warns(ScenarioWarning, match=r"sim.rtol = 0.0001 is above 1e-05: a loose tolerance"):
        Scenario.preset("s2").with_overrides({"sim.rtol": 1e-4})


@pytest.mark.parametrize("q1, q2, x_c, ok", [
    (0, 150, 0.2, False),    # link 1 through the canvas (the reproducer), the tip short of it
    (-40, 150, 0.3, True),   # every joint and the brush short of the canvas
    (-40, 150, 0.25, False),  # the elbow (0.263 m) beyond it
])
def test_the_whole_arm_starts_off_the_canvas(q1, q2, x_c, ok):
    from vangogh_codegen import Scenario
    from vangogh_codegen.scenario import ScenarioError

    over = {"robot.q1": q1, "robot.q2": q2, "canvas.x": x_c}
    if ok:
        Scenario.preset("s2").with_overrides(over)
    else:
        with pytest.raises(ScenarioError, match=r"canvas.x = .*largest x of the arm at \(robot.q1, robot.q2\)"):
            Scenario.preset("s2").with_overrides(over)


@needs_cc
def test_a_link_reaching_the_canvas_during_a_run_ends_it_as_a_collision():
    from vangogh_codegen import Scenario, SimulationError, simulate
    from vangogh_codegen.results import STATUSES

    assert "collision" in STATUSES
    s = Scenario.preset("s2").with_overrides({"robot.q1": -40, "robot.q2": 150, "canvas.x": 0.3})
    r = simulate(s, check=False)
    assert r.status == "collision" and "reached the canvas plane" in r.message
    assert r.events[-1].phase == "collision"
    p = s.hybrid_parameter_dict()
    q1_end = r.series["q1"][-1]
    assert p["L1"] * np.cos(q1_end) == pytest.approx(p["x_c"], abs=1e-6)  # located at the plane
    assert np.all(p["L1"] * np.cos(r.series["q1"]) <= p["x_c"] + 1e-9)  # never through it
    with pytest.raises(SimulationError, match="reached the canvas plane"):
        simulate(s)
    code, out, err = vangogh("simulate", "--preset", "s2", "--set", "robot.q1=-40", "--set", "robot.q2=150",
                             "--set", "canvas.x=0.3")
    line = one_error_line((code, out, err), 1)
    assert "reached the canvas plane" in line and "robot.q1" in line


# ----------------------------------------------------------------------------------------------
# Messages
# ----------------------------------------------------------------------------------------------


def test_a_100_kB_value_is_not_echoed_whole(tmp_path):
    big = "9" * 100_000
    line = one_error_line(vangogh("simulate", "--preset", "s2", "--set", f"canvas.eta=x{big}"), 2)
    assert len(line) < 400 and "100003 characters" in line
    line = one_error_line(vangogh("simulate", "--preset", "s2", "--set", f"canvas.{big}=1"), 2)
    assert len(line) < 400 and "unknown key" in line
    path = tmp_path / "long.toml"
    path.write_text(f'[canvas]\neta = "{big}"\n')
    line = one_error_line(vangogh("simulate", str(path)), 2)
    assert len(line) < 400 + len(str(path)) and str(path) in line


@pytest.mark.parametrize("content, words", [
    ('[canvas]\neta = "0.3"\n', ["canvas.eta", "not a string"]),
    ("[canvas]\neta = true\n", ["canvas.eta = true"]),
    ("[canvas]\neta = -1.0\n", ["canvas.eta = -1"]),
    ("[canvas]\neta = [1, 2]\n", ["canvas.eta"]),
    ("[canvas\n", ["malformed TOML"]),
    ("canvas = 3\n", ["[canvas] must be a table"]),
])
def test_toml_errors_name_the_file(tmp_path, content, words):
    path = tmp_path / "bad.toml"
    path.write_text(content)
    line = one_error_line(vangogh("simulate", str(path)), 2)
    assert str(path) in line
    for w in words:
        assert w in line, line


def test_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "missing.toml"
    assert str(missing) in one_error_line(vangogh("simulate", str(missing)), 2)
    assert str(tmp_path) in one_error_line(vangogh("simulate", str(tmp_path)), 2)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    assert str(binary) in one_error_line(vangogh("simulate", str(binary)), 2)


def test_a_duplicate_set_warns_that_the_last_one_wins():
    code, out, err = vangogh("simulate", "--preset", "s2", "--set", "canvas.eta=0.3", "--set", "canvas.eta=0.4",
                             "--set", "sim.t_max=nope")
    line = one_error_line((code, out, "\n".join(x for x in err.splitlines() if "warning" not in x)), 2)
    warns = [x for x in err.splitlines() if x.startswith("vangogh: warning: ")]
    assert warns == ["vangogh: warning: --set canvas.eta is given more than once: the last one wins "
                     "(0.4 replaces 0.3)"]
    assert "sim.t_max" in line
