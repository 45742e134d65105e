"""Every generated symbol's name, built once: kernels, C translation units, hybrid systems.

Kernel names follow one scheme, ``<model><links>_<quantity>`` with model ``pm`` (point masses) or
``com`` (centre of mass): ``com2_mass_matrix`` is the 2-link centre-of-mass mass matrix,
``com2_painting_flow_hard`` the painting model's flow in the hard mode, ``coms3_mass_matrix`` the spatial
arm's (``s3``: a base joint about the vertical, then the two planar links), ``vangogh_com2_painting`` the C
translation unit that holds it and ``vg_com2_painting`` the hybrid system (its ``_run`` entry point).
"""

from __future__ import annotations

#: link model -> the short prefix of its generated names
MODEL_PREFIX: dict[str, str] = {"point_mass": "pm", "centre_of_mass": "com"}
#: the link models (docs/MODEL.md section 1)
MODELS: tuple[str, ...] = tuple(MODEL_PREFIX)


def check_model(model: str) -> str:
    if model not in MODEL_PREFIX:
        raise ValueError(f"link model {model!r} is not one of {', '.join(MODELS)}")
    return model


#: the spatial arm (docs/MODEL.md, the spatial arm): where a planar arm is named by its number of links
#: (2, 3), this arm is named by this token, and its names carry ``s3`` (``coms3_mass_matrix``)
SPATIAL = "spatial3"
#: every arm the engine derives: the planar arms by their number of links, the spatial one by its token
Arm = int | str


#: the arms by kind name (the spatial one's token is its kind's name)
ARM_KINDS: dict[str, Arm] = {"planar2": 2, "planar3": 3, SPATIAL: SPATIAL}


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


def painting_prefix(model: str, links: int = 2) -> str:
    """``com2_painting``: the prefix of a painting model's kernels."""
    return f"{arm_prefix(model, links)}_painting"


def painting_kernel(model: str, links: int, what: str, mode: str | None = None) -> str:
    """``com2_painting_flow_hard`` (``what`` = flow, guards, flow_guards, observe, project, reset, ...)."""
    return f"{painting_prefix(model, links)}_{what}" + (f"_{mode}" if mode is not None else "")


def painting_unit(model: str, links: int = 2) -> str:
    """``vangogh_com2_painting``: the C translation unit of a painting model."""
    return f"vangogh_{painting_prefix(model, links)}"


def painting_system(model: str, links: int = 2) -> str:
    """``vg_com2_painting``: the hybrid system (its C entry point is ``<system>_run``)."""
    return f"vg_{painting_prefix(model, links)}"
