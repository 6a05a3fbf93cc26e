"""Every student their own arm: a family of arms drawn by a seed.

* :mod:`~lelib.teach.variants.arms` — the structures (R–P–R of the paper, R–R–P, planar
  R–R–R, SCARA-like R–R–P–R) and the bodies each link may carry;
* :mod:`~lelib.teach.variants.draw` — families, "nice" values, the seed of a student
  (HMAC-SHA256 of course, assignment, student under the course secret) and the draws;
* :mod:`~lelib.teach.variants.variant` — :class:`Variant` (references by lelib, the check,
  the problem text, the figure), :func:`draw`, :func:`student_variant`,
  :class:`CourseVariants`;
* :mod:`~lelib.teach.variants.text`, :mod:`~lelib.teach.variants.figure` — what the student
  sees;
* :mod:`~lelib.teach.variants.released` — the table of a release's arms, and the student's
  kernel finding its own (:func:`my_variant`) without the secret;
* :mod:`~lelib.teach.variants.session` — the released notebook's setup (:func:`my_arm`): the
  self-checks on the student's own arm, and assessed assignments that reveal nothing.

>>> v = draw(7, "paper")
>>> v.structure, v.n
('rpr', 3)
>>> draw(7, "paper") == v                     # the same seed, the same arm
True
"""
from .arms import PAPER_BODIES, STRUCTURES, structure
from .draw import DIFFICULTIES, FAMILIES, Family, canonical_encoding, family, student_seed
from .variant import CourseVariants, Variant, describe_item, draw, student_variant
from .released import (TABLE_NAME, VariantNotFound, VariantTable, build_table, my_variant,
                       student_id, table_key)
from .session import AssessedError, StudentArm, exercise_for, my_arm

__all__ = ["Variant", "draw", "student_variant", "student_seed", "canonical_encoding",
           "CourseVariants", "Family", "FAMILIES", "DIFFICULTIES", "STRUCTURES", "PAPER_BODIES",
           "structure", "family", "describe_item", "TABLE_NAME", "VariantNotFound", "VariantTable",
           "build_table", "my_variant", "student_id", "table_key", "my_arm", "StudentArm",
           "AssessedError", "exercise_for"]
