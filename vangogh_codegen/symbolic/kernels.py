"""The list of kernels: every function the emitters print, with its inputs, output and doc.

Adding an arm kernel is one entry in ``ARM_QUANTITIES``; the painting automaton's kernels come from
its mode table (``painting_kernels``), and ``painting_system`` is the automaton as the C backend prints
it (modes, guards with their targets and resets, projections), every name built once by
``model/naming.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import sympy as sp

from ..model import naming
from ..model.naming import MODELS, SPATIAL, Arm
from .arm import PlanarArm
from .manipulator import Manipulator
from .painting import PaintingModel
from .painting_tilted import TiltedPaintingModel
from .two_axis import TwoAxisPainting


@dataclass(frozen=True)
class Arg:
    """One pointer argument of a kernel: a name and the symbols it carries, in order."""

    name: str
    symbols: tuple[sp.Symbol, ...]
    doc: str


@dataclass(frozen=True)
class Kernel:
    name: str
    inputs: tuple[Arg, ...]
    output: sp.Matrix  # printed row-major
    doc: str
    #: also emit ``<name>_batch``, the kernel on n points at once (the first input varies, the others are
    #: shared), for outputs the integrator collects in bulk: the observables of its samples
    batch: bool = False

    @property
    def shape(self) -> tuple[int, int]:
        return self.output.shape

    @property
    def size(self) -> int:
        return self.output.rows * self.output.cols


@dataclass(frozen=True)
class Quantity:
    name: str
    inputs: tuple[str, ...]  # among "q", "dq", "tau", "p"
    expr: Callable[[Manipulator], sp.Matrix]
    doc: str


#: THE list of arm kernels (one entry = one kernel per model and number of links)
ARM_QUANTITIES: tuple[Quantity, ...] = (
    Quantity("mass_matrix", ("q", "p"), lambda a: a.M, "M(q), n x n, symmetric positive definite"),
    Quantity("coriolis_matrix", ("q", "dq", "p"), lambda a: a.C, "C(q, dq) from Christoffel symbols, n x n"),
    Quantity("coriolis", ("q", "dq", "p"), lambda a: a.c, "c(q, dq) = C dq, Coriolis and centripetal torques"),
    Quantity("gravity", ("q", "p"), lambda a: a.g, "g(q), gravity torques (gravity along -y)"),
    Quantity("forward_kinematics", ("q", "p"), lambda a: a.fk, "tip pose (x, y, phi)"),
    Quantity("jacobian", ("q", "p"), lambda a: a.J, "J = d(x, y[, phi])/dq, n x n"),
    Quantity("jacobian_dot", ("q", "dq", "p"), lambda a: a.Jdot, "dJ/dt (the thesis's j), n x n"),
    Quantity("constraint_jacobian", ("q", "p"), lambda a: a.A, "A = J[0, :], the canvas constraint row, 1 x n"),
    Quantity("constraint_jacobian_dot", ("q", "dq", "p"), lambda a: a.Adot, "dA/dt = Jdot[0, :], 1 x n"),
    Quantity("forward_dynamics", ("q", "dq", "tau", "p"), lambda a: a.forward_dynamics, "ddq = M^-1 (tau - c - g)"),
    Quantity("lagrange_multiplier", ("q", "dq", "tau", "p"), lambda a: a.lagrange_multiplier, "lambda (3.17)"),
    Quantity(
        "constrained_forward_dynamics",
        ("q", "dq", "tau", "p"),
        lambda a: a.constrained_forward_dynamics,
        "ddq of (3.15)-(3.16) with the canvas constraint",
    ),
    Quantity("tip_force", ("q", "dq", "tau", "p"), lambda a: a.tip_force, "F_tip = J^-T A^T lambda (3.19)"),
    Quantity("impact_projection", ("q", "dq", "p"), lambda a: a.impact_projection, "dq+ after an inelastic impact"),
    Quantity("energy", ("q", "dq", "p"), lambda a: a.energy, "(kinetic, potential) energy"),
)

#: the spatial arm's kernels whose doc differs from the planar arms' (its tip has a position, no angle)
SPATIAL_DOCS = {"forward_kinematics": "tip position (x, y, z)", "jacobian": "J = d(x, y, z)/dq, 3 x 3"}

#: the arms the pipeline emits: both link models, 2 links (the thesis's arm) and 3 (its future work), and
#: the spatial RRR arm (``naming.SPATIAL``: the two links on a base turning about the vertical)
ARMS: tuple[tuple[str, Arm], ...] = (*((m, n) for n in (2, 3) for m in MODELS), *((m, SPATIAL) for m in MODELS))
#: THE painting model class of every arm kind (``model/naming.py`` ARM_KINDS); a kind is emitted when
#: it has one here
PAINTING_CLASSES: dict[str, type] = {cls.KIND: cls for cls in (PaintingModel, TiltedPaintingModel, TwoAxisPainting)}
#: the painting automata the pipeline emits: (link model, arm kind), each link model on each kind
PAINTING_MODELS: tuple[tuple[str, str], ...] = tuple(
    (m, k) for k in PAINTING_CLASSES for m in MODELS if m in (naming.ARM_KINDS[k].models or MODELS))

_ARG_DOCS = {
    "q": "joint angles (rad)",
    "dq": "joint rates (rad/s)",
    "tau": "generalised forces besides c and g (N m)",
    "p": "parameters (L1..Ln m, m1..mn kg, I1..In kg m^2, g0 m/s^2)",
    "p_spatial": "parameters (L1, L2 m, m1, m2 kg, I1, I2, Ix1, Ix2, Iy1, Iy2, I0 kg m^2, g0 m/s^2)",
    "y": "hybrid state (docs/MODEL.md)",
}


@cache
def arm(model: str, links: Arm) -> Manipulator:
    """The symbolic arm: the ``links``-link planar arm, or the spatial arm for ``links = SPATIAL``."""
    if links == SPATIAL:
        from .spatial import SpatialArm

        return SpatialArm(model)
    return PlanarArm(links, model)


@cache
def painting(model: str, kind: str = naming.DEFAULT_KIND) -> PaintingModel:
    """The painting model of link model ``model`` on an arm of kind ``kind``."""
    naming.check_kind(kind)
    return PAINTING_CLASSES[kind](model)


def arm_kernels(model: str, links: Arm) -> list[Kernel]:
    a = arm(model, links)
    syms = {"q": a.q, "dq": a.dq, "tau": a.tau, "p": a.p}
    docs = {**_ARG_DOCS, "p": _ARG_DOCS["p_spatial"]} if links == SPATIAL else _ARG_DOCS
    return [
        Kernel(
            name=naming.arm_kernel(model, links, qty.name),
            inputs=tuple(Arg(i, tuple(syms[i]), docs[i]) for i in qty.inputs),
            output=sp.Matrix(qty.expr(a)),
            doc=SPATIAL_DOCS.get(qty.name, qty.doc) if links == SPATIAL else qty.doc,
        )
        for qty in ARM_QUANTITIES
    ]


def painting_kernels(model: str, kind: str = naming.DEFAULT_KIND) -> list[Kernel]:
    """Per mode: flow, guards, both fused (flow_guards), observe (and project); plus the resets."""
    pm = painting(model, kind)
    name = pm.layout.kernel
    args = (
        Arg("y", tuple(pm.y), _ARG_DOCS["y"]),
        Arg("p", tuple(pm.P), "painting parameters P (docs/MODEL.md)"),
    )
    out: list[Kernel] = []
    for mode in pm.modes:
        out.append(Kernel(name("flow", mode.name), args, mode.flow, f"dy/dt in mode {mode.name}"))
        gdoc = "; ".join(f"[{i}] {g.doc}" for i, g in enumerate(mode.guards))
        guards = sp.Matrix([g.expr for g in mode.guards])
        out.append(Kernel(name("guards", mode.name), args, guards, gdoc))
        # the integrator's stage kernel: one CSE over both, so the guards (in mode hard the contact
        # force, which the flow computes anyway) come almost free with every stage
        out.append(Kernel(name("flow_guards", mode.name), args, mode.flow.col_join(guards),
                          f"(dy/dt, guards) in mode {mode.name}: flow_{mode.name} then guards_{mode.name}"))
        out.append(Kernel(name("observe", mode.name), args, mode.observe, f"observables in mode {mode.name}",
                          batch=True))
        if mode.project is not None:
            out.append(Kernel(name("project", mode.name), args, mode.project, f"projection onto mode {mode.name}"))
    for reset, expr in pm.resets.items():
        out.append(Kernel(name("reset", reset), args, expr, f"reset '{reset}' at a transition"))
    return out


# ---- the automaton as the C backend prints it --------------------------------------------------------


@dataclass(frozen=True)
class GuardSpec:
    """A guard of a mode: it fires when its value crosses from < 0 to >= 0 (``direction``)."""

    target: str  # C: a mode index, or a terminal's code in parentheses (the layout's, < 0)
    reset: str | None  # the reset kernel's name
    doc: str
    direction: str = "rising"


@dataclass(frozen=True)
class ModeKernels:
    """A mode and the names of its kernels."""

    name: str
    flow: str
    guard_fn: str
    flow_guards: str
    observe: str
    observe_batch: str
    project: str | None
    guards: tuple[GuardSpec, ...]


@dataclass(frozen=True)
class HybridSpec:
    """The painting automaton as one C hybrid system (``templates/c/kernels.c.jinja``'s mode table)."""

    name: str  # the system (its entry point is <name>_run)
    modes: tuple[ModeKernels, ...]
    ny: int
    n_obs: int
    n_p: int

    @property
    def mode_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modes)

    @property
    def n_modes(self) -> int:
        return len(self.modes)


@cache
def painting_system(model: str, kind: str = naming.DEFAULT_KIND) -> HybridSpec:
    pm = painting(model, kind)
    L, name = pm.layout, pm.layout.kernel
    # a terminal's code from the layout (the C header defines only the codes its own tests use)
    terminals = {t.name: f"({t.code})" for t in L.terminals}

    def target(t: str) -> str:
        return terminals[t] if t in terminals else str(L.mode(t))

    modes = tuple(
        ModeKernels(
            name=m.name,
            flow=name("flow", m.name),
            guard_fn=name("guards", m.name),
            flow_guards=name("flow_guards", m.name),
            observe=name("observe", m.name),
            observe_batch=name("observe", m.name) + "_batch",
            project=name("project", m.name) if m.project is not None else None,
            guards=tuple(GuardSpec(target(g.target), name("reset", g.reset) if g.reset else None, g.doc)
                         for g in m.guards),
        )
        for m in pm.modes
    )
    return HybridSpec(name=L.system, modes=modes, ny=len(L.states), n_obs=len(L.observables),
                      n_p=len(L.parameters))
