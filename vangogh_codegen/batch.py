"""Outputs-only runs of many overrides of one base scenario: the sweep's fast path (issue 17).

``run_outputs(base, overrides)`` is ``runs.run_one(base, overrides, keep_result=False)`` (the same
``RunOutcome``: status, message, outputs, warnings) at a fraction of its Python cost: instead of a new
``Scenario`` per run, the base scenario's SI values and packed P and y0 are reused and only the
overridden keys' entries replaced, after the same checks ``Scenario`` makes of them (their type, their
ranges, every other key's range that reads them, the same warnings); the run keeps no sample
(``simulate(..., series=False)``: the outputs are computed in C). ``run_outputs_many(base, overrides)``
does the same for many overrides, the fast runs in one call into C (``runtime/c/vg_batch.c``): a
sweep's chunk.

Only overrides whose keys are model-parameter keys (they fill entries of P or y0 and nothing else)
take this path: a key that a default of another key reads (``brush.length`` fills ``brush.h``), a
selector, a flag, a ``sim`` key, ... goes through ``run_one``. Which keys read which is recorded, not
declared: every default and range check of the base scenario is evaluated once on a mapping that
notes what it reads.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Mapping, Sequence

import numpy as np

from .runtime.errors import BuildError
from .runs import ERROR, INVALID, RunOutcome, apply_policy, one_line, run_one
from .scenario import Scenario, ScenarioError
from .scenario.keys import KEY_INDEX, KEYS, key
from .scenario.scenario import flatten_overrides


class _Reads(dict):
    """A dict that notes the keys read from it."""

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self.read: set[str] = set()

    def __getitem__(self, k: str) -> Any:
        self.read.add(k)
        return super().__getitem__(k)

    def get(self, k: str, default: Any = None) -> Any:
        self.read.add(k)
        return super().get(k, default)


@dataclass(frozen=True)
class _Base:
    scenario: Scenario
    values: dict[str, Any]  # thesis units
    si: dict[str, Any]
    P: np.ndarray
    y0: np.ndarray
    p_index: dict[str, tuple[int, ...]]  # key -> the P entries it fills
    y_index: dict[str, tuple[int, ...]]  # key -> the y0 entries it fills
    checkers: dict[str, tuple[str, ...]]  # key -> the keys whose range checks read it (itself first)
    fast: frozenset[str]  # the keys that may take the fast path


def _base(scenario: Scenario) -> _Base:
    values = scenario.values()
    si = dict(scenario.values_si())
    layout = scenario.layout
    p_index: dict[str, list[int]] = {}
    for i, p in enumerate(layout.parameters):
        if p.key:
            p_index.setdefault(p.key, []).append(i)
    y_index: dict[str, list[int]] = {}
    for i, q in enumerate(layout.states):
        if q.initial:
            y_index.setdefault(q.initial, []).append(i)
    explicit = set(scenario.spec)
    read_by_defaults: set[str] = set()
    checkers: dict[str, list[str]] = {k.name: [k.name] for k in KEYS}
    for k in KEYS:
        probe = _Reads(values)
        if k.name not in explicit:
            k.default_value(probe)
            read_by_defaults |= probe.read
        probe = _Reads(values)
        for constant in (True, False):
            k.check(values[k.name], probe, constant=constant)
        for r in probe.read - {k.name}:
            checkers.setdefault(r, [r]).append(k.name)
    used = set(p_index) | set(y_index)
    fast = frozenset(k.name for k in KEYS if k.kind == "float" and k.name in used
                     and k.name not in read_by_defaults and not k.name.startswith("sim."))
    return _Base(scenario, values, si, np.asarray(scenario.hybrid_parameters(), dtype=float),
                 np.asarray(scenario.initial_state(), dtype=float),
                 {k: tuple(v) for k, v in p_index.items()}, {k: tuple(v) for k, v in y_index.items()},
                 {k: tuple(v) for k, v in checkers.items()}, fast)


#: key name -> its place in KEYS (the order of Scenario's checks)
_KEY_ORDER = {k.name: i for i, k in enumerate(KEYS)}


@lru_cache(maxsize=8)
def _cached_base(scenario: Scenario) -> _Base:
    return _base(scenario)


def _packed(b: _Base, flat: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """P and y0 of the base with ``flat`` (canonical keys -> user values) applied, checked as
    ``Scenario`` checks them (ScenarioError with its message); warnings as ``Scenario`` gives them."""
    values = dict(b.values)
    for name, value in flat.items():
        values[name] = KEY_INDEX[name].coerce(value, from_text=isinstance(value, str))
    names = {c for name in flat for c in b.checkers[name]}
    to_check = [KEY_INDEX[n] for n in sorted(names, key=_KEY_ORDER.__getitem__)]
    for constant in (True, False):  # Scenario's order: every constant range, then the relative ones
        for k in to_check:  # (in KEYS order)
            k.check(values[k.name], values, constant=constant)
    Scenario._warn(values, b.values, flat)
    P, y0 = b.P.copy(), b.y0.copy()
    for name in flat:
        v = float(KEY_INDEX[name].to_si(values[name]))
        for i in b.p_index.get(name, ()):
            P[i] = v
        for i in b.y_index.get(name, ()):
            y0[i] = v
    return P, y0


def _fast(base: Scenario, overrides: Mapping[str, Any] | None):
    """(``base``'s cached fast path, the overrides by key name) when every override is one the fast path
    packs, else None (the run goes through ``run_one``)."""
    try:
        flat = {key(k).name: v for k, v in flatten_overrides(overrides or {}).items()}
        b = _cached_base(base)
    except ScenarioError:
        return None
    if b is None or any(v is None or name not in b.fast for name, v in flat.items()):
        return None
    return b, flat


def run_outputs(base: Scenario, overrides: Mapping[str, Any] | None = None) -> RunOutcome:
    """One outputs-only run of ``base`` with ``overrides``: what ``run_one(base, overrides,
    keep_result=False)`` gives (see the module docstring for when it is that call)."""
    fast = _fast(base, overrides)
    if fast is None:
        return run_one(base, overrides, keep_result=False)
    with warnings.catch_warnings(record=True) as caught:  # as run_one collects them
        warnings.simplefilter("always")
        outcome = _run_fast(*fast)
    if caught:
        outcome.warnings = _texts(caught)
    return outcome


def run_outputs_many(base: Scenario, many: Sequence[Mapping[str, Any] | None]) -> list[RunOutcome]:
    """``[run_outputs(base, o) for o in many]`` (the same outcomes, warnings included), the runs that
    take the fast path in one call into C (``runtime.batch_run.simulate_batch``)."""
    outcomes: list[RunOutcome | None] = [None] * len(many)
    packed: list[tuple[int, np.ndarray, np.ndarray, list]] = []
    for i, overrides in enumerate(many):
        fast = _fast(base, overrides)
        if fast is None:
            outcomes[i] = run_one(base, overrides, keep_result=False)
            continue
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                P, y0 = _packed(*fast)
            except ScenarioError as exc:
                outcomes[i] = RunOutcome(INVALID, one_line(exc))
        if outcomes[i] is None:
            packed.append((i, P, y0, caught))
        elif caught:
            outcomes[i].warnings = _texts(caught)
    if packed:
        _run_packed(base, packed, outcomes)
    return outcomes  # type: ignore[return-value]


def _texts(caught: list) -> list[tuple[str, str]]:
    return list(dict.fromkeys((w.category.__name__, one_line(w.message)) for w in caught))


def _run_packed(base: Scenario, packed: list, outcomes: list) -> None:
    """The packed runs in one batch, each outcome under runs' one error policy."""
    from .runtime.batch_run import simulate_batch

    scenario = _cached_base(base).scenario
    try:
        results: list = simulate_batch(scenario, np.array([p for _, p, _, _ in packed]),
                                       np.array([y for _, _, y, _ in packed]))
    except BuildError:
        raise
    except Exception as exc:  # what each run's apply_policy would make of it
        results = [exc] * len(packed)

    def give(result: Any) -> Any:
        if isinstance(result, Exception):
            raise result
        return result

    for (i, _, _, caught), result in zip(packed, results):
        with warnings.catch_warnings(record=True) as more:
            warnings.simplefilter("always")
            outcome = apply_policy(RunOutcome(ERROR), lambda: give(result), False)
        if caught or more:
            outcome.warnings = _texts([*caught, *more])
        outcomes[i] = outcome


def _run_fast(b: _Base, flat: Mapping[str, Any]) -> RunOutcome:
    """The packed run under runs' one error policy."""
    from .runtime.simulate import simulate_packed

    try:
        P, y0 = _packed(b, flat)
    except ScenarioError as exc:
        return RunOutcome(INVALID, one_line(exc))
    return apply_policy(RunOutcome(ERROR), lambda: simulate_packed(b.scenario, P, y0, check=False, series=False),
                        False)
