"""ctypes mirror of ``runtime/c/vg_hybrid.h``: the option and output structs, the status and terminal
codes, buffer allocation and a ``run`` helper that calls a compiled system's run wrapper.

The constants are read from the header (its ``#define VG_*`` lines); the structs are checked against the
layout the compiled library exports (``vg_abi``) when a run wrapper is bound (``check_abi``): a field
whose offset or size differs is a BuildError naming it, never a silently corrupted run.

The wrapper the code generator emits per system (and the test toys) has the C signature
``int fn(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)``.
NumPy and ctypes only.
"""

from __future__ import annotations

import ctypes
import re
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

from .errors import BuildError

HEADER = Path(__file__).resolve().parent / "c" / "vg_hybrid.h"


def header_constants(path: Path = HEADER) -> dict[str, int]:
    """The integer constants ``#define VG_NAME value`` (or ``(value)``) of the header."""
    pattern = re.compile(r"^#define (VG_\w+) \(?(-?\d+)\)?", re.M)
    return {m[1]: int(m[2]) for m in pattern.finditer(path.read_text())}


_VG = header_constants()
MAX_NY = _VG["VG_MAX_NY"]  # largest state dimension (size of vg_output.y_end)
MAX_GUARDS = _VG["VG_MAX_GUARDS"]  # guards per mode

# terminal codes (a guard's target < 0; also the run's final_mode)
TERMINAL_DRY = _VG["VG_TERMINAL_DRY"]
TERMINAL_SINGULAR = _VG["VG_TERMINAL_SINGULAR"]
TERMINAL_USER = _VG["VG_TERMINAL_USER"]

# status of a run
OK_TERMINAL = _VG["VG_OK_TERMINAL"]
OK_TMAX = _VG["VG_OK_TMAX"]
ERR_CAPACITY = _VG["VG_ERR_CAPACITY"]
ERR_STEP = _VG["VG_ERR_STEP"]
ERR_NONFINITE = _VG["VG_ERR_NONFINITE"]
ERR_ZENO = _VG["VG_ERR_ZENO"]
ERR_ARGS = _VG["VG_ERR_ARGS"]
ERR_SAMPLE_CAP = _VG["VG_ERR_SAMPLE_CAP"]
ERR_MAX_STEPS = _VG["VG_ERR_MAX_STEPS"]
ERR_EVENT_CAP = _VG["VG_ERR_EVENT_CAP"]
ERR_HOOK = _VG["VG_ERR_HOOK"]
# what a grow callback answers
GROW_OK = _VG["VG_GROW_OK"]
GROW_DECIMATE = _VG["VG_GROW_DECIMATE"]
GROW_STOP = _VG["VG_GROW_STOP"]
STATUS_NAMES = {
    OK_TERMINAL: "terminal",
    OK_TMAX: "t_max",
    ERR_CAPACITY: "capacity",
    ERR_STEP: "step",
    ERR_NONFINITE: "nonfinite",
    ERR_ZENO: "zeno",
    ERR_ARGS: "args",
    ERR_SAMPLE_CAP: "sample_cap",
    ERR_MAX_STEPS: "max_steps",
    ERR_EVENT_CAP: "event_cap",
    ERR_HOOK: "hook",
}
#: what a full sample buffer does once the cap on kept samples is reached (``sim.on_sample_cap``)
ON_SAMPLE_CAP = ("stop", "decimate")
#: the header's constants the library's vg_abi reports too (checked by check_abi)
ABI_CONSTANTS = ("VG_MAX_NY", "VG_MAX_GUARDS",
                 *(k for k in _VG if k.startswith(("VG_TERMINAL_", "VG_OK_", "VG_ERR_", "VG_GROW_"))))

_dp = ctypes.POINTER(ctypes.c_double)
_ip = ctypes.POINTER(ctypes.c_int)


class VgOptions(ctypes.Structure):
    """``vg_options``."""

    _c_name_ = "vg_options"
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

    _c_name_ = "vg_output"


#: ``vg_grow_fn``
GROW_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(VgOutput))
#: ``vg_sample_fn``
SAMPLE_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_double, _dp, ctypes.c_int, ctypes.c_int)
#: ``vg_hook_fn``
HOOK_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, _dp, ctypes.c_int)

VgOutput._fields_ = [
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
    ("grow", GROW_FN),
    ("dt_out_end", ctypes.c_double),
    ("n_decimations", ctypes.c_int),
    ("on_sample", SAMPLE_FN),
    ("sample_user", ctypes.c_void_p),
    ("discard_samples", ctypes.c_int),
    ("hook_period", ctypes.c_double),
    ("hook", HOOK_FN),
    ("hook_user", ctypes.c_void_p),
    ("n_hook_calls", ctypes.c_long),
    ("n_sample_states", ctypes.c_int),
    ("sample_states", _ip),
]


class VgInputTable(ctypes.Structure):
    """``vg_input_table`` (runtime/c/vg_inputs.h): the table hook's inputs."""

    _c_name_ = "vg_input_table"
    _fields_ = [
        ("p", _dp),
        ("n_u", ctypes.c_int),
        ("p_index", _ip),
        ("n_knots", ctypes.c_int),
        ("t0", ctypes.c_double),
        ("dt", ctypes.c_double),
        ("u", _dp),
        ("n_x", ctypes.c_int),
        ("y_index", _ip),
        ("x_ref", _dp),
        ("K", _dp),
    ]


class VgStroke(ctypes.Structure):
    """``vg_stroke`` (runtime/c/vg_stroke.h): a stroke's outputs accumulated from its samples."""

    _c_name_ = "vg_stroke"
    _fields_ = [
        *((name, ctypes.c_int) for name in ("i_len", "i_area", "i_vol")),
        ("contact_mask", ctypes.c_uint),
        ("hard_mode", ctypes.c_int),
        ("bin", ctypes.c_double),
        ("cap_edges", ctypes.c_int),
        ("edge_vol", _dp),
        ("n", ctypes.c_long),
        *((name, ctypes.c_double) for name in ("t_first", "len_first", "area_first", "vol_first",
                                               "t_last", "len_last", "area_last", "vol_last")),
        ("in_hard", ctypes.c_int),
        ("n_bounds", ctypes.c_long),
        *((name, ctypes.c_double) for name in ("s0", "s_end", "vol_end")),
        *((name, ctypes.c_int) for name in ("n_edges", "overflow", "nonmonotonic", "have_pending", "pending_mode",
                                            "have_prev", "prev_mode", "prev_bound")),
        ("pending", ctypes.c_double * 4),
        ("prev", ctypes.c_double * 4),
        *((name, ctypes.c_double) for name in ("b_len", "b_vol", "delta")),
        ("states", ctypes.c_int * 3),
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
    """A ``VgOutput`` (``.out``) and the NumPy arrays behind its pointers, kept alive together.

    With ``max_samples`` set, ``cap_samples`` is only the first chunk: a full buffer grows (doubling,
    up to ``max_samples`` samples) through the run's grow callback, and at ``max_samples`` the run stops
    (``on_full="stop"``: VG_ERR_SAMPLE_CAP) or decimates (``"decimate"``). ``grow_error`` names a failed
    allocation (the run then stops with VG_ERR_SAMPLE_CAP too)."""

    def __init__(self, ny: int, n_obs: int, cap_samples: int, cap_events: int, rows: bool = False,
                 max_samples: int | None = None, on_full: str = "stop", discard: bool = False):
        if not 1 <= ny <= MAX_NY:
            raise ValueError(f"ny must be in 1..{MAX_NY}, got {ny}")
        if n_obs < 0 or cap_samples < 0 or cap_events < 0:
            raise ValueError("n_obs, cap_samples and cap_events must be >= 0")
        if on_full not in ON_SAMPLE_CAP:
            raise ValueError(f"on_full must be one of {ON_SAMPLE_CAP}, got {on_full!r}")
        self.ny, self.n_obs = ny, n_obs
        self.max_samples, self.on_full, self.grow_error = max_samples, on_full, ""
        out = self.out = VgOutput()
        if max_samples is not None:
            cap_samples = min(cap_samples, max_samples)
        if discard:  # one sample of scratch space: the samples only go to on_sample
            cap_samples, max_samples = 1, None
            out.discard_samples = 1
        self._samples(max(cap_samples, 1), rows)
        out.cap_samples = cap_samples
        self.ev_t = np.empty(max(cap_events, 1))  # (like the samples: only what the run reports is read)
        self.ev_from = np.empty(max(cap_events, 1), dtype=np.intc)
        self.ev_to = np.empty(max(cap_events, 1), dtype=np.intc)
        self.ev_guard = np.empty(max(cap_events, 1), dtype=np.intc)
        out.cap_events = cap_events
        out.ev_t = _ptr(self.ev_t, _dp)
        out.ev_from = _ptr(self.ev_from, _ip)
        out.ev_to = _ptr(self.ev_to, _ip)
        out.ev_guard = _ptr(self.ev_guard, _ip)
        if max_samples is not None:
            self._grow_fn = GROW_FN(self._grow)  # kept alive with the buffers
            out.grow = self._grow_fn

    def _samples(self, cap: int, rows: bool, keep: int = 0) -> None:
        """Sample arrays of ``cap`` samples (the first ``keep`` copied from the current ones), pointed to."""
        # np.empty: the run writes every sample it reports, and zeroing megabytes costs more than a stroke
        ny, n_obs, out = self.ny, self.n_obs, self.out
        if rows:  # one contiguous row per sample (t, mode, y, obs); t/y/obs/mode are views of it
            new = np.empty((cap, 2 + ny + n_obs))
            if keep:
                new[:keep] = self.rows[:keep]
            self.rows = new
            self.t, self.y, self.obs = new[:, 0], new[:, 2 : 2 + ny], new[:, 2 + ny :]
            self.mode = new[:, 1]
            out.rows = _ptr(new, _dp)
            return
        arrays = (np.empty(cap), np.empty((cap, ny)), np.empty((cap, max(n_obs, 1))), np.empty(cap, dtype=np.intc))
        if keep:
            for a, old in zip(arrays, (self.t, self.y, self.obs, self.mode)):
                a[:keep] = old[:keep]
        self.rows = None
        self.t, self.y, self.obs, self.mode = arrays
        out.t, out.y, out.obs, out.mode = (_ptr(self.t, _dp), _ptr(self.y, _dp), _ptr(self.obs, _dp),
                                           _ptr(self.mode, _ip))

    def drop_grow(self) -> None:
        """Remove the grow callback (after the run): it refers to these buffers, a reference cycle."""
        if getattr(self, "_grow_fn", None) is not None:
            self.out.grow = GROW_FN()
            self._grow_fn = None

    def _grow(self, _out) -> int:
        """The run's grow callback (see vg_output.grow): double, up to max_samples; then the cap."""
        out = self.out
        try:
            cap, n = int(out.cap_samples), int(out.n_samples)
            if cap >= self.max_samples:
                return GROW_DECIMATE if self.on_full == "decimate" else GROW_STOP
            new = min(max(2 * cap, 16), self.max_samples)
            self._samples(new, self.rows is not None, keep=n)
            out.cap_samples = new
            return GROW_OK
        except BaseException as exc:  # noqa: BLE001 - nothing may propagate into C; the status says it
            self.grow_error = f"{type(exc).__name__}: {exc}"
            return GROW_STOP


def allocate_output(ny: int, n_obs: int, cap_samples: int, cap_events: int, rows: bool = False,
                    max_samples: int | None = None, on_full: str = "stop", discard: bool = False) -> OutputBuffers:
    return OutputBuffers(ny, n_obs, cap_samples, cap_events, rows, max_samples, on_full, discard)


class StrokeBuffer:
    """A ``vg_stroke`` (runtime/c/vg_stroke.h) and its edge buffer, configured once and reused by runs:
    ``attach(out)`` resets it and makes it the run's ``on_sample``; ``finish()`` after the run gives its
    results (an object with the struct's result fields and ``edge_vol``, a NumPy view)."""

    _RESULTS = ("n", "t_first", "len_first", "area_first", "vol_first", "t_last", "len_last", "area_last",
                "vol_last", "in_hard", "n_bounds", "s0", "s_end", "vol_end", "n_edges", "overflow", "nonmonotonic")

    def __init__(self, lib: ctypes.CDLL, i_len: int, i_area: int, i_vol: int, contact_modes, hard_mode: int,
                 bin_length: float, cap_edges: int = 4096):
        check_abi(lib)
        self.edge_vol = np.empty(cap_edges)
        st = self.struct = VgStroke()
        st.i_len, st.i_area, st.i_vol, st.hard_mode, st.bin = i_len, i_area, i_vol, hard_mode, bin_length
        st.contact_mask = sum(1 << int(m) for m in contact_modes)
        st.cap_edges = cap_edges
        st.edge_vol = _ptr(self.edge_vol, _dp)
        self._ref = ctypes.byref(st)
        self._addr = ctypes.addressof(st)
        self._attach, self._finish = lib.vg_stroke_attach, lib.vg_stroke_finish
        self._attach.argtypes, self._attach.restype = [ctypes.c_void_p, ctypes.c_void_p], None
        self._finish.argtypes, self._finish.restype = [ctypes.c_void_p], None

    def attach(self, out: VgOutput) -> None:
        """Reset, and be the run's accumulator (vg_stroke_attach: on_sample, sample_user, sample_states)."""
        self._attach(self._addr, ctypes.addressof(out))

    def finish(self):
        self._finish(self._addr)
        st = self.struct
        res = _StrokeResults(**{name: getattr(st, name) for name in self._RESULTS})
        res.edge_vol = self.edge_vol[: st.n_edges].copy()
        return res


@dataclass
class _StrokeResults:
    n: int
    t_first: float
    len_first: float
    area_first: float
    vol_first: float
    t_last: float
    len_last: float
    area_last: float
    vol_last: float
    in_hard: int
    n_bounds: int
    s0: float
    s_end: float
    vol_end: float
    n_edges: int
    overflow: int
    nonmonotonic: int
    edge_vol: np.ndarray | None = None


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
    dt_out_end: float = 0.0  # the sample interval at the end (dt_out, doubled by every decimation)
    stroke: object = None  # the stroke accumulator's results (StrokeBuffer.finish) when one was attached
    n_decimations: int = 0
    grow_error: str = ""  # a failed allocation of a larger sample buffer
    n_hook_calls: int = 0  # calls of the sampled-input hook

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


class _AbiEntry(ctypes.Structure):
    """``vg_abi_entry``."""

    _fields_ = [("name", ctypes.c_char_p), ("value", ctypes.c_long), ("size", ctypes.c_long)]


def library_abi(lib: ctypes.CDLL, table: str = "vg_abi") -> dict[str, tuple[int, int]]:
    """``vg_abi()`` (or another such table) of ``lib``: {name: (value, size)} (see vg_hybrid.h)."""
    try:
        fn = getattr(lib, table)
    except AttributeError as exc:
        raise BuildError(f"{lib._name} does not export {table}: it was not built with runtime/c/") from exc
    fn.argtypes, fn.restype = [], ctypes.POINTER(_AbiEntry)
    table, abi, k = fn(), {}, 0
    while table[k].name is not None:
        abi[table[k].name.decode()] = (int(table[k].value), int(table[k].size))
        k += 1
    return abi


def _mismatch(what: str, mine, theirs) -> BuildError:
    return BuildError(f"ABI mismatch in {what}: runtime/hybrid_ctypes.py has {mine}, the C library (vg_abi of "
                      f"runtime/c/vg_hybrid.c) {theirs}")


def check_structures(abi: dict[str, tuple[int, int]], structures=(VgOptions, VgOutput)) -> None:
    """Every ctypes Structure (its ``_c_name_``) has the C struct's size and exactly its fields, at the
    same offsets with the same sizes; else a BuildError naming the first field that differs."""
    def show(v):
        return "no such field" if v is None else f"offset {v[0]}, size {v[1]}"

    for st in structures:
        cname = st._c_name_
        mine = {f"{cname}.{name}": (getattr(st, name).offset, getattr(st, name).size) for name, *_ in st._fields_}
        theirs = {k: v for k, v in abi.items() if k.startswith(cname + ".")}
        for key in [*mine, *(k for k in theirs if k not in mine)]:
            if mine.get(key) != theirs.get(key):
                raise _mismatch(key, show(mine.get(key)), show(theirs.get(key)))
        if cname not in abi or ctypes.sizeof(st) != abi[cname][1]:
            raise _mismatch(f"sizeof({cname})", ctypes.sizeof(st), abi.get(cname, (0, "nothing"))[1])


def check_constants(abi: dict[str, tuple[int, int]], constants: dict[str, int] = _VG) -> None:
    """The header's constants (as read here) are the library's; else a BuildError naming the first."""
    for name in ABI_CONSTANTS:
        if name not in abi or abi[name][0] != constants[name]:
            raise _mismatch(name, constants[name], abi.get(name, ("nothing",))[0])


@cache
def check_abi(lib: ctypes.CDLL) -> None:
    """The library's vg_abi against this module's structs and constants (once per library)."""
    abi = library_abi(lib)
    check_structures(abi)
    check_constants(abi)
    if hasattr(lib, "vg_stroke_abi"):
        check_structures(library_abi(lib, "vg_stroke_abi"), (VgStroke,))
    if hasattr(lib, "vg_inputs_abi"):
        check_structures(library_abi(lib, "vg_inputs_abi"), (VgInputTable,))


def _declare(fn):
    fn.argtypes = RUN_ARGTYPES
    fn.restype = ctypes.c_int
    return fn


def bind(lib: ctypes.CDLL, name: str):
    """The run wrapper ``name`` of ``lib`` with its argument and result types set, once the library's
    ABI is checked against this module's (``check_abi``)."""
    check_abi(lib)
    return _declare(getattr(lib, name))


def collect(status: int, buf: OutputBuffers, copy: bool = True) -> HybridRun:
    """What the run wrote into ``buf`` as a ``HybridRun`` (trimmed to the filled lengths): copies, or
    with ``copy=False`` views into the buffers (for a caller that copies them once itself)."""
    out = buf.out
    n, ne = max(int(out.n_samples), 0), max(int(out.n_events), 0)
    kept = 0 if out.discard_samples else n

    def cp(a):
        return a.copy() if copy else a

    return HybridRun(
        status=int(status),
        t=cp(buf.t[:kept]),
        y=cp(buf.y[:kept]),
        obs=cp(buf.obs[:kept, : buf.n_obs]),
        rows=None if buf.rows is None else cp(buf.rows[:kept]),
        # with rows the mode column is a float view of them (no per-sample conversion)
        mode=buf.mode[:kept] if buf.rows is not None and not copy else buf.mode[:kept].astype(int),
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
        dt_out_end=float(out.dt_out_end),
        n_decimations=int(out.n_decimations),
        grow_error=buf.grow_error,
        n_hook_calls=int(out.n_hook_calls),
    )


def run(fn, t0, y0, mode0, p, options: dict, ny: int, n_obs: int, cap_samples: int, cap_events: int,
        copy: bool = True, rows: bool = False, max_samples: int | None = None, on_full: str = "stop",
        stroke: StrokeBuffer | None = None, discard: bool = False, hook=None,
        buffers: OutputBuffers | None = None) -> HybridRun:
    """Call the compiled run wrapper ``fn`` and return its result as NumPy copies (views into the
    buffers with ``copy=False``). With ``max_samples``, ``cap_samples`` is the first chunk of a sample
    buffer that grows up to ``max_samples`` (see ``OutputBuffers``). ``stroke`` sees every sample
    (``HybridRun.stroke`` its results); with ``discard`` no sample is kept (``n_samples`` counts them).
    ``hook``: sampled inputs, an object with ``fn`` (a ``HOOK_FN`` or a C function's address), ``user``
    (an address), ``period`` (s), kept alive by the caller; the hook writes into ``p``, which is passed
    as it is (a contiguous float64 array is not copied). ``buffers``: reused instead of new ones (made with
    these sizes; its optional callbacks are set for this run).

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
    buf = buffers or allocate_output(ny, n_obs, cap_samples, cap_events, rows, max_samples, on_full, discard)
    buf.out.on_sample, buf.out.hook, buf.out.n_sample_states = SAMPLE_FN(), HOOK_FN(), 0  # (none unless set below)
    if stroke is not None:
        stroke.attach(buf.out)
    if hook is not None:
        buf.out.hook_period = float(hook.period)
        buf.out.hook = hook.fn if isinstance(hook.fn, HOOK_FN) else ctypes.cast(hook.fn, HOOK_FN)
        buf.out.hook_user = hook.user
    status = fn(
        float(t0),
        _ptr(y0, _dp),
        int(mode0),
        _ptr(p_arr, _dp),
        ctypes.byref(opt),
        ctypes.byref(buf.out),
    )
    buf.drop_grow()  # (the callback refers to buf: without this the buffers wait for the cyclic GC)
    raw = collect(status, buf, copy)
    if stroke is not None:
        raw.stroke = stroke.finish()
    return raw
