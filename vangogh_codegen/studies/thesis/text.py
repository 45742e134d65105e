"""How numbers and names get into the report: never NaN, "n/a" for an undefined value."""

from __future__ import annotations

import math
import re
from typing import Any, Iterable, Sequence

NA = "n/a"


def g(v: float) -> str:
    return f"{v:g}"


def finite(v: Any) -> float | None:
    if v is None or isinstance(v, bool):
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def num(v: Any, digits: int = 2) -> str:
    f = finite(v)
    return NA if f is None else f"{f:.{digits}f}"


def pct(v: float | None, digits: int = 1) -> str:
    f = finite(v)
    return NA if f is None else f"{f:+.{digits}f} %"


def deviation_pct(project: Any, thesis: Any) -> float | None:
    """100 (project - thesis) / thesis, or None when either is undefined or the thesis's value is 0."""
    p, t = finite(project), finite(thesis)
    if p is None or t is None or t == 0:
        return None
    return 100.0 * (p - t) / t


def clean(text: str) -> str:
    """One line, and no bare 'nan' (the report never shows NaN)."""
    return re.sub(r"\bnan\b", "not-a-number", " ".join(str(text).split()), flags=re.IGNORECASE)


def value_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return g(v)
    return str(v)


def unit_text(unit: str) -> str:
    """An output column's unit as printed in the report: cm^2 -> cm², a dimensionless 1 -> –."""
    return "–" if unit == "1" else unit.replace("^2", "²")


def md_table(header: Sequence[str], rows: Iterable[Sequence[str]], align: str | None = None) -> str:
    align = align or "l" + "r" * (len(header) - 1)
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(lines)


def code(name: str) -> str:
    return f"`{name}`"
