#!/usr/bin/env python
"""The painting's speed line (issue 15): a 50-stroke painting simulated in under a minute on 2 cores.

    .venv/bin/python benchmarks/bench_painting.py [--strokes 50] [--repeats 3] [--extends s9-two-axis-curve]

A drawing of N curved strokes (the first N of examples/sunflower.toml, repeated with a shift along z
when it has fewer) is painted with ``vangogh_codegen.painting.paint`` on 1 and on 2 worker processes;
then canvas.png is composed and the GIF written (once). The medians are printed with the target
(PASS/MISS); nothing asserts on a time. ``--extends PRESET`` paints the same strokes on that preset
instead of the example's own (``s9-two-axis-curve``: the two-axis runner on the spatial arm). Run by ``make bench`` after benchmarks/bench.py.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

#: the target: a 50-stroke painting simulated in under this many seconds on 2 cores
TARGET_S = 60.0


def drawing_of(n: int, extends: str | None = None):
    """The example's strokes, shifted copies appended until there are ``n``."""
    import tomllib

    from vangogh_codegen.painting import drawing_from_dict

    path = REPO / "examples" / "sunflower.toml"
    data = tomllib.loads(path.read_text())
    base = data["stroke"]
    strokes = []
    while len(strokes) < n:
        shift = 2.0 * (len(strokes) // len(base))
        for s in base[: n - len(strokes)]:
            strokes.append({**s, "path": [[y, z + shift] for y, z in s["path"]]})
    if extends:
        data = {**data, "extends": extends}
    return drawing_from_dict({**data, "stroke": strokes}, source=str(path), base_dir=path.parent)


def _runner_name(drawing) -> str:
    from vangogh_codegen.painting import default_runner

    return default_runner(drawing).name


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strokes", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--extends", default=None, help="paint on this preset instead of the example's own")
    args = ap.parse_args(argv)
    from vangogh_codegen.painting import paint

    drawing = drawing_of(args.strokes, args.extends)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"# painting: {len(drawing.strokes)} strokes of examples/sunflower.toml on {drawing.base.name!r}, "
          f"runner {_runner_name(drawing)!r} (load {load:.2f}, {os.cpu_count()} cpus)\n")
    print("| what | median (s) | min (s) | target |")
    print("|---|---:|---:|---|")
    painting = None
    for workers in (1, 2):
        walls = []
        for _ in range(args.repeats):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                painting = paint(drawing, workers=workers)
                walls.append(time.perf_counter() - t0)
        med = statistics.median(walls)
        verdict = ("PASS" if med < TARGET_S else "MISS") + f" (< {TARGET_S:g} s)" if workers == 2 else ""
        print(f"| simulate {len(drawing.strokes)} strokes, {workers} worker(s) | {med:.2f} | {min(walls):.2f} | "
              f"{verdict} |")
    assert painting is not None
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        painting.canvas()
        t_canvas = time.perf_counter() - t0
        t0 = time.perf_counter()
        painting.write(Path(tmp) / "out")
        t_write = time.perf_counter() - t0
    print(f"| canvas.png composed | {t_canvas:.2f} | | |")
    print(f"| every file written (canvas, csv, 120-frame GIF) | {t_write:.2f} | | |")
    print(f"\n{painting.summary()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
