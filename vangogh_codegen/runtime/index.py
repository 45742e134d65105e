"""The generated kernel index (``generated/kernels.json``), looked up by link model and number of links:
the runtime finds a model's kernels and its painting layout by the model, never by rebuilding a name."""

from __future__ import annotations

import json
from functools import cache

from ..paths import generated_dir
from .errors import BuildError


@cache
def kernel_index() -> dict:
    path = generated_dir() / "kernels.json"
    if not path.is_file():
        raise BuildError(f"{path} is missing: run `make generate`")
    return json.loads(path.read_text())


def _entry(kind: str, model: str, links: int) -> dict:
    try:
        return kernel_index()[kind][model][str(links)]
    except KeyError:
        arm = f"{links}-link" if isinstance(links, int) else links
        raise BuildError(f"generated/kernels.json has no {kind} entry for the {arm} {model} arm: "
                         "run `make generate`") from None


def arm_entry(model: str, links: int) -> dict:
    """``{"unit": <C unit>, "kernels": {name: {"inputs", "shape", "doc", "unit"}}}`` of one arm."""
    return _entry("arms", model, links)


def painting_entry(model: str, links: int = 2) -> dict:
    """One painting model: its C unit and system, modes, terminals, state, parameters and observables
    (``[name, SI unit]`` pairs, the layout's), guards and kernels."""
    return _entry("painting", model, links)


def arm_units() -> list[str]:
    """The C translation units of every generated arm."""
    return [e["unit"] for by_links in kernel_index()["arms"].values() for e in by_links.values()]


def arm_kernels() -> dict[str, dict]:
    """Every generated arm kernel, name -> entry."""
    return {name: meta for by_links in kernel_index()["arms"].values() for e in by_links.values()
            for name, meta in e["kernels"].items()}
