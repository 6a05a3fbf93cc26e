"""The integrity report's flags, on hand-made classes: copied answers across arms, the paper's
published answers, identical sources, lelib calls and file reads, edited notebook metadata."""
from __future__ import annotations

import copy
import csv
import io
from pathlib import Path

import nbformat
import pytest
import sympy as sp

from lelib.grading import integrity as I
from lelib.teach.variants import CourseVariants, Variant

ROOT = Path(__file__).resolve().parents[1]
SECRET = "integrity tests' course secret"
CLASS = ["alice", "bob", "carol", "dave", "erin"]
ITEMS = ["m111", "m211", "m222", "m311", "m323", "QG3"]


@pytest.fixture(scope="module")
def arms():
    plan = CourseVariants("ME-451", SECRET, {"ps3-coefficients": True})
    # everyone the R–P–R structure, so that every item exists for every arm
    out, i = {}, 0
    while len(out) < len(CLASS):
        v = plan.variant("ps3-coefficients", f"x{i}")
        i += 1
        if v.structure == "rpr":
            out[CLASS[len(out)]] = v
    return out


def _own(v):
    return {n: v.reference(n) for n in ITEMS}


def test_copied_answers_are_flagged_with_the_classmate(arms):
    answers = {s: _own(v) for s, v in arms.items()}
    answers["bob"] = _own(arms["alice"])                 # bob hands in alice's answers
    flags = I.copied_answers(I.class_facts(answers, arms))
    assert [(f.student, f.kind, f.others) for f in flags] == [("bob", "another-arm", ("alice",))]
    # the facts travel as JSON (the grader keeps them in the autograded notebook)
    import json
    facts = I.class_facts(answers, arms)
    assert I.copied_answers(json.loads(json.dumps(facts))) == flags
    f = flags[0]
    assert set(f.where.split(", ")) == {n for n in ITEMS
                                        if sp.simplify(arms["alice"].reference(n) - arms["bob"].reference(n)) != 0}
    assert arms["alice"].arm_id in f.detail and arms["bob"].arm_id in f.detail


def test_a_single_constant_coincidence_is_not_a_flag(arms):
    answers = {s: _own(v) for s, v in arms.items()}
    # carol's m222 (= m2) written as dave's m2: a small constant anyone may hit by chance
    other = next(t for t in CLASS if arms[t].reference("m222") != arms["carol"].reference("m222"))
    answers["carol"]["m222"] = arms[other].reference("m222")
    assert I.copied_answers(I.class_facts(answers, arms)) == []
    # a q-dependent answer of a classmate is one
    answers["carol"]["m311"] = arms[other].reference("m311")
    flags = [f for f in I.copied_answers(I.class_facts(answers, arms)) if f.student == "carol"]
    assert len(flags) == 1 and other in flags[0].others and "m311" in flags[0].where


def test_the_papers_published_answers_are_flagged(arms):
    paper = Variant.paper()
    answers = {s: _own(v) for s, v in arms.items()}
    answers["erin"] = {n: paper.reference(n) for n in ITEMS}    # the worked solution, verbatim
    flags = [f for f in I.copied_answers(I.class_facts(answers, arms)) if f.student == "erin"]
    assert [f.kind for f in flags] == ["paper-arm"] and set(flags[0].where.split(", ")) == set(ITEMS)
    # wrong or own answers are not flagged at all
    answers["erin"] = {n: 7 * arms["erin"].reference(n) + 1 for n in ITEMS}
    assert [f for f in I.copied_answers(I.class_facts(answers, arms)) if f.student == "erin"] == []


def test_normalised_sources_ignore_layout_names_and_term_order():
    a = "m311 = m3*(l2 + q2 + l3*cos(q3))**2   # mine\n"
    b = "# derived by hand\nm311 = (q2 + l2 + cos(q3)*l3)**2 * m3"
    c = "x = m3*(l2 + q2 + l3*cos(q3))**2"
    d = "m311 = m3*(l2 + q2 - l3*cos(q3))**2"
    e = "m311 = m3*(-l3*cos(q3) + l2 + q2)**2"
    assert I.normalised_source(a) == I.normalised_source(b)
    assert I.normalised_source(a) != I.normalised_source(c.replace("x", "m311").replace("m3*", "m3 * 2*"))
    assert I.normalised_source(d) == I.normalised_source(e)
    assert I.normalised_source(a) != I.normalised_source(d)
    # renaming every name consistently does not hide a copy
    assert I.normalised_source("t = q2 + 1\nm211 = 3*t**2") == I.normalised_source("u = 1 + q2\nm211 = 3*u**2")
    assert I.normalised_source("def (") == "def ("


def test_identical_sources_across_students():
    tmpl = {"answer_m311": "# YOUR CODE HERE\nraise NotImplementedError()"}
    long = "m311 = Rational(3, 2)*(Rational(1, 2) + q2 + Rational(1, 4)*cos(q3))**2"
    sources = {
        "alice": {"answer_m311": long, "answer_m222": "m222 = 3"},
        "bob": {"answer_m311": long.replace(" ", "") + "  # ok", "answer_m222": "m222 = 3"},
        "carol": {"answer_m311": tmpl["answer_m311"]},
        "dave": {"answer_m311": tmpl["answer_m311"]},
        "erin": {"answer_m311": "m311 = 2*(q2 + cos(q3))**2 + Rational(1, 7)*q2"},
    }
    flags = I.identical_sources(sources, tmpl)
    assert [(f.student, f.where, f.others) for f in flags] == [
        ("alice", "answer_m311", ("bob",)), ("bob", "answer_m311", ("alice",))]


@pytest.mark.parametrize("src, kinds", [
    ("m311 = lelib.coefficient(arm.model, 'm311')", {"lelib-call"}),
    ("import lelib\nm311 = lelib.M_links(lelib.load_model('paper-3dof'))[2][0, 0]", {"lelib-call"}),
    ("from lelib import M_links as ml\nm311 = ml(x)[2][0, 0]", {"lelib-call"}),
    ("import lelib as L\nm111 = L.dynamics.coefficient(a, 'm111')", {"lelib-call"}),
    ("m311 = __import__('lelib').coefficient(a, 'm311')", {"lelib-call"}),
    ("m311 = open('../source/ps3-coefficients/ps3-coefficients.ipynb').read()", {"file-read"}),
    ("from pathlib import Path\nm3 = Path('x').read_text()", {"file-read"}),
    ("import os\nm3 = os.listdir('.')", {"file-read"}),
    ("s = 'gradebook.db'", {"file-read"}),
    ("m311 = m3*(l2 + q2 + l3*cos(q3))**2", set()),
    ("m311 = sp.expand(m3*(l2 + q2)**2)", set()),
    ("m311 = lelib.coefficient(  # broken\n", {"lelib-call"}),
])
def test_lelib_calls_and_file_reads_in_answer_cells(src, kinds):
    assert {k for k, _ in I.suspicious_calls(src)} == kinds
    flags = I.answer_cell_flags({"s": {"answer_m311": src}})
    assert {f.kind for f in flags} == kinds and all(f.where == "answer_m311" for f in flags)


def _release():
    nb = nbformat.read(str(ROOT / "assignments" / "source" / "ps3-coefficients" / "ps3-coefficients.ipynb"),
                       as_version=4)
    return nb


def test_edited_notebook_metadata_is_flagged():
    rel = _release()
    assert I.metadata_edits("s", rel, copy.deepcopy(rel)) == []
    sub = copy.deepcopy(rel)
    gid = lambda c: (c.metadata.get("nbgrader") or {}).get("grade_id")
    cells = {gid(c): c for c in sub.cells}
    sub.cells.remove(cells["test_m322"])                           # removed
    sub.cells.append(copy.deepcopy(cells["test_m111"]))            # duplicated
    cells["answer_m333"].metadata["nbgrader"]["grade_id"] = "answer_mine"   # id changed
    cells["test_k211"].metadata["nbgrader"]["points"] = 5          # points changed
    cells["test_s221"].source += "\nprint('hi')"                  # a locked cell edited
    sub.cells.append(nbformat.v4.new_code_cell("scratch = 1"))    # a plain cell: fine
    flags = I.metadata_edits("s", rel, sub)
    text = "\n".join(f.detail for f in flags)
    assert "cells removed: test_m322, answer_m333" in text         # in the release's order
    assert "cells duplicated: test_m111" in text
    assert "grade ids not in the release (changed or added): answer_mine" in text
    assert "test_k211: nbgrader metadata changed (points)" in text
    assert "test_s221: the locked cell's text was edited" in text
    assert len(flags) == 5 and {f.kind for f in flags} == {"metadata"}


def test_the_report_is_written_as_csv_and_html(tmp_path):
    flags = [I.Flag("bob", "another-arm", "m311", "right for <alice>'s arm", ("alice",)),
             I.Flag("bob", "metadata", "test_m322", "cells removed: test_m322"),
             I.Flag("erin", "lelib-call", "answer_m311", "lelib.coefficient")]
    rep = I.IntegrityReport("ps3-coefficients", flags, students=CLASS)
    csv_path, html_path = rep.write(tmp_path)
    assert csv_path.name == "integrity-ps3-coefficients.csv" and html_path.suffix == ".html"
    rows = list(csv.reader(io.StringIO(csv_path.read_text())))
    assert rows[0] == ["student", "kind", "where", "detail", "others"]
    assert rows[1:] == [["bob", "another-arm", "m311", "right for <alice>'s arm", "alice"],
                        ["bob", "metadata", "test_m322", "cells removed: test_m322", ""],
                        ["erin", "lelib-call", "answer_m311", "lelib.coefficient", ""]]
    page = html_path.read_text()
    assert "No score was changed" in page and "3 flag(s) for 2 of 5 student(s)" in page
    assert "&lt;alice&gt;" in page and "<alice>" not in page
    empty = I.IntegrityReport("ps1-transforms", [], students=CLASS).html_text()
    assert "Nothing to look at" in empty
