"""Shared fixtures: seeded random states and parameters, the backends that can run here."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

MODELS = ("point_mass", "centre_of_mass")
BACKENDS = ("sympy", "casadi", "c")
ARMS = [(m, n) for n in (2, 3) for m in MODELS]

HAVE_CC = any(shutil.which(c) for c in ("cc", "gcc", "clang"))
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler on this machine")


def random_parameters(rng: np.random.Generator, links: int) -> np.ndarray:
    """Random positive parameters p = (L.., m.., I.., g0) of plausible size."""
    L = rng.uniform(0.2, 1.2, links)
    m = rng.uniform(0.3, 3.0, links)
    inertia = rng.uniform(0.005, 0.2, links)
    return np.concatenate([L, m, inertia, [rng.uniform(5.0, 12.0)]])


def random_states(seed: int, links: int, count: int = 10):
    """(q, dq, tau, p) tuples away from the singularity q2 = 0."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, links)
        q[1:] = np.sign(q[1:]) * np.clip(np.abs(q[1:]), 0.2, np.pi - 0.2)
        out.append((q, rng.uniform(-3, 3, links), rng.uniform(-5, 5, links), random_parameters(rng, links)))
    return out


def backend_param(backend: str):
    marks = [needs_cc] if backend == "c" else []
    return pytest.param(backend, marks=marks, id=backend)


ALL_BACKENDS = [backend_param(b) for b in BACKENDS]
