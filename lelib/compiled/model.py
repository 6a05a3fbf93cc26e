"""The compiled model: :func:`compile_model` and :class:`CompiledModel`, the same quantities,
shapes and names as the direct path (``lelib.M``, ``lelib.S`` …), from generated code —
C through :mod:`lelib.compiled.native` when a C compiler is available, numpy otherwise."""
from __future__ import annotations

import os
import shutil
import tempfile
import time
import warnings

import numpy as np
import sympy as sp

from .. import _numeric
from .._validate import as_q, as_rate
from ..dynamics import Q_F
from ..model import Model
from . import cache as _cache
from . import native as _native
from .codegen import (KERNELS, LINKS, OUTPUTS, RATES, TOTALS, c_source, kernels_for, load_source,
                      program, python_source, shapes, symbolized)

__all__ = ["compile_model", "CompiledModel", "BACKENDS"]

_DEFAULT_CHUNK = 1024        # configurations per vector pass of the numpy code: cache-sized
#: ``'auto'`` — C when a compiler builds it, else numpy; ``'c'`` — C or an error; ``'numpy'``
BACKENDS = ("auto", "c", "numpy")
#: the most joints for which code is generated, per backend: beyond, the straight-line code
#: of the O(n³) traces is slower than the direct engine's batched products (numpy code,
#: n ≥ 8 for dense chains) or takes minutes to build (C, n > 10) — such a model is
#: evaluated by the direct engine (``backend == 'direct'``), see benchmarks/README.md
MAX_GENERATED_JOINTS = {"c": 10, "numpy": 7}
#: the environment variable that sets the default backend (a test suite or a machine whose
#: compiler should not be used sets ``numpy``)
BACKEND_VARIABLE = "LELIB_COMPILED_BACKEND"
_fallback_said = False       # the fall-back to numpy code is said once per process


# =======================================================================================
def compile_model(model, outputs=TOTALS, *, params="substitute", values=None, cache=True,
                  cache_dir=None, chunk=None, backend=None):
    """Generate (or load from the cache) code for ``outputs`` of ``model``.

    Parameters
    ----------
    model : Model (numeric, or symbolic with defaults / ``values``)
    outputs : names from ``OUTPUTS`` — ``'M', 'S', 'K', 'QG', 'QD', 'FD', 'M_links',
        'S_links', 'K_links', 'QG_links'``, or ``'all'``.  ``'QD'`` is the inverse dynamics
        (eqs. (1), (6)), ``'FD'`` the forward dynamics (M and the velocity and gravity terms,
        solved for q̈; :meth:`CompiledModel.forward_dynamics`, and
        :func:`lelib.analysis.simulation.simulate` with the compiled model).
    params : ``'substitute'`` — the model's parameters become numbers (``model.numeric(values)``);
        ``'arguments'`` — they stay arguments of every method (defaults ``model.defaults``
        updated by ``values``).
    cache : read and write the on-disk cache (:func:`lelib.compiled.cache_directory`).
    cache_dir : override the cache directory.
    chunk : configurations per vector pass of the numpy code (bounded memory for any N;
        default 1024).
    backend : ``'auto'`` (C when the system's C compiler builds the library, else numpy
        code, said once per process with a RuntimeWarning), ``'c'`` (C, or a RuntimeError
        saying why not) or ``'numpy'``; default: the environment variable
        ``LELIB_COMPILED_BACKEND``, else ``'auto'``.  Models of more joints than
        :data:`MAX_GENERATED_JOINTS` are evaluated by the direct engine (``backend`` of the
        result ``'direct'``): generated code would be slower there.
    """
    if params not in ("substitute", "arguments"):
        raise ValueError(f"params: expected 'substitute' or 'arguments', got {params!r}")
    if not isinstance(model, Model):
        raise TypeError(f"model: expected a lelib Model, got {type(model).__name__}")
    if backend is None:
        backend = os.environ.get(BACKEND_VARIABLE) or "auto"
        if backend not in BACKENDS:
            raise ValueError(f"{BACKEND_VARIABLE}: expected one of {list(BACKENDS)}, got "
                             f"{backend!r}")
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected one of {list(BACKENDS)}, got {backend!r}")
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
    t0 = time.perf_counter()
    gen = ("c" if backend != "numpy" and _native.compiler() is not None else "numpy")
    if backend == "c" and gen != "c":
        raise RuntimeError("backend='c': no C compiler (set CC, or install cc/gcc/clang)")
    if target.n > MAX_GENERATED_JOINTS[gen]:
        return CompiledModel(target, outputs, params, defaults, None, None, None, key, False,
                             time.perf_counter() - t0, chunk or _DEFAULT_CHUNK, kernels=kernels,
                             native_error=f"n = {target.n} > {MAX_GENERATED_JOINTS[gen]}: the "
                                          "direct engine is faster (no code generated)")
    folder = _cache.cache_directory(cache_dir)
    stem = f"{_safe(target.name)}-{key[:20]}"
    path = folder / f"{stem}.py"
    want_c = backend != "numpy"
    source = _cache.read(path, key) if cache else None
    csrc = _cache.read(folder / f"{stem}.csrc", key) if cache and want_c else None
    lib = _native.cached_library(folder / f"{stem}.native", key) if cache and want_c else None
    from_cache = source is not None and (not want_c or lib is not None or csrc is not None)
    nparams = 0
    if not from_cache:
        smodel, consts = symbolized(target)
        # parameters keep their names and order (sorted by name)
        plist = ([s for s in smodel.parameters if s not in consts] if params == "arguments"
                 else [])
        leftover = [s for s in smodel.free_symbols if s not in consts and s not in set(plist)]
        if leftover:  # pragma: no cover - guarded by model.numeric above
            raise ValueError(f"model {model.name!r}: unexpected symbols {leftover}")
        prog = program(smodel, kernels, plist, consts)
        source = python_source(prog, key)
        csrc = c_source(prog, key) if want_c else None
        if cache:
            _cache.write(path, source)
            if csrc is not None:
                _cache.write(folder / f"{stem}.csrc", csrc)
    ns = load_source(source, path)
    nparams = len(ns[0]["PARAMETERS"])
    native, native_error = None, None
    if want_c:
        try:
            tmp = None
            if lib is None:
                if _native.compiler() is None:
                    raise _native.BuildError("no C compiler (set CC, or install cc/gcc/clang)")
                lib, tmp = _build(csrc, folder if cache else None, stem, key)
            try:
                native = _native.load(lib, kernels, target.n, nparams)
            finally:
                if tmp is not None:          # loaded (or failed): the private copy goes
                    shutil.rmtree(tmp, ignore_errors=True)
        except (_native.BuildError, OSError) as e:
            native_error = str(e)
            if backend == "c":
                raise RuntimeError(f"backend='c': {native_error}") from None
            _say_fallback(native_error)
    return CompiledModel(target, outputs, params, defaults, ns, source, path if cache else None,
                         key, from_cache, time.perf_counter() - t0, chunk or _DEFAULT_CHUNK,
                         native=native, native_error=native_error, c_source=csrc)


def _say_fallback(why):
    global _fallback_said
    if not _fallback_said:
        _fallback_said = True
        warnings.warn(f"lelib.compiled: {why}; using the generated numpy code (slower; said "
                      f"once; backend='numpy' or {BACKEND_VARIABLE}=numpy to choose it)",
                      RuntimeWarning, stacklevel=3)


def _build(csrc, folder, stem, key):
    """Build the C library into the cache (with its manifest): ``(path, None)``; or, with
    ``folder`` None (no cache) or an unwritable cache, into a private temporary directory:
    ``(path, that directory)``, which the caller removes once the library is loaded."""
    if folder is None:
        tmp = tempfile.mkdtemp(prefix="lelib-native-")
        try:
            return _native.build(csrc, tmp, stem), tmp
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    try:
        lib = _native.build(csrc, folder, stem)
    except OSError as e:                    # an unwritable cache: build privately instead
        warnings.warn(f"lelib.compiled: cannot write the C library into {folder} ({e}); "
                      "set LELIB_CACHE_DIR to a writable directory", stacklevel=4)
        return _build(csrc, None, stem, key)
    _native.manifest(folder / f"{stem}.native", key, lib)
    return lib, None


def _safe(name):
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in str(name)) or "model"


class CompiledModel:
    """Generated code for one model: the same quantities, shapes and names as the direct
    path (``lelib.M``, ``lelib.S`` …), batched over a leading axis of configurations.

    Attributes: ``model``, ``n``, ``outputs``, ``params`` ('substitute' or 'arguments'),
    ``parameters`` (argument names), ``backend`` ('c', 'numpy' or 'direct'), ``native_error``
    (why not C, when the backend is not C), ``source`` (the generated numpy module), ``c_source``,
    ``path`` (its cache file), ``key``, ``from_cache``, ``seconds`` (compile or load time).
    """

    def __init__(self, model, outputs, params, defaults, ns, source, path, key, from_cache,
                 seconds, chunk, *, native=None, native_error=None, c_source=None, kernels=None):
        self.model = model
        self.n = model.n
        self.outputs = outputs
        self.params = params
        self._direct = ns is None
        self.parameters = (tuple(s.name for s in model.parameters) if self._direct
                           else tuple(ns[0]["PARAMETERS"]))
        self.defaults = defaults
        self.source = source
        self.c_source = c_source
        self.path = path
        self.key = key
        self.from_cache = from_cache
        self.seconds = seconds
        self.chunk = int(chunk)
        self.native_error = native_error
        self._native = native
        if self._direct:
            self._kernels = {k: None for k in kernels}
            self._scalar = {}
        else:
            vec, sca = ns
            self._kernels = {k: vec[f"kernel_{k}"] for k in vec["KERNELS"]}
            self._scalar = {k: sca[f"kernel_{k}"] for k in sca["KERNELS"]}
        self._shapes = shapes(self.n)

    @property
    def backend(self):
        """``'c'``, ``'numpy'`` (generated code) or ``'direct'`` (too many joints for generated
        code to pay: :data:`MAX_GENERATED_JOINTS`)."""
        return "direct" if self._direct else "c" if self._native is not None else "numpy"

    def __repr__(self):
        return (f"CompiledModel({self.model.name!r}, n={self.n}, outputs={list(self.outputs)}, "
                f"params={self.params!r}, backend={self.backend!r})")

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
                    or (kern == "mb" and o == "FD") or (kern == "links" and o in LINKS)]
            raise ValueError(f"outputs: {need or kern} not compiled for this model; use "
                             f"compile_model(model, outputs={tuple(self.outputs) + tuple(need)!r})")

    def _run(self, kern, q, values):
        if kern not in self._kernels:
            self._check(kern)
        qa, one = as_q(self.model, q)
        return self._eval(kern, qa, (), self._values(qa.shape[0], values) if values or
                          self.parameters else (), one)

    def _eval(self, kern, qa, rates, P, one=False):
        """Run kernel ``kern`` on validated configurations qa (N, n), the rates its
        :data:`~lelib.compiled.codegen.RATES` name (arrays like qa) and parameters P:
        ``{part: (N, *shape)}``, without the batch axis when ``one``."""
        if self._native is not None:
            return self._native.run(kern, qa, rates, P, one)
        res = (self._eval_direct if self._direct else self._eval_numpy)(kern, qa, rates, P)
        return {p: v[0] for p, v in res.items()} if one else res

    def _eval_direct(self, kern, qa, rates, P):
        """The kernel's parts by the direct engine (:mod:`lelib._numeric`)."""
        if any(isinstance(x, np.ndarray) for x in P):
            raise ValueError(f"values: one value per configuration needs generated code; model "
                             f"{self.model.name!r} (n = {self.n}) is evaluated by the direct "
                             "engine — give scalar values")
        nm = (self.model if not self.parameters else
              self.model.numeric({p: float(v) for p, v in zip(self.parameters, P)}))
        if kern == "QD":
            return {"QD": _numeric.inverse_dynamics(nm, qa, *rates)}
        if kern == "mb":
            return {"M": _numeric.quantities(nm, qa, ["M"])["M"],
                    "bias": _numeric.inverse_dynamics(nm, qa, rates[0], np.zeros_like(qa))}
        names = {"links": ("M_links", "h_links", "QG_links")}.get(kern, KERNELS[kern])
        return _numeric.quantities(nm, qa, list(names))

    def _eval_numpy(self, kern, qa, rates, P):
        N = qa.shape[0]
        parts = KERNELS[kern]
        if N == 1:
            # one configuration: the scalar kernel on Python floats into Python lists
            outs = [[0.0] * int(np.prod(self._shapes[p])) for p in parts]
            self._scalar[kern](qa[0].tolist(), *[r[0].tolist() for r in rates],
                               tuple(float(np.reshape(x, -1)[0]) for x in P), *outs)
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
            ins = [np.ascontiguousarray(x[a:b].T) for x in (qa,) + tuple(rates)]
            Pc = tuple(x[a:b] if isinstance(x, np.ndarray) else x for x in P)
            views = [B[:, :b - a] for B in bufs]
            f(*ins, Pc, *views)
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

    def _loads(self, qa, loads, values):
        """The generalized forces of external loads by the direct path (scalar parameters)."""
        nm = self.model if not self.parameters else self.model.numeric({**self.defaults,
                                                                        **values})
        return Q_F(nm, qa, loads)

    def Q_D(self, q, qd, qdd, loads=None, **values):
        """Drive forces ``Q_D = M q̈ + S q̇² + 2K q̇_lq̇_t − Q_G − Q_F``, eqs. (1), (6) — the
        traces summed before they are split into M, S, K
        (:func:`lelib._symbolic.inverse_dynamics`): O(n) operations per configuration."""
        self._check("QD")
        qa, one = as_q(self.model, q)
        qda = as_rate(self.model, qd, qa, "qd")
        qdda = as_rate(self.model, qdd, qa, "qdd")
        out = self._eval("QD", qa, (qda, qdda), self._values(qa.shape[0], values))["QD"]
        if loads:
            out = out - self._loads(qa, loads, values)
        return out[0] if one else out

    def forward_dynamics(self, q, qd, QD=None, loads=None, **values):
        """Accelerations ``q̈ = M⁻¹ (Q_D + Q_G + Q_F − S q̇² − 2K q̇_lq̇_t)`` — eq. (1) solved
        for q̈, as :func:`lelib.analysis.simulation.forward_dynamics` (same errors for a
        singular M).  ``QD`` (n,) or (N, n), zero if omitted."""
        self._check("mb")
        qa, one = as_q(self.model, q)
        qda = as_rate(self.model, qd, qa, "qd")
        tau = np.zeros(qa.shape) if QD is None else as_rate(self.model, QD, qa, "QD")
        P = self._values(qa.shape[0], values)
        if loads:
            tau = tau + self._loads(qa, loads, values)
        out = self.accelerations(qa, qda, tau, P)
        return out[0] if one else out

    def accelerations(self, qa, qda, tau, P=None):
        """q̈ for validated arrays (N, n) — the step :meth:`forward_dynamics` and the
        simulation share (no input checks: every RK4 stage calls it).  ``P``: the
        parameters' values in :attr:`parameters` order, or None for the defaults."""
        if P is None:
            P = self._values(qa.shape[0], {})
        if self._native is not None:
            qdd, piv = self._native.fd(qa, qda, tau, P)
            if (piv[0] > 1e-8) if piv.shape[0] == 1 else bool(piv.min() > 1e-8):
                return qdd
            low = piv <= 1e-8                        # possibly singular: the exact check decides
            r = self._native.run("mb", qa[low], (qda[low],), _rows(P, low))
            qdd[low] = _numeric.solve_inertia(r["M"], tau[low] - r["bias"], qa[low],
                                              np.flatnonzero(low))
            return qdd
        r = self._eval("mb", qa, (qda,), P)
        return _numeric.solve_inertia(r["M"], tau - r["bias"], qa)

    def integrate(self, q, qd, tau, steps, P=None):
        """Fixed-step RK4 over the step sizes ``steps`` at constant drive ``tau``, in C:
        ``(q, q̇, q̈)`` each (T, N, n), or None when the backend is numpy or some M on the
        way may be singular (the caller then steps in Python, with its exact checks).
        ``P`` as in :meth:`accelerations` (None: the defaults)."""
        if self._native is None or "mb" not in self._kernels:
            return None
        if P is None:
            P = self._values(q.shape[0], {})
        Q, V, A, piv = self._native.rk4(q, qd, tau, P, steps)
        return None if np.any(piv <= 1e-8) else (Q, V, A)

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


def _rows(P, mask):
    return tuple(x[mask] if isinstance(x, np.ndarray) else x for x in P)
