"""The on-disk cache of generated code: where it lives, the key of a model, and reading a
cached module only when it is the current user's, not writable by others, and its content
hash matches (a planted or altered file is ignored and regenerated, never executed)."""
from __future__ import annotations

import hashlib
import os
import stat
import warnings
from pathlib import Path

import sympy as sp

from .codegen import CODEGEN_VERSION, TOTALS

__all__ = ["cache_directory", "model_key", "read", "write", "lelib_version"]


def cache_directory(path=None) -> Path:
    """Where generated code is kept: ``path``, else ``$LELIB_CACHE_DIR``, else
    ``~/.cache/lelib``."""
    p = path or os.environ.get("LELIB_CACHE_DIR") or os.path.join(os.path.expanduser("~"),
                                                                    ".cache", "lelib")
    return Path(p)


def lelib_version():
    from .. import __version__
    return __version__


def model_key(model, outputs=TOTALS, params="substitute") -> str:
    """Hash of everything the generated code depends on: links (joint kind and axis, the
    fixed transforms, the pseudo-inertia), gravity, lelib's version, the code generator's
    version, the outputs and how parameters are treated."""
    parts = [f"codegen={CODEGEN_VERSION}", f"lelib={lelib_version()}", f"params={params}",
             "outputs=" + ",".join(sorted(outputs)), f"gravity={sp.srepr(model.gravity)}"]
    for L in model.links:
        parts.append("|".join([L.joint.kind, repr(tuple(L.joint.axis)), sp.srepr(L.before),
                               sp.srepr(L.after), sp.srepr(L.body.H)]))
    if params == "arguments":
        parts.append("args=" + ",".join(s.name for s in model.parameters))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


_HASH = "# lelib-sha256: "


def write(path, source):
    """Store ``source`` at ``path`` with its content hash on the first line, atomically
    (readers never see half a file); an unwritable directory warns and compiles anyway."""
    text = f"{_HASH}{hashlib.sha256(source.encode()).hexdigest()}\n{source}"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as e:
        warnings.warn(f"lelib.compiled: cannot write the cache file {path} ({e}); "
                      "set LELIB_CACHE_DIR to a writable directory", stacklevel=3)


def read(path, key):
    """The cached source for ``key`` at ``path``, or None when there is none to trust: the
    file must belong to the current user, be writable by nobody else, carry ``key`` and
    match its content hash — anything else is ignored (and regenerated), never executed."""
    try:
        st = os.stat(path, follow_symlinks=False)
    except OSError:
        return None
    if (not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid()
            or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)):
        return None
    try:
        head, _, source = path.read_text().partition("\n")
    except (OSError, UnicodeDecodeError):
        return None
    if not head.startswith(_HASH) or head[len(_HASH):] != hashlib.sha256(source.encode()).hexdigest():
        return None
    return source if f"Key {key}." in source else None
