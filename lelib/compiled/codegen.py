"""The code writer: the paper's traces built shallow (every intermediate named), CSE'd by
sympy and printed as straight-line code — one program, two printers:

* numpy (:func:`python_source`): one vector operation per common subexpression over a chunk
  of configurations, with a scalar twin (``math`` on floats) for one configuration;
* C (:func:`c_source`): the same statements in a loop over configurations, built into a
  shared library by :mod:`lelib.compiled.native` when a C compiler is available.

One kernel per requested group of outputs; ``QD`` (inverse dynamics) and ``mb`` (M and the
velocity-and-gravity bias, for forward dynamics) take the joint rates as inputs too.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter

from .. import _symbolic
from ..bodies import Body
from ..model import Model
from ..notation import pairs

__all__ = ["CODEGEN_VERSION", "TOTALS", "LINKS", "OUTPUTS", "KERNELS", "RATES", "layouts",
           "shapes", "kernels_for", "native_kernels", "provider", "symbolized", "Program", "program", "python_source",
           "c_source", "load_source"]

#: bump when the generated code or its row layout changes (part of the cache key)
CODEGEN_VERSION = 4

TOTALS = ("M", "S", "K", "QG")
LINKS = ("M_links", "S_links", "K_links", "QG_links")
#: ``QD`` — inverse dynamics; ``FD`` — forward dynamics (M and the bias, solved for q̈)
OUTPUTS = TOTALS + ("QD", "FD") + LINKS


# =======================================================================================
# row layouts: which coefficient each generated output row holds
# =======================================================================================
def layouts(n):
    """Per output part, the list of (destination index tuple, source key) rows (0-based)."""
    pf = [(j, l) for j in range(n) for l in range(j, n)]
    lay = {
        "M": [((i, j), ("M", i, j)) for i in range(n) for j in range(i, n)],
        "S": [((i, j), ("h", i, j, j)) for i in range(n) for j in range(n)],
        "K": [((i, c), ("h", i, l - 1, t - 1)) for i in range(n)
              for c, (l, t) in enumerate(pairs(n))],
        "QG": [((i,), ("QG", i)) for i in range(n)],
        "QD": [((i,), ("QD", i)) for i in range(n)],
        "bias": [((i,), ("bias", i)) for i in range(n)],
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
    return {"M": (n, n), "S": (n, n), "K": (n, nk), "QG": (n,), "QD": (n,), "bias": (n,),
            "M_links": (n, n, n), "S_links": (n, n, n), "K_links": (n, n, nk),
            "QG_links": (n, n), "h_links": (n, n, npf)}


#: kernels and the output parts each one writes; "terms"/"links" evaluate several at once
KERNELS = {"M": ("M",), "S": ("S",), "K": ("K",), "QG": ("QG",),
           "terms": ("M", "S", "K", "QG"), "QD": ("QD",), "mb": ("M", "bias"),
           "M_links": ("M_links",), "S_links": ("S_links",), "K_links": ("K_links",),
           "QG_links": ("QG_links",), "links": ("M_links", "h_links", "QG_links")}

#: the joint-rate inputs of a kernel beyond q: q̇ ("qd") and q̈ ("qdd")
RATES = {"QD": ("qd", "qdd"), "mb": ("qd",)}


def native_kernels(kernels):
    """The kernels the C library holds: a kernel whose parts another one computes at once
    is served by that one (C evaluates the whole set in less time than numpy one part, and
    the library builds in a fraction of the time)."""
    out = []
    for k in kernels:
        if k in ("M", "S", "K") and "terms" in kernels:
            continue
        if k in LINKS and "links" in kernels:
            continue
        out.append(k)
    return out


def provider(kern, kernels):
    """The kernel of ``kernels`` that computes ``kern``'s parts (itself when present)."""
    if kern in kernels:
        return kern
    if kern in ("M", "S", "K") and "terms" in kernels:
        return "terms"
    if kern in LINKS and "links" in kernels:
        return "links"
    raise KeyError(kern)


def kernels_for(outputs):
    want = set(outputs)
    ks = [k for k in ("M", "S", "K", "QG") if k in want]
    if set(TOTALS) <= want:
        ks.append("terms")
    if "QD" in want:
        ks.append("QD")
    if "FD" in want:
        ks.append("mb")
    ks += [k for k in LINKS if k in want]
    if set(LINKS) <= want:
        ks.append("links")
    return ks


# =======================================================================================
# symbolic model with its numbers as symbols
# =======================================================================================
def symbolized(model):
    """A copy of ``model`` whose non-zero floats and fractions are symbols (constants of the
    code).

    Numbers kept as symbols stop sympy from distributing them over sums
    (``0.43 (a − b)`` would become ``0.43 a − 0.43 b``), so the CSE sees the structure.
    Integers stay as they are.  Returns the model and
    ``{symbol: float}``.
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
        # sorted: the constants' numbering (and so the generated code) is deterministic;
        # exact decimals (rationals) too, else sympy would distribute them over sums
        def one(e):
            nums = sorted(a for a in e.atoms(sp.Float, sp.Rational) if not a.is_Integer)
            return e.xreplace({f: sym(f) for f in nums})
        return M.applyfunc(one)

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
    ``sin q_i``, ``cos q_i`` become plain symbols (computed once per configuration).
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


def symbolic_rows(model, kernels, rec, qd, qdd):
    """Expressions of every row of the requested kernels (shallow, in ``rec``'s names)."""
    n = model.n
    qs = tuple(model.q)
    lay = layouts(n)
    parts = {p for ks in kernels for p in KERNELS[ks]}
    need_tot = bool(parts & {"M", "S", "K", "QG"})
    src = {}
    if need_tot:
        # only what the kernels read: the forward dynamics' M needs no velocity products
        want = ({"M"} & parts) | ({"h"} if parts & {"S", "K"} else set()) | ({"QG"} & parts)
        tot = _symbolic.composite_totals(model, qs, atom=rec, parts=tuple(want))
        for i in range(n):
            if tot.QG is not None:
                src[("QG", i)] = tot.QG[i]
            if tot.M is not None:
                for j in range(n):
                    src[("M", i, j)] = tot.M[i, j]
        for key, e in (tot.h or {}).items():
            src[("h",) + key] = e
    if "QD" in parts:
        for i, e in enumerate(_symbolic.inverse_dynamics(model, qs, qd, qdd, atom=rec)):
            src[("QD", i)] = e
    if "bias" in parts:
        zero = [sp.Integer(0)] * n
        for i, e in enumerate(_symbolic.inverse_dynamics(model, qs, qd, zero, atom=rec)):
            src[("bias", i)] = e
    if any(p.endswith("_links") for p in parts):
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
# the program: statements shared by both printers
# =======================================================================================
@dataclass
class KernelCode:
    """One kernel: its output parts, rate inputs, statements ``[(symbol, expression)]`` in
    dependency order, and its stores ``[(part, flat index, mirrored flat index or None,
    expression)]`` (entries never stored are structural zeros)."""

    name: str
    parts: tuple
    rates: tuple
    body: list
    stores: list
    heads: list                     # the input symbols the kernel reads, in order


@dataclass
class Program:
    """Everything both printers need: joint count, names of every symbol in the code,
    the constants (``{symbol: float}``), the parameter symbols and the kernels."""

    n: int
    model_name: str
    names: dict
    inputs: dict                    # input symbol → (kind, i): 'q', 'c', 's', 'qd', 'qdd'
    consts: dict
    params: list
    kernels: dict = field(default_factory=dict)

    @property
    def operations(self):
        """Arithmetic operations per configuration of every kernel (a size measure)."""
        return {k: sum(sp.count_ops(e) for _, e in kc.body)
                + sum(sp.count_ops(x[3]) for x in kc.stores) for k, kc in self.kernels.items()}


def program(model, kernels, params, consts):
    """Build, CSE and order the statements of ``kernels`` for ``model`` (a symbolized model,
    :func:`symbolized`); ``params`` are the symbols kept as arguments."""
    n = model.n
    qs = tuple(model.q)
    cs = [sp.Dummy(f"c{i}") for i in range(n)]
    ss = [sp.Dummy(f"s{i}") for i in range(n)]
    qd = [sp.Dummy(f"v{i}") for i in range(n)]
    qdd = [sp.Dummy(f"a{i}") for i in range(n)]
    trig = {sp.cos(q): c for q, c in zip(qs, cs)}
    trig.update({sp.sin(q): s for q, s in zip(qs, ss)})
    rec = Recorder(trig)
    rows = symbolic_rows(model, kernels, rec, qd, qdd)
    parts = list(rows)
    flat = [e for p in parts for e in rows[p]]
    nd = len(rec.defs)
    repl, reduced = sp.cse([e for _, e in rec.defs] + flat,
                           symbols=sp.numbered_symbols("t", cls=sp.Dummy),
                           optimizations=None)
    # every intermediate: CSE temporaries and the recorder's names, with their definitions
    defs = dict(repl)
    defs.update({w: reduced[j] for j, (w, _) in enumerate(rec.defs)})
    defs, alias = _inline_copies(defs)
    outputs = [e.xreplace(alias) for e in reduced[nd:]]
    names, inputs = {}, {}
    for i in range(n):
        for kind, s in (("q", qs[i]), ("c", cs[i]), ("s", ss[i]), ("qd", qd[i]),
                        ("qdd", qdd[i])):
            names[s] = {"q": "q", "c": "c", "s": "s", "qd": "v", "qdd": "a"}[kind] + str(i)
            inputs[s] = (kind, i)
    for j, s in enumerate(consts):
        names[s] = f"k{j}"
    for j, s in enumerate(params):
        names[s] = f"p{j}"
    rank = {}
    for j, s in enumerate(defs):
        names[s] = f"x{j}"
        rank[s] = j
    prog = Program(n, model.name, names, inputs, dict(consts), list(params))
    offsets, o = {}, 0
    for p in parts:
        offsets[p] = (o, o + len(rows[p]))
        o += len(rows[p])
    lay, shp = layouts(n), shapes(n)
    for kern in kernels:
        stores = []
        for p in KERNELS[kern]:
            shape = shp[p]
            for (d, _), r in zip(lay[p], range(*offsets[p])):
                e = outputs[r]
                if e == 0:
                    continue                         # the result starts as zeros
                flat_i = int(np.ravel_multi_index(d, shape))
                mirror = None
                if p in ("M", "M_links") and d[-1] != d[-2]:   # symmetric: mirror
                    mirror = int(np.ravel_multi_index(d[:-2] + (d[-1], d[-2]), shape))
                stores.append((p, flat_i, mirror, e))
        body = _toposort([x[3] for x in stores], defs, rank)
        used = set()
        for _, e in body:
            used |= e.free_symbols
        for x in stores:
            used |= x[3].free_symbols
        heads = [s for s in inputs if s in used]
        prog.kernels[kern] = KernelCode(kern, KERNELS[kern], RATES.get(kern, ()), body, stores,
                                        heads)
    return prog


def _inline_copies(defs):
    """Drop definitions that only rename another symbol or a number (``x = y``): returns
    the remaining definitions and the renaming to apply to the outputs."""
    alias = {s: e for s, e in defs.items() if e.is_Atom}

    def res(x):
        while x in alias:
            x = alias[x]
        return x

    sub = {s: res(s) for s in alias}
    if not sub:
        return defs, sub
    return {s: e.xreplace(sub) for s, e in defs.items() if s not in alias}, sub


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


# =======================================================================================
# the numpy printer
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


_PY_HEAD = {"q": "q{i} = qT[{i}]", "c": "c{i} = cos(qT[{i}])", "s": "s{i} = sin(qT[{i}])",
            "qd": "v{i} = vT[{i}]", "qdd": "a{i} = aT[{i}]"}


def python_source(prog, key):
    """Source of the numpy module: constants, one function per kernel."""
    names, pr = prog.names, _Printer(prog.names)
    out = [f'"""Generated by lelib.compiled (codegen {CODEGEN_VERSION}) for model '
           f'{prog.model_name!r}.',
           f"Key {key}.  Do not edit: regenerated when the model changes.", '"""',
           "import numpy", "",
           f"N_JOINTS = {prog.n}",
           "CONSTANTS = (" + "".join(f"{float(v)!r}, " for v in prog.consts.values()) + ")",
           "PARAMETERS = (" + "".join(f"{s.name!r}, " for s in prog.params) + ")",
           "KERNELS = " + repr({k: list(kc.parts) for k, kc in prog.kernels.items()}), ""]
    for kc in prog.kernels.values():
        used = set(kc.heads)
        for _, e in kc.body:
            used |= e.free_symbols
        for x in kc.stores:
            used |= x[3].free_symbols
        rates = "".join(", " + {"qd": "vT", "qdd": "aT"}[r] for r in kc.rates)
        args = ", ".join(kc.parts)
        lines = [f"def kernel_{kc.name}(qT{rates}, P, {args}):",
                 f'    """Write {args} (flat entries × configurations) for qT (n, N)."""']
        if any(s in used for s in prog.consts):
            lines.append(f"    ({', '.join(names[s] for s in prog.consts)},) = CONSTANTS")
        if prog.params:
            lines.append(f"    ({', '.join(names[s] for s in prog.params)},) = P")
        for s in kc.heads:
            kind, i = prog.inputs[s]
            lines.append("    " + _PY_HEAD[kind].format(i=i))
        # free each temporary after its last use: bounded working set, cache-resident
        stmts = [(names[s], e) for s, e in kc.body]
        for p, fi, mi, e in kc.stores:
            lhs = f"{p}[{fi}]" + (f" = {p}[{mi}]" if mi is not None else "")
            stmts.append((lhs, e))
        last = {}
        for t, (_, e) in enumerate(stmts):
            for s in e.free_symbols:
                if s not in prog.consts and s not in prog.params:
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


def load_source(source, path):
    """The module twice: vectorised (numpy's sin/cos over chunks of configurations) and
    scalar (math's, on Python floats: one configuration without numpy's per-call cost)."""
    code = compile(source, str(path), "exec")
    vec, sca = {"cos": np.cos, "sin": np.sin}, {"cos": math.cos, "sin": math.sin}
    exec(code, vec)
    exec(code, sca)
    return vec, sca


# =======================================================================================
# the C printer
# =======================================================================================
class _CPrinter(C99CodePrinter):
    """C99 printer: our names, exact (repr) doubles, integer powers as products."""

    def __init__(self, names, consts=()):
        super().__init__({"math_macros": {}})
        self._names = dict(names)
        for j, s in enumerate(consts):            # constants live in one static array
            self._names[s] = f"CONST_[{j}]"

    def _print_Symbol(self, expr):
        return self._names[expr]

    _print_Dummy = _print_Symbol

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return f"{int(expr)}.0"

    def _print_Rational(self, expr):
        return f"({int(expr.p)}.0/{int(expr.q)}.0)"

    def _print_Pow(self, expr):
        b, e = expr.as_base_exp()
        if e.is_Integer and 1 <= abs(int(e)) <= 8:
            base = self.parenthesize(b, 100)       # atoms print bare, anything else in (…)
            prod = "*".join([base] * abs(int(e)))
            return prod if e > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(expr)


_C_HEAD = {"q": "const double q{i} = qr[{i}];", "c": "const double c{i} = cos(qr[{i}]);",
           "s": "const double s{i} = sin(qr[{i}]);", "qd": "const double v{i} = vr[{i}];",
           "qdd": "const double a{i} = ar[{i}];"}


def _c_body(prog, kc, out_ptr):
    """The statements of one configuration; ``out_ptr(part)`` is the C name of its row."""
    pr = _CPrinter(prog.names, prog.consts)
    names = pr._names
    lines = []
    for s in kc.heads:
        kind, i = prog.inputs[s]
        lines.append(_C_HEAD[kind].format(i=i))
    for j, s in enumerate(prog.params):
        lines.append(f"const double p{j} = pr[{j}];")
    for s, e in kc.body:
        lines.append(f"const double {names[s]} = {pr.doprint(e)};")
    for p, fi, mi, e in kc.stores:
        lhs = f"{out_ptr(p)}[{fi}]" + (f" = {out_ptr(p)}[{mi}]" if mi is not None else "")
        lines.append(f"{lhs} = {pr.doprint(e)};")
    return lines


def c_source(prog, key):
    """Source of the C library: for each kernel, ``kernel_<name>(N, q, [qd, [qdd,]] P, ps,
    out…)`` over N configurations (row-major, rows of ``ps`` parameters, ``ps = 0`` for one
    row shared by all); with ``mb``: ``kernel_fd`` (q̈ from q, q̇, Q_D by a Cholesky solve of
    M) and ``kernel_rk4`` (fixed-step Runge–Kutta integration of (q, q̇) at constant Q_D,
    the trajectory written time-major)."""
    n, shp = prog.n, shapes(prog.n)
    size = {p: int(np.prod(s)) for p, s in shp.items()}
    out = [f"/* Generated by lelib.compiled (codegen {CODEGEN_VERSION}) for model "
           f"{prog.model_name!r}.", f"   Key {key}.  Do not edit. */",
           "#include <math.h>", "",
           f"#define NJ {n}", "static const double CONST_[] = {"
           + ", ".join(repr(float(v)) for v in prog.consts.values()) + (", " if prog.consts else "")
           + "0.0};", ""]
    for kc in (prog.kernels[k] for k in native_kernels(list(prog.kernels))):
        rates = "".join(f", const double *restrict {r}" for r in kc.rates)
        outs = ", ".join(f"double *restrict o_{p}" for p in kc.parts)
        one = ", ".join(f"double *restrict out_{p}" for p in kc.parts)
        rin = "".join(f", const double *restrict {'vr' if r == 'qd' else 'ar'}" for r in kc.rates)
        out.append(f"static void one_{kc.name}(const double *restrict qr{rin}, "
                   f"const double *restrict pr, {one})")
        out.append("{")
        out += ["    " + ln for ln in _c_body(prog, kc, lambda p: f"out_{p}")]
        out.append("    (void)pr;")
        out.append("}")
        out.append(f"void kernel_{kc.name}(long N, const double *restrict q{rates}, "
                   f"const double *restrict P, long ps, {outs})")
        out.append("{")
        out.append("    for (long r = 0; r < N; ++r) {")
        args = "".join(f", {r} + r*NJ" for r in kc.rates)
        args_out = ", ".join(f"o_{p} + r*{size[p]}" for p in kc.parts)
        out.append(f"        one_{kc.name}(q + r*NJ{args}, P + r*ps, {args_out});")
        out.append("    }")
        out.append("}")
        out.append("")
    if "mb" in prog.kernels:
        out += _C_FORWARD.replace("NN_", str(n * n)).splitlines()
    return "\n".join(out) + "\n"


# q̈ = M⁻¹ (Q_D − bias) by Cholesky, one configuration; ``piv`` gets the smallest pivot over
# the largest diagonal entry of M (≤ the ratio of M's extreme eigenvalues' bound the caller
# checks exactly when it is small)
_C_FORWARD = r"""
static double fd_one(const double *restrict q, const double *restrict v,
                     const double *restrict tau, const double *restrict pr,
                     double *restrict qdd)
{
    double M[NN_] = {0.0}, b[NJ] = {0.0}, L[NN_];
    one_mb(q, v, pr, M, b);
    double dmax = 0.0, pmin = INFINITY;
    for (int i = 0; i < NJ; ++i) if (M[i*NJ + i] > dmax) dmax = M[i*NJ + i];
    for (int j = 0; j < NJ; ++j) {
        double d = M[j*NJ + j];
        for (int k = 0; k < j; ++k) d -= L[j*NJ + k] * L[j*NJ + k];
        if (!(d > 0.0)) return 0.0;
        if (d < pmin) pmin = d;
        const double ljj = sqrt(d);
        L[j*NJ + j] = ljj;
        for (int i = j + 1; i < NJ; ++i) {
            double s = M[i*NJ + j];
            for (int k = 0; k < j; ++k) s -= L[i*NJ + k] * L[j*NJ + k];
            L[i*NJ + j] = s / ljj;
        }
    }
    double y[NJ];
    for (int i = 0; i < NJ; ++i) {
        double s = tau[i] - b[i];
        for (int k = 0; k < i; ++k) s -= L[i*NJ + k] * y[k];
        y[i] = s / L[i*NJ + i];
    }
    for (int i = NJ - 1; i >= 0; --i) {
        double s = y[i];
        for (int k = i + 1; k < NJ; ++k) s -= L[k*NJ + i] * qdd[k];
        qdd[i] = s / L[i*NJ + i];
    }
    return dmax > 0.0 ? pmin / dmax : 0.0;
}

void kernel_fd(long N, const double *restrict q, const double *restrict v,
               const double *restrict tau, const double *restrict P, long ps,
               double *restrict qdd, double *restrict piv)
{
    for (long r = 0; r < N; ++r)
        piv[r] = fd_one(q + r*NJ, v + r*NJ, tau + r*NJ, P + r*ps, qdd + r*NJ);
}

void kernel_rk4(long N, long steps, const double *restrict hs, const double *restrict q,
                const double *restrict v, const double *restrict tau,
                const double *restrict P, long ps, double *restrict Q, double *restrict V,
                double *restrict A, double *restrict piv)
{
    for (long r = 0; r < N; ++r) {
        const double *t = tau + r*NJ, *pr = P + r*ps;
        double x[NJ], y[NJ], k1[NJ], k2[NJ], k3[NJ], k4[NJ], qs[NJ], v2[NJ], v3[NJ], v4[NJ];
        double p = INFINITY, pi;
        for (int i = 0; i < NJ; ++i) { x[i] = q[r*NJ + i]; y[i] = v[r*NJ + i]; }
        for (long s = 0; s < steps; ++s) {
            const double h = hs[s];
            double *Qs = Q + (s*N + r)*NJ, *Vs = V + (s*N + r)*NJ, *As = A + (s*N + r)*NJ;
            pi = fd_one(x, y, t, pr, k1); if (pi < p) p = pi;
            for (int i = 0; i < NJ; ++i) { Qs[i] = x[i]; Vs[i] = y[i]; As[i] = k1[i];
                                           qs[i] = x[i] + h/2.0*y[i]; v2[i] = y[i] + h/2.0*k1[i]; }
            pi = fd_one(qs, v2, t, pr, k2); if (pi < p) p = pi;
            for (int i = 0; i < NJ; ++i) { qs[i] = x[i] + h/2.0*v2[i]; v3[i] = y[i] + h/2.0*k2[i]; }
            pi = fd_one(qs, v3, t, pr, k3); if (pi < p) p = pi;
            for (int i = 0; i < NJ; ++i) { qs[i] = x[i] + h*v3[i]; v4[i] = y[i] + h*k3[i]; }
            pi = fd_one(qs, v4, t, pr, k4); if (pi < p) p = pi;
            for (int i = 0; i < NJ; ++i) {
                x[i] = x[i] + h/6.0*(y[i] + 2.0*v2[i] + 2.0*v3[i] + v4[i]);
                y[i] = y[i] + h/6.0*(k1[i] + 2.0*k2[i] + 2.0*k3[i] + k4[i]);
            }
        }
        double *Qs = Q + (steps*N + r)*NJ, *Vs = V + (steps*N + r)*NJ, *As = A + (steps*N + r)*NJ;
        pi = fd_one(x, y, t, pr, As); if (pi < p) p = pi;
        for (int i = 0; i < NJ; ++i) { Qs[i] = x[i]; Vs[i] = y[i]; }
        piv[r] = p;
    }
}
"""
