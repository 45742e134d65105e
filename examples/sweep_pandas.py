"""A sweep into pandas, and figures of your own: the canvas absorption eta against the stroke, on two
workers, then one run's series grouped by phase, drawn with matplotlib and saved as PNG and SVG.

    python examples/sweep_pandas.py [OUT_DIR]        (needs pandas: pip install 'vangogh-codegen[pandas]')
"""

import sys
from pathlib import Path

from matplotlib.figure import Figure

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.report import run_figure, save_figure
from vangogh_codegen.sweep import grid, run_sweep


def main(out: Path) -> None:
    base = Scenario.preset("s5-speed-control")
    sweep = run_sweep(base, grid({"canvas.eta": [0.15, 0.2, 0.25, 0.3, 0.35, 0.4]}), workers=2, progress=False)
    df = sweep.to_pandas()  # one row per run, the CSV's columns; status categorical; units in df.attrs
    print(df[["canvas.eta", "status", "stroke_length_cm", "paint_quality_mL_per_cm"]].to_string(index=False))
    print("units:", {k: df.attrs["units"][k] for k in ("canvas.eta", "stroke_length_cm")})
    dry = df[df["status"] == "dry"]

    fig = Figure(figsize=(6, 3.5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(dry["canvas.eta"], dry["stroke_length_cm"], "o-")
    ax.set_xlabel(f"absorption eta [{df.attrs['units']['canvas.eta']}]")
    ax.set_ylabel("stroke length [cm]")
    ax.set_title(f"{base.name}: a less absorbent canvas, a longer stroke")
    for fmt in ("png", "svg"):
        print("wrote", save_figure(fig, out / "stroke_length_vs_eta", fmt))

    result = simulate(base)
    series = result.to_pandas()  # t_s, phase (categorical), q1_rad, ..., the timeseries.csv columns
    by_phase = series.groupby("phase", observed=True).agg(samples=("t_s", "size"), t_from_s=("t_s", "min"),
                                                          t_to_s=("t_s", "max"))
    print(by_phase.to_string())
    fig = run_figure(result, "fig_quality")  # a figure of the report, restyled
    fig.axes[0].set_facecolor("0.97")
    print("wrote", save_figure(fig, out / "quality_restyled.pdf"))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
