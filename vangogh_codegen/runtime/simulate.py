"""``simulate(scenario)``: one brushstroke on the compiled painting automaton.

The whole run, every phase and every event, happens in one call into C (the generated kernels plus
the hybrid integrator of templates/c/vg_hybrid.c); Python only prepares the parameter vector and
turns the sample buffers into a ``SimulationResult``. Nothing here imports SymPy.
"""

from __future__ import annotations

import math
import time
from functools import cache

import numpy as np

from ..results import SERIES_FIELDS, TERMINAL_PHASES, Event, SimulationResult, series_from_block
from . import hybrid_ctypes as hc
from .errors import SimulationError
from .library import c_library, kernel_index

MODEL_PREFIX = {"point_mass": "pm", "centre_of_mass": "com"}
#: mode switches one run may record (a run that chatters past it stops with a clear message)
CAP_EVENTS = 10000


@cache
def painting_system(model: str) -> dict:
    """The automaton's metadata (modes, state, parameters, observables) and its C entry point."""
    unit = f"vangogh_{MODEL_PREFIX[model]}2_painting"
    meta = dict(kernel_index()["painting"][unit])
    if SERIES_FIELDS != ("t", "phase", *meta["state"], *meta["observables"]):  # rows = the series layout
        raise RuntimeError("generated/kernels.json and results.SERIES_COLUMNS disagree: run `make generate`")
    meta["run"] = hc.bind(c_library(), f"{meta['system']}_run")
    return meta


def run_raw(model: str, P: np.ndarray, y0: np.ndarray, *, t_max: float, rtol: float, atol: float,
            dt_out: float, h_max: float = 0.0, event_tol: float = 1e-12, mode0: int = 0,
            max_steps: int = 2_000_000, cap_events: int = CAP_EVENTS):
    """The compiled run, as the ctypes layer returns it (no result object)."""
    sysm = painting_system(model)
    cap_samples = int(math.ceil(t_max / dt_out)) + 2 * cap_events + 16
    # every vg_options field given (the rest from the ctypes layer's defaults), so no dict to validate
    options = hc.VgOptions(**{**hc.DEFAULT_OPTIONS, "t_max": t_max, "rtol": rtol, "atol": atol, "h_max": h_max,
                              "dt_out": dt_out, "event_tol": event_tol, "max_steps": int(max_steps)})
    return hc.run(sysm["run"], 0.0, np.ascontiguousarray(y0, dtype=float), mode0,
                  np.ascontiguousarray(P, dtype=float), options, len(sysm["state"]),
                  len(sysm["observables"]), cap_samples, cap_events, copy=False, rows=True)


def simulate(scenario, *, check: bool = True, dt_out: float | None = None) -> SimulationResult:
    """Simulate one stroke of ``scenario`` (a ``vangogh_codegen.Scenario``).

    A run that does not end with a dry brush (the brush never reaches the canvas before t_max, a
    singular configuration, a numerical failure) raises ``SimulationError`` whose ``result`` holds
    everything computed until then; with ``check=False`` that result is returned instead.
    """
    P = np.asarray(scenario.hybrid_parameters(), dtype=float)
    y0 = np.asarray(scenario.initial_state(), dtype=float)
    sysm = painting_system(scenario.model)
    t0 = time.perf_counter()
    raw = run_raw(scenario.model, P, y0, **run_raw_options(scenario, dt_out))
    wall = time.perf_counter() - t0
    result = _result(scenario, sysm, P, raw, wall)
    if check and not result.ok:
        raise SimulationError(result.message, result)
    return result


def run_raw_options(scenario, dt_out: float | None = None) -> dict:
    """The integrator settings ``simulate`` passes to ``run_raw`` for ``scenario``."""
    sim = scenario.sim
    return dict(t_max=sim.t_max, rtol=sim.rtol, atol=sim.atol, dt_out=dt_out or sim.dt_out, h_max=sim.h_max,
                event_tol=sim.event_tol)


def _result(scenario, sysm: dict, P: np.ndarray, raw, wall: float) -> SimulationResult:
    modes = sysm["modes"]
    # the C run wrote its samples as rows in the series layout (checked in painting_system): view them,
    # no copy, no per-field work
    series = series_from_block(raw.rows)

    def name_of(m: int) -> str:
        return TERMINAL_PHASES.get(int(m), "?") if m < 0 else modes[int(m)]

    events = [Event.start(0.0, modes[0])]
    for t, a, b, g in zip(raw.ev_t.tolist(), raw.ev_from.tolist(), raw.ev_to.tolist(), raw.ev_guard.tolist()):
        events.append(Event(phase=name_of(b), t=t, from_phase=name_of(a), guard=g))
    status, message = _status(raw, events, scenario)
    params = dict(zip(sysm["parameters"], P.tolist()))
    return SimulationResult(
        series=series, events=events, status=status, message=message, V_max=float(P[9]),
        scenario_name=getattr(scenario, "name", ""), params=params,
        stats=dict(steps=int(raw.n_steps), rejected=int(raw.n_rejected), flow_evals=int(raw.n_flow_evals),
                   wall_time_s=wall, samples=int(len(raw.t))),
        x_canvas=float(P[15]), brush_length=float(P[7]),
    )


def _status(raw, events: list[Event], scenario) -> tuple[str, str]:
    touched = any(e.phase == "spring" for e in events)
    t_end = float(raw.t_end)
    if raw.status == hc.OK_TERMINAL:
        if raw.final_mode == hc.TERMINAL_DRY:
            return "dry", ""
        if raw.final_mode == hc.TERMINAL_SINGULAR:
            return "singular", (
                f"the arm reached a singular configuration (q2 = {math.degrees(math.remainder(raw.y_end[1], 2 * math.pi)):.2f} deg, "
                f"|sin q2| < sim.sing_eps) at t = {t_end:.4f} s; the stroke is cut there"
            )
    if raw.status == hc.OK_TMAX:
        if not touched:
            return "t_max", (
                f"the brush never reached the canvas before sim.t_max = {scenario.sim.t_max:g} s "
                "(raise the torques robot.tau1/tau2, move canvas.x closer, or raise sim.t_max)"
            )
        return "t_max", (
            f"the brush was not dry at sim.t_max = {scenario.sim.t_max:g} s "
            f"({1e6 * raw.y_end[4]:.2f} mL of paint left); raise sim.t_max"
        )
    if raw.status == hc.ERR_CAPACITY and raw.n_events >= CAP_EVENTS:
        return "error", (
            f"the run stopped at t = {t_end:.4f} s after {raw.n_events} mode switches: the contact chatters "
            "(grazing contact; try a stiffer brush, other torques or the controllers)"
        )
    reasons = {
        hc.ERR_CAPACITY: "the sample buffer is full (raise sim.dt_out)",
        hc.ERR_STEP: "the integrator's step size collapsed (stiff or discontinuous dynamics)",
        hc.ERR_NONFINITE: "the state became non-finite (NaN/Inf)",
        hc.ERR_ZENO: "too many mode switches without time advancing (chattering contact)",
        hc.ERR_ARGS: "invalid simulation settings",
    }
    return "error", f"the run stopped at t = {t_end:.4f} s: {reasons.get(raw.status, f'status {raw.status}')}"
