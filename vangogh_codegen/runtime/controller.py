"""The standalone C controller library (``generated/controller/<arm>/vgc.c``) from Python, through ctypes.

``Controller(scenario)`` compiles the library of the scenario's painting model (cached by content
hash, like the simulator's), fills ``vgc_params`` from the scenario's SI values (each field by its
layout or controller key) and runs ``vgc_init``; ``step(q, t)`` is one period. The ctypes structs are
built from ``model/controller.py``, the declaration the C structs are generated from, and checked
against the library's ``vgc_abi`` at load. ``sil_library(model)`` is the same library with the
software-in-the-loop adaptor (``runtime/c/sil/vgc_sil.c``) compiled in.
"""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..model import controller as C
from ..model import naming
from ..model.layout import PaintingLayout, painting_layout
from ..paths import generated_dir
from .build import RUNTIME_C_DIR, build_shared_library, load_built
from .errors import BuildError, VangoghError
from .hybrid_ctypes import check_structures, library_abi

CONTROLLER_LIBRARY = "vangogh_controller"
SIL_LIBRARY = "vangogh_sil"
#: the software-in-the-loop adaptor (a hook of the hybrid integrator), compiled with the library
SIL_SOURCE = RUNTIME_C_DIR / "sil" / "vgc_sil.c"
_CTYPES = {"double": ctypes.c_double, "int": ctypes.c_int, "long": ctypes.c_long}
STATUS: dict[str, int] = {s.name: s.code for s in C.STATUS}
STATUS_TEXT: dict[int, str] = {s.code: s.doc for s in C.STATUS}


class ControllerError(VangoghError):
    """The controller library refused its parameters or an input (the message names it)."""


def controller_source(model: str) -> Path:
    """``generated/controller/<arm>/vgc.c`` of painting model ``model``."""
    L = painting_layout(model)
    return generated_dir() / "controller" / naming.controller_dir(model, L.kind) / "vgc.c"


def _structure(cname: str, fields: list[tuple[str, Any]]) -> type[ctypes.Structure]:
    return type(cname, (ctypes.Structure,), {"_fields_": fields, "_c_name_": cname})


@cache
def structures(model: str) -> tuple[type[ctypes.Structure], type[ctypes.Structure]]:
    """(vgc_params, vgc_state) as ctypes Structures, from model/controller.py and the layout."""
    L = painting_layout(model)
    sizes = C.sizes(L)
    params = _structure("vgc_params", [(p.name, ctypes.c_double) for p in C.params_fields(L)])
    state = []
    for f in C.STATE_FIELDS:
        n = f.length if isinstance(f.length, int) else sizes[f.length]
        t = _CTYPES[f.ctype]
        state.append((f.name, t * n if isinstance(f.length, str) or n > 1 else t))
    return params, _structure("vgc_state", state)


def _checked(lib: ctypes.CDLL, model: str) -> ctypes.CDLL:
    params, state = structures(model)
    abi = library_abi(lib, "vgc_abi")
    check_structures(abi, (params, state))
    L = painting_layout(model)
    constants = {**{f"VGC_{k.upper()}": v for k, v in C.sizes(L).items()}, **STATUS,
                 "VGC_N_MODES": len(L.modes), "VGC_N_PARAMS": len(C.params_fields(L)),
                 **{f"VGC_TERMINAL_{t.name.upper()}": t.code for t in L.terminals}}
    for name, value in constants.items():
        if abi.get(name, (None,))[0] != value:
            raise BuildError(f"ABI mismatch in {name}: model/controller.py has {value}, the controller "
                             f"library {abi.get(name, ('nothing',))[0]} (run `make generate`)")
    P, S = ctypes.POINTER(params), ctypes.POINTER(state)
    dbl = ctypes.POINTER(ctypes.c_double)
    lib.vgc_init.argtypes, lib.vgc_init.restype = [S, P], ctypes.c_int
    lib.vgc_step.argtypes, lib.vgc_step.restype = [S, dbl, ctypes.c_double, dbl], ctypes.c_int
    lib.vgc_param_name.argtypes, lib.vgc_param_name.restype = [ctypes.c_int], ctypes.c_char_p
    lib.vgc_param_rule.argtypes, lib.vgc_param_rule.restype = [ctypes.c_int], ctypes.c_char_p
    return lib


def _load(name: str, sources: list[Path], model: str) -> ctypes.CDLL:
    def build(rebuild: bool = False) -> Path:
        return build_shared_library(name, sources, rebuild=rebuild)

    lib = load_built(build(), lambda: build(True), lambda path: ctypes.CDLL(str(path)), f"the {name} library")
    return _checked(lib, model)


@cache
def controller_library(model: str) -> ctypes.CDLL:
    """The controller library of painting model ``model``, compiled (cached) and ABI-checked."""
    return _load(f"{CONTROLLER_LIBRARY}_{naming.controller_dir(model)}", [controller_source(model)], model)


@cache
def sil_library(model: str) -> ctypes.CDLL:
    """The controller library with the software-in-the-loop adaptor (``vgc_sil_*``) compiled in."""
    lib = _load(f"{SIL_LIBRARY}_{naming.controller_dir(model)}", [controller_source(model), SIL_SOURCE], model)
    return lib


def params_values(layout: PaintingLayout, values_si: Mapping[str, Any]) -> list[float]:
    """The ``vgc_params`` fields' SI values from a scenario's SI values: the layout's by their keys (as
    P is packed), the controller's by theirs."""
    return [*layout.pack_parameters(values_si), *(p.pack(values_si) for p in C.CONTROLLER_PARAMETERS)]


def make_params(model: str, values: list[float]):
    params_t, _ = structures(model)
    return params_t(*values)


def init_error(lib: ctypes.CDLL, model: str, state, code: int) -> str:
    """The one-line message of a refused ``vgc_init``."""
    i = int(state.bad_param)
    if i < 0:
        return f"the controller refused its parameters ({STATUS_TEXT.get(code, code)})"
    name, rule = lib.vgc_param_name(i).decode(), lib.vgc_param_rule(i).decode()
    fields = C.params_fields(painting_layout(model))
    key = fields[i].key if i < len(fields) else ""
    what = f"{name} [{key}]" if key else name
    extra = ""
    if code == STATUS["VGC_ERR_RATE"]:
        extra = (f"; below {C.RATE_MIN_HZ:g} Hz the sampled deformation-rate loop (def_kp h / m_x) and the "
                 "observer cannot follow the brush (docs/CONTROLLER.md)")
    return f"controller parameter {what} must be {rule}{extra}"


class Controller:
    """One instance of the C controller (its state owned here), for tests and tools: ``step(q, t)``."""

    def __init__(self, model: str, values: list[float], *, sil: bool = False):
        self.model = model
        self.layout = painting_layout(model)
        self.lib = sil_library(model) if sil else controller_library(model)
        params_t, state_t = structures(model)
        self.params = params_t(*values)
        self.state = state_t()
        code = self.lib.vgc_init(ctypes.byref(self.state), ctypes.byref(self.params))
        if code != STATUS["VGC_OK"]:
            raise ControllerError(init_error(self.lib, model, self.state, code))
        self._tau = (ctypes.c_double * self.layout.links)()
        self._q = (ctypes.c_double * self.layout.links)()

    @classmethod
    def from_scenario(cls, scenario, **kw) -> "Controller":
        return cls(scenario.model, params_values(scenario.layout, scenario.values_si()), **kw)

    def step(self, q, t: float) -> tuple[int, np.ndarray]:
        """(status, tau) of one period at measured angles ``q`` (rad) and time ``t`` (s)."""
        for i, v in enumerate(q):
            self._q[i] = float(v)
        code = self.lib.vgc_step(ctypes.byref(self.state), self._q, float(t), self._tau)
        return int(code), np.array(self._tau[:])

    @property
    def estimate(self) -> dict[str, float]:
        """The estimated state by the layout's names."""
        return dict(zip(self.layout.state_names, self.state.y[:]))

    @property
    def period(self) -> float:
        return float(self.state.h)

