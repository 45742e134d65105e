"""Strokes from a small SVG subset, read with the standard library (``xml.etree.ElementTree``).

What is read: every ``<path>`` element (at any depth), its ``d`` with the commands ``M``/``m``
(move: a new stroke), ``L``/``l`` (line) and ``C``/``c`` (cubic Bezier, sampled at
:data:`BEZIER_SAMPLES` points), and its colour, the ``stroke`` attribute or ``stroke:`` in its ``style``
(``#rrggbb`` or ``#rgb``). Each subpath (from an ``M`` to the next) is one stroke, in document order.
Coordinates: one SVG user unit is one millimetre; the canvas point of SVG point (x, y) is
z = x, y = -y (SVG's y points down, the canvas's up), so the SVG origin is the shoulder's height at
z = 0. Elements other than ``<path>`` are ignored; a ``transform`` attribute is refused (not
supported), so is any other path command. Errors name the file, the path element (counted from 1)
and the field.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from .errors import DrawingError

#: points sampled on each cubic Bezier segment (its end included, its start not)
BEZIER_SAMPLES = 16
#: SVG user units per cm (one user unit = 1 mm)
UNITS_PER_CM = 10.0

_TOKEN = re.compile(r"[A-Za-z]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_SHORT_HEX = re.compile(r"#([0-9a-fA-F])([0-9a-fA-F])([0-9a-fA-F])")


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _colour(el: ET.Element) -> str | None:
    value = el.get("stroke")
    style = el.get("style") or ""
    for part in style.split(";"):
        if ":" in part and part.split(":", 1)[0].strip() == "stroke":
            value = part.split(":", 1)[1].strip()
    if value is None:
        return None
    m = _SHORT_HEX.fullmatch(value.strip())
    return "#" + "".join(c * 2 for c in m.groups()) if m else value.strip()


def _bezier(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, p3: np.ndarray) -> np.ndarray:
    t = np.linspace(0.0, 1.0, BEZIER_SAMPLES + 1)[1:, None]
    return ((1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t ** 2 * p2 + t ** 3 * p3)


def parse_d(d: str, where: str) -> list[np.ndarray]:
    """The subpaths of a path's ``d`` (M, L, C and their relative forms), each (n, 2) in user units."""
    tokens = _TOKEN.findall(d)
    if "".join(tokens).replace(" ", "") != re.sub(r"[\s,]+", "", d):
        bad = re.sub(r"[\s,]+", " ", _TOKEN.sub(" ", d)).strip()
        raise DrawingError(f"{where}d: cannot read {bad[:20]!r}: the subset is M, L, C with numbers")
    subpaths: list[list[np.ndarray]] = []
    cur = np.zeros(2)
    cmd = None
    i = 0

    def numbers(k: int) -> np.ndarray:
        nonlocal i
        vals = tokens[i:i + k]
        if len(vals) < k or any(v.isalpha() for v in vals):
            raise DrawingError(f"{where}d: the command {cmd} needs {k} numbers")
        i += k
        return np.array([float(v) for v in vals]).reshape(-1, 2)

    while i < len(tokens):
        if tokens[i].isalpha():
            cmd = tokens[i]
            i += 1
            if cmd not in "MmLlCc":
                raise DrawingError(f"{where}d: the command {cmd!r} is not supported (the subset is M, L, C)")
        elif cmd is None:
            raise DrawingError(f"{where}d: it must start with M")
        rel = cmd.islower()
        if cmd in "Mm":
            p = numbers(2)[0] + (cur if rel and subpaths else 0)
            subpaths.append([p[None]])
            cur = p
            cmd = "l" if rel else "L"  # further pairs after a move are lines
        elif not subpaths:
            raise DrawingError(f"{where}d: it must start with M")
        elif cmd in "Ll":
            p = numbers(2)[0] + (cur if rel else 0)
            subpaths[-1].append(p[None])
            cur = p
        else:
            c = numbers(6) + (cur if rel else 0)
            subpaths[-1].append(_bezier(cur, c[0], c[1], c[2]))
            cur = c[2]
    return [np.vstack(s) for s in subpaths]


def read_svg_strokes(path: Path) -> list[dict[str, Any]]:
    """The strokes of an SVG file as ``[[stroke]]`` tables (``path`` in cm, ``colour``)."""
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise DrawingError(f"{path}: no such SVG file") from None
    except (OSError, ET.ParseError) as exc:
        raise DrawingError(f"{path}: not an SVG file: {exc}") from None
    if _local(root.tag) != "svg":
        raise DrawingError(f"{path}: not an SVG file: its root element is <{_local(root.tag)}>, not <svg>")
    out: list[dict[str, Any]] = []
    n = 0
    for el in root.iter():
        if "transform" in el.attrib:
            raise DrawingError(f"{path}: <{_local(el.tag)}> has a transform, which the subset does not support: "
                               "write the coordinates in place (1 unit = 1 mm)")
        if _local(el.tag) != "path":
            continue
        n += 1
        where = f"{path}: path {n}" + (f" (id {el.get('id')!r})" if el.get("id") else "") + ": "
        colour = _colour(el)
        if colour is None:
            raise DrawingError(f"{where}no stroke colour: give it stroke=\"#rrggbb\"")
        for sub in parse_d(el.get("d") or "", where):
            pts = np.column_stack([-sub[:, 1], sub[:, 0]]) / UNITS_PER_CM  # (y, z) in cm
            out.append({"path": pts.tolist() if len(sub) else [], "colour": colour})
    return out


__all__ = ["BEZIER_SAMPLES", "UNITS_PER_CM", "parse_d", "read_svg_strokes"]
