"""The project's exceptions: every error a user can cause or meet is one of these."""

from __future__ import annotations


class VangoghError(Exception):
    """Base class of vangogh-codegen's errors."""


class SimulationError(VangoghError):
    """A run that could not finish; ``result`` holds what was computed until then (or None)."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


class BuildError(VangoghError):
    """The generated C could not be compiled or loaded (no compiler, compiler error)."""


class CacheWarning(UserWarning):
    """The compile cache folder cannot be used; a private temporary folder is used instead."""
