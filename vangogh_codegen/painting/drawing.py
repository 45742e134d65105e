"""A drawing: the scenario every stroke shares and its strokes (a path on the canvas, a colour, settings).

A drawing is a TOML file::

    name = "sunflower"
    description = "one line"
    extends = "s9-two-axis-curve"     # optional, as in a scenario file (a preset name or a path); the
                                      # default, unless [arm] kind says otherwise (DEFAULT_BASE)

    [canvas]                          # optional [arm], [brush], [canvas], [robot], [control], [sim]
    eta = 0.3                         # sections: exactly a scenario file's keys (scenario/keys.py)

    [[stroke]]
    path = [[-30.0, 2.0], [-25.0, 3.5], [-20.0, 3.0]]   # [y, z] points in cm, canvas coordinates
    colour = "#e0a020"
    control.speed.vy_cm_s = 4.0       # optional: any scenario key, for this stroke only

Canvas coordinates (issue 15, part 2): the canvas is the plane x = canvas.x; ``y`` is the height in
the arm's frame (the shoulder at the origin, gravity along -y), ``z`` the horizontal position along the
canvas (z = 0 in the arm's plane at base angle 0), both in cm in the file and in m inside. A path is a
polyline of at least two points; the planner (:mod:`.planner`) smooths it. ``svg = "file.svg"`` adds the
strokes of an SVG file (:mod:`.svg`) after the ``[[stroke]]`` ones.

Every error is one line naming the file, the stroke (``stroke 3``: the third stroke, counted from 1 in
file order) and the field: :class:`DrawingError`, a ``ScenarioError`` (the CLI's exit 2).
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..scenario import SECTIONS, Scenario, ScenarioError
from ..scenario.files import META_KEYS, parse_toml, read_toml
from ..scenario.scenario import flatten_overrides
from ..scenario.text import show, suggest
from ..units import M_PER_CM
from .errors import DrawingError

#: the scenario a drawing paints on when it names neither ``extends`` nor ``[arm] kind``: the two-axis
#: model, whose tip follows each path as the curve it is, the approach controller bringing the brush
#: from one stroke to the next (docs/PAINTING.md)
DEFAULT_BASE = "s9-two-axis-curve"
#: top-level entries of a drawing besides a scenario's meta keys and sections
DRAWING_KEYS: tuple[str, ...] = ("stroke", "svg")
#: the fields of a ``[[stroke]]`` besides scenario keys
STROKE_FIELDS: tuple[str, ...] = ("path", "colour")
#: a colour as written: ``#rrggbb``
COLOUR_RE = re.compile(r"#[0-9a-fA-F]{6}")


@dataclass(frozen=True)
class DrawingStroke:
    """One stroke as drawn: ``index`` (1-based, file order), ``points`` (n, 2) as (y, z) in m, ``colour``
    ``#rrggbb`` (lower case), ``settings`` its own scenario keys (thesis units), ``scenario`` the drawing's
    scenario with them, ``source`` where it was written (for messages)."""

    index: int
    points: np.ndarray
    colour: str
    scenario: Scenario
    settings: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""

    @property
    def rgb(self) -> tuple[float, float, float]:
        """The colour as three floats in [0, 1]."""
        return colour_rgb(self.colour)


@dataclass(frozen=True)
class Drawing:
    """A validated drawing: its base scenario (shared by every stroke) and its strokes, in painting order."""

    name: str
    description: str
    base: Scenario
    strokes: tuple[DrawingStroke, ...]
    source: str = ""


def colour_rgb(colour: str) -> tuple[float, float, float]:
    """``"#rrggbb"`` -> (r, g, b) in [0, 1]."""
    return tuple(int(colour[i:i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore[return-value]


def parse_colour(value: Any, where: str) -> str:
    """A colour value of a stroke, checked: a string ``#rrggbb``; returned in lower case."""
    if not isinstance(value, str) or not COLOUR_RE.fullmatch(value.strip()):
        raise DrawingError(f"{where}colour = {show(value)} is not a colour: write \"#rrggbb\" "
                           "(six hexadecimal digits, e.g. \"#e0a020\")")
    return value.strip().lower()


def _number(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        return None
    f = float(v)
    return f if math.isfinite(f) else None


def parse_path(value: Any, where: str) -> np.ndarray:
    """``[[y, z], ...]`` in cm -> (n, 2) in m, checked: a list of at least two [y, z] pairs of finite
    numbers, not all at one point."""
    if not isinstance(value, list):
        raise DrawingError(f"{where}path = {show(value)} is not a path: write [[y, z], ...] in cm")
    if not value:
        raise DrawingError(f"{where}path is empty: a stroke needs at least two [y, z] points (cm)")
    pts = []
    for i, p in enumerate(value):
        pair = [_number(c) for c in p] if isinstance(p, list) and len(p) == 2 else None
        if pair is None or None in pair:
            raise DrawingError(f"{where}path[{i}] = {show(p)} is not a point: write [y, z], two finite "
                               "numbers in cm")
        pts.append(pair)
    if len(pts) < 2:
        raise DrawingError(f"{where}path has one point ({show(value[0])}): a stroke needs at least two")
    arr = np.asarray(pts, dtype=float) * M_PER_CM
    if not np.any(np.abs(np.diff(arr, axis=0)) > 0):
        raise DrawingError(f"{where}path has zero length: all its points are {show(value[0])}")
    return arr


def _link_keys(scenario: Scenario) -> list[str]:
    """The arm's link lengths that are set (``arm.L1``, ``arm.L2``, and ``arm.L3`` for a kind with three)."""
    return [k for k in (f"arm.L{i}" for i in range(1, 10)) if k in scenario.values()
            and scenario.get(k) is not None]


def reach(scenario: Scenario) -> float:
    """How far from the shoulder the arm and brush reach, stretched (m): the links' lengths (arm.L1 +
    arm.L2 ...) + brush.length."""
    return float(sum(scenario.get_si(k) for k in _link_keys(scenario)) + scenario.get_si("brush.length"))


def check_reach(points: np.ndarray, scenario: Scenario, where: str) -> None:
    """Every point (y, z) of the canvas x = canvas.x within the reach of the arm and brush from the
    shoulder at the origin (the spatial arm's reach: its base turns about the vertical axis)."""
    x_c = float(scenario.get_si("canvas.x"))
    r = np.sqrt(x_c ** 2 + points[:, 0] ** 2 + points[:, 1] ** 2)
    far = np.flatnonzero(r >= reach(scenario))
    if far.size:
        i = int(far[0])
        y, z = (points[i] / M_PER_CM).tolist()
        raise DrawingError(
            f"{where}path[{i}] = [{y:g}, {z:g}] cm is out of reach: the point of the canvas (x = canvas.x = "
            f"{x_c * 100:g} cm) is {r[i] * 100:.1f} cm from the shoulder, the arm and brush reach "
            f"{reach(scenario) * 100:.1f} cm ({' + '.join([*_link_keys(scenario), 'brush.length'])})")


def _stroke(raw: Any, index: int, base: Scenario, source: str) -> DrawingStroke:
    where = f"{source}: stroke {index}: " if source else f"stroke {index}: "
    if not isinstance(raw, Mapping):
        raise DrawingError(f"{where}must be a table ([[stroke]]), not {show(raw)}")
    for name in ("path", "colour"):
        if name not in raw:
            hint = " (write it colour, as in British English)" if name == "colour" and "color" in raw else ""
            raise DrawingError(f"{where}no {name}{hint}: every [[stroke]] needs a path = [[y, z], ...] (cm) "
                               "and a colour = \"#rrggbb\"")
    points = parse_path(raw["path"], where)
    colour = parse_colour(raw["colour"], where)
    rest = {k: v for k, v in raw.items() if k not in STROKE_FIELDS}
    settings: dict[str, Any] = {}
    scenario = base
    if rest:
        try:
            flat = flatten_overrides(rest)
            for k in flat:
                if k not in base.values():
                    raise ScenarioError(f"unknown field {show(k)}{suggest(k, (*STROKE_FIELDS, *base.values()))}; "
                                        "a stroke has a path, a colour and scenario keys "
                                        "('vangogh presets --keys' lists them)")
            scenario = base.with_overrides(flat, name=f"{base.name} stroke {index}")
            settings = {k: scenario.spec[k] for k in flat}
        except ScenarioError as exc:
            raise DrawingError(f"{where}{exc}") from None
    check_reach(points, scenario, where)
    return DrawingStroke(index, points, colour, scenario, settings, source)


def drawing_from_dict(data: Mapping[str, Any], *, source: str = "", base_dir: Path | None = None,
                      name: str | None = None) -> Drawing:
    """A drawing from its TOML-shaped mapping (see the module docstring)."""
    where = f"{source}: " if source else ""
    if not isinstance(data, Mapping):
        raise DrawingError(f"{where}a drawing must be a TOML table, not {type(data).__name__}")
    tops = (*DRAWING_KEYS, *META_KEYS, *dict.fromkeys(sec.split(".")[0] for sec in SECTIONS))
    for k in data:
        if k not in tops:
            raise DrawingError(f"{where}unknown key {show(k)}{suggest(k, tops)}; a drawing has "
                               f"{', '.join(META_KEYS)}, the scenario sections, [[stroke]] entries and svg")
    scenario_part = {k: v for k, v in data.items() if k not in DRAWING_KEYS}
    arm = scenario_part.get("arm")
    if "extends" not in scenario_part and not (isinstance(arm, Mapping) and "kind" in arm):
        scenario_part = {"extends": DEFAULT_BASE, **scenario_part}
    try:
        base = Scenario.from_dict(scenario_part, base_dir=base_dir, _source=source)
    except DrawingError:
        raise
    except ScenarioError as exc:
        text = str(exc)
        raise DrawingError(text if not source or text.startswith(source) else f"{where}{text}") from None
    raw_strokes = data.get("stroke", [])
    if not isinstance(raw_strokes, list):
        raise DrawingError(f"{where}stroke must be an array of tables ([[stroke]]), not {show(raw_strokes)}")
    strokes = [_stroke(raw, i, base, source) for i, raw in enumerate(raw_strokes, start=1)]
    if "svg" in data:
        from .svg import read_svg_strokes

        svg = data["svg"]
        if not isinstance(svg, str):
            raise DrawingError(f"{where}svg = {show(svg)} must be a string: the path of an SVG file")
        path = Path(svg) if base_dir is None or Path(svg).is_absolute() else base_dir / svg
        for raw in read_svg_strokes(path):
            strokes.append(_stroke(raw, len(strokes) + 1, base, str(path)))
    if not strokes:
        raise DrawingError(f"{where}no strokes: a drawing needs at least one [[stroke]] with a path and a colour")
    stem = Path(source).stem if source else "drawing"
    return Drawing(name or (base.name if base.name != "custom" else stem), base.description, base,
                   tuple(strokes), source)


def load_drawing(path: str | Path) -> Drawing:
    """Read a drawing: a TOML file (see the module docstring) or an SVG file (:mod:`.svg`: its strokes on
    the default scenario)."""
    p = Path(path)
    if p.suffix.lower() == ".svg":
        return drawing_from_dict({"svg": p.name}, source=str(p), base_dir=p.parent, name=p.stem)
    try:
        data = read_toml(p)
    except ScenarioError as exc:
        raise DrawingError(str(exc).replace("scenario file", "drawing")) from None
    return drawing_from_dict(data, source=str(p), base_dir=p.parent)


def drawing_from_toml_text(text: str, *, source: str = "<string>", base_dir: Path | None = None) -> Drawing:
    """A drawing from TOML text."""
    try:
        data = parse_toml(text, source)
    except ScenarioError as exc:
        raise DrawingError(str(exc)) from None
    return drawing_from_dict(data, source=source, base_dir=base_dir)


__all__ = ["COLOUR_RE", "DEFAULT_BASE", "DRAWING_KEYS", "Drawing", "DrawingError", "DrawingStroke", "META_KEYS", "STROKE_FIELDS",
           "check_reach", "colour_rgb", "drawing_from_dict", "drawing_from_toml_text", "load_drawing", "parse_colour",
           "parse_path", "reach"]
