"""Grading with nbgrader: the answer wire format a student's kernel speaks
(:mod:`~lelib.grading.answers`, imported in student kernels — so this package imports nothing
heavy), the parallel grader behind ``lelib grade`` (:mod:`~lelib.grading.grader`), the grading
kernel and its warm zygote (:mod:`~lelib.grading.kernel`, :mod:`~lelib.grading.proxy`,
:mod:`~lelib.grading.kernelmanager`), nbgrader preprocessors (:mod:`lelib.grading.preprocessors`),
exports (:mod:`~lelib.grading.export`) and the worked solutions (:mod:`~lelib.grading.solutions`).
"""
