"""``simulate(scenario)``: one brushstroke on the compiled painting automaton.

The whole run, every phase and every event, happens in one call into C (the generated kernels plus
the hybrid integrator of runtime/c/vg_hybrid.c); Python only prepares the parameter vector and
turns the sample buffers into a ``SimulationResult``. Nothing here imports SymPy.
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any

import numpy as np

from ..model.layout import PaintingLayout, painting_layout
from ..model.naming import DEFAULT_KIND
from ..results import Event, SimulationResult, series_fields, series_from_block
from ..results.outputs import QUALITY_BIN, StrokeEnds, outputs_with_notes, quality_cv_from_stroke
from ..units import from_si
from . import hybrid_ctypes as hc
from .errors import BuildError, SimulationError
from .index import painting_entry
from .library import c_library

#: mode switches one run may record (a run that chatters past it stops with a clear message)
CAP_EVENTS = 10000
#: samples of the sample buffer's first chunk (a typical stroke fits: s6 keeps 5,300); it doubles when full
FIRST_CHUNK = 16384
#: attempted steps one run may take
MAX_STEPS = 2_000_000
_MB = 2**20


@dataclass
class PaintingSystem:
    """A compiled painting automaton: its layout, its generated kernels (kernels.json) and its entry point."""

    layout: PaintingLayout
    kernels: dict[str, dict]
    run: Any  # the C entry point <system>_run
    parameter_names: tuple[str, ...] = ()  # the layout's (read by every result)
    mode_names: tuple[str, ...] = ()  # ... and its modes'
    terminal_names: dict[int, str] = field(default_factory=dict)  # ... and its terminals' (code -> name)


@cache
def painting_system(model: str, kind: str = DEFAULT_KIND) -> PaintingSystem:
    """The automaton of link model ``model`` on arm kind ``kind``, checked against its layout."""
    layout = painting_layout(model, kind)
    meta = painting_entry(model, kind)
    generated = tuple(n for n, _ in (*meta["state"], *meta["observables"], *meta["parameters"]))
    if meta["system"] != layout.system or generated != (
            *layout.state_names, *layout.observable_names, *layout.parameter_names):
        raise BuildError("generated/kernels.json disagrees with the painting layout (model/layout.py): "
                         "run `make generate`")
    if series_fields(kind) != ("t", "phase", *layout.state_names, *layout.observable_names):  # rows = the series
        raise BuildError("the series layout (results.SERIES_COLUMNS) is not the painting layout's")
    return PaintingSystem(layout, meta["kernels"], hc.bind(c_library(), f"{layout.system}_run"),
                          layout.parameter_names, layout.mode_names, {t.code: t.name for t in layout.terminals})


_strokes = threading.local()


def stroke_buffer(model: str, kind: str = DEFAULT_KIND) -> hc.StrokeBuffer:
    """This thread's stroke accumulator for ``model``'s runs (results/outputs.py's definitions: the
    painted length s_len, area, V, the contact modes, the hard mode, QUALITY_BIN)."""
    cache = _strokes.__dict__.setdefault("by_model", {})
    if (model, kind) not in cache:
        layout = painting_system(model, kind).layout
        cache[model, kind] = hc.StrokeBuffer(c_library(), layout.state("s_len"), layout.state("area"),
                                             layout.state("V"), layout.contact_modes, layout.mode_names.index("hard"),
                                             QUALITY_BIN)
    return cache[model, kind]


def max_samples(model: str, max_samples_mb: float, kind: str = DEFAULT_KIND) -> int:
    """How many samples (rows) of ``model``'s series fit in ``max_samples_mb`` MB (at least 16)."""
    layout = painting_system(model, kind).layout
    row = 8 * (2 + len(layout.states) + len(layout.observables))
    return int(min(max(max_samples_mb * _MB // row, 16), 2**31 - 1))


def run_raw(model: str, P: np.ndarray, y0: np.ndarray, *, t_max: float, rtol: float, atol: float,
            dt_out: float, h_max: float = 0.0, event_tol: float = 1e-12, mode0: int = 0,
            max_steps: int | None = None, cap_events: int = CAP_EVENTS, max_samples_mb: float = 256.0,
            on_sample_cap: str = "stop", outputs: bool = False, series: bool = True, kind: str = DEFAULT_KIND,
            inputs=None):
    """The compiled run, as the ctypes layer returns it (no result object). The sample buffer starts at
    what the run can need, at most ``FIRST_CHUNK`` samples, and doubles when full, up to
    ``max_samples_mb``; there the run stops (VG_ERR_SAMPLE_CAP) or decimates (``on_sample_cap``).
    ``outputs``: the stroke accumulator sees the samples (``raw.stroke``); ``series=False``: none is kept.
    ``kind``: the arm kind (``arm.kind``) of the painting model whose P and y0 these are.
    ``inputs``: sampled inputs (``runtime.inputs.InputTable`` or ``CHook``), writing into a copy of P."""
    sysm = painting_system(model, kind)
    cap_samples = min(int(math.ceil(t_max / dt_out)) + 2 * cap_events + 16, FIRST_CHUNK)
    options = vg_options(t_max=t_max, rtol=rtol, atol=atol, dt_out=dt_out, h_max=h_max, event_tol=event_tol,
                         max_steps=max_steps)
    layout = sysm.layout
    P = np.array(P, dtype=float) if inputs is not None else np.ascontiguousarray(P, dtype=float)
    hook = inputs.bind(layout, P) if inputs is not None else None  # (it writes into this copy of P)
    # a run that keeps no sample and calls no Python reuses this thread's buffers (the result copies its
    # events and end state out of them)
    reuse = _scratch_output(len(layout.states), len(layout.observables), cap_events) if not series and hook is None \
        else None
    return hc.run(sysm.run, 0.0, np.ascontiguousarray(y0, dtype=float), mode0,
                  P, options, len(layout.states),
                  len(layout.observables), cap_samples, cap_events, copy=False, rows=True,
                  max_samples=max_samples(model, max_samples_mb, kind), on_full=on_sample_cap,
                  stroke=stroke_buffer(model, kind) if outputs or not series else None, discard=not series,
                  hook=hook, buffers=reuse)


def _scratch_output(ny: int, n_obs: int, cap_events: int) -> hc.OutputBuffers:
    """This thread's output buffers for runs that keep no sample (one row of scratch space, the events)."""
    cache = _strokes.__dict__.setdefault("scratch", {})
    key = (ny, n_obs, cap_events)
    if key not in cache:
        cache[key] = hc.allocate_output(ny, n_obs, 1, cap_events, rows=True, discard=True)
    return cache[key]


def vg_options(*, t_max: float, rtol: float, atol: float, dt_out: float, h_max: float = 0.0,
               event_tol: float = 1e-12, max_steps: int | None = None, **_: Any) -> hc.VgOptions:
    """The integrator's options of a run (``run_raw``'s; the other keys of ``run_raw_options`` ignored):
    a new ``VgOptions`` (a caller may change it)."""
    # every vg_options field given (the rest from the ctypes layer's defaults), so no dict to validate
    return hc.VgOptions(**{**hc.DEFAULT_OPTIONS, "t_max": t_max, "rtol": rtol, "atol": atol, "h_max": h_max,
                           "dt_out": dt_out, "event_tol": event_tol,
                           "max_steps": int(MAX_STEPS if max_steps is None else max_steps)})


def simulate(scenario, *, check: bool = True, dt_out: float | None = None, series: bool = True,
             inputs=None) -> SimulationResult:
    """Simulate one stroke of ``scenario`` (a ``vangogh_codegen.Scenario``).

    A run that does not end with a dry brush (the brush never reaches the canvas before t_max, a
    singular configuration, a numerical failure) raises ``SimulationError`` whose ``result`` holds
    everything computed until then; with ``check=False`` that result is returned instead.

    The outputs are computed in C as the run goes (runtime/c/vg_stroke.c, the same numbers as
    results/outputs.py from the samples). ``series=False`` keeps no sample: the result's series is
    empty, its outputs, events, status and message are those of the full run.

    ``inputs`` drives the run with sampled inputs (``vangogh_codegen.runtime.inputs``: an ``InputTable``
    schedule of parameters such as the joint torques tau1/tau2, or a compiled ``CHook``), applied at t0 and
    every ``inputs.period`` s, held in between; the result's ``params`` are the scenario's (before them).
    """
    P, y0 = packed_vectors(scenario)
    return simulate_packed(scenario, P.copy(), y0.copy(), check=check, dt_out=dt_out, series=series,
                           inputs=inputs)


@lru_cache(maxsize=64)
def packed_vectors(scenario) -> tuple[np.ndarray, np.ndarray]:
    """``scenario``'s parameter vector and initial state, packed once per scenario (equal scenarios have
    equal settings, so equal vectors); read-only: a run gets copies (a run may write its P)."""
    P = np.asarray(scenario.hybrid_parameters(), dtype=float)
    y0 = np.asarray(scenario.initial_state(), dtype=float)
    P.flags.writeable = y0.flags.writeable = False
    return P, y0


def simulate_packed(scenario, P: np.ndarray, y0: np.ndarray, *, check: bool = True, dt_out: float | None = None,
                    series: bool = True, inputs=None) -> SimulationResult:
    """:func:`simulate` with the parameter vector and initial state already packed from ``scenario``."""
    options = run_raw_options(scenario, dt_out)
    t0 = time.perf_counter()
    raw = run_raw(scenario.model, P, y0, **options, outputs=True, series=series, inputs=inputs)
    wall = time.perf_counter() - t0
    st = raw.stroke
    if not series and (st.overflow or st.nonmonotonic):  # beyond the accumulator: the samples decide
        return simulate_packed(scenario, P, y0, check=check, dt_out=dt_out, series=True, inputs=inputs)
    result = result_from_run(scenario, P, raw, wall)
    if check and not result.ok:
        raise SimulationError(result.message, result)
    return result


def result_from_run(scenario, P: np.ndarray, raw, wall: float) -> SimulationResult:
    """The ``SimulationResult`` of a run of ``scenario`` with parameters ``P`` (``raw``: what ``run_raw``
    gives with its stroke accumulator, or a run of ``batch_run``), its outputs the accumulator's when it
    saw every sample (no decimation, no overflow, a monotonic painted length)."""
    result = _result(scenario, painting_system(scenario.model, scenario.kind), P, raw, wall)
    st = raw.stroke
    if not raw.n_decimations and not st.overflow and not st.nonmonotonic:
        ends = StrokeEnds(int(st.n), (st.t_first, st.t_last), (st.len_first, st.len_last),
                          (st.area_first, st.area_last), st.vol_last, bool(st.in_hard))
        result.set_outputs(StrokeOutputs(ends, st, result.events, result.V_max))
    return result


@dataclass
class StrokeOutputs:
    """A result's outputs from its run's stroke accumulator (``set_outputs``): picklable, and holding
    no reference to the result (no cycle)."""

    ends: StrokeEnds
    stroke: Any
    events: list
    V_max: float

    def __call__(self):
        return outputs_with_notes(self.ends, lambda: quality_cv_from_stroke(self.stroke), self.events, self.V_max)


def run_raw_options(scenario, dt_out: float | None = None) -> dict:
    """The integrator settings ``simulate`` passes to ``run_raw`` for ``scenario``."""
    sim = scenario.sim
    return dict(t_max=sim.t_max, rtol=sim.rtol, atol=sim.atol, dt_out=dt_out or sim.dt_out, h_max=sim.h_max,
                event_tol=sim.event_tol, max_samples_mb=sim.max_samples_mb, on_sample_cap=sim.on_sample_cap,
                kind=scenario.kind)


def _result(scenario, sysm: PaintingSystem, P: np.ndarray, raw, wall: float) -> SimulationResult:
    layout = sysm.layout
    modes, terminals = sysm.mode_names, sysm.terminal_names
    # the C run wrote its samples as rows in the series layout (checked in painting_system): view them,
    # no copy, no per-field work
    series = series_from_block(raw.rows, layout.kind)

    def name_of(m: int) -> str:
        return terminals.get(int(m), "?") if m < 0 else modes[int(m)]

    events = [Event.start(0.0, modes[0])]
    for t, a, b, g in zip(raw.ev_t.tolist(), raw.ev_from.tolist(), raw.ev_to.tolist(), raw.ev_guard.tolist()):
        events.append(Event(phase=name_of(b), t=t, from_phase=name_of(a), guard=g))
    status, message = _status(raw, events, scenario, layout)
    if raw.n_decimations:
        warnings.warn(f"the run's samples reached sim.max_samples_mb = {scenario.sim.max_samples_mb:g} MB: "
                      f"decimated {raw.n_decimations} time(s), samples every {raw.dt_out_end:g} s "
                      f"(sim.on_sample_cap = \"decimate\")", RuntimeWarning, stacklevel=3)
    params = dict(zip(sysm.parameter_names, P.tolist()))
    return SimulationResult(
        series=series, events=events, status=status, message=message,
        scenario_name=getattr(scenario, "name", ""), params=params,
        stats=dict(steps=int(raw.n_steps), rejected=int(raw.n_rejected), flow_evals=int(raw.n_flow_evals),
                   wall_time_s=wall, samples=int(raw.n_samples), run_status=raw.status_name,
                   **({"hook_calls": int(raw.n_hook_calls)} if raw.n_hook_calls else {}),
                   dt_out_end=float(raw.dt_out_end)),
    )


def _status(raw, events: list[Event], scenario, layout) -> tuple[str, str]:
    touched = any(e.phase == "spring" for e in events)
    t_end = float(raw.t_end)
    if raw.status == hc.OK_TERMINAL:
        if raw.final_mode == layout.terminal("dry").code:
            return "dry", ""
        if raw.final_mode == layout.terminal("singular").code:
            q2 = math.remainder(raw.y_end[layout.state("q2")], 2 * math.pi)
            return "singular", (
                f"the arm reached a singular configuration (q2 = {from_si(q2, 'deg'):.2f} deg, "
                f"|sin q2| < sim.sing_eps) at t = {t_end:.4f} s; the stroke is cut there"
            )
        if raw.final_mode == layout.terminal("collision").code:
            joints = layout.state_names[: layout.links]  # q1, q2 ... (the spatial arm's q0, q1, q2)
            q = ", ".join(f"{n} = {from_si(raw.y_end[layout.state(n)], 'deg'):.2f} deg" for n in joints)
            keys = ", ".join(f"robot.{n}" for n in joints)
            return "collision", (
                f"a joint of the arm reached the canvas plane (canvas.x) at t = {t_end:.4f} s "
                f"({q}): the arm would pass through the canvas; the "
                f"run is stopped there (start farther from it: {keys}, canvas.x, or lower the torques)"
            )
    if raw.status == hc.OK_TMAX:
        if not touched:
            return "t_max", (
                f"the brush never reached the canvas before sim.t_max = {scenario.sim.t_max:g} s "
                "(raise the torques robot.tau1/tau2, move canvas.x closer, or raise sim.t_max)"
            )
        return "t_max", (
            f"the brush was not dry at sim.t_max = {scenario.sim.t_max:g} s "
            f"({from_si(raw.y_end[layout.state('V')], 'mL'):.2f} mL of paint left); raise sim.t_max"
        )
    reason = RUN_FAILURES.get(raw.status)
    text = reason(raw, scenario) if reason else f"status {raw.status}"
    return "error", f"the run stopped at t = {t_end:.4f} s: {text}"


def _sample_cap(raw, scenario) -> str:
    if raw.grow_error:
        return f"a larger sample buffer could not be allocated ({raw.grow_error}); raise sim.dt_out"
    sim = scenario.sim
    return (f"its {raw.n_samples} samples reached sim.max_samples_mb = {sim.max_samples_mb:g} MB "
            "(raise it or sim.dt_out, or set sim.on_sample_cap = \"decimate\")")


#: THE run failures: the C status of a run that did not end (terminal or t_max) -> its message (after
#: "the run stopped at t = ... s: "); every one is the result status "error"
RUN_FAILURES = {
    hc.ERR_MAX_STEPS: lambda raw, sc: (
        f"it took the integrator's cap of {raw.n_steps + raw.n_rejected} steps ({raw.n_rejected} rejected; "
        f"sim.h_max = {sc.sim.h_max:g} s); raise sim.h_max (0 = unlimited) or lower sim.t_max"),
    hc.ERR_SAMPLE_CAP: _sample_cap,
    hc.ERR_STEP: lambda raw, sc: (
        f"the integrator's step size collapsed after {raw.n_rejected} rejected steps "
        "(stiff or discontinuous dynamics; try a tighter sim.rtol)"),
    hc.ERR_EVENT_CAP: lambda raw, sc: (
        f"{raw.n_events} mode switches: the contact chatters "
        "(grazing contact; try a stiffer brush, other torques or the controllers)"),
    hc.ERR_ZENO: lambda raw, sc: "too many mode switches without time advancing (chattering contact)",
    hc.ERR_NONFINITE: lambda raw, sc: "the state became non-finite (NaN/Inf)",
    hc.ERR_CAPACITY: lambda raw, sc: "the sample buffer is full (raise sim.dt_out)",
    hc.ERR_ARGS: lambda raw, sc: "invalid simulation settings",
    hc.ERR_HOOK: lambda raw, sc: (
        f"its sampled inputs stopped it after {raw.n_hook_calls} calls (an input came out non-finite, or "
        "the controller in the loop asked to stop)"),
}
