"""The rate sweep of docs/CONTROLLER.md: `vangogh sil` on a preset at several controller rates, each
against the continuous loops' run (`vangogh simulate`), as a Markdown table.

    .venv/bin/python tools/sil_rates.py [--preset s6-quality-control] [--rates 1000,900,...] [--set k=v ...]

Columns: the rate, the run's status, the output farthest from the continuous run's and its relative
deviation, and the share of the stroke over which phi is within 5 % of its setpoint. The targets
(issue 14.3): every output within 2 %, phi in its band over >= 90 % of the stroke.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vangogh_codegen import Scenario, simulate  # noqa: E402
from vangogh_codegen.cli.common import parse_sets  # noqa: E402
from vangogh_codegen.sil import deviations, phi_in_band, sil  # noqa: E402

RATES = (1000, 900, 800, 700, 600, 500, 400)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="s6-quality-control")
    ap.add_argument("--rates", default=",".join(map(str, RATES)), help="Hz, comma-separated")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    scenario = Scenario.preset(args.preset).with_overrides(parse_sets(args.set))
    reference = simulate(scenario)
    print("| rate (Hz) | status | worst output | its deviation | phi within 5 % over | targets |")
    print("|---|---|---|---|---|---|")
    for rate in (float(r) for r in args.rates.split(",")):
        r = sil(scenario.with_overrides({"control.rate_hz": rate}), check=False)
        band = phi_in_band(r)
        if r.ok:
            d = deviations(r, reference)
            worst = max(d, key=d.get)
            ok = d[worst] < 0.02 and band >= 0.90
            print(f"| {rate:g} | {r.status} | {worst} | {100 * d[worst]:.2f} % | {100 * band:.1f} % | "
                  f"{'hold' if ok else 'missed'} |")
        else:
            print(f"| {rate:g} | {r.status} | - | - | - | refused: {r.message.split(': ', 1)[-1][:70]}... |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
