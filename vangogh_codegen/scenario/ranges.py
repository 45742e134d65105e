"""Allowed ranges of scenario keys: ``(0, brush.length)``, ``[0, inf)``, ``[brush.z_min, inf)``.

An end of a range is a constant, a sum of other keys (in the checked key's unit) or a computed value;
:meth:`Interval.describe` writes the range with the referenced values, for error messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from .text import num_text, with_unit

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
        return self.label if not self.is_constant else num_text(self.const)

    def describe(self, values: Mapping[str, Any], unit: str) -> str:
        if self.is_constant:
            return num_text(self.const)
        v = self.value(values)
        text = f"{v:.6g}" if self.fn is not None and math.isfinite(v) else num_text(v)
        return f"{self.label} = {with_unit(text, unit)}"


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
            return with_unit(self.text(), unit)
        return self._brackets(self.lo.describe(values, unit), self.hi.describe(values, unit))


__all__ = ["Bound", "Interval"]
