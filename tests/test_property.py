"""Property-based tests (Hypothesis) of the scenario layer and the CLI's parsing: random TOML documents,
``--set`` strings and API overrides either give a Scenario or one ScenarioError line that names the key
or the file; never another exception, never a traceback, never an "internal error". No simulation runs
in-process; a handful of CLI subprocess runs check the command end to end.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import hypothesis  # a test dependency (the test extra)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vangogh_codegen.model.layout import kind_keys  # noqa: E402
from vangogh_codegen.scenario import KEYS, SECTIONS, Scenario, ScenarioError  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
FAST = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
KEY_NAMES = [k.name for k in KEYS]
SOURCE = "<prop.toml>"


@pytest.fixture(scope="module")
def base() -> Scenario:
    return Scenario.preset("s2")


def _quiet(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kw)


# -- strategies -----------------------------------------------------------------------------------

#: text a TOML file can hold (no lone surrogates: those are malformed TOML, tested on their own below)
chars = st.characters(codec="utf-8")
names = st.one_of(st.sampled_from([k.leaf for k in KEYS]), st.text(chars, min_size=1, max_size=12))
section_names = st.one_of(st.sampled_from(SECTIONS), st.text(chars, min_size=1, max_size=10))
scalars = st.one_of(
    st.integers(), st.integers(min_value=10**300, max_value=10**420), st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(), st.text(chars, max_size=30), st.sampled_from(["0.3", "1_0", "0,3", "1e999", "true", "quanser", ""]),
)
toml_values = st.one_of(scalars, st.lists(scalars, max_size=3))


def toml_scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, list):
        return "[" + ", ".join(toml_scalar(x) for x in v) + "]"
    return toml_string(v)


def toml_string(text: str) -> str:
    """A TOML basic string: quotes and backslashes escaped, control characters as \\uXXXX."""
    def esc(c: str) -> str:
        if c in '"\\':
            return "\\" + c
        return f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else c

    return '"' + "".join(map(esc, text)) + '"'


def toml_key(k: str) -> str:
    return toml_string(k)  # quoted: any text is a key


@st.composite
def toml_documents(draw) -> str:
    lines = []
    if draw(st.booleans()):
        lines.append(f"extends = {json.dumps(draw(st.sampled_from(['s2', 's5-speed-control', 'nope', 's9'])))}")
    for section in draw(st.lists(section_names, max_size=3, unique=True)):
        lines.append("[" + ".".join(toml_key(part) for part in section.split(".")) + "]")
        for name in draw(st.lists(names, max_size=4, unique=True)):
            lines.append(f"{toml_key(name)} = {toml_scalar(draw(toml_values))}")
    return "\n".join(lines) + "\n"


@st.composite
def plausible_documents(draw) -> str:
    """Known keys under their sections, with numbers near and far from their ranges (range checks,
    cross-key ranges, selectors) and now and then a wrong type."""
    chosen = draw(st.lists(st.sampled_from(KEYS), max_size=6, unique_by=lambda k: k.name))
    by_section: dict[str, list[str]] = {}
    for k in chosen:
        value = draw(st.one_of(
            st.floats(-1e3, 1e3), st.floats(0, 1), st.sampled_from([0.0, -1.0, 1e-20, 1e300, 10**400]),
            st.sampled_from(k.choices) if k.choices else st.booleans(), scalars))
        by_section.setdefault(k.section, []).append(f"{toml_key(k.leaf)} = {toml_scalar(value)}")
    lines = ['extends = "s2"'] if draw(st.booleans()) else []
    for section, entries in by_section.items():
        lines += [f"[{section}]", *entries]
    return "\n".join(lines) + "\n"


set_values = st.one_of(
    st.text(max_size=20),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10**500, max_value=10**500).map(str),
    st.from_regex(r"[+-]?[0-9_]{1,6}([.,][0-9_]{0,4})?(e[+-]?[0-9]{1,4})?", fullmatch=True),
)
set_keys = st.one_of(st.sampled_from(KEY_NAMES), st.text(max_size=25))
api_values = st.one_of(
    scalars, st.none(), st.complex_numbers(), st.binary(max_size=4), st.lists(st.integers(), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=1),
    st.integers(-(2**62), 2**62).map(np.int64), st.floats(width=32).map(np.float32), st.booleans().map(np.bool_),
)


# -- properties -----------------------------------------------------------------------------------


def _names_its_cause(message: str, *, key: str | None = None, source: str | None = None) -> None:
    assert "\n" not in message and "Traceback" not in message and "internal error" not in message
    assert len(message) < 1500, message[:200]
    if source is not None:
        assert message.startswith(f"{source}: ") or "preset" in message, message
    if key is not None:
        related = {key}
        assert any(name in message for name in related) or "unknown key" in message or \
            _names_a_related_key(message), message


def _names_a_related_key(message: str) -> bool:
    """A cross-key range error (canvas.x after robot.q1, sim.dt_out after sim.t_max) names both keys."""
    return any(f"{name} = " in message for name in KEY_NAMES)


@FAST
@given(toml_documents())
def test_random_toml_documents_give_a_scenario_or_an_error_naming_the_file(text):
    try:
        _quiet(Scenario.from_toml_text, text, source=SOURCE)
    except ScenarioError as exc:
        _names_its_cause(str(exc), source=SOURCE)


@FAST
@given(plausible_documents())
def test_plausible_toml_documents_give_a_scenario_or_an_error_naming_the_file_and_key(text):
    try:
        _quiet(Scenario.from_toml_text, text, source=SOURCE)
    except ScenarioError as exc:
        _names_its_cause(str(exc), source=SOURCE)
        assert _names_a_related_key(str(exc)) or "unknown" in str(exc), str(exc)


@FAST
@given(st.text(max_size=200))
def test_random_text_as_toml_never_escapes_as_another_exception(text):
    try:
        _quiet(Scenario.from_toml_text, text, source=SOURCE)
    except ScenarioError as exc:
        _names_its_cause(str(exc), source=SOURCE)


@FAST
@given(set_keys, set_values)
def test_set_strings_give_a_scenario_or_an_error_naming_the_key(base, key, value):
    try:
        s = _quiet(base.with_overrides, {key: value})
    except ScenarioError as exc:
        _names_its_cause(str(exc), key=key if len(key) <= 40 else None)
    else:
        assert key.strip() in KEY_NAMES or "." in key  # only a known key (or a nested path) is accepted
        v = s.get(key)
        assert not isinstance(v, float) or math.isfinite(v)


@FAST
@given(st.sampled_from(KEY_NAMES), api_values)
def test_api_overrides_give_a_scenario_or_an_error_naming_the_key(base, key, value):
    try:
        s = _quiet(base.with_overrides, {key: value})
    except ScenarioError as exc:
        _names_its_cause(str(exc), key=key)
    else:
        v = s.get(key)
        assert not isinstance(v, float) or math.isfinite(v)
        # unset: only a joint the scenario's arm kind does not have (arm.L3 on the thesis's arm)
        assert type(v) in (float, bool, str) or (v is None and key not in kind_keys()[s.kind])


@FAST
@given(st.lists(st.tuples(set_keys, set_values), min_size=1, max_size=4))
def test_cli_set_parsing_gives_a_scenario_or_a_named_error(items):
    from vangogh_codegen import cli

    argv = ["simulate", "--preset", "s2", *(a for k, v in items for a in ("--set", f"{k}={v}"))]
    try:
        args = cli.build_parser().parse_args(argv)
        _quiet(cli.scenario_from_args, args)
    except (ScenarioError, cli.UsageError) as exc:
        _names_its_cause(str(exc))
        assert "--set" in str(exc) or any(k in str(exc) for k, _ in items if len(k) <= 40) or \
            "unknown key" in str(exc) or _names_a_related_key(str(exc)), str(exc)


CLI_SAMPLE = settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@CLI_SAMPLE
@given(st.sampled_from(KEY_NAMES), st.one_of(
    st.sampled_from(["1_0", "0,3", "1e999", "-1", "nan", "x" * 5000, "9" * 400, "true", ""]), set_values))
def test_the_cli_answers_in_one_line(key, value):
    """`vangogh simulate --set key=value` (a failing value is refused before any run): exit 0, 1 or 2;
    a failure is one error line on stderr, never a traceback or an internal error."""
    proc = subprocess.run([sys.executable, "-m", "vangogh_codegen.cli", "simulate", "--preset", "s2", "--set",
                           f"{key}={value}", "--set", "sim.t_max=0.5"],
                          capture_output=True, text=True, cwd=REPO, env=dict(os.environ), timeout=120)
    assert proc.returncode in (0, 1, 2), proc.stderr
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("vangogh: error: ")]
    others = [line for line in proc.stderr.splitlines() if not line.startswith(("vangogh: error: ",
                                                                                 "vangogh: warning: "))]
    assert others == [], proc.stderr
    assert len(errors) == (0 if proc.returncode == 0 else 1), proc.stderr
    if proc.returncode == 2:
        assert key in errors[0] or _names_a_related_key(errors[0]), errors[0]
