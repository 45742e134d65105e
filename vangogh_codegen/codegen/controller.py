"""The standalone C99 controller library: ``generated/controller/<arm>/vgc.{h,c}`` from
``templates/controller/``.

It holds the painting automaton's kernels (flow and guards, observables, projection, resets; the same
views as ``generated/c/``, renamed and ``static``), the arm's task-space kernels (forward kinematics,
Jacobian, mass matrix; public), and the controller around them (``vgc_init``, ``vgc_step``). Its structs,
index macros, parameter checks and ABI table are printed from ``model/controller.py`` and the painting
layout: nothing of it is typed twice.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from ..model import controller as C
from ..model import naming
from ..model.layout import painting_layout
from ..symbolic import kernels as K
from .c_backend import CKernelView
from .templates import environment

#: the arm kinds the library is written for (its torque and task-space code is the 2-link arm's)
KINDS: tuple[str, ...] = (naming.DEFAULT_KIND,)
#: the arm kernels the library exports (task space, for the caller's own use: where is the tip, ...)
ARM_KERNELS: tuple[str, ...] = ("forward_kinematics", "jacobian", "mass_matrix")
TEMPLATES: tuple[str, ...] = ("vgc.h", "vgc.c")


def macro(name: str) -> str:
    """A C macro suffix from a layout name: ``V_max`` -> ``V_MAX``, ``lambda_`` -> ``LAMBDA``."""
    return name.strip("_").upper()


def _unique(names: list[str], what: str) -> list[str]:
    if len(set(names)) != len(names):
        raise AssertionError(f"two {what} give the same C macro: {names}")
    return names


def _c_number(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else "HUGE_VAL"


def _renamed(v: CKernelView) -> CKernelView:
    return dataclasses.replace(v, name=naming.controller_kernel(v.name))


def context(model: str, views: dict[str, CKernelView]) -> dict:
    """What the templates need for ``model``'s library (``views``: every generated kernel's view)."""
    L = painting_layout(model)
    system = K.painting_system(model)
    links = L.links
    painting = [_renamed(v) for k in K.painting_kernels(model) for v in [views[k.name]]
                if any(k.name in (m.flow_guards, m.observe, m.project) for m in system.modes)
                or k.name.startswith(L.kernel("reset", ""))]
    arm = [_renamed(views[naming.arm_kernel(model, links, q)]) for q in ARM_KERNELS]
    ren = naming.controller_kernel
    modes = [dict(name=m.name, flow_guards=ren(m.flow_guards), observe=ren(m.observe),
                  project=ren(m.project) if m.project else "NULL",
                  guards=[dict(target=g.target, reset=ren(g.reset) if g.reset else "NULL", doc=g.doc)
                          for g in m.guards])
             for m in system.modes]
    if max(len(m["guards"]) for m in modes) > C.MAX_GUARDS:
        raise AssertionError("a mode has more guards than the controller's scratch space (MAX_GUARDS)")
    params = C.params_fields(L)
    pnames = [p.name for p in params]
    sizes = C.sizes(L)
    fields = [dict(name=f.name, ctype=f.ctype, doc=f.doc,
                   length=f.length if isinstance(f.length, int) else sizes[f.length],
                   size_name=None if isinstance(f.length, int) else f.length)
              for f in C.STATE_FIELDS]
    checks = [dict(index=pnames.index(c.name), name=c.name, lo=_c_number(c.lo), hi=_c_number(c.hi),
                   has_hi=math.isfinite(c.hi), lo_op="<=" if c.lo_open else "<", doc=c.doc,
                   rule=f"in {'(' if c.lo_open else '['}{c.lo:g}, {c.hi:g}{')' if not math.isfinite(c.hi) else ']'}")
              for c in C.PARAM_CHECKS]
    rules = {c["name"]: c["rule"] for c in checks}
    return dict(
        model=model, links=links, arm_prefix=naming.arm_prefix(model, links),
        static_kernels=painting, public_kernels=arm, modes=modes,
        params=[dict(name=p.name, unit=p.unit, doc=p.doc, key=p.key, rule=rules.get(p.name, "finite"))
                for p in params],
        param_macros=_unique([macro(n) for n in L.parameter_names], "parameters"),
        state_macros=_unique([macro(n) for n in L.state_names], "states"),
        obs_macros=_unique([macro(n) for n in L.observable_names], "observables"),
        n_layout_params=len(L.parameters), fields=fields, sizes=sizes, status=C.STATUS, checks=checks,
        terminals=L.terminals, mode_names=L.mode_names, pids=C.PIDS, max_guards=C.MAX_GUARDS,
        rate_min=_c_number(C.RATE_MIN_HZ), loop_ratio_max=_c_number(C.LOOP_RATIO_MAX),
        contact=[int(m.contact) for m in L.modes], hard=[int(m.hard) for m in L.modes],
        mass_matrix=arm[2].name, jacobian=arm[1].name, rate_index=pnames.index("rate_hz"),
        observer_gains=C.OBSERVER_GAINS,
    )


def render(model: str, views: dict[str, CKernelView], out_root: Path) -> list[Path]:
    """Write ``out_root/<arm>/vgc.h`` and ``vgc.c`` for painting model ``model``."""
    env = environment()
    L = painting_layout(model)
    ctx = context(model, views)
    out_dir = out_root / naming.controller_dir(model, L.kind)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in TEMPLATES:
        template = f"controller/{name}.jinja"
        path = out_dir / name
        title = f"standalone controller library, {L.links}-link {model} painting model"
        path.write_text(env.get_template(template).render(template=template, title=title, **ctx))
        paths.append(path)
    return paths
