"""nbgrader configuration of the lelib course (see README.md in this directory).

Environment overrides: LELIB_EXCHANGE (exchange root), LELIB_CELL_TIMEOUT (seconds per
cell), LELIB_KERNEL_MEMORY_MB (memory of a grading kernel).
"""
import os
import warnings

from nbconvert.preprocessors import ClearMetadataPreprocessor, CSSHTMLHeaderPreprocessor
from nbgrader.preprocessors import (AssignLatePenalties, CheckCellMetadata, ClearHiddenTests,
                                    ClearOutput, GetGrades, IgnorePattern,
                                    LimitOutput, OverwriteKernelspec, SaveAutoGrades)

from lelib.grading.preprocessors import (DeduplicateCells, RestoreCells, RestoreMetadata, SafeExecute,
                                         VerifyAnswers)
from lelib.grading import feedbackmath

# nbgrader 0.9.6 with SQLAlchemy 2 warns on every query; keep the logs readable
try:
    from sqlalchemy.exc import SAWarning
    warnings.filterwarnings("ignore", category=SAWarning)
except ImportError:  # pragma: no cover
    pass
warnings.filterwarnings("ignore", category=DeprecationWarning)

c = get_config()  # noqa: F821 - provided by traitlets when this file is loaded

c.CourseDirectory.course_id = "lelib"
c.CourseDirectory.root = os.path.dirname(os.path.abspath(__file__))

# the filesystem exchange: one shared, world-writable directory per machine / hub; the
# default is nbgrader's own, so that students' nbgrader finds it with no configuration
c.Exchange.root = os.environ.get("LELIB_EXCHANGE", "/srv/nbgrader/exchange")

# executing submissions
c.Execute.timeout = int(os.environ.get("LELIB_CELL_TIMEOUT", "30"))   # seconds per cell
c.Execute.interrupt_on_timeout = True
c.Execute.shutdown_kernel = "immediate"     # nothing to clean up in a grading kernel
c.GradingKernelManager.memory_limit_mb = int(os.environ.get("LELIB_KERNEL_MEMORY_MB", "4096"))

# autograde: nbgrader's pipeline with SafeExecute for Execute and the verdict of every
# test cell computed outside the student's kernel (VerifyAnswers) before it is saved
c.Autograde.autograde_preprocessors = [
    SafeExecute,
    IgnorePattern,
    ClearMetadataPreprocessor,
    LimitOutput,
    VerifyAnswers,
    SaveAutoGrades,
    AssignLatePenalties,
    CheckCellMetadata,
]
# deleted test cells come back (and still grade); duplicated ones are dropped; tampered
# nbgrader metadata is the instructor's again, cells the instructor never made are plain
c.Autograde.sanitize_preprocessors = [ClearOutput, DeduplicateCells, RestoreMetadata, OverwriteKernelspec,
                                      RestoreCells, CheckCellMetadata]
c.OverwriteCells.add_missing_cells = True

# feedback never shows hidden tests, and renders its LaTeX offline (MathJax inlined, no CDN)
c.GenerateFeedback.preprocessors = [GetGrades, CSSHTMLHeaderPreprocessor, ClearHiddenTests]
feedbackmath.configure(c)

# every student their own arm (lelib.teach.variants; README.md, "Every student their own arm"):
# the assignments with variants, the course secret (a file outside this directory, mode 600,
# made by `lelib variants --new-secret`), and the self-study assignments whose kernels may
# reveal references (every other is assessed). LELIB_VARIANTS=off switches every variant off.
c.LelibVariants.assignments = ({} if os.environ.get("LELIB_VARIANTS") == "off" else
                               {"ps1-transforms": True, "ps2-pseudo-inertia": True,
                                "ps3-coefficients": True, "ps4-drive-forces": False,
                                "ps5-extrema": False})
c.LelibVariants.secret_file = os.environ.get("LELIB_COURSE_SECRET_FILE",
                                             "~/.config/lelib/course-secret")
c.LelibVariants.self_study = []
# generate_assignment writes the release's table of arms (release/<a>/lelib-variants.json)
from nbgrader.converters import GenerateAssignment  # noqa: E402
from lelib.grading.preprocessors import WriteVariantTable  # noqa: E402
c.GenerateAssignment.preprocessors = (
    GenerateAssignment.class_traits()["preprocessors"].default() + [WriteVariantTable])
