"""Scenario layer: the thesis's runs as TOML presets, validated and converted to SI.

    from vangogh_codegen.scenario import Scenario
    s = Scenario.preset("s2").with_overrides({"canvas.eta": 0.3})
    P = s.hybrid_parameters()      # SI, in the order of s.layout.parameters (model/layout.py)
    y0 = s.initial_state()         # in the order of s.layout.states

Values in files and overrides are in the thesis's units (N/cm, mm, mL, deg, ...); the dataclasses in
``params`` hold SI. Modules: ``keys`` (``KEYS``, the one table of keys: unit, range, studied range,
default, doc; its ranges in ``ranges``), ``files`` (TOML, ``extends``, presets), ``scenario`` (the
Scenario object), ``params`` (the typed SI views), ``text`` (errors and message helpers); imports
point text <- ranges <- keys <- files <- scenario.
"""

from __future__ import annotations

from .params import (
    ARMS,
    BRUSH_SIZES,
    BRUSH_TYPES,
    LINK_MODELS,
    ApproachControl,
    ArmParameters,
    BrushSize,
    BrushType,
    CanvasPaint,
    ControlConfig,
    DeformationRateControl,
    PaintingSpeedControl,
    PaintTransfer,
    QualityControl,
    RobotInput,
    SimSettings,
)
from .files import PRESET_DIR, preset_names
from .keys import KEY_INDEX, KEYS, SECTIONS, Key, key, key_rows, keys_markdown
from .scenario import Scenario
from .text import ScenarioError, ScenarioWarning

__all__ = [
    "ARMS",
    "ApproachControl",
    "ArmParameters",
    "BRUSH_SIZES",
    "BRUSH_TYPES",
    "BrushSize",
    "BrushType",
    "CanvasPaint",
    "ControlConfig",
    "DeformationRateControl",
    "KEYS",
    "KEY_INDEX",
    "Key",
    "LINK_MODELS",
    "PRESET_DIR",
    "PaintTransfer",
    "PaintingSpeedControl",
    "QualityControl",
    "RobotInput",
    "SECTIONS",
    "Scenario",
    "ScenarioError",
    "ScenarioWarning",
    "SimSettings",
    "key",
    "key_rows",
    "keys_markdown",
    "preset_names",
]
