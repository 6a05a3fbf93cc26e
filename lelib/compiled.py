"""Compiled evaluation: a model turned into generated numpy code, cached on disk.

:func:`compile_model` builds the paper's traces symbolically — the per-link traces of
eqs. (2)–(4) from the body twists and the composite (W̄) totals, both from
:mod:`lelib.dynamics`' unexpanded symbolic path, so there is one formula and no second
implementation — runs :func:`sympy.cse` on them and prints straight-line numpy code: one
vector operation per common subexpression, evaluated for a whole chunk of configurations
at once.  The generated module is stored in a cache directory (``$LELIB_CACHE_DIR``,
default ``~/.cache/lelib``) under a hash of the model (links, bodies, gravity), the lelib
version and the requested outputs; a second compilation of the same model loads it.

Parameters can be substituted (``params='substitute'``: the model's numeric values are
constants of the code) or kept as arguments (``params='arguments'``: every free symbol
of the model is an argument, defaulting to ``model.defaults``, scalar or one value per
configuration).

Examples
--------
>>> import numpy as np, lelib
>>> arm = lelib.load_model('paper-3dof')
>>> cm = compile_model(arm, params='arguments', cache=False)
>>> q = np.array([0.1, 0.2, 0.3])
>>> bool(np.allclose(cm.M(q, m3=3.0), lelib.M(arm.numeric(m3=3.0), q)))
True
"""
from __future__ import annotations

import hashlib
import math
import os
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from . import dynamics as _dyn
from .bodies import Body
from .kinematics import as_q
from .model import Model
from .notation import pairs

__all__ = ["compile_model", "CompiledModel", "cache_directory", "model_key", "TOTALS", "LINKS",
           "OUTPUTS"]

#: bump when the generated code or its row layout changes (part of the cache key)
CODEGEN_VERSION = 2

TOTALS = ("M", "S", "K", "QG")
LINKS = ("M_links", "S_links", "K_links", "QG_links")
OUTPUTS = TOTALS + ("QD",) + LINKS
_DEFAULT_CHUNK = 1024        # configurations per vector pass: temporaries stay in cache


# =======================================================================================
# cache
# =======================================================================================
def cache_directory(path=None) -> Path:
    """Where generated code is kept: ``path``, else ``$LELIB_CACHE_DIR``, else
    ``~/.cache/lelib``."""
    p = path or os.environ.get("LELIB_CACHE_DIR") or os.path.join(os.path.expanduser("~"),
                                                                    ".cache", "lelib")
    return Path(p)


def _lelib_version():
    from . import __version__
    return __version__


def model_key(model, outputs=TOTALS, params="substitute") -> str:
    """Hash of everything the generated code depends on: links (joint kind and axis, the
    fixed transforms, the pseudo-inertia), gravity, lelib's version, the code generator's
    version, the outputs and how parameters are treated."""
    parts = [f"codegen={CODEGEN_VERSION}", f"lelib={_lelib_version()}", f"params={params}",
             "outputs=" + ",".join(sorted(outputs)), f"gravity={sp.srepr(model.gravity)}"]
    for L in model.links:
        parts.append("|".join([L.joint.kind, repr(tuple(L.joint.axis)), sp.srepr(L.before),
                               sp.srepr(L.after), sp.srepr(L.body.H)]))
    if params == "arguments":
        parts.append("args=" + ",".join(s.name for s in model.parameters))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


# =======================================================================================
# row layouts: which coefficient each generated output row holds
# =======================================================================================
def _layouts(n):
    """Per kernel, the list of (destination index tuple, source key) rows (0-based)."""
    pf = [(j, l) for j in range(n) for l in range(j, n)]
    lay = {
        "M": [((i, j), ("M", i, j)) for i in range(n) for j in range(i, n)],
        "S": [((i, j), ("h", i, j, j)) for i in range(n) for j in range(n)],
        "K": [((i, c), ("h", i, l - 1, t - 1)) for i in range(n)
              for c, (l, t) in enumerate(pairs(n))],
        "QG": [((i,), ("QG", i)) for i in range(n)],
        "h": [((i, p), ("h", i, j, l)) for i in range(n) for p, (j, l) in enumerate(pf)],
        "M_links": [((k, i, j), ("Ml", k, i, j)) for k in range(n) for i in range(k + 1)
                    for j in range(i, k + 1)],
        "S_links": [((k, i, j), ("hl", k, i, j, j)) for k in range(n) for i in range(k + 1)
                    for j in range(k + 1)],
        "K_links": [((k, i, c), ("hl", k, i, l - 1, t - 1)) for k in range(n)
                    for i in range(k + 1) for c, (l, t) in enumerate(pairs(n)) if t - 1 <= k],
        "QG_links": [((k, i), ("QGl", k, i)) for k in range(n) for i in range(k + 1)],
        "h_links": [((k, i, p), ("hl", k, i, j, l)) for k in range(n) for i in range(k + 1)
                    for p, (j, l) in enumerate(pf) if l <= k],
    }
    return lay


def _shapes(n):
    npf, nk = n * (n + 1) // 2, n * (n - 1) // 2
    return {"M": (n, n), "S": (n, n), "K": (n, nk), "QG": (n,), "h": (n, npf),
            "M_links": (n, n, n), "S_links": (n, n, n), "K_links": (n, n, nk),
            "QG_links": (n, n), "h_links": (n, n, npf)}


#: kernels generated for each output; "terms"/"links" evaluate several outputs at once
_KERNELS = {"M": ("M",), "S": ("S",), "K": ("K",), "QG": ("QG",),
            "terms": ("M", "S", "K", "QG"), "dynamics": ("M", "h", "QG"),
            "M_links": ("M_links",), "S_links": ("S_links",), "K_links": ("K_links",),
            "QG_links": ("QG_links",), "links": ("M_links", "h_links", "QG_links")}


def _kernels_for(outputs):
    want = set(outputs)
    if "QD" in want:
        want |= set(TOTALS)
    ks = [k for k in ("M", "S", "K", "QG") if k in want]
    if set(TOTALS) <= want:
        ks.append("terms")
    if "QD" in want:
        ks.append("dynamics")
    ks += [k for k in LINKS if k in want]
    if set(LINKS) <= want:
        ks.append("links")
    return ks


# =======================================================================================
# symbolic model with its numbers as symbols
# =======================================================================================
def _symbolized(model):
    """A copy of ``model`` whose non-zero floats are symbols (constants of the code).

    Numbers kept as symbols stop sympy from distributing them over sums
    (``0.43 (a − b)`` would become ``0.43 a − 0.43 b``), so the CSE sees the structure.
    Returns the model and ``{symbol: float}``.
    """
    consts = {}

    def sym(x):
        v = float(x)
        if v == 0.0:
            return sp.Integer(0)
        if v not in consts:
            consts[v] = sp.Dummy(f"k{len(consts)}")
        return consts[v]

    def conv(M):
        # sorted: the constants' numbering (and so the generated code) is deterministic
        return M.applyfunc(lambda e: e.xreplace({f: sym(f) for f in sorted(e.atoms(sp.Float))}))

    links = [replace(L, body=Body(conv(L.body.H), L.body.label, False), before=conv(L.before),
                     after=conv(L.after)) for L in model.links]
    g = conv(model.gravity)
    sm = Model(links, tuple(g), model.name)
    return sm, {s: v for v, s in consts.items()}


class _Recorder:
    """Names every entry of an intermediate matrix: ``w_k = <entry>``.

    Passed as ``atom`` to lelib's symbolic machinery, it keeps every expression shallow
    (the trees of nested unexpanded products otherwise grow exponentially), so building
    and CSE stay linear in the number of operations.  Identical entries share a name;
    ``sin q_i``, ``cos q_i`` become plain symbols (computed once per chunk).
    """

    def __init__(self, trig):
        self.trig = trig
        self.defs = []                               # [(symbol, expression)], in order
        self.memo = {}

    def expr(self, e):
        return sp.sympify(e).xreplace(self.trig)

    def entry(self, e):
        e = self.expr(e)
        if e.is_Atom or (e.is_Mul and len(e.args) == 2 and e.args[0] == -1 and e.args[1].is_Atom):
            return e
        s = self.memo.get(e)
        if s is None:
            s = sp.Dummy(f"w{len(self.defs)}")
            self.defs.append((s, e))
            self.memo[e] = s
        return s

    def __call__(self, M):
        return M.applyfunc(self.entry)


def _symbolic_rows(model, kernels, rec):
    """Expressions of every row of the requested kernels (shallow, in ``rec``'s names)."""
    n = model.n
    qs = tuple(model.q)
    lay = _layouts(n)
    need_tot = any(k in ("M", "S", "K", "QG", "h") for ks in kernels for k in _KERNELS[ks])
    need_links = any(k.endswith("_links") for ks in kernels for k in _KERNELS[ks])
    src = {}
    if need_tot:
        Mt, h, G = _dyn._sym_composite(model, qs, atom=rec)
        for i in range(n):
            src[("QG", i)] = G[i]
            for j in range(n):
                src[("M", i, j)] = Mt[i, j]
        for key, e in h.items():
            src[("h",) + key] = e
    if need_links:
        ml, hl, gl = _dyn._sym_links(model, qs, False, atom=rec)
        for k in range(n):
            for (i, j), e in ml[k].items():
                src[("Ml", k, i, j)] = e
            for key, e in hl[k].items():
                src[("hl", k) + key] = e
            for i, e in gl[k].items():
                src[("QGl", k, i)] = e
    rows = {}
    for kern in kernels:
        for part in _KERNELS[kern]:
            if part not in rows:
                rows[part] = [rec.expr(src.get(s, 0)) for _, s in lay[part]]
    return rows


# =======================================================================================
# code generation
# =======================================================================================
class _Printer(NumPyPrinter):
    """numpy printer with our names for symbols and exact (repr) floats."""

    def __init__(self, names):
        super().__init__({"fully_qualified_modules": True, "allow_unknown_functions": False})
        self._names = names

    def _print_Symbol(self, expr):
        return self._names[expr]

    _print_Dummy = _print_Symbol

    def _print_Float(self, expr):
        return repr(float(expr))


def _generate(model, kernels, params, consts, key):
    """Source of the module: constants, one function per kernel, CSE'd."""
    n = model.n
    qs = tuple(model.q)
    cs = [sp.Dummy(f"c{i}") for i in range(n)]
    ss = [sp.Dummy(f"s{i}") for i in range(n)]
    trig = {sp.cos(q): c for q, c in zip(qs, cs)}
    trig.update({sp.sin(q): s for q, s in zip(qs, ss)})
    rec = _Recorder(trig)
    rows = _symbolic_rows(model, kernels, rec)
    parts = list(rows)
    flat = [e for p in parts for e in rows[p]]
    nd = len(rec.defs)
    repl, reduced = sp.cse([e for _, e in rec.defs] + flat,
                           symbols=sp.numbered_symbols("t", cls=sp.Dummy),
                           optimizations=None)
    # every intermediate: CSE temporaries and the recorder's names, with their definitions
    defs = dict(repl)
    defs.update({w: reduced[j] for j, (w, _) in enumerate(rec.defs)})
    outputs = reduced[nd:]
    names = {}
    for i, q in enumerate(qs):
        names[q], names[cs[i]], names[ss[i]] = f"q{i}", f"c{i}", f"s{i}"
    for j, s in enumerate(consts):
        names[s] = f"k{j}"
    for j, s in enumerate(params):
        names[s] = f"p{j}"
    rank = {}
    for j, s in enumerate(defs):
        names[s] = f"x{j}"
        rank[s] = j
    pr = _Printer(names)
    offsets, o = {}, 0
    for p in parts:
        offsets[p] = (o, o + len(rows[p]))
        o += len(rows[p])
    head = {}
    for i, q in enumerate(qs):
        head[q] = f"q{i} = qT[{i}]"
        head[cs[i]] = f"c{i} = cos(qT[{i}])"
        head[ss[i]] = f"s{i} = sin(qT[{i}])"
    lay, shapes = _layouts(n), _shapes(n)
    out = [f'"""Generated by lelib.compiled (codegen {CODEGEN_VERSION}) for model {model.name!r}.',
           f"Key {key}.  Do not edit: regenerated when the model changes.", '"""',
           "import numpy", "",
           f"N_JOINTS = {n}",
           "CONSTANTS = (" + "".join(f"{float(v)!r}, " for v in consts.values()) + ")",
           "PARAMETERS = (" + "".join(f"{s.name!r}, " for s in params) + ")",
           "KERNELS = " + repr({k: list(_KERNELS[k]) for k in kernels}), ""]
    for kern in kernels:
        dest = []                                    # (output lhs, expression)
        for p in _KERNELS[kern]:
            shape = shapes[p]
            for (d, _), r in zip(lay[p], range(*offsets[p])):
                e = outputs[r]
                if e == 0:
                    continue                         # the result starts as zeros
                lhs = f"{p}[{int(np.ravel_multi_index(d, shape))}]"
                if p in ("M", "M_links") and d[-1] != d[-2]:   # symmetric: mirror
                    lhs += f" = {p}[{int(np.ravel_multi_index(d[:-2] + (d[-1], d[-2]), shape))}]"
                dest.append((lhs, e))
        body = _toposort([e for _, e in dest], defs, rank)
        used = set()
        for _, e in body + dest:
            used |= e.free_symbols
        args = ", ".join(_KERNELS[kern])
        lines = [f"def kernel_{kern}(qT, P, {args}):",
                 f'    """Write {args} (flat entries × configurations) for qT (n, N)."""']
        if any(s in used for s in consts):
            lines.append(f"    ({', '.join(names[s] for s in consts)},) = CONSTANTS")
        if params:
            lines.append(f"    ({', '.join(names[s] for s in params)},) = P")
        for s, line in head.items():
            if s in used:
                lines.append("    " + line)
        # free each temporary after its last use: bounded working set, cache-resident
        stmts = [(names[s], e) for s, e in body] + dest
        last = {}
        for t, (_, e) in enumerate(stmts):
            for s in e.free_symbols:
                if s not in consts and s not in params:
                    last[names[s]] = t
        frees = {}
        for nm, t in last.items():
            frees.setdefault(t, []).append(nm)
        for t, (lhs, e) in enumerate(stmts):
            lines.append(f"    {lhs} = {pr.doprint(e)}")
            if t in frees:
                lines.append(f"    del {', '.join(sorted(frees[t]))}")
        lines.append("")
        out += lines + [""]
    return "\n".join(out)


def _toposort(exprs, defs, rank):
    """The definitions ``exprs`` need, each after the ones it uses: [(symbol, expression)].

    Symbols are visited in ``rank`` order, so the same model gives the same code.
    """
    done, order = set(), []

    def deps(e):
        return sorted((s for s in e.free_symbols if s in defs and s not in done),
                      key=rank.get, reverse=True)

    for e0 in exprs:
        stack = [(s, False) for s in deps(e0)]
        while stack:
            s, expanded = stack.pop()
            if s in done:
                continue
            if expanded:
                done.add(s)
                order.append((s, defs[s]))
                continue
            stack.append((s, True))
            stack.extend((d, False) for d in deps(defs[s]))
    return order


def _load(source, path):
    """The module twice: vectorised (numpy's sin/cos over chunks of configurations) and
    scalar (math's, on Python floats: one configuration without numpy's per-call cost)."""
    code = compile(source, str(path), "exec")
    vec, sca = {"cos": np.cos, "sin": np.sin}, {"cos": math.cos, "sin": math.sin}
    exec(code, vec)
    exec(code, sca)
    return vec, sca


# =======================================================================================
# public
# =======================================================================================
def compile_model(model, outputs=TOTALS, *, params="substitute", values=None, cache=True,
                  cache_dir=None, chunk=None):
    """Generate (or load from the cache) numpy code for ``outputs`` of ``model``.

    Parameters
    ----------
    model : Model (numeric, or symbolic with defaults / ``values``)
    outputs : names from ``OUTPUTS`` — ``'M', 'S', 'K', 'QG', 'QD', 'M_links', 'S_links',
        'K_links', 'QG_links'``, or ``'all'``.  ``'QD'`` implies M, S, K and QG.
    params : ``'substitute'`` — the model's parameters become numbers (``model.numeric(values)``);
        ``'arguments'`` — they stay arguments of every method (defaults ``model.defaults``
        updated by ``values``).
    cache : read and write the on-disk cache (:func:`cache_directory`).
    cache_dir : override the cache directory.
    chunk : configurations per vector pass (bounded memory for any N; default 1024).
    """
    if params not in ("substitute", "arguments"):
        raise ValueError(f"params: expected 'substitute' or 'arguments', got {params!r}")
    if not isinstance(model, Model):
        raise TypeError(f"model: expected a lelib Model, got {type(model).__name__}")
    if isinstance(outputs, str):
        outputs = OUTPUTS if outputs == "all" else (outputs,)
    outputs = tuple(dict.fromkeys(outputs))
    bad = [o for o in outputs if o not in OUTPUTS]
    if bad or not outputs:
        raise ValueError(f"outputs: unknown {bad}; choose from {list(OUTPUTS)} or 'all'")
    if chunk is not None and (not isinstance(chunk, (int, np.integer)) or chunk < 1):
        raise ValueError(f"chunk: expected a positive integer, got {chunk!r}")
    defaults = {}
    if params == "substitute":
        target = model.numeric(values)
    else:
        target = model
        defaults = {s.name: v for s, v in model.defaults.items()}
        for k, v in (values or {}).items():
            name = k.name if isinstance(k, sp.Symbol) else str(k)
            defaults[name] = v
    key = model_key(target, outputs, params)
    kernels = _kernels_for(outputs)
    path = cache_directory(cache_dir) / f"{_safe(target.name)}-{key[:20]}.py"
    t0 = time.perf_counter()
    source, from_cache = None, False
    if cache and path.exists():
        source = path.read_text()
        from_cache = f"Key {key}." in source
    if not from_cache:
        smodel, consts = _symbolized(target)
        # parameters keep their names and order (sorted by name)
        plist = ([s for s in smodel.parameters if s not in consts] if params == "arguments"
                 else [])
        leftover = [s for s in smodel.free_symbols if s not in consts and s not in set(plist)]
        if leftover:  # pragma: no cover - guarded by model.numeric above
            raise ValueError(f"model {model.name!r}: unexpected symbols {leftover}")
        source = _generate(smodel, kernels, plist, consts, key)
        if cache:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_suffix(f".{os.getpid()}.tmp")   # atomic: readers never see half
                tmp.write_text(source)
                os.replace(tmp, path)
            except OSError as e:
                warnings.warn(f"lelib.compiled: cannot write the cache file {path} ({e}); "
                              "set LELIB_CACHE_DIR to a writable directory", stacklevel=2)
    ns = _load(source, path)
    return CompiledModel(target, outputs, params, defaults, ns, source,
                         path if cache else None, key, from_cache,
                         time.perf_counter() - t0, chunk or _DEFAULT_CHUNK)


def _safe(name):
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in str(name)) or "model"


class CompiledModel:
    """Generated code for one model: the same quantities, shapes and names as the direct
    path (``lelib.M``, ``lelib.S`` …), batched over a leading axis of configurations.

    Attributes: ``model``, ``n``, ``outputs``, ``params`` ('substitute' or 'arguments'),
    ``parameters`` (argument names), ``source`` (the generated module), ``path`` (its
    cache file), ``key``, ``from_cache``, ``seconds`` (compile or load time).
    """

    def __init__(self, model, outputs, params, defaults, ns, source, path, key, from_cache,
                 seconds, chunk):
        self.model = model
        self.n = model.n
        self.outputs = outputs
        self.params = params
        self.parameters = tuple(ns[0]["PARAMETERS"])
        self.defaults = defaults
        self.source = source
        self.path = path
        self.key = key
        self.from_cache = from_cache
        self.seconds = seconds
        self.chunk = int(chunk)
        vec, sca = ns
        self._kernels = {k: vec[f"kernel_{k}"] for k in vec["KERNELS"]}
        self._scalar = {k: sca[f"kernel_{k}"] for k in sca["KERNELS"]}
        self._shapes = _shapes(self.n)

    def __repr__(self):
        return (f"CompiledModel({self.model.name!r}, n={self.n}, outputs={list(self.outputs)}, "
                f"params={self.params!r})")

    # -- evaluation ---------------------------------------------------------------------
    def _values(self, N, values):
        if not self.parameters:
            if values:
                raise ValueError(f"values: model {self.model.name!r} was compiled with its "
                                 f"parameters substituted; got {sorted(values)} (compile with "
                                 "params='arguments' to vary them)")
            return ()
        vals = dict(self.defaults)
        for k, v in values.items():
            if k not in self.parameters:
                raise ValueError(f"values: {k!r} is not a parameter of model {self.model.name!r}; "
                                 f"its parameters are {list(self.parameters)}")
            vals[k] = v
        missing = [p for p in self.parameters if p not in vals]
        if missing:
            raise ValueError(f"values: no value for {missing}; pass them, e.g. "
                             f"{missing[0]}=1.0")
        out = []
        for p in self.parameters:
            try:
                a = np.asarray(vals[p], dtype=float)
            except (TypeError, ValueError):
                raise TypeError(f"{p}: expected a number or an array of N = {N} numbers, "
                                f"got {type(vals[p]).__name__}") from None
            if a.ndim == 0:
                a = float(a)
                if not np.isfinite(a):
                    raise ValueError(f"{p}: must be finite, got {a}")
            elif a.shape != (N,):
                raise ValueError(f"{p}: expected a number or shape ({N},) (one per configuration), "
                                 f"got shape {a.shape}")
            elif not np.all(np.isfinite(a)):
                raise ValueError(f"{p}: values must be finite")
            out.append(a)
        return tuple(out)

    def _check(self, kern):
        if kern not in self._kernels:
            need = [o for o in OUTPUTS if kern == o or (kern == "terms" and o in TOTALS)
                    or (kern == "dynamics" and o == "QD") or (kern == "links" and o in LINKS)]
            raise ValueError(f"outputs: {need or kern} not compiled for this model; use "
                             f"compile_model(model, outputs={tuple(self.outputs) + tuple(need)!r})")

    def _run(self, kern, q, values):
        self._check(kern)
        qa, one = as_q(self.model, q)
        res = self._eval(kern, qa, self._values(qa.shape[0], values))
        return {p: v[0] for p, v in res.items()} if one else res

    def _eval(self, kern, qa, P):
        """Run kernel ``kern`` on validated configurations qa (N, n) and parameters P."""
        N = qa.shape[0]
        parts = _KERNELS[kern]
        if N == 1:
            # one configuration: the scalar kernel on Python floats into Python lists
            outs = [[0.0] * int(np.prod(self._shapes[p])) for p in parts]
            self._scalar[kern](qa[0].tolist(), tuple(float(np.reshape(x, -1)[0]) for x in P),
                               *outs)
            return {p: np.array(o).reshape((1,) + self._shapes[p]) for p, o in zip(parts, outs)}
        res = {p: np.empty((N,) + self._shapes[p]) for p in parts}
        if N == 0:
            return res
        flat = [res[p].reshape(N, -1) for p in parts]
        ch = max(1, min(N, self.chunk))
        # the kernel writes each entry as a contiguous row (entries × configurations);
        # entries it never writes are structural zeros and stay zero from chunk to chunk
        bufs = [np.zeros((x.shape[1], ch)) for x in flat]
        f = self._kernels[kern]
        for a in range(0, N, ch):
            b = min(N, a + ch)
            qT = np.ascontiguousarray(qa[a:b].T)
            Pc = tuple(x[a:b] if isinstance(x, np.ndarray) else x for x in P)
            views = [B[:, :b - a] for B in bufs]
            f(qT, Pc, *views)
            for x, B in zip(flat, views):
                x[a:b] = B.T
        return res

    def M(self, q, **values):
        """Inertia matrix M, eq. (2): (n, n) or (N, n, n)."""
        return self._run("M", q, values)["M"]

    def S(self, q, **values):
        """Centrifugal matrix S, eq. (3): (n, n) or (N, n, n)."""
        return self._run("S", q, values)["S"]

    def K(self, q, **values):
        """Coriolis matrix K, eq. (4): (n, C(n,2)) or (N, n, C(n,2)); columns ``pairs(n)``."""
        return self._run("K", q, values)["K"]

    def Q_G(self, q, **values):
        """Generalized gravity forces Q_G: (n,) or (N, n)."""
        return self._run("QG", q, values)["QG"]

    def terms(self, q, *, per_link=False, **values):
        """M, S, K and QG at once (the keys of :func:`lelib.dynamics.dynamics_terms`
        without ``h``); ``per_link`` adds M_links, S_links, K_links, QG_links, h_links."""
        out = self._run("terms", q, values)
        if per_link:
            lk = self._run("links", q, values)
            hl = lk["h_links"]
            _, _, s_cols, k_cols, _ = _dyn._index(self.n)
            out.update(M_links=lk["M_links"], S_links=hl[..., s_cols], K_links=hl[..., k_cols],
                       QG_links=lk["QG_links"], h_links=hl)
        return out

    def Q_D(self, q, qd, qdd, loads=None, **values):
        """Drive forces ``Q_D = M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G − Q_F``, eqs. (1), (6)."""
        self._check("dynamics")
        qa, one = as_q(self.model, q)
        qda = _dyn._as_rate(self.model, qd, qa, "qd")
        qdda = _dyn._as_rate(self.model, qdd, qa, "qdd")
        N = qa.shape[0]
        P = self._values(N, values)
        out = np.empty((N, self.n))
        # chunk by chunk: M, h, Q_G are never held for all N at once
        for a in range(0, max(N, 1), self.chunk):
            rows = slice(a, min(N, a + self.chunk))
            Pc = tuple(x[rows] if isinstance(x, np.ndarray) else x for x in P)
            r = self._eval("dynamics", qa[rows], Pc)
            out[rows] = _dyn._drive_forces(self.model, r["M"], r["h"], r["QG"], qda[rows],
                                           qdda[rows])
        if loads:
            # external loads by the direct path (scalar parameter values only)
            nm = self.model if not self.parameters else self.model.numeric({**self.defaults,
                                                                            **values})
            out = out - _dyn.Q_F(nm, qa, loads)
        return out[0] if one else out

    def M_links(self, q, **values):
        """Per-link parts [m_kij] of eq. (2): (…, n_links, n, n)."""
        return self._run("M_links", q, values)["M_links"]

    def S_links(self, q, **values):
        """Per-link parts [s_kij] of eq. (3): (…, n_links, n, n)."""
        return self._run("S_links", q, values)["S_links"]

    def K_links(self, q, **values):
        """Per-link parts [k_kih] of eq. (4): (…, n_links, n, C(n,2))."""
        return self._run("K_links", q, values)["K_links"]

    def Q_G_links(self, q, **values):
        """Gravity forces of each link separately: (…, n_links, n)."""
        return self._run("QG_links", q, values)["QG_links"]
