"""tools/mutants.py's in-memory judge: how it calls a test module's functions (mutmut itself is the
'mutants' extra, not needed here)."""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("mutants_tool", ROOT / "tools" / "mutants.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    try:
        spec.loader.exec_module(mod)
    finally:
        del sys.modules[spec.name]
    return mod


def test_call_tests_expands_parametrize_skips_slow_and_builds_fixtures():
    tool, calls, built = _tool(), [], []
    tm = types.ModuleType("fake_tests")

    @pytest.mark.parametrize("a", [1, 2])
    @pytest.mark.parametrize("b, c", [(3, 4), (5, 6)])
    def test_pairs(a, b, c, thing):
        calls.append((a, b, c, thing))

    @pytest.mark.slow
    def test_slow():
        raise AssertionError("a slow test is left out")

    def helper():
        raise AssertionError("not a test")

    for f in (test_pairs, test_slow, helper):
        f.__module__ = tm.__name__
        setattr(tm, f.__name__, f)
    tm.not_a_function_test_x = 1

    def make(module):
        built.append(module)
        return "T"

    assert tool._call_tests(tm, {"thing": make}) == 4
    assert sorted(calls) == sorted((a, b, c, "T") for a in (1, 2) for b, c in ((3, 4), (5, 6)))
    assert built == [tm]  # one fixture per mutant, shared by its tests

    def test_fails():
        raise ValueError("the mutant is seen")

    test_fails.__module__ = tm.__name__
    tm.test_fails = test_fails
    with pytest.raises(ValueError):
        tool._call_tests(tm, {"thing": make})


def test_ids_and_targets():
    tool = _tool()
    assert tool._ids("3, 7-9,12") == [3, 7, 8, 9, 12]
    assert set(tool.IN_PROCESS) <= set(tool.PY_TARGETS)
    for path, (tests, _) in tool.IN_PROCESS.items():
        assert (ROOT / path).is_file() and (ROOT / tests).is_file()
        assert tool.PY_TARGETS[path].tests[0] == tests  # the same judge through pytest


def test_every_curated_mutant_applies():
    """Each curated mutant's pattern is in its file exactly once (an edited file would otherwise leave
    the mutant 'NOT APPLIED' at the next `make mutants-c`), its replacement differs, its tests exist."""
    tool = _tool()
    assert len({m.name for m in tool.C_MUTANTS}) == len(tool.C_MUTANTS) == 14
    for m in tool.C_MUTANTS:
        assert (ROOT / m.file).read_text().count(m.old) == 1, m.name
        assert m.new != m.old and m.tests and all((ROOT / t).is_file() for t in m.tests), m.name
