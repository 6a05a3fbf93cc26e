"""C kernels: the generated C source (:func:`lelib.compiled.codegen.c_source`) built into a
shared library by the system's C compiler and called through :mod:`ctypes`.

The compiler is ``$CC`` if set, else the first of ``cc``, ``gcc``, ``clang`` on the PATH;
without one (or when the build fails) :func:`lelib.compiled.compile_model` keeps the numpy
code.  Flags: ``-O2 -shared -fPIC -std=c99`` and nothing that changes floating-point
semantics (no ``-ffast-math``), so both backends agree to rounding.  The library is cached
beside the numpy module under a manifest carrying the model's key and the library's
SHA-256 (:mod:`lelib.compiled.cache`): a library that is not the current user's, is
writable by others or does not match its manifest is rebuilt, never loaded.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import stat
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

from .. import _numeric
from . import cache as _cache
from .codegen import KERNELS, RATES, native_kernels, provider, shapes

__all__ = ["compiler", "BuildError", "build", "load", "NativeKernels", "FLAGS"]

FLAGS = ("-O2", "-shared", "-fPIC", "-std=c99")
#: seconds a build may take before it is abandoned (the numpy code is used instead)
BUILD_TIMEOUT = 900

_c_long, _ptr = ctypes.c_long, ctypes.c_void_p


class BuildError(RuntimeError):
    """The C library could not be built (no compiler, compiler error, timeout)."""


def compiler():
    """The C compiler command as a list (``$CC``, else ``cc``/``gcc``/``clang``), or None."""
    cc = os.environ.get("CC")
    if cc:
        cmd = shlex.split(cc)
        return cmd if cmd and shutil.which(cmd[0]) else None
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    return None


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _trusted(path):
    """The current user's regular file, writable by nobody else."""
    try:
        st = os.stat(path, follow_symlinks=False)
    except OSError:
        return False
    return (stat.S_ISREG(st.st_mode) and st.st_uid == os.getuid()
            and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def build(source, out_dir, stem):
    """Compile ``source`` into ``out_dir/<stem>-<hash>.so``; returns the path.

    Built in a private temporary directory and moved into place atomically, so a reader
    never sees half a library.  Raises :class:`BuildError` with the compiler's message.
    """
    cc = compiler()
    if cc is None:
        raise BuildError("no C compiler (set CC, or install cc/gcc/clang)")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        src = Path(tmp) / f"{stem}.c"
        lib = Path(tmp) / f"{stem}.so"
        src.write_text(source)
        try:
            r = subprocess.run(cc + list(FLAGS) + ["-o", str(lib), str(src), "-lm"],
                               capture_output=True, text=True, timeout=BUILD_TIMEOUT)
        except (OSError, subprocess.TimeoutExpired) as e:
            raise BuildError(f"{' '.join(cc)}: {e}") from None
        if r.returncode != 0 or not lib.exists():
            msg = (r.stderr or r.stdout).strip().splitlines()
            raise BuildError(f"{' '.join(cc)} failed: {msg[-1] if msg else r.returncode}")
        os.chmod(lib, 0o755)
        final = out_dir / f"{stem}-{_sha256(lib)[:16]}.so"
        os.replace(lib, final)
    return final


def manifest(path, key, lib):
    """Record ``lib`` (its file name and SHA-256) for ``key`` in the manifest at ``path``."""
    _cache.write(path, f"Key {key}.\nlibrary {lib.name}\nsha256 {_sha256(lib)}\n")


def cached_library(path, key):
    """The library the manifest at ``path`` names for ``key``, if it can be trusted."""
    text = _cache.read(path, key)
    if text is None:
        return None
    fields = dict(line.split(" ", 1) for line in text.splitlines()[1:] if " " in line)
    lib = path.parent / fields.get("library", "")
    if not fields.get("library") or "/" in fields["library"] or not _trusted(lib):
        return None
    return lib if _sha256(lib) == fields.get("sha256") else None


def load(lib, kernels, n, nparams):
    """A :class:`NativeKernels` over the library at ``lib``."""
    return NativeKernels(ctypes.CDLL(str(lib)), kernels, n, nparams)


def _addr(a):
    return a.ctypes.data


class NativeKernels:
    """The C kernels of one model.  ``run(kern, q, rates, P)`` evaluates a kernel for
    configurations (N, n) and returns ``{part: (N, *shape)}``; ``fd`` and ``rk4`` the forward
    dynamics.  One configuration goes through preallocated buffers (getting an array's
    address costs more than the kernel), guarded by a lock."""

    def __init__(self, lib, kernels, n, nparams):
        self._lib = lib
        self.n = n
        self.nparams = nparams
        self._shapes = shapes(n)
        self._fn = {}
        self._all = list(kernels)
        kernels = native_kernels(kernels)
        for k in kernels:
            f = getattr(lib, f"kernel_{k}")
            nr = len(RATES.get(k, ()))
            f.argtypes = [_c_long, _ptr] + [_ptr] * nr + [_ptr, _c_long] + [_ptr] * len(KERNELS[k])
            f.restype = None
            self._fn[k] = f
        self.has_fd = "mb" in kernels
        if self.has_fd:
            lib.kernel_fd.argtypes = [_c_long, _ptr, _ptr, _ptr, _ptr, _c_long, _ptr, _ptr]
            lib.kernel_fd.restype = None
            lib.kernel_rk4.argtypes = [_c_long, _c_long] + [_ptr] * 5 + [_c_long] + [_ptr] * 4
            lib.kernel_rk4.restype = None
        # one-configuration buffers: inputs (q, q̇, q̈ or Q_D), parameters, one output block
        # per kernel (entries a kernel never writes stay zero in it)
        self._lock = threading.Lock()
        self._in = np.zeros((3, n))
        self._p = np.zeros(max(1, nparams))
        self._in_addr = [_addr(self._in[i]) for i in range(3)]
        self._p_addr = _addr(self._p)
        self._blocks = {}
        for k in kernels:
            sizes = [int(np.prod(self._shapes[p])) for p in KERNELS[k]]
            buf = np.zeros(sum(sizes))
            offs = np.cumsum([0] + sizes)
            nr = len(RATES.get(k, ()))
            # the whole argument list of a one-configuration call, as ctypes objects: ctypes
            # then converts nothing (converting a dozen ints costs more than the kernel)
            args = ((_c_long(1),) + tuple(_ptr(a) for a in self._in_addr[:1 + nr])
                    + (_ptr(self._p_addr), _c_long(0)) + tuple(_ptr(_addr(buf[a:])) for a in offs[:-1]))
            # each part as a view of the block in its own shape: a result is one copy each
            views = [(p, buf[a:b].reshape(self._shapes[p]), buf[a:b].reshape((1,) + self._shapes[p]))
                     for p, a, b in zip(KERNELS[k], offs[:-1], offs[1:])]
            self._blocks[k] = (views, args)
        self._fdbuf = np.zeros(3 * n + 1)
        self._fd_args = ((_c_long(1),) + tuple(_ptr(a) for a in self._in_addr)
                         + (_ptr(self._p_addr), _c_long(0), _ptr(_addr(self._fdbuf)),
                            _ptr(_addr(self._fdbuf[3 * n:]))))

    # -- parameters -------------------------------------------------------------------
    def _params(self, N, P):
        """Parameters as (address, row stride): one shared row, or one row per config."""
        if not P:
            return None, 0
        if all(not isinstance(x, np.ndarray) for x in P):
            return np.array(P, dtype=float), 0
        cols = [np.broadcast_to(np.asarray(x, dtype=float), (N,)) for x in P]
        return np.ascontiguousarray(np.stack(cols, axis=1)), len(P)

    # -- kernels ----------------------------------------------------------------------
    def run(self, kern, q, rates, P, one=False):
        """``{part: (N, *shape)}`` for configurations q (N, n) — without the batch axis when
        ``one`` (N = 1)."""
        src = provider(kern, self._fn)
        if src != kern:
            res = self.run(src, q, rates, P, one)
            if kern in ("S_links", "K_links"):      # columns of the velocity-product tensor
                ix = _numeric.pair_index(self.n)
                cols = ix.s_cols if kern == "S_links" else ix.k_cols
                return {kern: np.ascontiguousarray(res["h_links"][..., cols])}
            return {kern: res[kern]}
        N = q.shape[0]
        f = self._fn[kern]
        if N == 1 and not any(isinstance(x, np.ndarray) for x in P):
            views, args = self._blocks[kern]
            with self._lock:
                inb = self._in
                inb[:1] = q
                for i, r in enumerate(rates, 1):
                    inb[i:i + 1] = r
                if P:
                    self._p[:len(P)] = P
                f(*args)
                if one:
                    return {p: v.copy() for p, v, _ in views}
                return {p: v.copy() for p, _, v in views}
        res = {p: np.zeros((N,) + self._shapes[p]) for p in KERNELS[kern]}
        qc = np.ascontiguousarray(q, dtype=float)
        rc = [np.ascontiguousarray(r, dtype=float) for r in rates]
        Pa, ps = self._params(N, P)
        Pa = self._p if Pa is None else Pa
        f(N, _addr(qc), *[_addr(r) for r in rc], _addr(Pa), ps,
          *[_addr(res[p]) for p in KERNELS[kern]])
        return {p: v[0] for p, v in res.items()} if one else res

    def fd(self, q, v, tau, P):
        """q̈ (N, n) and the pivot ratio (N,) of M's Cholesky factor (0: not positive definite)."""
        N, n = q.shape
        if N == 1 and not any(isinstance(x, np.ndarray) for x in P):
            with self._lock:
                inb = self._in
                inb[:1], inb[1:2], inb[2:3] = q, v, tau
                if P:
                    self._p[:len(P)] = P
                self._lib.kernel_fd(*self._fd_args)
                out = self._fdbuf.copy()
            return out[:n].reshape(1, n), out[3 * n:]
        qdd, piv = np.empty((N, n)), np.empty(N)
        qc, vc, tc = (np.ascontiguousarray(x, dtype=float) for x in (q, v, tau))
        Pa, ps = self._params(N, P)
        Pa = self._p if Pa is None else Pa
        self._lib.kernel_fd(N, _addr(qc), _addr(vc), _addr(tc), _addr(Pa), ps, _addr(qdd),
                            _addr(piv))
        return qdd, piv

    def rk4(self, q, v, tau, P, hs):
        """RK4 integration at constant drive over the steps ``hs``: q, q̇, q̈ (T, N, n)
        (T = steps + 1) and the smallest pivot ratio per configuration (N,)."""
        N, n = q.shape
        T = len(hs) + 1
        Q, V, A, piv = np.empty((T, N, n)), np.empty((T, N, n)), np.empty((T, N, n)), np.empty(N)
        qc, vc, tc = (np.ascontiguousarray(x, dtype=float) for x in (q, v, tau))
        hc = np.ascontiguousarray(hs, dtype=float)
        Pa, ps = self._params(N, P)
        Pa = self._p if Pa is None else Pa
        self._lib.kernel_rk4(N, len(hs), _addr(hc), _addr(qc), _addr(vc), _addr(tc), _addr(Pa),
                             ps, _addr(Q), _addr(V), _addr(A), _addr(piv))
        return Q, V, A, piv

