"""The compiled code cache executes only what lelib wrote: a cached module is loaded only when it
belongs to the current user, nobody else may write it, and its content hash matches."""
from __future__ import annotations

import os

import numpy as np
import pytest

import lelib
from lelib.compiled import cache as cc
from lelib.compiled import compile_model


@pytest.fixture
def arm():
    return lelib.load_model("planar-2r").numeric()


def _compiled(arm, tmp_path):
    cm = compile_model(arm, outputs=("M",), cache_dir=tmp_path)
    assert cm.path is not None and cm.path.exists()
    return cm


def test_a_fresh_compile_is_written_with_its_hash_and_read_back(arm, tmp_path):
    cm = _compiled(arm, tmp_path)
    assert cm.path.read_text().startswith("# lelib-sha256: ")
    again = compile_model(arm, outputs=("M",), cache_dir=tmp_path)
    assert again.from_cache and again.source == cm.source


def test_an_altered_cache_file_is_never_executed(arm, tmp_path):
    cm = _compiled(arm, tmp_path)
    marker = tmp_path / "PWNED"
    head, _, body = cm.path.read_text().partition("\n")
    cm.path.write_text(f"{head}\n{body}\nopen({str(marker)!r}, 'w').close()\n")   # hash kept, body changed
    again = compile_model(arm, outputs=("M",), cache_dir=tmp_path)
    assert not again.from_cache and not marker.exists()
    q = np.array([0.3, -0.2])
    np.testing.assert_allclose(again.M(q), lelib.M(arm, q), rtol=1e-12)
    assert compile_model(arm, outputs=("M",), cache_dir=tmp_path).from_cache   # rewritten good


@pytest.mark.parametrize("how", ["group-writable", "world-writable", "other owner", "symlink"])
def test_a_cache_file_others_could_write_is_ignored(arm, tmp_path, how, monkeypatch):
    cm = _compiled(arm, tmp_path)
    if how == "group-writable":
        os.chmod(cm.path, 0o664)
    elif how == "world-writable":
        os.chmod(cm.path, 0o646)
    elif how == "other owner":
        # the file seen by another user: it is not theirs to execute
        uid = os.getuid() + 1
        monkeypatch.setattr(cc.os, "getuid", lambda: uid)
    else:
        real = cm.path.with_suffix(".real")
        os.replace(cm.path, real)
        os.symlink(real, cm.path)
    assert cc.read(cm.path, cm.key) is None
    assert not compile_model(arm, outputs=("M",), cache_dir=tmp_path).from_cache
