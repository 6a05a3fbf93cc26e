"""The scanner of English left in a Russian text (tests/test_i18n_reach.py, tests/test_notebooks.py).

:func:`english_words` finds the English words of a text outside formulas, code, quoted values,
names and symbols (its own test is in tests/test_i18n_reach.py); :func:`english_in` applies it to
what a reader sees of an executed notebook, its outputs and figures."""
from __future__ import annotations

import html
import re

#: names a Russian text keeps as they are: file formats, tools, models' and people's names, the
#: options' metavariables, the functions an expression may use, URDF joint types, the API's
#: argument names that a message starts with (the field the message is about), the commands,
#: Python and its printed constants, the formulas' max and min, the peers' algorithms (Pinocchio's RNEA, CRBA)
KEPT = set("""
lelib sympy numpy nbgrader xacro URDF JSON YAML CSV PNG SVG XML SCARA PUMA DH Corke Armstrong UR
NAME VALUE LINK FILE STUDY DIR ID COURSE ASSIGNMENT QDD QD QG QM QS QK QF Ixx Iyy Izz Ixy Iyz Ixz
sin cos tan sqrt exp pi Rational Matrix revolute prismatic continuous fixed mimic true false dh mdh
stderr stdout command model tip set numeric readout params parameters name duration urdf
dx dz rz mass com inertia primitive joint links pseudo_inertia convention gravity check
coefficients evaluate export models reproduce grade solutions variants assignments scara
True False None max min Pinocchio RNEA CRBA Python
floating planar pinocchio SQLite bubblewrap bwrap Linux Fedora formgrader sudo Universal Robots qd qdd
""".split())
_HIDE = [
    r"<[^>]*>",                          # HTML tags, XML elements
    r"\$[^$]*\$",                        # formulas
    r"`[^`]*`",                          # code
    r"'[^']*'|\"[^\"]*\"",               # quoted values and names (reprs)
    r"(?<![\w-])--?[A-Za-z][\w-]*",      # options
    r"\S*[\\/]\S*",                      # paths
    r"\S*\w\.\w\S*",                     # dotted names: lelib.patterns, report.json, STUDIES[...].defaults
    r"(?<!\w)\.\w+",                      # file extensions: .yaml
    r"\b\w+(?:-\w+)+\b",                 # hyphenated names: paper-3dof, ps3-coefficients
    r"\b\w*[\d_]\w*\b",                  # identifiers with a digit or an underscore: m311, Q_D
    r"&[a-z]+;",                         # HTML entities
    r"\b[RP]{2,}\b",                      # an arm's joints in the paper's letters: RPR
    r"^\s*\w+(?:\[[^\]]*\]|\([^)]*\))?(?=:)",  # the field a message begins with: ``kind: ожидалось …``,
                                          # ``specs['x']: …``, ``drive(t, q, qd): …``
]


def english_words(text):
    """The English words of ``text`` outside formulas, code, quotes, names and symbols."""
    for pattern in _HIDE:
        text = re.sub(pattern, " ", text)
    return sorted({w for w in re.findall(r"[A-Za-z]{2,}", text) if w not in KEPT})


def assert_russian(text, where):
    words = english_words(text)
    assert not words, f"{where}: English left in Russian: {words} in {text!r}"
    assert re.search("[а-яё]", text, re.I), f"{where}: no Russian in {text!r}"


#: what a reader sees of an output as text; text/plain only when nothing richer is shown (the
#: repr under a widget, a figure, a formula or a table); formulas (text/latex) and errors are not prose
_RICHER = ("text/html", "text/markdown", "text/latex", "image/", "application/vnd.jupyter.widget-view")


def reader_texts(cell):
    """The texts a reader of an executed code cell sees: its stdout, and per rich output its
    Markdown, HTML, or (shown alone) plain text."""
    out = []
    for o in cell["outputs"]:
        if o["output_type"] == "stream" and o["name"] == "stdout":
            out.append(o["text"])
        data = o.get("data", {})
        if "text/markdown" in data:
            out.append(data["text/markdown"])
        if "text/html" in data:                         # as shown: &#x27;m311&#x27; is 'm311'
            out.append(html.unescape(data["text/html"]))
        if "text/plain" in data and not any(m.startswith(_RICHER) for m in data):
            out.append(data["text/plain"])
    return out


def english_in(res):
    """(where, English words, text) of each English text a Russian notebook's run showed:
    ``res["cells"]``, its executed cells (not the test's own cells of natural answers, metadata
    ``lelib_natural``), and ``res["figures"]``, the texts of its figures (tests/figure_texts.py)."""
    bad = []
    for i, cell in enumerate(res["cells"]):
        if cell["cell_type"] != "code" or cell["metadata"].get("lelib_natural"):
            continue
        for text in reader_texts(cell):
            for line in text.splitlines():
                if english_words(line):
                    bad.append((f"cell {i}", english_words(line), line.strip()[:160]))
    for k, texts in enumerate(res["figures"]):
        for text in texts:
            if english_words(text):
                bad.append((f"figure {k + 1}", english_words(text), text[:160]))
    return bad
