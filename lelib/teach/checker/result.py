"""The outcome of a check: right or not, the feedback, machine-readable details."""
from __future__ import annotations

import html
import re
from dataclasses import dataclass, field

import sympy as sp

from ...i18n import gettext as _

__all__ = ["CheckResult", "KINDS", "result", "type_error", "code", "reveal_text"]

#: ``details['kind']`` of a result, and what each says
KINDS = {
    "ok": "right",
    # a symbolic answer
    "sign": "the sign of the whole answer is wrong",
    "factor": "off by a constant factor (for numbers: a power of ten)",
    "sin_cos": "sin and cos swapped (``details['atoms']``: the student's and the fitting one)",
    "argument": "a wrong angle argument, e.g. q2 for q3 or q1 + q2 for q1",
    "length": "a wrong length, e.g. l2 for 2·l2 or l2 for l3",
    "parameter": "a wrong parameter other than a length, e.g. m2 for m3",
    "power": "a wrong power of a factor: a missing square, an extra factor of a variable",
    "extra_term": "a term that should not be there (``details['terms']``: the student's own)",
    "missing_term": "a missing term (``details['variables']``: the symbols it involves)",
    "term_sign": "a term with the wrong sign",
    "term_factor": "a term with the wrong numerical factor",
    "decimal": "right but for rounded decimal coefficients (0.333 for 1/3)",
    "branch": "Abs, sign, Piecewise … that agree with the answer only where an argument is positive",
    "missing_dependence": "does not depend on a variable it should",
    "extra_dependence": "depends on a variable it should not",
    "wrong": ("not equal, nothing more specific found; ``details['pose']``, ``['value']``: the "
              "answer's value at a sample pose"),
    "entries": "a matrix with wrong entries (``details['entries']``, ``['positions']``: 1-based)",
    "transposed": "a matrix that is the transpose of the right one",
    # bad input
    "type": "not the kind of object expected",
    "undefined_symbol": "a symbol of a name the exercise does not define (``details['suggestions']``)",
    "undefined_function": "an undefined function such as f(q3)",
    "not_finite": "undefined (division by zero, log of a negative …) for valid values",
    "shape": "a matrix or array of the wrong shape",
    # numbers
    "tolerance": "a number outside the stated tolerance",
    "order": "an array with the right values in the wrong order",
    "timeout": "could not be checked in time",
    "no_answer": "no answer",
}


@dataclass
class CheckResult:
    """Outcome of a check.

    ``ok`` — right or not; ``message`` — feedback for the student (never contains the
    reference unless it was asked for; expressions in it are written as code between
    backticks); ``details`` — machine-readable facts: ``kind`` (a key of :data:`KINDS`:
    ``'ok'``, ``'sign'``, ``'factor'``, ``'sin_cos'``, ``'argument'``, ``'length'``,
    ``'parameter'``, ``'power'``, ``'extra_term'``, ``'missing_term'``, ``'term_sign'``,
    ``'term_factor'``, ``'decimal'``, ``'branch'``, ``'missing_dependence'``,
    ``'extra_dependence'``, ``'wrong'``, ``'entries'``, ``'transposed'``, ``'type'``,
    ``'undefined_symbol'``, ``'undefined_function'``, ``'not_finite'``, ``'shape'``,
    ``'tolerance'``, ``'order'``, ``'timeout'``, ``'no_answer'``) and, per kind, the
    variables, terms or entries involved.  A result is truthy when ``ok``.

    In a notebook it shows as a badge saying *right* or *not right* in words (no emoji font
    needed) and the message with its expressions as code.
    """

    ok: bool
    message: str
    details: dict = field(default_factory=dict)
    name: str = "answer"
    #: the feedback without the answer's name (what is said of one entry of a matrix)
    reason: str = field(default="", repr=False, compare=False)

    def __bool__(self):
        return bool(self.ok)

    def __str__(self):
        return self.message

    def _repr_markdown_(self):
        cue = f"**{_badge(self.ok)}**"
        return f"{cue} {_markdown(self.message)}"

    def _repr_html_(self):
        colour = "#1a7f37" if self.ok else "#cf222e"
        badge = (f'<span style="background:{colour};color:#fff;font-weight:bold;'
                 f'padding:0.1em 0.5em;border-radius:0.3em;font-family:sans-serif">'
                 f'{_badge(self.ok)}</span>')
        return f'<div class="lelib-check">{badge} {_html(self.message)}</div>'

    def raise_if_wrong(self):
        """Raise ``AssertionError(message)`` unless ``ok``; returns self otherwise."""
        __tracebackhide__ = True  # IPython: show the test line, not this frame
        if not self.ok:
            raise AssertionError(self.message)
        return self


def _badge(ok):
    return _("RIGHT") if ok else _("NOT RIGHT")


def reveal_text(answer):
    """The sentence that reveals the right answer (appended to a message)."""
    return " " + _("The right answer is {answer}.").format(answer=code(answer))


_CODE = re.compile(r"(`[^`]*`)")


def _markdown(message):
    """The message as Markdown: code spans kept, Markdown's characters escaped elsewhere."""
    parts = _CODE.split(message)
    return "".join(p if p.startswith("`") and p.endswith("`") and len(p) > 1
                   else re.sub(r"([\\*_\[\]<>#|~^$])", r"\\\1", p) for p in parts)


def _html(message):
    parts = _CODE.split(message)
    return "".join(f"<code>{html.escape(p[1:-1])}</code>" if p.startswith("`") and p.endswith("`")
                   and len(p) > 1 else html.escape(p) for p in parts)


def code(x):
    """``x`` as inline code for a message: a sympy object in sympy's string form."""
    s = x if isinstance(x, str) else sp.sstr(x)
    return f"`{s}`"


def result(ok, name, text, kind, reveal=None, **details):
    """A result said in the current language: ``text`` is the reason (already translated),
    ``reveal`` the right answer to show, if any."""
    if ok:
        msg = _("{name} is right{text}").format(name=name, text=text) if text else \
            _("{name} is right.").format(name=name)
    else:
        msg = _("{name} is not right: {text}").format(name=name, text=text)
    if reveal is not None:
        msg += reveal_text(reveal)
        details["reference"] = reveal
    details["kind"] = kind
    return CheckResult(bool(ok), msg, details, name, reason=text)


def type_error(name, text, kind="type"):
    return CheckResult(False, _("{name}: {text}").format(name=name, text=text), {"kind": kind}, name,
                       reason=text)
