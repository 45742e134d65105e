"""Write tests/golden/presets.json: every preset's outputs table, events and a hash of its series.

Run only when a change of the model is meant to change the runs (in its own commit, with the reason):
    .venv/bin/python tests/golden/make_golden.py
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import tempfile

import numpy as np

from vangogh_codegen import Scenario, simulate
from vangogh_codegen.scenario import preset_names

HERE = Path(__file__).resolve().parent


def fingerprint(name: str) -> dict:
    result = simulate(Scenario.preset(name), check=False)
    series = np.ascontiguousarray(result.series)
    return {
        "status": result.status,
        "outputs": {k: (repr(v) if isinstance(v, float) else v) for k, v in result.outputs.items()},
        "events": [[e.phase, e.from_phase, repr(float(e.t)), int(e.guard)] for e in result.events],
        "n_samples": int(len(series)),
        "fields": list(series.dtype.names),
        "series_sha256": hashlib.sha256(series.tobytes()).hexdigest(),
        "files_sha256": _file_hashes(result),
    }


def _file_hashes(result) -> dict:
    """The files ``result.write`` produces that hold no wall time (outputs.json carries stats)."""
    with tempfile.TemporaryDirectory() as tmp:
        result.write(tmp)
        return {n: hashlib.sha256((Path(tmp) / n).read_bytes()).hexdigest() for n in ("timeseries.csv", "events.csv")}


def golden() -> dict:
    return {name: fingerprint(name) for name in preset_names()}


if __name__ == "__main__":
    (HERE / "presets.json").write_text(json.dumps(golden(), indent=1, sort_keys=True) + "\n")
