"""The course's side of lelib: the answer checker (:mod:`lelib.teach.checker`), the named
exercises (:mod:`~lelib.teach.exercises`), the course notebooks' exercises with their hints
(:mod:`~lelib.teach.course`), the student's progress record (:mod:`~lelib.teach.progress`,
``lelib.progress()``) and the interactive explorers (:mod:`~lelib.teach.widgets`)."""
