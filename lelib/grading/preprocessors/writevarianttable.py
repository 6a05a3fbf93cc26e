"""WriteVariantTable — ``nbgrader generate_assignment`` writes the release's table of arms.

Listed after nbgrader's own generate preprocessors in the course's ``nbgrader_config.py``, it
writes ``release/<assignment>/lelib-variants.json`` (:mod:`lelib.teach.variants.released`) for
every student in the gradebook, with the course's variant plan
(:mod:`lelib.grading.variantplan`): the released notebook then shows each student their own arm.
The notebook itself passes through unchanged.  Students enrolled later: run
``lelib variants ASSIGNMENT --write`` (or generate again) before releasing again.
"""
from __future__ import annotations

import os

from nbgrader.api import Gradebook
from nbgrader.coursedir import CourseDirectory
from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets import Bool

from ...teach.variants import build_table
from ..variantplan import load_plan

__all__ = ["WriteVariantTable"]


class WriteVariantTable(NbGraderPreprocessor):
    """Write the release's ``lelib-variants.json`` (once per assignment and run)."""

    enabled = Bool(True).tag(config=True)

    def preprocess(self, nb, resources):
        info = resources["nbgrader"]
        assignment = info["assignment"]
        cd = CourseDirectory(config=self.config)
        dest = cd.format_path(cd.release_directory, ".", assignment)
        os.makedirs(dest, exist_ok=True)
        plan = load_plan(cd.root, config=self.config)
        with Gradebook(info["db_url"]) as gb:
            students = sorted(s.id for s in gb.students)
        path = build_table(plan, assignment, students).write(dest)
        self.log.info("%s: %s for %d student(s), variants %s", assignment, os.path.basename(path),
                      len(students), "on" if plan.enabled(assignment) else "off")
        return nb, resources
