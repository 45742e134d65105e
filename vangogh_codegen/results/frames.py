"""Results as pandas DataFrames (pandas is an optional dependency: the extra ``pandas``).

``series_frame(result)``: one row per sample, the columns named as in ``timeseries.csv`` (``t_s``,
``q1_rad``, ..., :func:`series.csv_column_name`), ``phase`` a categorical of the phase names (modes, then
terminal outcomes), ``attrs["units"]`` the SI unit of every column. ``events_frame(result)``: one row
per event (``t_s``, ``phase``, ``from_phase``, ``guard``), as ``events.csv``.
"""

from __future__ import annotations

from typing import Any

from .series import PHASES, START, TERMINAL_PHASES, csv_column_name, phase_names, series_columns

#: the categories of a ``phase`` column: the modes in index order, then the terminal outcomes
PHASE_CATEGORIES: tuple[str, ...] = (*PHASES, *TERMINAL_PHASES.values())
PANDAS_HINT = "pip install 'vangogh-codegen[pandas]'"


def require_pandas() -> Any:
    """The pandas module, or an ImportError naming the optional dependency and how to install it."""
    try:
        import pandas
    except ImportError as exc:
        raise ImportError(f"to_pandas() needs pandas, an optional dependency: {PANDAS_HINT} ({exc})",
                          name="pandas") from None
    return pandas


def series_frame(result: Any) -> Any:
    pd = require_pandas()
    s = result.series
    kind = result.kind
    columns = series_columns(kind)
    data: dict[str, Any] = {}
    for name, _ in columns:
        if name == "phase":
            data[csv_column_name(name, kind)] = pd.Categorical(phase_names(s["phase"]), categories=PHASE_CATEGORIES)
        else:
            data[csv_column_name(name, kind)] = s[name].copy()
    df = pd.DataFrame(data)
    df.attrs["units"] = {csv_column_name(n, kind): unit or "" for n, unit in columns if n != "phase"}
    df.attrs.update(scenario_name=result.scenario_name, status=result.status)
    return df


def events_frame(result: Any) -> Any:
    pd = require_pandas()
    seen = [name for e in result.events for name in (e.phase, e.from_phase)]
    categories = list(dict.fromkeys([START, *PHASE_CATEGORIES, *seen]))
    df = pd.DataFrame({
        "t_s": [e.t for e in result.events],
        "phase": pd.Categorical([e.phase for e in result.events], categories=categories),
        "from_phase": pd.Categorical([e.from_phase for e in result.events], categories=categories),
        "guard": [int(e.guard) for e in result.events],
    })
    df.attrs["units"] = {"t_s": "s"}
    return df
