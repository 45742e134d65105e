"""The scenario layer's errors and how its messages show values (one clear line per user error)."""

from __future__ import annotations

import difflib
import json
import math
import numbers
from typing import Any, Callable, Iterable

import numpy as np

#: longer values are shortened in messages (a 100 kB value is not echoed whole)
SHOW_LIMIT = 80


class ScenarioError(ValueError):
    """An impossible, unknown or malformed scenario value; the message names key, value and range."""


class ScenarioWarning(UserWarning):
    """A value outside the range the thesis studied (Tables 4.3, 4.4), or one without effect."""


def num_text(v: float) -> str:
    """60.0 -> '60', 0.3 -> '0.3', 1.28e-05 -> '1.28e-05', nan -> 'nan'."""
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if v == int(v) and abs(v) < 1e16:
        return str(int(v))
    return repr(float(v))


def shorten(text: str, limit: int = SHOW_LIMIT) -> str:
    """``text`` on one line (control characters escaped), or its start and its length when it is
    longer than ``limit``."""
    if not text.isprintable():
        text = "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)
    if len(text) <= limit:
        return text
    return f"{text[: limit - 20]}... ({len(text)} characters)"


def show(value: Any) -> str:
    """A value as the user wrote it (TOML-like), shortened when long."""
    if isinstance(value, bool) or isinstance(value, np.bool_):
        return "true" if value else "false"
    if isinstance(value, numbers.Real):
        try:
            return num_text(float(value))
        except OverflowError:  # an integer too large for a float: its digits, shortened
            digits = str(int(value))
            return digits if len(digits) <= 20 else f"{digits[:12]}... ({len(digits)} digits)"
    if isinstance(value, str):
        return shorten(json.dumps(value, ensure_ascii=False))
    return shorten(repr(value))


def with_unit(text: str, unit: str) -> str:
    return f"{text} {unit}" if unit else text


def closest(word: str, candidates: Iterable[str]) -> str | None:
    """The closest candidate (difflib), case-insensitively as a fallback; None if none is close."""
    cands = list(candidates)
    if len(word) > 2 * SHOW_LIMIT:  # nothing that long is close to a name (and difflib is quadratic)
        return None
    match = difflib.get_close_matches(word, cands, n=1, cutoff=0.6)
    if match:
        return match[0]
    lower = {c.lower(): c for c in cands}
    match = difflib.get_close_matches(word.lower(), list(lower), n=1, cutoff=0.6)
    return lower[match[0]] if match else None


def suggest(word: str, candidates: Iterable[str], quote: Callable[[str], str] = json.dumps) -> str:
    """' (did you mean "x"?)' or ''."""
    match = closest(word, candidates)
    return f" (did you mean {quote(match)}?)" if match else ""


__all__ = ["SHOW_LIMIT", "ScenarioError", "ScenarioWarning", "closest", "num_text", "shorten", "show", "suggest",
           "with_unit"]
