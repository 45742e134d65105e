"""Shared fixtures: seeded random states and parameters, the backends that can run here, and the
independent oracles (a C compiler, Pinocchio, SciPy, SymPy) that the tests check the project against.

An oracle that is missing skips its tests on a developer's machine; with the environment variable
``CI`` set (to anything but "", "0" or "false") it fails them instead, so a CI machine that lost one
cannot pass by checking less. Every test that needs an oracle goes through :func:`require` (inside a
test or fixture) or the mark :func:`needs` (``needs_cc`` is ``needs("cc")``).
"""

from __future__ import annotations

import importlib
import os
import shutil

import numpy as np
import pytest

MODELS = ("point_mass", "centre_of_mass")
BACKENDS = ("sympy", "casadi", "c")
ARMS = [(m, n) for n in (2, 3) for m in MODELS]
#: the spatial RRR arm's token (vangogh_codegen.model.naming.SPATIAL): the arms the invariants run on
SPATIAL = "spatial3"
ALL_ARMS = [*ARMS, *((m, SPATIAL) for m in MODELS)]

IN_CI = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")
HAVE_CC = any(shutil.which(c) for c in ("cc", "gcc", "clang"))

#: oracle name -> what it is (in the message when it is missing); "cc" is a program, the rest modules
ORACLES = {
    "cc": "C compiler (cc, gcc or clang on PATH)",
    "pinocchio": "Pinocchio (the Python module pinocchio), the independent rigid-body library",
    "scipy": "SciPy (solve_ivp, the reference simulator's integrator)",
    "sympy": "SymPy (the reference simulator's own derivation)",
    "thesis": "the thesis's Tables 5.1 and 5.2 (tests/data/thesis_tables.txt, or $VANGOGH_THESIS_TXT), the "
              "report test's source of the thesis's numbers",
    "sphinx": "Sphinx (the 'docs' extra), which builds the API reference",
    "pandas": "pandas (the 'pandas' extra)",
    "casadi": "CasADi",
    "make": "make on PATH",
    "tmpfs": "a tmpfs mount (root), for a real full or read-only disk",
    "dask.distributed": "Dask distributed (the sweep's cluster scheduler, the 'distributed' extra)",
}


def oracle_missing(name: str) -> str | None:
    """Why the oracle ``name`` cannot be used here, or None when it can."""
    if name == "cc":
        return None if HAVE_CC else f"no {ORACLES['cc']}"
    if name == "make":
        return None if shutil.which("make") else f"no {ORACLES['make']}"
    if name == "tmpfs":
        return None if _can_mount_tmpfs() else f"no {ORACLES['tmpfs']}"
    if name == "thesis":
        from report_tables import thesis_text

        return None if thesis_text() is not None else f"no {ORACLES['thesis']}"
    try:
        importlib.import_module(name)
    except ImportError as exc:
        return f"no {ORACLES[name]}: {exc}"
    return None


_MOUNTS: list[bool] = []


def _can_mount_tmpfs() -> bool:
    """Whether this process may mount a tmpfs (tried once: root in a sandbox may still be refused)."""
    if not _MOUNTS:
        import subprocess
        import tempfile

        ok = False
        if hasattr(os, "geteuid") and os.geteuid() == 0 and shutil.which("mount"):
            d = tempfile.mkdtemp(prefix="vangogh-tmpfs-probe-")
            ok = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", d], capture_output=True).returncode == 0
            if ok:
                subprocess.run(["umount", d], capture_output=True)
            os.rmdir(d)
        _MOUNTS.append(ok)
    return _MOUNTS[0]


def require(name: str):
    """The oracle ``name`` (its module; None for "cc"), else skip the test, or fail it when ``CI`` is set."""
    reason = oracle_missing(name)
    if reason is not None:
        if IN_CI:
            pytest.fail(f"CI is set and an oracle is missing: {reason}", pytrace=False)
        pytest.skip(reason)
    return None if name in ("cc", "thesis", "make", "tmpfs") else importlib.import_module(name)


def needs(*names: str) -> pytest.MarkDecorator:
    """A mark: the test needs these oracles (checked by :func:`require` before it runs)."""
    unknown = set(names) - set(ORACLES)
    assert not unknown, f"unknown oracle(s) {sorted(unknown)}; known: {sorted(ORACLES)}"
    return pytest.mark.needs_oracle(*names)


needs_cc = needs("cc")


def pytest_configure(config):
    config.addinivalue_line("markers", "needs_oracle(*names): the test needs these oracles (tests/conftest.py)")


def pytest_runtest_setup(item):
    for mark in item.iter_markers("needs_oracle"):
        for name in mark.args:
            require(name)


def random_parameters(rng: np.random.Generator, links: int) -> np.ndarray:
    """Random positive parameters p = (L.., m.., I.., g0) of plausible size."""
    L = rng.uniform(0.2, 1.2, links)
    m = rng.uniform(0.3, 3.0, links)
    inertia = rng.uniform(0.005, 0.2, links)
    return np.concatenate([L, m, inertia, [rng.uniform(5.0, 12.0)]])


def random_spatial_parameters(rng: np.random.Generator) -> np.ndarray:
    """Random p = (L1, L2, m1, m2, I1, I2, Ix1, Ix2, Iy1, Iy2, I0, g0) of the spatial arm."""
    L, m, inertia = rng.uniform(0.2, 1.2, 2), rng.uniform(0.3, 3.0, 2), rng.uniform(0.005, 0.2, 2)
    axial, transverse, base = rng.uniform(0.0005, 0.02, 2), rng.uniform(0.005, 0.2, 2), rng.uniform(0.005, 0.1)
    return np.concatenate([L, m, inertia, axial, transverse, [base, rng.uniform(5.0, 12.0)]])


def joints(links) -> int:
    """The number of joints of an arm (a number of links, or SPATIAL: 3)."""
    return 3 if links == SPATIAL else links


def arm_dynamics(model: str, backend: str, links):
    """``load_dynamics`` of a planar arm (links 2, 3) or of the spatial one (SPATIAL)."""
    from vangogh_codegen import load_dynamics

    return load_dynamics(model, backend, kind=SPATIAL) if links == SPATIAL else load_dynamics(model, backend, links)


def random_states(seed: int, links, count: int = 10):
    """(q, dq, tau, p) tuples away from the singularity q2 = 0 (the spatial arm: away from its elbow's
    singularity and from the vertical axis, where its position Jacobian is singular too)."""
    rng = np.random.default_rng(seed)
    out = []
    n = joints(links)
    while len(out) < count:
        q = rng.uniform(-np.pi, np.pi, n)
        bent = q[2:] if links == SPATIAL else q[1:]
        bent[:] = np.sign(bent) * np.clip(np.abs(bent), 0.2, np.pi - 0.2)
        if links == SPATIAL:
            p = random_spatial_parameters(rng)
            if abs(p[0] * np.cos(q[1]) + p[1] * np.cos(q[1] + q[2])) < 0.1:  # the tip near the vertical axis
                continue
        else:
            p = random_parameters(rng, links)
        out.append((q, rng.uniform(-3, 3, n), rng.uniform(-5, 5, n), p))
    return out


def random_overrides(rng) -> dict:
    """Draws of seeded random scenario overrides across the thesis's ranges (``rng`` a ``random.Random``):
    key -> a function drawing its value, in a fixed order (the draws follow it)."""
    return {
        "canvas.eta": lambda: round(rng.uniform(0.1, 0.6), 3),
        "canvas.mu": lambda: round(rng.uniform(0.1, 0.6), 3),
        "brush.type": lambda: rng.choice(["hard", "medium", "soft"]),
        "brush.size": lambda: rng.choice(["long", "medium", "short"]),
        "robot.tau1": lambda: round(rng.uniform(1, 5), 2),
        "robot.tau2": lambda: round(rng.uniform(1, 5), 2),
        "robot.damping": lambda: round(rng.uniform(0.5, 1), 2),
        "brush.k2": lambda: round(rng.uniform(0.2, 0.8), 2),
        "robot.q1": lambda: round(rng.uniform(-100, -60), 1),
    }


def backend_param(backend: str):
    marks = [needs_cc] if backend == "c" else []
    return pytest.param(backend, marks=marks, id=backend)


ALL_BACKENDS = [backend_param(b) for b in BACKENDS]
