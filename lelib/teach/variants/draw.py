"""Drawing a variant: families of arms, "nice" parameter values, seeds, and the seed of a student.

A variant is drawn from a **family** (which structures, which bodies, how hard) by a seed:
``numpy.random.Generator(PCG64(seed))``.  The draws read the generator's raw 64-bit stream
(:meth:`numpy.random.PCG64.random_raw`, fixed by the PCG64 algorithm itself) with an unbiased
rejection rule, rather than ``Generator.integers``, whose output NumPy does not promise to keep
across versions (NEP 19): a seed gives the same arm on every machine and NumPy version.

The seed of a student is ``HMAC-SHA256(course secret, canonical encoding of (course id,
assignment, student id))`` read as a 128-bit integer — a pure function of its inputs: no
``hash()`` (randomised per process), no dict order.  The encoding
(:func:`canonical_encoding`) is versioned, length-prefixed UTF-8 (NFC), so that no two
different triples encode alike.
"""
from __future__ import annotations

import hashlib
import hmac
import unicodedata
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .arms import STRUCTURES, parameter_kind, structure

__all__ = ["Family", "FAMILIES", "DIFFICULTIES", "VALUE_POOLS", "family", "canonical_encoding",
           "student_seed", "Draws", "draw_description"]

ENCODING_TAG = b"lelib-variant-v1"

#: difficulty → what it means (practice and assignment families)
DIFFICULTIES = {
    1: "warm-up: each link's first body (the paper's tube, centred bar and point mass; rods and "
       "point masses), whole-number masses, lengths in quarters of a metre; asked: the inertia "
       "coefficients m_kij",
    2: "every body of the family, simple fractions; asked: m_kij and the gravity forces Q_G,i",
    3: "every body, simple fractions; asked: every non-zero m_kij, s_kij, k_kih and Q_G,i",
}

#: "nice" values by parameter kind and difficulty (SI units: kg, m) — small integers and
#: simple fractions, so that a student can work by hand
VALUE_POOLS = {
    1: {"mass": ("1", "2", "3", "4"),
        "length": ("1/4", "1/2", "3/4", "1"),
        "radius": ("1/10", "1/5"),
        "section": ("1/10", "1/5")},
    2: {"mass": ("1", "3/2", "2", "5/2", "3", "4", "5"),
        "length": ("1/5", "1/4", "3/10", "2/5", "1/2", "3/5", "3/4", "4/5", "1"),
        "radius": ("1/20", "1/10", "1/8", "1/5"),
        "section": ("1/20", "1/10", "1/8", "1/5")},
}
VALUE_POOLS[3] = VALUE_POOLS[2]


@dataclass(frozen=True)
class Family:
    """Which arms a variant may be: structures, bodies per structure (None: every body the
    structure offers; at difficulty 1 only each link's first), and the difficulty."""

    name: str
    structures: tuple
    difficulty: int = 2
    bodies: tuple | None = None          # ((structure, (link options…) per link), …)
    description: str = ""

    def __post_init__(self):
        if not self.structures:
            raise ValueError(f"family {self.name!r}: give at least one structure")
        for s in self.structures:
            structure(s)
        if self.difficulty not in DIFFICULTIES:
            raise ValueError(f"difficulty: expected one of {sorted(DIFFICULTIES)}, got "
                             f"{self.difficulty!r}")

    def options(self, key):
        """The body choices per link of structure ``key`` in this family."""
        st = structure(key)
        for s, per_link in (self.bodies or ()):
            if s == key:
                return tuple(tuple(o) for o in per_link)
        if self.difficulty == 1:
            return tuple((spec.options[0].key,) for spec in st.links)
        return tuple(tuple(o.key for o in spec.options) for spec in st.links)

    def size(self):
        """How many different arms the family holds (structures × bodies × values)."""
        pools = VALUE_POOLS[self.difficulty]
        return sum(_count(structure(key), combo, pools)
                   for key in self.structures for combo in _product(self.options(key)))


def _product(options):
    out = [()]
    for opts in options:
        out = [c + (o,) for c in out for o in opts]
    return out


def _count(st, combo, pools):
    """Arms of one structure and bodies: the free values times, for each length, the bounded
    values (radii, sections) its value allows — as :func:`draw_description` draws them."""
    names = st.parameters(combo)
    count = 1
    for n in names:
        if st.bound(combo, n) is None and parameter_kind(n) != "length":
            count *= len(pools[parameter_kind(n)])
    for ln in (n for n in names if parameter_kind(n) == "length"):
        bounded = [n for n in names if st.bound(combo, n) == ln]
        per_value = 0
        for L in (Fraction(x) for x in pools["length"]):
            c = 1
            for n in bounded:
                c *= max(1, sum(1 for x in pools[parameter_kind(n)] if Fraction(x) <= L / 2))
            per_value += c
        count *= per_value
    return count


#: the families of the course: one per assignment that has variants, and the practice families
FAMILIES = {
    "paper": Family("paper", ("rpr",), 2, description="the paper's R–P–R structure, any bodies"),
    "rrp": Family("rrp", ("rrp",), 2, description="R–R–P: column, shoulder, telescopic boom"),
    "rrr": Family("rrr", ("rrr",), 2, description="a planar 3R arm in a vertical plane"),
    "scara": Family("scara", ("rrpr",), 2, description="a SCARA-like R–R–P–R arm"),
    "three-dof": Family("three-dof", ("rpr", "rrp", "rrr"), 2,
                        description="every 3-DOF structure (R–P–R, R–R–P, R–R–R)"),
    "any": Family("any", tuple(STRUCTURES), 2, description="every structure of the family"),
    # problem sets 1 and 3 ask for the same names (A01 …, m111 …) of every 3-DOF arm
    "ps1-transforms": Family("ps1-transforms", ("rpr", "rrp", "rrr"), 2,
                             description="transforms of a 3-DOF arm"),
    # problem set 2 names the paper's bodies (H_tube, H_bar, H_point): their values vary
    "ps2-pseudo-inertia": Family("ps2-pseudo-inertia", ("rpr",), 2,
                                 bodies=(("rpr", (("tube",), ("bar-centred",), ("point",))),),
                                 description="the paper's bodies with other values"),
    "ps3-coefficients": Family("ps3-coefficients", ("rpr", "rrp", "rrr"), 3,
                               description="every coefficient of a 3-DOF arm"),
}


def family(spec, difficulty=None) -> Family:
    """A family by name (:data:`FAMILIES`) or as given, at ``difficulty`` if given."""
    if isinstance(spec, Family):
        fam = spec
    elif isinstance(spec, str) and spec in FAMILIES:
        fam = FAMILIES[spec]
    elif isinstance(spec, str) and spec in STRUCTURES:
        fam = Family(spec, (spec,), 2)
    else:
        raise ValueError(f"family: {spec!r} is not a family; choose one of "
                         f"{', '.join(FAMILIES)} or a structure ({', '.join(STRUCTURES)})")
    if difficulty is not None and difficulty != fam.difficulty:
        if isinstance(difficulty, bool) or not isinstance(difficulty, (int, np.integer)) \
                or int(difficulty) not in DIFFICULTIES:
            raise ValueError(f"difficulty: expected one of {sorted(DIFFICULTIES)}, got {difficulty!r}")
        fam = Family(fam.name, fam.structures, int(difficulty), fam.bodies, fam.description)
    return fam


# ---------------------------------------------------------------------------------------
# seeds
# ---------------------------------------------------------------------------------------
def _field(value, what):
    if not isinstance(value, str):
        raise TypeError(f"{what}: expected a string, got {type(value).__name__}")
    v = unicodedata.normalize("NFC", value).strip()
    if not v:
        raise ValueError(f"{what}: must not be empty")
    return v.encode("utf-8")


def canonical_encoding(course, assignment, student) -> bytes:
    """``b'lelib-variant-v1'`` then, for course, assignment and student in that order, the
    4-byte big-endian length and the UTF-8 bytes of the NFC-normalised, stripped string."""
    out = bytearray(ENCODING_TAG)
    for value, what in ((course, "course"), (assignment, "assignment"), (student, "student")):
        b = _field(value, what)
        out += len(b).to_bytes(4, "big") + b
    return bytes(out)


def _secret(secret):
    if isinstance(secret, str):
        secret = secret.encode("utf-8")
    if not isinstance(secret, (bytes, bytearray)):
        raise TypeError(f"secret: expected a string or bytes, got {type(secret).__name__}")
    if len(secret) < 16:
        raise ValueError("secret: the course secret must be at least 16 bytes long (e.g. "
                         "python -c 'import secrets; print(secrets.token_hex(32))')")
    return bytes(secret)


def student_seed(course, assignment, student, secret) -> int:
    """The variant seed of a student: HMAC-SHA256(secret, :func:`canonical_encoding`), its
    first 16 bytes as a big-endian integer.  Without the secret nobody can predict it."""
    digest = hmac.new(_secret(secret), canonical_encoding(course, assignment, student),
                      hashlib.sha256).digest()
    return int.from_bytes(digest[:16], "big")


# ---------------------------------------------------------------------------------------
# draws
# ---------------------------------------------------------------------------------------
class Draws:
    """Uniform choices from ``Generator(PCG64(seed))``'s raw 64-bit stream (see the module)."""

    def __init__(self, seed):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        self.generator = np.random.Generator(np.random.PCG64(self.seed))

    def index(self, n) -> int:
        """An integer uniform on 0 … n − 1 (rejection: no modulo bias)."""
        if n < 1:
            raise ValueError("nothing to choose from")
        limit = (1 << 64) - ((1 << 64) % n)
        while True:
            x = int(self.generator.bit_generator.random_raw())
            if x < limit:
                return x % n

    def choice(self, seq):
        seq = tuple(seq)
        return seq[self.index(len(seq))]


def draw_description(seed, fam: Family):
    """(structure key, bodies, values {name: Fraction}) drawn by ``seed`` from ``fam``."""
    d = Draws(seed)
    key = d.choice(fam.structures)
    st = structure(key)
    bodies = tuple(d.choice(opts) for opts in fam.options(key))
    pools = VALUE_POOLS[fam.difficulty]
    values = {}
    for name in st.parameters(bodies):
        pool = [Fraction(x) for x in pools[parameter_kind(name)]]
        bound = st.bound(bodies, name)
        if bound is not None:
            pool = [x for x in pool if x <= values[bound] / 2] or [min(pool)]
        values[name] = d.choice(pool)
    return key, bodies, values

