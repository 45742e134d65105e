"""The generated kernel index (``generated/kernels.json``), looked up by link model and number of links
(the arms) or arm kind (the painting models): the runtime finds a model's kernels and its painting
layout by the model, never by rebuilding a name."""

from __future__ import annotations

import json
from functools import cache

from ..model.naming import DEFAULT_KIND
from ..paths import generated_dir
from .errors import BuildError


@cache
def kernel_index() -> dict:
    path = generated_dir() / "kernels.json"
    if not path.is_file():
        raise BuildError(f"{path} is missing: run `make generate`")
    return json.loads(path.read_text())


def _entry(section: str, model: str, which: str, what: str) -> dict:
    try:
        return kernel_index()[section][model][which]
    except KeyError:
        raise BuildError(f"generated/kernels.json has no {section} entry for the {what} {model} arm: "
                         "run `make generate`") from None


def arm_entry(model: str, links: int | str) -> dict:
    """``{"unit": <C unit>, "kernels": {name: {"inputs", "shape", "doc", "unit"}}}`` of one arm (a planar
    arm by its number of links, the spatial arm by ``naming.SPATIAL``)."""
    return _entry("arms", model, str(links), f"{links}-link" if isinstance(links, int) else str(links))


def painting_entry(model: str, kind: str = DEFAULT_KIND) -> dict:
    """One painting model (link model, arm kind): its C unit and system, modes, terminals, state,
    parameters and observables (``[name, SI unit]`` pairs, the layout's), guards and kernels."""
    return _entry("painting", model, kind, kind)


def arm_units() -> list[str]:
    """The C translation units of every generated arm."""
    return [e["unit"] for by_links in kernel_index()["arms"].values() for e in by_links.values()]


def arm_kernels() -> dict[str, dict]:
    """Every generated arm kernel, name -> entry."""
    return {name: meta for by_links in kernel_index()["arms"].values() for e in by_links.values()
            for name, meta in e["kernels"].items()}
