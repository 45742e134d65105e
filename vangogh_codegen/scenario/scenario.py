"""Scenarios: a thesis run as a TOML file (in the thesis's units) -> validated SI parameter sets.

A scenario is a set of *explicit settings* (``spec``: key -> value, in the thesis's units) on top of
defaults. Everything about a key lives in one table, :data:`KEYS` (name, unit, converter, allowed
range, the range the thesis studied, default, doc); parsing, validation, ``to_toml`` and
``vangogh presets --keys`` all read it.

Defaults: the selectors ``arm.robot`` (Table 4.5), ``brush.size`` (Table 4.1) and ``brush.type``
(Table 4.2) fill in the values of their table row (``brush.h`` = L/5 and ``brush.a`` = L/2 of the
brush length); a key set explicitly always wins over its selector. Every other key defaults to the
SI dataclass default of ``params.py`` (the thesis's chapter 5 base run), converted to thesis units.

Scenario files::

    description = "one line shown by `vangogh presets`"
    extends = "s2"            # optional: a preset name, or a path to another .toml (relative to this file)

    [canvas]
    eta = 0.3                 # mL/(mm s)

    [control.speed]
    enabled = true
    vy_cm_s = 6.0

Keys are ``section.key`` (``canvas.eta``, ``control.speed.kp``); ``vangogh presets --keys`` lists them.
Control keys whose unit is not SI carry it in their name (``rate_mm_s``, ``vy_cm_s``, ``phi_ml_cm``,
``umax_cm_s``, ``vy_min_cm_s``, ...); the gains are in the units the key table gives (the quality
loop's in the thesis's (cm/s)/(mL/cm), so its Kp = 100 is written as 100).
"""

from __future__ import annotations

import difflib
import json
import math
import tomllib
import warnings
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from vangogh_codegen.units import UNITS, from_si, to_si

from .params import (
    ARMS,
    A_FRACTION,
    BRUSH_SIZES,
    BRUSH_TYPES,
    H_FRACTION,
    LINK_MODELS,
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
    hybrid_parameter_dict,
    hybrid_parameter_vector,
    initial_state_vector,
)

PRESET_DIR = Path(__file__).resolve().parent / "presets"

#: Top-level entries of a scenario file that are not parameters.
META_KEYS: tuple[str, ...] = ("name", "description", "extends")


class ScenarioError(ValueError):
    """An impossible, unknown or malformed scenario value; the message names key, value and range."""


class ScenarioWarning(UserWarning):
    """A value outside the range the thesis studied (Tables 4.3, 4.4), or one without effect."""


# ----------------------------------------------------------------------------------------------
# Formatting
# ----------------------------------------------------------------------------------------------


def _num_text(v: float) -> str:
    """60.0 -> '60', 0.3 -> '0.3', 1.28e-05 -> '1.28e-05', nan -> 'nan'."""
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if v == int(v) and abs(v) < 1e16:
        return str(int(v))
    return repr(float(v))


def _show(value: Any) -> str:
    """A value as the user wrote it (TOML-like)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return _num_text(float(value))
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    return repr(value)


def _with_unit(text: str, unit: str) -> str:
    return f"{text} {unit}" if unit else text


def _closest(word: str, candidates: Iterable[str]) -> str | None:
    """The closest candidate (difflib), case-insensitively as a fallback; None if none is close."""
    cands = list(candidates)
    match = difflib.get_close_matches(word, cands, n=1, cutoff=0.6)
    if match:
        return match[0]
    lower = {c.lower(): c for c in cands}
    match = difflib.get_close_matches(word.lower(), list(lower), n=1, cutoff=0.6)
    return lower[match[0]] if match else None


def _suggest(word: str, candidates: Iterable[str], quote: Callable[[str], str] = json.dumps) -> str:
    """' (did you mean "x"?)' or ''."""
    match = _closest(word, candidates)
    return f" (did you mean {quote(match)}?)" if match else ""


# ----------------------------------------------------------------------------------------------
# Ranges
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Bound:
    """One end of an allowed range: a constant, a sum of other keys, or a computed value.

    All referenced keys share the unit of the key being checked (``brush.a`` < ``brush.length``).
    """

    const: float = 0.0
    terms: tuple[tuple[int, str], ...] = ()
    label: str = ""
    fn: Callable[[Mapping[str, Any]], float] | None = field(default=None, compare=False)

    @classmethod
    def parse(cls, text: str) -> "Bound":
        """``"0"``, ``"inf"``, ``"-inf"``, ``"brush.length"``, ``"brush.length - brush.h"``."""
        text = text.strip()
        try:
            return cls(const=float(text))
        except ValueError:
            pass
        terms: list[tuple[int, str]] = []
        sign = 1
        for tok in text.replace("-", " - ").replace("+", " + ").split():
            if tok in "+-":
                sign = -1 if tok == "-" else 1
            else:
                terms.append((sign, tok))
                sign = 1
        return cls(terms=tuple(terms), label=text)

    @property
    def is_constant(self) -> bool:
        return not self.terms and self.fn is None

    def references(self) -> tuple[str, ...]:
        return tuple(k for _, k in self.terms)

    def value(self, values: Mapping[str, Any]) -> float:
        if self.fn is not None:
            return float(self.fn(values))
        return self.const + sum(s * float(values[k]) for s, k in self.terms)

    def text(self) -> str:
        return self.label if not self.is_constant else _num_text(self.const)

    def describe(self, values: Mapping[str, Any], unit: str) -> str:
        if self.is_constant:
            return _num_text(self.const)
        v = self.value(values)
        text = f"{v:.6g}" if self.fn is not None and math.isfinite(v) else _num_text(v)
        return f"{self.label} = {_with_unit(text, unit)}"


@dataclass(frozen=True)
class Interval:
    """An allowed range ``(lo, hi)``, ``[lo, hi]``, ... with an optional reason."""

    lo: Bound
    hi: Bound
    lo_open: bool
    hi_open: bool
    reason: str = ""

    @classmethod
    def parse(cls, text: str, reason: str = "") -> "Interval":
        """``"(0, brush.length)"``, ``"[0, inf)"``, ``"[brush.z_min, inf)"``, ``"(0, 1]"``."""
        text = text.strip()
        if text[0] not in "([" or text[-1] not in ")]" or "," not in text:
            raise ValueError(f"bad interval {text!r}")
        lo, hi = text[1:-1].split(",")
        return cls(Bound.parse(lo), Bound.parse(hi), text[0] == "(", text[-1] == ")", reason)

    @property
    def is_constant(self) -> bool:
        return self.lo.is_constant and self.hi.is_constant

    def contains(self, v: float, values: Mapping[str, Any]) -> bool:
        lo, hi = self.lo.value(values), self.hi.value(values)
        ok_lo = v > lo if self.lo_open else v >= lo
        ok_hi = v < hi if self.hi_open else v <= hi
        return ok_lo and ok_hi

    def _brackets(self, lo: str, hi: str) -> str:
        return f"{'(' if self.lo_open else '['}{lo}, {hi}{')' if self.hi_open else ']'}"

    def text(self) -> str:
        return self._brackets(self.lo.text(), self.hi.text())

    def describe(self, values: Mapping[str, Any], unit: str) -> str:
        """The range with referenced values: ``(0, brush.length = 50 mm)``, ``[0, inf) N/cm``."""
        if self.is_constant:
            return _with_unit(self.text(), unit)
        return self._brackets(self.lo.describe(values, unit), self.hi.describe(values, unit))


def _tip_plus_brush(values: Mapping[str, Any]) -> float:
    """x of the brush tip at the initial joint angles (m): link tip x + brush length."""
    q1 = to_si(float(values["robot.q1"]), "deg")
    q2 = to_si(float(values["robot.q2"]), "deg")
    x = float(values["arm.L1"]) * math.cos(q1) + float(values["arm.L2"]) * math.cos(q1 + q2)
    return x + to_si(float(values["brush.length"]), "mm")


_CANVAS_OFF_START = Interval(
    Bound(label="tip x at (robot.q1, robot.q2) + brush.length", fn=_tip_plus_brush),
    Bound(const=math.inf),
    True,
    True,
    "the brush must start off the canvas",
)

# ----------------------------------------------------------------------------------------------
# The key table
# ----------------------------------------------------------------------------------------------

_FIELD_DEFAULT = object()

#: Group name of ``Key.target`` -> the SI dataclass it fills.
GROUPS: dict[str, type] = {
    "arm": ArmParameters,
    "brush_size": BrushSize,
    "brush_type": BrushType,
    "canvas": CanvasPaint,
    "paint": PaintTransfer,
    "robot": RobotInput,
    "control": ControlConfig,
    "control.deformation": DeformationRateControl,
    "control.speed": PaintingSpeedControl,
    "control.quality": QualityControl,
    "sim": SimSettings,
}


@dataclass(frozen=True)
class Key:
    """One scenario key: how it is written (thesis units), checked, converted and documented."""

    name: str
    """``section.key`` as in the TOML file, e.g. ``"brush.k1"``."""
    kind: str
    """``"float"``, ``"bool"`` or ``"choice"``."""
    target: str
    """``group.field`` of the SI dataclass it fills (see :data:`GROUPS`), e.g. ``"brush_type.k1"``."""
    doc: str
    unit: str = ""
    """The thesis unit (a :data:`vangogh_codegen.units.UNITS` symbol); ``""`` if dimensionless."""
    allowed: tuple[Interval, ...] = ()
    studied: tuple[float, float] | None = None
    """The range the thesis studied; a value outside it warns."""
    studied_doc: str = ""
    choices: tuple[str, ...] = ()
    aliases: tuple[tuple[str, str], ...] = ()
    default: Any = field(default=_FIELD_DEFAULT, compare=False)
    """A constant, a callable of the values resolved so far, or the dataclass field default."""
    default_doc: str = ""

    @property
    def section(self) -> str:
        return self.name.rsplit(".", 1)[0]

    @property
    def leaf(self) -> str:
        return self.name.rsplit(".", 1)[1]

    @property
    def si_unit(self) -> str:
        return UNITS[self.unit].si_symbol

    def to_si(self, value: Any) -> Any:
        return to_si(float(value), self.unit) if self.kind == "float" else value

    def from_si(self, value: Any) -> Any:
        return from_si(float(value), self.unit) if self.kind == "float" else value

    # -- parsing --------------------------------------------------------------------------------
    def _bad(self, value: Any, must: str) -> ScenarioError:
        unit = self.unit if self.kind == "float" and isinstance(value, (int, float)) else ""
        unit = unit if not isinstance(value, bool) else ""
        return ScenarioError(f"{self.name} = {_with_unit(_show(value), unit)} is not allowed: {must}")

    def allowed_text(self, values: Mapping[str, Any] | None = None) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(json.dumps(c) for c in self.choices)
        if not self.allowed:
            return "any finite number"
        if values is None:
            return " and ".join(iv.text() for iv in self.allowed)
        return " and ".join(iv.describe(values, self.unit) for iv in self.allowed)

    def coerce(self, value: Any, *, from_text: bool = False) -> Any:
        """Check the type of a user value (TOML or, with ``from_text``, a CLI string); no ranges."""
        if self.kind == "choice":
            if not isinstance(value, str):
                raise self._bad(value, f"it must be {self.allowed_text()}")
            text = value.strip().strip("'\"") if from_text else value
            text = dict(self.aliases).get(text, text)
            if text not in self.choices:
                aliases = dict(self.aliases)
                match = _closest(text, self.choices + tuple(aliases))
                hint = f" (did you mean {json.dumps(aliases.get(match, match))}?)" if match else ""
                raise self._bad(value, f"it must be {self.allowed_text()}{hint}")
            return text
        if self.kind == "bool":
            if isinstance(value, bool):
                return value
            if from_text and isinstance(value, str):
                t = value.strip().lower()
                if t in ("true", "yes", "on", "1"):
                    return True
                if t in ("false", "no", "off", "0"):
                    return False
            raise self._bad(value, "it must be true or false")
        # float
        if self.allowed:
            must = f"it must be a number in {_with_unit(self.allowed_text(), self.unit)}"
        else:
            must = "it must be a finite number" + (f" ({self.unit})" if self.unit else "")
        if isinstance(value, bool):
            raise self._bad(value, must)
        if isinstance(value, str):
            if not from_text:
                raise self._bad(value, must + ", not a string")
            try:
                value = float(value.strip())
            except ValueError:
                raise self._bad(value, must) from None
        if not isinstance(value, (int, float)):
            raise self._bad(value, must)
        v = float(value)
        if not math.isfinite(v):
            raise self._bad(v, must.replace("a number", "a finite number"))
        return v

    def check(self, value: Any, values: Mapping[str, Any], *, constant: bool) -> None:
        """Check the allowed ranges (the constant ones, or those referring to other keys)."""
        if self.kind != "float":
            return
        for iv in self.allowed:
            if iv.is_constant != constant:
                continue
            if not iv.contains(float(value), values):
                reason = f" ({iv.reason})" if iv.reason else ""
                raise self._bad(value, f"it must be in {iv.describe(values, self.unit)}{reason}")

    def studied_warning(self, value: Any) -> str | None:
        if self.studied is None or self.kind != "float":
            return None
        lo, hi = self.studied
        if lo <= float(value) <= hi:
            return None
        src = f" ({self.studied_doc})" if self.studied_doc else ""
        return (f"{self.name} = {_with_unit(_num_text(float(value)), self.unit)} is outside the range "
                f"the thesis studied, {_num_text(lo)} to {_with_unit(_num_text(hi), self.unit)}{src}")

    # -- defaults -------------------------------------------------------------------------------
    def default_value(self, values: Mapping[str, Any]) -> Any:
        if self.default is _FIELD_DEFAULT:
            group, attr = self.target.rsplit(".", 1)
            f = {f.name: f for f in fields(GROUPS[group])}[attr]
            si = f.default if f.default is not MISSING else f.default_factory()  # type: ignore[misc]
            return self.from_si(si)
        if callable(self.default):
            return self.default(values)
        return self.default

    def default_text(self) -> str:
        if self.default_doc:
            return self.default_doc
        return _show(self.default_value({}))


def _iv(*specs: str | tuple[str, str]) -> tuple[Interval, ...]:
    return tuple(Interval.parse(s) if isinstance(s, str) else Interval.parse(*s) for s in specs)


def _num(name: str, unit: str, target: str, allowed: tuple[Interval, ...], doc: str, **kw: Any) -> Key:
    return Key(name=name, kind="float", target=target, doc=doc, unit=unit, allowed=allowed, **kw)


def _flag(name: str, target: str, doc: str) -> Key:
    return Key(name=name, kind="bool", target=target, doc=doc)


def _choice(name: str, target: str, choices: Iterable[str], doc: str, **kw: Any) -> Key:
    return Key(name=name, kind="choice", target=target, doc=doc, choices=tuple(choices), **kw)


#: The selector tables: arm.robot -> Table 4.5, brush.size -> Table 4.1, brush.type -> Table 4.2.
_TABLES: dict[str, Mapping[str, Any]] = {"arm": ARMS, "size": BRUSH_SIZES, "type": BRUSH_TYPES}


def _row(table: str, selector: str, pick: Callable[[Any], float], unit: str) -> Callable:
    """Default from the selector's table row, in the key's thesis unit."""

    def default(values: Mapping[str, Any]) -> float:
        return from_si(float(pick(_TABLES[table][values[selector]])), unit)

    return default


_POS = _iv("(0, inf)")
_NONNEG = _iv("[0, inf)")
_ANY: tuple[Interval, ...] = ()


def _arm(attr: str, unit: str, allowed: tuple[Interval, ...], doc: str) -> Key:
    return _num(f"arm.{attr}", unit, f"arm.{attr}", allowed, doc,
                default=_row("arm", "arm.robot", lambda r: getattr(r, attr), unit),
                default_doc="from arm.robot (Table 4.5)")


def _size(attr: str, unit: str, doc: str) -> Key:
    return _num(f"brush.{attr}", unit, f"brush_size.{attr}", _POS, doc,
                default=_row("size", "brush.size", lambda r: getattr(r, attr), unit),
                default_doc="from brush.size (Table 4.1)")


def _stiff(attr: str, i: int, unit: str, doc: str) -> Key:
    return _num(f"brush.{attr}", unit, f"brush_type.{attr}", _NONNEG, doc,
                default=_row("type", "brush.type", lambda r: r[i], unit),
                default_doc="from brush.type (Table 4.2)")


_D, _S, _Q = "control.deformation", "control.speed", "control.quality"

#: Every scenario key, in file order. The single source for parsing, validation, docs and listings.
KEYS: tuple[Key, ...] = (
    # [arm] (Table 4.5)
    _choice("arm.model", "arm.model", LINK_MODELS,
            "link model: masses at the link ends, or at mid-link with inertia (MODEL.md 1)",
            aliases=(("center_of_mass", "centre_of_mass"), ("com", "centre_of_mass"),
                     ("pointmass", "point_mass")), default="centre_of_mass"),
    _choice("arm.robot", "arm.robot", tuple(ARMS), "Table 4.5 row that fills arm.L1 .. arm.I2",
            default="quanser"),
    _arm("L1", "m", _POS, "length of link 1"),
    _arm("L2", "m", _POS, "length of link 2"),
    _arm("m1", "kg", _POS, "mass of link 1"),
    _arm("m2", "kg", _POS, "mass of link 2"),
    _arm("I1", "kg m^2", _NONNEG, "inertia of link 1 about its centre of mass (centre_of_mass only)"),
    _arm("I2", "kg m^2", _NONNEG, "inertia of link 2 about its centre of mass (centre_of_mass only)"),
    _num("arm.g0", "m/s^2", "arm.g0", _NONNEG, "gravity, along -y"),
    # [brush] (Tables 4.1, 4.2; 3.27-3.31)
    _choice("brush.size", "brush_size.name", tuple(BRUSH_SIZES),
            "Table 4.1 row that fills brush.length, width, thickness, capacity",
            aliases=(("large", "long"), ("small", "short")), default="long"),
    _choice("brush.type", "brush_type.name", tuple(BRUSH_TYPES),
            "Table 4.2 row that fills brush.k1, k2, b2", default="hard"),
    _size("length", "mm", "brush length L_b"),
    _size("width", "mm", "brush width b_w (stroke width s_w = b_w z)"),
    _size("thickness", "mm", "brush thickness (not used by the planar model)"),
    _size("capacity", "mL", "paint capacity V_max (initial paint volume)"),
    _stiff("k1", 0, "N/cm", "spring constant, F_spring = k1 delta"),
    _stiff("k2", 1, "N/cm", "snubber spring constant, F_snubber = k2 (delta - a) + b2 dx"),
    _stiff("b2", 2, "N s/cm", "snubber damper constant"),
    _num("brush.h", "mm", "brush_type.h", _iv("(0, brush.length)"),
         "hard part of the brush; the hard point is at deformation brush.length - brush.h",
         default=lambda v: v["brush.length"] * H_FRACTION, default_doc="brush.length / 5 (Table 4.2)"),
    _num("brush.a", "mm", "brush_type.a",
         _iv("(0, brush.length)",
             ("(0, brush.length - brush.h)", "the snubber must engage before the hard point")),
         "deformation at which the snubber engages",
         default=lambda v: v["brush.length"] * A_FRACTION, default_doc="brush.length / 2 (Table 4.2)"),
    _num("brush.z_min", "", "paint.z_min", _iv("[1, inf)"),
         "stroke width / brush width without deformation (3.28)"),
    _num("brush.z_max", "", "paint.z_max", _iv("[brush.z_min, inf)"),
         "stroke width / brush width at full deformation (3.28, thesis 5.1.4)"),
    _num("brush.beta_min", "", "paint.beta_min", _iv("(0, 1]"),
         "deposition factor of a dry brush (3.30, thesis 5.1.5)"),
    _num("brush.beta_max", "", "paint.beta_max", _iv("[brush.beta_min, inf)"),
         "deposition factor of a wet brush (3.30)"),
    # [canvas] (Table 4.3; MODEL_NOTES.md 4)
    _num("canvas.x", "m", "canvas.x", (_CANVAS_OFF_START,),
         "canvas plane x = x_c (MODEL_NOTES.md 4: 29 cm / 8 cm from the brush tip in S1 / S2)"),
    _num("canvas.alpha", "N s/cm", "canvas.alpha", _iv("[0, canvas.mu]"),
         "minimum (wet-brush) viscous friction coefficient (3.26)",
         studied=(0.05, 0.2), studied_doc="Table 4.3; thesis 5.1.6 settles on 0.05-0.1"),
    _num("canvas.mu", "N s/cm", "canvas.mu", _NONNEG, "dry viscous friction coefficient (3.26)",
         studied=(0.1, 0.6), studied_doc="Table 4.3: 0.1-0.5; thesis 5.1.6 uses up to 0.6"),
    _num("canvas.eta", "mL/(mm s)", "canvas.eta", _NONNEG,
         "absorption coefficient, Vdot = s_w eta beta (3.31)",
         studied=(0.1, 0.6), studied_doc="Table 4.3"),
    # [robot] (Table 4.4, thesis 5.1.1)
    _num("robot.tau1", "N m", "robot.tau1", _ANY, "constant torque on joint 1",
         studied=(1.0, 5.0), studied_doc="Table 4.4"),
    _num("robot.tau2", "N m", "robot.tau2", _ANY, "constant torque on joint 2",
         studied=(1.0, 5.0), studied_doc="Table 4.4"),
    _num("robot.damping", "N m s/rad", "robot.damping", _NONNEG,
         "joint viscous damping d (both joints)", studied=(0.5, 1.0), studied_doc="Table 4.4"),
    _num("robot.q1", "deg", "robot.q1", _ANY, "initial angle of joint 1"),
    _num("robot.q2", "deg", "robot.q2", _ANY, "initial angle of joint 2"),
    _num("robot.dq1", "deg/s", "robot.dq1", _ANY, "initial rate of joint 1"),
    _num("robot.dq2", "deg/s", "robot.dq2", _ANY, "initial rate of joint 2"),
    # [control] (thesis 5.1.4, 5.2, 5.3; MODEL.md P 27-53)
    _num("control.t_f", "s", "control.t_f", _POS, "derivative filter time constant of all PIDs"),
    _flag(f"{_D}.enabled", f"{_D}.enabled", "deformation-rate PID on (thesis 5.1.4)"),
    _num(f"{_D}.rate_mm_s", "mm/s", f"{_D}.rate", _ANY, "desired deformation rate d(delta)/dt"),
    _num(f"{_D}.kp", "N s/m", f"{_D}.kp", _NONNEG, "proportional gain (force per rate error)"),
    _num(f"{_D}.ki", "N/m", f"{_D}.ki", _NONNEG, "integral gain"),
    _num(f"{_D}.kd", "N s^2/m", f"{_D}.kd", _NONNEG, "derivative gain"),
    _num(f"{_D}.umax", "N", f"{_D}.umax", _POS, "force saturation"),
    _num(f"{_D}.kaw", "m/(N s)", f"{_D}.kaw", _NONNEG, "back-calculation anti-windup gain"),
    _num(f"{_D}.land_mm_s", "mm/s", f"{_D}.land", _NONNEG,
         "landing rate: within ramp_mm of the hard point the setpoint falls linearly to it"),
    _num(f"{_D}.ramp_mm", "mm", f"{_D}.ramp", _POS, "landing distance before the hard point"),
    _flag(f"{_S}.enabled", f"{_S}.enabled", "painting-speed PID on (thesis 5.2)"),
    _num(f"{_S}.vy_cm_s", "cm/s", f"{_S}.vy", _ANY, "desired painting speed v_y"),
    _num(f"{_S}.kp", "1/s", f"{_S}.kp", _NONNEG, "proportional gain (thesis 5.2: Kp = 50)"),
    _num(f"{_S}.ki", "1/s^2", f"{_S}.ki", _NONNEG, "integral gain"),
    _num(f"{_S}.kd", "", f"{_S}.kd", _NONNEG, "derivative gain"),
    _num(f"{_S}.umax", "m/s^2", f"{_S}.umax", _POS, "saturation of the y-acceleration command"),
    _num(f"{_S}.kaw", "s", f"{_S}.kaw", _NONNEG, "back-calculation anti-windup gain"),
    _flag(f"{_Q}.enabled", f"{_Q}.enabled", "stroke-quality loop on (thesis 5.3)"),
    _num(f"{_Q}.phi_ml_cm", "mL/cm", f"{_Q}.phi", _POS, "desired stroke quality phi = Vdot / v_y"),
    _num(f"{_Q}.kp", "(cm/s)/(mL/cm)", f"{_Q}.kp", _NONNEG,
         "proportional gain (thesis 5.3: Kp = 100)"),
    _num(f"{_Q}.ki", "(cm/s)/(mL/cm s)", f"{_Q}.ki", _NONNEG, "integral gain"),
    _num(f"{_Q}.kd", "(cm/s) s/(mL/cm)", f"{_Q}.kd", _NONNEG, "derivative gain"),
    _num(f"{_Q}.umax_cm_s", "cm/s", f"{_Q}.umax", _POS, "saturation of the loop's output u_q"),
    _num(f"{_Q}.kaw", "(mL/cm)/(cm/s)", f"{_Q}.kaw", _NONNEG, "back-calculation anti-windup gain"),
    _num(f"{_Q}.def_gain", "", f"{_Q}.def_gain", _NONNEG,
         "share of u_q added to the deformation-rate setpoint"),
    _num(f"{_Q}.vy_min_cm_s", "cm/s", f"{_Q}.vy_min", _NONNEG, "lowest painting-speed setpoint"),
    _num(f"{_Q}.vy_max_cm_s", "cm/s", f"{_Q}.vy_max", _iv(f"[{_Q}.vy_min_cm_s, inf)"),
         "highest painting-speed setpoint"),
    _num(f"{_Q}.rate_min_mm_s", "mm/s", f"{_Q}.rate_min", _ANY, "lowest deformation-rate setpoint"),
    _num(f"{_Q}.rate_max_mm_s", "mm/s", f"{_Q}.rate_max", _iv(f"[{_Q}.rate_min_mm_s, inf)"),
         "highest deformation-rate setpoint"),
    # [sim]
    _num("sim.t_max", "s", "sim.t_max", _POS, "end time (the run ends earlier when the brush is dry)"),
    _num("sim.rtol", "", "sim.rtol", _iv("(0, 1)"), "relative tolerance of the integrator"),
    _num("sim.atol", "", "sim.atol", _POS, "absolute tolerance of the integrator (state units)"),
    _num("sim.dt_out", "s", "sim.dt_out", _iv("(0, sim.t_max]"), "sample interval of the output"),
    _num("sim.h_max", "s", "sim.h_max", _NONNEG, "largest integrator step (0 = unlimited)"),
    _num("sim.event_tol", "s", "sim.event_tol", _POS, "time tolerance of event location"),
    _num("sim.sing_eps", "", "sim.sing_eps", _iv("(0, 1)"),
         "singularity guard: the run stops when |sin q2| < sing_eps in contact"),
)

#: Key name -> :class:`Key`.
KEY_INDEX: dict[str, Key] = {k.name: k for k in KEYS}
#: Section names (``arm``, ``brush``, ..., ``control.deformation``).
SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(k.section for k in KEYS))


def _check_table() -> None:
    assert len(KEY_INDEX) == len(KEYS), "duplicate key"
    targets = [k.target for k in KEYS]
    assert len(set(targets)) == len(targets), "two keys fill one field"
    for group, cls in GROUPS.items():
        for f in fields(cls):
            nested = f"{group}.{f.name}" in GROUPS
            assert nested or f"{group}.{f.name}" in targets, f"no key fills {group}.{f.name}"
    for k in KEYS:
        assert k.unit in UNITS, f"{k.name}: unknown unit {k.unit!r}"
        for iv in k.allowed:
            for b in (iv.lo, iv.hi):
                for ref in b.references():
                    assert ref in KEY_INDEX and KEY_INDEX[ref].unit == k.unit, (k.name, ref)


_check_table()


def key(name: str) -> Key:
    """The :class:`Key` called ``name``; unknown names raise ScenarioError with a suggestion."""
    try:
        return KEY_INDEX[name]
    except KeyError:
        raise ScenarioError(f"unknown key {json.dumps(name)}{_suggest(name, KEY_INDEX)}; "
                            "'vangogh presets --keys' lists the keys") from None


def key_rows() -> list[dict[str, str]]:
    """One row per key (key, unit, default, allowed, studied, doc), for listings and docs."""
    rows = []
    for k in KEYS:
        studied = ""
        if k.studied is not None:
            studied = f"{_num_text(k.studied[0])}-{_num_text(k.studied[1])}"
        rows.append({
            "key": k.name,
            "unit": k.unit or ("-" if k.kind == "float" else k.kind),
            "default": k.default_text(),
            "allowed": k.allowed_text(),
            "studied": studied,
            "doc": k.doc,
        })
    return rows


def keys_markdown() -> str:
    """The key table as Markdown (for the docs)."""
    cols = ("key", "unit", "default", "allowed", "studied", "doc")
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in key_rows():
        lines.append("| " + " | ".join(f"`{r['key']}`" if c == "key" else r[c].replace("|", "\\|")
                                       for c in cols) + " |")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------------
# Reading dicts and files
# ----------------------------------------------------------------------------------------------


def _flatten(data: Mapping[str, Any], *, from_text: bool, where: str) -> dict[str, Any]:
    """Nested (TOML-shaped) or dotted mapping -> {key: coerced value}; meta keys are dropped."""
    out: dict[str, Any] = {}

    def walk(prefix: str, d: Mapping[str, Any]) -> None:
        for name, value in d.items():
            full = f"{prefix}.{name}" if prefix else str(name)
            if not prefix and full in META_KEYS:
                continue
            if isinstance(value, Mapping):
                if full not in SECTIONS:
                    secs = [s for s in SECTIONS if "." not in s or prefix]
                    raise ScenarioError(f"{where}unknown section [{full}]"
                                        f"{_suggest(full, secs, lambda s: f'[{s}]')}; "
                                        f"sections: {', '.join(f'[{s}]' for s in SECTIONS)}")
                walk(full, value)
            elif full in KEY_INDEX:
                out[full] = KEY_INDEX[full].coerce(value, from_text=from_text)
            elif full in SECTIONS:
                raise ScenarioError(f"{where}[{full}] must be a table, not {_show(value)}")
            else:
                raise ScenarioError(f"{where}unknown key {json.dumps(full)}"
                                    f"{_suggest(full, KEY_INDEX)}; "
                                    "'vangogh presets --keys' lists the keys")

    walk("", data)
    return out


@dataclass(frozen=True)
class _Loaded:
    name: str | None
    description: str
    spec: dict[str, Any]


def _meta(data: Mapping[str, Any], name: str, where: str) -> str | None:
    v = data.get(name)
    if v is not None and not isinstance(v, str):
        raise ScenarioError(f"{where}{name} = {_show(v)} is not allowed: it must be a string")
    return v


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc}") from None
    return _parse_toml(text, str(path))


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: malformed TOML: {exc}") from None


def _load(data: Mapping[str, Any], *, source: str, base_dir: Path | None,
          chain: tuple[str, ...]) -> _Loaded:
    """Resolve ``extends`` and flatten one scenario mapping."""
    where = f"{source}: " if source else ""
    name = _meta(data, "name", where)
    description = _meta(data, "description", where) or ""
    extends = _meta(data, "extends", where)
    own = _flatten(data, from_text=False, where=where)
    if extends is None:
        return _Loaded(name, description, own)
    base = _load_named(extends, base_dir=base_dir, chain=chain, where=where)
    spec = dict(base.spec)
    spec.update(own)
    return _Loaded(name, description or base.description, spec)


def _is_path(ref: str) -> bool:
    return ref.endswith(".toml") or "/" in ref or "\\" in ref


def _load_named(ref: str, *, base_dir: Path | None, chain: tuple[str, ...], where: str = "") -> _Loaded:
    if _is_path(ref):
        path = Path(ref)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
    else:
        path = _preset_path(ref, where=where)
    ident = str(path.resolve())
    if ident in chain:
        raise ScenarioError(f"{where}extends = {json.dumps(ref)} is not allowed: it makes a cycle "
                            f"({' -> '.join(Path(c).stem for c in chain + (ident,))})")
    data = _read_toml(path)
    return _load(data, source=str(path), base_dir=path.parent, chain=chain + (ident,))


def preset_names() -> list[str]:
    """Names of the bundled presets (the ``presets/*.toml`` stems), sorted."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml") if not p.stem.startswith("_"))


def _preset_path(name: str, where: str = "") -> Path:
    names = preset_names()
    if name not in names:
        raise ScenarioError(f"{where}unknown preset {json.dumps(name)}{_suggest(name, names)}; "
                            f"available presets: {', '.join(names)}")
    return PRESET_DIR / f"{name}.toml"


# ----------------------------------------------------------------------------------------------
# Scenario
# ----------------------------------------------------------------------------------------------


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return repr(float(value))
    return json.dumps(str(value), ensure_ascii=False)


class Scenario:
    """A validated scenario: explicit settings (thesis units) resolved into SI parameter sets.

    Build one with :meth:`preset`, :meth:`from_toml`, :meth:`from_dict` or :meth:`with_overrides`;
    a Scenario is immutable. Attributes: ``name``, ``description``, ``spec`` (the explicit settings,
    thesis units), the SI dataclasses ``arm``, ``brush_size``, ``brush_type``, ``canvas``, ``paint``,
    ``robot``, ``control``, ``sim``, and ``model`` (the link model).
    """

    __slots__ = ("name", "description", "_spec", "_values", "arm", "brush_size", "brush_type",
                 "canvas", "paint", "robot", "control", "sim")

    name: str
    description: str
    arm: ArmParameters
    brush_size: BrushSize
    brush_type: BrushType
    canvas: CanvasPaint
    paint: PaintTransfer
    robot: RobotInput
    control: ControlConfig
    sim: SimSettings

    def __init__(self, spec: Mapping[str, Any] | None = None, *, name: str = "custom",
                 description: str = "", _baseline: Mapping[str, Any] | None = None,
                 _quiet: bool = False) -> None:
        """``spec``: flat ``{"canvas.eta": 0.3, ...}`` in thesis units (strictly typed)."""
        clean = {}
        for k, v in dict(spec or {}).items():
            clean[k] = key(k).coerce(v)
        ordered = tuple((k.name, clean[k.name]) for k in KEYS if k.name in clean)
        values: dict[str, Any] = {}
        for k in KEYS:
            values[k.name] = clean[k.name] if k.name in clean else k.default_value(values)
        for constant in (True, False):
            for k in KEYS:
                k.check(values[k.name], values, constant=constant)
        parts = self._build(values)
        s = object.__setattr__
        s(self, "name", str(name))
        s(self, "description", str(description))
        s(self, "_spec", ordered)
        s(self, "_values", tuple(values.items()))
        for attr, part in parts.items():
            s(self, attr, part)
        if not _quiet:
            self._warn(values, _baseline)

    # -- construction ---------------------------------------------------------------------------
    @staticmethod
    def _build(values: Mapping[str, Any]) -> dict[str, Any]:
        groups: dict[str, dict[str, Any]] = {g: {} for g in GROUPS}
        for k in KEYS:
            group, attr = k.target.rsplit(".", 1)
            v = k.to_si(values[k.name])
            groups[group][attr] = v
        control = ControlConfig(
            deformation=DeformationRateControl(**groups["control.deformation"]),
            speed=PaintingSpeedControl(**groups["control.speed"]),
            quality=QualityControl(**groups["control.quality"]),
            **groups["control"],
        )
        return {
            "arm": ArmParameters(**groups["arm"]),
            "brush_size": BrushSize(**groups["brush_size"]),
            "brush_type": BrushType(**groups["brush_type"]),
            "canvas": CanvasPaint(**groups["canvas"]),
            "paint": PaintTransfer(**groups["paint"]),
            "robot": RobotInput(**groups["robot"]),
            "control": control,
            "sim": SimSettings(**groups["sim"]),
        }

    @staticmethod
    def _warn(values: Mapping[str, Any], baseline: Mapping[str, Any] | None) -> None:
        def changed(*names: str) -> bool:
            return baseline is None or any(baseline.get(n) != values[n] for n in names)

        for k in KEYS:
            msg = k.studied_warning(values[k.name])
            if msg and changed(k.name):
                warnings.warn(msg, ScenarioWarning, stacklevel=4)
        q, d, s = (f"control.{c}.enabled" for c in ("quality", "deformation", "speed"))
        if values[q] and not (values[d] or values[s]) and changed(q, d, s):
            warnings.warn(f"{q} = true has no effect: it acts through the setpoints of the "
                          f"deformation-rate and painting-speed loops, and both are off "
                          f"({d} = false, {s} = false)", ScenarioWarning, stacklevel=4)
        reach = (values["arm.L1"] + values["arm.L2"] + to_si(values["brush.length"], "mm"))
        if values["canvas.x"] >= reach and changed("canvas.x", "arm.L1", "arm.L2", "brush.length"):
            warnings.warn(f"canvas.x = {_num_text(values['canvas.x'])} m is beyond the reach of the "
                          f"arm and brush (arm.L1 + arm.L2 + brush.length = {_num_text(reach)} m): "
                          "the brush can never touch the canvas", ScenarioWarning, stacklevel=4)

    @classmethod
    def preset(cls, name: str) -> "Scenario":
        """A bundled preset (``presets/<name>.toml``); see :meth:`presets`."""
        _preset_path(name)  # unknown names raise, with a suggestion
        loaded = _load_named(name, base_dir=None, chain=())
        return cls(loaded.spec, name=name, description=loaded.description)

    @classmethod
    def presets(cls) -> dict[str, str]:
        """Preset name -> one-line description, sorted by name."""
        out = {}
        for n in preset_names():
            desc = _load_named(n, base_dir=None, chain=()).description
            out[n] = desc.strip().splitlines()[0] if desc.strip() else ""
        return out

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scenario":
        """Read a scenario file (thesis units); ``extends`` may name a preset or another file."""
        p = Path(path)
        data = _read_toml(p)
        loaded = _load(data, source=str(p), base_dir=p.parent,
                       chain=(str(p.resolve()),))
        return cls(loaded.spec, name=loaded.name or p.stem, description=loaded.description)

    @classmethod
    def from_toml_text(cls, text: str, *, source: str = "<string>",
                       base_dir: str | Path | None = None) -> "Scenario":
        """Like :meth:`from_toml`, from TOML text."""
        data = _parse_toml(text, source)
        return cls.from_dict(data, base_dir=base_dir, _source=source)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, name: str | None = None,
                  base_dir: str | Path | None = None, _source: str = "") -> "Scenario":
        """From a TOML-shaped mapping (sections as sub-dicts) or dotted keys, thesis units.

        Values must have the key's type (a number for a number); use :meth:`with_overrides` for
        strings from a command line.
        """
        if not isinstance(d, Mapping):
            raise ScenarioError(f"a scenario must be a mapping, not {type(d).__name__}")
        loaded = _load(d, source=_source, base_dir=Path(base_dir) if base_dir else Path.cwd(),
                       chain=())
        return cls(loaded.spec, name=name or loaded.name or "custom",
                   description=loaded.description)

    def with_overrides(self, overrides: Mapping[str, Any], *, name: str | None = None) -> "Scenario":
        """A new Scenario with some keys changed (thesis units).

        Strings are parsed to the key's type (``"0.3"``, ``"true"``), so ``--set key=value`` text
        can be passed as is. ``None`` removes an explicit setting (back to its default or selector
        row). Setting a selector (``brush.size``) re-derives the keys it fills unless they are set
        explicitly. Warnings are emitted only for values that changed.
        """
        spec = dict(self._spec)
        for raw_key, value in flatten_overrides(overrides).items():
            k = key(raw_key)
            if value is None:
                spec.pop(k.name, None)
            else:
                spec[k.name] = k.coerce(value, from_text=isinstance(value, str))
        return Scenario(spec, name=name or self.name, description=self.description,
                        _baseline=dict(self._values))

    # -- views ----------------------------------------------------------------------------------
    @property
    def spec(self) -> dict[str, Any]:
        """The explicit settings, key -> value in thesis units (file order)."""
        return dict(self._spec)

    def values(self) -> dict[str, Any]:
        """Every key's resolved value, in thesis units (file order)."""
        return dict(self._values)

    def get(self, name: str) -> Any:
        """One key's resolved value, in thesis units (``get("canvas.eta") == 0.2``)."""
        return dict(self._values)[key(name).name]

    def get_si(self, name: str) -> Any:
        """One key's resolved value, in SI."""
        return key(name).to_si(self.get(name))

    @property
    def model(self) -> str:
        """Link model: ``"point_mass"`` or ``"centre_of_mass"``."""
        return self.arm.model

    def hybrid_parameter_dict(self) -> dict[str, float]:
        """P as MODEL.md name -> SI value (``L_b``, ``x_c``, ``V_max``, ...)."""
        return hybrid_parameter_dict(self.arm, self.brush_size, self.brush_type, self.canvas,
                                     self.paint, self.robot, self.control, self.sim)

    def hybrid_parameters(self) -> np.ndarray:
        """P, the 56 SI entries in MODEL.md order."""
        return hybrid_parameter_vector(self.arm, self.brush_size, self.brush_type, self.canvas, self.paint,
                                       self.robot, self.control, self.sim)

    def arm_parameters(self) -> np.ndarray:
        """p = (L1, L2, m1, m2, I1, I2, g0), SI."""
        return self.arm.vector()

    def initial_state(self) -> np.ndarray:
        """The 18-entry initial state: q0 (rad), dq0 (rad/s), V = V_max, integrals 0."""
        return initial_state_vector(self.robot, self.brush_size)

    # -- writing --------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """TOML-shaped dict of name, description and the explicit settings (thesis units)."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        for full, value in self._spec:
            *path, leaf = full.split(".")
            d = out
            for p in path:
                d = d.setdefault(p, {})
            d[leaf] = value
        return out

    def to_toml(self) -> str:
        """The scenario as TOML: explicit settings as values, the rest as comments.

        ``Scenario.from_toml`` of the text gives an equal Scenario. Keys at their default or filled
        by a selector are written as comments with their resolved value, so the file lists the
        whole scenario and still follows ``brush.size`` etc. when edited.
        """
        spec = dict(self._spec)
        values = dict(self._values)
        lines = [
            f"# vangogh-codegen scenario {json.dumps(self.name)}. Values in the thesis's units;",
            "# 'vangogh presets --keys' lists every key. Commented keys show resolved defaults.",
            f"name = {_toml_value(self.name)}",
        ]
        if self.description:
            lines.append(f"description = {_toml_value(self.description)}")
        for section in SECTIONS:
            lines += ["", f"[{section}]"]
            for k in (k for k in KEYS if k.section == section):
                unit = f"  # {k.unit}" if k.unit else ""
                if k.name in spec:
                    lines.append(f"{k.leaf} = {_toml_value(spec[k.name])}{unit}")
                else:
                    note = ", ".join(x for x in (k.unit, k.default_doc) if x)
                    lines.append(f"# {k.leaf} = {_toml_value(values[k.name])}"
                                 + (f"  # {note}" if note else ""))
        return "\n".join(lines) + "\n"

    # -- identity -------------------------------------------------------------------------------
    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Scenario is immutable; use with_overrides() (tried to set {name!r})")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return (self.name, self.description, self._spec) == (other.name, other.description,
                                                              other._spec)

    def __hash__(self) -> int:
        return hash((self.name, self.description, self._spec))

    def __repr__(self) -> str:
        settings = ", ".join(f"{k}={_show(v)}" for k, v in self._spec)
        return f"Scenario(name={self.name!r}, {settings})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (_restore, (dict(self._spec), self.name, self.description))


def _restore(spec: dict[str, Any], name: str, description: str) -> Scenario:
    return Scenario(spec, name=name, description=description, _quiet=True)


def flatten_overrides(overrides: Mapping[str, Any]) -> dict[str, Any]:
    if not isinstance(overrides, Mapping):
        raise ScenarioError(f"overrides must be a mapping key -> value, not {type(overrides).__name__}")
    out: dict[str, Any] = {}

    def walk(prefix: str, d: Mapping[str, Any]) -> None:
        for name, value in d.items():
            full = f"{prefix}.{name}" if prefix else str(name)
            if isinstance(value, Mapping):
                walk(full, value)
            else:
                out[full] = value

    walk("", overrides)
    return out


__all__ = [
    "Bound",
    "GROUPS",
    "Interval",
    "KEYS",
    "KEY_INDEX",
    "Key",
    "META_KEYS",
    "PRESET_DIR",
    "SECTIONS",
    "Scenario",
    "ScenarioError",
    "ScenarioWarning",
    "key",
    "key_rows",
    "keys_markdown",
    "preset_names",
]
