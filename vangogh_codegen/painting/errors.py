"""The painting's user error: a drawing that cannot be painted as written."""

from __future__ import annotations

from ..scenario import ScenarioError


class DrawingError(ScenarioError):
    """A drawing that cannot be painted as written; the message names the file, the stroke and the field
    (a ``ScenarioError``: the CLI's exit 2)."""


__all__ = ["DrawingError"]
