"""Guards of the painting automaton fire on an upward crossing only (g goes from < 0 to >= 0).

The integrator's toys (tests/test_hybrid_core.py) check the direction on closed-form systems; here the
compiled painting system itself is started on a guard and sent through it downward: in the spring mode,
the brush one rounding step off the canvas (delta = -5e-13 m, so the "contact lost" guard -delta is
+5e-13, inside GUARD_ZERO_ABS = 1e-12 of vg_hybrid.c: "on the guard", not "already crossed") and
pressing in. -delta then falls through 0 during the first step: a downward crossing that must not fire.
A guard that fires on a sign change either way (tools/c_mutants.py: "guard-either-direction") ends the
contact at t = 0 instead, and this test fails.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from conftest import needs_cc
from vangogh_codegen import Scenario, simulate

pytestmark = needs_cc

#: where -delta starts: positive, well inside GUARD_ZERO_ABS (1e-12) and above rounding of x (1e-16 m)
G0 = 5e-13


def guard_docs(L, mode):
    """The guards of ``mode`` in kernel order (their docs, from generated/kernels.json)."""
    import json
    from pathlib import Path

    index = json.loads((Path(__file__).resolve().parents[1] / "generated" / "kernels.json").read_text())
    return index["painting"][L.model][L.kind]["guards"][mode]


def guards(L, mode, y, P):
    from vangogh_codegen.runtime.library import c_library

    fn = getattr(c_library(), L.kernel("guards", mode))
    fn.argtypes = [ctypes.c_void_p] * 3
    g = np.empty(len(guard_docs(L, mode)))
    fn(np.ascontiguousarray(y).ctypes.data, np.ascontiguousarray(P).ctypes.data, g.ctypes.data)
    return g


def spring_state_on_the_contact_guard(scenario):
    """A state of s2's run in the spring mode (pressing in), with q moved along x onto delta = -G0."""
    from vangogh_codegen import load_dynamics

    r = simulate(scenario)
    s = r.series
    i = np.flatnonzero(np.asarray(r.phase_names()) == "spring")[5]
    L = scenario.layout
    y = np.array([s[n][i] for n in L.state_names])
    assert 0 < s["deformation"][i] < r.params["a"] and s["dx"][i] > 0.01  # in contact, pressing in
    dyn, p = load_dynamics(scenario.model, "c"), scenario.arm_parameters()
    iq = [L.state("q1"), L.state("q2")]
    target = r.params["x_c"] - r.params["L_b"] - G0  # delta = x - (x_c - L_b)
    for _ in range(4):  # Newton along A^T = the gradient of x(q)
        q = y[iq]
        A = dyn.A(q, p).ravel()
        y[iq] = q - A * (dyn.fk(q, p)[0] - target) / (A @ A)
    return y, r


def test_a_guard_crossing_downward_inside_a_mode_does_not_fire():
    from vangogh_codegen.runtime import hybrid_ctypes as hc
    from vangogh_codegen.runtime.library import c_library

    scenario = Scenario.preset("s2")
    L = scenario.layout
    P = np.ascontiguousarray(scenario.hybrid_parameters(), dtype=float)
    y0, ref = spring_state_on_the_contact_guard(scenario)
    spring = L.mode("spring")
    lost = guard_docs(L, "spring").index("contact lost: delta = 0")
    g = guards(L, "spring", y0, P)
    assert 0 < g[lost] <= 1e-12, g  # on the guard, on its firing side by less than GUARD_ZERO_ABS
    assert all(v < -1e-6 for k, v in enumerate(g) if k != lost), g  # every other guard far from 0

    fn = hc.bind(c_library(), f"{L.system}_run")
    options = dict(t_max=0.01, rtol=1e-7, atol=1e-12, dt_out=1e-3, event_tol=1e-12, max_steps=100_000)
    r = hc.run(fn, 0.0, y0, spring, P, options, len(L.states), len(L.observables), 1000, 100)
    assert r.status == hc.OK_TMAX, r.status_name
    # no event at all in these 10 ms: the contact is not lost, the snubber (delta = a) is not reached
    assert r.n_events == 0, list(zip(r.ev_t, r.ev_from, r.ev_to))
    assert np.all(r.mode == spring)
    # and the guard did cross downward: -delta went from +G0 to clearly negative
    ideform = L.observable_names.index("deformation")
    assert r.obs[0, ideform] == pytest.approx(-G0, abs=1e-15)
    assert r.obs[-1, ideform] > 1e-5
