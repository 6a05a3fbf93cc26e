"""The text of a variant's problem (Markdown with LaTeX): the arm joint by joint with its
``A_(i-1),i`` (the joint's motion last, as in the paper, section 1), the bodies with their
values, what is asked, and in which symbols."""
from __future__ import annotations

from ...i18n import gettext as _

__all__ = ["problem_text", "motion_tex", "transform_tex", "symbol_tex", "answer_code"]


def answer_code(expr) -> str:
    """Python source that rebuilds ``expr`` exactly in a notebook that imported sympy's names:
    like ``sstr``, but a bare fraction is ``Rational(1, 4)`` (``1/4`` would be a float)."""
    from sympy.printing.str import StrPrinter

    class _Exact(StrPrinter):
        def _print_Rational(self, e):
            return f"Rational({e.p}, {e.q})"

    return _Exact().doprint(expr)


def symbol_tex(name) -> str:
    """``'$m_{1}$'`` for ``'m1'``."""
    return f"${name[0]}_{{{name[1:]}}}$"


def motion_tex(kind, axis, i) -> str:
    """``R_z(q_1)``, ``T_{-z}(q_3)`` …: the joint's own motion."""
    letter = "R" if kind == "revolute" else "T"
    return f"{letter}_{{{axis}}}(q_{{{i}}})"


def transform_tex(spec, i) -> str:
    """``A_{i-1,i}`` of a link spec, fixed factor first."""
    fixed = spec.before_tex + r"\," if spec.before_tex else ""
    return f"A_{{{i - 1},{i}}} = {fixed}{motion_tex(spec.joint, spec.axis, i)}"


def problem_text(variant, items=None, *, title=None) -> str:
    """The problem of ``variant`` in the reader's language (:mod:`lelib.i18n`); ``items``
    (names) says what is asked (default: the items of its difficulty, :meth:`Variant.items`)."""
    from .variant import describe_item, value_text
    st = variant.spec
    if title is None:
        title = (_("Your arm — {title}") if variant.is_paper
                 else _("Your arm — {title} (variant {arm})")).format(title=_(st.title),
                                                                      arm=variant.arm_id)
    summary = _(st.summary)
    lines = [f"### {title}", "", summary[0].upper() + summary[1:] + ".", "",
             _("**Joints and frames.** The joint's own motion is always the last factor of "
               "{A}, so {dA}.").format(A=r"$A_{i-1,i}$",
                                      dA=r"$\partial A_{i-1,i}/\partial q_i = A_{i-1,i} D_i$"), ""]
    for i, spec in enumerate(st.links, start=1):
        kind = _("revolute") if spec.joint == "revolute" else _("prismatic")
        lines.append(_("* Joint {i} ({kind}, the {name}) {motion}: {A}.").format(
            i=i, kind=kind, name=_(spec.name), motion=spec.motion_text(),
            A=f"${transform_tex(spec, i)}$"))
    lines += ["", _("**Bodies** (each in its link's frame).")]
    mentioned = set()
    for i, (spec, key) in enumerate(zip(st.links, variant.bodies), start=1):
        opt = spec.option(key)
        mentioned.update(opt.used)
        body = opt.describe(symbol_tex)
        vals = "" if variant.is_paper else " (" + ", ".join(value_text(variant, n)
                                                            for n in opt.used
                                                            if n in variant.parameters) + ")"
        lines.append(_("* Link {i}, the {name}: {body}{values}.").format(
            i=i, name=_(spec.name), body=body, values=vals))
    geometry = [n for n in st.lengths if n not in mentioned]
    if geometry:
        lines.append(_("* Lengths of the chain: {lengths}.").format(
            lengths=", ".join(value_text(variant, n) for n in geometry)))
    lines += ["", _("Gravity: {gravity}.").format(gravity=_(st.gravity_tex))]
    if not variant.is_paper:
        lines += ["", _("**Your values.** {values}.").format(
            values=", ".join(value_text(variant, n) for n in variant.parameters))]
    q = ", ".join(f"q{i + 1}" for i in range(variant.n))
    if variant.is_paper:
        lines += ["", _("**Symbols.** Write each answer as a sympy expression in {q}, g and the "
                        "parameters {parameters}.").format(
                            q=q, parameters=", ".join(variant.parameters))]
    else:
        lines += ["", _("**Symbols.** Write each answer as a sympy expression in {q} and g only, "
                        "with your arm's numbers as exact fractions ({exact}, not {decimal}; in "
                        "Python {division} is a decimal number).").format(
                            q=q, exact="`sp.Rational(3, 10)`", decimal="`0.3`", division="`3/10`")]
    items = variant.items() if items is None else tuple(items)
    if items:
        lines += ["", _("**Asked.**")]
        lines += [f"* `{n}` — {describe_item(variant, n)}" for n in items]
    return "\n".join(lines) + "\n"
