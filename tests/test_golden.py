"""Every preset's run, bit for bit against tests/golden/presets.json (written before the model's layout
was rebuilt). A change that is meant to change the runs regenerates the file in its own commit, with the
reason (tests/golden/make_golden.py)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from conftest import needs_cc

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
sys.path.insert(0, str(GOLDEN_DIR))
import make_golden  # noqa: E402

GOLDEN = json.loads((GOLDEN_DIR / "presets.json").read_text())


def test_every_preset_has_a_golden_run():
    from vangogh_codegen.scenario import preset_names

    assert sorted(GOLDEN) == sorted(preset_names())


@needs_cc
@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_preset_run_is_bit_identical(name):
    got, want = make_golden.fingerprint(name), GOLDEN[name]
    for part in ("status", "outputs", "events", "n_samples", "fields", "series_sha256", "files_sha256"):
        assert got[part] == want[part], f"{name}: {part} differs from tests/golden/presets.json"
