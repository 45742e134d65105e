"""``load_dynamics``: the arm's kernels behind one NumPy interface, whichever backend computes them.

    dyn = load_dynamics("centre_of_mass", "c")        # or "casadi", "sympy"; links=2 or 3
    p = quanser_parameters()                           # Table 4.5
    dyn.M(q, p), dyn.c(q, dq, p), dyn.g(q, p), dyn.J(q, p), dyn.Jdot(q, dq, p),
    dyn.A(q, p), dyn.Adot(q, dq, p), dyn.fk(q, p)      # and every other kernel by its name:
    dyn.forward_dynamics(q, dq, tau, p), dyn.lagrange_multiplier(q, dq, tau, p), ...

Column-vector kernels (c, g, fk, forward_dynamics, ...) return 1-D arrays, matrices 2-D arrays
(A is 1 x n). The kernel list is generated/kernels.json (from symbolic/kernels.py); ``dir(dyn)`` lists
it. Every backend also takes a batch: arguments with a leading axis of N points (``q`` of shape
(N, n); the others one point, shared, or N points too) give N results stacked on a leading axis
(``dyn.M(np.zeros((5, 2)), p)`` has shape (5, 2, 2)).

CasADi: the "casadi" backend's kernels also take SX, MX or DM arguments and then return the same
symbolic type (composable, differentiable); ``dyn.function("M")`` is the ``casadi.Function`` itself
(``compiled=True``: ``casadi.external`` over CasADi's C with its derivatives; ``False``: the saved SX
function) and ``painting_functions(model)`` the painting automaton's flows, guards, observables,
projections and resets.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

from ..model import naming
from ..model.layout import arm_parameters
from ..model.naming import ARM_KINDS, DEFAULT_KIND, MODELS
from .index import arm_entry, painting_entry
from .library import c_kernels_ffi, casadi_function, python_extension

BACKENDS = ("sympy", "casadi", "c")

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


class Dynamics:
    """The kernels of one arm (model, links) through one backend."""

    def __init__(self, model: str, backend: str, links: naming.Arm = 2):
        model, backend = _checked_choice("model", model, MODELS), _checked_choice("backend", backend, BACKENDS)
        links = links if links == naming.SPATIAL else _checked_links(links)
        self.model, self.backend, self.links = model, backend, links
        self.kind = next(k for k in naming.ARM_KINDS if naming.kind_arm(k) == links)
        self.prefix = naming.arm_prefix(model, links)
        entry = arm_entry(model, links)
        self.unit = entry["unit"]
        self.kernels: dict[str, dict] = entry["kernels"]
        self.quantities = tuple(name[len(self.prefix) + 1 :] for name in self.kernels)
        joints = naming.arm_joints(links)
        self._lens = {"q": joints, "dq": joints, "tau": joints, "p": len(arm_parameters(links))}
        self._fns: dict[str, Callable] = {}

    def __repr__(self) -> str:
        arm = f"kind={self.kind!r}" if self.links == naming.SPATIAL else f"links={self.links}"
        return f"Dynamics(model={self.model!r}, backend={self.backend!r}, {arm})"

    def __dir__(self):
        aliases = [a for a, q in ALIASES.items() if q in self.quantities]
        return sorted({*super().__dir__(), *self.quantities, *aliases})

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in arm_parameters(self.links))

    def __getattr__(self, attr: str):
        quantity = ALIASES.get(attr, attr)
        if attr.startswith("_") or quantity not in self.quantities:
            raise AttributeError(self._unknown(attr))
        fn = self._fns.get(quantity)
        if fn is None:
            fn = self._fns[quantity] = self._make(quantity)
        setattr(self, attr, fn)  # later look-ups skip __getattr__
        return fn

    def _unknown(self, name: str) -> str:
        return f"{type(self).__name__} has no kernel {name!r}; kernels: {', '.join(self.quantities)}"

    def function(self, name: str, compiled: bool = True):
        """The kernel ``name`` (a short name such as "M", a quantity such as "mass_matrix", or the
        kernel's full name "com2_mass_matrix") as a ``casadi.Function`` (inputs named as in
        kernels.json, one output ``out``), whatever this object's backend. ``compiled``: the
        ``casadi.external`` of CasADi's compiled C, which carries the first and second derivatives
        (falls back to the SX function where no C compiler exists); ``False``: the saved SX function."""
        quantity = ALIASES.get(name, name)
        if quantity.startswith(f"{self.prefix}_"):
            quantity = quantity[len(self.prefix) + 1 :]
        if quantity not in self.quantities:
            raise ValueError(self._unknown(name))
        return casadi_function(naming.arm_kernel(self.model, self.links, quantity), compiled)

    # --- one callable per kernel ------------------------------------------------------------------
    def _make(self, quantity: str) -> Callable:
        name = naming.arm_kernel(self.model, self.links, quantity)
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
            call = _cffi_call(ffi, getattr(lib, f"{name}_checked"), quantity, args, shape)
        call.__doc__ = self.kernels[name]["doc"]
        return call

    def _checked_numpy(self, name, quantity, args, shape, evaluate):
        def call(*values):
            batch = _batch_size(values, quantity, args)
            if batch is not None:
                return _batched(call, values, args, batch, shape, quantity)
            arrs = _arrays(values, quantity, args)
            for i, arr in enumerate(arrs, 1):
                if not np.all(np.isfinite(arr)):
                    raise _non_finite(quantity, args, arrs, i)
            return np.asarray(evaluate(arrs), dtype=np.float64).reshape(shape)

        call.__doc__ = self.kernels[name]["doc"]
        return call

    def _casadi_kernel(self, name, quantity, args, shape):
        import casadi as ca

        f = casadi_function(name)
        numeric = self._checked_numpy(name, quantity, args, shape, lambda arrs: f(*arrs).full())
        symbolic = (ca.SX, ca.MX, ca.DM)

        def call(*values):
            if any(isinstance(v, symbolic) for v in values):  # SX/MX/DM in -> the same type out
                if len(values) != len(args):
                    return numeric(*values)  # the TypeError naming the arguments
                return f(*(v if isinstance(v, symbolic) else _array(v, quantity, a)
                           for v, (a, _) in zip(values, args)))
            return numeric(*values)

        call.__doc__ = numeric.__doc__
        return call

    def _sympy_kernel(self, name, quantity, args, shape):
        f = _lambdified(self.model, self.links, quantity)
        return self._checked_numpy(name, quantity, args, shape, lambda arrs: f(*arrs))


def _batch_size(values, quantity: str, args) -> int | None:
    """N when some argument holds N points (shape (N, n) for an argument of n values), else None;
    batched arguments must agree on N."""
    if len(values) != len(args):
        return None
    sizes = {}
    for v, (name, n) in zip(values, args):
        shape = np.shape(v)
        if len(shape) == 2 and shape[1] == n:
            sizes[name] = shape[0]
    if not sizes:
        return None
    if len(set(sizes.values())) > 1:
        given = ", ".join(f"{k} has {v}" for k, v in sizes.items())
        raise ValueError(f"{quantity}: the batched arguments hold different numbers of points ({given})")
    return next(iter(sizes.values()))


def _batched(call, values, args, batch: int, shape, quantity: str = "") -> np.ndarray:
    """``call`` on each of the ``batch`` points, stacked on a leading axis (one-point arguments shared)."""
    rows = [_array(v, quantity, name) for v, (name, _) in zip(values, args)]
    each = [r.ndim == 2 and r.shape[1] == n for r, (_, n) in zip(rows, args)]
    out = np.empty((batch, *shape))
    for i in range(batch):
        out[i] = call(*[r[i] if b else r for r, b in zip(rows, each)])
    return out


#: dtype kinds converted to float64 exactly enough: floats of any width and byte order, integers
_NUMERIC_KINDS = frozenset("fiu")
_KIND_NAMES = {"b": "bool", "c": "complex", "O": "object", "U": "string", "S": "bytes", "V": "structured",
               "M": "datetime", "m": "timedelta"}


def _array(v, quantity: str, name: str) -> np.ndarray:
    """One argument as a native float64 C array: floats of any width, byte order or strides and
    integers are converted; bool, complex, object (None), string and other arrays are refused."""
    if v is None:
        raise ValueError(f"{quantity}: argument {name} is None, not an array of numbers")
    a = np.asarray(v)
    if a.dtype.kind not in _NUMERIC_KINDS:
        kind = _KIND_NAMES.get(a.dtype.kind, str(a.dtype))
        raise ValueError(f"{quantity}: argument {name} holds {kind} values (dtype {a.dtype}): "
                        "give real numbers (float or int)")
    return np.ascontiguousarray(a, dtype=np.float64)  # native byte order, contiguous, float64


def _arrays(values, quantity: str, args) -> list[np.ndarray]:
    """Check the number, types and shapes of a kernel's arguments; return them as float64 C arrays."""
    if len(values) != len(args):
        names = ", ".join(a for a, _ in args)
        raise TypeError(f"{quantity}({names}) takes {len(args)} arguments, got {len(values)}")
    arrs = []
    for v, (name, n) in zip(values, args):
        a = _array(v, quantity, name)
        if a.shape != (n,):
            raise ValueError(f"{quantity}: argument {name} must have shape ({n},), got {a.shape}")
        arrs.append(a)
    return arrs


def _non_finite(quantity: str, args, arrs, bad: int) -> ValueError:
    return ValueError(f"{quantity}: argument {args[bad - 1][0]} holds a non-finite value: {arrs[bad - 1]}")


def _extension_call(fn, quantity: str, args, shape):
    """The 'c' backend through the generated CPython extension: the C function returns the output
    array for float64 C-contiguous arrays of the right shapes, None for anything else (then the
    arguments are converted, checked and passed again, or looped over as a batch), or the 1-based
    index of a non-finite one."""
    nd = np.ndarray

    def call(*values):
        r = fn(*values)
        if r.__class__ is nd:
            return r
        batch = _batch_size(values, quantity, args)
        if batch is not None:
            return _batched(call, values, args, batch, shape, quantity)
        arrs = _arrays(values, quantity, args)
        r = fn(*arrs)
        if r.__class__ is nd:
            return r
        raise _non_finite(quantity, args, arrs, r)

    return call


def _cffi_call(ffi, cfn, quantity: str, args, shape):
    """The 'c' backend through cffi, where the extension cannot be built (no Python headers);
    finiteness is checked inside C (the ``_checked`` entry points)."""
    fb = ffi.from_buffer

    def call(*values):
        batch = _batch_size(values, quantity, args)
        if batch is not None:
            return _batched(call, values, args, batch, shape, quantity)
        arrs = _arrays(values, quantity, args)
        out = np.empty(shape)
        bad = cfn(*[fb(a) for a in arrs], fb(out))
        if bad:
            raise _non_finite(quantity, args, arrs, bad)
        return out

    return call


@cache
def _lambdified(model: str, links: naming.Arm, quantity: str):
    import sympy as sp

    from ..symbolic.kernels import arm_kernels

    kernel = {k.name: k for k in arm_kernels(model, links)}[naming.arm_kernel(model, links, quantity)]
    arrays = [sp.Matrix(a.symbols) for a in kernel.inputs]
    return sp.lambdify(arrays, kernel.output, modules="numpy", cse=True)


@cache
def painting_functions(model: str = "centre_of_mass", kind: str = DEFAULT_KIND) -> dict:
    """The painting automaton of ``model`` on arm kind ``kind`` as CasADi SX Functions, name -> Function:
    ``com2_painting_flow_<mode>``, ``_guards_<mode>``, ``_flow_guards_<mode>``, ``_observe_<mode>``,
    ``_project_<mode>`` and ``_reset_<name>``, each ``(y, p) -> out`` with the state, parameter and
    observable order of the painting layout (``model/layout.py``, kept in generated/kernels.json), the
    same numbers as the C kernels of the same names."""
    _checked_choice("model", model, MODELS)
    _checked_choice("kind", kind, tuple(ARM_KINDS))
    names = painting_entry(model, kind)["kernels"]
    return {name: casadi_function(name, compiled=False) for name in names}


def load_dynamics(model: str = "centre_of_mass", backend: str = "c", links: int = 2, *,
                  kind: str | None = None) -> Dynamics:
    """The arm's kernels for ``model`` in {"point_mass", "centre_of_mass"} through ``backend`` in
    {"sympy", "casadi", "c"}; ``links`` 2 (the thesis's arm) or 3, an integer (a Python or NumPy
    int; 2.0, "2" or True are refused with a ValueError). ``kind`` names the arm instead: "planar2",
    "planar3" or "spatial3" (the spatial RRR arm: a base joint about the vertical, then the 2-link arm;
    p = (L1, L2, m1, m2, I1, I2, Ix1, Ix2, Iy1, Iy2, I0, g0), fk the tip's (x, y, z))."""
    model, backend, links = _checked_choice("model", model, MODELS), _checked_choice("backend", backend, BACKENDS), \
        _checked_links(links)
    if kind is not None:
        arm = naming.kind_arm(_checked_choice("kind", kind, tuple(naming.ARM_KINDS)))
        if links != 2 and arm != links:
            raise ValueError(f"links = {links} and kind = {kind!r} disagree: give one of them")
        return _load_dynamics(model, backend, arm)
    return _load_dynamics(model, backend, links)


@cache
def _load_dynamics(model: str, backend: str, links: naming.Arm) -> Dynamics:
    return Dynamics(model, backend, links)


def _checked_choice(what: str, value, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{what} = {value!r:.80} is not known: choose one of {', '.join(choices)}")
    return value


def _checked_links(links) -> int:
    """``links`` as an int: a Python or NumPy integer 2 or 3 (not a bool, a float or a string)."""
    if isinstance(links, (bool, np.bool_)) or not isinstance(links, (int, np.integer)):
        raise ValueError(f"links = {links!r:.80} is not available: give the integer 2 or 3 "
                         f"(the generated arms), not a {type(links).__name__}")
    if links not in (2, 3):
        raise ValueError(f"links = {links!r} is not available: the generated arms have 2 or 3 links")
    return int(links)
