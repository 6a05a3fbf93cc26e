"""The text of a variant's problem (Markdown with LaTeX): the arm joint by joint with its
``A_(i-1),i`` (the joint's motion last, as in the paper, section 1), the bodies with their
values, what is asked, and in which symbols."""
from __future__ import annotations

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
    """The problem of ``variant``; ``items`` (names) says what is asked (default: the items
    of its difficulty, :meth:`Variant.items`)."""
    from .variant import describe_item, value_text
    st = variant.spec
    head = title or (f"Your arm — {st.title}" + ("" if variant.is_paper else
                                                   f" (variant {variant.arm_id})"))
    lines = [f"### {head}", "", st.summary[0].upper() + st.summary[1:] + ".", "",
             "**Joints and frames.** The joint's own motion is always the last factor of "
             r"$A_{i-1,i}$, so $\partial A_{i-1,i}/\partial q_i = A_{i-1,i} D_i$.", ""]
    for i, spec in enumerate(st.links, start=1):
        kind = "revolute" if spec.joint == "revolute" else "prismatic"
        lines.append(f"* Joint {i} ({kind}, the {spec.name}) {spec.motion}: "
                     f"${transform_tex(spec, i)}$.")
    lines += ["", "**Bodies** (each in its link's frame)."]
    for i, (spec, key) in enumerate(zip(st.links, variant.bodies), start=1):
        opt = spec.option(key)
        body = opt.text.format(**{n: symbol_tex(n) for n in variant.parameters})
        used = [n for n in variant.parameters if "{" + n + "}" in opt.text]
        vals = "" if variant.is_paper else " (" + ", ".join(value_text(variant, n) for n in used) + ")"
        lines.append(f"* Link {i}, the {spec.name}: {body}{vals}.")
    geometry = [n for n in st.lengths if all("{" + n + "}" not in spec.option(k).text
                                             for spec, k in zip(st.links, variant.bodies))]
    if geometry:
        lines.append("* Lengths of the chain: " + ", ".join(value_text(variant, n) for n in geometry)
                     + ".")
    lines += ["", f"Gravity: {st.gravity_tex}."]
    if not variant.is_paper:
        lines += ["", "**Your values.** " + ", ".join(value_text(variant, n)
                                                     for n in variant.parameters) + "."]
    q = ", ".join(f"q{i + 1}" for i in range(variant.n))
    if variant.is_paper:
        lines += ["", f"**Symbols.** Write each answer as a sympy expression in {q}, g and the "
                      f"parameters {', '.join(variant.parameters)}."]
    else:
        lines += ["", f"**Symbols.** Write each answer as a sympy expression in {q} and g only, "
                      "with your arm's numbers as exact fractions (`sp.Rational(3, 10)`, not "
                      "`0.3`; in Python `3/10` is a decimal number)."]
    items = variant.items() if items is None else tuple(items)
    if items:
        lines += ["", "**Asked.**"]
        lines += [f"* `{n}` — {describe_item(variant, n)}" for n in items]
    return "\n".join(lines) + "\n"
