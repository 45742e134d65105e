"""Every generated symbol's name, built once: kernels, C translation units, hybrid systems.

Kernel names follow one scheme, ``<model><links>_<quantity>`` with model ``pm`` (point masses) or
``com`` (centre of mass): ``com2_mass_matrix`` is the 2-link centre-of-mass mass matrix,
``com2_painting_flow_hard`` the painting model's flow in the hard mode, ``vangogh_com2_painting`` the C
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


def arm_prefix(model: str, links: int) -> str:
    """``com2``: the prefix of an arm's kernels."""
    return f"{MODEL_PREFIX[check_model(model)]}{links}"


def arm_kernel(model: str, links: int, quantity: str) -> str:
    """``com2_mass_matrix``."""
    return f"{arm_prefix(model, links)}_{quantity}"


def arm_unit(model: str, links: int) -> str:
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


def controller_dir(model: str, links: int = 2) -> str:
    """``com2``: the folder of a painting model's standalone controller library (generated/controller/)."""
    return arm_prefix(model, links)


def controller_kernel(kernel: str) -> str:
    """``vgc_com2_painting_flow_guards_spring``: a kernel as the controller library holds it (static)."""
    return f"vgc_{kernel}"
