"""The paper's notation: pair lists, 1-based coefficient names (section 2).

* ``pairs(n)`` — the C(n,2) pairs (l, t), l < t, in lexicographic order; the column
  index h of K runs over this list (1-based in names).
* Names: per-link ``m{k}{i}{j}``, ``s{k}{i}{j}``, ``k{k}{i}{h}``; totals ``m{i}{j}``,
  ``s{i}{j}``, ``k{i}{h}``; gravity ``QG{i}``.  For n ≥ 10 the indices are separated by
  underscores (``m_10_1_2``) so that names stay unambiguous.

>>> pairs(3)
[(1, 2), (1, 3), (2, 3)]
>>> parse_name('k312', n=3)
Coefficient(kind='k', link=3, i=1, j=2)
>>> pair_of(3, 2)
(1, 3)
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import combinations

from .i18n import N_, gettext as _

__all__ = ["pairs", "pair_of", "pair_index", "Coefficient", "parse_name", "parse_sum",
           "coefficient_name", "coefficient_unit", "KINDS", "EFFECT_WORDS", "effect_name",
           "effect_names", "drive_name", "joint_name", "link_name", "time_label"]

KINDS = ("m", "s", "k", "QG")


def pairs(n: int):
    """The C(n,2) index pairs (l, t), l < t, 1-based, lexicographic: h = 1 … C(n,2)."""
    return list(combinations(range(1, n + 1), 2))


def pair_of(n: int, h: int):
    """Pair (l, t) of column ``h`` (1-based) of K."""
    p = pairs(n)
    if not 1 <= h <= len(p):
        raise ValueError(_("h must be between 1 and C({n},2) = {count}, got {h}").format(n=n, count=len(p), h=h))
    return p[h - 1]


def pair_index(n: int, l: int, t: int):
    """Column h (1-based) of the pair (l, t), l < t."""
    if not (1 <= l < t <= n):
        raise ValueError(_("a pair needs 1 <= l < t <= {n}, got ({l}, {t})").format(n=n, l=l, t=t))
    return pairs(n).index((l, t)) + 1


@dataclass(frozen=True)
class Coefficient:
    """A named coefficient. ``link`` is None for totals; ``j`` is h for K; QG uses only ``i``."""

    kind: str
    link: int | None
    i: int
    j: int | None = None

    @property
    def name(self):
        return coefficient_name(self.kind, self.i, self.j, link=self.link)


def coefficient_name(kind, i, j=None, *, link=None, n=None):
    """1-based name: ``coefficient_name('m', 1, 1, link=3) == 'm311'``."""
    if kind == "QG":
        return f"QG{i}"
    idx = [x for x in (link, i, j) if x is not None]
    if any(x >= 10 for x in idx) or (n is not None and n >= 10):
        return kind + "".join(f"_{x}" for x in idx)
    return kind + "".join(str(x) for x in idx)


_NAME = re.compile(r"^(m|s|k)(\d+(?:_\d+)*|(?:_\d+)+)$")


def parse_name(name: str, n: int) -> Coefficient:
    """Parse ``'m311'`` (per-link), ``'m11'`` (total), ``'k12'``, ``'QG3'`` for an n-joint model.

    Raises ``ValueError`` with the accepted forms for anything else or out-of-range indices.
    """
    if not isinstance(name, str):
        raise TypeError(_("coefficient name must be a string, got {type}").format(type=type(name).__name__))
    s = name.strip()
    m = re.fullmatch(r"QG_?(\d+)", s)
    if m:
        i = int(m.group(1))
        if not 1 <= i <= n:
            raise ValueError(_("coefficient {name}: joint index must be 1..{n}").format(name=repr(name), n=n))
        return Coefficient("QG", None, i)
    m = _NAME.match(s)
    if not m:
        raise ValueError(_("unknown coefficient {name}: use m<k><i><j> / s<k><i><j> / k<k><i><h> per link, "
                           "m<i><j> / s<i><j> / k<i><h> for totals, or QG<i> (1-based)").format(name=repr(name)))
    kind, digits = m.group(1), m.group(2)
    if "_" in digits:
        idx = [int(x) for x in digits.strip("_").split("_")]
    else:
        if n >= 10:
            raise ValueError(_("coefficient {name}: with n = {n} joints write indices with underscores, "
                               "e.g. {kind}_10_1_2").format(name=repr(name), n=n, kind=kind))
        idx = [int(c) for c in digits]
    if len(idx) == 3:
        link, i, j = idx
    elif len(idx) == 2:
        link, (i, j) = None, idx
    else:
        raise ValueError(_("coefficient {name}: expected 2 indices (total) or 3 (per link)").format(name=repr(name)))
    jmax = len(pairs(n)) if kind == "k" else n
    if link is not None and not 1 <= link <= n:
        raise ValueError(_("coefficient {name}: link index must be 1..{n}").format(name=repr(name), n=n))
    if not 1 <= i <= n:
        raise ValueError(_("coefficient {name}: i must be 1..{n}").format(name=repr(name), n=n))
    if not 1 <= j <= jmax:
        if kind == "k":
            raise ValueError(_("coefficient {name}: h (pair index) must be 1..{n}").format(name=repr(name), n=jmax))
        raise ValueError(_("coefficient {name}: j must be 1..{n}").format(name=repr(name), n=jmax))
    return Coefficient(kind, link, i, j)


def coefficient_unit(name: str, kinds) -> str:
    """SI unit of a coefficient for joints of the given ``kinds`` ('revolute'/'prismatic').

    H carries kg·m²; each derivative by a prismatic q (a length) takes one metre away, so
    m_ij (indices i, j), s_ij (i, j, j) and k_ih (i, l, t) are kg·m^(2 − #prismatic);
    Q_G,i is N·m for a revolute joint i and N for a prismatic one.

    >>> kinds = ('revolute', 'prismatic', 'revolute')       # paper-3dof
    >>> [coefficient_unit(c, kinds) for c in ('m11', 'm222', 'm23', 's21', 'k11', 'QG3')]
    ['kg·m²', 'kg', 'kg·m', 'kg·m', 'kg·m', 'N·m']
    >>> coefficient_unit('m12', ('revolute', 'revolute'))   # j = 2 > C(2,2): not a pair index
    'kg·m²'
    """
    kinds = tuple(kinds)
    c = parse_name(name, len(kinds))
    prism = lambda i: kinds[i - 1] == "prismatic"
    if c.kind == "QG":
        return "N" if prism(c.i) else "N·m"
    idx = ((c.i, c.j) if c.kind == "m" else (c.i, c.j, c.j) if c.kind == "s"
           else (c.i,) + pair_of(len(kinds), c.j))
    e = 2 - sum(prism(i) for i in idx)
    return {2: "kg·m²", 1: "kg·m", 0: "kg", -1: "kg/m"}.get(e, f"kg·m^{e}")


def parse_sum(name: str, n: int):
    """A name or a sum of names, ``'m211+m311'`` (Fig. 4's m11 split by link), as Coefficients.

    >>> [c.name for c in parse_sum('m211 + m311', 3)]
    ['m211', 'm311']
    """
    if not isinstance(name, str):
        raise TypeError(_("coefficient name must be a string, got {type}").format(type=type(name).__name__))
    parts = [p.strip() for p in name.split("+")]
    if any(not p for p in parts):
        raise ValueError(_("coefficient {name}: empty term in the sum; write e.g. 'm211+m311'").format(name=repr(name)))
    return [parse_name(p, n) for p in parts]


# ---------------------------------------------------------------------------------------
# the words of eq. (7) and of the drives, in the reader's language (lelib.i18n)
# ---------------------------------------------------------------------------------------
#: the parts of a drive force, eq. (7): the inertial forces — tangential ``Q_M = M q̈``,
#: centrifugal ``Q_S = S q̇²``, Coriolis ``Q_K = 2K q̇_l q̇_t`` (section 2) — gravity ``Q_G``
#: and external loads ``Q_F`` (messages: said by :func:`effect_name`)
EFFECT_WORDS = {"QM": N_("tangential"), "QS": N_("centrifugal"), "QK": N_("Coriolis"),
                "QG": N_("gravity"), "QF": N_("external loads")}


def effect_name(key) -> str:
    """The short name of a part of the drive force (``'QM'`` → ``'tangential'``; in Russian, the
    paper's word ``'касательные'``), in the current language.

    >>> effect_name("QK")
    'Coriolis'
    """
    if key not in EFFECT_WORDS:
        raise ValueError(_("effect: expected one of {effects}, got {value}").format(
            effects=", ".join(EFFECT_WORDS), value=repr(key)))
    return _(EFFECT_WORDS[key])


def effect_names(keys=("QM", "QS", "QK", "QG")) -> dict:
    """``{key: effect_name(key)}`` for a table's columns, in the order given.

    >>> effect_names()
    {'QM': 'tangential', 'QS': 'centrifugal', 'QK': 'Coriolis', 'QG': 'gravity'}
    """
    return {k: effect_name(k) for k in keys}


def drive_name(i) -> str:
    """``'drive 1'`` (``'привод 1'``): drive ``i`` (1-based, as the paper numbers them)."""
    return _("drive {i}").format(i=i)


def joint_name(i) -> str:
    """``'joint 1'`` (``'пара 1'``): joint ``i`` (1-based)."""
    return _("joint {i}").format(i=i)


def link_name(k) -> str:
    """``'link 1'`` (``'звено 1'``): link ``k`` (1-based)."""
    return _("link {k}").format(k=k)


def time_label() -> str:
    """The time axis of a figure along a motion: ``'time t [s]'`` (``'время t [с]'``)."""
    return _("time t [s]")
