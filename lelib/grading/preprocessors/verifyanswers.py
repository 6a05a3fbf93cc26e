"""VerifyAnswers — the verdict of every autograded test cell, computed outside the student's kernel.

The hidden line ``submit_answer(name, value)`` of the instructor's test (read from the
gradebook before the notebook ran, :mod:`lelib.grading.instructor`, never from the submission)
names the answers the cell grades; the kernel's output
only supplies the serialized answers (:mod:`lelib.grading.answers`), which are rebuilt safely and
checked by :mod:`lelib.teach.checker` in this process.  The cell's outputs are replaced by the
verdict — no kernel traceback, hidden test line or reference reaches the feedback — so redefining
``lelib``, the checker, ``sympy``, builtins or IPython inside the submission cannot raise a score.

A test cell whose source hands no answer to the grader has no verdict that can be computed
outside the kernel: it scores 0, says so in its output, and is logged with the marker
:data:`UNVERIFIABLE` (``lelib grade`` reports it) — nothing is ever scored from the kernel.

With per-student variants (the course's ``LelibVariants`` plan, :mod:`lelib.grading.variantplan`)
each answer is checked against the arm of the submission's student, recomputed here from the
course secret (:func:`lelib.grading.variantgrading.submission_variant`) — never the table the
student's kernel read — and the facts the integrity report compares are kept in the test
cell's metadata (``cell.metadata["lelib"]["integrity"]``; not shown in feedback).
"""
from __future__ import annotations

import json
import re

import nbformat
from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets import Bool, Float

from ...i18n import gettext as _, edition_of, use
from ...teach import checker
from ...teach.checker.timelimit import Timeout, time_limit
from .. import answers
from ..instructor import cells_of
from ..variantgrading import FACTS_KEY, facts_of, grading_exercise, submission_variant
from ..variantplan import load_plan
from .outputs import error_output

__all__ = ["VerifyAnswers", "submitted_names", "UNVERIFIABLE"]

UNVERIFIABLE = "lelib-unverifiable-cell"

_SUBMIT = re.compile(r"""submit_answer\(\s*(['"])([A-Za-z][A-Za-z0-9_]*)\1""")


def submitted_names(source):
    """Answer names a test cell's (instructor) source hands to the grader, in order."""
    seen = []
    for m in _SUBMIT.finditer(source or ""):
        if m.group(2) not in seen:
            seen.append(m.group(2))
    return seen


class VerifyAnswers(NbGraderPreprocessor):
    """Score autograded test cells from their submitted answers, checked outside the kernel."""

    enabled = Bool(True).tag(config=True)
    time_limit = Float(30.0, help="seconds to check one answer").tag(config=True)

    # verdicts are pure functions of (arm, name, serialized answer): a class mostly repeats a few
    _verdicts = {}
    _plans = {}

    def preprocess(self, nb, resources):
        notebook_id = resources["nbgrader"]["notebook"]
        cells = self._cells = cells_of(resources)
        self._sources = {name: c["source"] for name, c in cells.items()}
        expected = {name for name, c in cells.items() if c["solution"] or c["grade"]}
        present = {(c.metadata.get("nbgrader") or {}).get("grade_id") for c in nb.cells} - {None}
        self._missing = sorted(expected - present)
        if self._missing:
            self.log.warning("%s/%s: cells missing from the submission: %s", resources["nbgrader"]["student"],
                             notebook_id, ", ".join(self._missing))
        resources["nbgrader"]["lelib_missing_cells"] = self._missing
        # the arm of the submission's student (None: variants off, the registry's exercises)
        self._assignment = resources["nbgrader"]["assignment"]
        self._variant = submission_variant(self._plan(), self._assignment, resources["nbgrader"]["student"])
        # the feedback speaks the notebook's edition (the Russian edition: assignment '<a>-ru')
        self._language = (edition_of(resources["nbgrader"].get("assignment"))
                          or (nb.metadata.get("lelib") or {}).get("language") or "en")
        with use(self._language):
            return super().preprocess(nb, resources)

    def _plan(self):
        # the course's plan from the configuration this preprocessor runs with (the secret is
        # read only when some assignment has variants); one per process and secret file
        key = json.dumps(dict(self.config.get("LelibVariants", {})), sort_keys=True, default=str)
        if key not in self._plans:
            self._plans[key] = load_plan(None, config=self.config)
        return self._plans[key]

    def preprocess_cell(self, cell, resources, index):
        # integrity facts come from this preprocessor only: any a submission brought are dropped
        own = cell.metadata.get("lelib")
        if isinstance(own, dict):
            own.pop(FACTS_KEY, None)
        elif own is not None:
            del cell.metadata["lelib"]
        # a test cell is one the instructor made (the submission's metadata is not asked)
        gid = (cell.metadata.get("nbgrader") or {}).get("grade_id")
        ref = self._cells.get(gid) if isinstance(gid, str) else None
        if not (cell.cell_type == "code" and ref and ref["grade"] and not ref["solution"]):
            return cell, resources
        names = submitted_names(self._sources.get(gid, ""))
        if not names:
            self.log.warning("%s %s: the instructor's test hands no answer to the grader; its verdict "
                             "cannot be computed outside the kernel, so it scores 0", UNVERIFIABLE, gid)
            cell.outputs = [error_output("AssertionError", "this test cell could not be checked by the "
                                         "grader (it hands no answer over); 0 points — ask the instructor")]
            return cell, resources
        stdout = "".join(o.get("text", "") for o in cell.outputs
                         if o.output_type == "stream" and o.get("name") == "stdout")
        found = answers.find_answers(stdout)
        errors = [o for o in cell.outputs if o.output_type == "error"]
        good, bad, facts = [], [], {}
        for name in names:
            ok, text = self._verdict(name, found.get(name), errors)
            (good if ok else bad).append(text)
            f = self._facts(name, found.get(name))
            if f is not None:
                facts[name] = f
        if self._variant is not None:
            cell.metadata.setdefault("lelib", {})[FACTS_KEY] = {"arm": self._variant.arm_id, "items": facts}
        outs = []
        if good:
            outs.append(nbformat.v4.new_output("stream", name="stdout", text="\n".join(good) + "\n"))
        if bad:
            outs.append(error_output("AssertionError", "\n".join(bad)))
        cell.outputs = outs
        return cell, resources

    def _verdict(self, name, payload, errors):
        if payload is None:
            if f"answer_{name}" in self._missing:
                return False, _("{name}: no answer — its answer cell {cell} is missing from the notebook "
                                "(deleted?).").format(name=name, cell=f"answer_{name}")
            if errors:
                e = errors[-1]
                why = f"{e.get('ename', 'Error')}: {str(e.get('evalue', ''))[:200]}"
                if e.get("ename") == "NameError":
                    return False, _("{name}: no answer — {why} (run its answer cell; did it raise an "
                                    "error?)").format(name=name, why=why)
                return False, _("{name}: no answer — the test stopped with {why}").format(name=name, why=why)
            return False, _("{name}: no answer was received (the test cell did not run as written).").format(
                name=name)
        arm = None if self._variant is None else self._variant.arm_id
        key = (arm, name, json.dumps(payload, sort_keys=True), getattr(self, "_language", "en"))
        if key in self._verdicts:
            return self._verdicts[key]
        ok, text, final = self._check(name, payload)
        if final and len(self._verdicts) < 20000:       # a time-out may go otherwise next time
            self._verdicts[key] = (ok, text)
        return ok, text

    def _check(self, name, payload):
        try:
            value = answers.decode(payload)
        except answers.AnswerFormatError as e:
            return False, _("{name}: the answer could not be read ({why}).").format(
                name=name, why=str(e).removeprefix('answer: ')), True
        try:
            with time_limit(self.time_limit):
                ex = grading_exercise(name, self._assignment, self._variant)
                res = checker.check(name, value) if ex is None else ex.check(value)
        except Timeout:
            return (False, _("{name}: the answer could not be checked within {seconds} s (too "
                             "complicated).").format(name=name, seconds=f"{self.time_limit:g}"), False)
        except Exception as e:
            self.log.warning("checking %s failed: %s: %s", name, type(e).__name__, e)
            return False, _("{name}: the answer could not be checked ({error}).").format(
                name=name, error=type(e).__name__), False
        return res.ok, res.message, True

    def _facts(self, name, payload):
        """The integrity report's facts of one answer (None: no variant, or unreadable)."""
        if self._variant is None or payload is None:
            return None
        try:
            value = answers.decode(payload)
            with time_limit(self.time_limit):
                return facts_of(name, value, self._assignment, self._variant)
        except Exception as e:                    # noqa: BLE001 - a flag is never worth a score
            self.log.warning("integrity facts of %s: %s: %s", name, type(e).__name__, e)
            return None
