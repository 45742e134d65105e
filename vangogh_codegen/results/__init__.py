"""Results as data: the sample table, events, the result of a run and its outputs table.

Below ``runtime`` (which returns these) and below ``report`` (which draws and writes them). NumPy,
``model`` and ``units`` only: no SymPy, no C, no matplotlib (tests/test_architecture.py checks it).
"""

from __future__ import annotations

from .outputs import OUTPUT_COLUMN, OUTPUT_COLUMNS, OUTPUT_KEYS, OutputColumn, compute_outputs, compute_outputs_with_notes
from .result import Event, SimulationResult
from .series import (
    CONTACT_NAMES,
    CONTACT_PHASES,
    PHASES,
    SERIES_DTYPE,
    SERIES_FIELDS,
    SERIES_UNITS,
    START,
    STATUSES,
    TERMINAL_PHASES,
    csv_column_name,
    empty_series,
    first_sample,
    is_contact,
    phase_index,
    phase_name,
    phase_names,
    series_columns,
    series_dtype,
    series_fields,
    series_from_block,
    series_from_columns,
    series_kind,
)

__all__ = [
    "CONTACT_NAMES", "CONTACT_PHASES", "Event", "OUTPUT_COLUMN", "OUTPUT_COLUMNS", "OUTPUT_KEYS", "OutputColumn",
    "PHASES", "SERIES_DTYPE", "SERIES_FIELDS", "SERIES_UNITS", "START", "STATUSES", "SimulationResult",
    "TERMINAL_PHASES", "compute_outputs", "compute_outputs_with_notes", "csv_column_name", "empty_series",
    "first_sample", "is_contact", "phase_index", "phase_name", "phase_names", "series_columns",
    "series_dtype", "series_fields", "series_from_block", "series_from_columns", "series_kind",
]
