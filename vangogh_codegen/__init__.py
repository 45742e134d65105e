"""vangogh-codegen: symbolic-to-numeric code generation for the Van Gogh 2-DOF painting robot.

Layers (imports point one way, top to bottom):

- ``symbolic``  SymPy: the Euler-Lagrange engine, the arm models, the painting automaton, the kernel list
- ``codegen``   emitters (C through Jinja templates, CasADi) and the generation pipeline
- ``runtime``   builds and loads the generated kernels, runs the compiled simulation (no SymPy)
- ``scenario``  parameters, presets and units;  ``report``: outputs, plots, the stroke on canvas
- ``cli``       the ``vangogh`` command

Public API: ``load_dynamics``, ``quanser_parameters``, ``Scenario``, ``simulate``.
"""

from __future__ import annotations

__version__ = "0.1.0"

_LAZY = {
    "load_dynamics": ("vangogh_codegen.runtime.dynamics", "load_dynamics"),
    "quanser_parameters": ("vangogh_codegen.runtime.dynamics", "quanser_parameters"),
    "generic_parameters": ("vangogh_codegen.runtime.dynamics", "generic_parameters"),
    "Dynamics": ("vangogh_codegen.runtime.dynamics", "Dynamics"),
    "Scenario": ("vangogh_codegen.scenario", "Scenario"),
    "ScenarioError": ("vangogh_codegen.scenario", "ScenarioError"),
    "simulate": ("vangogh_codegen.runtime.simulate", "simulate"),
    "SimulationResult": ("vangogh_codegen.results", "SimulationResult"),
    "SimulationError": ("vangogh_codegen.runtime.errors", "SimulationError"),
    "BuildError": ("vangogh_codegen.runtime.errors", "BuildError"),
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'vangogh_codegen' has no attribute {name!r}")
