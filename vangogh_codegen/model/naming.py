"""Every generated symbol's name, built once: kernels, C translation units, hybrid systems.

Kernel names follow one scheme, ``<model><links>_<quantity>`` with model ``pm`` (point masses) or
``com`` (centre of mass): ``com2_mass_matrix`` is the 2-link centre-of-mass mass matrix,
``com2_painting_flow_hard`` the painting model's flow in the hard mode, ``coms3_mass_matrix`` the spatial
arm's (``s3``: a base joint about the vertical, then the two planar links), ``vangogh_com2_painting`` the C
translation unit that holds it and ``vg_com2_painting`` the hybrid system (its ``_run`` entry point).

A painting model is named by its link model and its arm kind (:data:`ARM_KINDS`): the kind's tag
replaces the number of links, ``com2_painting`` (``planar2``, the thesis's arm), ``com3_painting``
(``planar3``, the tilted brush on a third joint), ``coms3_painting`` (``spatial3``, strokes in two axes).
"""

from __future__ import annotations

from dataclasses import dataclass

#: link model -> the short prefix of its generated names
MODEL_PREFIX: dict[str, str] = {"point_mass": "pm", "centre_of_mass": "com"}
#: the link models (docs/MODEL.md section 1)
MODELS: tuple[str, ...] = tuple(MODEL_PREFIX)


@dataclass(frozen=True)
class ArmKind:
    """An arm kind of the painting models (scenario key ``arm.kind``): its number of joints and the tag
    of its generated names (``com<tag>_painting``)."""

    name: str
    links: int
    tag: str
    doc: str
    models: tuple[str, ...] = ()
    """The link models its painting automaton is emitted for (empty: every one)."""


#: THE arm kinds, by name (the first is the default: the thesis's arm). A new painting model adds its
#: kind here, its layout in ``layout.py`` (``KIND_LAYOUTS``) and its class in ``symbolic/kernels.py``.
ARM_KINDS: dict[str, ArmKind] = {k.name: k for k in (
    ArmKind("planar2", 2, "2", "the thesis's 2-link planar arm, the brush perpendicular to the canvas"),
    # the centre-of-mass links only: the thesis's own comparison model, and half the generation time
    ArmKind("planar3", 3, "3", "a 3-link planar arm whose last link holds the brush at an angle",
            ("centre_of_mass",)),
    ArmKind("spatial3", 3, "s3", "the 2-link arm on a base turning about the vertical: strokes in two axes"),
)}
#: the default arm kind (today's model)
DEFAULT_KIND: str = next(iter(ARM_KINDS))


def check_kind(kind: str) -> ArmKind:
    """The arm kind called ``kind``; a ValueError naming the kinds otherwise."""
    if not isinstance(kind, str) or kind not in ARM_KINDS:
        raise ValueError(f"arm kind {kind!r:.80} is not one of {', '.join(ARM_KINDS)}")
    return ARM_KINDS[kind]


def check_model(model: str) -> str:
    if model not in MODEL_PREFIX:
        raise ValueError(f"link model {model!r} is not one of {', '.join(MODELS)}")
    return model


#: the spatial arm (docs/MODEL.md, the spatial arm): where a planar arm is named by its number of links
#: (2, 3), this arm is named by this token, and its names carry ``s3`` (``coms3_mass_matrix``)
SPATIAL = "spatial3"
#: every arm the engine derives: the planar arms by their number of links, the spatial one by its token
Arm = int | str


def kind_arm(kind: str) -> Arm:
    """The arm of a kind, as the arm kernels name it: its number of links (planar) or SPATIAL."""
    return SPATIAL if check_kind(kind).name == SPATIAL else ARM_KINDS[kind].links


def arm_tag(links: Arm) -> str:
    """``2`` -> ``2``, ``"spatial3"`` -> ``s3``: the arm's part of a generated name."""
    if links == SPATIAL:
        return "s3"
    if isinstance(links, int) and not isinstance(links, bool):
        return str(links)
    raise ValueError(f"arm {links!r} is not known: a number of links (planar) or {SPATIAL!r}")


def arm_joints(links: Arm) -> int:
    """The number of joints of an arm (the spatial arm's base and its two planar joints: 3)."""
    arm_tag(links)
    return 3 if links == SPATIAL else int(links)


def arm_prefix(model: str, links: Arm) -> str:
    """``com2``, ``coms3``: the prefix of an arm's kernels."""
    return f"{MODEL_PREFIX[check_model(model)]}{arm_tag(links)}"


def arm_kernel(model: str, links: Arm, quantity: str) -> str:
    """``com2_mass_matrix``."""
    return f"{arm_prefix(model, links)}_{quantity}"


def arm_unit(model: str, links: Arm) -> str:
    """``vangogh_com2``: the C translation unit of an arm's kernels."""
    return f"vangogh_{arm_prefix(model, links)}"


def painting_prefix(model: str, kind: str = DEFAULT_KIND) -> str:
    """``com2_painting``: the prefix of a painting model's kernels."""
    return f"{MODEL_PREFIX[check_model(model)]}{check_kind(kind).tag}_painting"


def painting_kernel(model: str, kind: str, what: str, mode: str | None = None) -> str:
    """``com2_painting_flow_hard`` (``what`` = flow, guards, flow_guards, observe, project, reset, ...)."""
    return f"{painting_prefix(model, kind)}_{what}" + (f"_{mode}" if mode is not None else "")


def painting_unit(model: str, kind: str = DEFAULT_KIND) -> str:
    """``vangogh_com2_painting``: the C translation unit of a painting model."""
    return f"vangogh_{painting_prefix(model, kind)}"


def painting_system(model: str, kind: str = DEFAULT_KIND) -> str:
    """``vg_com2_painting``: the hybrid system (its C entry point is ``<system>_run``)."""
    return f"vg_{painting_prefix(model, kind)}"


def controller_dir(model: str, kind: str = DEFAULT_KIND) -> str:
    """``com2``: the folder of a painting model's standalone controller library (generated/controller/)."""
    return f"{MODEL_PREFIX[check_model(model)]}{check_kind(kind).tag}"


def controller_kernel(kernel: str) -> str:
    """``vgc_com2_painting_flow_guards_spring``: a kernel as the controller library holds it (static)."""
    return f"vgc_{kernel}"
