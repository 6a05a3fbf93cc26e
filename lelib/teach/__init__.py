"""The course's side of lelib: the answer checker (:mod:`lelib.teach.checker`), the named
exercises (:mod:`~lelib.teach.exercises`) and the interactive explorers
(:mod:`~lelib.teach.widgets`)."""
