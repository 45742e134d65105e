"""``load_dynamics``: the arm's kernels behind one NumPy interface, whichever backend computes them.

    dyn = load_dynamics("centre_of_mass", "c")        # or "casadi", "sympy"; links=2 or 3
    p = quanser_parameters()                           # Table 4.5
    dyn.M(q, p), dyn.c(q, dq, p), dyn.g(q, p), dyn.J(q, p), dyn.Jdot(q, dq, p),
    dyn.A(q, p), dyn.Adot(q, dq, p), dyn.fk(q, p)      # and every other kernel by its name:
    dyn.forward_dynamics(q, dq, tau, p), dyn.lagrange_multiplier(q, dq, tau, p), ...

Column-vector kernels (c, g, fk, forward_dynamics, ...) return 1-D arrays, matrices 2-D arrays
(A is 1 x n). The kernel list is generated/kernels.json (from symbolic/kernels.py).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

from .library import c_kernels_ffi, casadi_function, kernel_index, python_extension

BACKENDS = ("sympy", "casadi", "c")
MODELS = ("point_mass", "centre_of_mass")
MODEL_PREFIX = {"point_mass": "pm", "centre_of_mass": "com"}

#: short names of the thesis's symbols -> kernel quantity
ALIASES = {
    "M": "mass_matrix",
    "C": "coriolis_matrix",
    "c": "coriolis",
    "g": "gravity",
    "fk": "forward_kinematics",
    "J": "jacobian",
    "Jdot": "jacobian_dot",
    "A": "constraint_jacobian",
    "Adot": "constraint_jacobian_dot",
}

QUANSER = {"L": (0.343, 0.267), "m": (1.51, 0.873), "I": (0.0392, 0.00808)}
GENERIC = {"L": (1.0, 1.0), "m": (1.0, 1.0), "I": (0.0, 0.0)}


def quanser_parameters(g0: float = 9.81) -> np.ndarray:
    """p = (L1, L2, m1, m2, I1, I2, g0) of the Quanser 2-DOF serial link (thesis Table 4.5), SI."""
    return np.array([*QUANSER["L"], *QUANSER["m"], *QUANSER["I"], g0])


def generic_parameters(g0: float = 9.81) -> np.ndarray:
    """p of the thesis's 'generic robot' (Table 4.5): unit links and masses, no inertia."""
    return np.array([*GENERIC["L"], *GENERIC["m"], *GENERIC["I"], g0])


def _check(name: str, value, length: int, quantity: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (length,):
        raise ValueError(f"{quantity}: argument {name} must have shape ({length},), got {arr.shape}")
    return arr


class Dynamics:
    """The kernels of one arm (model, links) through one backend."""

    def __init__(self, model: str, backend: str, links: int = 2):
        if model not in MODELS:
            raise ValueError(f"model = {model!r} is not known: choose one of {', '.join(MODELS)}")
        if backend not in BACKENDS:
            raise ValueError(f"backend = {backend!r} is not known: choose one of {', '.join(BACKENDS)}")
        if links not in (2, 3):
            raise ValueError(f"links = {links!r} is not available: the generated arms have 2 or 3 links")
        self.model, self.backend, self.links = model, backend, links
        self.prefix = f"{MODEL_PREFIX[model]}{links}"
        self.unit = f"vangogh_{self.prefix}"
        self.kernels: dict[str, dict] = kernel_index()["arms"][self.unit]
        self.quantities = tuple(name[len(self.prefix) + 1 :] for name in self.kernels)
        self._lens = {"q": links, "dq": links, "tau": links, "p": 3 * links + 1}
        self._fns: dict[str, Callable] = {}

    def __repr__(self) -> str:
        return f"Dynamics(model={self.model!r}, backend={self.backend!r}, links={self.links})"

    @property
    def parameter_names(self) -> tuple[str, ...]:
        n = self.links
        return (*(f"L{i}" for i in range(1, n + 1)), *(f"m{i}" for i in range(1, n + 1)),
                *(f"I{i}" for i in range(1, n + 1)), "g0")  # fmt: skip

    def __getattr__(self, attr: str):
        quantity = ALIASES.get(attr, attr)
        if attr.startswith("_") or quantity not in self.quantities:
            raise AttributeError(f"{type(self).__name__} has no kernel {attr!r}; kernels: {', '.join(self.quantities)}")
        fn = self._fns.get(quantity)
        if fn is None:
            fn = self._fns[quantity] = self._make(quantity)
        setattr(self, attr, fn)  # later look-ups skip __getattr__
        return fn

    # --- one callable per kernel ------------------------------------------------------------------
    def _make(self, quantity: str) -> Callable:
        name = f"{self.prefix}_{quantity}"
        meta = self.kernels[name]
        args = [(a, self._lens[a]) for a, _ in meta["inputs"]]
        rows, cols = meta["shape"]
        shape = (rows,) if cols == 1 else (rows, cols)
        raw = {"c": self._c_kernel, "casadi": self._casadi_kernel, "sympy": self._sympy_kernel}[self.backend]
        return raw(name, quantity, args, shape)

    def _c_kernel(self, name, quantity, args, shape):
        ext = python_extension()
        if ext is not None:
            call = _extension_call(getattr(ext, name), quantity, args, shape)
        else:
            ffi, lib = c_kernels_ffi()
            call = _fast_c_call(ffi, getattr(lib, f"{name}_checked"), quantity, args, shape)
        call.__doc__ = self.kernels[name]["doc"]
        return call

    def _checked_numpy(self, name, quantity, args, shape, evaluate):
        names = [a for a, _ in args]

        def call(*values):
            if len(values) != len(args):
                raise TypeError(f"{quantity}({', '.join(names)}) takes {len(args)} arguments, got {len(values)}")
            arrs = [_check(a, v, n, quantity) for (a, n), v in zip(args, values)]
            for a, arr in zip(names, arrs):
                if not np.all(np.isfinite(arr)):
                    raise ValueError(f"{quantity}: argument {a} holds a non-finite value: {arr}")
            return np.asarray(evaluate(arrs), dtype=np.float64).reshape(shape)

        call.__doc__ = self.kernels[name]["doc"]
        return call

    def _casadi_kernel(self, name, quantity, args, shape):
        f = casadi_function(name)
        return self._checked_numpy(name, quantity, args, shape, lambda arrs: f(*arrs).full())

    def _sympy_kernel(self, name, quantity, args, shape):
        f = _lambdified(self.model, self.links, quantity)
        return self._checked_numpy(name, quantity, args, shape, lambda arrs: f(*arrs))


def _extension_call(fn, quantity: str, args, shape):
    """The 'c' backend through the generated CPython extension: the C function returns the output
    array for float64 C-contiguous arrays of the right shapes, None for anything else (then the
    arguments are converted, checked and passed again), or the 1-based index of a non-finite one."""
    names = [a for a, _ in args]
    shapes = [(n,) for _, n in args]
    nd = np.ndarray

    def slow(values):
        if len(values) != len(shapes):
            raise TypeError(f"{quantity}({', '.join(names)}) takes {len(names)} arguments, got {len(values)}")
        arrs = []
        for v, s, n in zip(values, shapes, names):
            a = np.ascontiguousarray(v, dtype=np.float64)
            if a.shape != s:
                raise ValueError(f"{quantity}: argument {n} must have shape {s}, got {a.shape}")
            arrs.append(a)
        r = fn(*arrs)
        if r.__class__ is nd:
            return r
        raise ValueError(f"{quantity}: argument {names[r - 1]} holds a non-finite value: {arrs[r - 1]}")

    def call(*values):
        r = fn(*values)
        if r.__class__ is nd:
            return r
        return slow(values)

    return call


def _fast_c_call(ffi, cfn, quantity: str, args, shape):
    """The 'c' backend's hot path: one specialised closure per arity, so that a call with float64
    arrays of the right shape costs little more than the cffi call itself. Anything else (lists,
    other dtypes, non-contiguous views) takes the slow path, which converts and checks; finiteness is
    checked inside C (the ``_checked`` entry points)."""
    names = [a for a, _ in args]
    shapes = [(n,) for _, n in args]
    fb, empty, nd, f8 = ffi.from_buffer, np.empty, np.ndarray, np.dtype(np.float64)

    def prep(values):
        if len(values) != len(shapes):
            raise TypeError(f"{quantity}({', '.join(names)}) takes {len(names)} arguments, got {len(values)}")
        arrs = []
        for v, s, n in zip(values, shapes, names):
            a = np.ascontiguousarray(v, dtype=np.float64)
            if a.shape != s:
                raise ValueError(f"{quantity}: argument {n} must have shape {s}, got {a.shape}")
            arrs.append(a)
        return arrs

    def run(arrs):
        out = empty(shape)
        bad = cfn(*[fb(a) for a in arrs], fb(out))
        if bad:
            raise ValueError(f"{quantity}: argument {names[bad - 1]} holds a non-finite value: {arrs[bad - 1]}")
        return out

    def ok(a, s):
        return a.__class__ is nd and a.dtype is f8 and a.shape == s and a.flags.c_contiguous

    if len(shapes) == 2:
        s0, s1 = shapes

        def call(a0, a1):
            if a0.__class__ is nd and a1.__class__ is nd and a0.dtype is f8 and a1.dtype is f8 \
                    and a0.shape == s0 and a1.shape == s1:
                out = empty(shape)
                try:
                    if not cfn(fb(a0), fb(a1), fb(out)):
                        return out
                except (TypeError, ValueError):  # non-contiguous views
                    pass
            return run(prep((a0, a1)))

    elif len(shapes) == 3:
        s0, s1, s2 = shapes

        def call(a0, a1, a2):
            if a0.__class__ is nd and a1.__class__ is nd and a2.__class__ is nd and a0.dtype is f8 \
                    and a1.dtype is f8 and a2.dtype is f8 and a0.shape == s0 and a1.shape == s1 and a2.shape == s2:
                out = empty(shape)
                try:
                    if not cfn(fb(a0), fb(a1), fb(a2), fb(out)):
                        return out
                except (TypeError, ValueError):
                    pass
            return run(prep((a0, a1, a2)))

    else:

        def call(*values):
            if len(values) == len(shapes) and all(ok(v, s) for v, s in zip(values, shapes)):
                return run(list(values))
            return run(prep(values))

    return call


@cache
def _lambdified(model: str, links: int, quantity: str):
    import sympy as sp

    from ..symbolic.kernels import arm_kernels, arm_prefix

    kernel = {k.name: k for k in arm_kernels(model, links)}[f"{arm_prefix(model, links)}_{quantity}"]
    arrays = [sp.Matrix(a.symbols) for a in kernel.inputs]
    return sp.lambdify(arrays, kernel.output, modules="numpy", cse=True)


@cache
def load_dynamics(model: str = "centre_of_mass", backend: str = "c", links: int = 2) -> Dynamics:
    """The arm's kernels for ``model`` in {"point_mass", "centre_of_mass"} through ``backend`` in
    {"sympy", "casadi", "c"}; ``links`` 2 (the thesis's arm) or 3."""
    return Dynamics(model, backend, links)
