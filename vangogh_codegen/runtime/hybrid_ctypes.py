"""ctypes mirror of ``runtime/c/vg_hybrid.h``: the option and output structs, the status and terminal
codes, buffer allocation and a ``run`` helper that calls a compiled system's run wrapper.

The wrapper the code generator emits per system (and the test toys) has the C signature
``int fn(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)``.
NumPy and ctypes only.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

import numpy as np

MAX_NY = 64  # VG_MAX_NY: largest state dimension (size of vg_output.y_end)
MAX_GUARDS = 64  # VG_MAX_GUARDS: guards per mode

# terminal codes (a guard's target < 0; also the run's final_mode)
TERMINAL_DRY = -1
TERMINAL_SINGULAR = -2
TERMINAL_USER = -3

# status of a run
OK_TERMINAL = 0
OK_TMAX = 1
ERR_CAPACITY = 2
ERR_STEP = 3
ERR_NONFINITE = 4
ERR_ZENO = 5
ERR_ARGS = 6
STATUS_NAMES = {
    OK_TERMINAL: "terminal",
    OK_TMAX: "t_max",
    ERR_CAPACITY: "capacity",
    ERR_STEP: "step",
    ERR_NONFINITE: "nonfinite",
    ERR_ZENO: "zeno",
    ERR_ARGS: "args",
}

_dp = ctypes.POINTER(ctypes.c_double)
_ip = ctypes.POINTER(ctypes.c_int)


class VgOptions(ctypes.Structure):
    """``vg_options``."""

    _fields_ = [
        ("t_max", ctypes.c_double),
        ("rtol", ctypes.c_double),
        ("atol", ctypes.c_double),
        ("h_init", ctypes.c_double),
        ("h_max", ctypes.c_double),
        ("dt_out", ctypes.c_double),
        ("event_tol", ctypes.c_double),
        ("max_steps", ctypes.c_long),
        ("max_zero_time_events", ctypes.c_int),
    ]


class VgOutput(ctypes.Structure):
    """``vg_output``: caller-allocated buffers plus what the run fills in."""

    _fields_ = [
        ("cap_samples", ctypes.c_int),
        ("t", _dp),
        ("y", _dp),
        ("obs", _dp),
        ("mode", _ip),
        ("cap_events", ctypes.c_int),
        ("ev_t", _dp),
        ("ev_from", _ip),
        ("ev_to", _ip),
        ("ev_guard", _ip),
        ("n_samples", ctypes.c_int),
        ("n_events", ctypes.c_int),
        ("final_mode", ctypes.c_int),
        ("n_steps", ctypes.c_long),
        ("n_rejected", ctypes.c_long),
        ("n_flow_evals", ctypes.c_long),
        ("t_end", ctypes.c_double),
        ("y_end", ctypes.c_double * MAX_NY),
        ("rows", _dp),
    ]


RUN_ARGTYPES = [
    ctypes.c_double,
    _dp,
    ctypes.c_int,
    _dp,
    ctypes.POINTER(VgOptions),
    ctypes.POINTER(VgOutput),
]

DEFAULT_OPTIONS = {
    "rtol": 1e-8,
    "atol": 1e-10,
    "h_init": 0.0,
    "h_max": 0.0,
    "event_tol": 1e-12,
    "max_steps": 1_000_000,
    "max_zero_time_events": 20,
}
REQUIRED_OPTIONS = ("t_max", "dt_out")


def make_options(options: dict) -> VgOptions:
    """A ``VgOptions`` from a dict: ``t_max`` and ``dt_out`` are required, the rest default to
    ``DEFAULT_OPTIONS``; unknown keys are an error."""
    names = {name for name, _ in VgOptions._fields_}
    unknown = set(options) - names
    if unknown:
        raise ValueError(f"unknown integrator option(s): {', '.join(sorted(unknown))}")
    missing = [k for k in REQUIRED_OPTIONS if k not in options]
    if missing:
        raise ValueError(f"missing integrator option(s): {', '.join(missing)}")
    merged = {**DEFAULT_OPTIONS, **options}
    opt = VgOptions()
    for name, ctype in VgOptions._fields_:
        value = merged[name]
        setattr(opt, name, int(value) if ctype in (ctypes.c_long, ctypes.c_int) else float(value))
    return opt


def _ptr(a: np.ndarray, ptype):
    """A ctypes pointer to ``a``'s data (what ``a.ctypes.data_as`` gives, at a fraction of its cost)."""
    return ctypes.cast(a.__array_interface__["data"][0], ptype)


class OutputBuffers:
    """A ``VgOutput`` (``.out``) and the NumPy arrays behind its pointers, kept alive together."""

    def __init__(self, ny: int, n_obs: int, cap_samples: int, cap_events: int, rows: bool = False):
        if not 1 <= ny <= MAX_NY:
            raise ValueError(f"ny must be in 1..{MAX_NY}, got {ny}")
        if n_obs < 0 or cap_samples < 0 or cap_events < 0:
            raise ValueError("n_obs, cap_samples and cap_events must be >= 0")
        self.ny, self.n_obs = ny, n_obs
        # at least one element each, so that no pointer is NULL
        # np.empty: the run writes every sample it reports, and zeroing megabytes costs more than a stroke
        cap = max(cap_samples, 1)
        if rows:  # one contiguous row per sample (t, mode, y, obs); t/y/obs/mode are views of it
            self.rows = np.empty((cap, 2 + ny + n_obs))
            self.t, self.y, self.obs = self.rows[:, 0], self.rows[:, 2 : 2 + ny], self.rows[:, 2 + ny :]
            self.mode = self.rows[:, 1]
        else:
            self.rows = None
            self.t = np.empty(cap)
            self.y = np.empty((cap, ny))
            self.obs = np.empty((cap, max(n_obs, 1)))
            self.mode = np.empty(cap, dtype=np.intc)
        self.ev_t = np.empty(max(cap_events, 1))  # (like the samples: only what the run reports is read)
        self.ev_from = np.empty(max(cap_events, 1), dtype=np.intc)
        self.ev_to = np.empty(max(cap_events, 1), dtype=np.intc)
        self.ev_guard = np.empty(max(cap_events, 1), dtype=np.intc)
        out = VgOutput()
        out.cap_samples = cap_samples
        out.cap_events = cap_events
        if rows:
            out.rows = _ptr(self.rows, _dp)
        else:
            out.t = _ptr(self.t, _dp)
            out.y = _ptr(self.y, _dp)
            out.obs = _ptr(self.obs, _dp)
            out.mode = _ptr(self.mode, _ip)
        out.ev_t = _ptr(self.ev_t, _dp)
        out.ev_from = _ptr(self.ev_from, _ip)
        out.ev_to = _ptr(self.ev_to, _ip)
        out.ev_guard = _ptr(self.ev_guard, _ip)
        self.out = out


def allocate_output(ny: int, n_obs: int, cap_samples: int, cap_events: int, rows: bool = False) -> OutputBuffers:
    return OutputBuffers(ny, n_obs, cap_samples, cap_events, rows)


@dataclass
class HybridEvents:
    ev_t: np.ndarray  # (n_events,) event times
    ev_from: np.ndarray  # mode before
    ev_to: np.ndarray  # mode after, or a terminal code (< 0)
    ev_guard: np.ndarray  # guard index within ev_from

    def __len__(self) -> int:
        return len(self.ev_t)


@dataclass
class HybridRun:
    status: int
    t: np.ndarray  # (n,)
    y: np.ndarray  # (n, ny)
    obs: np.ndarray  # (n, n_obs)
    mode: np.ndarray  # (n,) int (a float view of rows when the run wrote rows and copy=False)
    events: HybridEvents
    final_mode: int
    t_end: float
    y_end: np.ndarray  # (ny,)
    n_steps: int
    n_rejected: int
    n_flow_evals: int
    n_samples: int = field(default=0)
    n_events: int = field(default=0)
    rows: np.ndarray | None = None  # (n, 2 + ny + n_obs) when the run wrote rows (t, mode, y, obs)

    @property
    def status_name(self) -> str:
        return STATUS_NAMES.get(self.status, f"unknown({self.status})")

    @property
    def ok(self) -> bool:
        return self.status in (OK_TERMINAL, OK_TMAX)

    # flat access to the event arrays
    @property
    def ev_t(self) -> np.ndarray:
        return self.events.ev_t

    @property
    def ev_from(self) -> np.ndarray:
        return self.events.ev_from

    @property
    def ev_to(self) -> np.ndarray:
        return self.events.ev_to

    @property
    def ev_guard(self) -> np.ndarray:
        return self.events.ev_guard


def _declare(fn):
    fn.argtypes = RUN_ARGTYPES
    fn.restype = ctypes.c_int
    return fn


def bind(lib: ctypes.CDLL, name: str):
    """The run wrapper ``name`` of ``lib`` with its argument and result types set."""
    return _declare(getattr(lib, name))


def collect(status: int, buf: OutputBuffers, copy: bool = True) -> HybridRun:
    """What the run wrote into ``buf`` as a ``HybridRun`` (trimmed to the filled lengths): copies, or
    with ``copy=False`` views into the buffers (for a caller that copies them once itself)."""
    out = buf.out
    n, ne = max(int(out.n_samples), 0), max(int(out.n_events), 0)

    def cp(a):
        return a.copy() if copy else a

    return HybridRun(
        status=int(status),
        t=cp(buf.t[:n]),
        y=cp(buf.y[:n]),
        obs=cp(buf.obs[:n, : buf.n_obs]),
        rows=None if buf.rows is None else cp(buf.rows[:n]),
        # with rows the mode column is a float view of them (no per-sample conversion)
        mode=buf.mode[:n] if buf.rows is not None and not copy else buf.mode[:n].astype(int),
        events=HybridEvents(
            ev_t=buf.ev_t[:ne].copy(),
            ev_from=buf.ev_from[:ne].astype(int),
            ev_to=buf.ev_to[:ne].astype(int),
            ev_guard=buf.ev_guard[:ne].astype(int),
        ),
        final_mode=int(out.final_mode),
        t_end=float(out.t_end),
        y_end=np.array(out.y_end[: buf.ny]),
        n_steps=int(out.n_steps),
        n_rejected=int(out.n_rejected),
        n_flow_evals=int(out.n_flow_evals),
        n_samples=n,
        n_events=ne,
    )


def run(fn, t0, y0, mode0, p, options: dict, ny: int, n_obs: int, cap_samples: int, cap_events: int,
        copy: bool = True, rows: bool = False) -> HybridRun:
    """Call the compiled run wrapper ``fn`` and return its result as NumPy copies (views into the
    buffers with ``copy=False``).

    Errors of the run are reported in ``status`` (nothing is raised for them); what was computed
    before an error is in the arrays.
    """
    if fn.argtypes is None:
        _declare(fn)
    y0 = np.ascontiguousarray(y0, dtype=float).ravel()
    if y0.size != ny:
        raise ValueError(f"y0 has {y0.size} entries, expected ny = {ny}")
    p_arr = np.ascontiguousarray(p if p is not None else [], dtype=float).ravel()
    if p_arr.size == 0:
        p_arr = np.zeros(1)
    opt = options if isinstance(options, VgOptions) else make_options(dict(options))
    buf = allocate_output(ny, n_obs, cap_samples, cap_events, rows)
    status = fn(
        float(t0),
        _ptr(y0, _dp),
        int(mode0),
        _ptr(p_arr, _dp),
        ctypes.byref(opt),
        ctypes.byref(buf.out),
    )
    return collect(status, buf, copy)
