"""The model's layout and names: what every other layer derives its lists from.

No SymPy, no NumPy: ``layout`` declares a painting model's states, parameters, observables, modes and
terminals; ``naming`` builds every generated symbol's name once.
"""

from .layout import (
    ModeSpec,
    PaintingLayout,
    Parameter,
    Quantity,
    State,
    Terminal,
    painting_layout,
)
from .naming import MODEL_PREFIX, MODELS

__all__ = ["MODELS", "MODEL_PREFIX", "ModeSpec", "PaintingLayout", "Parameter", "Quantity", "State", "Terminal",
           "painting_layout"]
