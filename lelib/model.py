"""The model: a chain of links, each a joint and a body (paper, section 1).

A link's transform is ``A_(i-1),i(q_i) = B_i · exp(D_i q_i) · F_i`` — a fixed
part *before* the joint motion, the motion itself, a fixed part *after* it.
The derivative inserts ``D_i`` right after the motion (D-insertion).

* modified (Craig) DH: ``Rx(α) Tx(a) Rz(θ) Tz(d)`` — motion last, ``∂A/∂q = A·D`` as in
  the paper;
* standard DH: ``Rz(θ) Tz(d) Tx(a) Rx(α)`` — motion first, ``∂A/∂q = D·A``;
* explicit: any fixed transform, then a rotation about / translation along any
  local axis (then, optionally, another fixed transform).

Examples
--------
>>> import sympy as sp
>>> from lelib.bodies import point_mass
>>> l, m = sp.symbols('l m', positive=True)
>>> arm = Model([Link.dh(a=l, alpha=0, d=0, theta=0, body=point_mass(m))], name='pendulum')
>>> arm.n, arm.q
(1, (q1,))
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field, replace

import numpy as np
import sympy as sp

from . import _numeric
from .bodies import Body, massless, validate_pseudo_inertia_values
from .i18n import gettext as _, ngettext
from .notation import link_name
from .transforms import generator, inverse, joint_motion, rotx, rotz, trans, unit_axis

__all__ = ["Joint", "Link", "Model", "joint_symbols"]

JOINT_KINDS = ("revolute", "prismatic")

#: numeric copies for float values kept per symbolic model (the last ones used)
NUMERIC_RECENT = 8


def joint_symbols(n):
    """The generalized coordinates ``q1 … qn`` as real sympy symbols."""
    return tuple(sp.Symbol(f"q{i + 1}", real=True) for i in range(n))


@dataclass(frozen=True)
class Joint:
    """A one-DOF joint ("pair of the fifth class"): revolute about, or prismatic along, ``axis``."""

    kind: str = "revolute"
    axis: tuple = (0, 0, 1)

    def __post_init__(self):
        if self.kind not in JOINT_KINDS:
            raise ValueError(f"joint: unknown joint type {self.kind!r}; use 'revolute' or 'prismatic'")
        object.__setattr__(self, "axis", unit_axis(self.axis, field="joint axis"))

    @property
    def D(self) -> sp.Matrix:
        """The constant generator matrix D of this joint."""
        return generator(self.kind, self.axis)

    def motion(self, q):
        """``exp(D q)``."""
        return joint_motion(self.kind, self.axis, q)


def _as_matrix(T, field_name):
    if T is None:
        return sp.eye(4)
    if isinstance(T, sp.ImmutableMatrix) and T.shape == (4, 4):
        return T                            # already sympy entries: nothing to convert
    try:
        M = sp.Matrix(T)
    except Exception:
        raise TypeError(f"{field_name}: expected a 4×4 homogeneous transform") from None
    if M.shape != (4, 4):
        raise ValueError(f"{field_name}: expected a 4×4 homogeneous transform, got shape {M.shape}")
    return sp.ImmutableMatrix(M.applyfunc(sp.sympify))


@dataclass(frozen=True, eq=False)
class Link:
    """One link: the joint that moves it, its body, and the fixed parts of ``A_(i-1),i``."""

    joint: Joint
    body: Body = field(default_factory=massless)
    before: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    after: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    name: str = ""
    convention: str = "explicit"
    #: the DH parameters (a, alpha, d, theta) of a dh / mdh link; None for explicit links
    dh_parameters: dict | None = None

    def __post_init__(self):
        object.__setattr__(self, "before", _as_matrix(self.before, "before"))
        object.__setattr__(self, "after", _as_matrix(self.after, "after"))
        if not isinstance(self.body, Body):
            raise TypeError(f"body: expected a lelib Body, got {type(self.body).__name__}")

    # -- constructors ------------------------------------------------------------------
    @classmethod
    def dh(cls, a=0, alpha=0, d=0, theta=0, joint="revolute", body=None, name=""):
        """Standard DH link ``Rz(θ+q) Tz(d) Tx(a) Rx(α)`` (revolute) or with ``d+q`` (prismatic).

        The joint motion comes first, so ``∂A/∂q = D·A``.
        """
        j = Joint(joint, (0, 0, 1))
        a, alpha, d, theta = (sp.sympify(v) for v in (a, alpha, d, theta))
        # Rz(θ) commutes with the z-motion (rotation or translation), so both kinds
        # read "motion · fixed": A = exp(D q) · Rz(θ) Tz(d) Tx(a) Rx(α).
        after = rotz(theta) * trans(0, 0, d) * trans(a, 0, 0) * rotx(alpha)
        return cls(j, body or massless(), sp.eye(4), _simp(after), name, "dh",
                   dict(a=a, alpha=alpha, d=d, theta=theta))

    @classmethod
    def mdh(cls, a=0, alpha=0, d=0, theta=0, joint="revolute", body=None, name=""):
        """Modified (Craig) DH link ``Rx(α) Tx(a) Rz(θ+q) Tz(d)`` (or ``d+q``).

        The joint motion is the last factor, so ``∂A/∂q = A·D`` as in the paper.
        """
        j = Joint(joint, (0, 0, 1))
        a, alpha, d, theta = (sp.sympify(v) for v in (a, alpha, d, theta))
        before = rotx(alpha) * trans(a, 0, 0) * rotz(theta) * trans(0, 0, d)
        return cls(j, body or massless(), _simp(before), sp.eye(4), name, "mdh",
                   dict(a=a, alpha=alpha, d=d, theta=theta))

    @classmethod
    def explicit(cls, joint="revolute", axis=(0, 0, 1), before=None, after=None, body=None, name=""):
        """A fixed transform ``before``, then the joint motion about/along ``axis``, then ``after``."""
        return cls(Joint(joint, axis), body or massless(), _as_matrix(before, "before"),
                   _as_matrix(after, "after"), name, "explicit")

    # -- kinematics --------------------------------------------------------------------
    @property
    def kind(self):
        return self.joint.kind

    def transform(self, q):
        """``A_(i-1),i(q)`` (symbolic)."""
        return self.before * self.joint.motion(q) * self.after

    @property
    def free_symbols(self):
        return self.before.free_symbols | self.after.free_symbols | self.body.H.free_symbols

    def subs(self, values):
        body = self.body.subs(values)
        return replace(self, body=body, before=self.before.subs(values), after=self.after.subs(values))


def _is_number(v):
    """A real or complex number (int, float, numpy or sympy number) — not a bool, str or symbol."""
    if isinstance(v, (bool, np.bool_, str)):
        return False
    try:
        e = sp.sympify(v)
    except (sp.SympifyError, TypeError, ValueError):
        return False
    return isinstance(e, sp.Expr) and e.is_number


def _simp(T):
    return T.applyfunc(sp.expand)


class Model:
    """A serial chain of :class:`Link`s with a gravity vector.

    Parameters
    ----------
    links : sequence of Link
    gravity : 3-vector in the base frame (default ``(0, 0, -9.81)``; may be symbolic)
    name : str
    defaults : dict mapping parameter symbols (or names) to numeric values, used by
        :meth:`numeric` when the model has symbolic parameters.
    """

    __slots__ = ("links", "gravity", "name", "description", "defaults", "_cache", "_frozen")

    def __init__(self, links, gravity=(0, 0, -9.81), name="model", defaults=None, description=""):
        links = list(links)
        if not links:
            raise ValueError("links: a model needs at least one link")
        for i, L in enumerate(links):
            if not isinstance(L, Link):
                raise TypeError(f"links[{i}]: expected a lelib Link, got {type(L).__name__}")
        if isinstance(gravity, str):    # would be read character by character as symbols
            raise TypeError(f"gravity: expected a 3-vector [gx, gy, gz], got the string {gravity!r}")
        try:
            g = list(gravity)
        except TypeError:
            raise TypeError("gravity: expected a 3-vector [gx, gy, gz]") from None
        if len(g) != 3:
            raise ValueError(f"gravity: expected 3 components [gx, gy, gz], got {len(g)}")
        try:
            grav = sp.ImmutableMatrix([sp.sympify(x) for x in g])
        except (sp.SympifyError, TypeError, ValueError):
            raise TypeError(f"gravity: components must be numbers or sympy expressions, got {g}") from None
        for x in grav:
            if x.is_number and (not x.is_finite or not x.is_real):
                raise ValueError(f"gravity: components must be finite real numbers, got {list(grav)}")
        if not isinstance(name, str):
            raise TypeError(f"name: expected a string, got {type(name).__name__}")
        set_ = object.__setattr__
        set_(self, "_frozen", False)
        set_(self, "_cache", {})
        set_(self, "links", tuple(links))
        set_(self, "gravity", grav)
        set_(self, "name", name)
        set_(self, "description", description)
        free = {s.name: s for s in self.free_symbols}
        dflt = {}
        for k, v in (defaults or {}).items():
            key = k.name if isinstance(k, sp.Symbol) else str(k)
            if key not in free:
                raise ValueError(f"defaults: {key!r} is not a parameter of model {name!r}; "
                                 f"its parameters are {sorted(free)}")
            if not _is_number(v):
                raise ValueError(f"defaults: {key} must be a number, got {v!r}")
            dflt[free[key]] = v
        set_(self, "defaults", dflt)
        set_(self, "_frozen", True)

    def __setattr__(self, name, value):
        # immutable after construction: the caches (numeric arrays, symbolic terms, the last
        # batch) stay valid for the model's whole life
        raise AttributeError(f"Model is immutable: cannot set {name!r}; build a new model "
                             "(model.subs(...), model.numeric(...), model.with_gravity(...))")

    def __delattr__(self, name):
        raise AttributeError(f"Model is immutable: cannot delete {name!r}")

    def __reduce__(self):
        return (Model, (self.links, tuple(self.gravity), self.name,
                        {s.name: v for s, v in self.defaults.items()}, self.description))

    @property
    def cache(self) -> dict:
        """The model's computed data (numeric arrays, symbolic terms, the last small batch of
        terms), filled on demand by lelib; valid for the model's life since it is immutable."""
        return self._cache

    def _cached(self, key, build):
        c = self._cache
        if key not in c:
            c[key] = build()
        return c[key]

    # -- structure ---------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints (degrees of freedom)."""
        return len(self.links)

    @property
    def q(self):
        """Symbols ``q1 … qn``."""
        return self._cached("q", lambda: joint_symbols(self.n))

    @property
    def kinds(self):
        return tuple(L.kind for L in self.links)

    @property
    def free_symbols(self) -> frozenset:
        """Model parameters that are still symbols (not the joint variables)."""
        def build():
            s = set(self.gravity.free_symbols)
            for L in self.links:
                s |= L.free_symbols
            return frozenset(s)
        return self._cached("free_symbols", build)

    @property
    def parameters(self):
        """Free parameter symbols, sorted by name."""
        return sorted(self.free_symbols, key=lambda s: s.name)

    @property
    def is_numeric(self) -> bool:
        return not self.free_symbols

    def symbol(self, name):
        """The parameter or joint symbol called ``name`` (e.g. ``'m3'``, ``'q2'``)."""
        for s in tuple(self.q) + tuple(self.free_symbols):
            if s.name == name:
                return s
        raise KeyError(f"{name!r} is not a symbol of model {self.name!r}; "
                       f"its symbols are {[s.name for s in self.parameters]}")

    def subs(self, values=None, **kw):
        """A copy with parameters replaced: ``model.subs({'m1': 2.0})`` or ``model.subs(m1=2.0)``."""
        vals = dict(values or {})
        vals.update(kw)
        mapping = {}
        for k, v in vals.items():
            name = k.name if isinstance(k, sp.Symbol) else str(k)
            if name in {x.name for x in self.q}:
                # the links hold no joint variable: substituting one would change nothing
                raise ValueError(_("set: {name} is a joint variable, not a parameter; give joint values as q "
                                   "(e.g. lelib.M(model, q))").format(name=name))
            # a Symbol is matched by name: sp.Symbol('m3') is the model's m3 whatever its assumptions
            s = next((p for p in self.free_symbols if p.name == name), None)
            if s is None:
                raise ValueError(_("set: {name} is not a parameter of model {model}; its parameters are "
                                   "{names}").format(name=repr(k), model=repr(self.name),
                                                     names=[p.name for p in self.parameters]))
            if isinstance(v, str):
                # text is parsed as data (never evaluated): "2.5", "l2/2", "sqrt(2)*l3"
                from .expressions import parse
                v = parse(v, {p.name: p for p in self.free_symbols}, where=f"set: {s.name}")
            elif isinstance(v, (bool, np.bool_)):
                raise TypeError(_("set: {name} must be a number or an expression, got {value}").format(
                    name=s.name, value=repr(v)))
            v = sp.sympify(v)
            if v.is_number and (not v.is_finite or not v.is_real):
                raise ValueError(_("set: {name} must be a finite real number, got {value}").format(name=s.name, value=v))
            mapping[s] = v
        links = []
        for L in self.links:
            try:
                links.append(L.subs(mapping))
            except ValueError as e:
                raise ValueError(f"{link_name(len(links) + 1)}: {e}") from None
        defaults = {k: v for k, v in self.defaults.items() if k not in mapping}
        return Model(links, self.gravity.subs(mapping), self.name, defaults, self.description)

    def with_gravity(self, gravity):
        """A copy with another gravity vector (any direction; may be symbolic)."""
        names = {s.name for s in Model(self.links, gravity).free_symbols}
        return Model(self.links, gravity, self.name,
                     {s.name: v for s, v in self.defaults.items() if s.name in names}, self.description)

    def numeric(self, values=None, **kw):
        """A fully numeric copy: defaults, overridden by ``values``; error if symbols remain.

        A name in ``values`` that is not a free parameter (a typo, or one already
        substituted) is an error rather than silently ignored, and so is a value that is
        not a number.
        """
        given = {(k.name if isinstance(k, sp.Symbol) else str(k)): v for k, v in (values or {}).items()}
        given.update(kw)
        free = {s.name for s in self.free_symbols}
        for k, v in given.items():
            if k not in free:
                raise ValueError(_("numeric: {name} is not a free parameter of model {model}; its free parameters "
                                   "are {names}").format(name=repr(k), model=repr(self.name), names=sorted(free))
                                 + ("" if free else " " + _("(the model is already numeric: start from the symbolic "
                                                            "model, e.g. load_model(name).numeric(...))")))
            if not _is_number(v):
                raise ValueError(_("numeric: {name} must be a number, got {value}").format(name=k, value=repr(v)))
        vals = {s.name: v for s, v in self.defaults.items() if s.name in free}
        vals.update(given)
        if vals and free <= set(vals) and all(isinstance(v, (float, np.floating))
                                              for v in vals.values()):
            # float values (a slider): the last few copies are kept, a new one is built from
            # the compiled plan; exact values (ints, rationals) take the exact path below
            key = tuple(sorted((k, float(v)) for k, v in vals.items()))
            recent = self._cache.setdefault("numeric_recent", {})
            m = recent.pop(key, None) or self._numeric_floats(vals)
            if m is not None:
                recent[key] = m
                while len(recent) > NUMERIC_RECENT:
                    recent.pop(next(iter(recent)))
                return m
        m = self.subs(vals) if vals else self
        if m.free_symbols:
            raise ValueError(_("model {model}: no value for {names}; pass them, e.g. model.numeric(m1=1.0)").format(
                model=repr(self.name), names=sorted(s.name for s in m.free_symbols)))
        return m

    # -- numeric copies for float values (a slider's refresh) ---------------------------
    def _numeric_plan(self):
        """What :meth:`numeric` substitutes: every entry with a parameter in it, evaluated by
        one compiled function of the parameters (built once per model); None if an entry
        cannot be evaluated that way (the exact path is used then).  The matrices without a
        parameter are converted to floats here, once."""
        names = sorted(s.name for s in self.free_symbols)
        syms = [self.symbol(nm) for nm in names]
        mats = {}
        for i, L in enumerate(self.links):
            mats[(i, "before")], mats[(i, "after")], mats[(i, "H")] = L.before, L.after, L.body.H
        mats[(None, "gravity")] = self.gravity
        slots, exprs, flat, floats, const = {}, [], {}, {}, {}
        for key, M in mats.items():
            entries = list(M)
            idx = [j for j, e in enumerate(entries) if e.free_symbols]
            if not idx:
                const[key] = np.array(M.tolist(), dtype=float)
                continue
            slots[key] = [(j, len(exprs) + t) for t, j in enumerate(idx)]
            exprs += [entries[j] for j in idx]
            flat[key] = entries
            floats[key] = np.array([0.0 if j in idx else float(e) for j, e in enumerate(entries)])
        try:
            fn = sp.lambdify(syms, exprs, modules="math")
        except Exception:  # pragma: no cover - an entry math cannot evaluate
            return None
        return names, fn, slots, flat, floats, const

    def _numeric_floats(self, vals):
        """:meth:`numeric` for float values: the parameters' entries evaluated as floats
        (what sympy's Float arithmetic gives, to rounding), the bodies validated on the
        floats, and the numeric arrays ready; None (→ the exact path) when a value is not
        finite or the plan cannot be used.

        A slider moves one parameter: the matrices whose entries come out the same as in a
        recent copy (keyed on those entries' float bits) are that copy's, already built and
        validated, and so are the arrays of the chain when no ``before``/``after`` changed."""
        plan = self._cached("numeric_plan", self._numeric_plan)
        if plan is None:
            return None
        names, fn, slots, flat, floats, const = plan
        try:
            x = fn(*[float(vals[nm]) for nm in names])
        except (ArithmeticError, ValueError):
            return None
        if not all(math.isfinite(v) for v in x):
            return None
        recent = self._cache.setdefault("numeric_parts", {})
        new = {}
        for key, pos in slots.items():
            got = [x[t] for _, t in pos]
            bits = struct.pack(f"{len(got)}d", *got)
            seen = recent.setdefault(key, {})
            part = seen.pop(bits, None)
            if part is None:
                entries, A = list(flat[key]), floats[key].copy()
                for (j, _), v in zip(pos, got):
                    entries[j] = sp.Float(v)
                    A[j] = v
                shape = (3, 1) if key[1] == "gravity" else (4, 4)
                part = (sp.ImmutableMatrix(*shape, entries), A.reshape(shape))
                if key[1] == "H":
                    body = self.links[key[0]].body
                    if body.check:
                        try:
                            validate_pseudo_inertia_values(part[1], where=body.where())
                        except ValueError as e:
                            raise ValueError(f"{link_name(key[0] + 1)}: {e}") from None
                    part += (Body(part[0], body.label, body.check),)
            seen[bits] = part                      # the newest last, at most NUMERIC_RECENT
            while len(seen) > NUMERIC_RECENT:
                seen.pop(next(iter(seen)))
            new[key] = part
        links = []
        for i, L in enumerate(self.links):
            parts = {f: new.get((i, f)) for f in ("before", "after", "H")}
            if not any(parts.values()):
                links.append(L)
                continue
            links.append(replace(L, body=parts["H"][2] if parts["H"] else L.body,
                                 before=parts["before"][0] if parts["before"] else L.before,
                                 after=parts["after"][0] if parts["after"] else L.after))
        stacked = {f: np.stack([new[(i, f)][1] if (i, f) in new else const[(i, f)]
                                for i in range(len(links))]) for f in ("before", "after", "H")}
        g = new.get((None, "gravity"))
        gravity = g[0] if g else self.gravity
        garr = (g[1] if g else const[(None, "gravity")])[:, 0].copy()
        # the chain's arrays depend on before and after alone (the joints are this model's)
        ba = stacked["before"].tobytes() + stacked["after"].tobytes()
        fixed = self._cache.get("numeric_chain")
        if fixed is None or fixed[0] != ba:
            fixed = (ba, _chain_arrays(links, stacked["before"], stacked["after"]))
            for a in fixed[1].values():            # shared by the copies: nobody writes them
                a.flags.writeable = False
            self._cache["numeric_chain"] = fixed
        m = Model.__new__(Model)
        set_ = object.__setattr__
        set_(m, "_frozen", False)
        set_(m, "_cache", {"free_symbols": frozenset()})
        for k, v in (("links", tuple(links)), ("gravity", gravity), ("name", self.name),
                     ("description", self.description), ("defaults", {})):
            set_(m, k, v)
        set_(m, "_frozen", True)
        m._cache["arrays"] = _arrays(m.links, stacked["before"], stacked["after"], stacked["H"],
                                     garr, fixed[1])
        return m

    def __repr__(self):
        kinds = "".join("R" if k == "revolute" else "P" for k in self.kinds)
        return f"Model({self.name!r}, n={self.n}, joints={kinds})"

    def __str__(self):
        """The model as a reader reads it, in the current language (:mod:`lelib.i18n`): its name,
        its joints in the paper's letters (R revolute, P prismatic) and its description."""
        kinds = "–".join("R" if k == "revolute" else "P" for k in self.kinds)
        text = ngettext("{name}: {n} joint, {kinds}", "{name}: {n} joints, {kinds}", self.n).format(
            name=self.name, n=self.n, kinds=kinds)
        return text + (" — " + _(self.description) if self.description else "")

    # -- numeric cache -----------------------------------------------------------------
    @property
    def arrays(self):
        """Float arrays for the numeric path (requires a numeric model)."""
        return self._cached("arrays", self._build_arrays)

    def _build_arrays(self):
        if not self.is_numeric:
            raise ValueError(f"model {self.name!r} has symbolic parameters "
                             f"{[s.name for s in self.parameters]}; use model.numeric(...) "
                             "for numeric evaluation or pass symbolic q")
        # float() of each (already numeric) entry: exact for Floats, ~15× faster than evalf
        f = lambda M: np.array(M.tolist(), dtype=float)
        return _arrays(self.links, np.stack([f(L.before) for L in self.links]),
                       np.stack([f(L.after) for L in self.links]),
                       np.stack([f(L.body.H) for L in self.links]),
                       np.array([float(x) for x in self.gravity]))


def _chain_arrays(links, before, after):
    """The arrays of :class:`_Arrays` that depend on the joints and the fixed parts alone
    (not on the bodies or gravity), from the links' float ``before``, ``after`` (n, 4, 4)."""
    axes = np.array([L.joint.axis for L in links], dtype=float)
    revolute = np.array([L.kind == "revolute" for L in links])
    # exp(D q) = T0 + sin q · Ts + (1 − cos q) · Tc + q · Tq (Rodrigues / translation),
    # folded with the fixed part before the motion: B·exp(D q) needs no matrix product
    n = len(links)
    K = np.zeros((n, 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = axes[:, 2], -axes[:, 1], axes[:, 0]
    r = revolute[:, None, None].astype(float)
    Ts, Tc, Tq = np.zeros((n, 4, 4)), np.zeros((n, 4, 4)), np.zeros((n, 4, 4))
    Ts[:, :3, :3] = r * K
    Tc[:, :3, :3] = r * (K @ K)
    Tq[:, :3, 3] = (1 - r[:, 0]) * axes
    # the generators D (lelib.transforms.generator) from the axes, without sympy
    D = np.zeros((n, 4, 4))
    D[:, :3, :3] = r * K
    D[:, :3, 3] = (1 - r[:, 0]) * axes
    motion = np.stack([before, before @ Ts, before @ Tc, before @ Tq], axis=1)
    # the link's twist in its own frame, F⁻¹ D F (F = the part after the motion; rigid)
    tw = inverse(after) @ D @ after
    lt = (motion @ after[:, None]).reshape(n, 4, 16)
    # T0 + s T1 + (1 − c) T2 + q T3 = (c, s, q, 1) · (−T2, T1, T3, T0 + T2)
    csq1 = np.empty((n, 4, 16))
    csq1[:, 0], csq1[:, 1], csq1[:, 2], csq1[:, 3] = -lt[:, 2], lt[:, 1], lt[:, 3], lt[:, 0] + lt[:, 2]
    wv = np.empty((n, 3, 2))
    wv[:, :, 0], wv[:, :, 1] = tw[:, [2, 0, 1], [1, 2, 0]], tw[:, :3, 3]
    one = None
    if n <= _numeric.ONE_DOT_MAX_N:
        # row (c, i) of (cos q, sin q, q, 1) meets link i's 16 entries only: every link of one
        # configuration from one product (its zeros add nothing; O(n²) — small chains only)
        one = np.zeros((4, n, n, 16))
        one[:, np.arange(n), np.arange(n)] = csq1.transpose(1, 0, 2)
        one = one.reshape(4 * n, 16 * n)
    return dict(axes=axes, revolute=revolute, D=D, motion=motion, link_terms=lt,
                link_terms_csq1=csq1, twist=np.ascontiguousarray(tw[:, :3, :]), twist_wv=wv,
                link_terms_one=one, _tw=tw)


def _arrays(links, before, after, H, gravity, fixed=None):
    """The numeric path's arrays from the links' float matrices (n, 4, 4) and gravity (3,);
    ``fixed``: their :func:`_chain_arrays`, when known."""
    fixed = dict(fixed if fixed is not None else _chain_arrays(links, before, after))
    tw = fixed.pop("_tw")
    return _Arrays(before=before, after=after, H=H, gravity=gravity,
                   # [H | twist; 0]: A_0,k H_k and the twist's R E rows from one product
                   H_twist=np.concatenate((H, tw), axis=2), **fixed)


@dataclass(frozen=True)
class _Arrays:
    before: np.ndarray
    after: np.ndarray
    H: np.ndarray
    axes: np.ndarray
    revolute: np.ndarray
    gravity: np.ndarray
    D: np.ndarray
    #: (n, 4, 4, 4): B, B·Ts, B·Tc, B·Tq with ``B exp(D q) = B + sin q B·Ts + (1−cos q) B·Tc + q B·Tq``
    motion: np.ndarray = None
    #: (n, 4, 16): the same times F — ``A_(i-1),i = T0 + sin q T1 + (1 − cos q) T2 + q T3``
    link_terms: np.ndarray = None
    #: (n, 4, 16): the same terms for ``(cos q, sin q, q, 1)``: one product per configuration
    link_terms_csq1: np.ndarray = None
    #: (n, 3, 4): joint i's twist in link i's frame, ``F⁻¹ D F`` (its last row is zero)
    twist: np.ndarray = None
    #: (n, 4, 8): ``[H_k | F⁻¹ D F]`` side by side (one product with A_0,k gives both)
    H_twist: np.ndarray = None
    #: (n, 3, 2): the same twist as the columns (ω', v'): ``F⁻¹ D F = [ω'× | v']``
    twist_wv: np.ndarray = None
    #: (4n, 16n): ``link_terms_csq1`` block-diagonal, rows ``(c, i)``: the links of one
    #: configuration as ``(cos q, sin q, q, 1) ·`` it (None for long chains)
    link_terms_one: np.ndarray = None
