"""The scanner of English left in a Russian text (tests/test_i18n_reach.py, tests/test_notebooks.py).

:func:`english_words` finds the English words of a text outside formulas, code, quoted values,
names and symbols; its own test is in tests/test_i18n_reach.py."""
from __future__ import annotations

import re

#: names a Russian text keeps as they are: file formats, tools, models' and people's names, the
#: options' metavariables, the functions an expression may use, URDF joint types, the API's
#: argument names that a message starts with (the field the message is about), the commands,
#: Python's printed constants, the formulas' max and min, the peers' algorithms (Pinocchio's RNEA, CRBA)
KEPT = set("""
lelib sympy numpy nbgrader xacro URDF JSON YAML CSV PNG SVG XML SCARA PUMA DH Corke Armstrong UR
NAME VALUE LINK FILE STUDY DIR ID COURSE ASSIGNMENT QDD QD QG QM QS QK Ixx Iyy Izz Ixy Iyz Ixz
sin cos tan sqrt exp pi Rational Matrix revolute prismatic continuous fixed mimic true false dh mdh
stderr stdout command model tip set numeric readout params parameters name duration urdf
dx dz rz mass com inertia primitive joint links pseudo_inertia convention gravity check
coefficients evaluate export models reproduce grade solutions variants assignments scara
True False None max min Pinocchio RNEA CRBA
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
    r"^\s*\w+(?=:)",                      # the field a message begins with: ``kind: ожидалось …``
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
