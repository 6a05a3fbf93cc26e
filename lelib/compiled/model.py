"""The compiled model: :func:`compile_model` and :class:`CompiledModel`, the same quantities,
shapes and names as the direct path (``lelib.M``, ``lelib.S`` …), from generated code."""
from __future__ import annotations

import time

import numpy as np
import sympy as sp

from .. import _numeric
from .._validate import as_q, as_rate
from ..dynamics import Q_F
from ..model import Model
from . import cache as _cache
from .codegen import KERNELS, LINKS, OUTPUTS, TOTALS, generate, kernels_for, load_source, shapes, symbolized

__all__ = ["compile_model", "CompiledModel"]

_DEFAULT_CHUNK = 1024        # configurations per vector pass: temporaries stay in cache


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
    cache : read and write the on-disk cache (:func:`lelib.compiled.cache_directory`).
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
    key = _cache.model_key(target, outputs, params)
    kernels = kernels_for(outputs)
    path = _cache.cache_directory(cache_dir) / f"{_safe(target.name)}-{key[:20]}.py"
    t0 = time.perf_counter()
    source = _cache.read(path, key) if cache else None
    from_cache = source is not None
    if not from_cache:
        smodel, consts = symbolized(target)
        # parameters keep their names and order (sorted by name)
        plist = ([s for s in smodel.parameters if s not in consts] if params == "arguments"
                 else [])
        leftover = [s for s in smodel.free_symbols if s not in consts and s not in set(plist)]
        if leftover:  # pragma: no cover - guarded by model.numeric above
            raise ValueError(f"model {model.name!r}: unexpected symbols {leftover}")
        source = generate(smodel, kernels, plist, consts, key)
        if cache:
            _cache.write(path, source)
    ns = load_source(source, path)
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
        self._shapes = shapes(self.n)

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
        parts = KERNELS[kern]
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
        """M, S, K and QG at once, as :func:`lelib.dynamics.dynamics_terms` gives them (a
        :class:`lelib.dynamics.DynamicsTerms`, without ``h``); ``per_link`` adds M_links,
        S_links, K_links, QG_links, h_links."""
        out = self._run("terms", q, values)
        t = _numeric.Terms(M=out["M"], QG=out["QG"], S=out["S"], K=out["K"])
        if per_link:
            lk = self._run("links", q, values)
            hl = lk["h_links"]
            ix = _numeric.pair_index(self.n)
            t.M_links, t.QG_links, t.h_links = lk["M_links"], lk["QG_links"], hl
            t.S_links, t.K_links = hl[..., ix.s_cols], hl[..., ix.k_cols]
        return t

    def Q_D(self, q, qd, qdd, loads=None, **values):
        """Drive forces ``Q_D = M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G − Q_F``, eqs. (1), (6)."""
        self._check("dynamics")
        qa, one = as_q(self.model, q)
        qda = as_rate(self.model, qd, qa, "qd")
        qdda = as_rate(self.model, qdd, qa, "qdd")
        N = qa.shape[0]
        P = self._values(N, values)
        out = np.empty((N, self.n))
        # chunk by chunk: M, h, Q_G are never held for all N at once
        for a in range(0, max(N, 1), self.chunk):
            rows = slice(a, min(N, a + self.chunk))
            Pc = tuple(x[rows] if isinstance(x, np.ndarray) else x for x in P)
            r = self._eval("dynamics", qa[rows], Pc)
            out[rows] = _numeric.drive_forces(r["M"], r["h"], r["QG"], qda[rows], qdda[rows])
        if loads:
            # external loads by the direct path (scalar parameter values only)
            nm = self.model if not self.parameters else self.model.numeric({**self.defaults,
                                                                            **values})
            out = out - Q_F(nm, qa, loads)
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
