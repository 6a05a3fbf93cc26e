"""The code writer: the paper's traces built shallow (every intermediate named), CSE'd by
sympy and printed as straight-line numpy code — one vector operation per common
subexpression, one kernel per requested group of outputs."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from .. import _symbolic
from ..bodies import Body
from ..model import Model
from ..notation import pairs

__all__ = ["CODEGEN_VERSION", "TOTALS", "LINKS", "OUTPUTS", "KERNELS", "layouts", "shapes",
           "kernels_for", "symbolized", "generate", "load_source"]

#: bump when the generated code or its row layout changes (part of the cache key)
CODEGEN_VERSION = 3

TOTALS = ("M", "S", "K", "QG")
LINKS = ("M_links", "S_links", "K_links", "QG_links")
OUTPUTS = TOTALS + ("QD",) + LINKS


# =======================================================================================
# row layouts: which coefficient each generated output row holds
# =======================================================================================
def layouts(n):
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


def shapes(n):
    npf, nk = n * (n + 1) // 2, n * (n - 1) // 2
    return {"M": (n, n), "S": (n, n), "K": (n, nk), "QG": (n,), "h": (n, npf),
            "M_links": (n, n, n), "S_links": (n, n, n), "K_links": (n, n, nk),
            "QG_links": (n, n), "h_links": (n, n, npf)}


#: kernels generated for each output; "terms"/"links" evaluate several outputs at once
KERNELS = {"M": ("M",), "S": ("S",), "K": ("K",), "QG": ("QG",),
            "terms": ("M", "S", "K", "QG"), "dynamics": ("M", "h", "QG"),
            "M_links": ("M_links",), "S_links": ("S_links",), "K_links": ("K_links",),
            "QG_links": ("QG_links",), "links": ("M_links", "h_links", "QG_links")}


def kernels_for(outputs):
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
def symbolized(model):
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


class Recorder:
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


def symbolic_rows(model, kernels, rec):
    """Expressions of every row of the requested kernels (shallow, in ``rec``'s names)."""
    n = model.n
    qs = tuple(model.q)
    lay = layouts(n)
    need_tot = any(k in ("M", "S", "K", "QG", "h") for ks in kernels for k in KERNELS[ks])
    need_links = any(k.endswith("_links") for ks in kernels for k in KERNELS[ks])
    src = {}
    if need_tot:
        tot = _symbolic.composite_totals(model, qs, atom=rec)
        Mt, h, G = tot.M, tot.h, tot.QG
        for i in range(n):
            src[("QG", i)] = G[i]
            for j in range(n):
                src[("M", i, j)] = Mt[i, j]
        for key, e in h.items():
            src[("h",) + key] = e
    if need_links:
        lt = _symbolic.link_terms(model, qs, False, atom=rec)
        ml, hl, gl = lt.m, lt.h, lt.QG
        for k in range(n):
            for (i, j), e in ml[k].items():
                src[("Ml", k, i, j)] = e
            for key, e in hl[k].items():
                src[("hl", k) + key] = e
            for i, e in gl[k].items():
                src[("QGl", k, i)] = e
    rows = {}
    for kern in kernels:
        for part in KERNELS[kern]:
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


def generate(model, kernels, params, consts, key):
    """Source of the module: constants, one function per kernel, CSE'd."""
    n = model.n
    qs = tuple(model.q)
    cs = [sp.Dummy(f"c{i}") for i in range(n)]
    ss = [sp.Dummy(f"s{i}") for i in range(n)]
    trig = {sp.cos(q): c for q, c in zip(qs, cs)}
    trig.update({sp.sin(q): s for q, s in zip(qs, ss)})
    rec = Recorder(trig)
    rows = symbolic_rows(model, kernels, rec)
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
    lay, shp = layouts(n), shapes(n)
    out = [f'"""Generated by lelib.compiled (codegen {CODEGEN_VERSION}) for model {model.name!r}.',
           f"Key {key}.  Do not edit: regenerated when the model changes.", '"""',
           "import numpy", "",
           f"N_JOINTS = {n}",
           "CONSTANTS = (" + "".join(f"{float(v)!r}, " for v in consts.values()) + ")",
           "PARAMETERS = (" + "".join(f"{s.name!r}, " for s in params) + ")",
           "KERNELS = " + repr({k: list(KERNELS[k]) for k in kernels}), ""]
    for kern in kernels:
        dest = []                                    # (output lhs, expression)
        for p in KERNELS[kern]:
            shape = shp[p]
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
        args = ", ".join(KERNELS[kern])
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


def load_source(source, path):
    """The module twice: vectorised (numpy's sin/cos over chunks of configurations) and
    scalar (math's, on Python floats: one configuration without numpy's per-call cost)."""
    code = compile(source, str(path), "exec")
    vec, sca = {"cos": np.cos, "sin": np.sin}, {"cos": math.cos, "sin": math.sin}
    exec(code, vec)
    exec(code, sca)
    return vec, sca
