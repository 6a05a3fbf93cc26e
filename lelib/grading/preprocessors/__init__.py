"""nbgrader preprocessors that make the course's scores trustworthy, one per module as in
nbgrader's own ``preprocessors/``: :class:`SafeExecute`, :class:`VerifyAnswers`,
:class:`DeduplicateCells`, :class:`RestoreMetadata`, :class:`RestoreCells`, and
:class:`WriteVariantTable` (the release's table of each student's arm).  Configured in the course's
``nbgrader_config.py``; plain ``nbgrader autograde`` and ``lelib grade`` run the same pipeline.
"""
from __future__ import annotations

from ..export import CellCsvExportPlugin
from ..kernelmanager import GradingKernelManager
from .deduplicatecells import DeduplicateCells
from .restorecells import RestoreCells
from .restoremetadata import RestoreMetadata
from .safeexecute import SafeExecute
from .verifyanswers import VerifyAnswers, submitted_names
from .writevarianttable import WriteVariantTable

__all__ = ["GradingKernelManager", "SafeExecute", "VerifyAnswers", "RestoreMetadata", "RestoreCells",
           "DeduplicateCells", "CellCsvExportPlugin", "submitted_names", "WriteVariantTable"]
