"""Many outputs-only runs in one call into C (``runtime/c/vg_batch.c``): a sweep's chunk.

``simulate_batch(scenario, Ps, Y0s)`` is ``[simulate_packed(scenario, P, y0, check=False, series=False)
for P, y0 in zip(Ps, Y0s)]`` (the same ``SimulationResult`` objects: status, message, events, outputs)
with one crossing from Python into C for all of them: ``vg_batch_run`` runs each stroke through the
system's run wrapper keeping no sample, its stroke accumulator (``vg_stroke``) fed exactly as a single
run's, and leaves per run its status, final mode and state, counters, events and stretch edges in
buffers that are allocated once per thread and model and reused by every later batch. A run that the
accumulator cannot describe alone (more stretch edges than it holds, a non-monotonic painted length)
is run again on its own with its samples, as ``simulate_packed`` does.
"""

from __future__ import annotations

import ctypes
import threading
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import hybrid_ctypes as hc
from .library import c_library
from .simulate import (CAP_EVENTS, painting_system, result_from_run, run_raw_options, simulate_packed,
                       stroke_buffer, vg_options)

#: events each run of a batch reserves beyond its own (a run starts when CAP_EVENTS are left)
EVENTS_PER_RUN = 16
#: stretch edges likewise (a run starts when a whole accumulator's capacity is left)
EDGES_PER_RUN = 256


class VgBatchResult(ctypes.Structure):
    """``vg_batch_result`` (runtime/c/vg_batch.h)."""

    _c_name_ = "vg_batch_result"
    _fields_ = [
        *((name, ctypes.c_int) for name in ("status", "final_mode", "n_events", "ev_offset", "n_samples",
                                            "n_decimations")),
        *((name, ctypes.c_long) for name in ("n_steps", "n_rejected", "n_flow_evals")),
        ("t_end", ctypes.c_double),
        ("dt_out_end", ctypes.c_double),
    ]


_dp = ctypes.POINTER(ctypes.c_double)
_ip = ctypes.POINTER(ctypes.c_int)
_RUN_FN = ctypes.CFUNCTYPE(ctypes.c_int, *hc.RUN_ARGTYPES)
_ARGTYPES = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_double, _dp, ctypes.c_int, _dp,
             ctypes.POINTER(hc.VgOptions), _dp, ctypes.c_void_p, ctypes.c_void_p, _dp, ctypes.c_void_p, ctypes.c_int,
             ctypes.c_int, _dp, _ip, _ip, _ip, ctypes.c_int, ctypes.c_int, _dp]


def batch_entry(lib: ctypes.CDLL):
    """``vg_batch_run`` of ``lib``, its ABI (``vg_batch_abi``) checked against ``VgBatchResult``."""
    hc.check_abi(lib)
    hc.check_structures(hc.library_abi(lib, "vg_batch_abi"), (VgBatchResult,))
    fn = lib.vg_batch_run
    fn.argtypes, fn.restype = _ARGTYPES, ctypes.c_int
    return fn


@dataclass
class _Run:
    """One run of a batch, with what ``simulate.result_from_run`` reads of a ``hybrid_ctypes.HybridRun``."""

    status: int
    rows: np.ndarray
    ev_t: np.ndarray
    ev_from: np.ndarray
    ev_to: np.ndarray
    ev_guard: np.ndarray
    final_mode: int
    t_end: float
    y_end: np.ndarray
    n_steps: int
    n_rejected: int
    n_flow_evals: int
    n_samples: int
    n_events: int
    dt_out_end: float
    n_decimations: int
    stroke: object
    grow_error: str = ""
    n_hook_calls: int = 0  # (a batch's runs have no sampled inputs)

    @property
    def status_name(self) -> str:
        return hc.STATUS_NAMES.get(self.status, f"unknown({self.status})")


class BatchBuffers:
    """The buffers of batches of up to ``n`` runs of one system (reused by every batch of this thread)."""

    def __init__(self, model: str, kind: str, n: int):
        lib = c_library()
        self.fn = batch_entry(lib)
        sysm = painting_system(model, kind)
        layout = sysm.layout
        self.run_ptr = ctypes.cast(sysm.run, ctypes.c_void_p)
        self.ny, self.n_p, self.n = len(layout.states), len(layout.parameters), n
        self.width = 2 + self.ny + len(layout.observables)
        self.template = stroke_buffer(model, kind)
        self.cap_edges = int(self.template.struct.cap_edges)
        self.scratch = np.empty(self.width)
        self.strokes = (hc.VgStroke * n)()
        self.res = (VgBatchResult * n)()
        self.y_end = np.empty((n, self.ny))
        self.cap_ev = CAP_EVENTS + EVENTS_PER_RUN * n
        self.ev_t = np.empty(self.cap_ev)
        self.ev_from, self.ev_to, self.ev_guard = (np.empty(self.cap_ev, dtype=np.intc) for _ in range(3))
        self.cap_edge_total = self.cap_edges + EDGES_PER_RUN * n
        self.edge_vol = np.empty(self.cap_edge_total)
        self.no_rows = np.empty((0, self.width))
        self._edge_addr = self.edge_vol.__array_interface__["data"][0]

    def run(self, P: np.ndarray, Y0: np.ndarray, opt: hc.VgOptions) -> list[_Run]:
        """Runs of the rows of ``P`` and ``Y0`` (C-contiguous float64, at most ``n`` rows)."""
        n, done, runs = len(P), 0, []
        ptr = hc._ptr
        while done < n:
            got = self.fn(self.run_ptr, n - done, self.ny, self.n_p, 0.0, ptr(Y0[done:], _dp), 0, ptr(P[done:], _dp),
                          ctypes.byref(opt), ptr(self.scratch, _dp), ctypes.addressof(self.template.struct),
                          ctypes.addressof(self.strokes), ptr(self.y_end, _dp), ctypes.addressof(self.res),
                          CAP_EVENTS, self.cap_ev, ptr(self.ev_t, _dp), ptr(self.ev_from, _ip), ptr(self.ev_to, _ip),
                          ptr(self.ev_guard, _ip), self.cap_edges, self.cap_edge_total, ptr(self.edge_vol, _dp))
            if got <= 0:
                raise RuntimeError(f"vg_batch_run refused its arguments (returned {got})")
            runs.extend(self._collect(got))
            done += got
        return runs

    def _collect(self, got: int) -> list[_Run]:
        runs = []
        names = hc.StrokeBuffer._RESULTS
        for i in range(got):
            r, st = self.res[i], self.strokes[i]
            a, b = r.ev_offset, r.ev_offset + r.n_events
            stroke = hc._StrokeResults(**{name: getattr(st, name) for name in names})
            first = (ctypes.cast(st.edge_vol, ctypes.c_void_p).value - self._edge_addr) // 8
            stroke.edge_vol = self.edge_vol[first: first + st.n_edges].copy()
            runs.append(_Run(r.status, self.no_rows, self.ev_t[a:b].copy(), self.ev_from[a:b].astype(int),
                             self.ev_to[a:b].astype(int), self.ev_guard[a:b].astype(int), r.final_mode, r.t_end,
                             self.y_end[i].copy(), r.n_steps, r.n_rejected, r.n_flow_evals, r.n_samples,
                             r.n_events, r.dt_out_end, r.n_decimations, stroke))
        return runs


_local = threading.local()


def batch_buffers(model: str, kind: str, n: int) -> BatchBuffers:
    """This thread's buffers for batches of painting model ``model`` on arm kind ``kind`` holding at least
    ``n`` runs."""
    cache = _local.__dict__.setdefault("by_model", {})
    buf = cache.get((model, kind))
    if buf is None or buf.n < n:
        buf = cache[model, kind] = BatchBuffers(model, kind, max(n, 16))
    return buf


@lru_cache(maxsize=32)
def _options(items: tuple) -> hc.VgOptions:
    """The integrator's options of ``run_raw_options`` (as items), made once (the C run reads them only)."""
    return vg_options(**dict(items))


def simulate_batch(scenario, Ps, Y0s) -> list:
    """``simulate_packed(scenario, P, y0, check=False, series=False)`` for every row of ``Ps`` and ``Y0s``,
    in one call into C (see the module docstring); a result's ``stats["wall_time_s"]`` is its share of
    the batch's C time."""
    P = np.ascontiguousarray(Ps, dtype=float)
    Y0 = np.ascontiguousarray(Y0s, dtype=float)
    if P.ndim != 2 or Y0.ndim != 2 or len(P) != len(Y0):
        raise ValueError(f"simulate_batch: Ps and Y0s are (n, n_p) and (n, ny) arrays, got {P.shape} and {Y0.shape}")
    if len(P) == 0:
        return []
    buf = batch_buffers(scenario.model, scenario.kind, len(P))
    if P.shape[1] != buf.n_p or Y0.shape[1] != buf.ny:
        raise ValueError(f"simulate_batch: {scenario.model} has {buf.n_p} parameters and {buf.ny} states, "
                         f"got {P.shape[1]} and {Y0.shape[1]}")
    opt = _options(tuple(run_raw_options(scenario).items()))  # (max_samples_mb, on_sample_cap: no sample kept)
    t0 = time.perf_counter()
    runs = buf.run(P, Y0, opt)
    wall = (time.perf_counter() - t0) / len(runs)
    out = []
    for i, raw in enumerate(runs):
        if raw.stroke.overflow or raw.stroke.nonmonotonic:  # beyond the accumulator: the samples decide
            out.append(simulate_packed(scenario, P[i], Y0[i], check=False, series=True))
        else:
            out.append(result_from_run(scenario, P[i], raw, wall))
    return out
