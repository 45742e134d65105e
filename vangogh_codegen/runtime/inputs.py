"""Sampled inputs for a run: a feedforward schedule with optional tracking feedback, or any compiled hook.

The integrator (runtime/c/vg_hybrid.h, ``vg_output.hook``) calls a hook at t0 and every ``period``
seconds; the hook writes entries of the run's parameter vector P (held between calls: zero-order hold),
e.g. the constant joint torques ``tau1``, ``tau2`` with the loops switched off by their scenario keys.

- :class:`InputTable`: the built-in table hook (runtime/c/vg_inputs.c),
  ``u(t) = u_ff(t) + K_k (x_ref(t) - x)`` written to the parameters ``inputs``, with u_ff and x_ref linear
  between knots ``t0 + k dt`` and held outside them, K piecewise constant, x the ``states`` named.
- :class:`CHook`: a hook compiled elsewhere (a C function's address, its user pointer, its period), e.g. a
  digital controller in the loop.

``simulate(scenario, inputs=...)`` and ``run_raw(..., inputs=...)`` take either. Names are the layout's
(``model/layout.py``), never indices. NumPy and ctypes only.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import hybrid_ctypes as hc


@dataclass(frozen=True)
class CHook:
    """A compiled hook: ``fn`` a ``vg_hook_fn`` (its address or a ``hybrid_ctypes.HOOK_FN``), ``user`` the
    pointer it is called with (an address), ``period`` in s; ``keep`` holds whatever must outlive the
    run (the library, the user struct). The hook writes into the run's own P: ``attach(layout, P)``, when
    given, is called with the layout and that array before the run (to point the user struct at it)."""

    fn: Any
    user: int
    period: float
    keep: Any = None
    attach: Any = None

    def bind(self, layout, P: np.ndarray) -> "CHook":
        _check_period(self.period)
        if self.attach is not None:
            self.attach(layout, P)
        return self


def _check_period(period: float) -> None:
    if not (isinstance(period, (int, float, np.floating)) and np.isfinite(period) and period > 0):
        raise ValueError(f"inputs: period must be a finite number of seconds > 0, got {period!r}")


def _matrix(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(value)
    if a.dtype.kind not in "iuf":
        raise ValueError(f"inputs: {name} must be real numbers, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=float)
    if a.shape != shape:
        raise ValueError(f"inputs: {name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"inputs: {name} has non-finite entries")
    return a


@dataclass(frozen=True)
class InputTable:
    """A schedule of parameter values (``inputs``: parameter names, e.g. ``("tau1", "tau2")``): ``u`` of
    shape (knots, inputs) at ``t0 + k dt``; optional tracking feedback on the states ``states`` (names)
    towards ``x_ref`` (knots, states) with gains ``K`` (knots, inputs, states); applied every ``period``
    seconds (default 1 ms)."""

    inputs: tuple[str, ...]
    u: Any
    dt: float
    t0: float = 0.0
    states: tuple[str, ...] = ()
    x_ref: Any = None
    K: Any = None
    period: float = 1e-3
    _bound: list = field(default_factory=list, repr=False, compare=False)

    def bind(self, layout, P: np.ndarray) -> CHook:
        """The C hook writing into ``P`` (the run's own parameter array), checked against ``layout``."""
        _check_period(self.period)
        for what, v in (("dt", self.dt), ("t0", self.t0)):
            if not (isinstance(v, (int, float, np.floating)) and np.isfinite(v)):
                raise ValueError(f"inputs: {what} must be a finite number, got {v!r}")
        if not self.dt > 0:
            raise ValueError(f"inputs: dt must be > 0 s, got {self.dt!r}")
        names = tuple(self.inputs)
        if not names:
            raise ValueError("inputs: give at least one parameter name in inputs")
        unknown = [n for n in names if n not in layout.parameter_names]
        if unknown:
            raise ValueError(f"inputs: {unknown[0]!r} is not a parameter of {layout.system} "
                             f"(one of {', '.join(layout.parameter_names)})")
        u = np.asarray(self.u)
        n_k = u.shape[0] if u.ndim == 2 else 0
        u = _matrix("u", self.u, (max(n_k, 1), len(names)))
        states = tuple(self.states)
        bad = [n for n in states if n not in layout.state_names]
        if bad:
            raise ValueError(f"inputs: {bad[0]!r} is not a state of {layout.system} "
                             f"(one of {', '.join(layout.state_names)})")
        x_ref = K = None
        if states:
            x_ref = _matrix("x_ref", self.x_ref, (n_k, len(states)))
            K = _matrix("K", self.K, (n_k, len(names), len(states)))
        elif self.x_ref is not None or self.K is not None:
            raise ValueError("inputs: x_ref and K need the states they track (states=...)")
        p_index = np.array([layout.parameter_names.index(n) for n in names], dtype=np.intc)
        y_index = np.array([layout.state_names.index(n) for n in states] or [0], dtype=np.intc)
        dp, ip = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
        table = hc.VgInputTable(
            p=P.ctypes.data_as(dp), n_u=len(names), p_index=p_index.ctypes.data_as(ip), n_knots=n_k,
            t0=float(self.t0), dt=float(self.dt), u=u.ctypes.data_as(dp), n_x=len(states),
            y_index=y_index.ctypes.data_as(ip),
            x_ref=x_ref.ctypes.data_as(dp) if x_ref is not None else dp(),
            K=K.ctypes.data_as(dp) if K is not None else dp())
        from .library import c_library

        lib = c_library()
        return CHook(fn=ctypes.cast(lib.vg_input_table_hook, ctypes.c_void_p).value,
                     user=ctypes.addressof(table), period=float(self.period),
                     keep=(table, u, x_ref, K, p_index, y_index, P, lib))
