"""nbgrader extensions that make the course's scores trustworthy (issue 5).

Configured in ``assignments/nbgrader_config.py``; plain ``nbgrader autograde`` and
``lelib grade`` run the same pipeline.

* :class:`SafeExecute` — nbgrader's ``Execute`` that survives runaway submissions: a
  cell that ignores the interrupt after its time limit, or kills the kernel (a crash,
  ``os._exit``, a segfault, the memory limit), gets an error output for *that cell*;
  the kernel is restarted and the cells before it are re-run silently, so every other
  cell is still graded.  Without it nbgrader drops the whole submission.  Output is
  capped per cell while it streams in (an output flood cannot exhaust the grader).
* :class:`GradingKernelManager` — launches kernels through :mod:`lelib.grading_kernel`
  (memory and CPU limits, dies with the grader, warnings off); forked from a warm
  zygote when ``LELIB_KERNEL_ZYGOTE`` names one (``lelib grade`` workers do).
* :class:`VerifyAnswers` — runs after execution and re-scores every autograded test
  cell **outside the student's kernel**: the hidden line ``submit_answer(name, value)``
  of the instructor's test (read from the gradebook, never from the submission) names
  the answers the cell grades; the kernel's output only supplies the serialized
  answers (:mod:`lelib.answers`), which are rebuilt safely and checked by
  :mod:`lelib.checker` in this process.  The cell's outputs are replaced by the
  verdict — no kernel traceback, hidden test line or reference reaches the feedback —
  so redefining ``lelib``, the checker, ``sympy``, builtins or IPython inside the
  submission cannot raise a score.
* :class:`DeduplicateCells` — nbgrader's ``DeduplicateIds`` (the last copy of a
  duplicated cell keeps its id) that removes the other copies' nbgrader metadata
  instead of leaving an empty one, which nbgrader 0.9.6 then rejects as an
  "old metadata schema" and fails the whole submission.
* :class:`RestoreCells` — nbgrader's ``OverwriteCells`` whose re-insertion of deleted
  test cells also works when the cell before them was deleted too (nbgrader 0.9.6
  fails the whole submission with a ``KeyError`` there).
* :class:`CellCsvExportPlugin` — ``nbgrader export`` of every graded cell (per cell
  auto / manual / final score), besides nbgrader's per-assignment CSV.
"""
from __future__ import annotations

import re
import sys

import nbformat
from jupyter_client.kernelspec import KernelSpec
from jupyter_client.manager import AsyncKernelManager
from jupyter_core.utils import ensure_async, run_sync
from nbclient.exceptions import CellTimeoutError, DeadKernelError
from nbgrader import utils as nbutils
from nbgrader.api import Gradebook, MissingEntry
from nbgrader.plugins import ExportPlugin
from nbgrader.preprocessors import DeduplicateIds, Execute, NbGraderPreprocessor, OverwriteCells
from traitlets import Bool, Float, Integer

__all__ = ["GradingKernelManager", "SafeExecute", "VerifyAnswers", "RestoreCells", "DeduplicateCells",
           "CellCsvExportPlugin", "submitted_names"]

_SUBMIT = re.compile(r"""submit_answer\(\s*(['"])([A-Za-z][A-Za-z0-9_]*)\1""")


def submitted_names(source):
    """Answer names a test cell's (instructor) source hands to the grader, in order."""
    seen = []
    for m in _SUBMIT.finditer(source or ""):
        if m.group(2) not in seen:
            seen.append(m.group(2))
    return seen


# errors of cells that ran away; they are not re-run after a restart
_RUNAWAY = {"CellTimeoutError", "KeyboardInterrupt", "KernelDied", "NotRun"}


def _error(ename, text):
    return nbformat.v4.new_output("error", ename=ename, evalue=text, traceback=[f"{ename}: {text}"])


# =======================================================================================
# kernel
# =======================================================================================
class GradingKernelManager(AsyncKernelManager):
    """Kernel manager whose kernels run :mod:`lelib.grading_kernel` (limits, no warnings)."""

    memory_limit_mb = Integer(4096, help="address-space limit of a grading kernel (MB)").tag(config=True)
    cpu_limit_s = Integer(900, help="CPU-time limit of a grading kernel (s)").tag(config=True)

    @property
    def kernel_spec(self):
        if self._kernel_spec is None:
            import os
            from .grading_kernel import PROXY
            zygote = os.environ.get("LELIB_KERNEL_ZYGOTE", "")
            if zygote and os.path.exists(zygote):      # warm kernels, forked (lelib grade)
                argv = [sys.executable, "-S", PROXY, "-f", "{connection_file}"]
            else:
                argv = [sys.executable, "-m", "lelib.grading_kernel", "-f", "{connection_file}"]
            self._kernel_spec = KernelSpec(
                argv=argv,
                display_name="Python 3 (lelib grading)", language="python", interrupt_mode="signal",
                env={"PYTHONWARNINGS": "ignore", "LELIB_GRADING": "1",
                     "LELIB_KERNEL_MEMORY_MB": str(self.memory_limit_mb),
                     "LELIB_KERNEL_CPU_S": str(self.cpu_limit_s),
                     "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                     "MPLBACKEND": "Agg"})
        return self._kernel_spec


class SafeExecute(Execute):
    """nbgrader's ``Execute``, robust to cells that hang past an interrupt or kill the kernel."""

    max_restarts = Integer(3, help="kernel restarts per notebook before the rest is not run").tag(config=True)
    replay = Bool(True, help="after a restart, re-run the earlier cells silently").tag(config=True)
    max_output_chars = Integer(200_000, help="output kept per cell while it executes").tag(config=True)

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("kernel_manager_class", GradingKernelManager)
        super().__init__(*args, **kwargs)

    # -- per notebook / per cell state ----------------------------------------------------
    def preprocess(self, nb, resources=None, km=None):
        self._broken, self._restarts, self._dead = set(), 0, False
        self._out_chars = {}
        return super().preprocess(nb, resources, km)

    def preprocess_cell(self, cell, resources, index):
        if cell.cell_type != "code" or not cell.source.strip():
            return super().preprocess_cell(cell, resources, index)
        if self._dead:
            cell.outputs = [_error("NotRun", "not run: the kernel could not be restarted after "
                                             "an earlier cell hung or crashed.")]
            return cell, resources
        try:
            return super().preprocess_cell(cell, resources, index)
        except DeadKernelError:
            text = ("the kernel died while running this cell (a crash, os._exit, or the memory "
                    "limit); it was restarted and the earlier cells were re-run.")
            ename = "KernelDied"
        except CellTimeoutError:
            text = (f"this cell did not finish within its time limit ({self.timeout} s) and "
                    "ignored the interrupt; the kernel was restarted and the earlier cells were re-run.")
            ename = "CellTimeoutError"
        self.log.warning("cell %d: %s", index, ename)
        cell.outputs.append(_error(ename, text))
        self._broken.add(index)
        run_sync(self._recover)(index)
        return cell, self.resources

    def output(self, outs, msg, display_id, cell_index):
        # cap what a flooding cell can store while it runs (LimitOutput trims later)
        content = msg.get("content", {})
        size = len(str(content.get("text", ""))) + sum(len(str(v)) for v in content.get("data", {}).values())
        used = self._out_chars.get(cell_index, 0)
        if used > self.max_output_chars:
            return None
        self._out_chars[cell_index] = used + size
        if used + size > self.max_output_chars:
            outs.append(nbformat.v4.new_output("stream", name="stdout",
                                               text="\n... output truncated by the grader ...\n"))
            return None
        return super().output(outs, msg, display_id, cell_index)

    # -- recovery ------------------------------------------------------------------------
    async def _fresh_kernel(self):
        if self.kc is not None:
            await ensure_async(self.kc.stop_channels())
        await ensure_async(self.km.restart_kernel(now=True))
        self.kc = self.km.client()
        await ensure_async(self.kc.start_channels())
        await ensure_async(self.kc.wait_for_ready(timeout=self.startup_timeout))
        self.kc.allow_stdin = False

    async def _reply(self, msg_id, timeout):
        import asyncio
        from queue import Empty
        loop = asyncio.get_running_loop()
        deadline = loop.time() + (timeout or 60)
        while True:
            left = deadline - loop.time()
            if left <= 0:
                return None
            try:
                msg = await ensure_async(self.kc.shell_channel.get_msg(timeout=min(left, 1.0)))
            except Empty:
                if not await ensure_async(self.kc.is_alive()):
                    return None
                continue
            if msg["parent_header"].get("msg_id") == msg_id:
                return msg

    async def _recover(self, index):
        self._restarts += 1
        if self._restarts > self.max_restarts:
            self._dead = True
            return
        try:
            await self._fresh_kernel()
        except Exception as e:  # pragma: no cover - the machine is in trouble
            self.log.error("could not restart the kernel: %s", e)
            self._dead = True
            return
        if not self.replay:
            return
        for j in range(index):
            c = self.nb.cells[j]
            if c.cell_type != "code" or j in self._broken or not c.source.strip():
                continue
            if any(o.output_type == "error" and o.get("ename") in _RUNAWAY for o in c.get("outputs", [])):
                continue                  # an interrupted loop would only loop again
            msg_id = await ensure_async(self.kc.execute(c.source, silent=True, store_history=False,
                                                        allow_stdin=False))
            if await self._reply(msg_id, self._get_timeout(c)) is None:
                # an earlier cell no longer finishes: continue in a clean kernel instead
                self.log.warning("replay of cell %d failed; continuing in a fresh kernel", j)
                try:
                    await self._fresh_kernel()
                except Exception:  # pragma: no cover
                    self._dead = True
                return


# =======================================================================================
# deleted cells
# =======================================================================================
class DeduplicateCells(DeduplicateIds):
    """Duplicated grade ids: the last copy keeps the id, the others become plain cells."""

    def preprocess_cell(self, cell, resources, cell_index):
        cell, resources = super().preprocess_cell(cell, resources, cell_index)
        if "nbgrader" in cell.metadata and not cell.metadata["nbgrader"]:
            del cell.metadata["nbgrader"]
        return cell, resources


class RestoreCells(OverwriteCells):
    """``OverwriteCells`` that puts a deleted grade cell back after the nearest earlier cell
    of the source that is still in the submission (or first, when none is), and copes
    with the cells ``DeduplicateIds`` stripped (nbgrader 0.9.6 raises ``KeyError`` on both)."""

    def add_missing_grade_cells(self, nb, resources):
        source_nb = self.gradebook.find_notebook(self.notebook_id, self.assignment_id)
        order = [c.name for c in source_nb.source_cells]
        source = {c.name: c for c in source_nb.source_cells}
        solutions = {c.name for c in source_nb.solution_cells}

        def present():
            ids = ((c.metadata.get("nbgrader") or {}).get("grade_id") for c in nb.cells)
            return {gid: i for i, gid in enumerate(ids) if gid}

        for gc in sorted(source_nb.grade_cells, key=lambda c: order.index(c.name) if c.name in order else 0):
            where = present()
            if gc.name in where or gc.name not in source:
                continue
            self.log.warning("Missing grade cell %s encountered, adding it back", gc.name)
            cell = self.missing_cell_transform(source[gc.name], gc.max_score,
                                               is_solution=gc.name in solutions)
            before = [where[n] for n in order[:order.index(gc.name)] if n in where]
            nb.cells.insert(max(before) + 1 if before else 0, cell)
        return nb, resources

    def add_missing_task_cells(self, nb, resources):
        # nbgrader's version fails on cells whose metadata DeduplicateIds emptied
        source_nb = self.gradebook.find_notebook(self.notebook_id, self.assignment_id)
        source = {c.name: c for c in source_nb.source_cells}
        have = {(c.metadata.get("nbgrader") or {}).get("grade_id") for c in nb.cells}
        for tc in source_nb.task_cells:
            if tc.name not in have and tc.name in source:
                nb.cells.append(self.missing_cell_transform(source[tc.name], tc.max_score, is_task=True))
        return nb, resources


# =======================================================================================
# verdicts outside the kernel
# =======================================================================================
class VerifyAnswers(NbGraderPreprocessor):
    """Score autograded test cells from their submitted answers, checked outside the kernel."""

    enabled = Bool(True).tag(config=True)
    time_limit = Float(30.0, help="seconds to check one answer").tag(config=True)

    # verdicts are pure functions of (name, serialized answer): a class mostly repeats a few
    _verdicts = {}

    def preprocess(self, nb, resources):
        notebook_id = resources["nbgrader"]["notebook"]
        assignment_id = resources["nbgrader"]["assignment"]
        with Gradebook(resources["nbgrader"]["db_url"]) as gb:
            src = gb.find_notebook(notebook_id, assignment_id)
            self._sources = {c.name: c.source for c in src.source_cells}
            expected = {c.name for c in src.solution_cells} | {c.name for c in src.grade_cells}
        present = {(c.metadata.get("nbgrader") or {}).get("grade_id") for c in nb.cells} - {None}
        self._missing = sorted(expected - present)
        if self._missing:
            self.log.warning("%s/%s: cells missing from the submission: %s", resources["nbgrader"]["student"],
                             notebook_id, ", ".join(self._missing))
        resources["nbgrader"]["lelib_missing_cells"] = self._missing
        return super().preprocess(nb, resources)

    def preprocess_cell(self, cell, resources, index):
        if not (cell.cell_type == "code" and nbutils.is_grade(cell) and not nbutils.is_solution(cell)):
            return cell, resources
        gid = cell.metadata.nbgrader["grade_id"]
        names = submitted_names(self._sources.get(gid, ""))
        if not names:
            self.log.warning("test cell %s hands no answer to the grader: it is scored from the "
                             "student's kernel (not tamper-proof)", gid)
            return cell, resources
        stdout = "".join(o.get("text", "") for o in cell.outputs
                         if o.output_type == "stream" and o.get("name") == "stdout")
        from .answers import find_answers
        answers = find_answers(stdout)
        errors = [o for o in cell.outputs if o.output_type == "error"]
        good, bad = [], []
        for name in names:
            ok, text = self._verdict(name, answers.get(name), errors)
            (good if ok else bad).append(text)
        outs = []
        if good:
            outs.append(nbformat.v4.new_output("stream", name="stdout", text="\n".join(good) + "\n"))
        if bad:
            outs.append(_error("AssertionError", "\n".join(bad)))
        cell.outputs = outs
        return cell, resources

    def _verdict(self, name, payload, errors):
        if payload is None:
            if f"answer_{name}" in self._missing:
                return False, (f"{name}: no answer — its answer cell answer_{name} is missing from "
                               "the notebook (deleted?).")
            if errors:
                e = errors[-1]
                why = f"{e.get('ename', 'Error')}: {str(e.get('evalue', ''))[:200]}"
                if e.get("ename") == "NameError":
                    return False, f"{name}: no answer — {why} (run its answer cell; did it raise an error?)"
                return False, f"{name}: no answer — the test stopped with {why}"
            return False, f"{name}: no answer was received (the test cell did not run as written)."
        import json
        key = (name, json.dumps(payload, sort_keys=True))
        if key in self._verdicts:
            return self._verdicts[key]
        ok, text, final = self._check(name, payload)
        if final and len(self._verdicts) < 20000:       # a time-out may go otherwise next time
            self._verdicts[key] = (ok, text)
        return ok, text

    def _check(self, name, payload):
        from . import answers, checker
        try:
            value = answers.decode(payload)
        except answers.AnswerFormatError as e:
            return False, f"{name}: the answer could not be read ({str(e).removeprefix('answer: ')}).", True
        try:
            with checker._time_limit(self.time_limit):
                res = checker.check(name, value)
        except checker._Timeout:
            return (False, f"{name}: the answer could not be checked within {self.time_limit:g} s "
                           "(too complicated).", False)
        except Exception as e:
            self.log.warning("checking %s failed: %s: %s", name, type(e).__name__, e)
            return False, f"{name}: the answer could not be checked ({type(e).__name__}).", False
        return res.ok, res.message, True


# =======================================================================================
# export
# =======================================================================================
class CellCsvExportPlugin(ExportPlugin):
    """CSV with one row per student and graded cell: auto, manual and final score.

    ``nbgrader export --exporter=lelib.nbgrader_plugins.CellCsvExportPlugin --to cells.csv``.
    Students without a submission get score 0 on every cell (``submitted`` = 0).
    """

    def export(self, gradebook):
        import csv
        dest = self.to or "grades-cells.csv"
        keys = ["assignment", "student_id", "notebook", "cell", "submitted", "auto_score", "manual_score",
                "extra_credit", "score", "max_score", "needs_manual_grade"]
        with open(dest, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(keys)
            for assignment in gradebook.assignments:
                if self.assignment and assignment.name not in self.assignment:
                    continue
                for student in gradebook.students:
                    if self.student and student.id not in self.student:
                        continue
                    try:
                        sub = gradebook.find_submission(assignment.name, student.id)
                    except MissingEntry:
                        sub = None
                    for nb in assignment.notebooks:
                        if sub is None:
                            for gc in nb.grade_cells:
                                w.writerow([assignment.name, student.id, nb.name, gc.name, 0, "", "", "",
                                            0.0, gc.max_score, 0])
                            continue
                        snb = gradebook.find_submission_notebook(nb.name, assignment.name, student.id)
                        for g in sorted(snb.grades, key=lambda g: g.name):
                            w.writerow([assignment.name, student.id, nb.name, g.name, 1,
                                        "" if g.auto_score is None else g.auto_score,
                                        "" if g.manual_score is None else g.manual_score,
                                        "" if g.extra_credit is None else g.extra_credit,
                                        g.score, g.max_score, int(bool(g.needs_manual_grade))])
        self.log.info("Exported per-cell grades to %s", dest)
