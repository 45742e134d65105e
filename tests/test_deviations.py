"""The report's deviation analysis (``studies/thesis/deviations.py``) on hand-made runs: each entry's
numbers, its anchor and flag, the run's facts and the paragraph, against values and sentences worked
out by hand here; the list of known causes against the outputs that cite them and the project's docs.
No simulation: the fast judge of the module's mutation run (docs/MUTANTS.md); the whole report is
checked by tests/test_reproduce.py."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from vangogh_codegen.results import OUTPUT_COLUMN
from vangogh_codegen.results.result import Event
from vangogh_codegen.runs import RunOutcome
from vangogh_codegen.studies.thesis import deviations as dv
from vangogh_codegen.studies.thesis.data import QUALITY_KEYS, TABLE_KEYS
from vangogh_codegen.studies.thesis.plan import RunRecord, RunSpec

ROOT = Path(__file__).resolve().parents[1]
T51 = "Table 5.1 (open loop)"


def record(preset="s2", status="dry", events=(), **outputs):
    """A run of ``preset`` that ended with ``status``, its events (phase, from_phase) and outputs."""
    result = SimpleNamespace(events=[Event(ph, float(i), frm, 0) for i, (ph, frm) in enumerate(events)])
    return RunRecord(RunSpec(preset, preset), RunOutcome(status, "t = 20 s reached" if status != "dry" else "",
                                                         result, dict(outputs)))


def no_result(message="the scenario is invalid"):
    return RunRecord(RunSpec("s2", "s2"), RunOutcome("invalid", message))


# ---------------------------------------------------------------------------------------------
# Entry
# ---------------------------------------------------------------------------------------------

def test_entry_numbers():
    rec = record(total_time_s=6.5, paint_quality_mL_per_cm=0.4, reached_hard_point=True)
    e = dv.Entry(T51, "η = 0.2", rec, "total_time_s", 5.0)
    assert e.project == 6.5 and e.deviation == pytest.approx(30.0, abs=1e-12)  # 100 (6.5 - 5) / 5
    assert (e.label, e.unit, e.digits) == ("total time", "s", 2)
    assert dv.Entry(T51, "r", rec, "paint_area_cm2", 52.0).unit == "cm²"
    assert dv.Entry(T51, "r", rec, "paint_quality_mL_per_cm", 0.512).digits == 3
    assert dv.Entry(T51, "r", rec, "reached_hard_point", None).digits == 0  # a flag: no decimals
    assert dv.Entry(T51, "r", None, "total_time_s", 5.0).project is None
    assert dv.Entry(T51, "r", no_result(), "total_time_s", 5.0).project is None  # outputs all None
    assert dv.Entry(T51, "r", record(total_time_s=float("nan")), "total_time_s", 5.0).project is None
    e = dv.Entry(T51, "r", rec, "total_time_s", 5.0)
    assert (e.thesis_note, e.row_id) == ("", "")


def test_entry_flag_is_beyond_the_limit():
    """'Deviations beyond 10 %': 10 % itself is not flagged, 10.5 % is, either sign; no deviation, no flag."""
    def flagged(p, t):
        return dv.Entry(T51, "r", record(total_time_s=p), "total_time_s", t).flagged

    assert (100.0 * (11.0 - 10.0) / 10.0) == 10.0 and not flagged(11.0, 10.0)
    assert flagged(11.05, 10.0) and flagged(8.9, 10.0) and not flagged(9.5, 10.0)
    assert not flagged(None, 10.0) and not flagged(3.0, None) and not flagged(3.0, 0.0)


def test_entry_anchor():
    """The row's and output's words, lower case, every other run of characters one '-'; row_id replaces
    the row (Table 5.2's "control (−)" and "control (+)" slug alike)."""
    rec = record(total_time_s=1.0)
    assert dv.Entry(T51, "η = 0.2", rec, "total_time_s", 5.98).anchor == "dev-table-5-1-open-loop-0-2-total-time-s"
    minus = dv.Entry("Table 5.2", "control (−)", rec, "paint_area_cm2", 71.61, row_id="off")
    plus = dv.Entry("Table 5.2", "control (+)", rec, "paint_area_cm2", 52.48)
    assert minus.anchor == "dev-table-5-2-off-paint-area-cm2"
    assert plus.anchor == "dev-table-5-2-control-paint-area-cm2"


def test_entry_is_frozen_cause():
    c = next(iter(dv.known_causes().values()))
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.id = "x"


# ---------------------------------------------------------------------------------------------
# the run's facts
# ---------------------------------------------------------------------------------------------

CONTACT = ("spring", "approach")  # an event entering spring from approach (first touch)
LOST = ("approach", "spring")  # contact lost


def test_row_facts_of_a_run_that_did_it_all():
    rec = record(events=[("approach", "start"), CONTACT, ("snubber", "spring"), ("hard", "snubber"), ("dry", "hard")],
                 t_dry_s=5.984, t_hard_point_s=2.5, reached_hard_point=True)
    assert dv.row_facts(rec) == (
        "The run ended with a dry brush at 5.98 s, reached the hard point at 2.50 s and never lost contact.",
        (), ("unilateral",))


def test_row_facts_of_an_unfinished_run_that_lost_contact():
    rec = record(status="t_max", events=[("approach", "start"), CONTACT, LOST, CONTACT, LOST],
                 reached_hard_point=False)
    assert dv.row_facts(rec) == (
        "The run ended with status t_max (t = 20 s reached), never reached the hard point (the thesis's run "
        "does) and lost contact with the canvas 2 times.", ("unfinished", "unilateral"), ())


def test_row_facts_where_the_thesis_has_no_hard_point_either():
    rec = record(preset="s2-k2-0.6", events=[CONTACT, LOST], t_dry_s=7.0, reached_hard_point=False)
    assert dv.row_facts(rec) == ("The run ended with a dry brush at 7.00 s and lost contact with the canvas 1 time.",
                                 (), ())


def test_row_facts_reached_but_lost_contact():
    rec = record(events=[CONTACT, LOST, CONTACT], t_dry_s=6.0, t_hard_point_s=3.0, reached_hard_point=True)
    facts, ids, ruled_out = dv.row_facts(rec)
    assert facts.endswith("reached the hard point at 3.00 s and lost contact with the canvas 1 time.")
    assert ids == () and ruled_out == ()


def test_row_facts_without_a_run():
    assert dv.row_facts(None) == ("The run is not in the plan.", ("unfinished",), ())
    assert dv.row_facts(no_result()) == ("The run could not run: the scenario is invalid.", ("unfinished",), ())


# ---------------------------------------------------------------------------------------------
# the paragraph
# ---------------------------------------------------------------------------------------------

def row(rec, **thesis):
    return {k: dv.Entry(T51, "η = 0.2", rec, k, t) for k, t in thesis.items()}


def test_paragraph_of_a_following_output():
    """Average speed: project 5.00 vs thesis 4.00 (+25 %), it follows the stroke length (+20 %) and the
    total time (-4 %): both quoted; the run's causes first, then the output's, once each."""
    rec = record(total_time_s=5.76, stroke_length_cm=28.8, average_painting_speed_cm_s=5.0)
    entries = row(rec, total_time_s=6.0, stroke_length_cm=24.0, average_painting_speed_cm_s=4.0)
    e = entries["average_painting_speed_cm_s"]
    causes = dv.known_causes()
    got = dv.deviation_paragraph(e, entries, causes, ("unfinished", "typos"))
    assert got == (
        f'<a id="{e.anchor}"></a>**avg painting speed**: project 5.00 cm/s vs thesis 4.00 cm/s, +25.0 % (larger). '
        "Average painting speed is stroke length / total time, so it follows those two entries. "
        "Here: stroke length +20.0 %, total time -4.0 %. "
        "Candidate causes (not measured for this entry): [unfinished run](#cause-unfinished), "
        "[equation typos](#cause-typos), [unstated choices](#cause-calibration), "
        "[stroke-length measure](#cause-stroke_length).")
    # an entry it follows that is not in the row is left out of "Here"
    del entries["total_time_s"]
    assert "Here: stroke length +20.0 %. " in dv.deviation_paragraph(e, entries, causes, ())


def test_paragraph_of_the_derived_quality():
    """The derived thesis value says so, and cites 'derived' first; without the note it is not cited, and
    the causes after it still are; a ruled-out cause is left out."""
    rec = record(paint_quality_mL_per_cm=0.3)
    causes = dv.known_causes()
    e = dv.Entry(T51, "r", rec, "paint_quality_mL_per_cm", 0.512, "derived")
    got = dv.deviation_paragraph(e, {}, causes, (), ruled_out=("units",))
    assert got.startswith(f'<a id="{e.anchor}"></a>**paint quality**: project 0.300 mL/cm vs thesis 0.512 '
                          "(derived, see the table's note) mL/cm, -41.4 % (smaller). Paint quality is ")
    assert got.endswith("Candidate causes (not measured for this entry): [derived thesis value](#cause-derived), "
                        "[unstated choices](#cause-calibration), [stroke-length measure](#cause-stroke_length).")
    plain = dv.Entry(T51, "r", rec, "paint_quality_mL_per_cm", 0.512)
    got = dv.deviation_paragraph(plain, {}, causes, ())
    assert "vs thesis 0.512 mL/cm" in got and "derived" not in got
    assert got.endswith("[unit readings](#cause-units), [unstated choices](#cause-calibration), "
                        "[stroke-length measure](#cause-stroke_length).")


def test_paragraph_size_and_measured_causes():
    rec = record(paint_quality_mL_per_cm=0.0, total_time_s=3.0)
    causes = dv.known_causes()
    # a run that painted nothing: 0 against the thesis's 0.512 is smaller (-100 %)
    e = dv.Entry(T51, "r", rec, "paint_quality_mL_per_cm", 0.512)
    assert "project 0.000 mL/cm vs thesis 0.512 mL/cm, -100.0 % (smaller)." in dv.deviation_paragraph(e, {}, causes, ())
    e = dv.Entry(T51, "r", rec, "total_time_s", 5.98)
    got = dv.deviation_paragraph(e, {}, causes, ("unilateral",), measured="With X the time is 5.90 s.")
    assert got == (f'<a id="{e.anchor}"></a>**total time**: project 3.00 s vs thesis 5.98 s, -49.8 % (smaller). '
                   + dv.OUTPUT_CAUSES["total_time_s"][0] + " With X the time is 5.90 s.")
    # an output without a sentence of its own, and no causes: the first sentence only
    e = dv.Entry(T51, "r", record(t_dry_s=2.0), "t_dry_s", 1.0)
    assert dv.deviation_paragraph(e, {}, causes, ()) == (
        f'<a id="{e.anchor}"></a>**t dry**: project 2.000 s vs thesis 1.000 s, +100.0 % (larger).')


# ---------------------------------------------------------------------------------------------
# the known causes and the outputs' sentences
# ---------------------------------------------------------------------------------------------

def test_every_cause_is_cited_and_every_citation_known():
    causes = dv.known_causes()
    assert all(k == c.id for k, c in causes.items())
    cited = {i for _, ids in dv.OUTPUT_CAUSES.values() for i in ids}
    cited |= {i for r in (None, record(status="t_max", reached_hard_point=False)) for i in dv.row_facts(r)[1]}
    assert cited == set(causes)
    assert len({c.short for c in causes.values()}) == len(causes)


def test_output_sentences_name_what_the_output_follows():
    """Every table output has its sentence; an output's sentence names (by its label) each output it
    follows, and nothing follows itself."""
    assert set(dv.OUTPUT_CAUSES) == set(TABLE_KEYS) | set(QUALITY_KEYS)
    assert set(dv.FOLLOWS) <= set(dv.OUTPUT_CAUSES)
    for key, follows in dv.FOLLOWS.items():
        sentence = dv.OUTPUT_CAUSES[key][0].lower()
        assert follows and key not in follows
        for k in follows:
            label = OUTPUT_COLUMN[k].label
            assert label in sentence or label.replace("avg", "average") in sentence, (key, k)
    assert dv.FOLLOWS == {"average_painting_speed_cm_s": ("stroke_length_cm", "total_time_s"),
                          "paint_area_cm2": ("stroke_length_cm",), "paint_consumption_cm2_per_mL": ("paint_area_cm2",),
                          "paint_quality_mL_per_cm": ("stroke_length_cm",)}  # Table 4.6's definitions


#: English words of the report's prose that the project's docs do not happen to use
MORE_WORDS = set("""approached bounces choices deviates differently directly forth hence integral inherit inversely
inverted measure narrower paints ran slid speeds unfinished unstated varying amount simulink applied scale""".split())
#: the Greek letters the prose names quantities by
GREEK = set("αβηθμφ")


def _words(text):
    return re.findall(r"[^\W\d_]+", text)


def test_causes_prose_is_spelt_from_the_docs():
    """A typo check of the report's fixed prose (the causes' link text, title and text, the outputs'
    sentences): every word is one the project's docs (README.md, docs/*.md but the mutation notes) use,
    or one of MORE_WORDS; every sentence starts with a capital letter and ends with a full stop."""
    vocab = set(MORE_WORDS | GREEK)
    for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        if p.name != "MUTANTS.md":
            vocab |= {w.lower() for w in _words(p.read_text(encoding="utf-8"))}
    texts = [t for c in dv.known_causes().values() for t in (c.short, c.title, c.text)]
    texts += [s for s, _ in dv.OUTPUT_CAUSES.values()]
    unknown = {w for t in texts for w in _words(t) if w.lower() not in vocab}
    assert not unknown, f"words in no doc: {sorted(unknown)}"
    for c in dv.known_causes().values():
        assert c.title[0].isupper() and c.text[0].isupper() and c.text.endswith("."), c.id
        assert c.short == c.short.lower() or c.short[0].islower(), c.id
    for s, _ in dv.OUTPUT_CAUSES.values():
        assert s[0].isupper() and s.endswith("."), s


def test_causes_cite_docs_that_exist():
    """The docs/MODEL.md and docs/CALIBRATION.md sections the causes cite are there."""
    for c in dv.known_causes().values():
        for doc, sec in re.findall(r"(?:docs/)?((?:MODEL|CALIBRATION)\.md)(?:,)? (\d+)", c.text):
            text = (ROOT / "docs" / doc).read_text(encoding="utf-8")
            assert re.search(rf"^## {sec}\.", text, re.MULTILINE), (c.id, doc, sec)
