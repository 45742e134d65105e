"""The independent reference simulator (``benchmarks/reference/reference_sim.py``) and ``simulate()`` on one
scenario, side by side: the reference gets the scenario's SI parameters and initial state mapped by name."""

from __future__ import annotations

import importlib
import sys
import warnings
from pathlib import Path

import numpy as np

BENCH_DIR = Path(__file__).resolve().parents[1] / "benchmarks"


def module(name: str, folder: Path):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    return importlib.import_module(name)


def bench_and_reference():
    """(``bench``: its output map and tolerances, ``reference_sim``)."""
    return module("bench", BENCH_DIR), module("reference_sim", BENCH_DIR / "reference")


def run_both(sc):
    """(the runtime's result, the reference's outputs) of scenario ``sc``."""
    from vangogh_codegen import simulate
    from vangogh_codegen.model import painting_layout

    _, ref = bench_and_reference()
    lay = painting_layout(sc.model)
    P, y0 = np.asarray(sc.hybrid_parameters(), float), np.asarray(sc.initial_state(), float)
    P_ref = np.array([P[lay.parameter(n)] for n in ref.P_NAMES])
    y0_ref = np.array([y0[lay.state(n)] for n in ref.Y_NAMES])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = ref.simulate_reference(P_ref, y0_ref, t_max=sc.sim.t_max, link_model=sc.model)
    return simulate(sc, check=False), want
