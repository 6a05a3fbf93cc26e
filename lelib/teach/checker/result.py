"""The outcome of a check: right or not, the feedback, machine-readable details."""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["CheckResult", "result", "type_error"]


@dataclass
class CheckResult:
    """Outcome of a check.

    ``ok`` — right or not; ``message`` — feedback for the student (never contains the
    reference unless it was asked for); ``details`` — machine-readable facts: ``kind``
    (``'ok'``, ``'sign'``, ``'factor'``, ``'extra_term'``, ``'missing_term'``,
    ``'term_sign'``, ``'term_factor'``, ``'missing_dependence'``, ``'extra_dependence'``,
    ``'wrong'``, ``'type'``, ``'undefined_symbol'``, ``'undefined_function'``,
    ``'not_finite'``, ``'shape'``, ``'tolerance'``, ``'timeout'``, ``'no_answer'``) and, per kind,
    the variables or entries involved.  A result is truthy when ``ok``.
    """

    ok: bool
    message: str
    details: dict = field(default_factory=dict)
    name: str = "answer"

    def __bool__(self):
        return bool(self.ok)

    def __str__(self):
        return self.message

    def _repr_markdown_(self):
        mark = "✅" if self.ok else "❌"
        return f"{mark} {self.message}"

    def raise_if_wrong(self):
        """Raise ``AssertionError(message)`` unless ``ok``; returns self otherwise."""
        __tracebackhide__ = True  # IPython: show the test line, not this frame
        if not self.ok:
            raise AssertionError(self.message)
        return self


def result(ok, name, text, kind, reveal_text=None, **details):
    msg = f"{name} is right." if ok and not text else (
        f"{name} is right{text}" if ok else f"{name} is not right: {text}")
    if reveal_text is not None:
        msg += f" The right answer is {reveal_text}."
        details["reference"] = reveal_text
    details["kind"] = kind
    return CheckResult(bool(ok), msg, details, name)


def type_error(name, text, kind="type"):
    return CheckResult(False, f"{name}: {text}", {"kind": kind}, name)
