"""The :class:`Key` type of the scenario key table (``scenario/keys.py``): one key, how it is written (thesis
units), checked, converted and documented, and ``GROUPS``, the typed-view dataclasses a key's ``target`` fills.
"""

from __future__ import annotations

import json
import math
import numbers
import re
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, Mapping

import numpy as np

from vangogh_codegen.units import UNITS, from_si, to_si

from .params import (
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
from .ranges import Interval
from .text import ScenarioError, closest, num_text, show, with_unit

_FIELD_DEFAULT = object()

#: the value of a key that only some arm kinds read (a third joint's) when it is not set: it has no
#: default, the kinds that read it require it (``Scenario`` names the key); its SI value is also None
UNSET = None


def is_unset(value: Any) -> bool:
    """A key left unset (:data:`UNSET`)."""
    return value is UNSET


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
    "control.approach": ApproachControl,
    "sim": SimSettings,
}


@dataclass(frozen=True)
class Key:
    """One scenario key: how it is written (thesis units), checked, converted and documented."""

    name: str
    """``section.key`` as in the TOML file, e.g. ``"brush.k1"``."""
    kind: str
    """``"float"``, ``"bool"``, ``"choice"`` or ``"path"`` (a stroke's [y, z] points, planned into the
    Bezier chain of ``scenario/path.py``)."""
    target: str | None
    """``group.field`` of the SI dataclass it fills (see :data:`GROUPS`), e.g. ``"brush_type.k1"``;
    ``None`` if it fills none (it then needs an explicit default)."""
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
    loose: tuple[float, str] | None = None
    """(limit, reason): an allowed value above the limit warns (a tolerance too loose to trust)."""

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
        if self.kind == "path" and value is not UNSET:  # the planner: a polyline -> the Bezier chain
            from .path import path_parameters

            return path_parameters(np.array(value, dtype=float) * to_si(1.0, self.unit))
        return to_si(float(value), self.unit) if self.kind == "float" and value is not UNSET else value

    def from_si(self, value: Any) -> Any:
        return from_si(float(value), self.unit) if self.kind == "float" and value is not UNSET else value

    # -- parsing --------------------------------------------------------------------------------
    def _bad(self, value: Any, must: str) -> ScenarioError:
        unit = self.unit if self.kind == "float" and isinstance(value, (int, float)) else ""
        unit = unit if not isinstance(value, bool) else ""
        return ScenarioError(f"{self.name} = {with_unit(show(value), unit)} is not allowed: {must}")

    def allowed_text(self, values: Mapping[str, Any] | None = None) -> str:
        if self.kind == "path":
            return f"a list of at least 2 distinct [y, z] points ({self.unit})"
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
                match = closest(text, self.choices + tuple(aliases))
                hint = f" (did you mean {json.dumps(aliases.get(match, match))}?)" if match else ""
                raise self._bad(value, f"it must be {self.allowed_text()}{hint}")
            return text
        if self.kind == "path":
            return self._path(value, from_text)
        if self.kind == "bool":
            if isinstance(value, bool) or isinstance(value, np.bool_):  # NumPy's bool too
                return bool(value)
            if from_text and isinstance(value, str):
                t = value.strip().lower()
                if t in ("true", "yes", "on", "1"):
                    return True
                if t in ("false", "no", "off", "0"):
                    return False
            raise self._bad(value, "it must be true or false")
        # float
        if self.allowed:
            must = f"it must be a number in {with_unit(self.allowed_text(), self.unit)}"
        else:
            must = "it must be a finite number" + (f" ({self.unit})" if self.unit else "")
        if isinstance(value, bool) or isinstance(value, np.bool_):
            raise self._bad(value, must)
        if isinstance(value, str):
            if not from_text:
                raise self._bad(value, must + ", not a string")
            value = self._number_text(value, must)
        if not isinstance(value, numbers.Real):  # int, float and NumPy's numbers; not complex, Decimal
            raise self._bad(value, must)
        try:
            v = float(value)
        except OverflowError:  # an integer beyond a float's range (about 1.8e308)
            raise self._bad(value, must.replace("a number", "a finite number")
                            + " (this one is too large for a floating-point number)") from None
        if not math.isfinite(v):
            raise self._bad(v, must.replace("a number", "a finite number"))
        return v

    def _path(self, value: Any, from_text: bool) -> tuple[tuple[float, float], ...]:
        from .path import parse_points

        return parse_points(value, from_text, lambda must: self._bad(value, f"it must be {self.allowed_text()}{must}"))

    def _number_text(self, value: str, must: str) -> float:
        """A number as written on a command line: ``0.3``, ``-2``, ``1e-5``; a decimal comma and digit
        separators (``1_0``, which Python's float() reads as 10) are refused with a hint."""
        t = value.strip()
        if re.fullmatch(r"[+-]?\d*,\d+", t):
            raise self._bad(value, f"{must}; write a decimal point, not a comma ({t.replace(',', '.')})")
        if "_" in t:
            raise self._bad(value, f"{must}; write the digits without '_' separators ({t.replace('_', '')})")
        try:
            v = float(t)
        except ValueError:
            raise self._bad(value, must) from None
        if math.isinf(v) and "inf" not in t.lower():  # 1e999, 400 digits: beyond a float's range
            raise self._bad(value, must.replace("a number", "a finite number")
                            + " (this one is too large for a floating-point number)")
        return v

    def check(self, value: Any, values: Mapping[str, Any], *, constant: bool) -> None:
        """Check the allowed ranges (the constant ones, or those referring to other keys); a key left
        unset (:data:`UNSET`: a joint the arm kind does not have) has none."""
        if self.kind != "float" or value is UNSET:
            return
        for iv in self.allowed:
            if iv.is_constant != constant:
                continue
            if not iv.contains(float(value), values):
                reason = f" ({iv.reason})" if iv.reason else ""
                raise self._bad(value, f"it must be in {iv.describe(values, self.unit)}{reason}")

    def studied_warning(self, value: Any) -> str | None:
        if self.kind == "float" and self.loose is not None and float(value) > self.loose[0]:
            return (f"{self.name} = {with_unit(num_text(float(value)), self.unit)} is above "
                    f"{num_text(self.loose[0])}: {self.loose[1]}")
        if self.studied is None or self.kind != "float" or value is UNSET:
            return None
        lo, hi = self.studied
        if lo <= float(value) <= hi:
            return None
        src = f" ({self.studied_doc})" if self.studied_doc else ""
        return (f"{self.name} = {with_unit(num_text(float(value)), self.unit)} is outside the range "
                f"the thesis studied, {num_text(lo)} to {with_unit(num_text(hi), self.unit)}{src}")

    # -- defaults -------------------------------------------------------------------------------
    def default_value(self, values: Mapping[str, Any]) -> Any:
        if self.default is _FIELD_DEFAULT:
            assert self.target is not None, f"{self.name}: a key without a target needs a default"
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
        return show(self.default_value({}))


