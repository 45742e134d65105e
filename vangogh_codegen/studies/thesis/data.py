"""The thesis's numbers (copied from the thesis, chapter 5) and the limits the report judges them by."""

from __future__ import annotations

#: Table 5.1's outputs, in the thesis's column order (labels, units, digits: ``results.OUTPUT_COLUMNS``).
TABLE_KEYS: tuple[str, ...] = ("total_time_s", "stroke_length_cm", "average_painting_speed_cm_s", "paint_area_cm2",
                               "paint_consumption_cm2_per_mL")
#: Table 5.2 adds these (the thesis prints neither; see ``checks.thesis_quality``).
QUALITY_KEYS: tuple[str, ...] = ("paint_quality_mL_per_cm", "paint_quality_cv")

#: Table 5.1 (thesis 5.1.3): eta -> (total time, stroke length, average paint speed, area, consumption).
THESIS_TABLE_5_1: dict[float, tuple[float, ...]] = {
    0.2: (5.98, 25.00, 4.17, 52.00, 4.06),
    0.3: (4.68, 16.67, 3.55, 34.66, 2.70),
    0.4: (3.75, 12.50, 3.33, 26.00, 2.03),
}
#: Table 5.2 (thesis 5.3): quality control off ("control (-)") / on ("control (+)").
THESIS_TABLE_5_2: dict[str, tuple[float, ...]] = {
    "off": (5.98, 34.42, 5.75, 71.61, 5.59),
    "on": (5.86, 25.23, 4.29, 52.48, 4.10),
}
#: Deviations larger than this (percent) get a paragraph in "Deviations from the thesis".
DEVIATION_LIMIT_PCT = 10.0
#: With the painting speed controlled, stroke length x eta must be constant within this (relative).
PRODUCT_TOLERANCE = 0.10
