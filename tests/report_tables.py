"""A reader of REPORT.md's tables for tests/test_reproduce.py (by header, not by position), and of the
thesis's own Tables 5.1 and 5.2 from its text (shared/thesis.txt), independent of the study's data."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

#: the thesis's column headers (thesis.txt, Tables 5.1 and 5.2) -> output keys: read off the thesis
THESIS_COLUMNS = {
    "total time (s)": "total_time_s",
    "stroke length (cm)": "stroke_length_cm",
    "average paint speed (cm/s)": "average_painting_speed_cm_s",
    "paint area (cm2)": "paint_area_cm2",
    "paint consumption (cm2/mL)": "paint_consumption_cm2_per_mL",
}


@dataclass
class Table:
    heading: str  # the nearest heading above it
    chapter: str  # the nearest level-2 heading above it
    header: list[str]
    rows: list[dict[str, str]]
    runs: dict[str, str]  # group cell -> run name, from the "Runs:" list under the table
    line: int


def cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def tables(text: str) -> list[Table]:
    lines = text.splitlines()
    out, heading, chapter, i = [], "", "", 0
    while i < len(lines):
        if lines[i].startswith("#"):
            heading = lines[i].lstrip("#").strip()
            if lines[i].startswith("## "):
                chapter = heading
        if lines[i].startswith("|") and i + 1 < len(lines) and re.match(r"^\|[\s:|-]+\|$", lines[i + 1]):
            header, start, rows = cells(lines[i]), i, []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(dict(zip(header, cells(lines[i]))))
                i += 1
            runs = {}
            j = i
            while j < len(lines) and not lines[j].startswith(("#", "|")):
                m = re.match(r"^- (.+?): run `([^`]+)`", lines[j])
                if m:
                    runs[m.group(1)] = m.group(2)
                j += 1
            out.append(Table(heading, chapter, header, rows, runs, start))
            continue
        i += 1
    return out


def comparison_tables(text: str) -> list[Table]:
    """The tables with thesis / project / deviation columns, their group column forward-filled."""
    found = [t for t in tables(text) if {"thesis", "project", "deviation"} <= set(t.header)]
    for t in found:
        group = t.header[0]
        last = ""
        for r in t.rows:
            last = r[group] = r[group] or last
    return found


DEV = re.compile(r"^(\*\*)?(\[)?([+-]\d+\.\d) %(\]\(#([^)]+)\))?(\*\*)?$")


def deviation(cell: str) -> tuple[float, str | None, bool] | None:
    """(deviation in %, anchor or None, bold) of a deviation cell; None for "n/a"."""
    if cell == "n/a":
        return None
    m = DEV.match(cell)
    assert m, f"a deviation cell that is neither a signed percentage nor n/a: {cell!r}"
    bold = bool(m.group(1)) and bool(m.group(6))
    return float(m.group(3)), m.group(5), bold


def thesis_text() -> Path | None:
    """The thesis's Tables 5.1 and 5.2 as printed: a verbatim excerpt kept in tests/data (the project is
    self-contained), or $VANGOGH_THESIS_TXT (the whole text) when set."""
    import os

    env = os.environ.get("VANGOGH_THESIS_TXT")
    path = Path(env) if env else Path(__file__).resolve().parent / "data" / "thesis_tables.txt"
    return path if path.is_file() else None


def thesis_tables(text: str) -> dict[str, dict[str, dict[str, float]]]:
    """{"5.1": {"0.2": {key: value}}, "5.2": {"control (-)": {...}}} from the thesis's tab-separated tables."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"^Tab\. (5\.[12]):", line)
        if not m:
            continue
        j = i - 1
        while j > 0 and not lines[j].strip():
            j -= 1
        body = []
        while j > 0 and "\t" in lines[j] and not lines[j].startswith("Outputs"):
            body.insert(0, [c.strip() for c in lines[j].split("\t") if c.strip()])
            j -= 1
        header, data = body[0], body[1:]
        keys = [THESIS_COLUMNS[h] for h in header[1:]]
        out[m.group(1)] = {row[0]: dict(zip(keys, map(float, row[1:]))) for row in data}
    return out
