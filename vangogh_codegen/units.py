"""The one place where the thesis's units are converted to SI, and back for reports.

Everything inside vangogh-codegen is SI (docs/MODEL.md). The thesis speaks in mixed units
(docs/MODEL.md, Units): brush stiffness in N/cm, damping and friction in N s/cm,
paint in mL, brush geometry in mm, absorption eta in mL/(mm s), stroke quality in mL/cm, speeds in
cm/s, angles in degrees. Scenario files and ``--set`` overrides use the thesis's units; the scenario
layer converts them here, and reports convert SI results back here.

Two ways to use this module:

- the named factors below, ``<SI unit>_PER_<thesis unit>`` (``value_si = value * M_PER_MM``), for code
  that knows which quantity it holds;
- the unit registry :data:`UNITS` with :func:`to_si` / :func:`from_si`, keyed by the thesis's unit
  symbol (``to_si(0.4, "N/cm") == 40.0``), which the scenario key table uses.

Scaling by a power of ten is decimal-exact for Python numbers: ``to_si(0.4, "N/cm")`` is exactly
``40.0`` and ``from_si(5.0, "N s/cm")`` exactly ``0.05`` (the value's shortest repr is scaled as a
decimal, then rounded once), so presets give the SI numbers one would write by hand. For other
factors (degrees) ``from_si`` returns the shortest decimal that converts back to the same double
(``from_si(math.pi / 12, "deg") == 15.0``). NumPy arrays are scaled by plain multiplication.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal
from typing import Any

# ----------------------------------------------------------------------------------------------
# Named factors: SI value of one thesis unit
# ----------------------------------------------------------------------------------------------

M_PER_MM: float = 1e-3
"""mm -> m (brush length, width, thickness, h, a)."""

M_PER_CM: float = 1e-2
"""cm -> m (stroke length in reports)."""

M2_PER_CM2: float = 1e-4
"""cm^2 -> m^2 (paint area in reports)."""

M3_PER_ML: float = 1e-6
"""mL -> m^3 (brush capacity V_max, paint volume V)."""

RAD_PER_DEG: float = math.pi / 180.0
"""deg -> rad (joint angles; also deg/s -> rad/s for joint rates)."""

N_PER_M_PER_N_PER_CM: float = 1e2
"""N/cm -> N/m (brush spring k1 and snubber spring k2; thesis Table 4.2)."""

NS_PER_M_PER_NS_PER_CM: float = 1e2
"""N s/cm -> N s/m (snubber damper b2, Table 4.2; friction coefficients alpha, mu, Table 4.3)."""

M2_PER_S_PER_ML_PER_MM_S: float = 1e-3
"""mL/(mm s) -> m^2/s (absorption eta in Vdot = s_w eta beta, s_w in mm; Table 4.3)."""

M3_PER_M_PER_ML_PER_CM: float = 1e-4
"""mL/cm -> m^3/m (stroke quality phi = Vdot / v_y; thesis 5.3)."""

M_PER_S_PER_CM_PER_S: float = 1e-2
"""cm/s -> m/s (painting speed v_y; thesis 5.2, 5.3)."""

M_PER_S_PER_MM_PER_S: float = 1e-3
"""mm/s -> m/s (deformation rate d(delta)/dt)."""

QUALITY_GAIN_SI_PER_THESIS: float = 1e2
"""(cm/s)/(mL/cm) -> (m/s)/(m^3/m): the quality loop's gains (thesis 5.3: Kp = 100 -> 1e4 SI).

The same factor converts the integral gain (cm/s)/(mL/cm s) and the derivative gain
(cm/s) s/(mL/cm); the loop's anti-windup gain (mL/cm)/(cm/s) converts by its inverse, 1e-2.
"""

M2_PER_ML_PER_CM2_PER_ML: float = M2_PER_CM2 / M3_PER_ML
"""cm^2/mL -> m^2/m^3 (paint consumption in reports; 1e2)."""

# Report factors, the other way: thesis unit per SI unit (``value_report = value_si * ...``)

ML_PER_CM_PER_M3_PER_M: float = 1.0 / M3_PER_M_PER_ML_PER_CM
"""m^3/m -> mL/cm (paint quality phi): 1 m^3/m = 1e6 mL / 100 cm = 1e4 mL/cm."""

NS_PER_CM_PER_NS_PER_M: float = 1.0 / NS_PER_M_PER_NS_PER_CM
"""N s/m -> N s/cm (viscous coefficients sigma, alpha, mu, b2)."""

ML_PER_CM2_PER_M: float = M2_PER_CM2 / M3_PER_ML
"""m^3/m^2 -> mL/cm^2 (paint deposited per unit area)."""


# ----------------------------------------------------------------------------------------------
# Unit registry
# ----------------------------------------------------------------------------------------------


def _power_of_ten(factor: float) -> int | None:
    if factor <= 0:
        return None
    n = round(math.log10(factor))
    return n if factor == 10.0**n else None


@dataclass(frozen=True)
class Unit:
    """A thesis unit and its conversion to SI: ``value_si = factor * value``."""

    symbol: str
    """The thesis's (user-facing) symbol, e.g. ``"N/cm"``; ``""`` for dimensionless."""
    si_symbol: str
    """The SI symbol, e.g. ``"N/m"``."""
    factor: float
    """SI value of one thesis unit."""
    doc: str = ""
    """What the unit is used for."""

    def to_si(self, value: Any) -> Any:
        """Thesis unit -> SI (decimal-exact for power-of-ten factors on Python numbers)."""
        return _scale(value, self.factor, inverse=False)

    def from_si(self, value: Any) -> Any:
        """SI -> thesis unit (for reports and ``Scenario.to_toml``)."""
        return _scale(value, self.factor, inverse=True)

    @property
    def is_si(self) -> bool:
        return self.factor == 1.0


def _scale(value: Any, factor: float, inverse: bool) -> Any:
    if factor == 1.0:
        return value
    n = _power_of_ten(factor)
    if n is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
        v = float(value)
        if math.isfinite(v):
            d = Decimal(repr(v)).scaleb(-n if inverse else n)
            return float(d)
        return v
    if inverse and isinstance(value, (int, float)) and not isinstance(value, bool):
        return _shortest_inverse(float(value), factor)
    return value / factor if inverse else value * factor


def _shortest_inverse(v: float, factor: float) -> float:
    """The shortest decimal ``x`` with ``x * factor == v`` (so from_si(to_si(15, "deg")) == 15)."""
    raw = v / factor
    if not math.isfinite(raw):
        return raw
    for digits in range(1, 18):
        x = float(f"{raw:.{digits}g}")
        if x * factor == v:
            return x
    return raw


def _u(symbol: str, si_symbol: str, factor: float, doc: str) -> Unit:
    return Unit(symbol, si_symbol, factor, doc)


#: Thesis unit symbol -> :class:`Unit`. SI units appear with factor 1 so that every scenario key
#: names its unit here.
UNITS: dict[str, Unit] = {
    u.symbol: u
    for u in (
        # conversions
        _u("mm", "m", M_PER_MM, "brush geometry (Table 4.1, 4.2)"),
        _u("cm", "m", M_PER_CM, "stroke length (Table 4.6)"),
        _u("cm^2", "m^2", M2_PER_CM2, "paint area (Table 4.6)"),
        _u("mL", "m^3", M3_PER_ML, "brush capacity, paint volume (Table 4.1)"),
        _u("deg", "rad", RAD_PER_DEG, "joint angles (thesis 5.1.1)"),
        _u("deg/s", "rad/s", RAD_PER_DEG, "joint rates"),
        _u("N/cm", "N/m", N_PER_M_PER_N_PER_CM, "brush springs k1, k2 (Table 4.2)"),
        _u("N s/cm", "N s/m", NS_PER_M_PER_NS_PER_CM, "snubber damper b2, friction alpha, mu"),
        _u("mL/(mm s)", "m^2/s", M2_PER_S_PER_ML_PER_MM_S, "absorption eta (Table 4.3)"),
        _u("mL/cm", "m^3/m", M3_PER_M_PER_ML_PER_CM, "stroke quality phi (thesis 5.3)"),
        _u("cm/s", "m/s", M_PER_S_PER_CM_PER_S, "painting speed v_y (thesis 5.2)"),
        _u("mm/s", "m/s", M_PER_S_PER_MM_PER_S, "deformation rate"),
        _u("cm^2/mL", "m^2/m^3", M2_PER_ML_PER_CM2_PER_ML, "paint consumption (Table 4.6)"),
        _u("(cm/s)/(mL/cm)", "(m/s)/(m^3/m)", QUALITY_GAIN_SI_PER_THESIS,
           "quality loop proportional gain (thesis 5.3)"),
        _u("(cm/s)/(mL/cm s)", "(m/s)/(m^3/m s)", QUALITY_GAIN_SI_PER_THESIS,
           "quality loop integral gain"),
        _u("(cm/s) s/(mL/cm)", "(m/s) s/(m^3/m)", QUALITY_GAIN_SI_PER_THESIS,
           "quality loop derivative gain"),
        _u("(mL/cm)/(cm/s)", "(m^3/m)/(m/s)", 1.0 / QUALITY_GAIN_SI_PER_THESIS,
           "quality loop anti-windup (back-calculation) gain"),
        _u("deg/cm", "rad/m", RAD_PER_DEG / M_PER_CM, "brush angle change along the stroke (planar3)"),
        # SI units (factor 1)
        _u("", "", 1.0, "dimensionless"),
        _u("m", "m", 1.0, "length"),
        _u("kg", "kg", 1.0, "mass"),
        _u("kg m^2", "kg m^2", 1.0, "moment of inertia"),
        _u("m/s^2", "m/s^2", 1.0, "acceleration"),
        _u("N m", "N m", 1.0, "torque"),
        _u("N m s/rad", "N m s/rad", 1.0, "joint viscous damping"),
        _u("s", "s", 1.0, "time"),
        _u("Hz", "Hz", 1.0, "the controller's rate and its observer's bandwidth"),
        _u("1/s", "1/s", 1.0, "rate, proportional gain of the painting-speed loop"),
        _u("1/s^2", "1/s^2", 1.0, "integral gain of the painting-speed loop"),
        _u("1/s^3", "1/s^3", 1.0, "integral gain of the brush-angle loop (planar3)"),
        _u("s^2", "s^2", 1.0, "anti-windup gain of the brush-angle loop (planar3)"),
        _u("rad/s^2", "rad/s^2", 1.0, "angular acceleration (the brush-angle loop's saturation)"),
        _u("N", "N", 1.0, "force"),
        _u("N s/m", "N s/m", 1.0, "proportional gain of the deformation-rate loop"),
        _u("N/m", "N/m", 1.0, "integral gain of the deformation-rate loop"),
        _u("N s^2/m", "N s^2/m", 1.0, "derivative gain of the deformation-rate loop"),
        _u("m/(N s)", "m/(N s)", 1.0, "anti-windup gain of the deformation-rate loop"),
    )
}


def unit(symbol: str) -> Unit:
    """The :class:`Unit` of a thesis unit symbol; ``KeyError`` names the known symbols."""
    try:
        return UNITS[symbol]
    except KeyError:
        raise KeyError(f"unknown unit {symbol!r}; known: {sorted(UNITS)}") from None


def to_si(value: Any, symbol: str) -> Any:
    """Convert ``value`` from the thesis unit ``symbol`` to SI: ``to_si(12.8, "mL") == 1.28e-05``."""
    return unit(symbol).to_si(value)


def from_si(value: Any, symbol: str) -> Any:
    """Convert an SI ``value`` to the thesis unit ``symbol``: ``from_si(0.25, "cm") == 25.0``."""
    return unit(symbol).from_si(value)


__all__ = [
    "M2_PER_CM2",
    "M2_PER_ML_PER_CM2_PER_ML",
    "M2_PER_S_PER_ML_PER_MM_S",
    "M3_PER_ML",
    "M3_PER_M_PER_ML_PER_CM",
    "M_PER_CM",
    "M_PER_MM",
    "M_PER_S_PER_CM_PER_S",
    "M_PER_S_PER_MM_PER_S",
    "NS_PER_M_PER_NS_PER_CM",
    "N_PER_M_PER_N_PER_CM",
    "QUALITY_GAIN_SI_PER_THESIS",
    "RAD_PER_DEG",
    "UNITS",
    "Unit",
    "from_si",
    "to_si",
    "unit",
]
