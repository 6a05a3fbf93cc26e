"""Grading with nbgrader: the answer wire format a student's kernel speaks
(:mod:`~lelib.grading.answers`, imported in student kernels — so this package imports nothing
heavy), the parallel grader behind ``lelib grade`` (:mod:`~lelib.grading.grader`), the grading
kernel and its warm zygote (:mod:`~lelib.grading.kernel`, :mod:`~lelib.grading.proxy`,
:mod:`~lelib.grading.kernelmanager`), the sandbox every grading kernel runs in
(:mod:`~lelib.grading.sandbox`), the gradebook's check and backups
(:mod:`~lelib.grading.gradebook`), the instructor's cells kept in memory
(:mod:`~lelib.grading.instructor`), nbgrader preprocessors (:mod:`lelib.grading.preprocessors`),
exports (:mod:`~lelib.grading.export`) and the worked solutions (:mod:`~lelib.grading.solutions`).
"""
