"""Report layer: plots and the stroke on canvas, drawn from ``results``
(re-exported here for convenience).

No SymPy and no C here. ``plots`` and ``canvas`` import matplotlib (Agg backend) only when used.
"""

from __future__ import annotations

from typing import Any

from ..results import (
    CONTACT_PHASES,
    OUTPUT_KEYS,
    PHASES,
    SERIES_DTYPE,
    SERIES_FIELDS,
    SERIES_UNITS,
    START,
    STATUSES,
    TERMINAL_PHASES,
    Event,
    SimulationResult,
    compute_outputs,
    compute_outputs_with_notes,
    csv_column_name,
    empty_series,
    is_contact,
    phase_index,
    phase_name,
    phase_names,
    series_from_columns,
)

_LAZY = {
    "plot_run": "plots",
    "plot_comparison": "plots",
    "run_figure": "plots",
    "comparison_figure": "plots",
    "save_figure": "plots",
    "render_stroke": "canvas",
    "render_side_by_side": "canvas",
    "stroke_figure": "canvas",
    "side_by_side_figure": "canvas",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CONTACT_PHASES",
    "Event",
    "comparison_figure",
    "run_figure",
    "save_figure",
    "side_by_side_figure",
    "stroke_figure",
    "OUTPUT_KEYS",
    "PHASES",
    "SERIES_DTYPE",
    "SERIES_FIELDS",
    "SERIES_UNITS",
    "START",
    "STATUSES",
    "SimulationResult",
    "TERMINAL_PHASES",
    "compute_outputs",
    "compute_outputs_with_notes",
    "csv_column_name",
    "empty_series",
    "is_contact",
    "phase_index",
    "phase_name",
    "phase_names",
    "plot_comparison",
    "plot_run",
    "render_side_by_side",
    "render_stroke",
    "series_from_columns",
]
